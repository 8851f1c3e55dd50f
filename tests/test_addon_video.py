"""The sidebar's Reference Video section: movie clips, action labels as timeline markers,
training the action recogniser and recognising a clip as ``augmg:<action>`` markers.

The reference video is rendered once per module by the project's renderer (six actions, the
front view, about 300 frames at 20 fps), loaded as a movie clip and labelled with markers at
its JSON segments' starts; the scene runs at Blender's default 24 fps unless a test says
otherwise, so scene frames and video frames differ.
"""

from __future__ import annotations

import inspect
import json
import math
import os
import time
from pathlib import Path
from types import SimpleNamespace

import pytest
from ui_recorder import Recorder, draw, icons, labels_in, operators_in

from tools.render import dataset

PREFIX = "augmg:"
DATA = Path(
    os.environ.get("AUGMG_DATA", Path(__file__).resolve().parents[1] / ".." / "shared" / "data")
)

pytestmark = [pytest.mark.blender]


@pytest.fixture(scope="module")
def reference(addon, tmp_path_factory):
    """The rendered reference video: its path and its JSON (labels, segments)."""
    out = tmp_path_factory.mktemp("reference")
    quiet = (
        {"quiet": True}
        if "quiet" in inspect.signature(dataset.render_performance).parameters
        else {}
    )
    dataset.render_performance(
        out, dataset.load_library(), 6, seed=1, views=["front"], check_frames=0, **quiet
    )
    info = json.loads((out / "front.json").read_text())
    assert len({s["label"] for s in info["segments"]}) >= 3
    return SimpleNamespace(path=out / "front.mp4", info=info, labels=info["labels"])


@pytest.fixture(scope="module")
def model_path(reference, tmp_path_factory):
    """A recogniser trained on the reference video with the Python API, saved to a file."""
    import augmg

    model = augmg.ActionRecognizer.train([reference.path], [reference.info])
    path = tmp_path_factory.mktemp("model") / "reference.augmgrec"
    model.save(path)
    return path


# --------------------------------------------------------------------------------------------
# Helpers


def load_clip(bpy, path):
    assert bpy.ops.augmg.video_clip_load(filepath=str(path)) == {"FINISHED"}
    s = bpy.context.scene.augmg_video
    return s.clips[s.clip_index].clip


def scene_frame(clip, scene, mapping, j):
    """Scene frame (fractional) showing footage frame j, written out independently."""
    if mapping == "CLIP":
        return clip.frame_start + j - clip.frame_offset
    fps = scene.render.fps / scene.render.fps_base
    return clip.frame_start + (j - clip.frame_offset) * fps / clip.fps


def mark_segments(bpy, clip, segments, mapping="TIME"):
    """A Mark Action at the scene frame of every segment start; returns (name, frame)s."""
    scene = bpy.context.scene
    made = []
    for seg in segments:
        frame = math.floor(scene_frame(clip, scene, mapping, seg["start"]) + 1e-6)
        scene.frame_current = frame
        assert bpy.ops.augmg.video_mark_action(action=seg["label"]) == {"FINISHED"}
        made.append((seg["label"], frame))
    return made


def labels_from_markers(scene, clip, mapping, frames, recognised):
    """Per video frame (20 fps source here: video frame = footage frame) the action of the last
    marker at or before its scene frame, from the recognised markers or from the others."""
    marks = sorted(
        (m.frame, m.name[len(PREFIX) :] if recognised else m.name)
        for m in scene.timeline_markers
        if m.name.startswith(PREFIX) == recognised
    )
    out = []
    for j in range(frames):
        f = scene_frame(clip, scene, mapping, j)
        names = [name for frame, name in marks if frame <= f + 1e-6]
        out.append(names[-1] if names and names[-1] != "-" else None)
    return out


def agreement(got, truth):
    pairs = [(g, t) for g, t in zip(got, truth, strict=True) if t is not None]
    return sum(g == t for g, t in pairs) / len(pairs)


RESULT_PROPS = (
    "model_key",
    "status",
    "model_labels",
    "model_method",
    "model_frames",
    "recognised_clip",
    "recognised_segments",
    "accuracy",
    "accuracy_frames",
)


def scene_state(bpy):
    """What a video operator could change: data-blocks, markers, the scene's frames and rate,
    the clips (and their placement), the section's clip list and results."""
    scene = bpy.context.scene
    s = scene.augmg_video
    return {
        "counts": {
            k: len(getattr(bpy.data, k))
            for k in ("objects", "movieclips", "images", "actions", "meshes", "scenes")
        },
        "markers": [(m.name, m.frame) for m in scene.timeline_markers],
        "scene": (
            scene.frame_start,
            scene.frame_end,
            scene.frame_current,
            scene.render.fps,
            scene.render.fps_base,
        ),
        "clips": [
            (c.name, c.filepath, c.frame_start, c.frame_offset, c.users)
            for c in bpy.data.movieclips
        ],
        "list": [(i.clip.name if i.clip else None, i.use_train) for i in s.clips],
        "settings": (s.clip_index, s.action, s.frame_mapping, s.model_path),
        "results": {k: getattr(s, k) for k in RESULT_PROPS},
    }


def add_other_data(bpy):
    """Things of the user's that no video operator may touch."""
    scene = bpy.context.scene
    mesh = bpy.data.meshes.new("user mesh")
    obj = bpy.data.objects.new("user object", mesh)
    scene.collection.objects.link(obj)
    bpy.data.images.new("user image", 4, 4)
    bpy.data.actions.new("user action")


def user_markers(scene):
    return [(m.name, m.frame) for m in scene.timeline_markers if not m.name.startswith(PREFIX)]


def unchanged(bpy, match, call):
    before = scene_state(bpy)
    with pytest.raises(RuntimeError, match=match):
        call()
    assert scene_state(bpy) == before


# --------------------------------------------------------------------------------------------
# UI: a recording layout (panels cannot draw without a window)


PANELS = {
    "VIEW_3D": (
        "AUGMG_PT_reference_video",
        "AUGMG_PT_reference_video_labels",
        "AUGMG_PT_reference_video_recogniser",
    ),
    "CLIP_EDITOR": (
        "AUGMG_PT_clip_reference_video",
        "AUGMG_PT_clip_reference_video_labels",
        "AUGMG_PT_clip_reference_video_recogniser",
    ),
}


# --------------------------------------------------------------------------------------------
# Tests


def test_registered_in_the_augmg_tab_of_both_editors(blank, addon):
    bpy = blank
    for space, names in PANELS.items():
        for name in names:
            panel = getattr(bpy.types, name)
            assert (panel.bl_space_type, panel.bl_region_type, panel.bl_category) == (
                space,
                "UI",
                "AugMG",
            )
        assert getattr(bpy.types, names[0]).bl_label == "Reference Video"
        for name in names[1:]:
            assert getattr(bpy.types, name).bl_parent_id == names[0]
    assert hasattr(bpy.types, "AUGMG_UL_video_clips")
    s = bpy.context.scene.augmg_video
    assert isinstance(s, addon.video.props.AUGMG_PG_video_settings)
    assert s.frame_mapping == "TIME" and s.accuracy == -1.0
    for cls in addon.video.ops.classes:
        want = {"REGISTER"} if cls.bl_idname == "augmg.video_cancel" else {"REGISTER", "UNDO"}
        assert cls.bl_options == want, cls.bl_idname
    assert addon.common.store.on_load_pre in bpy.app.handlers.load_pre
    # Nothing to recognise with, remove, cancel, save or clear yet; training may be tried.
    assert bpy.ops.augmg.video_train.poll()
    for name in (
        "video_recognise",
        "video_clip_remove",
        "video_cancel",
        "video_model_save",
        "video_clear_recognised",
        "video_match_scene",
    ):
        assert not getattr(bpy.ops.augmg, name).poll(), name


def test_panels_draw_in_both_editors(blank, addon, reference):
    bpy = blank
    ctx = bpy.context
    scene = ctx.scene
    s = scene.augmg_video
    for space, (main, _labels, recogniser) in PANELS.items():
        log = draw(bpy, getattr(bpy.types, main), ctx)
        assert ("list", "AUGMG_UL_video_clips", "clips") in log, space
        assert operators_in(log) == [
            "augmg.video_clip_load",
            "augmg.video_clip_add",
            "augmg.video_clip_remove",
        ]
        log = draw(bpy, getattr(bpy.types, recogniser), ctx)
        assert operators_in(log) == [
            "augmg.video_train",
            "augmg.video_recognise",
            "augmg.video_model_save",
            "augmg.video_model_load",
            "augmg.video_clear_recognised",
        ]
        assert "No action recogniser yet" in labels_in(log)

    clip = load_clip(bpy, reference.path)
    n = len(reference.labels)
    log = draw(bpy, bpy.types.AUGMG_PT_reference_video, ctx)
    shown = {e[1] for e in log if e[0] == "prop"}
    assert shown == {"clip", "use_train", "frame_mapping"}
    last = math.floor(1 + (n - 1) * 24 / 20 + 1e-6)
    assert f"20 fps, {n} frames: scene frames 1-{last}" in labels_in(log)
    assert "Scene 24 fps, clip 20 fps" in labels_in(log)  # and how to make them agree
    assert "augmg.video_match_scene" in operators_in(log)
    row_log = []
    for layout_type in ("DEFAULT", "GRID"):
        bpy.types.AUGMG_UL_video_clips.draw_item(
            SimpleNamespace(layout_type=layout_type), ctx, Recorder(icons(bpy), row_log), s,
            s.clips[0], 0, s, "clip_index", 0,
        )  # fmt: skip
    assert ("label", clip.name) in row_log and ("prop", "use_train") in row_log

    # The labels panel hands the typed action to Mark Action, and '-' to Mark End.
    s.action = "wave"
    log = draw(bpy, bpy.types.AUGMG_PT_clip_reference_video_labels, ctx)
    ops = [e for e in log if e[0] == "operator"]
    assert [(e[1], vars(e[2])) for e in ops] == [
        ("augmg.video_mark_action", {"action": "wave"}),
        ("augmg.video_mark_action", {"action": "-"}),
    ]
    assert "No action markers over this clip yet" in labels_in(log)
    mark_segments(bpy, clip, reference.info["segments"][:2])
    log = draw(bpy, bpy.types.AUGMG_PT_reference_video_labels, ctx)
    assert any(t.startswith("Marked frames: ") for t in labels_in(log))

    # While a job runs the panel shows its progress and Cancel instead of Train / Recognise.
    job = addon.video.jobs.prepare_train(scene)
    addon.common.jobs.add(scene, job)
    try:
        log = draw(bpy, bpy.types.AUGMG_PT_reference_video_recogniser, ctx)
        assert [e[2] for e in log if e[0] == "progress"] == ["Training 0%"]
        assert "augmg.video_cancel" in operators_in(log)
        assert "augmg.video_train" not in operators_in(log)
        assert not bpy.ops.augmg.video_train.poll()  # one job per scene at a time
        assert bpy.ops.augmg.video_cancel.poll()
    finally:
        addon.common.jobs.remove(job)


def test_frame_mapping_and_labels_from_markers(addon):
    clips, markers, jobs = addon.common.clips, addon.common.markers, addon.video.jobs
    time_map = clips.ClipTiming(
        start=1, offset=0, clip_fps=20.0, scene_fps=24.0, mapping="TIME", duration=100
    )
    assert time_map.scene_frame(0) == 1 and time_map.scene_frame(10) == pytest.approx(13.0)
    assert time_map.scene_frame_int(3) == 4  # 4.6 -> the scene frame showing it
    assert (time_map.first, time_map.last) == (1, 119)
    clip_map = clips.ClipTiming(
        start=101, offset=5, clip_fps=20.0, scene_fps=24.0, mapping="CLIP", duration=50
    )
    assert clip_map.scene_frame(5) == 101 and (clip_map.first, clip_map.last) == (96, 145)

    marks = [(10, "walk"), (30, "-"), (40, "run")]
    assert [markers.label_at(marks, f) for f in (9, 10, 29.5, 30, 39, 40, 1000)] == [
        None,
        "walk",
        "walk",
        None,
        None,
        "run",
        "run",
    ]
    assert markers.marked_frames(marks, time_map) == {"walk": 20, "run": 80}
    labels = markers.frame_labels(marks, time_map, range(0, 100, 10))
    assert labels == [None, "walk", "walk", None] + ["run"] * 6  # scene frames 1, 13, 25, 37...
    segments = [
        {"start": 0, "end": 7, "label": "walk"},
        {"start": 7, "end": 8, "label": "run"},
        {"start": 8, "end": 20, "label": "jump"},
    ]
    # Footage frames 7 and 8 fall on scene frames 9.4 and 10.6: one marker each.
    assert markers.segment_markers(segments, time_map, range(20)) == [
        ("augmg:walk", 1),
        ("augmg:run", 9),
        ("augmg:jump", 10),
    ]
    # Markers made from recognised segments give the segments back, frame for frame.
    named = markers.segment_markers(segments, time_map, range(20))
    back = [(f, n[len(PREFIX) :]) for n, f in named]
    got = markers.frame_labels(back, time_map, range(20))
    assert got == ["walk"] * 7 + ["run"] + ["jump"] * 12
    assert jobs.agreement(["a", "b", "c"], ["a", None, "x"]) == (0.5, 2)
    assert jobs.agreement(["a"], [None]) == (-1.0, 0)


def test_mark_action_adds_renames_and_ends(blank, addon):
    bpy = blank
    scene = bpy.context.scene
    scene.timeline_markers.new("recognised before", frame=3).name = "augmg:walk"
    scene.frame_current = 5
    assert bpy.ops.augmg.video_mark_action(action=" walk ") == {"FINISHED"}
    scene.frame_current = 3  # the augmg: marker here is not a label: a new one is added
    assert bpy.ops.augmg.video_mark_action(action="kick") == {"FINISHED"}
    scene.frame_current = 5  # a label marker here is renamed, not doubled
    assert bpy.ops.augmg.video_mark_action(action="run") == {"FINISHED"}
    scene.frame_current = 9
    assert bpy.ops.augmg.video_mark_action(action="-") == {"FINISHED"}
    assert sorted((m.name, m.frame) for m in scene.timeline_markers) == [
        ("-", 9),
        ("augmg:walk", 3),
        ("kick", 3),
        ("run", 5),
    ]
    assert addon.common.markers.label_markers(scene) == [(3, "kick"), (5, "run"), (9, "-")]
    unchanged(bpy, "type the name", lambda: bpy.ops.augmg.video_mark_action(action="  "))
    unchanged(bpy, "must not start", lambda: bpy.ops.augmg.video_mark_action(action="augmg:x"))

    # Clear removes Recognise's markers, no other.
    assert bpy.ops.augmg.video_clear_recognised() == {"FINISHED"}
    assert sorted(m.name for m in scene.timeline_markers) == ["-", "kick", "run"]
    assert not bpy.ops.augmg.video_clear_recognised.poll()


def test_train_and_recognise_the_reference_video(blank, addon, reference, tmp_path):
    bpy = blank
    scene = bpy.context.scene
    s = scene.augmg_video
    add_other_data(bpy)
    scene.timeline_markers.new("note", frame=5000)  # the user's, far after the clip
    clip = load_clip(bpy, reference.path)
    assert (clip.fps, clip.frame_duration, clip.frame_start) == (20.0, len(reference.labels), 1)
    assert scene.render.fps == 24  # so scene frames are not video frames
    segments = reference.info["segments"]
    mark_segments(bpy, clip, segments)
    # The markers give back the true labels of every frame.
    n = len(reference.labels)
    assert labels_from_markers(scene, clip, "TIME", n, False) == reference.labels
    s.model_path = str(tmp_path / "trained.augmgrec")
    before = scene_state(bpy)

    assert bpy.ops.augmg.video_train() == {"FINISHED"}
    model = addon.common.store.recognisers.in_memory(scene)
    actions = sorted({seg["label"] for seg in segments})
    assert model is not None and model.labels == actions
    assert s.model_labels == ", ".join(actions) and s.model_frames == n
    assert "saved to" in s.status and (tmp_path / "trained.augmgrec").is_file()
    after = scene_state(bpy)
    assert {k: v for k, v in after.items() if k != "results"} == {
        k: v for k, v in before.items() if k != "results"
    }  # training changes the section's results only

    assert bpy.ops.augmg.video_recognise.poll()
    assert bpy.ops.augmg.video_recognise() == {"FINISHED"}
    ours = [(m.name, m.frame) for m in scene.timeline_markers if m.name.startswith(PREFIX)]
    assert ours and all(name[len(PREFIX) :] in actions for name, _ in ours)
    assert min(f for _, f in ours) == 1 and max(f for _, f in ours) <= 1 + n * 24 / 20
    got = labels_from_markers(scene, clip, "TIME", n, True)
    acc = agreement(got, reference.labels)
    print(f"\nagreement of the recognised markers with the truth: {100 * acc:.1f}%")
    assert acc > 0.6
    assert s.accuracy == pytest.approx(acc, abs=0.01) and s.accuracy_frames == n
    assert s.recognised_clip == clip.name and s.recognised_segments == len(ours)
    # The user's markers and everything else are as before.
    assert user_markers(scene) == before["markers"]
    state = scene_state(bpy)
    for key in ("counts", "scene", "clips", "list", "settings"):
        assert state[key] == before[key], key

    # Recognising again replaces the section's markers instead of adding more.
    assert bpy.ops.augmg.video_recognise() == {"FINISHED"}
    assert [(m.name, m.frame) for m in scene.timeline_markers if m.name.startswith(PREFIX)] == ours
    assert user_markers(scene) == before["markers"]

    # The panel shows the result.
    log = draw(bpy, bpy.types.AUGMG_PT_reference_video_recogniser, bpy.context)
    assert f"Actions: {s.model_labels}" in labels_in(log)
    assert f"Agreement with the markers: {100 * s.accuracy:.1f}% of {n} frames" in labels_in(log)


def test_the_pose_method_trains_and_recognises(blank, addon, reference, tmp_path):
    """Method Body Pose: BlazePose joints of the followed performer; the model file it saves
    loads as a pose recogniser, and Recognise reads the clip through it."""
    import augmg

    bpy = blank
    scene = bpy.context.scene
    s = scene.augmg_video
    clip = load_clip(bpy, reference.path)
    mark_segments(bpy, clip, reference.info["segments"])
    s.method = "POSE"
    s.model_path = str(tmp_path / "pose.augmgrec")
    assert bpy.ops.augmg.video_train() == {"FINISHED"}
    model = addon.common.store.recognisers.in_memory(scene)
    assert model.method == "pose" and s.model_method == "pose"
    assert augmg.ActionRecognizer.load(s.model_path) == model
    log = draw(bpy, bpy.types.AUGMG_PT_reference_video_recogniser, bpy.context)
    assert "Method: pose" in labels_in(log)
    assert bpy.ops.augmg.video_recognise() == {"FINISHED"}
    got = labels_from_markers(scene, clip, "TIME", len(reference.labels), True)
    acc = agreement(got, reference.labels)
    print(f"\npose method, trained and read on the same clip: {100 * acc:.1f}%")
    assert acc > 0.6 and s.accuracy == pytest.approx(acc, abs=0.01)


def test_clip_frames_mapping_on_a_moved_clip(blank, addon, reference, model_path):
    """One scene frame per clip frame, the clip starting at scene frame 101, with the model
    loaded from a file; recognition replaces only the augmg: markers over this clip."""
    bpy = blank
    scene = bpy.context.scene
    s = scene.augmg_video
    s.frame_mapping = "CLIP"
    clip = load_clip(bpy, reference.path)
    clip.frame_start = 101
    n = len(reference.labels)
    made = mark_segments(bpy, clip, reference.info["segments"], "CLIP")
    assert made[0][1] == 101 and [f - 101 for _, f in made] == [
        seg["start"] for seg in reference.info["segments"]
    ]
    scene.timeline_markers.new("augmg:walk", frame=20)  # an earlier result, not over this clip
    scene.timeline_markers.new("augmg:run", frame=150)  # one over it: replaced
    assert bpy.ops.augmg.video_model_load(filepath=str(model_path)) == {"FINISHED"}
    before = user_markers(scene)

    assert bpy.ops.augmg.video_recognise() == {"FINISHED"}
    ours = sorted((m.frame, m.name) for m in scene.timeline_markers if m.name.startswith(PREFIX))
    assert (20, "augmg:walk") in ours and (150, "augmg:run") not in ours
    over = [f for f, _ in ours if f != 20]
    assert min(over) == 101 and max(over) <= 100 + n
    scene.timeline_markers.remove([m for m in scene.timeline_markers if m.frame == 20][0])
    got = labels_from_markers(scene, clip, "CLIP", n, True)
    assert agreement(got, reference.labels) > 0.6 and s.accuracy > 0.6
    assert user_markers(scene) == before

    # Match Scene to Clip: the scene takes the clip's rate and frames.
    assert bpy.ops.augmg.video_match_scene() == {"FINISHED"}
    assert (scene.render.fps, scene.render.fps_base) == (20, 1.0)
    assert (scene.frame_start, scene.frame_end) == (101, 100 + n)


def test_cancel_leaves_the_scene_unchanged(blank, addon, reference, model_path):
    bpy = blank
    scene = bpy.context.scene
    clip = load_clip(bpy, reference.path)
    mark_segments(bpy, clip, reference.info["segments"])
    assert bpy.ops.augmg.video_model_load(filepath=str(model_path)) == {"FINISHED"}
    model = addon.common.store.recognisers.in_memory(scene)
    before = scene_state(bpy)
    reports = []
    op = SimpleNamespace(report=lambda kind, msg: reports.append((kind, msg)))

    # The panel's Cancel button stops the job running for the scene...
    for prepare in (addon.video.jobs.prepare_train, addon.video.jobs.prepare_recognise):
        job = prepare(scene)
        addon.common.jobs.add(scene, job)
        try:
            assert bpy.ops.augmg.video_cancel() == {"FINISHED"}
            assert job.progress.cancelled
            job.start()  # ...in the background thread, as the modal operator runs it
            job.join(60)
            assert job.done and job.cancelled and job.error is None
        finally:
            addon.common.jobs.remove(job)
        reports.clear()
        assert addon.common.jobs.apply(op, scene, job) == {"CANCELLED"}
        assert reports and "cancelled" in reports[0][1]
        assert scene_state(bpy) == before

    # Cancelled while it trains (the native training checks its Progress as it goes).
    job = addon.video.jobs.prepare_train(scene)
    job.start()
    deadline = time.monotonic() + 120
    while job.progress.fraction == 0.0 and not job.done and time.monotonic() < deadline:
        time.sleep(0.005)
    assert 0.0 < job.fraction < 1.0, "training reports progress while it runs"
    job.cancel()
    job.join(60)
    assert job.done and job.cancelled and job.model is None
    assert addon.common.jobs.apply(op, scene, job) == {"CANCELLED"}
    assert scene_state(bpy) == before
    assert addon.common.store.recognisers.in_memory(scene) is model


def test_modal_jobs_poll_progress_and_esc_cancels(blank, addon, reference, model_path):
    """The modal operators' loop, driven by hand (modal timers never fire without a window)."""
    bpy = blank
    scene = bpy.context.scene
    clip = load_clip(bpy, reference.path)
    mark_segments(bpy, clip, reference.info["segments"])
    assert bpy.ops.augmg.video_model_load(filepath=str(model_path)) == {"FINISHED"}
    before = scene_state(bpy)
    esc = SimpleNamespace(type="ESC", value="PRESS")
    timer = SimpleNamespace(type="TIMER", value="NOTHING")

    def modal_run(cls, job, events):
        reports = []
        op = SimpleNamespace(
            _job=job, _timer=None, _scene_uid=scene.session_uid, report=lambda *a: reports.append(a)
        )
        op._end = lambda context: cls._end(op, context)
        addon.common.jobs.add(scene, job)
        job.start()
        results = []
        for event in events:
            results.append(cls.modal(op, bpy.context, event))
            if results[-1] != {"PASS_THROUGH"}:
                break
        else:
            job.join(120)
            results.append(cls.modal(op, bpy.context, timer))
        assert addon.video.jobs.job_for(scene) is None  # the panel's progress goes away
        return results, reports

    # Esc gives the scene back at once, while the thread is still working.
    train = bpy.types.AUGMG_OT_video_train
    job = addon.video.jobs.prepare_train(scene)
    results, reports = modal_run(train, job, [timer, esc])
    assert results == [{"PASS_THROUGH"}, {"CANCELLED"}]
    assert "cancelled" in reports[-1][1]
    job.join(120)
    assert job.cancelled and job.model is None
    assert scene_state(bpy) == before

    recognise = bpy.types.AUGMG_OT_video_recognise
    job = addon.video.jobs.prepare_recognise(scene)
    results, reports = modal_run(recognise, job, [timer, esc])
    assert results[-1] == {"CANCELLED"}
    job.join(120)
    assert scene_state(bpy) == before

    # Run to the end: the markers arrive.
    job = addon.video.jobs.prepare_recognise(scene)
    results, reports = modal_run(recognise, job, [timer])
    assert results[-1] == {"FINISHED"} and job.recognition is not None
    assert any(m.name.startswith(PREFIX) for m in scene.timeline_markers)
    assert scene.augmg_video.accuracy > 0.6


def test_bad_input_reports_an_error_and_changes_nothing(blank, addon, reference, tmp_path):
    bpy = blank
    scene = bpy.context.scene
    s = scene.augmg_video
    add_other_data(bpy)

    def same(match, call):
        unchanged(bpy, match, call)

    same("clip list is empty", bpy.ops.augmg.video_train)
    # Files that are not videos: no movie clip is left behind.
    garbage = tmp_path / "garbage.mp4"
    garbage.write_bytes(b"not a movie" * 100)
    same("cannot read", lambda: bpy.ops.augmg.video_clip_load(filepath=str(garbage)))
    missing = str(tmp_path / "missing.mp4")
    same("no file", lambda: bpy.ops.augmg.video_clip_load(filepath=missing))
    same("no movie clip named", lambda: bpy.ops.augmg.video_clip_add(clip="nope"))
    assert len(bpy.data.movieclips) == 0

    assert bpy.ops.augmg.video_clip_add() == {"FINISHED"}  # an empty entry
    same("choose a movie clip", bpy.ops.augmg.video_train)
    assert bpy.ops.augmg.video_clip_remove() == {"FINISHED"}
    clip = load_clip(bpy, reference.path)
    same("no action markers", bpy.ops.augmg.video_train)
    scene.timeline_markers.new("augmg:walk", frame=1)  # Recognise's markers are not labels
    same("no action markers", bpy.ops.augmg.video_train)
    scene.timeline_markers.new("walk", frame=1000)  # after the clip's frames
    same("no marked frames", bpy.ops.augmg.video_train)
    scene.timeline_markers.new("walk", frame=10)
    same("only one action", bpy.ops.augmg.video_train)
    scene.timeline_markers.new("-", frame=100)
    scene.timeline_markers.new("walk", frame=200)
    same("only one action", bpy.ops.augmg.video_train)
    s.clips[0].use_train = False
    same("no clip is ticked", bpy.ops.augmg.video_train)
    s.clips[0].use_train = True
    scene.timeline_markers.new("run", frame=300)
    s.model_path = str(tmp_path / "no such folder" / "m.augmgrec")
    same("folder does not exist", bpy.ops.augmg.video_train)
    s.model_path = ""

    # A clip whose file went away.
    gone = tmp_path / "gone.mp4"
    gone.write_bytes(reference.path.read_bytes())
    other = load_clip(bpy, gone)
    gone.unlink()
    same("no file", bpy.ops.augmg.video_train)
    s.clips[-1].use_train = False

    # Recognising without a model, and models that cannot be read.
    assert not bpy.ops.augmg.video_recognise.poll()
    same("(?i)train or load", bpy.ops.augmg.video_recognise)
    (tmp_path / "bad.augmgrec").write_bytes(b"not a model")
    bad = str(tmp_path / "bad.augmgrec")
    same("bad.augmgrec", lambda: bpy.ops.augmg.video_model_load(filepath=bad))
    none = str(tmp_path / "none.augmgrec")
    same("no file", lambda: bpy.ops.augmg.video_model_load(filepath=none))
    s.model_path = bad  # a broken model file set on the scene
    s.clip_index = 0
    assert bpy.ops.augmg.video_recognise.poll()
    same("model file .*bad.augmgrec: .*not an AugMG model", bpy.ops.augmg.video_recognise)
    s.model_path = ""
    assert not bpy.ops.augmg.video_model_save.poll()
    assert other.name != clip.name


def test_save_and_load_model_round_trip(blank, addon, reference, model_path, tmp_path):
    import augmg

    bpy = blank
    scene = bpy.context.scene
    s = scene.augmg_video
    assert bpy.ops.augmg.video_model_load(filepath=str(model_path)) == {"FINISHED"}
    assert s.model_path == str(model_path) and s.model_labels
    labels = s.model_labels
    assert bpy.ops.augmg.video_model_save.poll()
    out = tmp_path / "copy.augmgrec"
    assert bpy.ops.augmg.video_model_save(filepath=str(out)) == {"FINISHED"}
    assert out.is_file() and s.model_path == str(out)
    nowhere = str(tmp_path / "no such folder" / "m.augmgrec")
    unchanged(bpy, "No such file", lambda: bpy.ops.augmg.video_model_save(filepath=nowhere))
    assert augmg.ActionRecognizer.load(out) == augmg.ActionRecognizer.load(model_path)

    # The model file comes back with the .blend (a new session's memory is empty).
    clip = load_clip(bpy, reference.path)
    mark_segments(bpy, clip, reference.info["segments"])
    blend = tmp_path / "scene.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    bpy.ops.wm.open_mainfile(filepath=str(blend))
    scene = bpy.context.scene
    s = scene.augmg_video
    assert addon.common.store.recognisers.in_memory(scene) is None
    assert addon.common.store.recognisers.available(scene) and s.model_labels == labels
    log = draw(bpy, bpy.types.AUGMG_PT_reference_video_recogniser, bpy.context)
    assert "Not in memory: loaded from the model file when needed" in labels_in(log)
    assert bpy.ops.augmg.video_recognise() == {"FINISHED"}
    assert s.accuracy > 0.6

    # A fresh file: loading the model is all it takes to recognise.
    bpy.ops.wm.read_factory_settings(use_empty=True)
    s = bpy.context.scene.augmg_video
    assert bpy.ops.augmg.video_model_load(filepath=str(out)) == {"FINISHED"}
    assert s.model_labels == labels
    assert addon.common.store.recognisers.in_memory(bpy.context.scene) is not None


def test_two_clips_at_their_own_frames_train_together(blank, addon, reference, tmp_path):
    """A 30 fps copy of the video placed at scene frame 1001 with its own markers: both clips
    train one model (each labelled by the markers over its frames), and recognising the copy
    puts markers over its frames only."""
    import subprocess

    bpy = blank
    scene = bpy.context.scene
    s = scene.augmg_video
    copy = tmp_path / "front30.mp4"
    subprocess.run(
        ["ffmpeg", "-v", "error", "-nostdin", "-y", "-i", str(reference.path), "-r", "30",
         "-c:v", "libx264", "-pix_fmt", "yuv420p", str(copy)],
        check=True,
    )  # fmt: skip
    first = load_clip(bpy, reference.path)
    mark_segments(bpy, first, reference.info["segments"])
    second = load_clip(bpy, copy)
    second.frame_start = 1001
    assert second.fps == 30.0
    # The copy's segments start at the same moments: frame f at 20 fps is 1.5 f at 30 fps.
    segments = [
        dict(seg, start=math.ceil(seg["start"] * 1.5)) for seg in reference.info["segments"]
    ]
    mark_segments(bpy, second, segments)
    user = user_markers(scene)
    assert len(user) == 2 * len(segments)

    assert bpy.ops.augmg.video_train("INVOKE_DEFAULT") == {"FINISHED"}  # synchronous here
    n = len(reference.labels)
    assert abs(s.model_frames - 2 * n) <= 2  # both clips, decoded at 20 fps
    assert s.clip_index == 1
    assert bpy.ops.augmg.video_recognise("INVOKE_DEFAULT") == {"FINISHED"}
    ours = [m.frame for m in scene.timeline_markers if m.name.startswith(PREFIX)]
    last = math.floor(1001 + (second.frame_duration - 1) * 24 / 30 + 1e-6)
    assert ours and min(ours) == 1001 and max(ours) <= last
    got = labels_from_markers(scene, second, "TIME", second.frame_duration, True)
    truth = [reference.labels[min(round(j / 1.5), n - 1)] for j in range(second.frame_duration)]
    assert agreement(got, truth) > 0.6 and s.accuracy > 0.6
    assert user_markers(scene) == user


def test_undo_and_redo_of_recognise(blank, addon, reference, model_path):
    """Markers and results are memfile-undoable (steps pushed by hand, as in
    test_addon_safety: background bpy.ops calls push none)."""
    bpy = blank
    clip = load_clip(bpy, reference.path)
    mark_segments(bpy, clip, reference.info["segments"][:3])
    assert bpy.ops.augmg.video_model_load(filepath=str(model_path)) == {"FINISHED"}
    screen = {"screen": bpy.data.screens[0], "active_object": None}
    bpy.ops.ed.undo_push(message="labelled")
    before = scene_state(bpy)
    assert bpy.ops.augmg.video_recognise() == {"FINISHED"}
    bpy.ops.ed.undo_push(message="recognised")
    after = scene_state(bpy)
    assert after != before
    with bpy.context.temp_override(**screen):
        assert bpy.ops.ed.undo() == {"FINISHED"}
    assert scene_state(bpy) == before
    with bpy.context.temp_override(**screen):
        assert bpy.ops.ed.redo() == {"FINISHED"}
    assert scene_state(bpy) == after
    assert addon.common.store.recognisers.in_memory(bpy.context.scene) is not None


def test_add_the_clip_editors_clip_or_a_named_one(blank, addon, reference):
    bpy = blank
    s = bpy.context.scene.augmg_video
    clip = bpy.data.movieclips.load(str(reference.path))
    with bpy.context.temp_override(edit_movieclip=clip):
        assert bpy.ops.augmg.video_clip_add() == {"FINISHED"}
    assert bpy.ops.augmg.video_clip_add(clip=clip.name) == {"FINISHED"}
    assert bpy.ops.augmg.video_clip_add() == {"FINISHED"}  # no clip editor: an empty entry
    assert [i.clip for i in s.clips] == [clip, clip, None] and s.clip_index == 2
    # Loading a file already loaded reuses its clip.
    assert bpy.ops.augmg.video_clip_load(filepath=str(reference.path)) == {"FINISHED"}
    assert s.clips[-1].clip == clip and len(bpy.data.movieclips) == 1
    s.clip_index = 0
    assert bpy.ops.augmg.video_clip_remove() == {"FINISHED"}
    assert len(s.clips) == 3 and s.clip_index == 0
    assert len(bpy.data.movieclips) == 1  # the movie clip stays in the file


def test_annotation_markers_are_neither_recognised_nor_labels(blank, addon):
    scene = blank.context.scene
    for name, frame in (("walk", 1), ("augmg:transition", 5), ("augmg:run", 9), ("jump", 12)):
        scene.timeline_markers.new(name, frame=frame)
    markers = addon.common.markers
    assert markers.is_recognised("augmg:run") and not markers.is_recognised("augmg:transition")
    assert addon.common.markers.is_annotation("augmg:plain blend")
    assert markers.label_markers(scene) == [(1, "walk"), (12, "jump")]
    assert [a for a, _ in addon.common.markers.action_markers(scene, "AUGMG")] == ["run"]


def test_every_shared_video_without_the_ffmpeg_program(
    blank, addon, reference, model_path, tmp_path, monkeypatch
):
    """With no ffmpeg or ffprobe on PATH (an artist's Windows or macOS machine), the section
    decodes through PyAV (bundled with the extension): every shared clip loads, the five train
    one model from their markers and each is recognised; the reference clip is still read
    right by a model trained on it."""
    import augmg

    empty = tmp_path / "no-programs"
    empty.mkdir()
    monkeypatch.setenv("PATH", str(empty))
    for name in ("AUGMG_FFMPEG", "AUGMG_FFPROBE"):
        monkeypatch.delenv(name, raising=False)
    info = augmg.video_backends()
    assert info["cli"] is False and info["default"] == "pyav", info

    bpy = blank
    scene = bpy.context.scene
    s = scene.augmg_video
    videos = sorted((DATA / "video").rglob("*.mp4"))
    assert len(videos) == 5
    clips = []
    for k, path in enumerate(videos):
        clip = load_clip(bpy, path)
        clip.frame_start = 1 + 1000 * k
        half = clip.frame_duration // 2
        halves = [{"label": "still", "start": 0}, {"label": "moving", "start": half}]
        mark_segments(bpy, clip, halves)
        clips.append(clip)
    s.model_path = str(tmp_path / "shared.augmgrec")
    assert bpy.ops.augmg.video_train() == {"FINISHED"}
    model = addon.common.store.recognisers.in_memory(scene)
    assert model.labels == ["moving", "still"]
    decoded = sum(augmg.load_video(p).frame_count for p in videos)
    assert abs(s.model_frames - decoded) <= len(videos)
    for k, clip in enumerate(clips):
        s.clip_index = k
        assert bpy.ops.augmg.video_recognise() == {"FINISHED"}
        ours = [m.frame for m in scene.timeline_markers if m.name.startswith(PREFIX)]
        over = [f for f in ours if clip.frame_start <= f < clip.frame_start + 1000]
        assert over and min(over) == clip.frame_start, (clip.name, ours)
        assert s.recognised_clip == clip.name

    blank_again = bpy.ops.wm.read_factory_settings(use_empty=True)
    assert blank_again == {"FINISHED"}
    scene = bpy.context.scene
    s = scene.augmg_video
    clip = load_clip(bpy, reference.path)
    mark_segments(bpy, clip, reference.info["segments"])
    assert bpy.ops.augmg.video_model_load(filepath=str(model_path)) == {"FINISHED"}
    assert bpy.ops.augmg.video_recognise() == {"FINISHED"}
    got = labels_from_markers(scene, clip, "TIME", len(reference.labels), True)
    assert agreement(got, reference.labels) > 0.6
