"""The sidebar's Augment section: find augmented transitions for the pose of a transition
frame (a keypoints file, or a reference video frame), the candidate list, Accept / Discard,
the accepted list and previews written as new Actions.

The graph is tests/test_augment.py's: DeepMimic walk and run cycles and the standing jump split
into crouch / jump / land. The transition "frame" of the keypoints tests is its deepest
crouch projected by a camera at the front-left, written as an OpenPose BODY_25 file; the video
test reads a frame of a real recording (pose2sim, cam01).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from blend_state import action_keys
from ui_recorder import Recorder, draw, icons, labels_in, operators_in

REPO = Path(__file__).resolve().parents[1]
DATA = Path(os.environ.get("AUGMG_DATA", REPO / ".." / "shared" / "data"))
DM = DATA / "mocap" / "deepmimic" / "bvh"
VIDEO = DATA / "video" / "pose2sim_single" / "cam01.mp4"
CROUCH = 16  # graph frame of the jump clip with the lowest pelvis before take-off
JUMP_CLIP = 2
OPTIONS = {"candidates": 10, "max_offset_s": 0.5, "responsiveness": 0.5, "match_weight": 2.0}
#: OpenPose BODY_25 points from body-model joints (the others are missing).
BODY_25 = {
    0: "head",
    1: "neck",
    2: "right_shoulder",
    3: "right_elbow",
    4: "right_wrist",
    5: "left_shoulder",
    6: "left_elbow",
    7: "left_wrist",
    8: "pelvis",
    9: "right_hip",
    10: "right_knee",
    11: "right_ankle",
    12: "left_hip",
    13: "left_knee",
    14: "left_ankle",
    19: "left_toe",
    22: "right_toe",
}

pytestmark = [pytest.mark.blender]


# --------------------------------------------------------------------------------------------
# Helpers


def build_graph():
    import augmg

    walk = augmg.load_bvh(DM / "humanoid3d_walk.bvh").looped(3, True)
    run = augmg.load_bvh(DM / "humanoid3d_run.bvh").looped(3, True)
    jump = augmg.load_bvh(DM / "humanoid3d_jump.bvh")
    labels = ["walk", "run", [(0, 40, "crouch"), (40, 80, "jump"), (80, 107, "land")]]
    return augmg.MotionGraph.build(
        [walk, run, jump],
        labels,
        window=10,
        threshold="50%",
        pair_thresholds={("walk", "jump"): "100%", ("land", "walk"): "100%"},
    )


def crouch_points(graph, keep=None):
    """{body joint: (x, y)} of the crouch seen from the front-left, 200x240 pixels."""
    from augmg.pose import body_positions, look_at, project

    names, pos = body_positions(graph.clip(JUMP_CLIP))
    target = pos[CROUCH]
    pelvis = target[2]
    camera = look_at(pelvis + np.array([2.1, 0.3, 2.1]), pelvis, focal=260.0, size=(200, 240))
    uv = project(camera, target)
    return {n: tuple(map(float, uv[i])) for i, n in enumerate(names) if keep is None or n in keep}


def write_openpose(path, points):
    flat = []
    for k in range(25):
        name = BODY_25.get(k)
        flat += [*points[name], 1.0] if name in points else [0.0, 0.0, 0.0]
    path.write_text(json.dumps({"version": 1.3, "people": [{"pose_keypoints_2d": flat}]}))
    return path


@pytest.fixture
def graph():
    return build_graph()


@pytest.fixture
def keypoints_file(graph, tmp_path):
    return write_openpose(tmp_path / "crouch_keypoints.json", crouch_points(graph))


def use_graph(addon, scene, graph):
    """Make ``graph`` the scene's, as Build does."""
    addon.graph.jobs.show_graph(scene, graph)
    assert addon.common.store.graphs.in_memory(scene) is graph


def file_settings(scene, path, from_label="walk", to_label="jump"):
    s = scene.augmg_augment
    s.source = "FILE"
    s.keypoints_path = str(path)
    s.from_label, s.to_label = from_label, to_label
    s.match_weight = OPTIONS["match_weight"]
    return s


def direct(graph, kp, from_label="walk", to_label="jump", context=None):
    """The API's candidates for ``kp``, viewpoint estimated as the add-on does."""
    import augmg

    view = augmg.estimate_viewpoint(kp)
    found = graph.augment_candidates(
        kp, from_label, to_label, viewpoint=view, context=context, **OPTIONS
    )
    return found, view


def key_of(c):
    return (c.from_label, c.to_label, c.reference, c.enter, c.leave, c.departure, c.arrival)


def assert_rows_match(s, graph, candidates):
    assert len(s.found) == len(candidates)
    names = graph.clip_names
    for k, (row, c) in enumerate(zip(s.found, candidates, strict=True)):
        assert row.result == k
        assert (row.reference_clip, row.reference_frame) == (names[c.reference[0]], c.reference[1])
        assert row.total == pytest.approx(c.total, rel=1e-6)
        assert row.enter == pytest.approx(c.costs["enter"], rel=1e-6, abs=1e-9)
        assert row.leave == pytest.approx(c.costs["leave"], rel=1e-6, abs=1e-9)
        assert row.frames == c.frames


def import_armature(bpy, label="walk"):
    path = str(DM / f"humanoid3d_{label}.bvh")
    assert bpy.ops.augmg.import_mocap(filepath=path) == {"FINISHED"}
    return bpy.context.view_layer.objects.active


def action_snapshot(action):
    curves = action_keys(action)
    return (action.name, [s.identifier for s in action.slots], curves)


def key_range(action):
    frames = [
        kp.co[0]
        for layer in action.layers
        for strip in layer.strips
        for bag in strip.channelbags
        for fc in bag.fcurves
        for kp in fc.keyframe_points
    ]
    return min(frames), max(frames)


RESULT_PROPS = ("candidates_key", "found_index", "status", "pose_viewpoint")


def scene_state(bpy, addon):
    """What an Augment operator could change: data-blocks, markers, the list and results,
    each object's active Action and every Action's keys, the graph's augmented transitions."""
    scene = bpy.context.scene
    s = scene.augmg_augment
    graph = addon.common.store.graphs.in_memory(scene)
    return {
        "counts": {k: len(getattr(bpy.data, k)) for k in ("objects", "actions", "images")},
        "markers": sorted((m.name, m.frame) for m in scene.timeline_markers),
        "results": {k: getattr(s, k) for k in RESULT_PROPS},
        "found": [(r.result, r.reference_clip, r.reference_frame, r.total) for r in s.found],
        "active": {
            o.name: (
                o.animation_data.action.name
                if o.animation_data and o.animation_data.action
                else None
            )
            for o in bpy.data.objects
        },
        "actions": {a.name: action_snapshot(a) for a in bpy.data.actions},
        "augmented": [key_of(a) for a in graph.augmented()] if graph is not None else None,
    }


# --------------------------------------------------------------------------------------------
# Tests


def test_registered_in_the_augmg_tab(blank, addon):
    bpy = blank
    names = ["AUGMG_PT_augment", "AUGMG_PT_augment_candidates", "AUGMG_PT_augment_accepted"]
    for name in names:
        panel = getattr(bpy.types, name)
        assert (panel.bl_space_type, panel.bl_region_type, panel.bl_category) == (
            "VIEW_3D",
            "UI",
            "AugMG",
        )
    assert bpy.types.AUGMG_PT_augment.bl_label == "Augment"
    for name in names[1:]:
        assert getattr(bpy.types, name).bl_parent_id == "AUGMG_PT_augment"
    assert hasattr(bpy.types, "AUGMG_UL_augment_candidates")
    assert isinstance(
        bpy.context.scene.augmg_augment, addon.augment.props.AUGMG_PG_augment_settings
    )
    assert addon.common.store.on_load_pre in bpy.app.handlers.load_pre
    options = {cls.bl_idname: cls.bl_options for cls in addon.augment.ops.classes}
    # Accept and Discard change the graph in memory, not bpy data: no undo step.
    assert options["augmg.augment_accept"] == options["augmg.augment_discard"] == {"REGISTER"}
    for idname in ("augmg.augment_find", "augmg.augment_remove", "augmg.augment_preview"):
        assert options[idname] == {"REGISTER", "UNDO"}, idname
    assert "Undo" in bpy.types.AUGMG_OT_augment_accept.bl_description
    # Nothing to search, accept, preview or cancel yet.
    for op in ("find", "accept", "remove", "discard", "preview", "cancel"):
        assert not getattr(bpy.ops.augmg, f"augment_{op}").poll(), op
    s = bpy.context.scene.augmg_augment
    assert (s.source, s.frame_source, s.marker, s.viewpoint) == (
        "CLIP",
        "MARKER",
        "augmg:transition",
        "AUTO",
    )
    assert (s.candidates, s.max_offset, s.responsiveness, s.match_weight) == (10, 0.5, 0.5, 2.0)


def test_find_from_a_keypoints_file_matches_the_api(blank, addon, graph, keypoints_file):
    import augmg

    bpy = blank
    scene = bpy.context.scene
    use_graph(addon, scene, graph)
    s = file_settings(scene, keypoints_file)
    # The From / To fields offer the graph's labels.
    assert addon.augment.props.graph_labels(bpy.context) == graph.labels

    assert bpy.ops.augmg.augment_find.poll()
    assert bpy.ops.augmg.augment_find() == {"FINISHED"}
    kp = augmg.load_keypoints(keypoints_file)[0]
    want, view = direct(graph, kp)
    assert want, "the API finds no candidate"
    result = addon.augment.jobs.scene_set(scene)
    assert result is not None and result.graph is graph
    assert [key_of(c) for c in result.candidates] == [key_of(c) for c in want]
    assert [c.total for c in result.candidates] == [c.total for c in want]
    assert_rows_match(s, graph, want)
    assert s.pose_viewpoint == view and f"({view} view)" in s.status
    assert s.status.startswith(f"{len(want)} candidate(s) walk -> jump")
    # The best one's reference frame is the seen crouch's neighbourhood (as in test_augment).
    assert want[0].reference[0] == JUMP_CLIP

    # Thumbnails: the seen pose (red), then each candidate's reference pose (green).
    img = s.thumbnails
    assert img is not None and img.name == addon.augment.thumbnails.THUMBNAIL_IMAGE
    tiles = 1 + min(len(want), addon.augment.thumbnails.MAX_THUMBNAILS)
    w, h, cols = (
        addon.augment.thumbnails.TILE_W,
        addon.augment.thumbnails.TILE_H,
        addon.augment.thumbnails.TILE_COLUMNS,
    )
    assert tuple(img.size) == (min(tiles, cols) * w, -(-tiles // cols) * h)
    rgba = addon.common.images.image_rgba(img)
    addon.common.images.write_png(str(keypoints_file.with_suffix(".png")), rgba)
    for k in range(tiles):
        r, c = divmod(k, cols)
        tile = rgba[r * h : (r + 1) * h, c * w : (c + 1) * w, :3]
        color = np.array((220, 40, 40) if k == 0 else (30, 140, 30)) / 255.0
        assert (np.abs(tile - color).max(axis=2) < 0.01).sum() > 20, f"tile {k} has no figure"

    # A chosen viewpoint and other options reach the API.
    key = s.candidates_key
    s.viewpoint, s.candidates, s.max_offset, s.responsiveness = "LEFT", 4, 0.3, 1.5
    assert bpy.ops.augmg.augment_find("INVOKE_DEFAULT") == {"FINISHED"}  # synchronous here
    want = graph.augment_candidates(
        kp, "walk", "jump", "left", candidates=4, max_offset_s=0.3, responsiveness=1.5,
        match_weight=OPTIONS["match_weight"],
    )  # fmt: skip
    assert s.candidates_key != key and s.pose_viewpoint == "left"
    assert_rows_match(s, graph, want)

    # Undo brings the earlier search (and its list) back.
    s.viewpoint = "AUTO"
    assert bpy.ops.augmg.augment_find() == {"FINISHED"}
    first = s.candidates_key
    s.viewpoint = "BACK"
    assert bpy.ops.augmg.augment_find() == {"FINISHED"}
    assert addon.common.store.searches[first].viewpoint == view  # still in memory


def test_accept_and_discard(blank, addon, graph, keypoints_file):
    bpy = blank
    scene = bpy.context.scene
    use_graph(addon, scene, graph)
    s = file_settings(scene, keypoints_file)
    assert bpy.ops.augmg.augment_find() == {"FINISHED"}
    result = addon.augment.jobs.scene_set(scene)
    assert len(result.candidates) >= 2
    plain = graph.transitions()
    counts = scene.augmg_graph
    plain_edges = counts.edges
    assert counts.augmented_count == 0 and plain_edges == graph.summary()["edges"]

    s.found_index = 1
    assert bpy.ops.augmg.augment_accept.poll()
    assert bpy.ops.augmg.augment_accept() == {"FINISHED"}  # the active row
    assert bpy.ops.augmg.augment_accept(index=0) == {"FINISHED"}
    accepted = graph.augmented()
    assert [key_of(a) for a in accepted] == [key_of(result.candidates[k]) for k in (1, 0)]
    assert [a.total for a in accepted] == [result.candidates[k].total for k in (1, 0)]
    ids = [a.id for a in accepted]
    assert addon.augment.jobs.accepted_id(graph, result.candidates[0]) == ids[1]
    # Accepting one twice is refused.
    with pytest.raises(RuntimeError, match="already augmented transition"):
        bpy.ops.augmg.augment_accept(index=0)
    assert len(graph.augmented()) == 2
    # The Motion Graph section's counts follow the graph walks use.
    assert counts.augmented_count == 2 and counts.edges == graph.summary()["edges"] > plain_edges
    log = draw(bpy, bpy.types.AUGMG_PT_motion_graph_result, bpy.context)
    assert "Augmented transitions: 2 (Augment section)" in labels_in(log)

    # The accepted list shows them, each with Discard; the rows show their ids.
    log = draw(bpy, bpy.types.AUGMG_PT_augment_accepted, bpy.context)
    assert operators_in(log) == ["augmg.augment_preview", "augmg.augment_discard"] * 2
    assert [vars(e[2]) for e in log if e[0] == "operator"] == [
        d for i in ids for d in ({"accepted": i}, {"id": i})
    ]
    row_log = []
    bpy.types.AUGMG_UL_augment_candidates.draw_item(
        SimpleNamespace(layout_type="DEFAULT"), bpy.context, Recorder(icons(bpy), row_log), s,
        s.found[0], 0, s, "found_index", 0,
    )  # fmt: skip
    assert ("label", f"#{ids[1]}") in row_log
    assert operators_in(row_log) == ["augmg.augment_remove"]

    # Discard takes one out of the graph; the plain graph is as before with none.
    assert bpy.ops.augmg.augment_discard(id=ids[0]) == {"FINISHED"}
    assert [a.id for a in graph.augmented()] == [ids[1]]
    with pytest.raises(RuntimeError, match=str(ids[0])):
        bpy.ops.augmg.augment_discard(id=ids[0])
    assert bpy.ops.augmg.augment_discard(id=ids[1]) == {"FINISHED"}
    assert graph.augmented() == [] and graph.transitions() == plain
    assert counts.augmented_count == 0 and counts.edges == plain_edges

    # Discarding a candidate row only shortens the list.
    n = len(s.found)
    gone = s.found[0].result
    assert bpy.ops.augmg.augment_remove(index=0) == {"FINISHED"}
    assert len(s.found) == n - 1 and gone not in [r.result for r in s.found]
    assert graph.augmented() == []
    assert bpy.ops.augmg.augment_accept(index=0) == {"FINISHED"}
    assert key_of(graph.augmented()[0]) == key_of(result.candidates[s.found[0].result])

    # Another graph for the scene: the list no longer belongs to it.
    use_graph(addon, scene, build_graph())
    assert not bpy.ops.augmg.augment_accept.poll()
    log = draw(bpy, bpy.types.AUGMG_PT_augment_candidates, bpy.context)
    assert any("graph changed" in t for t in labels_in(log))


def test_preview_writes_new_actions_and_markers(blank, addon, graph, keypoints_file):
    bpy = blank
    scene = bpy.context.scene
    obj = import_armature(bpy)
    old = obj.animation_data.action
    old_snap = action_snapshot(old)
    use_graph(addon, scene, graph)
    s = file_settings(scene, keypoints_file)
    assert bpy.ops.augmg.augment_find() == {"FINISHED"}
    result = addon.augment.jobs.scene_set(scene)
    c = result.candidates[0]
    s.lead, s.frame_start = 6, 11
    markers_before = len(scene.timeline_markers)
    actions_before = set(bpy.data.actions)

    assert bpy.ops.augmg.augment_preview.poll()
    assert bpy.ops.augmg.augment_preview() == {"FINISHED"}
    new = set(bpy.data.actions) - actions_before
    assert len(new) == 2 and old.name in bpy.data.actions
    assert action_snapshot(old) == old_snap and old.use_fake_user  # unchanged, kept
    active = obj.animation_data.action
    assert active in new and active.name.startswith("Augmented walk-jump")
    (plain_action,) = new - {active}
    assert plain_action.name.startswith("Plain walk-jump") and plain_action.use_fake_user

    motion, start = graph.candidate_clip(c, 6)
    assert key_range(active) == (11, 11 + motion.frame_count - 1)
    plain_motion, plain_start = graph.transition_clip(graph.cheapest_transition("walk", "jump"), 6)
    assert key_range(plain_action) == (11, 11 + plain_motion.frame_count - 1)
    marks = {m.name: m.frame for m in scene.timeline_markers}
    assert len(scene.timeline_markers) == markers_before + 4
    k = graph.window
    assert marks == {
        "augmg:augmented in": 11 + start,
        "augmg:augmented pose": 11 + start + c.reference_offset,
        "augmg:augmented out": 11 + start + c.frames - k,
        "augmg:plain blend": 11 + plain_start,
    }
    assert active["augmg_augment_reference"] == f"{s.found[0].reference_clip}:{c.reference[1]}"

    # The armature follows the candidate's clip: its root at the reference pose frame.
    names = [pb.name for pb in obj.pose.bones]
    scene.frame_set(11 + start + c.reference_offset)
    root = obj.pose.bones[names[0]].head.copy()
    basis = addon.common.space.conversion_matrix("-Z", "Y")
    want = basis @ motion.world_positions()[start + c.reference_offset][0]
    assert np.allclose(np.array(root), want, atol=1e-4 * motion.rest_height())

    # Scale FPS: the preview plays at the scene's 24 fps, its markers move with it.
    s.use_fps_scale = True
    before = {(m.name, m.frame) for m in scene.timeline_markers}
    assert bpy.ops.augmg.augment_preview() == {"FINISHED"}
    added = {(m.name, m.frame) for m in scene.timeline_markers} - before
    scale = 24.0 / graph.fps
    assert ("augmg:augmented in", 11 + round(start * scale)) in added
    assert ("augmg:plain blend", 11 + round(plain_start * scale)) in added
    first, last = key_range(obj.animation_data.action)
    assert first == 11 and abs((last - first) - (motion.frame_count - 1) * scale) <= 1
    assert action_snapshot(old) == old_snap

    # An accepted transition previews the same clip, its Action named by its id.
    s.use_fps_scale = False
    gid = graph.add_augmented(c)
    assert bpy.ops.augmg.augment_preview(accepted=gid) == {"FINISHED"}
    action = obj.animation_data.action
    assert action.name.startswith(f"Augmented #{gid} walk-jump")
    assert key_range(action) == (11, 11 + motion.frame_count - 1)
    with pytest.raises(RuntimeError, match=f"no augmented transition #{gid + 1}"):
        bpy.ops.augmg.augment_preview(accepted=gid + 1)

    # A failing preview (another skeleton) leaves everything as it was.
    cmu = DATA / "mocap" / "cmu_cgspeed" / "01_01.bvh"
    if cmu.is_file():
        assert bpy.ops.augmg.import_mocap(filepath=str(cmu)) == {"FINISHED"}
        before = scene_state(bpy, addon)
        with pytest.raises(RuntimeError):
            bpy.ops.augmg.augment_preview()
        assert scene_state(bpy, addon) == before


def test_panels_draw(blank, addon, graph, keypoints_file):
    bpy = blank
    ctx = bpy.context
    scene = ctx.scene
    log = draw(bpy, bpy.types.AUGMG_PT_augment, ctx)
    assert operators_in(log) == ["augmg.augment_find"]
    shown = [e[1] for e in log if e[0] == "prop"]
    assert shown[:3] == ["source", "frame_source", "marker"]
    assert {"from_label", "to_label", "viewpoint", "candidates", "max_offset"} <= set(shown)
    assert {"responsiveness", "match_weight"} <= set(shown)
    assert "Select a clip in the Reference Video section" in labels_in(log)
    assert "Build or load a motion graph first" in labels_in(log)
    log = draw(bpy, bpy.types.AUGMG_PT_augment_candidates, ctx)
    assert labels_in(log) == ["No candidates yet"]
    log = draw(bpy, bpy.types.AUGMG_PT_augment_accepted, ctx)
    assert labels_in(log) == ["No motion graph in memory"]

    use_graph(addon, scene, graph)
    s = file_settings(scene, keypoints_file)
    log = draw(bpy, bpy.types.AUGMG_PT_augment, ctx)
    shown = [e[1] for e in log if e[0] == "prop"]
    assert shown[:3] == ["source", "keypoints_path", "keypoints_index"]
    assert f"Graph labels: {scene.augmg_graph.labels}" in labels_in(log)

    assert bpy.ops.augmg.augment_find() == {"FINISHED"}
    log = draw(bpy, bpy.types.AUGMG_PT_augment, ctx)
    assert s.status in labels_in(log)
    log = draw(bpy, bpy.types.AUGMG_PT_augment_candidates, ctx)
    assert ("list", "AUGMG_UL_augment_candidates", "found") in log
    ops = [e for e in log if e[0] == "operator"]
    assert [e[1] for e in ops] == [
        "augmg.augment_preview",
        "augmg.augment_accept",
        "augmg.augment_remove",
    ]
    assert all(vars(e[2]) == {"index": s.found_index} for e in ops)
    assert {"lead", "frame_start", "use_fps_scale"} <= {e[1] for e in log if e[0] == "prop"}
    assert "Make the target armature active" in labels_in(log)
    row = s.found[0]
    assert f"1. Reference: {row.reference_clip} frame {row.reference_frame}" in labels_in(log)
    assert ("icon_of", addon.augment.thumbnails.THUMBNAIL_IMAGE) in log
    row_log = []
    for layout_type in ("DEFAULT", "GRID"):
        bpy.types.AUGMG_UL_augment_candidates.draw_item(
            SimpleNamespace(layout_type=layout_type), ctx, Recorder(icons(bpy), row_log), s,
            row, 0, s, "found_index", 2,
        )  # fmt: skip
    assert ("label", f"1. {row.reference_clip}:{row.reference_frame}") in row_log
    assert ("label", f"{row.total:.3g}") in row_log
    assert [e for e in row_log if e[0] == "operator"] == [
        ("operator", "augmg.augment_accept", SimpleNamespace(index=2)),
        ("operator", "augmg.augment_remove", SimpleNamespace(index=2)),
    ]
    log = draw(bpy, bpy.types.AUGMG_PT_augment_accepted, ctx)
    assert labels_in(log) == ["None yet: accept a candidate"]

    # While a search runs: its progress and Cancel instead of Find; the graph stays as it is.
    job = addon.augment.jobs.prepare_find(scene)
    addon.common.jobs.add(scene, job)
    try:
        log = draw(bpy, bpy.types.AUGMG_PT_augment, ctx)
        assert any(e[0] == "progress" for e in log)
        assert "augmg.augment_cancel" in operators_in(log)
        assert "augmg.augment_find" not in operators_in(log)
        assert not bpy.ops.augmg.augment_find.poll()
        assert not bpy.ops.augmg.augment_accept.poll()
        assert not bpy.ops.augmg.augment_discard.poll()
    finally:
        addon.common.jobs.remove(job)

    # The reference video source shows the clip and the frame it reads.
    s.source = "CLIP"
    if VIDEO.is_file():
        assert bpy.ops.augmg.video_clip_load(filepath=str(VIDEO)) == {"FINISHED"}
        log = draw(bpy, bpy.types.AUGMG_PT_augment, ctx)
        assert "Clip: cam01.mp4" in labels_in(log)
        assert any("no timeline marker is named" in t for t in labels_in(log))
        s.frame_source = "CURRENT"
        log = draw(bpy, bpy.types.AUGMG_PT_augment, ctx)
        assert any(t.startswith("Footage frame 0: cam01.mp4") for t in labels_in(log))


def test_bad_input_reports_an_error_and_changes_nothing(blank, addon, graph, tmp_path):
    bpy = blank
    scene = bpy.context.scene

    def unchanged(match, call=None):
        before = scene_state(bpy, addon)
        with pytest.raises(RuntimeError, match=match):
            (call or bpy.ops.augmg.augment_find)()
        assert scene_state(bpy, addon) == before

    # No graph: the button is off and says why; the job cannot be made either.
    assert not bpy.ops.augmg.augment_find.poll()
    with pytest.raises(ValueError, match="no motion graph"):
        addon.augment.jobs.prepare_find(scene)
    scene.augmg_graph.graph_path = str(tmp_path / "missing.mgraph")
    assert not bpy.ops.augmg.augment_find.poll()
    scene.augmg_graph.graph_path = ""

    use_graph(addon, scene, graph)
    good = write_openpose(tmp_path / "crouch.json", crouch_points(graph))
    s = file_settings(scene, good, "walk", "fly")
    unchanged("unknown label 'fly'")
    s.to_label = ""
    unchanged("From and To labels")
    s.to_label = "jump"
    s.keypoints_path = str(tmp_path / "missing.json")
    unchanged("no file")
    s.keypoints_path = str(good)
    s.keypoints_index = 3
    unchanged("holds 1 pose: choose Pose 0")
    s.keypoints_index = 0
    few = write_openpose(tmp_path / "few.json", crouch_points(graph, {"head", "neck", "pelvis"}))
    s.keypoints_path = str(few)
    unchanged("no person found")

    # The reference video source: no clip, nobody in the frame (a movie of grey frames), no
    # marker, a marker outside the clip.
    s.source = "CLIP"
    unchanged("no movie clip")
    ffmpeg = shutil.which("ffmpeg")
    if ffmpeg:
        from augmg.images import write_png

        for k in range(6):
            write_png(tmp_path / f"grey{k:04d}.png", np.full((120, 160, 3), 90 + k, np.uint8))
        movie = tmp_path / "grey.avi"
        subprocess.run(
            [ffmpeg, "-y", "-loglevel", "error", "-framerate", "24", "-i",
             str(tmp_path / "grey%04d.png"), "-c:v", "mjpeg", "-q:v", "3", str(movie)],
            check=True,
        )  # fmt: skip
        assert bpy.ops.augmg.video_clip_load(filepath=str(movie)) == {"FINISHED"}
        s.frame_source = "CURRENT"
        unchanged("no person found in grey.avi, frame 1")
        s.frame_source = "MARKER"
        assert bpy.ops.augmg.video_clip_remove() == {"FINISHED"}
    if VIDEO.is_file():
        assert bpy.ops.augmg.video_clip_load(filepath=str(VIDEO)) == {"FINISHED"}
        unchanged("no timeline marker is named 'augmg:transition'")
        scene.timeline_markers.new("augmg:transition", frame=500)
        unchanged("outside the clip")

    # Nothing to accept or preview without a search; a stale list is refused.
    assert not bpy.ops.augmg.augment_accept.poll()
    assert not bpy.ops.augmg.augment_preview.poll()


def test_cancel_leaves_the_scene_unchanged(blank, addon, graph, keypoints_file):
    bpy = blank
    scene = bpy.context.scene
    use_graph(addon, scene, graph)
    file_settings(scene, keypoints_file)
    assert bpy.ops.augmg.augment_find() == {"FINISHED"}
    before = scene_state(bpy, addon)
    reports = []
    op = SimpleNamespace(report=lambda kind, msg: reports.append((kind, msg)))

    scene.augmg_augment.viewpoint = "RIGHT"
    job = addon.augment.jobs.prepare_find(scene)
    addon.common.jobs.add(scene, job)
    try:
        assert bpy.ops.augmg.augment_cancel() == {"FINISHED"}
        assert job.progress.cancelled
        job.start()  # in the background thread, as the modal operator runs it
        job.join(60)
        assert job.done and job.cancelled and job.error is None
    finally:
        addon.common.jobs.remove(job)
    assert addon.common.jobs.apply(op, scene, job) == {"CANCELLED"}
    assert reports and "cancelled" in reports[0][1]
    scene.augmg_augment.viewpoint = "AUTO"
    assert scene_state(bpy, addon) == before

    # Cancelled after the work ended (the search cannot stop part way): dropped too.
    job = addon.augment.jobs.prepare_find(scene)
    job.run()
    assert job.candidates
    job.cancel()
    assert addon.common.jobs.apply(op, scene, job) == {"CANCELLED"}
    assert scene_state(bpy, addon) == before


def test_find_from_a_reference_video_frame(blank, addon, graph):
    import augmg

    bpy = blank
    scene = bpy.context.scene
    assert (scene.render.fps, scene.render.fps_base) == (24, 1.0)
    use_graph(addon, scene, graph)
    assert bpy.ops.augmg.video_clip_load(filepath=str(VIDEO)) == {"FINISHED"}
    clip = scene.augmg_video.clips[0].clip
    assert clip.fps == 60 and clip.frame_start == 1
    s = scene.augmg_augment
    s.from_label, s.to_label = "walk", "jump"
    s.match_weight = OPTIONS["match_weight"]
    # Scene frame 13 shows footage frame (13 - 1) * 60 / 24 = 30 (the Seconds mapping); the
    # marker nearest the current frame counts.
    scene.timeline_markers.new("augmg:transition", frame=13)
    scene.timeline_markers.new("augmg:transition", frame=40)
    scene.timeline_markers.new("walk", frame=1)
    scene.frame_current = 20
    assert bpy.ops.augmg.augment_find() == {"FINISHED"}
    kp = augmg.estimate_pose_in_video(VIDEO, 30)
    # A video frame's neighbours are its context: 3 frames either side over 0.1 s.
    around = augmg.poses_around(VIDEO, 30)
    assert [round(dt * 60) for dt, _ in around] == [-6, -4, -2, 2, 4, 6]
    want, view = direct(graph, kp, context=around)
    result = addon.augment.jobs.scene_set(scene)
    assert [key_of(c) for c in result.candidates] == [key_of(c) for c in want]
    assert_rows_match(s, graph, want)
    assert s.pose_viewpoint == view
    assert "cam01.mp4, frame 13 (marker 'augmg:transition')" in result.where

    # The Clip Frames mapping: scene frame 13 shows footage frame 12.
    scene.augmg_video.frame_mapping = "CLIP"
    pose = addon.augment.jobs.read_pose_input(scene, s)
    assert pose.index == 12
    s.frame_source = "CURRENT"
    assert addon.augment.jobs.read_pose_input(scene, s).index == 19


def test_modal_search_polls_progress_and_esc_cancels(blank, addon, graph, keypoints_file):
    """The modal operator's loop, driven by hand (modal timers never fire without a window)."""
    bpy = blank
    scene = bpy.context.scene
    use_graph(addon, scene, graph)
    file_settings(scene, keypoints_file)
    find = bpy.types.AUGMG_OT_augment_find
    before = scene_state(bpy, addon)

    def modal_run(job, events):
        reports = []
        op = SimpleNamespace(
            _job=job, _timer=None, _scene_uid=scene.session_uid, report=lambda *a: reports.append(a)
        )
        op._end = lambda context: find._end(op, context)
        addon.common.jobs.add(scene, job)
        job.start()
        results = [find.modal(op, bpy.context, event) for event in events]
        if results[-1] == {"PASS_THROUGH"}:
            job.join(60)
            timer = SimpleNamespace(type="TIMER", value="NOTHING")
            results.append(find.modal(op, bpy.context, timer))
        assert addon.augment.jobs.job_for(scene) is None  # the panel's progress goes away
        return results, reports

    esc = SimpleNamespace(type="ESC", value="PRESS")
    results, reports = modal_run(addon.augment.jobs.prepare_find(scene), [esc])
    assert results == [{"CANCELLED"}] and "cancelled" in reports[-1][1]  # gives back at once
    assert scene_state(bpy, addon) == before

    job = addon.augment.jobs.prepare_find(scene)
    results, reports = modal_run(job, [SimpleNamespace(type="TIMER", value="NOTHING")])
    assert results[-1] == {"FINISHED"} and job.candidates
    assert addon.augment.jobs.scene_set(scene).candidates == job.candidates
    assert len(scene.augmg_augment.found) == len(job.candidates)


def test_undo_and_redo_of_a_search(blank, addon, graph, keypoints_file):
    """The list and its key are memfile-undoable (steps pushed by hand: background bpy.ops
    calls push none); the search they name stays in memory."""
    bpy = blank
    scene = bpy.context.scene
    use_graph(addon, scene, graph)
    s = file_settings(scene, keypoints_file)
    screen = {"screen": bpy.data.screens[0], "active_object": None}
    bpy.ops.ed.undo_push(message="ready")
    assert bpy.ops.augmg.augment_find() == {"FINISHED"}
    bpy.ops.ed.undo_push(message="found")
    first = (s.candidates_key, len(s.found))
    s.viewpoint = "BACK"
    assert bpy.ops.augmg.augment_find() == {"FINISHED"}
    bpy.ops.ed.undo_push(message="found again")
    assert s.candidates_key != first[0]
    with bpy.context.temp_override(**screen):
        assert bpy.ops.ed.undo() == {"FINISHED"}
    s = bpy.context.scene.augmg_augment
    assert (s.candidates_key, len(s.found)) == first
    # The undone graph key names the same graph in memory: the list is usable again.
    assert addon.augment.jobs.usable(bpy.context.scene)
    assert bpy.ops.augmg.augment_accept(index=0) == {"FINISHED"}
    assert len(graph.augmented()) == 1


def test_preview_retargets_onto_the_artists_character(blank, addon, graph, keypoints_file):
    from test_addon_fixtures import CHARACTERS, FIXTURES, limb_error

    bpy = blank
    scene = bpy.context.scene
    with bpy.data.libraries.load(str(FIXTURES / "rigify_style.blend")) as (src, dst):
        dst.objects = ["Rig", "Rig_Body"]  # appended: the fixture file is only read
    for obj in dst.objects:
        scene.collection.objects.link(obj)
    rig = bpy.data.objects["Rig"]
    for o in scene.objects:
        o.select_set(o == rig)
    bpy.context.view_layer.objects.active = rig
    use_graph(addon, scene, graph)
    s = file_settings(scene, keypoints_file)
    assert bpy.ops.augmg.augment_find() == {"FINISHED"}
    c = addon.augment.jobs.scene_set(scene).candidates[0]
    s.lead, s.frame_start = 6, 1
    with pytest.raises(RuntimeError, match="has no bones named"):
        bpy.ops.augmg.augment_preview()
    s.retarget = True
    actions_before = set(bpy.data.actions)
    assert bpy.ops.augmg.augment_preview() == {"FINISHED"}
    assert len(set(bpy.data.actions) - actions_before) == 2
    assert rig.animation_data.action.name.startswith("Augmented walk-jump")
    motion, _ = graph.candidate_clip(c, 6)
    assert limb_error(bpy, rig, motion, CHARACTERS["rigify_style.blend"][2]) <= 5.0
