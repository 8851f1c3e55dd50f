"""Per-frame action labels: run lengths, segments and transition counts.

- :func:`segments` / :func:`expand`: run-length encoding ``[(label, frames), ...]`` and back.
- :func:`spans` / :func:`spans_to_frames`: segments as ``{"start", "end", "label"}`` dicts
  (end exclusive), the form label files and :meth:`Recognition.segments` use, and back.
- :func:`count_transitions`: the counted label changes as a row-normalised matrix.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

__all__ = [
    "checked_sequences",
    "count_transitions",
    "expand",
    "segments",
    "spans",
    "spans_to_frames",
]

LabelSequences = Iterable[Sequence[str]]


def checked_sequences(label_sequences: Any, what: str = "label_sequences") -> list[list[str]]:
    """``label_sequences`` as lists of str; ``TypeError`` for one str or a non-str label."""
    if isinstance(label_sequences, str):
        raise TypeError(f"{what} must be sequences of action names, not one str")
    out: list[list[str]] = []
    for k, seq in enumerate(label_sequences):
        if isinstance(seq, str):
            raise TypeError(
                f"{what}[{k}] is a str; pass a list of sequences, e.g. [['jab', 'jab', 'kick']]"
            )
        labels = list(seq)
        for t, x in enumerate(labels):
            if not isinstance(x, str):
                raise TypeError(f"{what}[{k}][{t}] is {type(x).__name__}, not str")
        out.append([str(x) for x in labels])
    return out


def segments(labels: Sequence[str]) -> list[tuple[str, int]]:
    """Run-length encode per-frame labels: ``[(label, frames), ...]``."""
    out: list[tuple[str, int]] = []
    for x in labels:
        if out and out[-1][0] == x:
            out[-1] = (x, out[-1][1] + 1)
        else:
            out.append((x, 1))
    return out


def expand(segs: Iterable[tuple[str, int]]) -> list[str]:
    """Per-frame labels from ``[(label, frames), ...]``."""
    return [label for label, frames in segs for _ in range(int(frames))]


def spans(labels: Sequence[str]) -> list[dict[str, Any]]:
    """Per-frame labels as segments ``{"start", "end", "label"}`` (end exclusive)."""
    out: list[dict[str, Any]] = []
    start = 0
    for label, n in segments(labels):
        out.append({"start": start, "end": start + n, "label": label})
        start += n
    return out


def spans_to_frames(spans: Sequence[Mapping[str, Any]], frames: int) -> list[str | None]:
    """Per-frame labels (``None`` = unlabelled) of ``frames`` frames from segments
    ``{"start", "end", "label"}`` (end exclusive; later segments win; past the end is cut)."""
    out: list[str | None] = [None] * frames
    for k, s in enumerate(spans):
        try:
            start, end, label = int(s["start"]), int(s["end"]), str(s["label"])
        except (KeyError, TypeError, ValueError) as e:
            raise ValueError(f"segment {k}: needs integer start, end and a label ({e})") from e
        if not 0 <= start <= end:
            raise ValueError(f"segment {k}: start {start} and end {end} (end exclusive)")
        for f in range(start, min(end, frames)):
            out[f] = label
    return out


def count_transitions(
    label_sequences: LabelSequences, labels: Sequence[str] | None = None
) -> np.ndarray:
    """The naive estimate: counted label changes, rows normalised (zero rows stay zero).

    ``labels`` fixes the matrix order (default: sorted names in the data).
    """
    seqs = checked_sequences(label_sequences)
    names = list(labels) if labels is not None else sorted({x for s in seqs for x in s})
    index = {x: i for i, x in enumerate(names)}
    counts = np.zeros((len(names), len(names)))
    for s in seqs:
        for a, b in zip(s, s[1:], strict=False):
            if a != b:
                counts[index[a], index[b]] += 1
    sums = counts.sum(axis=1, keepdims=True)
    return np.divide(counts, sums, out=np.zeros_like(counts), where=sums > 0)
