"""Labelled still pictures for 2D -> 3D pose matching: one mocap pose per picture, with the
frames either side, a drawn performer, stage and camera, and the exact answers.

A picture set is the matching test of ``bench/pose_matching.py``. Each sample takes one pose
(``frame`` at 30 fps) of a clip of one shared mocap source (``tools.render.sources``), plays
``CONTEXT`` frames either side of it and renders those frames (640x480 PNG, Workbench) with a
:class:`~tools.render.looks.Variation` of its own seed: body shape, clothes, face or a faceless
head, floor, background, light, sensor effects, and a still camera at any azimuth, 0-30 degrees
up, lens 24-85 mm, the performer 20-85% of the height (96-408 px). Stored per sample, beside
the frames:

- ``camera``: the 3x4 projection of the centre frame in the *clip's* world coordinates (the
  render's camera composed with the similarity that placed the clip and the body's rescaling),
  what :func:`augmg.match_pose` takes as ``camera``;
- ``joints``: the exact pixel positions of the body-model joints (:data:`augmg.BODY_JOINTS`
  order, the drawn body's proportions) in every frame, for the network's own error;
- ``plate``: the centre frame's stage without the performer (same effects, another noise
  draw), the background a still camera's video gives a tracker;
- ``viewpoint``: the class of the camera's direction relative to the performer's facing
  (``front`` within 45 degrees of the face, ``left`` when it sees the left side) and that
  relative ``yaw_deg``; ``face``: whether the head has a face.

Splits use disjoint clips (even and odd clip numbers of each source) and seeds: ``dev`` is for
choosing settings, ``blind`` is scored once. Needs bpy (``render_pictures``); the planning and
the library need only numpy and augmg.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from augmg.pose import body_positions, viewpoint_of_yaw

from .camera import place_varied_camera
from .looks import apply_effects, draw_variation, shape_performance
from .performance import build_performance
from .sources import SOURCES, load_source_library

__all__ = [
    "CONTEXT",
    "MATCH_FPS",
    "PICTURE_SIZE",
    "PictureSample",
    "load_pictures",
    "match_library",
    "plan_pictures",
    "render_pictures",
]

#: Frames rendered either side of the pose (at ``MATCH_FPS``).
CONTEXT = 3
#: Rate of the matching library and of the rendered frames.
MATCH_FPS = 30.0
PICTURE_SIZE = (640, 480)
_SPLIT_SEED = {"dev": 14_000, "blind": 14_700}
_SPLIT_PARITY = {"dev": 0, "blind": 1}
#: Bumped when a record's contents change: older records are rendered again.
_VERSION = 2


@dataclass(frozen=True)
class PictureSample:
    """The recipe of one sample: which pose and which drawn world."""

    name: str
    split: str
    source: str
    clip: int  # index into match_library(source)
    frame: int  # at MATCH_FPS
    seed: int  # draw_variation seed
    azimuth_deg: float
    height_fraction: float


def match_library(source: str, root: str | os.PathLike[str] | None = None) -> list[Any]:
    """Every clip of a mocap source (all actions, in ``SOURCES`` order) at ``MATCH_FPS``."""
    lib = load_source_library(source, root)
    return [m.resample(MATCH_FPS) for action in SOURCES[source] for m in lib[action]]


def plan_pictures(
    split: str, count: int, root: str | os.PathLike[str] | None = None
) -> list[PictureSample]:
    """``count`` samples of a split, the sources taken in turn; clips of the split's parity."""
    if split not in _SPLIT_SEED:
        raise ValueError(f"split must be dev or blind, got {split!r}")
    rng = np.random.default_rng(_SPLIT_SEED[split])
    sources = list(SOURCES)
    lengths = {s: [m.frame_count for m in match_library(s, root)] for s in sources}
    out = []
    for i in range(count):
        source = sources[i % len(sources)]
        clips = [c for c in range(len(lengths[source])) if c % 2 == _SPLIT_PARITY[split]]
        if not clips:  # a source of one clip lends it to both splits' poses
            clips = [0]
        clip = int(clips[int(rng.integers(len(clips)))])
        frame = int(rng.integers(CONTEXT, lengths[source][clip] - CONTEXT))
        out.append(
            PictureSample(
                name=f"{split}_{i:03d}",
                split=split,
                source=source,
                clip=clip,
                frame=frame,
                seed=int(rng.integers(2**31)),
                azimuth_deg=float(rng.uniform(0.0, 360.0)),
                height_fraction=float(rng.uniform(0.2, 0.85)),
            )
        )
    return out


def _similarity(src: np.ndarray, dst: np.ndarray) -> np.ndarray:
    """4x4 ``[sR | t]`` best mapping points ``src`` (N, 3) onto ``dst`` (Umeyama)."""
    ms, md = src.mean(0), dst.mean(0)
    a, b = src - ms, dst - md
    u, d, vt = np.linalg.svd(b.T @ a / len(src))
    e = np.eye(3)
    e[2, 2] = np.sign(np.linalg.det(u @ vt))
    r = u @ e @ vt
    s = float((d * np.diag(e)).sum() / (a**2).sum(axis=1).mean())
    m = np.eye(4)
    m[:3, :3] = s * r
    m[:3, 3] = md - s * r @ ms
    return m


def _carry(body: np.ndarray, points: np.ndarray, shaped: np.ndarray, name: str) -> np.ndarray:
    """The body joints (F, J, 3) of a performance as the drawn (``shaped``) body places them:
    each joint is a performance point, or a point on the line through two of them (a neck
    between the shoulders), found in ``points`` and carried over at the same place."""
    out = np.empty((body.shape[0], body.shape[1], 3))
    tol = 1e-6 * float(np.ptp(points[..., 2]) or 1.0)
    for j in range(body.shape[1]):
        target = body[:, j]
        gap = np.linalg.norm(points - target[:, None], axis=-1).max(0)
        if gap.min() <= tol:
            out[:, j] = shaped[:, int(gap.argmin())]
            continue
        best = None
        for a in range(points.shape[1]):
            for b in range(a + 1, points.shape[1]):
                d = (points[:, b] - points[:, a]).reshape(-1)
                if d @ d < 1e-12:
                    continue
                t = float(d @ (target - points[:, a]).reshape(-1) / (d @ d))
                err = np.linalg.norm(points[:, a] + t * (points[:, b] - points[:, a]) - target,
                                     axis=-1).max()  # fmt: skip
                if best is None or err < best[0]:
                    best = (err, a, b, t)
        if best is None or best[0] > tol:
            raise RuntimeError(f"{name}: body joint {j} is no point of the performance")
        _, a, b, t = best
        out[:, j] = shaped[:, a] + t * (shaped[:, b] - shaped[:, a])
    return out


def _projection(world: np.ndarray, lens_mm: float, sensor_mm: float) -> np.ndarray:
    """3x4 pixel projection of a Blender camera (world matrix ``world``), as
    ``camera.project_points`` computes it."""
    w, h = PICTURE_SIZE
    f = lens_mm / sensor_mm * w
    k = np.array([[f, 0.0, -w / 2], [0.0, -f, -h / 2], [0.0, 0.0, -1.0]])
    rot, loc = world[:3, :3], world[:3, 3]
    return k @ np.hstack([rot.T, (-rot.T @ loc)[:, None]])


def _relative_yaw(points: np.ndarray, names: list[str], camera_location: np.ndarray) -> float:
    """Degrees from the performer's facing to the camera's direction, about +Z (positive: the
    camera is on the performer's left)."""
    i = {n: k for k, n in enumerate(names)}
    lat = (points[i["left_shoulder"]] + points[i["left_hip"]]) - (
        points[i["right_shoulder"]] + points[i["right_hip"]]
    )
    facing = math.atan2(-lat[0], lat[1])  # left x up
    to_cam = camera_location - points[i["pelvis"]]
    rel = math.degrees(math.atan2(to_cam[1], to_cam[0]) - facing)
    return (rel + 180.0) % 360.0 - 180.0


def render_pictures(
    samples: list[PictureSample], out_dir: str | os.PathLike[str], root: Any = None
) -> list[dict[str, Any]]:
    """Renders the samples (a sample whose record exists is kept) into
    ``out_dir/<name>/<frame>.png`` and writes ``out_dir/pictures.json``; returns its records."""
    from .render import render_reference  # bpy from here on
    from .transcode import read_frames, write_frames

    out = Path(os.fspath(out_dir))
    out.mkdir(parents=True, exist_ok=True)
    index = out / "pictures.json"
    known = {r["name"]: r for r in load_pictures(out)} if index.is_file() else {}
    libraries: dict[str, list[Any]] = {}
    records = []
    for s in samples:
        recipe = dataclasses.asdict(s)
        old = known.get(s.name)
        if old is not None and old["recipe"] == recipe and old.get("version") == _VERSION:
            records.append(known[s.name])
            continue
        lib = libraries.setdefault(s.source, match_library(s.source, root))
        window = lib[s.clip].slice(s.frame - CONTEXT, s.frame + CONTEXT + 1)
        perf = build_performance([(window, "pose")], fps=MATCH_FPS)
        joints = np.asarray(window.world_positions(), dtype=np.float64)
        placed = _similarity(
            joints.reshape(-1, 3), perf.positions[:, : joints.shape[1]].reshape(-1, 3)
        )
        var = draw_variation(s.seed, 1)
        effects = dataclasses.replace(var.effects, blur="none")
        draw = dataclasses.replace(var.cameras[0], mode="still", height_fraction=s.height_fraction)
        shaped = shape_performance(perf, var.look)
        rescaled = _similarity(perf.positions.reshape(-1, 3), shaped.positions.reshape(-1, 3))
        inflate = max(seg.radius for seg in shaped.segments)
        path = place_varied_camera(
            shaped.positions, s.azimuth_deg, PICTURE_SIZE, draw, height=shaped.height,
            inflate=inflate, fps=MATCH_FPS,
        )  # fmt: skip
        # Body-model joints: the clip's body positions carried into the performance find the
        # performance points they are; the drawn body's points are then projected.
        names, body = body_positions(window)
        carried = body @ placed[:3, :3].T + placed[:3, 3]
        pts = _carry(carried, perf.positions, shaped.positions, s.name)
        centre = CONTEXT
        world = path.matrices[centre]
        cam = _projection(world, path.lens_mm, path.sensor_mm)
        hom = np.concatenate([pts, np.ones((*pts.shape[:2], 1))], axis=-1)
        uvw = hom @ cam.T
        uv = uvw[..., :2] / uvw[..., 2:]
        yaw = _relative_yaw(pts[centre], list(names), world[:3, 3])
        folder = out / s.name
        render_reference(
            perf, folder, views=[s.azimuth_deg], size=PICTURE_SIZE, fps=MATCH_FPS,
            seed=s.seed, video_format="png", camera=[draw], look=var.look, stage=var.stage,
            effects=effects, check_frames=0, plate_frame=centre,
        )  # fmt: skip
        view_dir = next(p for p in folder.iterdir() if p.is_dir() and p.name != "check")
        # The empty stage through the same effects (another noise draw).
        plate_file = next(folder.glob("*_plate.png"))
        plate = apply_effects(read_frames([plate_file]), dataclasses.replace(
            effects, noise_seed=effects.noise_seed + 1))  # fmt: skip
        write_frames(plate, [plate_file])
        frames = sorted(view_dir.glob("*.png"))
        heights = uv[centre, :, 1].max() - uv[centre, :, 1].min()
        records.append(
            {
                "name": s.name,
                "version": _VERSION,
                "recipe": recipe,
                "frames": [str(p.relative_to(out)) for p in frames],
                "plate": str(plate_file.relative_to(out)),
                "centre": centre,
                "camera": (cam @ rescaled @ placed).tolist(),
                "joint_names": list(names),
                "joints": np.round(uv, 3).tolist(),
                "viewpoint": viewpoint_of_yaw(yaw),
                "yaw_deg": round(yaw, 2),
                "face": bool(var.look.face),
                "shape": var.look.shape,
                "person_px": round(float(heights), 1),
                "elevation_deg": round(draw.elevation_deg, 2),
                "lens_mm": round(draw.lens_mm, 2),
            }
        )
        index.write_text(json.dumps({"size": list(PICTURE_SIZE), "pictures": records}))
    index.write_text(json.dumps({"size": list(PICTURE_SIZE), "pictures": records}))
    return records


def load_pictures(out_dir: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """The records of ``out_dir/pictures.json``."""
    data = json.loads((Path(os.fspath(out_dir)) / "pictures.json").read_text())
    return list(data["pictures"])
