"""tools.render.sources: every range of every source shows the action it is labelled with."""

from __future__ import annotations

import augmg
import numpy as np
import pytest

from tools.render import sources
from tools.render.dataset import DEFAULT_ACTIONS
from tools.render.performance import _unit_scale

BVH_SOURCES = ("cmu_iclone", "cmu_cgspeed", "assimp")


def _metres(motion) -> np.ndarray:
    """World positions in metres, Y up."""
    scale = _unit_scale(float(motion.rest_height()), None)
    return np.asarray(motion.world_positions(), dtype=np.float64) * scale


def _joints(motion, *keys: str) -> list[int]:
    return [i for i, n in enumerate(motion.joint_names) if any(k in n.lower() for k in keys)]


@pytest.fixture(scope="module")
def libraries(data_dir):
    return {s: sources.load_source_library(s, data_dir) for s in sources.SOURCES}


def test_sources_use_the_demo_action_names_on_one_skeleton(libraries) -> None:
    for source, library in libraries.items():
        assert set(library) <= set(DEFAULT_ACTIONS), source
        motions = [m for clips in library.values() for m in clips]
        assert len({(tuple(m.joint_names), tuple(m.parents)) for m in motions}) == 1, source
    assert set(libraries["deepmimic"]) == set(DEFAULT_ACTIONS)


def test_reroot_keeps_world_positions(data_dir) -> None:
    original = augmg.load_bvh(data_dir / "mocap/cmu_iclone/002_03.bvh")
    moved = sources.reroot(original)
    other = augmg.load_bvh(data_dir / "mocap/cmu_iclone/002_04.bvh")
    assert moved.joint_names == other.joint_names and moved.parents == other.parents
    np.testing.assert_allclose(
        moved.world_positions(), np.asarray(original.world_positions())[:, 1:], atol=1e-6
    )


def test_jumps_leave_the_floor(libraries) -> None:
    for source in BVH_SOURCES:
        for motion in libraries[source].get("jump", []):
            p = _metres(motion)
            feet = p[:, _joints(motion, "foot", "ankle"), 1].min(axis=1)
            air = feet > np.percentile(feet, 10) + 0.08
            assert 0.15 * motion.fps < air.sum() < 0.8 * motion.fps, (source, motion.name)
            assert not air[0] and not air[-1], (source, motion.name)


def test_punches_have_fast_hands_and_no_kicks(libraries) -> None:
    for source in BVH_SOURCES:
        for motion in libraries[source].get("punch", []):
            p = _metres(motion)
            hands = p[:, _joints(motion, "hand", "wrist")] - p[:, :1]
            speed = np.linalg.norm(np.diff(hands, axis=0), axis=2) * motion.fps
            assert speed.max() > 2.0, (source, motion.name)
            feet = p[:, _joints(motion, "foot", "ankle"), 1]
            assert feet.max() - feet.min() < 0.4, (source, motion.name)


def test_walks_and_runs_move_at_their_speed(libraries) -> None:
    for action, (lo, hi) in {"walk": (0.8, 2.2), "run": (2.2, 4.5)}.items():
        for motion in libraries["cmu_iclone"][action]:
            root = _metres(motion)[:, 0, [0, 2]]
            speed = np.linalg.norm(root[-1] - root[0]) * motion.fps / (motion.frame_count - 1)
            assert lo < speed < hi, (action, motion.name, speed)
