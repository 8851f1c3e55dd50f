"""The sidebar's Motion Graph section: clip list, build (sync, cancel), counts, histogram image,
graph files, and walks written onto armatures as new Actions with timeline markers.

Clips: DeepMimic BVH conversions (walk and run unrolled to 4 cycles, jump, kick, punch). At the
API's default 25% threshold run, jump, kick and punch get pruned, so the walk tests use 75%
with a 100% threshold for run -> jump (the pair the walk needs most).
"""

from __future__ import annotations

import math
import os
import struct
import time
import zlib
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from blend_state import action_keys
from ui_recorder import Recorder, draw, operators_in

REPO = Path(__file__).resolve().parents[1]
DATA = Path(os.environ.get("AUGMG_DATA", REPO / ".." / "shared" / "data"))
BVH = DATA / "mocap" / "deepmimic" / "bvh"
JSON = DATA / "mocap" / "deepmimic" / "json"
CMU = DATA / "mocap" / "cmu_cgspeed" / "01_01.bvh"
CLIPS = {"walk": 4, "run": 4, "jump": 1, "kick": 1, "punch": 1}  # label -> loop cycles
SEQUENCE = "walk:2, run:2, jump:1.5, walk:2"
WALK_LABELS = ["walk", "run", "jump", "walk"]
POS_TOL = 1e-4  # x skeleton height

pytestmark = [pytest.mark.blender]


def clip_path(label):
    return BVH / f"humanoid3d_{label}.bvh"


def add_file_clips(bpy, clips=CLIPS):
    settings = bpy.context.scene.augmg_graph
    for label, loops in clips.items():
        assert bpy.ops.augmg.graph_clip_add_files(filepath=str(clip_path(label))) == {"FINISHED"}
        item = settings.clips[-1]
        assert (item.kind, item.label) == ("FILE", f"humanoid3d_{label}")
        item.label = label
        item.loop_cycles = loops
    return settings


def walk_settings(bpy):
    """The clip list and settings the walk tests build from."""
    settings = add_file_clips(bpy)
    settings.threshold = "75%"
    assert bpy.ops.augmg.graph_pair_add(source="run", target="jump", threshold="100%") == {
        "FINISHED"
    }
    return settings


def import_armature(bpy, label="walk", scale=1.0):
    path = str(clip_path(label))
    assert bpy.ops.augmg.import_mocap(filepath=path, global_scale=scale) == {"FINISHED"}
    return bpy.context.view_layer.objects.active


def action_snapshot(action):
    curves = action_keys(action)
    return (action.name, [s.identifier for s in action.slots], curves)


SUMMARY_PROPS = (
    "graph_key",
    "status",
    "nodes",
    "edges",
    "transitions",
    "augmented_count",
    "components",
    "nodes_before",
    "edges_before",
    "components_before",
    "frames",
    "threshold_value",
    "threshold_height",
    "labels",
    "labels_dropped",
)


def scene_state(bpy):
    """What a graph operator could change: data-blocks, markers, frame range and rate, the
    graph settings' results, each object's active Action and every Action's keys, pixels."""
    scene = bpy.context.scene
    s = scene.augmg_graph
    images = {}
    for img in bpy.data.images:
        buf = np.empty(len(img.pixels), dtype=np.float32)
        img.pixels.foreach_get(buf)
        images[img.name] = buf.tobytes()
    return {
        "counts": {
            k: len(getattr(bpy.data, k)) for k in ("objects", "armatures", "actions", "images")
        },
        "markers": [(m.name, m.frame) for m in scene.timeline_markers],
        "scene": (scene.frame_start, scene.frame_end, scene.render.fps, scene.render.fps_base),
        "results": {k: getattr(s, k) for k in SUMMARY_PROPS},
        "histogram": s.histogram.name if s.histogram else None,
        "active": {
            o.name: (
                o.animation_data.action.name
                if o.animation_data and o.animation_data.action
                else None
            )
            for o in bpy.data.objects
        },
        "actions": {a.name: action_snapshot(a) for a in bpy.data.actions},
        "images": images,
    }


def pose_heads(obj, scene, frames):
    """Evaluated bone heads (armature space) by bone name at the given frames."""
    names = [pb.name for pb in obj.pose.bones]
    buf = np.empty(len(names) * 3, dtype=np.float32)
    out = np.empty((len(frames), len(names), 3))
    for i, f in enumerate(frames):
        scene.frame_set(f)
        obj.pose.bones.foreach_get("head", buf)
        out[i] = buf.reshape(-1, 3)
    return names, out


def blender_positions(addon, motion, scale=1.0):
    basis = addon.common.space.conversion_matrix("-Z", "Y")
    return scale * np.einsum("ij,fkj->fki", basis, motion.world_positions())


def assert_follows(addon, bpy, obj, motion, frame_start, frames, scale=1.0):
    names, heads = pose_heads(obj, bpy.context.scene, [frame_start + f for f in frames])
    want = blender_positions(addon, motion, scale)[frames]
    idx = [list(motion.joint_names).index(n) for n in names]
    err = np.abs(heads - want[:, idx]).max() / (scale * motion.rest_height())
    assert err < POS_TOL, f"bone heads differ from the walk's FK by {err:.2e} x height"
    return err


# --------------------------------------------------------------------------------------------
# UI: a recording layout (panels cannot draw without a window)


# --------------------------------------------------------------------------------------------
# Tests


def test_registered_in_the_augmg_tab(blank, addon):
    bpy = blank
    names = [
        "AUGMG_PT_motion_graph",
        "AUGMG_PT_motion_graph_pairs",
        "AUGMG_PT_motion_graph_result",
        "AUGMG_PT_motion_graph_walk",
    ]
    for name in names:
        panel = getattr(bpy.types, name)
        assert (panel.bl_space_type, panel.bl_region_type, panel.bl_category) == (
            "VIEW_3D",
            "UI",
            "AugMG",
        )
    assert bpy.types.AUGMG_PT_motion_graph.bl_label == "Motion Graph"
    for name in names[1:]:
        assert getattr(bpy.types, name).bl_parent_id == "AUGMG_PT_motion_graph"
    assert hasattr(bpy.types, "AUGMG_UL_graph_clips") and hasattr(bpy.types, "AUGMG_UL_graph_pairs")
    assert isinstance(bpy.context.scene.augmg_graph, addon.graph.props.AUGMG_PG_graph_settings)
    for cls in addon.graph.ops.classes:
        writes = ("save_histogram", "save_picture")
        if cls.__name__ != "AUGMG_OT_graph_build_cancel" and not cls.bl_idname.endswith(writes):
            assert cls.bl_options == {"REGISTER", "UNDO"}, cls.bl_idname
    assert addon.common.store.on_load_pre in bpy.app.handlers.load_pre
    # Nothing to walk with, remove, cancel or save yet.
    assert not bpy.ops.augmg.graph_walk.poll()
    assert not bpy.ops.augmg.graph_clip_remove.poll()
    assert not bpy.ops.augmg.graph_clip_add_action.poll()
    assert not bpy.ops.augmg.graph_build_cancel.poll()
    assert not bpy.ops.augmg.graph_save.poll()
    assert not bpy.ops.augmg.graph_save_histogram.poll()
    assert not bpy.ops.augmg.graph_save_picture.poll()
    assert bpy.ops.augmg.graph_build.poll()


def test_panels_draw_and_hand_walk_settings_to_the_operator(blank, addon):
    bpy = blank
    ctx = bpy.context
    log = draw(bpy, bpy.types.AUGMG_PT_motion_graph, ctx)
    assert ("list", "AUGMG_UL_graph_clips", "clips") in log
    assert operators_in(log) == [
        "augmg.graph_clip_add_action",
        "augmg.graph_clip_add_files",
        "augmg.graph_clip_remove",
        "augmg.graph_build",
    ]
    shown = {e[1] for e in log if e[0] == "prop"}
    assert shown == {"window", "fps", "threshold", "candidates", "per_window", "graph_path"}

    add_file_clips(bpy, {"walk": 4})
    log = draw(bpy, bpy.types.AUGMG_PT_motion_graph, ctx)
    shown = {e[1] for e in log if e[0] == "prop"}
    assert {"kind", "filepath", "label", "loop_cycles"} <= shown  # the active clip's details
    # The list rows: name, editable label, loop count.
    s = ctx.scene.augmg_graph
    row_log = []
    icons = set(bpy.types.UILayout.bl_rna.functions["prop"].parameters["icon"].enum_items.keys())
    for layout_type in ("DEFAULT", "GRID"):
        bpy.types.AUGMG_UL_graph_clips.draw_item(
            SimpleNamespace(layout_type=layout_type), ctx, Recorder(icons, row_log), s,
            s.clips[0], 0, s, "clip_index", 0,
        )  # fmt: skip
    assert ("label", "humanoid3d_walk") in row_log and ("label", "x4") in row_log
    assert ("prop", "label") in row_log

    pair = s.pairs.add()
    pair.source, pair.target = "walk", "walk"
    pair_log = []
    bpy.types.AUGMG_UL_graph_pairs.draw_item(
        SimpleNamespace(layout_type="DEFAULT"), ctx, Recorder(icons, pair_log), s, s.pairs[0],
        0, s, "pair_index", 0,
    )  # fmt: skip
    assert [e[1] for e in pair_log if e[0] == "prop"] == ["source", "target", "threshold"]
    log = draw(bpy, bpy.types.AUGMG_PT_motion_graph_pairs, ctx)
    assert operators_in(log) == ["augmg.graph_pair_add", "augmg.graph_pair_remove"]

    # While a build runs the panel shows its progress and a Cancel button instead of Build.
    job = addon.graph.jobs.prepare_build(ctx.scene)
    addon.common.jobs.add(ctx.scene, job)
    try:
        log = draw(bpy, bpy.types.AUGMG_PT_motion_graph, ctx)
        assert any(e[0] == "progress" for e in log)
        assert "augmg.graph_build_cancel" in operators_in(log)
        assert "augmg.graph_build" not in operators_in(log)
        assert not bpy.ops.augmg.graph_build.poll()  # one build per scene at a time
    finally:
        addon.common.jobs.remove(job)

    log = draw(bpy, bpy.types.AUGMG_PT_motion_graph_result, ctx)
    assert ("label", "No graph yet") in log
    assert operators_in(log) == [
        "augmg.graph_save_histogram",
        "augmg.graph_save_picture",
        "augmg.graph_save",
        "augmg.graph_load",
    ]

    s.sequence, s.seed, s.frame_start = "walk:1", 7, 11
    s.use_fps_scale, s.update_scene_duration, s.augmented = True, True, "FORCE"
    log = draw(bpy, bpy.types.AUGMG_PT_motion_graph_walk, ctx)
    ops = [e for e in log if e[0] == "operator"]
    assert [e[1] for e in ops] == ["augmg.graph_walk"]
    handed = vars(ops[0][2])
    assert set(handed) == set(addon.graph.props.WALK_SETTINGS)
    assert set(handed) <= set(bpy.ops.augmg.graph_walk.get_rna_type().properties.keys())
    assert handed == {
        "sequence": "walk:1",
        "seed": 7,
        "foot_lock": True,
        "augmented": "FORCE",
        "frame_start": 11,
        "use_fps_scale": True,
        "update_scene_fps": False,
        "update_scene_duration": True,
        "retarget": False,
    }
    assert {e[1] for e in log if e[0] == "prop"} == set(addon.graph.props.WALK_SETTINGS)
    assert ("label", "Make the target armature active") in log


def test_nearest_windows_build_finds_the_all_pairs_transitions(blank, addon):
    bpy = blank
    scene = bpy.context.scene
    s = walk_settings(bpy)
    assert bpy.ops.augmg.graph_pair_remove() == {"FINISHED"}
    s.threshold = "15%h"
    built = {}
    for mode in ("ALL", "NEAREST"):
        s.candidates = mode
        assert bpy.ops.augmg.graph_build() == {"FINISHED"}
        graph = addon.common.store.graphs.in_memory(scene)
        built[mode] = graph.summary()
        assert s.threshold_height == pytest.approx(15.0)
        assert s.transitions == built[mode]["transitions"]
    assert built["ALL"]["threshold"] == pytest.approx(built["NEAREST"]["threshold"])
    kept = built["NEAREST"]["transitions_selected"] / built["ALL"]["transitions_selected"]
    assert built["ALL"]["transitions_selected"] > 20 and 0.99 <= kept <= 1.0
    # The bound: at most that many transitions to each label leave each window of frames.
    s.per_window = 1
    assert bpy.ops.augmg.graph_build() == {"FINISHED"}
    graph = addon.common.store.graphs.in_memory(scene)
    named = {c: graph.clip_labels(c) for c in range(len(graph.clip_names))}
    windows = [(a, i // s.window, named[b][j]) for a, i, b, j, _ in graph.transitions()]
    assert windows and len(windows) == len(set(windows))


def test_build_from_files_then_walk_onto_an_imported_armature(blank, addon):
    bpy = blank
    scene = bpy.context.scene
    obj = import_armature(bpy)
    old = obj.animation_data.action
    old_snap = action_snapshot(old)
    settings = walk_settings(bpy)

    assert bpy.ops.augmg.graph_build() == {"FINISHED"}
    graph = addon.common.store.graphs.in_memory(scene)
    assert graph is not None
    summary = graph.summary()
    for name in ("nodes", "edges", "transitions", "components", "nodes_before", "frames"):
        assert getattr(settings, name) == summary[name], name
    assert settings.nodes > 100 and settings.components == 1
    assert settings.labels == "walk, run, jump, kick, punch" and settings.labels_dropped == ""
    assert settings.threshold_value == pytest.approx(summary["threshold"])
    assert graph.clip_names and len(graph.clip_names) == 5
    assert graph.clip(0).frame_count > 3 * graph.clip(2).frame_count / 2  # walk looped 4x

    # The histogram: the right size, bars, the red threshold line, packed into the file.
    img = settings.histogram
    assert img is not None and tuple(img.size) == (
        addon.graph.histogram.WIDTH,
        addon.graph.histogram.HEIGHT,
    )
    assert img.packed_file is not None
    rgba = addon.common.images.image_rgba(img)
    colours = {tuple(c) for c in np.round(rgba.reshape(-1, 4)[:, :3] * 20).astype(int)}
    assert len(colours) >= 5
    red = (rgba[..., 0] > 0.8) & (rgba[..., 1] < 0.3)
    red_cols = np.flatnonzero(red.any(axis=0))
    edges = graph.histogram()[0]
    x = addon.graph.histogram.threshold_position(edges, summary["threshold"])
    plot_w = addon.graph.histogram.WIDTH - 2 * addon.graph.histogram._MARGIN
    assert abs(red_cols.mean() - (addon.graph.histogram._MARGIN + x * (plot_w - 1))) <= 1.5
    log = draw(bpy, bpy.types.AUGMG_PT_motion_graph_result, bpy.context)
    assert ("icon_of", img.name) in log and any(e[0] == "icon" for e in log)
    assert any(e[0] == "label" and e[1].startswith(f"Nodes {settings.nodes}") for e in log)

    n_actions = len(bpy.data.actions)
    assert bpy.ops.augmg.graph_walk.poll()
    assert bpy.ops.augmg.graph_walk(sequence=SEQUENCE, seed=3) == {"FINISHED"}
    new = obj.animation_data.action
    assert new is not old and len(bpy.data.actions) == n_actions + 1
    assert new.name == "Walk walk-run-jump-walk"
    assert action_snapshot(old) == old_snap  # the imported Action is untouched...
    assert old.use_fake_user  # ...and kept in the file

    walk = graph.walk_detailed(WALK_LABELS, [2, 2, 1.5, 2], seed=3)  # same seed, same walk
    assert [seg[0] for seg in walk.segments] == WALK_LABELS
    got = [(m.name, m.frame) for m in scene.timeline_markers]
    assert got == [(label, 1 + start) for label, start, _ in walk.segments]
    assert tuple(new.frame_range) == (1, walk.motion.frame_count)
    last = walk.motion.frame_count - 1
    frames = sorted({0, 17, *(s for _, s, _ in walk.segments[1:]), *walk.blend_starts[:3], last})
    assert_follows(addon, bpy, obj, walk.motion, 1, frames)


def test_walk_options_frames_rate_and_duration(blank, addon):
    bpy = blank
    scene = bpy.context.scene
    obj = import_armature(bpy)
    walk_settings(bpy)
    assert bpy.ops.augmg.graph_build() == {"FINISHED"}
    graph = addon.common.store.graphs.in_memory(scene)
    walk = graph.walk_detailed(WALK_LABELS, [2, 2, 1.5, 2], seed=0)
    n = walk.motion.frame_count
    assert scene.render.fps == 24 and scene.frame_end == 250

    # Resampled to the scene's 24 fps, from frame 10: markers on the scaled segment starts.
    assert bpy.ops.augmg.graph_walk(sequence=SEQUENCE, frame_start=10, use_fps_scale=True) == {
        "FINISHED"
    }
    first = obj.animation_data.action
    resampled = walk.motion.resample(24.0)
    assert tuple(first.frame_range) == (10, 10 + resampled.frame_count - 1)
    got = [(m.name, m.frame) for m in scene.timeline_markers]
    assert got == [(lab, 10 + round(s * 24 / 30)) for lab, s, _ in walk.segments]
    assert_follows(addon, bpy, obj, resampled, 10, [0, 40, resampled.frame_count - 1])
    assert scene.render.fps == 24 and scene.frame_end == 250  # the scene is left alone
    first_snap = action_snapshot(first)

    # Scene rate and duration follow the walk; a second walk is a second new Action.
    assert bpy.ops.augmg.graph_walk(
        sequence=SEQUENCE, frame_start=200, update_scene_fps=True, update_scene_duration=True
    ) == {"FINISHED"}
    second = obj.animation_data.action
    assert second is not first and action_snapshot(first) == first_snap and first.use_fake_user
    assert (scene.render.fps, scene.render.fps_base) == (30, 1.0)
    assert scene.frame_end == 200 + n - 1
    assert len(scene.timeline_markers) == 8  # four more, the first four kept
    assert_follows(addon, bpy, obj, walk.motion, 200, [0, n // 2, n - 1])


def test_foot_lock_setting_reaches_the_walk(blank, addon):
    bpy = blank
    scene = bpy.context.scene
    obj = import_armature(bpy)
    walk_settings(bpy)
    assert scene.augmg_graph.foot_lock  # on by default
    assert bpy.ops.augmg.graph_build() == {"FINISHED"}
    graph = addon.common.store.graphs.in_memory(scene)
    snaps = {}
    for lock in (True, False):
        assert bpy.ops.augmg.graph_walk(sequence=SEQUENCE, seed=3, foot_lock=lock) == {"FINISHED"}
        snaps[lock] = action_snapshot(obj.animation_data.action)[2]  # the curves
        walk = graph.walk_detailed(WALK_LABELS, [2, 2, 1.5, 2], seed=3, foot_lock=lock)
        frames = sorted({0, *(b + 3 for b in walk.blend_starts[:3])})
        assert_follows(addon, bpy, obj, walk.motion, 1, frames)
    assert snaps[True] != snaps[False]


def test_build_from_actions_in_the_file(blank, addon):
    bpy = blank
    scene = bpy.context.scene
    settings = scene.augmg_graph
    arms = {}
    for label, scale in (("walk", 0.01), ("run", 1.0)):  # Actions are read in file units
        arms[label] = import_armature(bpy, label, scale)
        assert bpy.ops.augmg.graph_clip_add_action() == {"FINISHED"}
        item = settings.clips[-1]
        assert (item.kind, item.action, item.armature) == (
            "ACTION",
            arms[label].animation_data.action,
            arms[label],
        )
        assert item.label == f"humanoid3d_{label}"
        item.label, item.loop_cycles = label, 4
    add_file_clips(bpy, {"jump": 1})  # Actions and files mix
    settings.threshold = "75%"
    assert bpy.ops.augmg.graph_pair_add(source="run", target="jump") == {"FINISHED"}
    snaps = {a.name: action_snapshot(a) for a in bpy.data.actions}

    assert bpy.ops.augmg.graph_build() == {"FINISHED"}
    graph = addon.common.store.graphs.in_memory(scene)
    assert graph.clip_names == ["humanoid3d_walk", "humanoid3d_run", "humanoid3d_jump"]
    assert graph.labels == ["walk", "run", "jump"] and settings.labels_dropped == ""
    assert {a.name: action_snapshot(a) for a in bpy.data.actions} == snaps  # only read

    # The same clips from their files give the same graph (Actions keep float32 keys).
    files = addon.common.native
    ref = type(graph).build(
        [
            files.load_motion(clip_path("walk")).looped(4),
            files.load_motion(clip_path("run")).looped(4),
            files.load_motion(clip_path("jump")),
        ],
        ["walk", "run", "jump"],
        threshold="75%",
        pair_thresholds={("run", "jump"): "100%"},
    )
    a, b = graph.summary(), ref.summary()
    assert a["frames"] == b["frames"]
    assert abs(a["nodes"] - b["nodes"]) <= 0.02 * b["nodes"]
    assert a["threshold"] == pytest.approx(b["threshold"], rel=1e-3)

    # A walk onto the run armature (same skeleton, another Action).
    bpy.context.view_layer.objects.active = arms["run"]
    old = arms["run"].animation_data.action
    assert bpy.ops.augmg.graph_walk(sequence="walk:1, run:1, jump:1.5") == {"FINISHED"}
    assert arms["run"].animation_data.action is not old
    assert [m.name for m in scene.timeline_markers] == ["walk", "run", "jump"]
    walk = graph.walk_detailed(["walk", "run", "jump"], [1, 1, 1.5], seed=0)
    frames = [0, 29, 60, walk.motion.frame_count - 1]
    assert_follows(addon, bpy, arms["run"], walk.motion, 1, frames)
    bpy.context.view_layer.objects.active = arms["walk"]  # imported at scale 0.01
    assert bpy.ops.augmg.graph_walk(sequence="walk:1, run:1, jump:1.5", frame_start=300) == {
        "FINISHED"
    }
    assert_follows(addon, bpy, arms["walk"], walk.motion, 300, frames, scale=0.01)


def test_deepmimic_files_are_clips_too(blank, addon):
    bpy = blank
    settings = bpy.context.scene.augmg_graph
    assert bpy.ops.augmg.graph_clip_add_files(
        directory=str(JSON),
        files=[{"name": "humanoid3d_walk.txt"}, {"name": "humanoid3d_run.txt"}],
        loop_cycles=4,
    ) == {"FINISHED"}
    assert [(c.label, c.loop_cycles) for c in settings.clips] == [
        ("humanoid3d_walk", 4),
        ("humanoid3d_run", 4),
    ]
    settings.threshold = "90%"
    assert bpy.ops.augmg.graph_build() == {"FINISHED"}
    assert settings.labels == "humanoid3d_walk, humanoid3d_run" and settings.nodes > 0


def test_clip_and_pair_lists_add_and_remove(blank, addon):
    bpy = blank
    s = add_file_clips(bpy, {"walk": 1, "run": 1, "jump": 1})
    assert s.clip_index == 2
    s.clip_index = 1
    assert bpy.ops.augmg.graph_clip_remove() == {"FINISHED"}
    assert [c.label for c in s.clips] == ["walk", "jump"] and s.clip_index == 1
    assert bpy.ops.augmg.graph_clip_remove() == {"FINISHED"}
    assert bpy.ops.augmg.graph_clip_remove() == {"FINISHED"}
    assert len(s.clips) == 0 and not bpy.ops.augmg.graph_clip_remove.poll()
    with pytest.raises(RuntimeError, match="no file"):
        bpy.ops.augmg.graph_clip_add_files(filepath=str(BVH / "nope.bvh"))
    assert len(s.clips) == 0

    assert bpy.ops.augmg.graph_pair_add(source="a", target="b", threshold="1.5") == {"FINISHED"}
    assert bpy.ops.augmg.graph_pair_add() == {"FINISHED"}
    assert [(p.source, p.target, p.threshold) for p in s.pairs] == [
        ("a", "b", "1.5"),
        ("", "", "100%"),
    ]
    assert bpy.ops.augmg.graph_pair_remove() == {"FINISHED"}
    assert [p.source for p in s.pairs] == ["a"] and s.pair_index == 0
    assert bpy.ops.augmg.graph_pair_remove() == {"FINISHED"}
    assert len(s.pairs) == 0 and not bpy.ops.augmg.graph_pair_remove.poll()


def test_cancel_leaves_the_scene_unchanged(blank, addon):
    bpy = blank
    scene = bpy.context.scene
    import_armature(bpy)
    walk_settings(bpy)
    assert bpy.ops.augmg.graph_build() == {"FINISHED"}  # a graph to keep
    before = scene_state(bpy)
    graph = addon.common.store.graphs.in_memory(scene)

    # The panel's Cancel button stops the build running for the scene...
    job = addon.graph.jobs.prepare_build(scene)
    addon.common.jobs.add(scene, job)
    try:
        assert bpy.ops.augmg.graph_build_cancel.poll()
        assert bpy.ops.augmg.graph_build_cancel() == {"FINISHED"}
        assert job.progress.cancelled
        job.start()  # ...in the background thread, as the modal operator runs it
        job.join(30)
        assert job.done and job.cancelled and job.graph is None and job.error is None
    finally:
        addon.common.jobs.remove(job)
    reports = []
    op = SimpleNamespace(report=lambda kind, msg: reports.append((kind, msg)))
    assert addon.common.jobs.apply(op, scene, job) == {"CANCELLED"}
    assert reports and "cancelled" in reports[0][1]
    assert scene_state(bpy) == before
    assert addon.common.store.graphs.in_memory(scene) is graph

    # Cancelled while it runs (the native build checks its Progress as it goes).
    big = addon.graph.jobs.prepare_build(scene)
    big.clips = [c.looped(6) for c in big.clips]  # about half a second of work
    big.start()
    deadline = time.monotonic() + 30
    while big.fraction == 0.0 and not big.done and time.monotonic() < deadline:
        time.sleep(0.002)
    assert 0.0 < big.fraction < 1.0, "the build reports progress while it runs"
    big.cancel()
    big.join(60)
    assert big.done and big.cancelled and big.graph is None
    assert addon.common.jobs.apply(op, scene, big) == {"CANCELLED"}
    assert scene_state(bpy) == before


def test_modal_build_polls_progress_and_esc_cancels(blank, addon):
    """The modal operator's loop, driven by hand (modal timers never fire without a window)."""
    bpy = blank
    scene = bpy.context.scene
    walk_settings(bpy)
    build = bpy.types.AUGMG_OT_graph_build
    assert bpy.ops.augmg.graph_build("INVOKE_DEFAULT") == {"FINISHED"}  # synchronous here
    before = scene_state(bpy)

    def modal_run(job, events):
        reports = []
        op = SimpleNamespace(
            _job=job, _timer=None, _scene_uid=scene.session_uid, report=lambda *a: reports.append(a)
        )
        op._end = lambda context: build._end(op, context)
        addon.common.jobs.add(scene, job)
        job.start()
        results = []
        for event in events:
            results.append(build.modal(op, bpy.context, event))
            if results[-1] != {"PASS_THROUGH"}:
                break
        else:
            job.join(60)
            results.append(
                build.modal(op, bpy.context, SimpleNamespace(type="TIMER", value="NOTHING"))
            )
        assert addon.graph.jobs.job_for(scene) is None  # the panel's progress goes away
        return results, reports

    job = addon.graph.jobs.prepare_build(scene)
    job.clips = [c.looped(6) for c in job.clips]
    esc = SimpleNamespace(type="ESC", value="PRESS")
    timer = SimpleNamespace(type="TIMER", value="NOTHING")
    results, reports = modal_run(job, [timer, esc])
    assert results[0] == {"PASS_THROUGH"} and results[-1] == {"CANCELLED"}
    assert job.cancelled and "cancelled" in reports[-1][1]
    assert scene_state(bpy) == before

    scene.augmg_graph.threshold = "90%"
    job = addon.graph.jobs.prepare_build(scene)
    results, reports = modal_run(job, [timer])
    assert results[-1] == {"FINISHED"} and job.graph is not None
    assert addon.common.store.graphs.in_memory(scene) is job.graph
    assert scene.augmg_graph.nodes == job.graph.summary()["nodes"]


def test_bad_input_reports_an_error_and_changes_nothing(blank, addon):
    bpy = blank
    scene = bpy.context.scene
    s = scene.augmg_graph

    def unchanged(match, call):
        before = scene_state(bpy)
        with pytest.raises(RuntimeError, match=match):
            call()
        assert scene_state(bpy) == before

    unchanged("clip list is empty", bpy.ops.augmg.graph_build)
    add_file_clips(bpy, {"walk": 4})
    s.clips.add().kind = "FILE"
    s.clips[-1].filepath = str(CMU)  # another skeleton
    s.clips[-1].label = "cmu"
    if CMU.is_file():
        unchanged("another skeleton", bpy.ops.augmg.graph_build)
    s.clips[-1].filepath = str(BVH / "missing.bvh")
    unchanged("no file", bpy.ops.augmg.graph_build)
    s.clips[-1].kind = "ACTION"
    unchanged("choose an Action", bpy.ops.augmg.graph_build)
    s.clips.remove(1)
    s.threshold = "abc"
    unchanged("percentile", bpy.ops.augmg.graph_build)
    s.threshold = "150%"
    unchanged("between 0% and 100%", bpy.ops.augmg.graph_build)
    s.threshold, s.candidates = "25%", "NEAREST"
    unchanged("Nearest Windows needs a distance or height threshold", bpy.ops.augmg.graph_build)
    s.threshold = "101%h"
    unchanged("between 0%h and 100%h", bpy.ops.augmg.graph_build)
    s.threshold, s.candidates = "25%", "ALL"
    bpy.ops.augmg.graph_pair_add(source="walk", target="fly")
    unchanged("unknown labels", bpy.ops.augmg.graph_build)
    bpy.ops.augmg.graph_pair_remove()

    # A graph where everything but walk was pruned (25%), and walks that cannot be.
    add_file_clips(bpy, {"run": 4, "jump": 1})
    assert bpy.ops.augmg.graph_build() == {"FINISHED"}
    assert "run" in s.labels_dropped
    obj = import_armature(bpy)
    assert bpy.ops.augmg.graph_walk.poll()
    unchanged("unknown label 'fly'", lambda: bpy.ops.augmg.graph_walk(sequence="walk:2, fly:1"))
    unchanged("pruned", lambda: bpy.ops.augmg.graph_walk(sequence="walk:2, run:1"))
    unchanged("label:seconds", lambda: bpy.ops.augmg.graph_walk(sequence="walk"))
    unchanged("not a number", lambda: bpy.ops.augmg.graph_walk(sequence="walk:fast"))
    unchanged("positive", lambda: bpy.ops.augmg.graph_walk(sequence="walk:0"))
    unchanged("empty", lambda: bpy.ops.augmg.graph_walk(sequence=" , "))
    # Issue 18: durations and frames no walk can have are refused before anything is made.
    unchanged("at most 3600", lambda: bpy.ops.augmg.graph_walk(sequence="walk:1e9"))
    unchanged("Blender's frames run", lambda: bpy.ops.augmg.graph_walk(
        sequence="walk:1", frame_start=2**31 - 1))  # fmt: skip
    unchanged("Blender's frames run", lambda: bpy.ops.augmg.graph_walk(
        sequence="walk:1", frame_start=1048570))  # fmt: skip
    assert bpy.ops.augmg.graph_walk(sequence="walk:1") == {"FINISHED"}
    assert obj.animation_data.action.name.startswith("Walk walk")

    # An armature of another skeleton: no new Action, no markers, its Action stays.
    if CMU.is_file():
        assert bpy.ops.augmg.import_mocap(filepath=str(CMU)) == {"FINISHED"}
        unchanged("has no bones named", lambda: bpy.ops.augmg.graph_walk(sequence="walk:1"))


def test_graph_file_survives_reopening_the_blend(blank, addon, tmp_path):
    bpy = blank
    s = bpy.context.scene.augmg_graph
    add_file_clips(bpy, {"walk": 4})
    s.threshold = "50%"
    s.graph_path = str(tmp_path / "walk.mgraph")
    assert bpy.ops.augmg.graph_build() == {"FINISHED"}
    assert (tmp_path / "walk.mgraph").is_file() and "saved to" in s.status
    nodes = s.nodes
    pixels = addon.common.images.image_rgba(s.histogram).copy()
    import_armature(bpy)
    blend = tmp_path / "scene.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))

    bpy.ops.wm.open_mainfile(filepath=str(blend))
    s = bpy.context.scene.augmg_graph
    assert addon.common.store.graphs.in_memory(bpy.context.scene) is None  # a new session's memory
    assert addon.common.store.graphs.available(bpy.context.scene)
    assert s.nodes == nodes and s.histogram is not None
    np.testing.assert_allclose(addon.common.images.image_rgba(s.histogram), pixels, atol=1e-6)
    log = draw(bpy, bpy.types.AUGMG_PT_motion_graph_result, bpy.context)
    assert ("label", "Not in memory: loaded from the graph file when needed") in log
    bpy.context.view_layer.objects.active = bpy.data.objects["humanoid3d_walk"]
    assert bpy.ops.augmg.graph_walk(sequence="walk:3") == {"FINISHED"}
    assert [m.name for m in bpy.context.scene.timeline_markers] == ["walk"]


def test_save_and_load_graph_and_save_histogram(blank, addon, tmp_path):
    bpy = blank
    s = bpy.context.scene.augmg_graph
    add_file_clips(bpy, {"walk": 4, "run": 4})
    s.threshold = "90%"
    assert bpy.ops.augmg.graph_build() == {"FINISHED"}
    summary = {k: getattr(s, k) for k in ("nodes", "edges", "transitions", "labels")}
    assert bpy.ops.augmg.graph_save.poll()
    with pytest.raises(RuntimeError, match="choose a file"):
        bpy.ops.augmg.graph_save(filepath="")
    path = tmp_path / "g.mgraph"
    assert bpy.ops.augmg.graph_save(filepath=str(path)) == {"FINISHED"}
    assert path.is_file() and s.graph_path == str(path)

    png = tmp_path / "h.png"
    assert bpy.ops.augmg.graph_save_histogram(filepath=str(png)) == {"FINISHED"}
    data = png.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = struct.unpack(">II", data[16:24])
    assert (width, height) == (addon.graph.histogram.WIDTH, addon.graph.histogram.HEIGHT)
    idat = data[data.index(b"IDAT") + 4 : data.index(b"IEND") - 8]
    rows = np.frombuffer(zlib.decompress(idat), np.uint8).reshape(height, 1 + 4 * width)[:, 1:]
    want = np.round(addon.common.images.image_rgba(s.histogram) * 255)
    np.testing.assert_array_equal(rows.reshape(height, width, 4), want.astype(np.uint8))

    # The graph picture: the one augmg draws for this graph, a row per clip.
    import augmg

    picture, reference = tmp_path / "g.png", tmp_path / "ref.png"
    before = (len(bpy.data.images), len(bpy.data.actions), len(bpy.data.objects))
    assert bpy.ops.augmg.graph_save_picture(filepath=str(picture)) == {"FINISHED"}
    assert (len(bpy.data.images), len(bpy.data.actions), len(bpy.data.objects)) == before
    addon.common.store.graphs.get(bpy.context.scene).save_png(reference)
    got = augmg.images.read_png(picture)
    assert got.shape == (8 + 14 + 8 + 24 + 36 * 2 + 8 + 7 + 8, 1000, 3)
    assert np.array_equal(got, augmg.images.read_png(reference))

    bpy.ops.wm.read_factory_settings(use_empty=True)
    s = bpy.context.scene.augmg_graph
    with pytest.raises(RuntimeError, match="no file"):
        bpy.ops.augmg.graph_load(filepath=str(tmp_path / "none.mgraph"))
    assert len(bpy.data.images) == 0
    assert bpy.ops.augmg.graph_load(filepath=str(path)) == {"FINISHED"}
    assert {k: getattr(s, k) for k in summary} == summary
    assert s.histogram is not None and s.graph_path == str(path)
    assert addon.common.store.graphs.in_memory(bpy.context.scene) is not None
    (tmp_path / "bad.mgraph").write_bytes(b"not a graph")
    before = scene_state(bpy)
    with pytest.raises(RuntimeError):
        bpy.ops.augmg.graph_load(filepath=str(tmp_path / "bad.mgraph"))
    assert scene_state(bpy) == before


def test_parsing_and_histogram_drawing(addon):
    ops = addon.graph.ops
    assert ops.parse_sequence(SEQUENCE) == [
        ("walk", 2.0),
        ("run", 2.0),
        ("jump", 1.5),
        ("walk", 2.0),
    ]
    assert ops.parse_sequence("a b:1;\nc:0.5,") == [("a b", 1.0), ("c", 0.5)]
    assert (
        addon.graph.jobs.parse_threshold("") is None
        and addon.graph.jobs.parse_threshold(" 25 % ".replace(" ", "")) == "25%"
    )
    assert (
        addon.graph.jobs.parse_threshold("1.5") == 1.5
        and addon.graph.jobs.parse_threshold("100%") == "100%"
    )
    assert addon.graph.jobs.parse_threshold("4.5%h") == "4.5%h"
    for bad in ("-1", "x%", "101%", "abc", "x%h", "-2%h"):
        with pytest.raises(ValueError):
            addon.graph.jobs.parse_threshold(bad)
    assert addon.common.markers.segment_frames([("a", 0, 5), ("b", 5, 9)], 3, 0.8) == [
        ("a", 3),
        ("b", 7),
    ]

    hist = addon.graph.histogram
    edges = np.geomspace(0.01, 100.0, 65)
    counts = np.arange(64)
    img = hist.render(edges, counts, counts[::-1], 1.0, 200, 100)
    assert img.shape == (100, 200, 4) and img.dtype == np.float32
    red = np.flatnonzero(((img[..., 0] > 0.8) & (img[..., 1] < 0.3)).any(axis=0))
    assert abs(red.mean() - (8 + 0.5 * (200 - 16 - 1))) <= 1.0  # 1.0 is mid-way on log axes
    assert hist.threshold_position(edges, float("inf")) is None
    empty = hist.render(edges, np.zeros(64), np.zeros(64), float("inf"))
    assert empty.shape == (hist.HEIGHT, hist.WIDTH, 4)


def _runs(labels):
    """(label, index of its first frame) of every run of equal labels."""
    return [(x, i) for i, x in enumerate(labels) if i == 0 or labels[i - 1] != x]


def _resampled(source, ratio, frames):
    """The graph's labels of a clip with per-source-frame ``source`` (nearest source frame,
    halves away from zero, as the native build rounds)."""
    return [source[min(math.floor(i * ratio + 0.5), len(source) - 1)] for i in range(frames)]


def test_action_clips_labelled_by_markers(blank, addon):
    bpy = blank
    scene = bpy.context.scene
    s = scene.augmg_graph
    # A generated walk: a new Action keyed from frame 1 with a scene marker per segment.
    obj = import_armature(bpy)
    walk_settings(bpy)
    assert bpy.ops.augmg.graph_build() == {"FINISHED"}
    assert bpy.ops.augmg.graph_walk(sequence="walk:2, run:2", seed=1) == {"FINISHED"}
    walk = addon.common.store.graphs.in_memory(scene).walk_detailed(["walk", "run"], [2, 2], seed=1)
    action = obj.animation_data.action
    assert addon.common.actions.key_range(obj, action) == (1, walk.motion.frame_count)
    segment_labels = [x for x, a, b in walk.segments for _ in range(b - a)]
    assert [(m.name, m.frame) for m in scene.timeline_markers] == [
        (x, 1 + a) for x, a, _ in walk.segments
    ]

    # Fed back as a clip labelled by the scene markers: its segment labels round-trip.
    s.clips.clear()
    s.pairs.clear()
    assert bpy.ops.augmg.graph_clip_add_action() == {"FINISHED"}
    item = s.clips[0]
    assert (item.action, item.label_source) == (action, "LABEL")
    item.label_source = "SCENE_MARKERS"
    s.threshold = "90%"
    assert bpy.ops.augmg.graph_build() == {"FINISHED"}
    graph = addon.common.store.graphs.in_memory(scene)
    assert graph.clip_labels(0) == segment_labels
    # The panel shows the source in the clip's details and a marker icon in its row.
    assert ("prop", "label_source") in draw(bpy, bpy.types.AUGMG_PT_motion_graph, bpy.context)
    row_log = []
    icons = set(bpy.types.UILayout.bl_rna.functions["prop"].parameters["icon"].enum_items.keys())
    bpy.types.AUGMG_UL_graph_clips.draw_item(
        SimpleNamespace(layout_type="DEFAULT"), bpy.context, Recorder(icons, row_log), s,
        item, 0, s, "clip_index", 0,
    )  # fmt: skip
    assert ("label", "") in row_log

    # Pose markers "walk" at frame 1 and "run" at frame 40, resampled from 30 to 20 fps:
    # graph frame i shows source frame round(1.5 i), and source frame j is Blender frame 1 + j.
    snap = action_snapshot(action)
    action.pose_markers.new("walk").frame = 1
    action.pose_markers.new("run").frame = 40
    item.label_source = "POSE_MARKERS"
    s.fps = 20.0
    n = walk.motion.frame_count
    source = ["walk"] * 39 + ["run"] * (n - 39)

    def built_labels():
        assert bpy.ops.augmg.graph_build() == {"FINISHED"}
        return addon.common.store.graphs.in_memory(scene).clip_labels(0)

    labels = built_labels()
    assert labels == _resampled(source, 30.0 / 20.0, len(labels))
    assert _runs(labels) == [("walk", 0), ("run", 26)]  # round(1.5 * 26) = 39: frame 40
    assert action_snapshot(action) == snap  # the Action's keys are only read

    # augmg:<label> markers (as Recognise writes them) name the same labels.
    for m in action.pose_markers:
        m.name = "augmg:" + m.name
    assert built_labels() == labels
    # Frames before the first marker have the clip's label; loop cycles repeat the labels.
    action.pose_markers[0].frame = 10
    item.label, item.loop_cycles = "idle", 2
    looped = source[:-1] * 2 + source[-1:]
    looped = ["idle" if j % (n - 1) < 9 else x for j, x in enumerate(looped[:-1])] + ["run"]
    labels = built_labels()
    assert labels == _resampled(looped, 1.5, len(labels))
    assert [x for x, _ in _runs(labels)] == ["idle", "walk", "run", "idle", "walk", "run"]
    item.label, item.loop_cycles = "", 1
    # A marker after the Action's last key labels no frame (ignored).
    action.pose_markers.new("jump").frame = n + 5
    assert "jump" not in built_labels()

    # Bad markers: the error names the clip, the Action and the marker; nothing changes.
    def unchanged(match):
        before = scene_state(bpy)
        with pytest.raises(RuntimeError, match=match):
            bpy.ops.augmg.graph_build()
        assert scene_state(bpy) == before

    where = rf"clip 1 \(Action '{action.name}'\), pose markers: "
    action.pose_markers[1].name = "augmg: "
    unchanged(where + "the marker at frame 40 has no name")
    action.pose_markers[1].name = ""
    unchanged(where + "the marker at frame 40 has no name")
    action.pose_markers[1].name = "run"
    action.pose_markers.new("jump").frame = 40
    unchanged(where + "markers 'run' and 'jump' are both at frame 40")
    for m in list(action.pose_markers):
        action.pose_markers.remove(m)
    unchanged(rf"clip 1 \(Action '{action.name}'\): the Action has no pose markers")
    item.label_source = "SCENE_MARKERS"
    scene.timeline_markers.clear()
    scene.timeline_markers.new("walk", frame=n + 1)
    unchanged(f"no timeline marker lies within its keyed frames 1..{n}")


RIGIFY_NAMES = {
    "Hips": "DEF-spine", "LowerBack": "DEF-spine.001", "Spine": "DEF-spine.002",
    "Spine1": "DEF-spine.003", "Neck": "DEF-spine.004", "Neck1": "DEF-spine.005",
    "Head": "DEF-spine.006", "LeftShoulder": "DEF-shoulder.L", "LeftArm": "DEF-upper_arm.L",
    "LeftForeArm": "DEF-forearm.L", "LeftHand": "DEF-hand.L", "RightShoulder": "DEF-shoulder.R",
    "RightArm": "DEF-upper_arm.R", "RightForeArm": "DEF-forearm.R", "RightHand": "DEF-hand.R",
    "LHipJoint": "DEF-pelvis.L", "LeftUpLeg": "DEF-thigh.L", "LeftLeg": "DEF-shin.L",
    "LeftFoot": "DEF-foot.L", "LeftToeBase": "DEF-toe.L", "RHipJoint": "DEF-pelvis.R",
    "RightUpLeg": "DEF-thigh.R", "RightLeg": "DEF-shin.R", "RightFoot": "DEF-foot.R",
    "RightToeBase": "DEF-toe.R",
}  # fmt: skip


def a_posed_rigify_style_character(bpy):
    """CMU's skeleton imported, its bones renamed the Rigify way and its arms lowered 40 deg
    into an A pose in edit mode: names, rest pose and proportions no mocap clip has."""
    assert bpy.ops.augmg.import_mocap(filepath=str(CMU), global_scale=0.07) == {"FINISHED"}
    obj = bpy.context.view_layer.objects.active
    import mathutils

    bpy.ops.object.mode_set(mode="EDIT")
    bones = obj.data.edit_bones
    for name, sign in (("LeftArm", 1.0), ("RightArm", -1.0)):
        pivot = bones[name]
        centre = pivot.head.copy()
        turn = mathutils.Matrix.Rotation(-sign * math.radians(40), 3, "Y")
        for b in [pivot, *pivot.children_recursive]:
            b.head = centre + turn @ (b.head - centre)
            b.tail = centre + turn @ (b.tail - centre)
    for old, new in RIGIFY_NAMES.items():
        bones[old].name = new
    bpy.ops.object.mode_set(mode="OBJECT")
    return obj


def test_a_walk_retargets_onto_an_a_posed_character_with_its_own_bone_names(blank, addon):
    bpy = blank
    add_file_clips(bpy, {"walk": 4, "run": 4})
    assert bpy.ops.augmg.graph_build() == {"FINISHED"}
    obj = a_posed_rigify_style_character(bpy)
    imported = obj.animation_data.action
    snapshot = action_snapshot(imported)
    n_actions = len(bpy.data.actions)
    # By name it cannot land: no bone is called like a DeepMimic joint.
    with pytest.raises(RuntimeError, match="has no bones named"):
        bpy.ops.augmg.graph_walk(sequence="walk:4", seed=1)
    assert len(bpy.data.actions) == n_actions
    assert bpy.ops.augmg.graph_walk(sequence="walk:4", seed=1, retarget=True) == {"FINISHED"}
    assert len(bpy.data.actions) == n_actions + 1 and obj.animation_data.action is not imported
    assert action_snapshot(imported) == snapshot  # the character's own Action is untouched
    graph = addon.common.store.graphs.in_memory(bpy.context.scene)
    walk = graph.walk_detailed(["walk"], [4], seed=1)
    src = walk.motion.world_positions()  # BVH axes: Blender's (x, -z, y)
    src = np.stack([src[..., 0], -src[..., 2], src[..., 1]], axis=-1)
    j = {n: i for i, n in enumerate(walk.motion.joint_names)}
    pairs = [
        (("left_shoulder", "left_elbow"), "DEF-upper_arm.L"),
        (("left_hip", "left_knee"), "DEF-thigh.L"),
        (("right_knee", "right_ankle"), "DEF-shin.R"),
    ]
    worst = 0.0
    for f in range(0, walk.motion.frame_count, 7):
        bpy.context.scene.frame_set(1 + f)
        for (a, b), bone in pairs:
            want = src[f, j[b]] - src[f, j[a]]
            pb = obj.pose.bones[bone]
            got = np.array(pb.tail) - np.array(pb.head)
            cos = want @ got / np.linalg.norm(want) / np.linalg.norm(got)
            worst = max(worst, math.degrees(math.acos(min(1.0, max(-1.0, cos)))))
    assert worst <= 5.0, worst
