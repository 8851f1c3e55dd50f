"""Motion -> Action -> Motion on real files, applying to other armatures, Euler keys, export.

Tolerances: F-curves store float32, so a value keeps about 7 significant digits. Round trips
are measured at up to 2.1e-7 x skeleton height for world positions and 1e-7 rad for local
rotations with quaternion keys (4.5e-7 rad with Euler keys); the tests allow 1e-6 for both.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
DATA = Path(os.environ.get("AUGMG_DATA", REPO / ".." / "shared" / "data"))
MOCAP = DATA / "mocap"
# One file per kind: Z X Y order + row-count mismatch; the largest CMU file (Euler flips);
# RL_BoneRoot (101 joints); CC_Base_Hip (root OFFSET + position channels); DeepMimic clips
# whose source quaternions were not unit.
FILES = [
    "assimp/Boxing_Toes.bvh",
    "cmu_cgspeed/01_03.bvh",
    "cmu_iclone/002_01.bvh",
    "cmu_iclone/002_04.bvh",
    "deepmimic/bvh/humanoid3d_backflip.bvh",
    "deepmimic/bvh/walker/turn_left0.bvh",
]
TOL = 1e-6

pytestmark = [pytest.mark.blender]


def quat_angle(a, b):
    """Angle (rad) between unit quaternions, sign-blind."""
    return 2.0 * np.arccos(np.clip(np.abs(np.sum(a * b, axis=-1)), 0.0, 1.0))


def compare_motions(a, b, tol=TOL):
    """Max world-position error / height and local-rotation angle of b against a (by name)."""
    assert sorted(a.joint_names) == sorted(b.joint_names)
    idx = [list(b.joint_names).index(n) for n in a.joint_names]
    assert b.frame_count == a.frame_count
    assert b.fps == pytest.approx(a.fps, rel=1e-9)
    height = a.rest_height()
    pos = np.abs(b.world_positions()[:, idx] - a.world_positions()).max() / height
    rot = quat_angle(b.local_rotations()[:, idx], a.local_rotations()).max()
    assert pos < tol, f"world positions differ by {pos:.2e} x height"
    assert rot < tol, f"local rotations differ by {rot:.2e} rad"
    np.testing.assert_allclose(b.offsets()[idx], a.offsets(), atol=tol * height)
    return pos, rot


def pose_heads(obj, scene, frames):
    buf = np.empty(len(obj.pose.bones) * 3, dtype=np.float32)
    out = np.empty((len(frames), len(obj.pose.bones), 3))
    for i, f in enumerate(frames):
        scene.frame_set(f)
        obj.pose.bones.foreach_get("head", buf)
        out[i] = buf.reshape(-1, 3)
    return out


def blender_space_fk(addon, motion, scale=1.0):
    basis = addon.common.space.conversion_matrix("-Z", "Y")
    return scale * np.einsum("ij,fkj->fki", basis, motion.world_positions())


@pytest.mark.parametrize("rotation_mode", ["QUATERNION", "XYZ"])
@pytest.mark.parametrize("name", FILES)
def test_motion_action_motion_round_trip(blank, addon, name, rotation_mode):
    bpy = blank
    path = MOCAP / name
    motion = addon.common.native.load_motion(path)
    obj = addon.import_mocap(bpy.context, path, rotation_mode=rotation_mode)
    back = addon.action_to_motion(obj)
    compare_motions(motion, back)
    idx = [list(back.joint_names).index(n) for n in motion.joint_names]
    assert [back.channels()[i] for i in idx] == motion.channels()
    assert back.name == obj.animation_data.action.name


@pytest.mark.parametrize("name", ["cmu_cgspeed/01_01.bvh", "cmu_iclone/002_05.bvh"])
def test_apply_motion_to_blender_imported_armature(blank, addon, name):
    """Blender's importer builds bones with other rolls; apply_motion must still put every head
    where the Motion's FK puts the joint (BVH convention for the root), and read back."""
    bpy = blank
    path = MOCAP / name
    assert bpy.ops.import_anim.bvh(filepath=str(path)) == {"FINISHED"}
    obj = bpy.context.object
    old_action = obj.animation_data.action
    old_keys = {fc.data_path + str(fc.array_index) for fc in _fcurves(obj, old_action)}
    motion = addon.common.native.load_motion(path)
    action = addon.apply_motion(obj, motion, frame_start=5, name="applied")
    assert action is obj.animation_data.action and action is not old_action
    assert action.name == "applied" and action.frame_range[:] == (5.0, 4.0 + motion.frame_count)
    assert {fc.data_path + str(fc.array_index) for fc in _fcurves(obj, old_action)} == old_keys
    frames = range(5, 5 + motion.frame_count, 7)
    heads = pose_heads(obj, bpy.context.scene, frames)
    names = [b.name for b in obj.pose.bones]
    idx = [list(motion.joint_names).index(n) for n in names]
    fk = blender_space_fk(addon, motion)[::7][:, idx]
    assert np.abs(heads - fk).max() / motion.rest_height() < 1e-4
    back = addon.action_to_motion(obj, action)
    compare_motions(motion, back)


def _fcurves(obj, action):
    return list(action.layers[0].strips[0].channelbag(action.slots[0]).fcurves)


@pytest.mark.parametrize("name", ["assimp/Boxing_Toes.bvh", "cmu_iclone/002_04.bvh"])
def test_action_to_motion_reads_blender_euler_actions(blank, addon, name):
    """Blender's importer keys native-order Euler curves; reading them back gives the file's
    motion (with the root translation Blender uses: channels without the root OFFSET)."""
    bpy = blank
    path = MOCAP / name
    assert bpy.ops.import_anim.bvh(filepath=str(path)) == {"FINISHED"}
    obj = bpy.context.object
    assert obj.pose.bones[0].rotation_mode != "QUATERNION"
    scene = bpy.context.scene
    motion = addon.common.native.load_motion(path)
    # Not an AugMG action: its frames run at the scene's rate, so say what that is.
    scene.render.fps = round(motion.fps)
    back = addon.action_to_motion(obj)
    assert back.frame_count == motion.frame_count
    assert back.fps == pytest.approx(motion.fps, rel=1e-4)
    root = list(motion.parents).index(-1)
    shift = motion.offsets()[root] if "Xposition" in motion.channels()[root] else np.zeros(3)
    idx = [list(back.joint_names).index(n) for n in motion.joint_names]
    err = np.abs(back.world_positions()[:, idx] + shift - motion.world_positions()).max()
    assert err / motion.rest_height() < 1e-5
    assert (
        addon.action_to_motion(obj, fps=scene.render.fps / 2).frame_count
        == (motion.frame_count + 1) // 2
    )


def test_euler_import_matches_quaternion_import_and_is_continuous(blank, addon):
    bpy = blank
    path = MOCAP / "cmu_cgspeed/01_03.bvh"  # Euler channels wrap and flip here
    quat = addon.import_mocap(bpy.context, path)
    euler = addon.import_mocap(bpy.context, path, rotation_mode="XYZ")
    assert {pb.rotation_mode for pb in euler.pose.bones} == {"XYZ"}
    n = addon.common.native.load_motion(path).frame_count
    frames = range(1, n + 1, 11)
    scene = bpy.context.scene
    a, b = pose_heads(quat, scene, frames), pose_heads(euler, scene, frames)
    height = addon.common.native.load_motion(path).rest_height()
    assert np.abs(a - b).max() / height < 1e-5
    adt = euler.animation_data
    bag = adt.action.layers[0].strips[0].channelbag(adt.action_slot)
    curves = [fc for fc in bag.fcurves if fc.data_path.endswith("rotation_euler")]
    assert curves
    for fc in curves:
        co = np.empty(2 * len(fc.keyframe_points), dtype=np.float32)
        fc.keyframe_points.foreach_get("co", co)
        assert np.abs(np.diff(co[1::2])).max() < np.pi, fc.data_path


def test_scale_axes_and_fps_options(blank, addon):
    bpy = blank
    scene = bpy.context.scene
    path = MOCAP / "cmu_cgspeed/01_01.bvh"  # 120 fps (Frame Time 0.0083333)
    motion = addon.common.native.load_motion(path)
    assert scene.render.fps == 24

    obj = addon.import_mocap(bpy.context, path, global_scale=0.05, use_fps_scale=True)
    resampled = motion.resample(24.0)
    action = obj.animation_data.action
    assert action.frame_range[:] == (1.0, float(resampled.frame_count))
    assert resampled.frame_count == pytest.approx(motion.frame_count / 5, abs=1)
    back = addon.action_to_motion(obj)  # knows its axes and scale from the import
    assert back.fps == pytest.approx(24.0)
    compare_motions(resampled, back)
    heads = pose_heads(obj, scene, [1, 100])
    names = [b.name for b in obj.pose.bones]
    idx = [list(motion.joint_names).index(n) for n in names]
    fk = blender_space_fk(addon, resampled, 0.05)[[0, 99]][:, idx]
    assert np.abs(heads - fk).max() / (0.05 * motion.rest_height()) < 1e-4

    obj2 = addon.import_mocap(
        bpy.context,
        path,
        frame_start=10,
        update_scene_fps=True,
        update_scene_duration=True,
        axis_forward="Y",
        axis_up="Z",
    )
    assert (scene.render.fps, scene.render.fps_base) == (120, 1.0)
    assert scene.frame_end == 10 + motion.frame_count - 1
    assert obj2.animation_data.action.frame_range[:] == (10.0, 9.0 + motion.frame_count)
    scene.frame_set(10)
    heads = np.array([pb.head for pb in obj2.pose.bones])
    idx = [list(motion.joint_names).index(pb.name) for pb in obj2.pose.bones]
    np.testing.assert_allclose(heads, motion.world_positions()[0, idx], atol=1e-4 * 30)
    compare_motions(motion, addon.action_to_motion(obj2))


def test_export_operator_writes_the_action_as_bvh(blank, addon, tmp_path):
    bpy = blank
    path = MOCAP / "cmu_iclone/002_04.bvh"
    out = tmp_path / "out.bvh"
    assert bpy.ops.augmg.import_mocap(filepath=str(path), global_scale=0.01) == {"FINISHED"}
    assert bpy.ops.augmg.export_bvh(filepath=str(out)) == {"FINISHED"}
    motion = addon.common.native.load_motion(path)
    written = addon.common.native.load_motion(out)
    assert written.joint_names == motion.joint_names
    assert written.channels() == motion.channels()
    assert written.end_sites() == motion.end_sites()
    np.testing.assert_allclose(written.offsets(), motion.offsets(), atol=1e-6)
    compare_motions(motion, written, tol=1e-5)  # the file holds 6 decimals


def test_apply_operator_on_the_active_armature(blank, addon):
    bpy = blank
    walk = MOCAP / "deepmimic/bvh/humanoid3d_walk.bvh"
    run = MOCAP / "deepmimic/bvh/humanoid3d_run.bvh"
    assert bpy.ops.augmg.import_mocap(filepath=str(walk)) == {"FINISHED"}
    obj = bpy.context.object
    first = obj.animation_data.action
    assert bpy.ops.augmg.apply_mocap(filepath=str(run)) == {"FINISHED"}
    assert obj.animation_data.action is not first
    assert obj.animation_data.action.name == "humanoid3d_run"
    assert first.use_fake_user  # the replaced action is kept in the file
    compare_motions(addon.common.native.load_motion(run), addon.action_to_motion(obj))
    compare_motions(addon.common.native.load_motion(walk), addon.action_to_motion(obj, first))

    # A motion whose joints are not bones of the armature: an error report, nothing changes.
    n_actions = len(bpy.data.actions)
    with pytest.raises(RuntimeError, match="has no bones named"):
        bpy.ops.augmg.apply_mocap(filepath=str(MOCAP / "cmu_cgspeed/01_01.bvh"))
    assert len(bpy.data.actions) == n_actions
    assert obj.animation_data.action.name == "humanoid3d_run"
