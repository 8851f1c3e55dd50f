"""The graph build on an executor (``MotionGraph.build(executor=...)``): a process pool and a
Dask LocalCluster of two worker processes give the graph the local build gives; progress
counts the parts; bad parts are refused."""

from __future__ import annotations

import multiprocessing
import os
import subprocess
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import augmg
import pytest
from augmg import _native

ACTIONS = ("walk", "run", "jump", "punch", "kick")


@pytest.fixture(scope="module")
def clips(data_dir: Path) -> list[augmg.Motion]:
    bvh = data_dir / "mocap" / "deepmimic" / "bvh"
    return [augmg.load_bvh(bvh / f"humanoid3d_{a}.bvh") for a in ACTIONS]


def same_graph(a: augmg.MotionGraph, b: augmg.MotionGraph) -> None:
    assert a.summary() == b.summary()
    assert a.transitions() == b.transitions()
    assert a.histogram()[1].tolist() == b.histogram()[1].tolist()
    wa = a.walk_detailed(["walk", "jump", "run"], [2.0, 1.5, 2.0], seed=3)
    wb = b.walk_detailed(["walk", "jump", "run"], [2.0, 1.5, 2.0], seed=3)
    assert wa.sources == wb.sources and wa.segments == wb.segments


def test_a_process_pool_builds_the_local_graph(clips: list[augmg.Motion]) -> None:
    local = augmg.MotionGraph.build(clips, list(ACTIONS), threshold="40%")
    progress = augmg.Progress()
    with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as pool:
        split = augmg.MotionGraph.build(
            clips, list(ACTIONS), threshold="40%", executor=pool, progress=progress
        )
    same_graph(local, split)
    assert progress.fraction == 1.0
    # A forking pool would deadlock in the workers' native thread pool: refused up front.
    with (
        ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("fork")) as pool,
        pytest.raises(ValueError, match="spawn"),
    ):
        augmg.MotionGraph.build(clips, list(ACTIONS), executor=pool)


def test_a_dask_cluster_builds_the_local_graph(clips: list[augmg.Motion]) -> None:
    distributed = pytest.importorskip("distributed")
    local = augmg.MotionGraph.build(clips, list(ACTIONS), window=8, threshold="30%")
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        assert len(client.scheduler_info()["workers"]) == 2
        pids = set(client.run(os.getpid).values())
        assert len(pids) == 2 and os.getpid() not in pids  # two other processes
        split = augmg.MotionGraph.build(
            clips, list(ACTIONS), window=8, threshold="30%", executor=client.get_executor()
        )
    same_graph(local, split)


def test_parts_that_do_not_fit_are_refused(clips: list[augmg.Motion]) -> None:
    labels = [[a] * m.frame_count for a, m in zip(ACTIONS, clips, strict=True)]
    plan, count = _native.graph_build_plan(clips, labels)
    assert count == len(clips)
    parts = [_native.graph_build_part(plan, k) for k in range(count)]
    assert _native.MotionGraph.from_parts(plan, parts).summary()["clips"] == count
    with pytest.raises(ValueError, match="missing"):
        _native.MotionGraph.from_parts(plan, parts[:-1])
    with pytest.raises(ValueError, match="not a graph-build-part"):
        _native.MotionGraph.from_parts(plan, [plan, *parts[1:]])
    with pytest.raises(ValueError, match="candidates of clip 9"):
        _native.graph_build_part(plan, 9)


def test_the_cli_builds_on_a_scheduler(data_dir: Path, tmp_path: Path) -> None:
    """``python -m augmg graph build ... --scheduler ADDRESS``: the cluster's workers build
    the parts of the graph the local build makes."""
    distributed = pytest.importorskip("distributed")
    bvh = data_dir / "mocap" / "deepmimic" / "bvh"
    paths = [str(bvh / f"humanoid3d_{a}.bvh") for a in ACTIONS[:3]]
    labels = [x for a in ACTIONS[:3] for x in ("--label", a)]
    out = tmp_path / "g.augmg"
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        done = subprocess.run(
            [sys.executable, "-m", "augmg", "graph", "build", *paths, *labels, "--out", str(out),
             "--scheduler", cluster.scheduler_address, "--quiet"],
            capture_output=True, text=True, timeout=600,
        )  # fmt: skip
    assert done.returncode == 0, done.stderr
    local = augmg.MotionGraph.build([augmg.load_bvh(p) for p in paths], list(ACTIONS[:3]))
    same_graph(augmg.MotionGraph.load(out), local)
