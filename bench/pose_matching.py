"""AugMG's reference pose from pictures: the pose network's error, 2D -> 3D matching with and
without the camera, viewpoint, and the time per picture.

Run: .venv/bin/python bench/pose_matching.py [--pictures DIR] [--dev N] [--blind N]
     [--splits dev,blind] [--set name=value ...]

Data: the picture sets of ``tools.render.pictures`` (rendered on first use with bpy and cached
in ``DIR/<split>``; default ``out/pose_pictures``): one pose of a shared mocap clip per sample
(DeepMimic, CMU cgspeed, CMU on iClone, assimp), drawn bodies, clothes, faces and faceless heads,
stages and still cameras, the person 96-408 px tall in 640x480, with the frames either side.
``dev`` picks settings; ``blind`` (other clips, other draws) is reported, never tuned on.

Per picture: ``augmg.estimate_pose`` (BlazePose) on the centre frame in the performer's box
as a tracker with a background model gives it (the picture against the empty stage, the
record's ``plate``: ``augmg.pose.motion_box(plate, picture, plate)``), then
``augmg.match_pose`` against every clip of the picture's source at 30 fps, with the picture's
camera and without (viewpoint settled by the matcher's camera search); the same with the
exact joints; ``no_camera_by_class``: with the viewpoint class of ``estimate_viewpoint``
instead of the search; ``moving_box_*``: with the box of the region that moves between the
frames either side (what one video frame gets without a tracker); with ``--context``, with
the poses of the 6 frames either side (+-0.1 s) as context. A top match is right when it is
the true clip within 3 frames, or any frame whose 15 body joints lie within 5% of the body's
height of the true pose's after centring on the pelvis and the best turn about the vertical.
``--set`` passes ``match_pose`` keywords to every call.

Printed per split: the network's 2D error (mean joint distance in % of the person's height),
the top-1 match rates, viewpoint accuracy per class for faces and faceless heads (pictures
within 10 degrees of a class boundary are left out of it), the seconds per picture of
``estimate_pose`` + ``match_pose`` without a camera (one process, both cores); the last line
``seconds_per_picture: <x>``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

import augmg  # noqa: E402
from augmg.images import read_png  # noqa: E402
from augmg.pose import Keypoints, body_positions, motion_box  # noqa: E402

from tools.render.pictures import (  # noqa: E402
    load_pictures,
    match_library,
    plan_pictures,
)

CORE = 15
CLASSES = ("front", "left", "back", "right")


def parse_sets(items: list[str]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for item in items:
        key, _, value = item.partition("=")
        try:
            out[key] = json.loads(value)
        except json.JSONDecodeError:
            out[key] = value
    return out


def pictures(split: str, count: int, folder: Path) -> list[dict[str, Any]]:
    """The split's records, rendering what is missing (needs bpy)."""
    samples = plan_pictures(split, count)
    index = folder / "pictures.json"
    if index.is_file():
        have = {r["name"]: r for r in load_pictures(folder)}
        if all(s.name in have for s in samples):
            return [have[s.name] for s in samples]
    from tools.quiet import quiet
    from tools.render.pictures import render_pictures

    print(f"rendering {count} {split} pictures into {folder} ...", file=sys.stderr)
    with quiet():
        return render_pictures(samples, folder)


def pose_error(a: np.ndarray, b: np.ndarray) -> float:
    """Mean distance of the 15 core joints (Y up) after centring on the pelvis and turning
    ``b`` about Y onto ``a``."""
    p, q = a[:CORE] - a[2], b[:CORE] - b[2]
    s = float((q[:, 2] * p[:, 0] - q[:, 0] * p[:, 2]).sum())
    c = float((q[:, 0] * p[:, 0] + q[:, 2] * p[:, 2]).sum())
    t = np.arctan2(s, c)
    c, s = np.cos(t), np.sin(t)
    r = np.stack([q[:, 0] * c + q[:, 2] * s, q[:, 1], -q[:, 0] * s + q[:, 2] * c], axis=1)
    return float(np.linalg.norm(p - r, axis=1).mean())


class Library:
    """A source's clips at 30 fps and their body joints."""

    def __init__(self, source: str) -> None:
        self.clips = match_library(source)
        self.body = [body_positions(m)[1] for m in self.clips]
        heights = [np.ptp(b[0, :CORE, 1]) for b in self.body]
        self.height = float(np.median(heights))

    def right(self, match: tuple[int, int, float], clip: int, frame: int) -> bool:
        c, f, _ = match
        if c == clip and abs(f - frame) <= 3:
            return True
        return pose_error(self.body[clip][frame], self.body[c][f]) <= 0.05 * self.height


def gray(rgb: np.ndarray) -> np.ndarray:
    return (rgb[..., :3] @ np.array([0.299, 0.587, 0.114])).astype(np.uint8)


def exact_keypoints(record: dict[str, Any]) -> Keypoints:
    xy = np.asarray(record["joints"][record["centre"]], dtype=np.float64)
    names = record["joint_names"]
    return Keypoints(names=names, xy=xy, scores=np.ones(len(names)), format="named")


def run_split(
    name: str, records: list[dict[str, Any]], folder: Path, sets: dict[str, Any], context: bool
) -> dict[str, Any]:
    libs: dict[str, Library] = {}
    errors, errors_moving, seconds = [], [], []
    keys = ["camera", "no_camera", "no_camera_by_class", "moving_box_camera",
            "moving_box_no_camera", "exact_camera", "exact_no_camera"]  # fmt: skip
    if context:
        keys += ["context_camera", "context_no_camera"]
    hits: dict[str, list[bool]] = {k: [] for k in keys}
    views: dict[tuple[bool, str], list[bool]] = {}
    matched_views: dict[tuple[bool, str], list[bool]] = {}
    failed = 0

    def best(kp: Any, lib: Library, **kw: Any) -> Any:
        try:
            found = augmg.match_pose(kp, lib.clips, top=1, **sets, **kw)
        except ValueError:
            return None
        return found[0] if found else None

    for r in records:
        rec = r["recipe"]
        lib = libs.setdefault(rec["source"], Library(rec["source"]))
        frames = [np.asarray(read_png(folder / p))[..., :3] for p in r["frames"]]
        plate = gray(np.asarray(read_png(folder / r["plate"]))[..., :3])
        c = r["centre"]
        t0 = time.perf_counter()
        box = motion_box(plate, gray(frames[c]), plate, threshold=25)
        kp = augmg.estimate_pose(np.ascontiguousarray(frames[c]), box)
        top = best(kp, lib)
        seconds.append(time.perf_counter() - t0)
        failed += top is None
        moving = motion_box(gray(frames[0]), gray(frames[c]), gray(frames[-1]))
        kp_moving = augmg.estimate_pose(np.ascontiguousarray(frames[c]), moving)
        cam = np.asarray(r["camera"])
        found = {"no_camera": top, "camera": best(kp, lib, camera=cam)}
        found["moving_box_camera"] = best(kp_moving, lib, camera=cam)
        found["moving_box_no_camera"] = best(kp_moving, lib)
        try:  # the previous way: the viewpoint class from estimate_viewpoint
            found["no_camera_by_class"] = best(kp, lib, viewpoint=augmg.estimate_viewpoint(kp))
        except ValueError:
            found["no_camera_by_class"] = None
        ex = exact_keypoints(r)
        found["exact_camera"] = best(ex, lib, camera=cam)
        found["exact_no_camera"] = best(ex, lib)
        if context:
            around = [
                (
                    (i - c) / 30.0,
                    augmg.estimate_pose(
                        np.ascontiguousarray(f), motion_box(plate, gray(f), plate, threshold=25)
                    ),
                )
                for i, f in enumerate(frames)
                if i != c
            ]
            found["context_camera"] = best(kp, lib, camera=cam, context=around)
            found["context_no_camera"] = best(kp, lib, context=around)
        for key, m in found.items():
            hits[key].append(m is not None and lib.right(m, rec["clip"], rec["frame"]))
        body = kp.body()
        truth = np.asarray(r["joints"][c])[:CORE]
        px = max(float(r["person_px"]), 1.0)
        d = np.linalg.norm(body.xy[:CORE] - truth, axis=1)
        errors.append(float(np.nanmean(d)) / px * 100.0)
        d = np.linalg.norm(kp_moving.body().xy[:CORE] - truth, axis=1)
        errors_moving.append(float(np.nanmean(d)) / px * 100.0)
        off = abs((abs(r["yaw_deg"]) % 90.0) - 45.0)
        if off >= 10.0:
            try:
                guess = augmg.estimate_viewpoint(kp)
            except ValueError:
                guess = "none"
            key = (r["face"], r["viewpoint"])
            views.setdefault(key, []).append(guess == r["viewpoint"])
            m = found["context_no_camera" if context else "no_camera"]
            matched_views.setdefault(key, []).append(
                m is not None and m.viewpoint == r["viewpoint"]
            )
    out = {
        "pictures": len(records),
        "pose_error_pct_height": float(np.nanmedian(errors)),
        "pose_error_pct_height_mean": float(np.nanmean(errors)),
        "moving_box_pose_error_pct_height": float(np.nanmedian(errors_moving)),
        "moving_box_pose_error_pct_height_mean": float(np.nanmean(errors_moving)),
        "match_failed": failed,
        **{f"top1_{k}": float(np.mean(v)) for k, v in hits.items()},
        "viewpoint": {
            ("face" if face else "faceless") + "/" + cls: [float(np.mean(v)), len(v)]
            for (face, cls), v in sorted(views.items())
        },
        "viewpoint_from_match": {
            ("face" if face else "faceless") + "/" + cls: [float(np.mean(v)), len(v)]
            for (face, cls), v in sorted(matched_views.items())
        },
        "seconds_per_picture": float(np.median(seconds)),
    }
    print(f"== {name}: {len(records)} pictures")
    print(
        f"  network 2D error: median {out['pose_error_pct_height']:.1f}% of height "
        f"(mean {out['pose_error_pct_height_mean']:.1f}%); with the moving-region box: median "
        f"{out['moving_box_pose_error_pct_height']:.1f}% "
        f"(mean {out['moving_box_pose_error_pct_height_mean']:.1f}%)"
    )
    for k in hits:
        print(f"  top-1 {k:16s} {out['top1_' + k] * 100:5.1f}%")
    for key, (acc, n) in out["viewpoint"].items():
        by_match = out["viewpoint_from_match"][key][0]
        print(
            f"  viewpoint {key:16s} estimate_viewpoint {acc * 100:5.1f}%  "
            f"best match {by_match * 100:5.1f}%  of {n}"
        )
    print(f"  seconds per picture (estimate_pose + match_pose): {out['seconds_per_picture']:.3f}")
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pictures", type=Path, default=REPO / "out" / "pose_pictures")
    ap.add_argument("--dev", type=int, default=100, help="dev pictures")
    ap.add_argument("--blind", type=int, default=120, help="blind pictures")
    ap.add_argument("--splits", default="dev,blind")
    ap.add_argument("--set", action="append", default=[], help="match_pose keyword=value")
    ap.add_argument("--json", type=Path, help="write the figures here")
    ap.add_argument(
        "--context", action="store_true", help="also match with the frames either side (+-0.1 s)"
    )
    args = ap.parse_args(argv)
    sets = parse_sets(args.set)
    counts = {"dev": args.dev, "blind": args.blind}
    results = {}
    last = None
    for split in args.splits.split(","):
        folder = args.pictures / split
        recs = pictures(split, counts[split], folder)
        results[split] = run_split(split, recs, folder, sets, args.context)
        last = results[split]["seconds_per_picture"]
    if args.json:
        args.json.write_text(json.dumps(results, indent=1))
    print(f"seconds_per_picture: {last:.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
