"""Silencing what C code prints (Blender's renderer and importers write to the file
descriptors, not to ``sys.stdout``)."""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Iterator


@contextlib.contextmanager
def quiet(fds: tuple[int, ...] = (1, 2)) -> Iterator[None]:
    """Points the file descriptors ``fds`` (default stdout and stderr) at /dev/null while the
    block runs."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(fd) for fd in fds]
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        for fd in fds:
            os.dup2(devnull, fd)
        yield
    finally:
        sys.stdout.flush()
        sys.stderr.flush()
        for fd, copy in zip(fds, saved, strict=True):
            os.dup2(copy, fd)
        for fd in (*saved, devnull):
            os.close(fd)
