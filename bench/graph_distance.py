"""AugMG's windowed motion-graph distance against a vectorised numpy implementation.

Run: .venv/bin/python bench/graph_distance.py [--quick]

Data: every shared mocap clip (AUGMG_DATA) resampled to 30 fps, grouped by skeleton;
the distance runs over all frame pairs within each group. Both implementations use the
same joint points and weights (augmg's default weights, zero-length bones merged the same
way) and the same formula (docs/DESIGN.md §4), on the same cores (BLAS and rayon each use
every core). AugMG time is a full ``MotionGraph.build`` (distance, local minima,
histogram, pruning); numpy computes the distance matrix of the group's clips joined into
one (``NumpyPeer``: blocks of rows and columns in its fastest shape, stacked BLAS products
for the cross terms, k shifted adds for the window sums, the closed form per entry). Each
side is credited only with the entries it computes (both windows inside the clip), and
the fastest of ``REPEATS`` runs counts. A second run scales one skeleton to 20,000
frames and reports AugMG's peak memory there. Printed per skeleton: both sides' time per
entry and the speedup (numpy's time per entry over AugMG's). The last line is
``speedup: <x>``, the smaller of the 31-joint (CMU) and 100-joint (iClone CC_Base)
skeletons' speedups.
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
#: Block shapes (rows, columns) the numpy peer tries; it keeps its fastest per skeleton.
SHAPES = [(r, c) for r in (128, 256, 512, 1024) for c in (512, 1024, 2048, 4096)]
#: Timed runs per side; the fastest counts.
REPEATS = 3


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


class NumpyPeer:
    """The distance of one clip against itself in numpy, as fast as numpy allows: per
    block of rows and columns, three BLAS products for the cross terms (x and z stacked:
    XX = [wxa | wza] [xb ; zb], XZ = [-wza | wxa] [xb ; zb], YY = wya yb), k shifted adds
    for the window sums, the closed form per entry. Blocks keep the temporaries in cache
    (the fastest of SHAPES for each skeleton)."""

    def __init__(self, p: np.ndarray, w: np.ndarray, k: int) -> None:
        wp = p * w[None, :, None]
        self.a_xz = np.ascontiguousarray(np.concatenate([wp[..., 0], wp[..., 2]], axis=1))
        self.a_zx = np.ascontiguousarray(np.concatenate([-wp[..., 2], wp[..., 0]], axis=1))
        self.a_y = np.ascontiguousarray(wp[..., 1])
        self.b_xz = np.ascontiguousarray(np.concatenate([p[..., 0], p[..., 2]], axis=1).T)
        self.b_y = np.ascontiguousarray(p[..., 1].T)
        self.k, self.n, self.big_w = k, len(p), k * w.sum()
        sx, sz = (p[..., 0] * w).sum(1), (p[..., 2] * w).sum(1)
        exz = ((p[..., 0] ** 2 + p[..., 2] ** 2) * w).sum(1)
        ey = ((p[..., 1] ** 2) * w).sum(1)
        c = [np.concatenate([[0.0], np.cumsum(v)]) for v in (sx, sz, exz, ey)]
        self.sx, self.sz, exz_k, ey_k = (v[k:] - v[:-k] for v in c)
        self.constant = exz_k - (self.sx**2 + self.sz**2) / self.big_w + ey_k

    def block(self, rows: range, cols: range) -> np.ndarray:
        """D(i, j) for i in rows (each i >= k-1) and j in cols (each j <= n-k)."""
        k = self.k
        i0, i1, j0, j1 = rows.start, rows.stop, cols.start, cols.stop
        fa, fb = slice(i0 - k + 1, i1), slice(j0, j1 + k - 1)
        cxx = self.a_xz[fa] @ self.b_xz[:, fb]
        cxz = self.a_zx[fa] @ self.b_xz[:, fb]
        cyy = self.a_y[fa] @ self.b_y[:, fb]
        m, c = i1 - i0, j1 - j0
        sxx, sxz, syy = (sum(x[t : t + m, t : t + c] for t in range(k)) for x in (cxx, cxz, cyy))
        a0 = i0 - k + 1
        ax, az = self.sx[a0 : a0 + m, None], self.sz[a0 : a0 + m, None]
        bx, bz = self.sx[None, j0:j1], self.sz[None, j0:j1]
        aa = sxx - (ax * bx + az * bz) / self.big_w
        bb = sxz - (ax * bz - bx * az) / self.big_w
        const = self.constant[a0 : a0 + m, None] + self.constant[None, j0:j1]
        return np.maximum(const - 2 * syy - 2 * np.sqrt(aa**2 + bb**2), 0.0)

    def time(self, row_limit: int | None, shape: tuple[int, int]) -> tuple[float, int]:
        """Seconds and entries for rows k-1.. (at most `row_limit` of them), every column,
        in blocks of `shape` (rows, columns)."""
        k, n, (rows, cols) = self.k, self.n, shape
        last = n if row_limit is None else min(n, k - 1 + row_limit)
        pairs, t0 = 0, time.perf_counter()
        for i in range(k - 1, last, rows):
            for j in range(0, n - k + 1, cols):
                d = self.block(range(i, min(i + rows, last)), range(j, min(j + cols, n - k + 1)))
                pairs += d.size
        return time.perf_counter() - t0, pairs

    def fastest_shape(self) -> tuple[int, int]:
        """The block shape of SHAPES that runs the first 512 rows fastest (best of 2)."""
        return min(SHAPES, key=lambda s: min(self.time(512, s)[0] for _ in range(2)))


def augmg_build_time(motions: list[augmg.Motion]) -> tuple[float, int]:
    """The fastest of REPEATS full builds, and the entries D(i, j) it computes (both
    windows inside their clips, every ordered clip pair)."""
    labels = [m.name or "clip" for m in motions]
    best = float("inf")
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        augmg.MotionGraph.build(motions, labels, window=WINDOW, fps=30.0)
        best = min(best, time.perf_counter() - t0)
    fit = sum(max(0, m.frame_count - WINDOW + 1) for m in motions)
    return best, fit * fit


def numpy_time(peer: NumpyPeer, row_limit: int | None) -> tuple[float, int, tuple[int, int]]:
    """The fastest of REPEATS runs of the numpy peer in its fastest block shape, the
    entries it computes, and that shape."""
    shape = peer.fastest_shape()
    runs = [peer.time(row_limit, shape) for _ in range(REPEATS)]
    return min(t for t, _ in runs), runs[0][1], shape


def check_agreement(m: augmg.Motion) -> float:
    small = m.slice(0, min(m.frame_count, 400))
    w = augmg.MotionGraph.build([small], ["x"], window=WINDOW).weights
    ref = augmg.distance_matrix(small, small, WINDOW, w)
    pa, pw = points(small, w)
    n = small.frame_count
    mine = NumpyPeer(pa, pw, WINDOW).block(range(WINDOW - 1, n), range(0, n - WINDOW + 1))
    got = ref[WINDOW - 1 :, : n - WINDOW + 1]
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
    print(
        f"data: {total_frames} frames at 30 fps in {len(groups)} skeleton groups; "
        f"{os.cpu_count()} cores for both sides; fastest of {REPEATS} runs each"
    )
    largest = concat(groups[max(groups, key=len)])
    print(f"numpy/augmg agreement (max relative difference): {check_agreement(largest):.2e}")
    aug_t = aug_pairs = np_t = np_pairs = 0.0
    speedups: dict[int, float] = {}
    for names, motions in groups.items():
        ta, pa_ = augmg_build_time(motions)
        one = concat(motions)
        w = augmg.MotionGraph.build([motions[0]], ["x"], window=WINDOW).weights
        p, pw = points(one, w)
        tn, pn, shape = numpy_time(NumpyPeer(p, pw, WINDOW), 600 if args.quick else None)
        aug_t, aug_pairs, np_t, np_pairs = aug_t + ta, aug_pairs + pa_, np_t + tn, np_pairs + pn
        a_ns, n_ns = ta / pa_ * 1e9, tn / pn * 1e9
        speedups[len(names)] = n_ns / a_ns
        print(
            f"  {len(names):3d} joints ({p.shape[1]} points), {one.frame_count:5d} frames: "
            f"augmg {a_ns:6.2f} ns/pair, numpy {n_ns:7.2f} ns/pair (blocks {shape[0]}x{shape[1]}), "
            f"speedup {n_ns / a_ns:6.2f}"
        )
    aug_ns, np_ns = aug_t / aug_pairs * 1e9, np_t / np_pairs * 1e9
    print(
        f"augmg (MotionGraph.build, {os.cpu_count()} cores): {aug_ns:.2f} ns/pair "
        f"over {aug_pairs:.3g} pairs"
    )
    print(f"numpy (blocked, BLAS):  {np_ns:.2f} ns/pair over {np_pairs:.3g} pairs")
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
    print(f"speedup over all groups: {np_ns / aug_ns:.2f}")
    # The skeletons: CMU's 31 joints and iClone's CC_Base (100).
    print(f"speedup: {min(v for j, v in speedups.items() if j in (31, 100)):.2f}")


if __name__ == "__main__":
    main()
