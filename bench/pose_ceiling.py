"""The pose recogniser (``ActionRecognizer`` ``method="pose"``) on true 2D joints and on
BlazePose keypoints: how far the second recogniser gets, and how much the detector costs.

Run: .venv/bin/python bench/pose_ceiling.py [--data DIR] [--noise X] [--blazepose [--cache DIR]]

Training: ``ActionRecognizer.train_mocap`` on the DeepMimic library (``tools.render.sources``)
with the default views (orthographic virtual cameras every 30 degrees of azimuth at elevation
0 / 10 / 20, mirrored) and ``--noise`` jitter (default 0.2 torso lengths). No rendering.

Scored (frame accuracy, raw and smoothed, per clip then pooled):

- ``cross_source`` (held out: other mocap sources, skeletons and performers): cmu_cgspeed,
  cmu_iclone and assimp clips of the shared actions from cameras off the training grid
  (azimuth 15 + 30 k, elevation 15), projected here;
- ``foreign_dev`` true joints (``joints3d.json`` through each view's ``P``): another renderer's
  camera, but the DeepMimic clips the training uses (not held out in motion; a check of the
  projection path, reported apart);
- with ``--blazepose``, ``foreign_dev`` from its video: ``augmg.recognition.joint_track``
  (the performer tracked, BlazePose in the box of every frame, a 3-frame median); the
  keypoints' error against the true joints is printed too. foreign_dev is a development
  check: ``--noise`` was chosen on it.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
from augmg import WORKING_FPS
from augmg.recognition import TRACK_JOINTS

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

JOINTS = TRACK_JOINTS
FPS = WORKING_FPS


def body_at_rate(motion: Any) -> np.ndarray:
    """(F, 14, 3) joints at ``FPS`` (nearest source frame), Y or Z up as the file has it."""
    from augmg import _native

    names, pos = _native.body_positions(motion)
    idx = [names.index(n) for n in JOINTS]
    n = int(pos.shape[0] * FPS / motion.fps)
    frames = np.minimum(np.round(np.arange(n) * motion.fps / FPS).astype(int), len(pos) - 1)
    return pos[frames][:, idx]


def up_axis(pos: np.ndarray) -> int:
    """The axis along which the neck is highest above the ankles."""
    lift = pos[:, 0] - pos[:, [12, 13]].mean(axis=1)
    return int(np.argmax(np.abs(lift).mean(axis=0)))


def orthographic(pos: np.ndarray, azimuth: float, elevation: float) -> np.ndarray:
    """(F, J, 2) image coordinates (x right, y down) seen from ``azimuth`` / ``elevation``."""
    up = up_axis(pos)
    sign = np.sign(np.mean(pos[:, 0, up] - pos[:, [12, 13], up].mean(axis=1)))
    ground = [a for a in range(3) if a != up]
    g0, g1, z = pos[..., ground[0]], pos[..., ground[1]], sign * pos[..., up]
    a, e = np.radians(azimuth), np.radians(elevation)
    x = np.cos(a) * g0 + np.sin(a) * g1
    depth = -np.sin(a) * g0 + np.cos(a) * g1
    y = -(np.cos(e) * z - np.sin(e) * depth)
    return np.stack([x, y], axis=-1)


def source_clips(source: str, root: Path) -> dict[str, list[np.ndarray]]:
    from tools.render import sources

    library = sources.load_source_library(source, root)
    return {label: [body_at_rate(m) for m in clips] for label, clips in library.items()}


def foreign_clips(root: Path) -> list[tuple[np.ndarray, list[str]]]:
    folder = root / "foreign_dev"
    j = json.loads((folder / "actorE_perf5.joints3d.json").read_text())
    cols = j["columns"]
    pos = np.asarray(j["frames"], dtype=np.float64)
    names = {"pelvis": "root", "neck": "neck"}
    for side in ("left", "right"):
        names |= {f"{side}_shoulder": f"{side}_shoulder", f"{side}_hip": f"{side}_hip",
                  f"{side}_elbow": f"{side}_elbow", f"{side}_wrist": f"{side}_elbow.tail",
                  f"{side}_knee": f"{side}_knee", f"{side}_ankle": f"{side}_ankle"}  # fmt: skip
    pts = pos[:, [cols.index(names[n]) for n in JOINTS]]
    out = []
    for view in ("front", "left", "right"):
        cam = json.loads((folder / f"actorE_perf5_{view}.camera.json").read_text())
        p = np.asarray(cam["P"])
        h = np.concatenate([pts, np.ones(pts.shape[:2] + (1,))], axis=-1) @ p.T
        labels = json.loads((folder / f"actorE_perf5_{view}.labels.json").read_text())["labels"]
        n = min(len(h), len(labels))
        out.append((h[:n, :, :2] / h[:n, :, 2:], labels[:n]))
    return out


def blazepose_foreign(root: Path, cache: Path | None) -> list[tuple[np.ndarray, list[str]]]:
    """foreign_dev keypoints found in its videos (``joint_track``), with their labels; kept
    in ``cache`` (``<view>.npy``) when given."""
    from augmg.recognition import joint_track

    out = []
    for (truth, labels), view in zip(foreign_clips(root), ("front", "left", "right"), strict=True):
        path = root / "foreign_dev" / f"actorE_perf5_{view}.mp4"
        kept = cache / f"{view}.npy" if cache else None
        t0 = time.perf_counter()
        if kept and kept.is_file():
            kp = np.load(kept)
        else:
            kp = joint_track(path)
            if kept:
                kept.parent.mkdir(parents=True, exist_ok=True)
                np.save(kept, kp)
        seconds = time.perf_counter() - t0
        n = min(len(kp), len(truth))
        torso = np.linalg.norm(truth[:n, 0] - truth[:n, 1], axis=1)
        err = np.linalg.norm(kp[:n] - truth[:n], axis=2) / torso[:, None]
        print(
            f"foreign_dev/{view} BlazePose: median joint error {np.nanmedian(err):.2f} torso "
            f"lengths ({np.median(torso):.1f} px), {np.nanmean(err < 0.5):.2f} within 0.5, "
            f"{np.isnan(kp[:n, :, 0]).mean():.3f} missing, {seconds / max(1, len(kp)):.2f} s/frame"
        )
        out.append((kp[:n], labels[:n]))
    return out


def main() -> int:
    from augmg.recognition import ActionRecognizer

    from tools.render import sources

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path)
    parser.add_argument("--noise", type=float, default=0.2, help="training jitter, torso share")
    parser.add_argument("--blazepose", action="store_true", help="also foreign_dev from video")
    parser.add_argument("--cache", type=Path, help="folder keeping the BlazePose joint tracks")
    args = parser.parse_args()
    root = (args.data or sources.data_root()).resolve()

    library = sources.load_source_library("deepmimic", root)
    motions = [m for clips in library.values() for m in clips]
    names = [a for a, clips in library.items() for _ in clips]
    t0 = time.perf_counter()
    model = ActionRecognizer.train_mocap(motions, names, noise=args.noise)
    labels = model.labels
    print(f"trained in {time.perf_counter() - t0:.1f} s: {model!r}")

    def report(name: str, pairs: list[tuple[np.ndarray, list[str | None]]]) -> None:
        known = [[x if x in labels else None for x in truth] for _, truth in pairs]
        ev = model.evaluate([kp for kp, _ in pairs], known)
        per = ev.confusion(smoothed=True)
        counts = ev.smoothed.sum(axis=1)
        per_label = ", ".join(
            f"{a} {per[a][a]:.2f} ({int(c)})" for a, c in zip(labels, counts, strict=True) if c
        )
        print(f"== {name}: raw {ev.raw_accuracy:.3f} smoothed {ev.smoothed_accuracy:.3f} "
              f"over {int(ev.smoothed.sum())} frames; {per_label}")  # fmt: skip

    held = []
    for source in ("cmu_cgspeed", "cmu_iclone", "assimp"):
        pairs: list[tuple[np.ndarray, list[str | None]]] = []
        for label, clips in source_clips(source, root).items():
            for i, pos in enumerate(clips):
                kp = orthographic(pos, 15.0 + 30.0 * (i % 12), 15.0)
                pairs.append((kp, [label] * len(kp)))
        report(f"cross_source/{source}", pairs)
        held += pairs
    report("cross_source/all", held)
    report("foreign_dev true joints (DeepMimic clips: not held out in motion)", foreign_clips(root))
    if args.blazepose:
        report(
            "foreign_dev BlazePose keypoints (development check)",
            blazepose_foreign(root, args.cache),
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
