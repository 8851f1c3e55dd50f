"""The import operator never touches what is already there, undoes, and fails cleanly."""

from __future__ import annotations

import os
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from blend_state import action_keys

REPO = Path(__file__).resolve().parents[1]
DATA = Path(os.environ.get("AUGMG_DATA", REPO / ".." / "shared" / "data"))
MOCAP = DATA / "mocap"
WALK = MOCAP / "deepmimic/bvh/humanoid3d_walk.bvh"
CMU = MOCAP / "cmu_cgspeed/01_01.bvh"

pytestmark = [pytest.mark.blender]


def action_snapshot(action):
    """Everything an Action holds that an importer could change: slots, curves, keys."""
    curves = action_keys(action)
    return {
        "name": action.name,
        "slots": [s.identifier for s in action.slots],
        "curves": curves,
        "props": {k: action[k] for k in action.keys()},
    }


def object_snapshot(obj):
    snap = {
        "name": obj.name,
        "data": obj.data.name if obj.data else None,
        "matrix": [tuple(r) for r in obj.matrix_world],
        "parent": obj.parent.name if obj.parent else None,
        "collections": sorted(c.name for c in obj.users_collection),
    }
    if obj.type == "ARMATURE":
        snap["bones"] = [
            (b.name, tuple(b.head_local), tuple(b.tail_local), b.parent.name if b.parent else None)
            for b in obj.data.bones
        ]
        snap["modes"] = [pb.rotation_mode for pb in obj.pose.bones]
    if obj.type == "MESH":
        snap["verts"] = [tuple(v.co) for v in obj.data.vertices]
    adt = obj.animation_data
    if adt is not None:
        snap["action"] = adt.action.name if adt.action else None
        snap["slot"] = adt.action_slot.identifier if adt.action_slot else None
    return snap


def scene_snapshot(bpy):
    return {
        "objects": {o.name: object_snapshot(o) for o in bpy.data.objects},
        "actions": {a.name: action_snapshot(a) for a in bpy.data.actions},
    }


def id_counts(bpy):
    return {
        "objects": len(bpy.data.objects),
        "armatures": len(bpy.data.armatures),
        "actions": len(bpy.data.actions),
        "meshes": len(bpy.data.meshes),
    }


def add_cube(bpy):
    mesh = bpy.data.meshes.new("Cube")
    mesh.from_pydata([(0, 0, 0), (1, 0, 0), (0, 1, 0)], [], [(0, 1, 2)])
    obj = bpy.data.objects.new("Cube", mesh)
    bpy.context.collection.objects.link(obj)
    return obj


def test_importing_twice_makes_new_things_and_changes_nothing_else(blank):
    bpy = blank
    add_cube(bpy)
    assert bpy.ops.import_anim.bvh(filepath=str(WALK)) == {"FINISHED"}  # someone else's rig
    assert bpy.ops.augmg.import_mocap(filepath=str(WALK)) == {"FINISHED"}
    first = bpy.context.object
    before = scene_snapshot(bpy)
    counts = id_counts(bpy)

    assert bpy.ops.augmg.import_mocap(filepath=str(WALK)) == {"FINISHED"}
    second = bpy.context.object
    assert second.name not in before["objects"]
    assert second.animation_data.action.name not in before["actions"]
    assert second.data is not first.data
    assert second.animation_data.action is not first.animation_data.action

    after = scene_snapshot(bpy)
    for name, snap in before["objects"].items():
        assert after["objects"][name] == snap, name
    for name, snap in before["actions"].items():
        assert after["actions"][name] == snap, name
    new = id_counts(bpy)
    assert new == {
        **counts,
        "objects": counts["objects"] + 1,
        "armatures": counts["armatures"] + 1,
        "actions": counts["actions"] + 1,
    }
    assert bpy.context.view_layer.objects.active == second
    assert [o.name for o in bpy.context.selected_objects] == [second.name]


def test_undo_and_redo_of_imports(blank):
    """bpy.ops operators called from Python in background mode do not push undo steps (the
    window manager only does that for interactive calls), and ``ed.undo`` polls for a screen.
    So: push steps by hand with ``ed.undo_push`` (as the UI does after an UNDO operator) and
    run undo/redo with a screen in the context. Measured quirk of the bpy module (4.5 and 5.0):
    with an armature as the context's active object ``ed.undo`` returns FINISHED but restores
    nothing, so the override also clears the active object. That checks the import is
    memfile-undoable and that undoing a second import leaves the first exactly as it was."""
    bpy = blank
    screen = {"screen": bpy.data.screens[0], "active_object": None}
    bpy.ops.ed.undo_push(message="empty")
    assert bpy.ops.augmg.import_mocap(filepath=str(WALK)) == {"FINISHED"}
    bpy.ops.ed.undo_push(message="import 1")
    first = scene_snapshot(bpy)
    assert bpy.ops.augmg.import_mocap(filepath=str(CMU)) == {"FINISHED"}
    bpy.ops.ed.undo_push(message="import 2")
    assert id_counts(bpy)["armatures"] == 2

    with bpy.context.temp_override(**screen):
        assert bpy.ops.ed.undo() == {"FINISHED"}
    # (ID references from before an undo are invalid: look everything up again.)
    assert scene_snapshot(bpy) == first
    assert id_counts(bpy) == {"objects": 1, "armatures": 1, "actions": 1, "meshes": 0}

    with bpy.context.temp_override(**screen):
        assert bpy.ops.ed.undo() == {"FINISHED"}
    assert id_counts(bpy) == {"objects": 0, "armatures": 0, "actions": 0, "meshes": 0}

    with bpy.context.temp_override(**screen):
        assert bpy.ops.ed.redo() == {"FINISHED"}
    assert scene_snapshot(bpy) == first
    obj = bpy.data.objects["humanoid3d_walk"]
    bpy.context.scene.frame_set(12)  # the restored armature still plays its action
    assert obj.animation_data.action_slot is not None
    assert np.linalg.norm(np.array(obj.pose.bones["root"].head)) > 0.1


def _bad_files(tmp_path):
    text = CMU.read_text()
    rows = text.index("MOTION")
    files = {
        "garbage.bvh": os.urandom(4096),
        "empty.bvh": b"",
        "truncated_header.bvh": text[: rows // 2].encode(),
        "truncated_motion.bvh": text[: rows + 20000].encode(),
        "not_bvh.bvh": b"ply\nformat ascii 1.0\nend_header\n",
        "nan.bvh": text[:rows].encode() + b"MOTION\nFrames: 1\nFrame Time: 0.01\n" + b"x " * 96,
    }
    for name, data in files.items():
        (tmp_path / name).write_bytes(data)
    return [tmp_path / n for n in files] + [tmp_path / "missing.bvh", tmp_path]


def test_bad_input_is_an_error_report_and_leaves_nothing(blank, addon, tmp_path):
    bpy = blank
    add_cube(bpy)
    counts = id_counts(bpy)
    before = scene_snapshot(bpy)
    for path in _bad_files(tmp_path):
        with pytest.raises(RuntimeError) as err:  # bpy.ops turns an ERROR report into this
            bpy.ops.augmg.import_mocap(filepath=str(path))
        assert str(err.value).startswith("Error: "), path
        assert id_counts(bpy) == counts, path
    assert scene_snapshot(bpy) == before
    # Blender is still fine.
    assert bpy.ops.augmg.import_mocap(filepath=str(WALK)) == {"FINISHED"}


def run_execute(addon, bpy, **props):
    """Call the operator's execute directly with a stand-in ``self``: shows the return value
    and the reports that ``bpy.ops`` turns into an exception."""
    reports = []
    defaults = dict(
        filepath="",
        global_scale=1.0,
        frame_start=1,
        use_fps_scale=False,
        update_scene_fps=False,
        update_scene_duration=False,
        axis_forward="-Z",
        axis_up="Y",
        rotation_mode="QUATERNION",
    )
    op = SimpleNamespace(
        **{**defaults, **props}, report=lambda kind, msg: reports.append((kind, msg))
    )
    result = addon.mocap.ops.AUGMG_OT_import_mocap.execute(op, bpy.context)
    return result, reports


def test_execute_returns_cancelled_with_an_error_report(blank, addon, tmp_path):
    bpy = blank
    counts = id_counts(bpy)
    for path in _bad_files(tmp_path):
        result, reports = run_execute(addon, bpy, filepath=str(path))
        assert result == {"CANCELLED"}, path
        assert [kind for kind, _ in reports] == [{"ERROR"}], reports
        assert id_counts(bpy) == counts
    result, reports = run_execute(addon, bpy, filepath=str(tmp_path / "truncated_motion.bvh"))
    assert "truncated_motion.bvh" in reports[0][1] and "cut inside frame" in reports[0][1]
    result, reports = run_execute(addon, bpy, filepath=str(MOCAP / "assimp/Boxing_Toes.bvh"))
    assert result == {"FINISHED"}
    assert {"WARNING"} in [kind for kind, _ in reports]  # header frame count != rows


def test_failure_after_the_armature_exists_cleans_up(blank, addon, tmp_path, monkeypatch):
    bpy = blank
    counts = id_counts(bpy)

    def boom(*args, **kwargs):
        raise RuntimeError("simulated failure while writing keys")

    monkeypatch.setattr(addon.common.actions, "write_fcurves", boom)
    result, reports = run_execute(addon, bpy, filepath=str(WALK))
    assert result == {"CANCELLED"} and "simulated failure" in reports[0][1]
    assert id_counts(bpy) == counts

    def native_failure(path):
        raise SystemError("native module failure")  # not a BvhError: caught all the same

    monkeypatch.undo()
    monkeypatch.setattr(addon.mocap.importer, "load_motion", native_failure)
    result, reports = run_execute(addon, bpy, filepath=str(WALK))
    assert result == {"CANCELLED"} and reports == [({"ERROR"}, "native module failure")]
    assert id_counts(bpy) == counts


def test_an_offset_of_1e308_is_refused_with_its_file_and_line(blank, addon, tmp_path):
    """Issue 18: ``OFFSET 1e308`` gave "(34, 'Numerical result out of range')" (5.0) or
    "key "chest" not found" (4.5) without file or line."""
    bpy = blank
    lines = WALK.read_text().splitlines(keepends=True)
    at = next(i for i, line in enumerate(lines) if line.strip().startswith("OFFSET"))
    lines[at] = "OFFSET 1e308 0 0\n"
    path = tmp_path / "huge_offset.bvh"
    path.write_text("".join(lines))
    counts = id_counts(bpy)
    with pytest.raises(RuntimeError, match=f"huge_offset.bvh:{at + 1}: .*beyond"):
        bpy.ops.augmg.import_mocap(filepath=str(path))
    assert id_counts(bpy) == counts


def test_rates_and_frames_blender_cannot_hold_are_refused_first(blank, addon, tmp_path):
    """Issue 18: a frame time of 1e-10 s or 1e-5 s with Update Scene FPS, a start frame past
    Blender's last frame: an error naming the file, and nothing made or changed."""
    bpy = blank
    text = WALK.read_text()
    head, _, rest = text.partition("Frame Time:")
    counts = id_counts(bpy)
    fps_before = (bpy.context.scene.render.fps, bpy.context.scene.render.fps_base)
    for frame_time in ("1e-10", "0.00001"):
        path = tmp_path / f"fast_{frame_time}.bvh"
        path.write_text(head + f"Frame Time: {frame_time}\n" + rest.split("\n", 1)[1])
        with pytest.raises(RuntimeError, match=f"fast_{frame_time}.bvh.*a Blender scene runs"):
            bpy.ops.augmg.import_mocap(filepath=str(path), update_scene_fps=True)
        assert id_counts(bpy) == counts
    assert (bpy.context.scene.render.fps, bpy.context.scene.render.fps_base) == fps_before
    for start in (2**31 - 1, 1048570, -(2**31)):
        with pytest.raises(RuntimeError, match="Blender's frames run from"):
            bpy.ops.augmg.import_mocap(filepath=str(WALK), frame_start=start)
        assert id_counts(bpy) == counts
    assert bpy.ops.augmg.import_mocap(filepath=str(WALK), frame_start=1048000) == {"FINISHED"}
