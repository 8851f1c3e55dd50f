"""AugMG's windowed motion-graph distance against a vectorised numpy implementation.

Run: .venv/bin/python bench/graph_distance.py [--quick]

Data: every shared mocap clip (AUGMG_DATA) resampled to 30 fps, grouped by skeleton;
the distance runs over all frame pairs within each group. Both implementations use the
same joint points and weights (augmg's default weights, zero-length bones merged the same
way) and the same formula (docs/DESIGN.md §4). AugMG time is a full
``MotionGraph.build`` (tiles, local minima, histogram); numpy computes the distance
matrix in row blocks (BLAS matrix products for the cross terms, k shifted adds for the
window sums, the closed form per entry). A second run scales one skeleton to 20,000
frames and reports AugMG's peak memory there. The last line is ``speedup: <x>``
(numpy time per pair over AugMG's).
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import time
from collections import defaultdict
from pathlib import Path

import augmg
import numpy as np

REPO = Path(__file__).resolve().parents[1]
DATA = Path(os.environ.get("AUGMG_DATA", REPO / ".." / "shared" / "data"))
WINDOW = 10


def clips_by_skeleton() -> dict[tuple[str, ...], list[augmg.Motion]]:
    groups: dict[tuple[str, ...], list[augmg.Motion]] = defaultdict(list)
    for path in sorted((DATA / "mocap").rglob("*.bvh")):
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            m = augmg.load_bvh(path).resample(30.0)
        groups[tuple(m.joint_names)].append(m)
    return groups


def concat(motions: list[augmg.Motion], frames: int | None = None) -> augmg.Motion:
    """Frames of several motions of one skeleton, one after another (cycled to `frames`)."""
    t = np.concatenate([m.local_translations() for m in motions])
    r = np.concatenate([m.local_rotations() for m in motions])
    if frames is not None:
        reps = -(-frames // len(t))
        t, r = np.tile(t, (reps, 1, 1))[:frames], np.tile(r, (reps, 1, 1))[:frames]
    m0 = motions[0]
    return augmg.Motion.from_arrays(m0.joint_names, m0.parents, m0.offsets(), t, r, m0.fps)


def points(m: augmg.Motion, weights: list[float]) -> tuple[np.ndarray, np.ndarray]:
    """World positions (F, P, 3) and weights (P,), joints that never leave their parent
    merged into it (as the Rust side does), floor mean removed."""
    offsets, channels = m.offsets(), m.channels()
    rep = list(range(len(weights)))
    for j, p in enumerate(m.parents):
        moves = any(c.endswith("position") for c in channels[j])
        if p >= 0 and not offsets[j].any() and not moves:
            rep[j] = rep[p]
    merged = np.zeros(len(weights))
    for j, w in enumerate(weights):
        merged[rep[j]] += w
    keep = np.flatnonzero(merged > 0)
    world = m.world_positions()[:, keep, :].copy()
    world[..., 0] -= world[..., 0].mean()
    world[..., 2] -= world[..., 2].mean()
    return world, merged[keep]


def numpy_distance_rows(
    pa: np.ndarray, pb: np.ndarray, w: np.ndarray, k: int, rows: range
) -> np.ndarray:
    """D(i, j) for i in rows (each i >= k-1) and j in 0..Nb-k, vectorised with numpy."""
    i0, i1 = rows.start, rows.stop
    a = pa[i0 - k + 1 : i1]
    xa, ya, za = a[..., 0] * w, a[..., 1] * w, a[..., 2] * w
    xb, yb, zb = pb[..., 0], pb[..., 1], pb[..., 2]
    cxx = xa @ xb.T + za @ zb.T
    cxz = xa @ zb.T - za @ xb.T
    cyy = ya @ yb.T
    n_rows, cols = i1 - i0, len(pb) - k + 1
    sxx = sum(cxx[t : t + n_rows, t : t + cols] for t in range(k))
    sxz = sum(cxz[t : t + n_rows, t : t + cols] for t in range(k))
    syy = sum(cyy[t : t + n_rows, t : t + cols] for t in range(k))

    def window_terms(p: np.ndarray) -> tuple[np.ndarray, ...]:
        sx, sz = (p[..., 0] * w).sum(1), (p[..., 2] * w).sum(1)
        exz = ((p[..., 0] ** 2 + p[..., 2] ** 2) * w).sum(1)
        ey = ((p[..., 1] ** 2) * w).sum(1)
        c = [np.concatenate([[0.0], np.cumsum(v)]) for v in (sx, sz, exz, ey)]
        return tuple(v[k:] - v[:-k] for v in c)

    ax, az, aexz, aey = (v[i0 - k + 1 : i1 - k + 1, None] for v in window_terms(pa))
    bx, bz, bexz, bey = (v[None, :cols] for v in window_terms(pb))
    big_w = k * w.sum()
    aa = sxx - (ax * bx + az * bz) / big_w
    bb = sxz - (ax * bz - bx * az) / big_w
    spread = aexz - (ax**2 + az**2) / big_w + bexz - (bx**2 + bz**2) / big_w
    d = spread + aey + bey - 2 * syy - 2 * np.sqrt(aa**2 + bb**2)
    return np.maximum(d, 0.0)


def numpy_time(
    pa: np.ndarray, pb: np.ndarray, w: np.ndarray, row_limit: int | None
) -> tuple[float, int]:
    na = len(pa) if row_limit is None else min(len(pa), WINDOW - 1 + row_limit)
    pairs, t0 = 0, time.perf_counter()
    for start in range(WINDOW - 1, na, 512):
        block = numpy_distance_rows(pa, pb, w, WINDOW, range(start, min(start + 512, na)))
        pairs += block.size
    return time.perf_counter() - t0, pairs


def augmg_build_time(motions: list[augmg.Motion]) -> tuple[float, int]:
    labels = [m.name or "clip" for m in motions]
    t0 = time.perf_counter()
    augmg.MotionGraph.build(motions, labels, window=WINDOW, fps=30.0)
    elapsed = time.perf_counter() - t0
    total = sum(m.frame_count for m in motions)
    return elapsed, total * total


def check_agreement(m: augmg.Motion) -> float:
    small = m.slice(0, min(m.frame_count, 400))
    w = augmg.MotionGraph.build([small], ["x"], window=WINDOW).weights
    ref = augmg.distance_matrix(small, small, WINDOW, w)
    pa, pw = points(small, w)
    mine = numpy_distance_rows(pa, pa, pw, WINDOW, range(WINDOW - 1, small.frame_count))
    got = ref[WINDOW - 1 :, : small.frame_count - WINDOW + 1]
    return float(np.max(np.abs(mine - got) / (1.0 + np.abs(got))))


def scale_run(frames: int) -> None:
    """Child process: build a graph over one clip of `frames` frames; print time and peak RSS."""
    groups = clips_by_skeleton()
    big = max(groups.values(), key=lambda ms: sum(m.frame_count for m in ms))
    m = concat(big, frames)
    t0 = time.perf_counter()
    augmg.MotionGraph.build([m], ["all"], window=WINDOW, fps=30.0)
    dt = time.perf_counter() - t0
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"{dt} {frames * frames} {peak_mb} {len(m.joint_names)}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer numpy rows, 5k-frame scale run")
    parser.add_argument("--scale-child", type=int, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.scale_child:
        scale_run(args.scale_child)
        return
    groups = clips_by_skeleton()
    total_frames = sum(m.frame_count for ms in groups.values() for m in ms)
    print(f"data: {total_frames} frames at 30 fps in {len(groups)} skeleton groups")
    largest = concat(groups[max(groups, key=len)])
    print(f"numpy/augmg agreement (max relative difference): {check_agreement(largest):.2e}")
    aug_t = aug_pairs = np_t = np_pairs = 0.0
    for names, motions in groups.items():
        t, p = augmg_build_time(motions)
        aug_t, aug_pairs = aug_t + t, aug_pairs + p
        one = concat(motions)
        w = augmg.MotionGraph.build([motions[0]], ["x"], window=WINDOW).weights
        pa, pw = points(one, w)
        t, p = numpy_time(pa, pa, pw, 600 if args.quick else None)
        np_t, np_pairs = np_t + t, np_pairs + p
        print(
            f"  {len(names):3d} joints, {one.frame_count:5d} frames: "
            f"augmg {aug_t / aug_pairs * 1e9:7.1f} ns/pair so far"
        )
    aug_ns, np_ns = aug_t / aug_pairs * 1e9, np_t / np_pairs * 1e9
    print(
        f"augmg (MotionGraph.build, {os.cpu_count()} cores): {aug_ns:.2f} ns/pair "
        f"over {aug_pairs:.3g} pairs"
    )
    print(f"numpy (vectorised, BLAS):  {np_ns:.2f} ns/pair over {np_pairs:.3g} pairs")
    frames = 5000 if args.quick else 20000
    out = subprocess.run(
        [sys.executable, __file__, "--scale-child", str(frames)],
        check=True,
        capture_output=True,
        text=True,
    ).stdout.split()
    dt, pairs, peak, joints = float(out[0]), float(out[1]), float(out[2]), int(out[3])
    print(
        f"scale: {frames} frames x {joints} joints: {dt:.1f} s, {dt / pairs * 1e9:.2f} ns/pair, "
        f"peak memory {peak:.0f} MB"
    )
    print(f"speedup: {np_ns / aug_ns:.2f}")


if __name__ == "__main__":
    main()
