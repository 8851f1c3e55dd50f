"""The Motion Graph section on a library of 100,000 frames: the nearest-window build shows
progress, cancels leaving the scene as it was, and its walks follow label sequences.

The library: variants of the DeepMimic walk, run, jump, kick and punch (``tools.scale_library``:
time-warped, mirrored, turned, noisy), written as BVH files the section's clip list reads.
"""

from __future__ import annotations

import os
import time
from collections import Counter
from pathlib import Path

import augmg
import pytest

from tools.scale_library import scale_library

REPO = Path(__file__).resolve().parents[1]
DATA = Path(os.environ.get("AUGMG_DATA", REPO / ".." / "shared" / "data"))
BVH = DATA / "mocap" / "deepmimic" / "bvh"
ACTIONS = ("walk", "run", "jump", "kick", "punch")
FRAMES = 100_000

pytestmark = [pytest.mark.blender]


@pytest.fixture(scope="module")
def library(tmp_path_factory) -> list[tuple[Path, str]]:
    """(BVH file, label) of every library clip."""
    sources = []
    for action in ACTIONS:
        m = augmg.load_bvh(BVH / f"humanoid3d_{action}.bvh").resample(30.0)
        sources.append(m.looped(4) if action in ("walk", "run") else m)
    folder = tmp_path_factory.mktemp("library")
    out = []
    for k, clip in enumerate(scale_library(sources, FRAMES, seed=1)):
        path = folder / f"clip_{k:04d}.bvh"
        clip.to_bvh(path)
        out.append((path, clip.name.split("~")[0].removeprefix("humanoid3d_")))
    return out


def add_library(bpy, library):
    s = bpy.context.scene.augmg_graph
    for path, label in library:
        assert bpy.ops.augmg.graph_clip_add_files(filepath=str(path)) == {"FINISHED"}
        s.clips[-1].label = label
    s.threshold, s.candidates, s.per_window = "16%h", "NEAREST", 8
    return s


def run_job(addon, scene, job, cancel_at=None):
    """Runs `job` as the modal operator does; returns the progress fractions seen."""
    addon.common.jobs.add(scene, job)
    seen = []
    try:
        job.start()
        while not job.done:
            seen.append(job.progress.fraction)
            if cancel_at is not None and seen[-1] >= cancel_at:
                job.progress.cancel()
            time.sleep(0.05)
        job.join(600)
    finally:
        addon.common.jobs.remove(job)
    return seen


def test_a_100k_frame_library_builds_with_progress_cancels_and_walks(blank, addon, library):
    bpy = blank
    scene = bpy.context.scene
    s = add_library(bpy, library)

    # Cancelled part-way: no graph, the scene as it was.
    job = addon.graph.jobs.prepare_build(scene)
    assert sum(c.frame_count for c in job.clips) == FRAMES
    seen = run_job(addon, scene, job, cancel_at=0.2)
    assert job.cancelled and job.graph is None and job.error is None
    assert max(seen) < 1.0 and addon.common.store.graphs.in_memory(scene) is None
    assert (s.graph_key, s.transitions, s.nodes) == ("", 0, 0)

    # Built: progress rises to the end; the section shows the graph.
    job = addon.graph.jobs.prepare_build(scene)
    seen = run_job(addon, scene, job)
    assert job.error is None and job.graph is not None
    assert seen == sorted(seen) and len(set(seen)) > 3
    addon.graph.jobs.show_graph(scene, job.graph)
    summary = job.graph.summary()
    # (BVH keeps the frame time to microseconds: at 30 fps a clip may lose a frame or two.)
    assert 0.98 * FRAMES <= summary["frames"] <= FRAMES and s.frames == summary["frames"]
    assert s.threshold_height == pytest.approx(16.0)
    assert summary["transitions"] > 1000 and summary["components"] == 1
    # At most 8 transitions to each label leave any window of 10 source frames.
    g = job.graph
    named = {c: g.clip_labels(c) for c in range(len(g.clip_names))}
    windows = Counter((a, i // 10, named[b][j]) for a, i, b, j, _ in g.transitions())
    assert max(windows.values()) <= 8

    # A walk onto an armature follows its labels, as the graph's own walk does.
    path = str(BVH / "humanoid3d_walk.bvh")
    assert bpy.ops.augmg.import_mocap(filepath=path) == {"FINISHED"}
    obj = bpy.context.view_layer.objects.active
    labels = [a for a in ("walk", "run", "walk") if a in job.graph.labels]
    assert labels == ["walk", "run", "walk"], job.graph.labels
    sequence = ", ".join(f"{a}:2" for a in labels)
    assert bpy.ops.augmg.graph_walk(sequence=sequence, seed=0) == {"FINISHED"}
    walk = job.graph.walk_detailed(labels, [2.0] * 3, seed=0)
    assert [seg[0] for seg in walk.segments] == labels
    got = [(m.name, m.frame) for m in scene.timeline_markers]
    assert got == [(label, 1 + start) for label, start, _ in walk.segments]
    assert tuple(obj.animation_data.action.frame_range) == (1, walk.motion.frame_count)
