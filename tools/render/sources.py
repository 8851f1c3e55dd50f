"""Labelled action libraries per mocap source of the shared data (numpy + augmg, no bpy).

``SOURCES[source][action]`` lists ``(file, frames)`` clips: a file under ``<data>/mocap`` and a
source frame range ``[start, end)`` (``None``: the whole file). The action names are the demo's
(``tools.render.dataset.DEFAULT_ACTIONS``: walk, run, jump, punch, kick, spinkick) where a
source has that action; a source lists only the actions it really shows.
:func:`load_source_library` turns a source into ``{action: [Motion, ...]}`` for
``dataset.render_performance``. A performance uses one skeleton, so one source per take; the
cmu_iclone files come in two skeleton variants and are brought onto one (see
:func:`reroot`). :func:`write_clip_sheet` draws a clip's poses as stick figures to check a range
by eye.

How the ranges were found (figures from the files, root = hips):

- cmu_iclone (60 fps): the walks and the run are whole files (root speed 1.2-1.9 m/s in the
  walks, 2.7-3.3 m/s in 002_03); 007_03 and 007_04 start at frame 1 (frame 0 is a T-pose ~2 m
  from the motion). 002_04 jump: the feet leave the floor (both > 8 cm above their resting
  height) over frames 54-89; the clip runs from the crouch onset before take-off (the hips back
  within 1 cm of standing height, going backwards from the crouch's lowest point, frame 14) to
  the recovery after landing (hips within 2 cm of standing, frame 121); the rest of the file is
  balancing on one leg. 002_05 punch/strike: guard up from frame ~40 (hands 0.3 m above the
  hips), right-hand strikes at 2-2.9 m/s every ~0.7 s until frame ~780, then crouch and guard
  down (~860); cut into four clips at right-hand speed minima (frames 42, 222, 396, 606, 744).
- cmu_cgspeed 01_01 (120 fps, frame 0 a reference pose): ten forward jumps (0.34-0.42 s in the
  air, feet 0.24-0.35 m up, 0.7-1.3 m forward each), ranges found by the same crouch-onset /
  recovery rule as 002_04; jumps 2 and 3 follow each other without the hips standing up in
  between and are split at the hips' highest point between them (frame 528). The turn-arounds
  between the jumps (frames ~890-1220 and ~1950-2110) are shuffling steps, not a walk, and the
  file has no other shared action; 01_03 (climb, hang, swing) shares none.
- assimp Boxing_Toes (100 fps): guard up by frame ~100; punches (wrist speed peaks 3-7.7 m/s)
  with footwork from frame ~300 to ~1460, cut at hand-speed lows into four clips. After
  that the hands slow down (footwork, then a fall at ~2300, lying, getting up ~2780-2990). No
  kicks: no foot rises more than 0.26 m above the floor anywhere in the file; no clean walk.
- deepmimic: the demo's clips (``DEFAULT_ACTIONS``), whole, from the shared JSON originals.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import augmg
import numpy as np

from .performance import Y_UP_TO_Z_UP

__all__ = ["SOURCES", "data_root", "load_source_library", "reroot", "write_clip_sheet"]

Range = tuple[int, int] | None

_DM = "deepmimic/json/"
_IC = "cmu_iclone/"
_CG = "cmu_cgspeed/01_01.bvh"
_BOX = "assimp/Boxing_Toes.bvh"

SOURCES: dict[str, dict[str, list[tuple[str, Range]]]] = {
    "deepmimic": {
        "walk": [(_DM + "humanoid3d_walk.txt", None), (_DM + "walker/0walk_forward.txt", None)],
        "run": [(_DM + "humanoid3d_run.txt", None)],
        "jump": [(_DM + "humanoid3d_jump.txt", None)],
        "punch": [(_DM + "humanoid3d_punch.txt", None)],
        "kick": [(_DM + "humanoid3d_kick.txt", None)],
        "spinkick": [(_DM + "humanoid3d_spinkick.txt", None)],
    },
    "cmu_iclone": {
        "walk": [
            (_IC + "002_01.bvh", None),
            (_IC + "002_02.bvh", None),
            (_IC + "007_01.bvh", None),
            (_IC + "007_02.bvh", None),
            (_IC + "007_03.bvh", (1, 208)),
            (_IC + "007_04.bvh", (1, 225)),
        ],
        "run": [(_IC + "002_03.bvh", None)],
        "jump": [(_IC + "002_04.bvh", (14, 121))],
        "punch": [
            (_IC + "002_05.bvh", (42, 222)),
            (_IC + "002_05.bvh", (222, 396)),
            (_IC + "002_05.bvh", (396, 606)),
            (_IC + "002_05.bvh", (606, 744)),
        ],
    },
    "cmu_cgspeed": {
        "jump": [
            (_CG, r)
            for r in (
                (155, 307),
                (351, 528),
                (528, 681),
                (714, 884),
                (1226, 1363),
                (1474, 1623),
                (1707, 1855),
                (2148, 2289),
                (2389, 2509),
                (2577, 2712),
            )
        ],
    },
    "assimp": {
        "punch": [(_BOX, r) for r in ((300, 600), (600, 880), (880, 1060), (1150, 1460))],
    },
}


def data_root() -> Path:
    """The shared data: env ``AUGMG_DATA``, else ``../shared/data`` from the repository root."""
    repo = Path(__file__).resolve().parents[2]
    return Path(os.environ.get("AUGMG_DATA", repo / ".." / "shared" / "data"))


def reroot(motion: Any) -> Any:
    """The motion without its root joint: the root's first child becomes the root, carrying
    its world translation and rotation (cmu_iclone's ``RL_BoneRoot`` files onto the
    ``CC_Base_Hip``-rooted skeleton of the others)."""
    parents = list(motion.parents)
    if parents.count(0) != 1 or parents[0] != -1:
        raise ValueError(f"{motion.name}: the root has {parents.count(0)} children, not one")
    child = parents.index(0)
    if child != 1:
        raise ValueError(f"{motion.name}: the root's child is joint {child}, not joint 1")
    trans = np.array(motion.local_translations(), dtype=np.float64)[:, 1:]
    rots = np.array(motion.local_rotations(), dtype=np.float64)[:, 1:]
    trans[:, 0] = np.asarray(motion.world_positions(), dtype=np.float64)[:, 1]
    rots[:, 0] = np.asarray(motion.world_rotations(), dtype=np.float64)[:, 1]
    offsets = np.array(motion.offsets(), dtype=np.float64)[1:]
    return augmg.Motion.from_arrays(
        list(motion.joint_names)[1:],
        [-1] + [p - 1 for p in parents[2:]],
        offsets,
        trans,
        rots,
        float(motion.fps),
        name=motion.name,
        end_sites=[(j - 1, tuple(o)) for j, o in motion.end_sites()],
    )


def _load(path: Path, mocap: Path) -> Any:
    if path.suffix.lower() == ".bvh":
        motion = augmg.load_bvh(path)
        if path.parent.name == "cmu_iclone" and motion.joint_names[0] == "RL_BoneRoot":
            motion = reroot(motion)
        return motion
    return augmg.load_deepmimic(path, mocap / "deepmimic" / "humanoid.urdf")


def load_source_library(
    source: str,
    root: str | os.PathLike[str] | None = None,
    sources: Mapping[str, Mapping[str, Sequence[tuple[str, Range]]]] = SOURCES,
) -> dict[str, list[Any]]:
    """``{action: [Motion, ...]}`` of one source (the clips of ``sources[source]``, sliced to
    their ranges), on one skeleton; ``root`` is the shared data folder (default
    :func:`data_root`)."""
    if source not in sources:
        raise ValueError(f"unknown mocap source {source!r}; choose one of {', '.join(sources)}")
    mocap = Path(root if root is not None else data_root()) / "mocap"
    loaded: dict[str, Any] = {}
    out: dict[str, list[Any]] = {}
    skeleton: tuple[list[str], list[int]] | None = None
    for action, clips in sources[source].items():
        for file, frames in clips:
            if file not in loaded:
                loaded[file] = _load(mocap / file, mocap)
            motion = loaded[file]
            shape = (list(motion.joint_names), list(motion.parents))
            if skeleton is None:
                skeleton = shape
            elif shape != skeleton:
                raise ValueError(f"{source}: {file} has another skeleton than the source's first")
            if frames is not None:
                start, end = frames
                if not 0 <= start < end <= motion.frame_count:
                    raise ValueError(
                        f"{file}: range {frames} is outside its {motion.frame_count} frames"
                    )
                motion = motion.slice(start, end)
            out.setdefault(action, []).append(motion)
    return out


def write_clip_sheet(
    motion: Any, path: str | os.PathLike[str], columns: int = 8, cell: int = 96
) -> Path:
    """``columns`` evenly spaced poses of ``motion`` side by side as white stick figures seen
    from the side (along the horizontal axis the root travels less on; one scale for all, each
    pose centred on its root, the floor a grey line)."""
    from augmg.images import write_png

    pos = np.asarray(motion.world_positions(), dtype=np.float64) @ Y_UP_TO_Z_UP.T
    parents = list(motion.parents)
    picks = np.linspace(0, len(pos) - 1, columns).round().astype(int)
    height = max(float(pos[..., 2].max() - min(pos[..., 2].min(), 0.0)), 1e-9)
    scale = 0.85 * cell / height
    img = np.zeros((cell, cell * columns, 3), dtype=np.uint8)
    floor = int(cell - 0.08 * cell)
    img[floor, :] = 90
    axis = int(np.argmax(np.ptp(pos[:, 0, :2], axis=0)))
    for c, f in enumerate(picks):
        x = (c + 0.5) * cell + (pos[f, :, axis] - pos[f, 0, axis]) * scale
        y = floor - pos[f, :, 2] * scale
        for j, parent in enumerate(parents):
            if parent < 0:
                continue
            for t in np.linspace(0.0, 1.0, 24):
                xi = int(round(x[parent] + t * (x[j] - x[parent])))
                yi = int(round(y[parent] + t * (y[j] - y[parent])))
                if 0 <= yi < cell and c * cell <= xi < (c + 1) * cell:
                    img[yi, xi] = 255
    return write_png(path, img)
