"""Motion graph Python API against independent references (brute force, closed forms)."""

from __future__ import annotations

import os
from pathlib import Path

import augmg
import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
DATA = Path(os.environ.get("AUGMG_DATA", REPO / ".." / "shared" / "data"))
DM = DATA / "mocap" / "deepmimic" / "bvh"


def clip(name: str) -> augmg.Motion:
    return augmg.load_bvh(DM / f"humanoid3d_{name}.bvh")


def brute_distance(
    a: augmg.Motion, b: augmg.Motion, w: np.ndarray, i: int, j: int, k: int
) -> float:
    """Dense search over theta (then golden-section refinement), exact translation."""
    p = a.world_positions()[i - k + 1 : i + 1].reshape(-1, 3)
    q = b.world_positions()[j : j + k].reshape(-1, 3)
    ww = np.tile(w, k)

    def cost(theta: float) -> float:
        c, s = np.cos(theta), np.sin(theta)
        rq = np.stack([q[:, 0] * c + q[:, 2] * s, q[:, 1], -q[:, 0] * s + q[:, 2] * c], axis=1)
        t = (ww[:, None] * (p - rq)).sum(0) / ww.sum()
        t[1] = 0.0
        return float((ww * ((p - rq - t) ** 2).sum(1)).sum())

    grid = np.linspace(0, 2 * np.pi, 1441)[:-1]
    values = [cost(t) for t in grid]
    best = int(np.argmin(values))
    lo, hi = grid[best] - 2 * np.pi / 1440, grid[best] + 2 * np.pi / 1440
    g = (np.sqrt(5) - 1) / 2
    for _ in range(80):
        m1, m2 = hi - g * (hi - lo), lo + g * (hi - lo)
        if cost(m1) < cost(m2):
            hi = m2
        else:
            lo = m1
    return min(cost((lo + hi) / 2), values[best])


@pytest.mark.parametrize(("na", "nb"), [("walk", "run"), ("kick", "punch")])
def test_distance_matrix_matches_brute_force(na: str, nb: str) -> None:
    a, b = clip(na).resample(30), clip(nb).resample(30)
    k = 8
    w = np.array(augmg.MotionGraph.build([a], ["x"], window=k).weights)
    d = augmg.distance_matrix(a, b, window=k, weights=w)
    assert d.shape == (a.frame_count, b.frame_count)
    assert np.isinf(d[: k - 1]).all() and np.isinf(d[:, b.frame_count - k + 1 :]).all()
    rng = np.random.default_rng(1)
    for _ in range(25):
        i = int(rng.integers(k - 1, a.frame_count))
        j = int(rng.integers(0, b.frame_count - k + 1))
        ref = brute_distance(a, b, w, i, j, k)
        assert abs(d[i, j] - ref) <= 1e-4 * max(ref, 1e-6), (i, j, d[i, j], ref)


def test_distance_is_invariant_to_floor_moves_of_either_clip() -> None:
    a, b = clip("walk"), clip("jump").resample(30)
    d = augmg.distance_matrix(a, b)
    for theta, shift in [(0.7, (1.5, -3.0)), (-2.9, (40.0, 12.0))]:
        c, s = np.cos(theta), np.sin(theta)
        about_y = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
        turned = b.converted(about_y, 1.0)
        t = turned.local_translations()
        t[:, 0, [0, 2]] += shift
        moved = augmg.Motion.from_arrays(
            turned.joint_names,
            turned.parents,
            turned.offsets(),
            t,
            turned.local_rotations(),
            turned.fps,
            channels=turned.channels(),
        )
        np.testing.assert_allclose(augmg.distance_matrix(a, moved), d, rtol=1e-7, atol=1e-9)
        np.testing.assert_allclose(
            augmg.distance_matrix(moved, a), augmg.distance_matrix(b, a), rtol=1e-7, atol=1e-9
        )


def test_distance_matrix_refuses_large_inputs_and_bad_weights() -> None:
    m = clip("walk").looped(200)
    assert m.frame_count > 5000
    with pytest.raises(ValueError, match="5000"):
        augmg.distance_matrix(m, clip("walk"))
    with pytest.raises(ValueError, match="weights"):
        augmg.distance_matrix(clip("walk"), clip("run"), weights=[1.0])


def graph() -> augmg.MotionGraph:
    clips = [clip("walk").looped(4), clip("run").looped(4), clip("jump"), clip("kick")]
    return augmg.MotionGraph.build(
        clips,
        ["walk", "run", "jump", "kick"],
        threshold="60%",
        pair_thresholds={("run", "jump"): "100%"},
    )


def test_transitions_are_local_minima_under_threshold() -> None:
    g = graph()
    s = g.summary()
    assert s["components"] == 1 and s["transitions"] > 0 and s["labels_dropped"] == []
    cache: dict[tuple[int, int], np.ndarray] = {}
    for a, i, b, j, cost in g.transitions():
        d = cache.setdefault((a, b), augmg.distance_matrix(g.clip(a), g.clip(b), g.window))
        assert abs(d[i, j] - cost) <= 1e-9 * (1 + cost)
        around = d[max(i - 1, 0) : i + 2, max(j - 1, 0) : j + 2]
        assert cost <= around.min() + 1e-12
        pair = (g.clip_labels(a)[i], g.clip_labels(b)[j])
        if pair != ("run", "jump"):
            assert cost <= s["threshold"] + 1e-12


def test_walk_follows_labels_same_seed_same_walk(tmp_path: Path) -> None:
    g = graph()
    w = g.walk_detailed(["walk", "run", "jump", "walk"], [2, 2, 2, 2], seed=3)
    assert w.motion.frame_count == 240 == len(w.labels)
    order = [label for label, start, end in w.segments if end - start >= 10]
    assert [x for n, x in enumerate(order) if n == 0 or order[n - 1] != x] == [
        "walk",
        "run",
        "jump",
        "walk",
    ]
    again = g.walk_detailed(["walk", "run", "jump", "walk"], [2, 2, 2, 2], seed=3)
    np.testing.assert_array_equal(again.motion.world_positions(), w.motion.world_positions())
    path = tmp_path / "g.augmg"
    g.save(path)
    loaded = augmg.MotionGraph.load(path)
    assert loaded.transitions() == g.transitions()
    third = loaded.walk_detailed(["walk", "run", "jump", "walk"], [2, 2, 2, 2], seed=3)
    np.testing.assert_array_equal(third.motion.world_positions(), w.motion.world_positions())
    r1, r2 = g.random_walk(5.0, seed=9), g.random_walk(5.0, seed=9)
    np.testing.assert_array_equal(r1.motion.local_rotations(), r2.motion.local_rotations())


def test_load_rejects_other_files(tmp_path: Path) -> None:
    bad = tmp_path / "x.augmg"
    bad.write_bytes(b"not a graph at all")
    with pytest.raises(ValueError, match="not an AugMG motion graph"):
        augmg.MotionGraph.load(bad)


def test_load_names_a_damaged_file_and_walks_stay_bounded(tmp_path: Path) -> None:
    g = augmg.MotionGraph.build([clip("walk").looped(2), clip("run").looped(2)], ["walk", "run"])
    path = tmp_path / "g.augmg"
    g.save(path)
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0x40
    damaged = tmp_path / "damaged.augmg"
    damaged.write_bytes(bytes(data))
    with pytest.raises(ValueError, match=r"damaged\.augmg: the motion graph file is damaged"):
        augmg.MotionGraph.load(damaged)
    with pytest.raises(ValueError, match="at most 3600"):
        g.random_walk(1e12)
    with pytest.raises(ValueError, match="at most 3600"):
        g.walk(["walk", "run"], [3000.0, 3000.0])


def test_cancelled_build_raises() -> None:
    progress = augmg.Progress()
    progress.cancel()
    with pytest.raises(augmg.Cancelled):
        augmg.MotionGraph.build([clip("walk"), clip("run")], ["walk", "run"], progress=progress)


def test_mismatched_skeletons_are_refused() -> None:
    cmu = augmg.load_bvh(DATA / "mocap" / "cmu_cgspeed" / "01_01.bvh")
    with pytest.raises(ValueError, match="another skeleton"):
        augmg.MotionGraph.build([clip("walk"), cmu], ["walk", "cmu"])
