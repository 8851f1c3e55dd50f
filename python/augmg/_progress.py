"""Progress bars for the shell: a long native call runs in a worker thread with an
:class:`augmg.Progress` while this thread draws its fraction on stderr (redrawn in place on a
terminal, a line per tenth otherwise); ``quiet`` draws nothing. Ctrl-C cancels the work."""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Callable
from typing import TextIO, TypeVar

from augmg import _native

T = TypeVar("T")
WIDTH = 30


def _bar(label: str, fraction: float, seconds: float) -> str:
    done = round(WIDTH * fraction)
    return f"{label} [{'#' * done}{'.' * (WIDTH - done)}] {100 * fraction:5.1f}% {seconds:6.1f} s"


def with_progress(
    label: str,
    work: Callable[[_native.Progress], T],
    *,
    quiet: bool = False,
    stream: TextIO | None = None,
    interval: float = 0.2,
) -> T:
    """``work(progress)`` with a bar named ``label``; returns its result or raises its error."""
    out = sys.stderr if stream is None else stream
    progress = _native.Progress()
    result: list[T] = []
    error: list[BaseException] = []

    def run() -> None:
        try:
            result.append(work(progress))
        except BaseException as e:  # handed to the caller's thread
            error.append(e)

    worker = threading.Thread(target=run, name=f"augmg {label}", daemon=True)
    start = time.perf_counter()
    worker.start()
    tty = out.isatty()
    shown = -1
    try:
        while worker.is_alive():
            worker.join(interval)
            if quiet:
                continue
            f = min(max(progress.fraction, 0.0), 1.0)
            if tty:
                out.write("\r" + _bar(label, f, time.perf_counter() - start))
                out.flush()
            elif int(10 * f) > shown:
                shown = int(10 * f)
                out.write(_bar(label, f, time.perf_counter() - start) + "\n")
                out.flush()
    except KeyboardInterrupt:
        progress.cancel()
        worker.join()
        raise
    if not quiet and not error and (tty or shown < 10):
        out.write(("\r" if tty else "") + _bar(label, 1.0, time.perf_counter() - start) + "\n")
        out.flush()
    elif not quiet and tty:
        out.write("\n")
    if error:
        raise error[0]
    return result[0]
