"""Motion graphs (Kovar, Gleicher and Pighin 2002) over labelled clips."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from augmg import _native
from augmg._native import Motion, Progress

# A clip's labels: one name for the whole clip, one name per frame, or segments given as
# {"start": f, "end": f, "label": name} dicts or (start, end, label) tuples (end exclusive).
Labels = str | Sequence[str] | Sequence[Mapping[str, Any]] | Sequence[tuple[int, int, str]]
Threshold = float | str


def distance_matrix(
    a: Motion, b: Motion, window: int = 10, weights: Sequence[float] | None = None
) -> np.ndarray:
    """Kovar's windowed point-cloud distance for every frame pair of two small clips.

    Entry (i, j) compares frames i-k+1..i of ``a`` with frames j..j+k-1 of ``b`` after the
    rotation about the vertical (Y) axis and the floor translation that fit them best;
    +inf where a window does not fit. ``weights`` holds one value per joint (default:
    hips and spine heavier than hands). Inputs over 5000 x 5000 frames are refused.
    """
    return _native.distance_matrix(a, b, window, None if weights is None else list(weights))


def frame_labels(labels: Labels, frames: int, clip: str = "clip") -> list[str]:
    """Expand a clip's labels (see ``Labels``) to one name per frame."""
    if isinstance(labels, str):
        return [labels] * frames
    items = list(labels)
    if all(isinstance(x, str) for x in items):
        if len(items) != frames:
            raise ValueError(f"{clip}: {len(items)} frame labels for {frames} frames")
        return [str(x) for x in items]
    out: list[str | None] = [None] * frames
    for seg in items:
        if isinstance(seg, Mapping):
            start, end, label = int(seg["start"]), int(seg["end"]), str(seg["label"])
        else:
            start, end, label = int(seg[0]), int(seg[1]), str(seg[2])
        if not 0 <= start < end <= frames:
            raise ValueError(f"{clip}: segment {start}..{end} ({label!r}) outside 0..{frames}")
        out[start:end] = [label] * (end - start)
    missing = [i for i, x in enumerate(out) if x is None]
    if missing:
        raise ValueError(f"{clip}: frames {missing[0]}..{missing[-1]} have no label")
    return [x for x in out if x is not None]


@dataclass(frozen=True)
class Walk:
    """A generated motion, its per-frame labels and labelled segments (start, end exclusive)."""

    motion: Motion
    labels: list[str]
    segments: list[tuple[str, int, int]]
    blend_starts: list[int]
    cost: float


class MotionGraph:
    """A motion graph over labelled clips, pruned to its largest strongly connected
    component so that no walk dead-ends and every label stays reachable."""

    def __init__(self, native: _native.MotionGraph) -> None:
        self._g = native

    @classmethod
    def build(
        cls,
        clips: Sequence[Motion],
        labels: Sequence[Labels],
        window: int = 10,
        threshold: Threshold | None = None,
        fps: float = 30.0,
        *,
        weights: Sequence[float] | None = None,
        pair_thresholds: Mapping[tuple[str, str], Threshold] | None = None,
        min_self_gap: int | None = None,
        progress: Progress | None = None,
    ) -> MotionGraph:
        """Build from clips (one skeleton, Y up) and their labels, resampled to ``fps``.

        ``threshold``: an absolute distance, or a percentile string such as ``"25%"`` of
        the local-minimum distances (default ``"25%"``). ``pair_thresholds`` overrides it
        per (source label, target label). ``progress`` reports and cancels
        (cancelling raises ``augmg.Cancelled``).
        """
        if len(clips) != len(labels):
            raise ValueError(f"{len(clips)} clips but {len(labels)} label entries")
        per_frame = [
            frame_labels(lab, clip.frame_count, clip.name or f"clip {i}")
            for i, (clip, lab) in enumerate(zip(clips, labels, strict=True))
        ]
        native = _native.MotionGraph.build(
            list(clips),
            per_frame,
            window,
            threshold,
            fps,
            None if weights is None else list(weights),
            None if pair_thresholds is None else dict(pair_thresholds),
            min_self_gap,
            progress,
        )
        return cls(native)

    def transitions(self) -> list[tuple[int, int, int, int, float]]:
        """(clip_a, frame_a, clip_b, frame_b, cost) per kept transition; frames index the
        graph's resampled clips (``clip(i)``) as ``distance_matrix`` does."""
        return self._g.transitions()

    def transition_quality(self) -> list[dict[str, float]]:
        """Per transition (order of ``transitions()``): distance, foot_skate (horizontal
        speed of feet in contact on the blended frames, units/s), contact_frames and
        root_velocity_jump (largest root velocity change at the blend's ends, units/s)."""
        return self._g.transition_quality()

    def walk_detailed(
        self,
        labels: Sequence[str],
        durations_s: Sequence[float],
        seed: int = 0,
        foot_lock: bool = True,
        **costs: float,
    ) -> Walk:
        """The cheapest walk playing ``labels`` for ``durations_s`` seconds each, in order.

        ``foot_lock``: feet in contact in both poses of a blend stay planted (two-bone IK
        on the legs, eased in and out); only leg rotations change, on blended frames and
        at most ``window + 4`` frames after each blend.
        """
        if len(labels) != len(durations_s):
            raise ValueError(f"{len(labels)} labels but {len(durations_s)} durations")
        segments = list(zip(labels, map(float, durations_s), strict=True))
        d = self._g.walk(segments, seed, foot_lock=foot_lock, **costs)
        return Walk(d["motion"], d["labels"], d["segments"], d["blend_starts"], d["cost"])

    def walk(
        self,
        labels: Sequence[str],
        durations_s: Sequence[float],
        seed: int = 0,
        foot_lock: bool = True,
    ) -> Motion:
        """``walk_detailed(...).motion``."""
        return self.walk_detailed(labels, durations_s, seed, foot_lock).motion

    def random_walk(self, seconds: float, seed: int = 0, foot_lock: bool = True) -> Walk:
        """A seeded random walk through the graph (``foot_lock`` as in ``walk_detailed``)."""
        d = self._g.random_walk(seconds, seed, foot_lock)
        return Walk(d["motion"], d["labels"], d["segments"], d["blend_starts"], d["cost"])

    def summary(self) -> dict[str, Any]:
        """Node, edge, transition and component counts before and after pruning."""
        return self._g.summary()

    def histogram(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(bin edges, counts of all distances, counts of local minima), log-spaced bins."""
        edges, all_counts, minima = self._g.histogram()
        return np.asarray(edges), np.asarray(all_counts), np.asarray(minima)

    @property
    def labels(self) -> list[str]:
        return self._g.labels

    @property
    def clip_names(self) -> list[str]:
        return self._g.clip_names

    @property
    def fps(self) -> float:
        return self._g.fps

    @property
    def window(self) -> int:
        return self._g.window

    @property
    def weights(self) -> list[float]:
        """Per-joint weights of the distance."""
        return self._g.weights

    def clip(self, index: int) -> Motion:
        """Clip ``index`` as resampled into the graph."""
        return self._g.clip(index)

    def clip_labels(self, index: int) -> list[str]:
        """Per-frame labels of clip ``index`` in the graph."""
        return self._g.clip_labels(index)

    def to_dot(self) -> str:
        """Graphviz DOT text of the pruned graph."""
        return self._g.to_dot()

    def save(self, path: str | os.PathLike[str]) -> None:
        """Save (clips included) in a versioned binary format."""
        self._g.save(os.fspath(path))

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> MotionGraph:
        """Load a graph written by ``save``."""
        return cls(_native.MotionGraph.load(os.fspath(path)))
