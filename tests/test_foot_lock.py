"""Foot lock on blended frames, measured independently from world positions in numpy.

Contact (stated here, looser than the core's rule): a foot joint (name with "foot" or
"ankle", not "toe") within 4% of the body height above the floor (the 5th percentile of
foot heights over the graph's clips) and slower than 20% of the body height per second
horizontally, in either the locked or the unlocked motion. Skate: horizontal foot speed on
such frames of every blend (the ``window`` frames from each ``blend_starts`` entry).
"""

from __future__ import annotations

import os
from pathlib import Path

import augmg
import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
DATA = Path(os.environ.get("AUGMG_DATA", REPO / ".." / "shared" / "data"))
DM = DATA / "mocap" / "deepmimic" / "bvh"
CMU = DATA / "mocap" / "cmu_cgspeed" / "01_01.bvh"
EASE = 4  # release frames after a lock (core foot_lock::EASE)


def deepmimic_graph() -> augmg.MotionGraph:
    def clip(name: str) -> augmg.Motion:
        return augmg.load_bvh(DM / f"humanoid3d_{name}.bvh")

    clips = [clip("walk").looped(4), clip("run").looped(4), clip("jump"), clip("kick")]
    return augmg.MotionGraph.build(
        clips,
        ["walk", "run", "jump", "kick"],
        threshold="60%",
        pair_thresholds={("run", "jump"): "100%"},
    )


def cmu_graph() -> augmg.MotionGraph:
    return augmg.MotionGraph.build([augmg.load_bvh(CMU)], ["cmu"])


def feet(m: augmg.Motion) -> list[int]:
    names = [n.lower() for n in m.joint_names]
    return [i for i, n in enumerate(names) if ("foot" in n or "ankle" in n) and "toe" not in n]


def contact_rule(g: augmg.MotionGraph) -> tuple[float, float, float]:
    """(floor, height tolerance, speed tolerance) from the graph's own clips."""
    heights, extent = [], 0.0
    for c in range(len(g.clip_names)):
        w = g.clip(c).world_positions()
        heights.append(w[:, feet(g.clip(c)), 1].ravel())
        extent = max(extent, float(np.ptp(w[0, :, 1])))
    return float(np.percentile(np.concatenate(heights), 5)), 0.04 * extent, 0.2 * extent


def horizontal_speed(w: np.ndarray, fps: float) -> np.ndarray:
    """Per frame f (0..n-2) and joint: horizontal speed from f to f + 1."""
    return np.linalg.norm(np.diff(w[:, :, [0, 2]], axis=0), axis=2) * fps


def blend_skate(
    locked: augmg.Walk, free: augmg.Walk, rule: tuple[float, float, float], window: int
) -> tuple[float, float, int]:
    """(total skate locked, total skate unlocked, contact samples) on blended frames."""
    floor, h_tol, v_tol = rule
    fps = free.motion.fps
    ft = feet(free.motion)
    wl, wf = locked.motion.world_positions()[:, ft], free.motion.world_positions()[:, ft]
    vl, vf = horizontal_speed(wl, fps), horizontal_speed(wf, fps)
    contact = ((wl[:-1, :, 1] <= floor + h_tol) & (vl <= v_tol)) | (
        (wf[:-1, :, 1] <= floor + h_tol) & (vf <= v_tol)
    )
    blended = np.zeros(len(vf), dtype=bool)
    for b in free.blend_starts:
        blended[b : b + window] = True
    mask = contact & blended[:, None]
    return float(vl[mask].sum()), float(vf[mask].sum()), int(mask.sum())


def walks(g: augmg.MotionGraph, lock: bool) -> list[augmg.Walk]:
    out = [g.random_walk(20.0, seed=s, foot_lock=lock) for s in range(4)]
    if "walk" in g.labels:
        out.append(
            g.walk_detailed(["walk", "run", "jump", "walk"], [2, 2, 2, 2], seed=3, foot_lock=lock)
        )
    return out


@pytest.mark.parametrize("make", [deepmimic_graph, cmu_graph], ids=["deepmimic", "cmu"])
def test_foot_lock_reduces_blend_skate_and_keeps_the_rest(make) -> None:
    g = make()
    k = g.window
    rule = contact_rule(g)
    total_l = total_f = 0.0
    samples = 0
    for locked, free in zip(walks(g, True), walks(g, False), strict=True):
        assert locked.blend_starts == free.blend_starts and locked.labels == free.labels
        a, b, n = blend_skate(locked, free, rule, k)
        total_l, total_f, samples = total_l + a, total_f + b, samples + n
        wl, wf = locked.motion.world_positions(), free.motion.world_positions()
        # Bone lengths: parent-child distances unchanged.
        parents = np.array(free.motion.parents)
        kids = np.flatnonzero(parents >= 0)
        ll = np.linalg.norm(wl[:, kids] - wl[:, parents[kids]], axis=2)
        lf = np.linalg.norm(wf[:, kids] - wf[:, parents[kids]], axis=2)
        np.testing.assert_allclose(ll, lf, rtol=1e-6, atol=0)
        # Frames outside blends and their carried locks are the unlocked walk's, bit for bit.
        touched = np.zeros(free.motion.frame_count, dtype=bool)
        for s in free.blend_starts:
            touched[s : s + 2 * k + EASE] = True
        ql, qf = locked.motion.local_rotations(), free.motion.local_rotations()
        np.testing.assert_array_equal(ql[~touched], qf[~touched])
        np.testing.assert_array_equal(wl[~touched], wf[~touched])
        np.testing.assert_array_equal(
            locked.motion.local_translations(), free.motion.local_translations()
        )
        assert np.isfinite(ql).all()
        assert (ql != qf).any(), "the lock changed nothing"
    print(
        f"{make.__name__}: blend skate locked {total_l:.4g} vs unlocked {total_f:.4g} "
        f"({samples} contact samples, mean {total_l / samples:.4g} vs {total_f / samples:.4g}"
        f" units/s)"
    )
    assert samples > 50
    # Measured: DeepMimic 0.73x, CMU 01_01 0.80x (the lock holds only feet planted in both
    # poses of a blend, and lets go rather than add velocity jumps; see the core's
    # LOCK_CARRY and LockLimits).
    assert total_l < 0.85 * total_f
