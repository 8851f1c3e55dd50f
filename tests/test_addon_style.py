"""The sidebar's Style section: learn a behaviour model from timeline markers (plain names or
``augmg:<action>``, optionally a confusion matrix file), show it, save/load it, and generate
behaviour through the motion graph as a new Action with a marker per segment (sync, cancel).

The motion graph: DeepMimic BVH conversions (walk and run unrolled to 4 cycles, punch, kick)
at a 100% threshold, built once through the API and handed to the scenes as a graph file.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from blend_state import action_keys
from ui_recorder import Recorder, draw, labels_in, operators_in

REPO = Path(__file__).resolve().parents[1]
DATA = Path(os.environ.get("AUGMG_DATA", REPO / ".." / "shared" / "data"))
BVH = DATA / "mocap" / "deepmimic" / "bvh"
CLIPS = {"walk": 4, "run": 4, "punch": 1, "kick": 1}  # label -> loop cycles
#: The marked behaviour: (action, frames); every action is followed by another somewhere.
PLAN = [
    ("walk", 40),
    ("run", 30),
    ("punch", 20),
    ("walk", 30),
    ("kick", 25),
    ("run", 30),
    ("walk", 20),
    ("punch", 20),
    ("kick", 20),
    ("walk", 20),
]
SEED = 3  # a seed whose sampled 20 s the graph plays segment for segment (checked below)

pytestmark = [pytest.mark.blender]


def clip_path(label):
    return BVH / f"humanoid3d_{label}.bvh"


@pytest.fixture(scope="module")
def graph_file(tmp_path_factory, addon):
    import augmg

    clips = [augmg.load_bvh(clip_path(k)).looped(n) for k, n in CLIPS.items()]
    graph = augmg.MotionGraph.build(clips, list(CLIPS), threshold="100%")
    assert graph.summary()["labels_dropped"] == []
    path = tmp_path_factory.mktemp("style") / "graph.mgraph"
    graph.save(path)
    return path


def mark(scene, plan=PLAN, prefix="", frame=1):
    """One marker per segment of ``plan`` from ``frame``; the scene's range ends the last."""
    for action, frames in plan:
        scene.timeline_markers.new(prefix + action, frame=frame)
        frame += frames
    scene.frame_end = frame - 1


def labels_of(plan):
    return [a for a, n in plan for _ in range(n)]


def import_armature(bpy, label="walk"):
    assert bpy.ops.augmg.import_mocap(filepath=str(clip_path(label))) == {"FINISHED"}
    return bpy.context.view_layer.objects.active


def ready(bpy, graph_file):
    """An imported armature (active), the graph file and a style learned from PLAN."""
    scene = bpy.context.scene
    obj = import_armature(bpy)
    scene.augmg_graph.graph_path = str(graph_file)
    mark(scene)
    assert bpy.ops.augmg.style_learn() == {"FINISHED"}
    return scene, obj


def model(addon, scene):
    return addon.style.props.model_of(scene.augmg_style)


def action_snapshot(action):
    curves = action_keys(action)
    return ([s.identifier for s in action.slots], curves)


STYLE_PROPS = ("model_json", "status", "segments", "frames", "start")


def scene_state(bpy):
    """What a style operator could change: data-blocks, markers, frame range and rate, the
    style settings, each object's transform and active Action, and every Action's keys."""
    scene = bpy.context.scene
    s = scene.augmg_style
    return {
        "counts": {k: len(getattr(bpy.data, k)) for k in ("objects", "armatures", "actions")},
        "markers": [(m.name, m.frame) for m in scene.timeline_markers],
        "scene": (scene.frame_start, scene.frame_end, scene.render.fps, scene.render.fps_base),
        "style": {k: getattr(s, k) for k in STYLE_PROPS},
        "objects": {
            o.name: (
                tuple(map(tuple, o.matrix_world)),
                o.animation_data.action.name
                if o.animation_data and o.animation_data.action
                else None,
            )
            for o in bpy.data.objects
        },
        "actions": {a.name: (a.use_fake_user, action_snapshot(a)) for a in bpy.data.actions},
    }


def new_markers(before, scene):
    old = list(before)
    out = []
    for m in sorted(scene.timeline_markers, key=lambda m: m.frame):
        item = (m.name, m.frame)
        if item in old:
            old.remove(item)
        else:
            out.append(item)
    return out


# --------------------------------------------------------------------------------------------
# UI: a recording layout (panels cannot draw without a window)


# --------------------------------------------------------------------------------------------
# Tests


def test_registered_in_the_augmg_tab(blank, addon):
    bpy = blank
    names = ["AUGMG_PT_style", "AUGMG_PT_style_model", "AUGMG_PT_style_generate"]
    for name in names:
        panel = getattr(bpy.types, name)
        assert (panel.bl_space_type, panel.bl_region_type, panel.bl_category) == (
            "VIEW_3D",
            "UI",
            "AugMG",
        )
    assert bpy.types.AUGMG_PT_style.bl_label == "Style"
    for name in names[1:]:
        assert getattr(bpy.types, name).bl_parent_id == "AUGMG_PT_style"
    assert isinstance(bpy.context.scene.augmg_style, addon.style.props.AUGMG_PG_style_settings)
    for cls in addon.style.ops.classes:
        if cls.bl_idname in ("augmg.style_learn", "augmg.style_generate", "augmg.style_load"):
            assert cls.bl_options == {"REGISTER", "UNDO"}, cls.bl_idname
    assert addon.common.jobs.on_load_pre in bpy.app.handlers.load_pre
    assert bpy.ops.augmg.style_learn.poll()
    assert not bpy.ops.augmg.style_generate.poll()  # no armature, style or graph
    assert not bpy.ops.augmg.style_save.poll()
    assert not bpy.ops.augmg.style_cancel.poll()
    assert bpy.context.scene.augmg_style.start == addon.style.props.START_ANY


def test_learn_from_plain_markers_counts_the_transitions(blank, addon):
    import augmg

    bpy = blank
    scene = bpy.context.scene
    scene.render.fps = 20
    mark(scene)
    markers_before = [(m.name, m.frame) for m in scene.timeline_markers]
    assert bpy.ops.augmg.style_learn() == {"FINISHED"}
    m = model(addon, scene)
    s = scene.augmg_style
    labels = labels_of(PLAN)
    assert m.labels == ["kick", "punch", "run", "walk"] and m.plain and m.fps == 20
    a = m.transition_matrix()
    np.testing.assert_allclose(a, augmg.behaviour.count_transitions([labels], m.labels))
    np.testing.assert_array_equal(np.diag(a), 0.0)
    np.testing.assert_allclose(a.sum(axis=1), 1.0)
    assert a[m.labels.index("walk"), m.labels.index("run")] == pytest.approx(1 / 3)
    # Durations are the run lengths; the last run, cut off by the end of the data, is not one.
    runs = {x: [n for y, n in PLAN[:-1] if y == x] for x in m.labels}
    for x, mean in m.mean_durations().items():
        assert mean == pytest.approx(np.mean(runs[x]) / 20), x
    assert (s.segments, s.frames) == (len(PLAN), len(labels))
    assert s.status.startswith(f"Learned from {len(PLAN)} segments, {len(labels)} frames at 20 fps")
    assert [(m.name, m.frame) for m in scene.timeline_markers] == markers_before
    assert bpy.ops.augmg.style_save.poll()

    # The scene's range ends the last segment; frames before the first marker are unlabelled,
    # markers after the range are ignored, one action marked twice in a row is one segment.
    scene.timeline_markers.clear()
    for name, frame in [("run", 5), ("walk", 15), ("walk", 20), ("run", 30), ("kick", 200)]:
        scene.timeline_markers.new(name, frame=frame)
    scene.frame_start, scene.frame_end = 10, 44
    assert addon.common.markers.marked_segments(scene) == [
        ("run", 10, 15),
        ("walk", 15, 30),
        ("run", 30, 45),
    ]
    assert bpy.ops.augmg.style_learn() == {"FINISHED"}
    assert model(addon, scene).labels == ["run", "walk"] and s.frames == 35


def test_augmg_markers_come_first_and_sources_choose(blank, addon):
    bpy = blank
    scene = bpy.context.scene
    other = [("punch", 12), ("kick", 8), ("punch", 10), ("kick", 6)]
    mark(scene, other, prefix="augmg:")
    end = scene.frame_end
    mark(scene)  # plain markers over the same frames (and a longer range)
    s = scene.augmg_style
    segs = addon.common.markers.marked_segments
    assert [x[0] for x in segs(scene, "AUTO")][:4] == ["punch", "kick", "punch", "kick"]
    assert [x[0] for x in segs(scene, "AUGMG")] == ["punch", "kick", "punch", "kick"]
    assert segs(scene, "AUGMG")[-1][2] == scene.frame_end + 1  # the range ends the last one
    assert [x[0] for x in segs(scene, "PLAIN")] == [a for a, _ in PLAN]
    scene.frame_end = end
    assert bpy.ops.augmg.style_learn() == {"FINISHED"}  # AUTO: the augmg: ones
    assert model(addon, scene).labels == ["kick", "punch"] and s.frames == 36
    s.marker_source = "PLAIN"
    scene.frame_end = sum(n for _, n in PLAN)
    assert bpy.ops.augmg.style_learn() == {"FINISHED"}
    assert model(addon, scene).labels == ["kick", "punch", "run", "walk"]


def test_learn_with_a_confusion_file(blank, addon, tmp_path):
    bpy = blank
    scene = bpy.context.scene
    mark(scene)
    actions = ["kick", "punch", "run", "walk"]
    confusion = {a: {b: (8.0 if a == b else 1.0) for b in actions + ["idle"]} for a in actions}
    path = tmp_path / "confusion.json"
    path.write_text(json.dumps(confusion))
    s = scene.augmg_style
    s.confusion_path = str(path)
    assert bpy.ops.augmg.style_learn() == {"FINISHED"}
    m = model(addon, scene)
    assert not m.plain and m.labels == actions and m.observed == actions + ["idle"]
    np.testing.assert_allclose(m.emission_matrix()[0], [8 / 12, 1 / 12, 1 / 12, 1 / 12, 1 / 12])
    a = m.transition_matrix()
    np.testing.assert_allclose(np.diag(a), 0.0, atol=1e-12)
    np.testing.assert_allclose(a.sum(axis=1), 1.0)
    assert "confusion confusion.json" in s.status and "EM iterations" in s.status

    before = {k: getattr(s, k) for k in STYLE_PROPS}
    for text, match in [
        ("[1, 2]", "write it as"),
        ("{not json", "is not JSON"),
        ('{"walk": 3}', "row of 'walk' is not an object"),
        ('{"walk": {"walk": "x"}}', "not a number"),
    ]:
        path.write_text(text)
        with pytest.raises(RuntimeError, match=match):
            bpy.ops.augmg.style_learn()
    s.confusion_path = str(tmp_path / "none.json")
    with pytest.raises(RuntimeError, match="no confusion file"):
        bpy.ops.augmg.style_learn()
    path.write_text(json.dumps({"walk": {"walk": 1.0}, "run": {"run": 1.0}}))
    s.confusion_path = str(path)
    with pytest.raises(RuntimeError):  # the marked punch and kick have no confusion rows
        bpy.ops.augmg.style_learn()
    assert {k: getattr(s, k) for k in STYLE_PROPS} == before


def test_panels_draw_and_hand_generate_settings_to_the_operator(blank, addon, graph_file):
    bpy = blank
    ctx = bpy.context
    log = draw(bpy, bpy.types.AUGMG_PT_style, ctx)
    assert operators_in(log) == ["augmg.style_learn"]
    assert {e[1] for e in log if e[0] == "prop"} == {
        "marker_source",
        "confusion_path",
        "min_seconds",
        "max_seconds",
    }
    assert any(t.startswith("the timeline has no action markers") for t in labels_in(log))
    log = draw(bpy, bpy.types.AUGMG_PT_style_model, ctx)
    assert "No style yet: learn or load one" in labels_in(log)
    assert operators_in(log) == ["augmg.style_save", "augmg.style_load"]

    scene, _ = ready(bpy, graph_file)
    log = draw(bpy, bpy.types.AUGMG_PT_style, ctx)
    assert f"{len(PLAN)} segments, 255 frames: kick, punch, run, walk" in labels_in(log)
    assert any(t.startswith("Learned from") for t in labels_in(log))
    log = draw(bpy, bpy.types.AUGMG_PT_style_model, ctx)
    shown = labels_in(log)
    assert "4 actions at 24 fps, labels as truth" in shown
    # The matrix grid: a header, then per action its name, 4 probabilities and its mean.
    head = shown.index("from \\ to")
    assert shown[head + 1 : head + 6] == ["kick", "punch", "run", "walk", "mean"]
    walk_row = shown[head + 6 + 3 * 6 : head + 6 + 4 * 6]
    assert walk_row == ["walk", ".33", ".33", ".33", "·", f"{30 / 24:.2f}s"]
    assert any(t.startswith("Starts: walk 1") for t in shown)
    # Past MAX_GRID actions: one line per action with its likeliest successors.
    lines = []
    names = [f"action{k}" for k in range(addon.style.panel.MAX_GRID + 2)]
    n = len(names)
    mat = (np.ones((n, n)) - np.eye(n)) / (n - 1)
    icons = bpy.types.UILayout.bl_rna.functions["prop"].parameters["icon"].enum_items.keys()
    addon.style.panel.draw_matrix(
        Recorder(set(icons), lines), names, mat, dict.fromkeys(names, 1.0)
    )
    assert [e[0] for e in lines] == ["label"] * n
    assert lines[0][1] == "action0 (1.00s) -> action1 .12, action2 .12, action3 .12"

    s = scene.augmg_style
    s.seconds, s.seed, s.frame_start, s.start = 7.5, 4, 11, "run"
    s.use_fps_scale = s.update_scene_duration = True
    log = draw(bpy, bpy.types.AUGMG_PT_style_generate, ctx)
    ops = [e for e in log if e[0] == "operator"]
    assert [e[1] for e in ops] == ["augmg.style_generate"]
    handed = vars(ops[0][2])
    assert set(handed) <= set(bpy.ops.augmg.style_generate.get_rna_type().properties.keys())
    assert handed == {
        "seconds": 7.5,
        "seed": 4,
        "frame_start": 11,
        "use_fps_scale": True,
        "update_scene_fps": False,
        "update_scene_duration": True,
        "retarget": False,
        "start": "run",
    }
    assert {e[1] for e in log if e[0] == "prop"} == set(addon.style.props.GENERATE_SETTINGS) | {
        "start"
    }
    s.start = addon.style.props.START_ANY
    log = draw(bpy, bpy.types.AUGMG_PT_style_generate, ctx)
    assert vars(next(e[2] for e in log if e[0] == "operator"))["start"] == ""

    # While a job runs its section shows progress and Cancel instead of the button.
    job = addon.style.jobs.prepare_generate(ctx, "walk", 2.0, 0)
    addon.common.jobs.add(scene, job)
    try:
        log = draw(bpy, bpy.types.AUGMG_PT_style_generate, ctx)
        assert any(e[0] == "progress" for e in log)
        assert operators_in(log) == ["augmg.style_cancel"]
        assert operators_in(draw(bpy, bpy.types.AUGMG_PT_style, ctx)) == ["augmg.style_learn"]
        assert not bpy.ops.augmg.style_learn.poll() and not bpy.ops.augmg.style_generate.poll()
    finally:
        addon.common.jobs.remove(job)


def test_generate_writes_a_new_action_with_markers_of_the_sampled_sequence(
    blank, addon, graph_file
):
    bpy = blank
    scene, obj = ready(bpy, graph_file)
    old = obj.animation_data.action
    before = scene_state(bpy)
    m = model(addon, scene)
    plan = m.sample("walk", 20.0, SEED)
    graph = addon.common.store.graphs.get(scene)
    walk = graph.walk_detailed([a for a, _ in plan], [n / m.fps for _, n in plan], seed=SEED)
    assert [seg[0] for seg in walk.segments] == [a for a, _ in plan]  # the graph plays them all

    assert bpy.ops.augmg.style_generate.poll()
    assert bpy.ops.augmg.style_generate(seconds=20.0, start="walk", seed=SEED) == {"FINISHED"}
    new = obj.animation_data.action
    assert new is not old and new.name == f"Style 20s seed {SEED}"
    after = scene_state(bpy)
    assert after["counts"] == {**before["counts"], "actions": before["counts"]["actions"] + 1}
    for name, (_, snap) in before["actions"].items():
        assert after["actions"][name][1] == snap, name  # the user's Actions keep their keys
    assert old.use_fake_user  # kept in the file although nothing uses it now
    assert {k: v[0] for k, v in after["objects"].items()} == {
        k: v[0] for k, v in before["objects"].items()
    }
    assert after["style"] == before["style"] and after["scene"] == before["scene"]

    # One new marker per segment, named by its action, where the walk's segment starts.
    added = new_markers(before["markers"], scene)
    assert [name for name, _ in added] == [a for a, _ in plan]
    assert added == addon.common.markers.segment_frames(walk.segments, 1)
    assert tuple(map(int, new.frame_range)) == (1, walk.motion.frame_count)
    assert abs(walk.motion.frame_count / graph.fps - 20.0) < 0.1
    assert new["augmg_walk_seed"] == SEED and new["augmg_style_start"] == "walk"
    assert new["augmg_walk_sequence"] == addon.style.jobs.plan_text(plan, m.fps)

    # The graph's Walk operator given the same sequence and seed writes the same keys.
    snap = action_snapshot(new)
    assert bpy.ops.augmg.graph_walk(sequence=new["augmg_walk_sequence"], seed=SEED) == {"FINISHED"}
    assert action_snapshot(obj.animation_data.action) == snap

    # Frame start, resampling to the scene's rate and the scene's end frame.
    scene.render.fps = 24
    bpy.ops.augmg.style_generate(
        seconds=5.0, start="run", seed=1, frame_start=500, use_fps_scale=True,
        update_scene_duration=True,
    )  # fmt: skip
    first, last = map(int, obj.animation_data.action.frame_range)
    assert first == 500 and abs((last - first + 1) / 24 - 5.0) < 0.1
    assert scene.frame_end == last
    later = sorted((x.frame, x.name) for x in scene.timeline_markers if x.frame >= 500)
    assert later[0] == (500, "run") and later[-1][0] <= last


def test_same_seed_same_action(blank, addon, graph_file):
    bpy = blank
    scene, obj = ready(bpy, graph_file)
    keys, marks = [], []
    for seed in (5, 5, 6):
        before = [(x.name, x.frame) for x in scene.timeline_markers]
        assert bpy.ops.augmg.style_generate(seconds=8.0, seed=seed) == {"FINISHED"}
        keys.append(action_snapshot(obj.animation_data.action))
        marks.append(new_markers(before, scene))
    assert keys[0] == keys[1] and marks[0] == marks[1]
    assert keys[0] != keys[2]


def test_cancel_leaves_the_scene_unchanged(blank, addon, graph_file):
    bpy = blank
    scene, _ = ready(bpy, graph_file)
    ops = addon.style.ops
    before = scene_state(bpy)
    reports = []
    op = SimpleNamespace(report=lambda kind, msg: reports.append((kind, msg)))

    # The panel's Cancel button stops the job running for the scene (here before it works).
    for job in (
        ops.prepare_generate(bpy.context, "walk", 20.0, 0),
        ops.prepare_learn(scene),
    ):
        addon.common.jobs.add(scene, job)
        try:
            assert bpy.ops.augmg.style_cancel.poll()
            assert bpy.ops.augmg.style_cancel() == {"FINISHED"}
            assert job.progress.cancelled
            job.start()  # in the background thread, as the modal operator runs it
            job.join(30)
            assert job.done and job.cancelled and job.result is None and job.error is None
        finally:
            addon.common.jobs.remove(job)
        assert addon.common.jobs.apply(op, scene, job) == {"CANCELLED"}
        assert reports[-1][0] == {"WARNING"} and "cancelled; nothing changed" in reports[-1][1]
        assert scene_state(bpy) == before

    # Cancelled after the work is done but before it is applied: still nothing changes.
    job = ops.prepare_generate(bpy.context, "walk", 20.0, 0)
    job.start()
    job.join(30)
    assert job.result is not None
    job.cancel()
    assert addon.common.jobs.apply(op, scene, job) == {"CANCELLED"}
    assert scene_state(bpy) == before


def test_modal_jobs_poll_and_esc_cancels(blank, addon, graph_file):
    """The modal loop, driven by hand (modal timers never fire without a window)."""
    bpy = blank
    scene, obj = ready(bpy, graph_file)
    ops = addon.style.ops
    base = addon.common.jobs.JobOperator
    assert bpy.ops.augmg.style_generate("INVOKE_DEFAULT", seed=2) == {"FINISHED"}  # sync here
    before = scene_state(bpy)

    def modal_run(job, events):
        reports = []
        op = SimpleNamespace(
            _job=job, _timer=None, _scene_uid=scene.session_uid, report=lambda *a: reports.append(a)
        )
        op._end = lambda context: base._end(op, context)
        addon.common.jobs.add(scene, job)
        job.start()
        results = []
        for event in events:
            results.append(base.modal(op, bpy.context, event))
            if results[-1] != {"PASS_THROUGH"}:
                break
        else:
            job.join(60)
            results.append(base.modal(op, bpy.context, SimpleNamespace(type="TIMER", value="")))
        assert ops.job_for(scene) is None  # the panel's progress goes away
        return results, reports

    esc = SimpleNamespace(type="ESC", value="PRESS")
    timer = SimpleNamespace(type="TIMER", value="NOTHING")
    for job in (ops.prepare_generate(bpy.context, "", 20.0, 9), ops.prepare_learn(scene)):
        results, reports = modal_run(job, [esc])  # done at once, or at the next event
        assert results[-1] == {"CANCELLED"} and job.cancelled
        assert "cancelled" in reports[-1][1]
        assert scene_state(bpy) == before

    n = len(bpy.data.actions)
    results, reports = modal_run(ops.prepare_generate(bpy.context, "", 3.0, 9), [timer])
    assert results[-1] == {"FINISHED"} and len(bpy.data.actions) == n + 1
    assert obj.animation_data.action.name.startswith("Style 3s seed 9")


def test_bad_input_reports_an_error_and_changes_nothing(blank, addon, graph_file):
    bpy = blank
    scene = bpy.context.scene
    s = scene.augmg_style

    def unchanged(match, call):
        before = scene_state(bpy)
        with pytest.raises(RuntimeError, match=match):
            call()
        assert scene_state(bpy) == before

    learn = bpy.ops.augmg.style_learn
    unchanged("the timeline has no action markers", learn)
    # What the operator returns and reports (bpy.ops turns an ERROR report into RuntimeError).
    reports = []
    op = SimpleNamespace(
        report=lambda kind, msg: reports.append((kind, msg)),
        prepare=lambda context: addon.style.jobs.prepare_learn(context.scene),
    )
    assert addon.common.jobs.JobOperator.execute(op, bpy.context) == {"CANCELLED"}
    assert reports == [({"ERROR"}, reports[0][1])]
    assert reports[0][1].startswith("the timeline has no action markers: add a marker named")
    scene.timeline_markers.new("F_01", frame=1).name = ""  # unnamed markers name no action
    unchanged("the timeline has no action markers", learn)
    mark(scene, [("walk", 30), ("walk", 20)])
    unchanged(r"only one action \('walk'\)", learn)
    s.marker_source = "AUGMG"
    unchanged("no markers named 'augmg:<action>'", learn)
    s.marker_source = "AUTO"
    scene.timeline_markers.new("run", frame=31)
    unchanged("markers 'walk' and 'run' are both at frame 31", learn)
    scene.timeline_markers.clear()
    mark(scene, [("walk", 30), ("run", 20)], frame=100)
    scene.frame_end = 50
    unchanged("no action marker lies within the scene's frame range 1..50", learn)
    scene.timeline_markers.clear()

    # Generating: an unknown start action, and style actions the graph lacks.
    scene, obj = ready(bpy, graph_file)
    gen = bpy.ops.augmg.style_generate
    unchanged(
        r"unknown start action 'fly'; the style has kick, punch, run, walk",
        lambda: gen(start="fly"),
    )
    scene.timeline_markers.clear()
    mark(scene, [("walk", 30), ("fly", 20), ("walk", 10)])
    assert learn() == {"FINISHED"}
    unchanged("must be motion graph labels: unknown label 'fly'", lambda: gen(seconds=10))
    # No graph: the button is disabled, and the operator says why when called anyway.
    scene.augmg_graph.graph_path = ""
    assert not gen.poll()
    with pytest.raises(ValueError, match="no motion graph: build or load one"):
        addon.style.jobs.prepare_generate(bpy.context, "", 5.0, 0)
    obj.select_set(False)
    bpy.context.view_layer.objects.active = None
    with pytest.raises(ValueError, match="make the target armature the active object"):
        addon.style.jobs.prepare_generate(bpy.context, "", 5.0, 0)


def test_save_and_load_the_style(blank, addon, graph_file, tmp_path):
    bpy = blank
    scene, _ = ready(bpy, graph_file)
    m = model(addon, scene)
    scene.augmg_style.start = "kick"
    path = tmp_path / "style.json"
    assert bpy.ops.augmg.style_save(filepath=str(path)) == {"FINISHED"}
    assert json.loads(path.read_text())["format"] == "augmg.behaviour"

    # The style is part of the .blend.
    blend = tmp_path / "scene.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    bpy.ops.wm.read_factory_settings(use_empty=True)
    addon.style.props.forget_models()
    bpy.ops.wm.open_mainfile(filepath=str(blend))
    s = bpy.context.scene.augmg_style
    assert model(addon, bpy.context.scene) == m and s.start == "kick"

    bpy.ops.wm.read_factory_settings(use_empty=True)
    s = bpy.context.scene.augmg_style
    with pytest.raises(RuntimeError, match="no file"):
        bpy.ops.augmg.style_load(filepath=str(tmp_path / "none.json"))
    assert s.model_json == ""
    assert bpy.ops.augmg.style_load(filepath=str(path)) == {"FINISHED"}
    assert model(addon, bpy.context.scene) == m and s.status.startswith("Loaded")
    assert s.start == addon.style.props.START_ANY  # a new scene's choice
    (tmp_path / "bad.json").write_text('{"format": "something else"}')
    before = scene_state(bpy)
    with pytest.raises(RuntimeError, match="bad.json"):
        bpy.ops.augmg.style_load(filepath=str(tmp_path / "bad.json"))
    assert scene_state(bpy) == before
