"""Labelled clips -> one continuous performance of joint positions (no bpy here).

Each clip is a Motion (or a BVH / DeepMimic path) with an action label and an optional
source frame range. Clips are resampled to the render rate and performed one after the
other; every clip is turned about the vertical axis and moved on the floor so that it
starts where, and facing the way, the previous clip ended (yaw + floor translation; the
height is kept). The first clip starts at the origin facing -Y (Blender's front view looks
at its face). An optional crossfade blends the last ``k`` frames of a clip with the first
``k`` of the next (positions, smoothstep weights); blended frames take the label of the
clip they are closer to.

Positions are in Blender axes (Z up; BVH's Y-up ``(x, y, z)`` becomes ``(x, -z, y)``) and
metres (BVH heights 0.8-2.6 are taken as metres, 80-260 as centimetres, anything else is
scaled to a 1.7 m performer), joints first, then the end sites with a non-zero offset.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import augmg
import numpy as np

__all__ = ["Clip", "Performance", "Segment", "as_clip", "build_performance", "load_motion"]

# BVH (Y up) -> Blender (Z up): (x, y, z) -> (x, -z, y).
Y_UP_TO_Z_UP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])


@dataclass(frozen=True)
class Clip:
    """One labelled piece of mocap: a Motion or a path, and source frames [start, end)."""

    source: Any
    label: str
    frames: tuple[int, int] | None = None

    @property
    def name(self) -> str:
        if isinstance(self.source, (str, os.PathLike)):
            return Path(os.fspath(self.source)).stem
        return str(getattr(self.source, "name", "") or "motion")


def as_clip(spec: Any) -> Clip:
    """A :class:`Clip` from a Clip, ``(source, label)``, ``(source, label, (start, end))``,
    ``(source, label, start, end)`` or a dict with ``source``/``path``, ``label`` and
    optional ``start``/``end`` or ``frames``."""
    if isinstance(spec, Clip):
        return spec
    if isinstance(spec, dict):
        source = spec.get("source", spec.get("path"))
        if source is None:
            raise ValueError(f"clip {spec!r} has no 'source' or 'path'")
        frames = spec.get("frames")
        if frames is None and ("start" in spec or "end" in spec):
            frames = (spec.get("start", 0), spec.get("end", -1))
        return Clip(source, str(spec.get("label", Path(str(source)).stem)), _range(frames))
    if isinstance(spec, (tuple, list)):
        if len(spec) == 2:
            return Clip(spec[0], str(spec[1]))
        if len(spec) == 3:
            return Clip(spec[0], str(spec[1]), _range(spec[2]))
        if len(spec) == 4:
            return Clip(spec[0], str(spec[1]), _range((spec[2], spec[3])))
    raise ValueError(f"cannot read a clip from {spec!r}: use (source, label[, (start, end)])")


def _range(frames: Any) -> tuple[int, int] | None:
    if frames is None:
        return None
    start, end = frames
    return int(start), int(end)


def load_motion(source: Any) -> Any:
    """A Motion as is, or read from a ``.bvh`` file or a DeepMimic ``.txt``/``.json`` clip."""
    if not isinstance(source, (str, os.PathLike)):
        return source
    path = Path(os.fspath(source))
    if path.suffix.lower() == ".bvh":
        return augmg.load_bvh(path)
    if path.suffix.lower() in (".txt", ".json"):
        return augmg.load_deepmimic(path)
    raise ValueError(f"{path}: not a BVH (.bvh) or DeepMimic (.txt, .json) clip")


@dataclass(frozen=True)
class Segment:
    """A capsule between two points (indices into the performance's points)."""

    a: int
    b: int
    radius: float
    kind: str  # "torso", "neck", "head", "arm", "leg"


@dataclass
class Performance:
    """Joint and end-site positions of the whole performance, frame by frame."""

    positions: np.ndarray  # (F, P, 3) float64, Blender axes, metres
    point_names: list[str]
    segments: list[Segment]
    fps: float
    labels: list[str]  # one per frame
    label_segments: list[dict[str, Any]]  # {"start", "end" (exclusive), "label", "clip"}
    clips: list[dict[str, Any]] = field(default_factory=list)
    height: float = 1.7
    parents: list[int] = field(default_factory=list)  # per point, -1 for the root
    left: list[int] = field(default_factory=list)  # points next to the centre line, left
    right: list[int] = field(default_factory=list)

    @property
    def frame_count(self) -> int:
        return int(self.positions.shape[0])

    @property
    def root_track(self) -> np.ndarray:
        """Root (point 0) positions, (F, 3)."""
        return self.positions[:, 0, :]


_SIDE_TOKENS = re.compile(r"[A-Z]?[a-z]+|[A-Z]+(?![a-z])|\d+")


def _side(name: str) -> str:
    """'L', 'R' or '' from a joint name (left_hip, LeftUpLeg, LHipJoint, CC_Base_L_Thigh)."""
    low = name.lower()
    if "left" in low:
        return "L"
    if "right" in low:
        return "R"
    tokens = [
        t.lower() for part in re.split(r"[_\-.\s:]+", name) for t in _SIDE_TOKENS.findall(part)
    ]
    if "l" in tokens:
        return "L"
    if "r" in tokens:
        return "R"
    return ""


def _quat_rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate vectors v (..., 3) by unit quaternions q (..., 4) as (w, x, y, z)."""
    w = q[..., :1]
    u = q[..., 1:]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def _unit_scale(rest_height: float, height: float | None) -> float:
    if height is not None:
        return height / rest_height
    if 0.8 <= rest_height <= 2.6:
        return 1.0
    if 80.0 <= rest_height <= 260.0:
        return 0.01
    return 1.7 / rest_height


@dataclass
class _Rig:
    """Skeleton facts shared by all clips: names, parents, end sites, sides, segments."""

    names: list[str]
    parents: list[int]
    end_sites: list[tuple[int, tuple[float, float, float]]]
    left: list[int]
    right: list[int]
    segments: list[Segment]
    height: float


def _rig(motion: Any, scale: float) -> _Rig:
    names = list(motion.joint_names)
    parents = list(motion.parents)
    n = len(names)
    offsets = np.asarray(motion.offsets(), dtype=np.float64) * scale
    ends = [(j, tuple(o)) for j, o in motion.end_sites() if np.linalg.norm(o) * scale > 1e-6]
    # Rest pose (world, BVH axes, no rotations): sums of offsets.
    rest = np.zeros((n + len(ends), 3))
    for j in range(n):
        p = parents[j]
        rest[j] = offsets[j] + (rest[p] if p >= 0 else 0.0)
    for e, (j, o) in enumerate(ends):
        rest[n + e] = rest[j] + np.asarray(o) * scale
    rest = rest @ Y_UP_TO_Z_UP.T
    height = float(rest[:, 2].max() - rest[:, 2].min()) or 1.7
    sides = [_side(nm) for nm in names]
    root_z = rest[0, 2]
    # Sided joints next to the centre line (hips, shoulders); if one sits exactly on its
    # parent (a zero offset, as CMU's LHipJoint), its first child stands in.
    children: dict[int, list[int]] = {}
    for j, p in enumerate(parents):
        children.setdefault(p, []).append(j)

    def anchors(side: str) -> list[int]:
        out = []
        for j in range(n):
            if sides[j] != side or parents[j] < 0 or sides[parents[j]] == side:
                continue
            k = j
            while np.linalg.norm(offsets[k]) < 0.01 * height and children.get(k):
                k = children[k][0]
            out.append(k)
        return out

    left, right = anchors("L"), anchors("R")

    def chain_root(j: int) -> int:
        while parents[j] >= 0 and sides[parents[j]] == sides[j]:
            j = parents[j]
        return j

    # A sided chain is a leg when it leaves the centre line near the root (hips), else an
    # arm (shoulders); the rest pose may hang the arms below the hips.
    is_leg = [bool(sides[j]) and rest[chain_root(j), 2] <= root_z + 0.1 * height for j in range(n)]
    arm_roots = [chain_root(j) for j in range(n) if sides[j] and not is_leg[j]]
    shoulder_z = max((rest[j, 2] for j in arm_roots), default=rest[:, 2].max())
    segs: list[Segment] = []
    pairs = [(parents[j], j) for j in range(n) if parents[j] >= 0]
    pairs += [(j, n + e) for e, (j, _) in enumerate(ends)]
    for a, b in pairs:
        length = float(np.linalg.norm(rest[b] - rest[a]))
        if length < 0.01 * height:
            continue
        joint_b = b if b < n else ends[b - n][0]
        if sides[joint_b]:
            kind = "leg" if is_leg[joint_b] else "arm"
        elif b >= n:
            kind = "head"
        elif rest[b, 2] <= shoulder_z + 0.02 * height:
            kind = "torso"
        else:
            kind = "neck"
        radius = {"torso": 0.075, "neck": 0.04, "head": 0.062, "arm": 0.03, "leg": 0.04}[kind]
        segs.append(Segment(a, b, radius * height, kind))
    return _Rig(names, parents, ends, left, right, segs, height)


def _points(motion: Any, rig: _Rig, scale: float) -> np.ndarray:
    """Joints and end sites of every frame, (F, P, 3), Blender axes, metres."""
    pos = np.asarray(motion.world_positions(), dtype=np.float64) * scale
    if rig.end_sites:
        rot = np.asarray(motion.world_rotations(), dtype=np.float64)
        idx = [j for j, _ in rig.end_sites]
        off = np.array([o for _, o in rig.end_sites]) * scale
        ends = pos[:, idx, :] + _quat_rotate(
            rot[:, idx, :], np.broadcast_to(off, (len(pos), *off.shape))
        )
        pos = np.concatenate([pos, ends], axis=1)
    return pos @ Y_UP_TO_Z_UP.T


def _facing_yaw(frame: np.ndarray, rig: _Rig) -> float:
    """Heading (radians about +Z, 0 = +X) the performer faces in one frame: left x up from
    the sided joints, else the root's local +Z (the extra marker point, last in the frame)."""
    if rig.left and rig.right:
        lat = frame[rig.left].mean(axis=0) - frame[rig.right].mean(axis=0)
        fwd = np.array([lat[1], -lat[0]])
    else:
        fwd = (frame[-1] - frame[0])[:2]
    if np.hypot(*fwd) < 1e-9:
        return -math.pi / 2
    return math.atan2(fwd[1], fwd[0])


def _yaw_matrix(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _facing_marker(motion: Any, pts: np.ndarray) -> np.ndarray:
    """Root + its local +Z (BVH's usual forward), (F, 1, 3), for skeletons without sides."""
    q = np.asarray(motion.world_rotations(), dtype=np.float64)[:, 0]
    fwd = _quat_rotate(q, np.broadcast_to([0.0, 0.0, 1.0], (len(q), 3))) @ Y_UP_TO_Z_UP.T
    return (pts[:, 0, :] + fwd)[:, None, :]


def build_performance(
    clips: Iterable[Any],
    fps: float = augmg.WORKING_FPS,
    crossfade: int = 0,
    height: float | None = None,
) -> Performance:
    """Concatenate labelled clips into one root-aligned performance at ``fps``."""
    specs = [as_clip(c) for c in clips]
    if not specs:
        raise ValueError("no clips to perform")
    if crossfade < 0:
        raise ValueError(f"crossfade must be >= 0 frames, got {crossfade}")
    rig: _Rig | None = None
    parts: list[tuple[Clip, np.ndarray]] = []
    for spec in specs:
        motion = load_motion(spec.source)
        if spec.frames is not None:
            start, end = spec.frames
            count = motion.frame_count
            end = count if end < 0 else min(end, count)
            if not 0 <= start < end:
                raise ValueError(f"clip {spec.name}: frame range {spec.frames} is empty")
            motion = motion.slice(start, end)
        motion = motion.resample(float(fps))
        scale = _unit_scale(float(motion.rest_height()), height)
        if rig is None:
            rig = _rig(motion, scale)
        elif list(motion.joint_names) != rig.names or list(motion.parents) != rig.parents:
            raise ValueError(
                f"clip {spec.name}: skeleton differs from the first clip's; "
                "a performance uses one skeleton"
            )
        pts = _points(motion, rig, scale)
        if not (rig.left and rig.right):
            pts = np.concatenate([pts, _facing_marker(motion, pts)], axis=1)
        parts.append((spec, pts))
    assert rig is not None

    out: list[np.ndarray] = []
    labels: list[str] = []
    owner: list[int] = []
    for ci, (spec, pts) in enumerate(parts):
        if ci == 0:
            target_yaw, target_xy = -math.pi / 2, np.zeros(2)
            k = 0
        else:
            k = min(crossfade, len(out) - 1, len(pts) - 1)
            prev = out[len(out) - 1 - k] if k > 0 else None
            last = out[-1]
            if prev is None:
                # Continue one frame on from the last: its step is the velocity.
                before = out[-2] if len(out) > 1 else last
                target_xy = last[0, :2] + (last[0, :2] - before[0, :2])
                target_frame = last
            else:
                target_xy = prev[0, :2]
                target_frame = prev
            target_yaw = _facing_yaw(target_frame, rig)
        yaw0 = _facing_yaw(pts[0], rig)
        rot = _yaw_matrix(target_yaw - yaw0)
        aligned = (pts - np.array([pts[0, 0, 0], pts[0, 0, 1], 0.0])) @ rot.T
        aligned[:, :, :2] += target_xy
        if k > 0:
            base = len(out) - k
            for i in range(k):
                x = (i + 1) / (k + 1)
                w = x * x * (3.0 - 2.0 * x)
                out[base + i] = (1.0 - w) * out[base + i] + w * aligned[i]
                if i >= k / 2:
                    labels[base + i] = spec.label
                    owner[base + i] = ci
            aligned = aligned[k:]
        out.extend(aligned)
        labels.extend([spec.label] * len(aligned))
        owner.extend([ci] * len(aligned))

    label_segments: list[dict[str, Any]] = []
    for f, (lab, ci) in enumerate(zip(labels, owner, strict=True)):
        if label_segments and label_segments[-1]["clip"] == ci:
            label_segments[-1]["end"] = f + 1
        else:
            label_segments.append({"start": f, "end": f + 1, "label": lab, "clip": ci})
    clip_info = []
    for ci, (spec, pts) in enumerate(parts):
        src = spec.source
        clip_info.append(
            {
                "index": ci,
                "label": spec.label,
                "name": spec.name,
                "source": os.fspath(src) if isinstance(src, (str, os.PathLike)) else spec.name,
                "source_frames": list(spec.frames) if spec.frames else None,
                "frames": int(len(pts)),
            }
        )
    names = rig.names + [f"{rig.names[j]}_end" for j, _ in rig.end_sites]
    positions = np.asarray(out)[:, : len(names), :]
    return Performance(
        positions=positions,
        point_names=names,
        segments=rig.segments,
        fps=float(fps),
        labels=labels,
        label_segments=label_segments,
        clips=clip_info,
        height=rig.height,
        parents=rig.parents + [j for j, _ in rig.end_sites],
        left=rig.left,
        right=rig.right,
    )
