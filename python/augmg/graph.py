"""Motion graphs (Kovar, Gleicher and Pighin 2002) over labelled clips."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, Executor, wait
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np

from augmg import _args, _native
from augmg._native import AugmentCandidate, Cancelled, Motion, Progress
from augmg._saved import SavedNative
from augmg.retarget import BoneMap, Retarget

# A clip's labels: one name for the whole clip, one name per frame, or segments given as
# {"start": f, "end": f, "label": name} dicts or (start, end, label) tuples (end exclusive).
Labels = str | Sequence[str] | Sequence[Mapping[str, Any]] | Sequence[tuple[int, int, str]]
Threshold = float | str
# How walks use augmented transitions: "cost" (like two plain blends), "prefer" (free of
# transition cost) or "force" (plain edges that make an A -> B change some augmented
# transition makes are removed).
RouteUse = str
# (clip, start, end): frames of one graph clip, instead of a label, for one end of a change.
ClipFrames = tuple[int, int, int]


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


def select_transitions(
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
    candidates: Literal["all", "nearest"] = "all",
    per_window: int | None = None,
) -> tuple[list[tuple[int, int, int, int, float]], float]:
    """The transitions ``MotionGraph.build`` with the same arguments keeps before pruning,
    as (clip_a, frame_a, clip_b, frame_b, cost) of the resampled clips, and the threshold's
    value: what the nearest-window search is measured by against all pairs."""
    args = _BuildArgs.of(
        clips, labels, window, weights, pair_thresholds, min_self_gap, candidates, per_window
    )
    return _native.graph_select(
        list(clips),
        args.per_frame,
        args.window,
        threshold,
        fps,
        args.weights,
        args.pairs,
        args.gap,
        progress,
        candidates,
        args.bound,
    )


@dataclass
class _BuildArgs:
    """``MotionGraph.build``'s arguments, checked, as the native calls take them."""

    per_frame: list[list[str]]
    window: int
    weights: list[float] | None
    pairs: dict[tuple[str, str], Threshold] | None
    gap: int | None
    bound: int | None

    @classmethod
    def of(
        cls,
        clips: Sequence[Motion],
        labels: Sequence[Labels],
        window: int,
        weights: Sequence[float] | None,
        pair_thresholds: Mapping[tuple[str, str], Threshold] | None,
        min_self_gap: int | None,
        candidates: str,
        per_window: int | None,
    ) -> _BuildArgs:
        if len(clips) != len(labels):
            raise ValueError(f"{len(clips)} clips but {len(labels)} label entries")
        if candidates not in ("all", "nearest"):
            raise ValueError(f"candidates {candidates!r}: use 'all' or 'nearest'")
        return cls(
            [
                frame_labels(lab, clip.frame_count, clip.name or f"clip {i}")
                for i, (clip, lab) in enumerate(zip(clips, labels, strict=True))
            ],
            _args.count("window", window),
            None if weights is None else list(weights),
            None if pair_thresholds is None else dict(pair_thresholds),
            None if min_self_gap is None else _args.count("min_self_gap", min_self_gap),
            None if per_window is None else _args.count("per_window", per_window, 1),
        )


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
    sources: list[tuple[int, int]]
    """Per frame, the (clip, frame) of the graph's clips it plays (``clip(i)``; for a blended
    frame the pose nearer in the blend)."""


def _build_part(plan: bytes, clip: int) -> bytes:
    """One part of a split build (runs on an executor's worker)."""
    return _native.graph_build_part(plan, clip)


def _run_parts(
    executor: Executor, plan: bytes, count: int, progress: Progress | None
) -> list[bytes]:
    """The ``count`` parts of ``plan`` on ``executor``, in order; ``progress`` counts the
    finished parts and its ``cancel()`` cancels the rest (``augmg.Cancelled``)."""
    context = getattr(executor, "_mp_context", None)  # a ProcessPoolExecutor's
    if context is not None and context.get_start_method() == "fork":
        raise ValueError(
            "a process pool that forks would hang in the native thread pool: make it with "
            "mp_context=multiprocessing.get_context('spawn') (or 'forkserver')"
        )
    if progress is not None:
        progress.add_work(count)
    futures = [executor.submit(_build_part, plan, k) for k in range(count)]
    pending = set(futures)
    try:
        while pending:
            done, pending = wait(pending, timeout=0.2, return_when=FIRST_COMPLETED)
            if progress is not None:
                progress.advance(len(done))
                if progress.cancelled:
                    raise Cancelled("the graph build was cancelled")
            for f in done:
                f.result()  # a worker's error, raised here
    except BaseException:
        for f in pending:
            f.cancel()
        raise
    return [f.result() for f in futures]


def _on_one_skeleton(
    clips: Sequence[Motion], to: Motion | Literal["first"] | None, bone_map: BoneMap | None
) -> tuple[list[Motion], list[str]]:
    """The clips on one skeleton (retargeted where theirs differs) and how each was mapped."""
    clips = list(clips)
    if to is None or not clips:
        return clips, ["as is"] * len(clips)
    target = clips[0] if isinstance(to, str) and to == "first" else to
    if not isinstance(target, Motion):
        raise ValueError(f"retarget_to must be a Motion or 'first', got {to!r}")

    def key(m: Motion) -> tuple[list[str], list[int]]:
        return list(m.joint_names), list(m.parents)

    out, report = [], []
    plans: dict[tuple[tuple[str, ...], tuple[int, ...]], Retarget] = {}
    for m in clips:
        if key(m) == key(target):
            out.append(m)
            report.append("as is")
            continue
        k = (tuple(m.joint_names), tuple(m.parents))
        if k not in plans:
            plans[k] = Retarget(m, target, bone_map)
        out.append(plans[k].apply(m))
        report.append(f"retargeted ({len(m.joint_names)} joints -> {len(target.joint_names)})")
    return out, report


class MotionGraph(SavedNative):
    """A motion graph over labelled clips, pruned to its largest strongly connected
    component so that no walk dead-ends and every label stays reachable."""

    _native_class = _native.MotionGraph
    _native: _native.MotionGraph
    #: Per clip of the last build, how it came onto the graph's skeleton (empty when loaded).
    retargeted: Sequence[str] = ()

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
        retarget_to: Motion | Literal["first"] | None = None,
        bone_map: BoneMap | None = None,
        executor: Executor | None = None,
        candidates: Literal["all", "nearest"] = "all",
        per_window: int | None = None,
    ) -> MotionGraph:
        """Build from clips (one skeleton, Y up) and their labels, resampled to ``fps``.

        ``candidates``: ``"all"`` computes the distance of every frame pair (the reference,
        quadratic in the library); ``"nearest"`` computes it only near the pairs of windows a
        nearest-neighbour search over pose descriptors proposes, for libraries of hundreds of
        thousands of frames (its default threshold is ``"4%h"``; a percentile is refused: it
        needs every minimum).
        ``per_window`` keeps at most that many transitions (the cheapest) leaving each
        neighbourhood of ``window`` source frames, so that transitions grow with the library,
        not with its square (default: no bound).

        ``executor`` (any :class:`concurrent.futures.Executor`: a process pool, Dask's
        ``Client.get_executor()``, Ray's) runs the build's parts, one per clip (the candidate
        transitions whose source is that clip), wherever it sends work; the graph is the one
        the local build makes.

        ``retarget_to`` mixes skeletons: every clip whose skeleton differs from that motion's
        (``"first"``: the first clip's) is retargeted onto it (:mod:`augmg.retarget`, with
        ``bone_map``); ``retargeted`` then says per clip how it was mapped (not saved).
        Without it, clips of another skeleton are refused.

        ``threshold``: an absolute distance, a percentile string such as ``"25%"`` of the
        local-minimum distances (default ``"25%"``), or a height string such as ``"4%h"``:
        the root-mean-square joint distance after the alignment as a percentage of the first
        clip's rest height (the same on every skeleton and library size; ``summary()``'s
        ``threshold_height`` reports any threshold so). ``pair_thresholds`` overrides it
        per (source label, target label). ``progress`` reports and cancels
        (cancelling raises ``augmg.Cancelled``).
        """
        if len(clips) != len(labels):
            raise ValueError(f"{len(clips)} clips but {len(labels)} label entries")
        clips, report = _on_one_skeleton(clips, retarget_to, bone_map)
        args = _BuildArgs.of(
            clips, labels, window, weights, pair_thresholds, min_self_gap, candidates, per_window
        )
        per_frame, window, weights, pairs = args.per_frame, args.window, args.weights, args.pairs
        gap, bound = args.gap, args.bound
        if executor is None:
            native = _native.MotionGraph.build(
                list(clips),
                per_frame,
                window,
                threshold,
                fps,
                weights,
                pairs,
                gap,
                progress,
                candidates,
                bound,
            )
        elif candidates != "all":
            raise ValueError("an executor runs the all-pairs build; use candidates='all' with it")
        else:
            plan, count = _native.graph_build_plan(
                list(clips), per_frame, window, fps, weights, gap
            )
            parts = _run_parts(executor, plan, count, progress)
            native = _native.MotionGraph.from_parts(
                plan, parts, window, threshold, weights, pairs, gap, bound
            )
        graph = cls(native)
        graph.retargeted = report
        return graph

    def transitions(self) -> list[tuple[int, int, int, int, float]]:
        """(clip_a, frame_a, clip_b, frame_b, cost) per kept transition; frames index the
        graph's resampled clips (``clip(i)``) as ``distance_matrix`` does."""
        return self._native.transitions()

    def transition_quality(self) -> list[dict[str, float]]:
        """Per transition (order of ``transitions()``): distance, foot_skate (horizontal
        speed of feet in contact on the blended frames, units/s), contact_frames and
        root_velocity_jump (largest root velocity change at the blend's ends, units/s)."""
        return self._native.transition_quality()

    def walk_detailed(
        self,
        labels: Sequence[str],
        durations_s: Sequence[float],
        seed: int = 0,
        foot_lock: bool = True,
        *,
        augmented: RouteUse = "cost",
        **costs: float,
    ) -> Walk:
        """The cheapest walk playing ``labels`` for ``durations_s`` seconds each, in order.

        ``costs``: ``mismatch_cost`` (per frame off the requested label, default 1) and
        ``transition_cost`` (of the dearest plain transition, default 0.5). ``augmented``
        (see ``RouteUse``) says how augmented transitions compete; their frames carry A's
        label up to the reference pose and B's from it on. ``foot_lock``: feet in contact in
        both poses of a blend stay planted (two-bone IK on the legs, held at once, eased out); only
        leg rotations change, on blended frames and at most 7 frames after each
        blend.
        """
        if len(labels) != len(durations_s):
            raise ValueError(f"{len(labels)} labels but {len(durations_s)} durations")
        segments = list(zip(labels, map(float, durations_s), strict=True))
        d = self._native.walk(segments, seed, augmented=augmented, foot_lock=foot_lock, **costs)
        return Walk(
            d["motion"], d["labels"], d["segments"], d["blend_starts"], d["cost"], d["sources"]
        )

    def transition_clip(self, index: int, lead: int = 10) -> tuple[Motion, int]:
        """Plain transition ``index`` (order of ``transitions()``) with ``lead`` frames of
        its source before and of its target after: (motion, frame where the blend starts)."""
        return self._native.transition_clip(index, lead)

    def cheapest_transition(self, from_label: str, to_label: str) -> int | None:
        """Index of the cheapest kept plain transition from ``from_label`` to ``to_label``
        (labels at its distance entry), or None."""
        return self._native.cheapest_transition(from_label, to_label)

    # --- AugMG: two-part transitions A -> w -> B (thesis §5.2.4-5.2.5) ---------------------

    def _offsets(self, max_offset_s: float | tuple[float, float]) -> tuple[int, int]:
        enter, leave = max_offset_s if isinstance(max_offset_s, tuple) else (max_offset_s,) * 2
        if min(enter, leave) < 0:
            raise ValueError(f"max_offset_s must be non-negative, got {max_offset_s}")
        return round(enter * self.fps), round(leave * self.fps)

    def augment_candidates(
        self,
        kp: Any,
        from_label: str,
        to_label: str,
        viewpoint: str | None = None,
        camera: Any = None,
        candidates: int = 10,
        max_offset_s: float | tuple[float, float] = 0.5,
        responsiveness: float = 0.5,
        match_weight: float = 2.0,
        *,
        mapping: Mapping[str, str] | None = None,
        length_weight: float = 0.25,
        from_frames: ClipFrames | None = None,
        to_frames: ClipFrames | None = None,
        context: Sequence[tuple[float, Any]] | None = None,
    ) -> list[AugmentCandidate]:
        """Candidate augmented transitions for the 2D pose ``kp`` of an annotated transition
        frame (a :class:`~augmg.Keypoints` or ``{name: (x, y)}``), cheapest first.

        The ``candidates`` best ``match_pose`` frames of the graph's clips (any clip or label;
        ``camera`` 3x4, ``viewpoint``, or the camera search when both are None; ``context``
        the poses of neighbouring video frames as ``[(seconds, keypoints)]``, see
        :func:`augmg.match_pose`) are the reference points w_z. Each is scored by the
        enhanced distance

            D(A_i -> w_z0) + D(w_z2 -> B_j) + responsiveness * tau * (x + y) / fps
            + match_weight * tau * match_cost

        with z0 = z - x, z2 = z + y, 0 <= x, y <= ``max_offset_s`` (one value, or (enter,
        leave)) in frames, D the graph's windowed distance (the first blend ends on w_z0, the
        second starts on w_z2), i over ``from_label`` frames and j over ``to_label`` frames on
        the graph, and tau the graph's transition threshold. ``from_frames`` / ``to_frames``
        (clip, start, end) replace a label by frames of one clip.
        """
        from augmg.pose import _as_keypoints, _context_poses

        k = _as_keypoints(kp)
        enter, leave = self._offsets(max_offset_s)
        cam = None if camera is None else np.ascontiguousarray(np.asarray(camera, dtype=np.float64))
        return self._native.augment_candidates(
            k.names,
            k.xy,
            k.scores,
            from_label,
            to_label,
            viewpoint,
            cam,
            int(candidates),
            enter,
            leave,
            float(responsiveness),
            float(match_weight),
            k.format,
            k.z,
            dict(mapping) if mapping else None,
            float(length_weight),
            from_frames,
            to_frames,
            _context_poses(context),
        )

    def enhanced_candidates(
        self,
        references: Sequence[tuple[int, int, float]],
        from_label: str,
        to_label: str,
        max_offset_s: float | tuple[float, float] = 0.5,
        responsiveness: float = 0.5,
        match_weight: float = 2.0,
        *,
        from_frames: ClipFrames | None = None,
        to_frames: ClipFrames | None = None,
    ) -> list[AugmentCandidate]:
        """``augment_candidates`` for given reference frames ``[(clip, frame, match_cost)]``
        (e.g. from ``augmg.match_pose`` on ``[graph.clip(i) ...]``)."""
        enter, leave = self._offsets(max_offset_s)
        refs = [(int(c), int(f), float(m)) for c, f, m in references]
        return self._native.enhanced_candidates(
            refs,
            from_label,
            to_label,
            enter,
            leave,
            float(responsiveness),
            float(match_weight),
            from_frames,
            to_frames,
        )

    def add_augmented(self, candidate: AugmentCandidate) -> int:
        """Adds a candidate to this graph (in place) as an augmented transition: an edge
        from A's departure to B's arrival that walks can take. Returns its id."""
        return self._native.add_augmented(candidate)

    def augmented(self) -> list[AugmentCandidate]:
        """The augmented transitions (with ``id`` set), in the order added."""
        return self._native.augmented()

    def discard_augmented(self, id: int) -> None:
        """Removes augmented transition ``id``; the plain graph is as before it was added."""
        self._native.discard_augmented(id)

    def augmented_clip(self, id: int, lead: int = 10) -> tuple[Motion, int]:
        """Augmented transition ``id`` with ``lead`` frames of A before and of B after:
        (motion, frame where its first blend starts)."""
        return self._native.augmented_clip(id, lead)

    def candidate_clip(self, candidate: AugmentCandidate, lead: int = 10) -> tuple[Motion, int]:
        """``augmented_clip`` for a candidate that need not be added (preview)."""
        return self._native.candidate_clip(candidate, lead)

    def candidate_quality(self, candidate: AugmentCandidate) -> dict[str, float]:
        """``transition_quality`` keys for a candidate: distance (its enhanced total),
        foot_skate and contact_frames over all its frames, root_velocity_jump at its ends."""
        return self._native.candidate_quality(candidate)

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
        d = self._native.random_walk(seconds, seed, foot_lock)
        return Walk(
            d["motion"], d["labels"], d["segments"], d["blend_starts"], d["cost"], d["sources"]
        )

    def save_png(self, path: str | os.PathLike[str], walk: Walk | None = None) -> Path:
        """The graph as a picture (:func:`augmg.pictures.graph_png`): each clip a row of
        frames coloured by label, the transitions as arcs, ``walk``'s path drawn over them."""
        from augmg.pictures import graph_png

        clips = [(name, self.clip_labels(i)) for i, name in enumerate(self.clip_names)]
        arcs = [(a, fa, b, fb) for a, fa, b, fb, _ in self.transitions()]
        title = f"motion graph: {len(clips)} clips, {len(arcs)} transitions"
        if walk is not None:
            title += f", a {walk.motion.frame_count / self.fps:.0f} s walk"
        return graph_png(path, clips, arcs, walk.sources if walk else (), title=title)

    def summary(self) -> dict[str, Any]:
        """Counts before and after pruning (``nodes_before`` ...), the threshold and dropped
        labels; ``nodes``, ``edges`` and ``components`` count the graph walks use, with the
        ``augmented`` transitions accepted so far."""
        return self._native.summary()

    def histogram(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(bin edges, counts of all distances, counts of local minima), log-spaced bins."""
        edges, all_counts, minima = self._native.histogram()
        return np.asarray(edges), np.asarray(all_counts), np.asarray(minima)

    @property
    def labels(self) -> list[str]:
        return self._native.labels

    @property
    def clip_names(self) -> list[str]:
        return self._native.clip_names

    @property
    def fps(self) -> float:
        return self._native.fps

    @property
    def window(self) -> int:
        return self._native.window

    @property
    def weights(self) -> list[float]:
        """Per-joint weights of the distance."""
        return self._native.weights

    def clip(self, index: int) -> Motion:
        """Clip ``index`` as resampled into the graph."""
        return self._native.clip(index)

    def clip_labels(self, index: int) -> list[str]:
        """Per-frame labels of clip ``index`` in the graph."""
        return self._native.clip_labels(index)

    def to_dot(self) -> str:
        """Graphviz DOT text of the pruned graph."""
        return self._native.to_dot()
