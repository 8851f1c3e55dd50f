"""What a pose-based recogniser can reach with true 2D joints: the ceiling of issue 13's second
recogniser before any keypoint detector is in the loop.

Run: .venv/bin/python bench/pose_ceiling.py [--data DIR]

Training: the DeepMimic library (``tools.render.sources``) projected orthographically from
virtual cameras (azimuth every 30 degrees, elevation 0 / 10 / 20), and mirrored (image x flipped,
left and right swapped). No rendering. Features per frame: the 14 body joints without the head,
centred on the pelvis and divided by the median neck-pelvis length over +-10 frames, at frames
t-4, t-2, t, t+2, t+4, plus the pelvis steps between them; standardised -> RBF SVM
(scikit-learn ``SVC``, C 10) -> the recogniser's window smoothing (``_native.smooth_labels``, 6).
``--noise`` adds Gaussian jitter (a share of the torso length) to the training joints, so
the classifier expects a detector's errors.

Scored (frame accuracy, raw and smoothed, per clip then pooled):

- ``cross_source`` (held out: other mocap sources, skeletons and performers): cmu_cgspeed,
  cmu_iclone and assimp clips of the shared actions from cameras off the training grid
  (azimuth 15 + 30 k, elevation 15);
- ``foreign_dev`` true joints (``joints3d.json`` through each view's ``P``): another renderer's
  camera, but the DeepMimic clips the training uses (not held out in motion; a check of the
  projection path, reported apart);
- with ``--blazepose``, ``foreign_dev`` from its video: the performer tracked
  (``augmg.recognition.person_view``), BlazePose (``estimate_pose``, the shared full model) in
  the tracked box of every frame, missing joints interpolated, a 3-frame median over time;
  the keypoints' error against the true joints is printed too. foreign_dev is a development
  check: ``--noise`` was chosen on it.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

JOINTS = (
    "neck", "pelvis", "left_shoulder", "right_shoulder", "left_elbow", "right_elbow",
    "left_wrist", "right_wrist", "left_hip", "right_hip", "left_knee", "right_knee",
    "left_ankle", "right_ankle",
)  # fmt: skip
MIRROR = [JOINTS.index(n.replace("left", "#").replace("right", "left").replace("#", "right"))
          for n in JOINTS]  # fmt: skip
FPS = 20.0
OFFSETS = (-4, -2, 0, 2, 4)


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


def features(kp: np.ndarray) -> np.ndarray:
    """(F, D) window features of (F, 14, 2) image joints (see the module doc)."""
    n = len(kp)
    torso = np.linalg.norm(kp[:, 0] - kp[:, 1], axis=1)
    scale = np.array([np.median(torso[max(0, t - 10) : t + 11]) for t in range(n)])
    scale = np.maximum(scale, 1e-6)
    rel = (kp - kp[:, 1:2]) / scale[:, None, None]
    cols = []
    for d in OFFSETS:
        s = np.clip(np.arange(n) + d, 0, n - 1)
        cols.append(rel[s].reshape(n, -1))
    for d0, d1 in zip(OFFSETS[:-1], OFFSETS[1:], strict=True):
        s0, s1 = np.clip(np.arange(n) + d0, 0, n - 1), np.clip(np.arange(n) + d1, 0, n - 1)
        cols.append((kp[s1, 1] - kp[s0, 1]) / scale[:, None])
    return np.concatenate(cols, axis=1)


def mirrored(kp: np.ndarray) -> np.ndarray:
    out = kp[:, MIRROR].copy()
    out[..., 0] *= -1
    return out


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
        out.append((h[..., :2] / h[..., 2:], labels))
    return out


def blazepose_foreign(root: Path) -> list[tuple[np.ndarray, list[str]]]:
    """foreign_dev keypoints found in its videos (see the module doc), with their labels."""
    import augmg
    from augmg.pose import estimate_pose
    from augmg.recognition import person_view
    from scipy.ndimage import median_filter

    model = root / "models" / "pose_landmark_full.onnx"
    out = []
    for (truth, labels), view in zip(foreign_clips(root), ("front", "left", "right"), strict=True):
        path = root / "foreign_dev" / f"actorE_perf5_{view}.mp4"
        boxes = person_view(augmg.load_video(path).frames).corners()
        rgb = augmg.load_video(path, gray=False).frames
        kp = np.full((len(boxes), len(JOINTS), 2), np.nan)
        for t, box in enumerate(boxes):
            body = estimate_pose(rgb[t], tuple(box), model=model).body()
            for j, name in enumerate(JOINTS):
                if body.get(name) is not None:
                    kp[t, j] = body[name]
        for j in range(len(JOINTS)):
            for d in range(2):
                v, bad = kp[:, j, d], np.isnan(kp[:, j, d])
                if bad.any() and not bad.all():
                    v[bad] = np.interp(np.nonzero(bad)[0], np.nonzero(~bad)[0], v[~bad])
        kp = median_filter(kp, size=(3, 1, 1), mode="nearest")
        n = min(len(kp), len(truth))
        torso = np.linalg.norm(truth[:n, 0] - truth[:n, 1], axis=1)
        err = np.linalg.norm(kp[:n] - truth[:n], axis=2) / torso[:, None]
        print(
            f"foreign_dev/{view} BlazePose: median joint error {np.nanmedian(err):.2f} torso "
            f"lengths ({np.median(torso):.1f} px), {np.nanmean(err < 0.5):.2f} within 0.5"
        )
        out.append((kp[:n], labels[:n]))
    return out


def main() -> int:
    from augmg import _native
    from sklearn.preprocessing import StandardScaler
    from sklearn.svm import SVC

    from tools.render import sources

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path)
    parser.add_argument("--noise", type=float, default=0.2, help="training jitter, torso share")
    parser.add_argument("--blazepose", action="store_true", help="also foreign_dev from video")
    args = parser.parse_args()
    root = (args.data or sources.data_root()).resolve()

    train = source_clips("deepmimic", root)
    labels = sorted(train)
    x, y = [], []
    for label, clips in train.items():
        for pos in clips:
            for az in range(0, 360, 30):
                for el in (0.0, 10.0, 20.0):
                    kp = orthographic(pos, az, el)
                    rng = np.random.default_rng(az * 100 + int(el))
                    for k in (kp, mirrored(kp)):
                        torso = np.median(np.linalg.norm(k[:, 0] - k[:, 1], axis=1))
                        x.append(features(k + rng.normal(0.0, args.noise * torso, k.shape)))
                        y += [labels.index(label)] * len(k)
    xs = np.concatenate(x)
    scaler = StandardScaler().fit(xs)
    svm = SVC(C=10.0, gamma="scale").fit(scaler.transform(xs), np.asarray(y))
    print(f"trained on {len(y)} projected frames, actions {labels}")

    def read(kp: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        raw = svm.predict(scaler.transform(features(kp))).astype(np.uint32)
        return raw, _native.smooth_labels(raw, 6)

    def report(name: str, pairs: list[tuple[np.ndarray, list[str | None]]]) -> None:
        right_raw = right_smooth = total = 0
        per: dict[str, list[int]] = {}
        for kp, truth in pairs:
            raw, smooth = read(kp)
            for t, label in enumerate(truth):
                if label not in labels:
                    continue
                total += 1
                ok = labels[smooth[t]] == label
                right_raw += labels[raw[t]] == label
                right_smooth += ok
                per.setdefault(label, [0, 0])[0] += ok
                per[label][1] += 1
        if total:
            per_label = ", ".join(f"{k} {a / b:.2f} ({b})" for k, (a, b) in sorted(per.items()))
            print(f"== {name}: raw {right_raw / total:.3f} smoothed {right_smooth / total:.3f} "
                  f"over {total} frames; {per_label}")  # fmt: skip

    held = []
    for source in ("cmu_cgspeed", "cmu_iclone", "assimp"):
        pairs = []
        for label, clips in source_clips(source, root).items():
            for i, pos in enumerate(clips):
                kp = orthographic(pos, 15.0 + 30.0 * (i % 12), 15.0)
                pairs.append((kp, [label] * len(kp)))
        report(f"cross_source/{source}", pairs)
        held += pairs
    report("cross_source/all", held)
    report("foreign_dev true joints (DeepMimic clips: not held out in motion)", foreign_clips(root))
    if args.blazepose:
        report("foreign_dev BlazePose keypoints (development check)", blazepose_foreign(root))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
