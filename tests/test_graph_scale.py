"""Library-scale builds: the nearest-window search against all pairs, the per-window bound
against brute force, height thresholds, and the scale library the benchmark builds on."""

from __future__ import annotations

import os
from collections import defaultdict
from pathlib import Path

import augmg
import numpy as np
import pytest

from tools.scale_library import scale_library

REPO = Path(__file__).resolve().parents[1]
DATA = Path(os.environ.get("AUGMG_DATA", REPO / ".." / "shared" / "data"))
ICLONE = DATA / "mocap" / "cmu_iclone"


@pytest.fixture(scope="module")
def iclone() -> list[augmg.Motion]:
    """The 100-joint iClone clips at 30 fps."""
    clips = [augmg.load_bvh(ICLONE / f"002_{n:02d}.bvh").resample(30.0) for n in (5, 6, 7)]
    assert {len(c.joint_names) for c in clips} == {100}
    return clips


@pytest.fixture(scope="module")
def library(iclone: list[augmg.Motion]) -> list[augmg.Motion]:
    return scale_library(iclone, 6000, seed=3)


def test_the_scale_library_varies_its_sources(iclone, library) -> None:
    assert sum(c.frame_count for c in library) == 6000
    again = scale_library(iclone, 6000, seed=3)
    for a, b in zip(library, again, strict=True):
        assert np.array_equal(a.local_rotations(), b.local_rotations())
    other = scale_library(iclone, 6000, seed=4)
    assert not np.array_equal(library[0].local_rotations(), other[0].local_rotations()[:1])
    # No library frame repeats a source frame: every pose differs from every source pose.
    source = np.concatenate([c.local_rotations()[:, 1:] for c in iclone])
    for clip in library[:3]:
        q = clip.local_rotations()[::37, 1:]
        dots = np.abs(np.einsum("fjc,gjc->fgj", q, source)).min(axis=2)
        assert dots.max() < 1.0 - 1e-9
    # Bones keep their lengths; the figure stays on its floor.
    for clip in library:
        lengths = np.linalg.norm(clip.offsets(), axis=1)
        assert np.allclose(lengths, np.linalg.norm(iclone[0].offsets(), axis=1))
        low = clip.world_positions()[..., 1].min()
        assert abs(low - iclone[0].world_positions()[..., 1].min()) < 0.2 * clip.rest_height()


def test_nearest_builds_find_the_all_pairs_transitions(library) -> None:
    labels = [["a"] * c.frame_count for c in library]
    exact, value = augmg.select_transitions(library, labels, threshold="4%h")
    near, near_value = augmg.select_transitions(
        library, labels, threshold="4%h", candidates="nearest"
    )
    assert value == near_value
    cost = {t[:4]: t[4] for t in exact}
    assert all(cost[t[:4]] == t[4] for t in near)
    assert len(exact) > 500 and len(near) >= 0.99 * len(exact)


def test_the_per_window_bound_against_brute_force(library) -> None:
    # Two labels, changing within clips.
    labels = [["a" if (f // 90) % 2 else "b" for f in range(c.frame_count)] for c in library]
    every, _ = augmg.select_transitions(library, labels, threshold="4%h")
    kept, _ = augmg.select_transitions(library, labels, threshold="4%h", per_window=2)
    near, _ = augmg.select_transitions(
        library, labels, threshold="4%h", per_window=2, candidates="nearest"
    )
    groups = defaultdict(list)
    for t in every:
        groups[(t[0], t[1] // 10, labels[t[2]][t[3]])].append(t)
    want = sorted(t[:4] for g in groups.values() for t in sorted(g, key=lambda t: t[4])[:2])
    assert sorted(t[:4] for t in kept) == want and len(kept) < len(every)
    assert len(set(want) & {t[:4] for t in near}) >= 0.99 * len(want)


def test_a_height_threshold_in_the_summary(iclone) -> None:
    labels = [["a"] * c.frame_count for c in iclone]
    g = augmg.MotionGraph.build(iclone, labels, threshold="6%h")
    s = g.summary()
    assert s["threshold_height"] == pytest.approx(0.06)
    # The closed form: D of joints f h apart is f^2 h^2 k sum(w).
    h = iclone[0].rest_height()
    assert s["threshold"] == pytest.approx(0.06**2 * h**2 * 10 * sum(g.weights))
    near = augmg.MotionGraph.build(iclone, labels, candidates="nearest").summary()
    assert near["threshold_height"] == pytest.approx(0.04)  # the nearest search's default
    pct = augmg.MotionGraph.build(iclone, labels, threshold="25%").summary()
    assert np.sqrt(pct["threshold"] / (10 * sum(g.weights))) / h == pytest.approx(
        pct["threshold_height"]
    )


@pytest.mark.parametrize(
    ("kwargs", "words"),
    [
        ({"threshold": "25%", "candidates": "nearest"}, "percentile"),
        ({"threshold": "4%h", "candidates": "near"}, "candidates 'near'"),
        ({"threshold": "101%h"}, "0 to 100"),
        ({"threshold": "x%h"}, "percentage of the height"),
        ({"threshold": "4%h", "per_window": 0}, "per_window"),
    ],
)
def test_bad_build_options_are_errors(iclone, kwargs, words) -> None:
    labels = [["a"] * c.frame_count for c in iclone]
    with pytest.raises(ValueError, match=words):
        augmg.MotionGraph.build(iclone, labels, **kwargs)


def test_an_executor_runs_only_all_pairs(iclone) -> None:
    from concurrent.futures import ThreadPoolExecutor

    labels = [["a"] * c.frame_count for c in iclone]
    with ThreadPoolExecutor(1) as pool, pytest.raises(ValueError, match="all-pairs"):
        augmg.MotionGraph.build(
            iclone, labels, threshold="4%h", candidates="nearest", executor=pool
        )


def test_hostile_bounds_and_thresholds(iclone) -> None:
    labels = [["a"] * c.frame_count for c in iclone]
    huge = augmg.MotionGraph.build(
        iclone, labels, threshold="4%h", candidates="nearest", per_window=2**63 - 1
    )
    free = augmg.MotionGraph.build(iclone, labels, threshold="4%h", candidates="nearest")
    assert huge.transitions() == free.transitions()
    for bad in ("nan%h", "inf%h", "1e400%h", "%h", "4%x"):
        with pytest.raises(ValueError, match="threshold"):
            augmg.MotionGraph.build(iclone, labels, threshold=bad)
