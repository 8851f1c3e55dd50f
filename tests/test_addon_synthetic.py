"""Small hand-written BVH files for the corners real files do not all reach.

Repeated joint names, a name with a quote that is longer than Blender's 63-byte limit, a root
with OFFSET and position channels, a non-root joint with position channels, a joint without
channels, zero-length bones (OFFSET 0 0 0 joints and end sites), single-frame files.
"""

from __future__ import annotations

import numpy as np
import pytest

pytestmark = pytest.mark.blender

LONG = 'Left"Leg_with_a_very_long_name_that_goes_beyond_the_sixty_three_byte_limit_of_blender'
HEADER = f"""HIERARCHY
ROOT Hips
{{
\tOFFSET 1 2 3
\tCHANNELS 6 Xposition Yposition Zposition Yrotation Xrotation Zrotation
\tJOINT Spine
\t{{
\t\tOFFSET 0 0 0
\t\tCHANNELS 3 Xrotation Yrotation Zrotation
\t\tJOINT Spine
\t\t{{
\t\t\tOFFSET 0 10 0
\t\t\tCHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
\t\t\tEnd Site
\t\t\t{{
\t\t\t\tOFFSET 0 0 0
\t\t\t}}
\t\t}}
\t}}
\tJOINT {LONG}
\t{{
\t\tOFFSET 3 -1 0
\t\tCHANNELS 0
\t\tJOINT Foot
\t\t{{
\t\t\tOFFSET 0 -9 0
\t\t\tCHANNELS 3 Zrotation Xrotation Yrotation
\t\t\tEnd Site
\t\t\t{{
\t\t\t\tOFFSET 0 0 4
\t\t\t}}
\t\t}}
\t}}
}}
MOTION
"""
ROWS = [
    "0 1 2 10 20 30 5 6 7 1 2 3 40 50 60 7 8 9",
    "1 1 2 11 21 31 6 7 8 0 11 0 41 51 61 -7 -8 -9",
    "2 0 -3 170 -80 100 120 -60 30 0.5 9 -2 -150 89 10 0 0 0",
]


def write_bvh(tmp_path, rows, name="edge.bvh"):
    path = tmp_path / name
    body = f"Frames: {len(rows)}\nFrame Time: 0.04\n" + "\n".join(rows) + "\n"
    path.write_text(HEADER + body)
    return path


def heads(bpy, obj, frames):
    out = []
    for f in frames:
        bpy.context.scene.frame_set(f)
        out.append([tuple(obj.matrix_world @ pb.head) for pb in obj.pose.bones])
    return np.array(out)


@pytest.mark.parametrize("rotation_mode", ["QUATERNION", "XYZ"])
@pytest.mark.parametrize("n_rows", [1, 3])
def test_edge_cases_follow_forward_kinematics(blank, addon, tmp_path, n_rows, rotation_mode):
    bpy = blank
    path = write_bvh(tmp_path, ROWS[:n_rows])
    motion = addon.common.native.load_motion(path)
    assert bpy.ops.augmg.import_mocap(filepath=str(path), rotation_mode=rotation_mode) == {
        "FINISHED"
    }
    obj = bpy.context.object
    names = [b.name for b in obj.data.bones]
    assert names == ["Hips", "Spine", "Spine.001", LONG[:63], "Foot"]
    assert all(b.length > 0 for b in obj.data.bones)  # zero-length joints got a tail
    assert obj.data.bones["Spine.001"].parent.name == "Spine"

    adt = obj.animation_data
    bag = adt.action.layers[0].strips[0].channelbag(adt.action_slot)
    paths = {fc.data_path for fc in bag.fcurves}
    esc = bpy.utils.escape_identifier
    assert 'pose.bones["Spine.001"].location' in paths  # non-root position channels
    assert not any(esc(LONG[:63]) in p for p in paths)  # CHANNELS 0: no curves
    assert adt.action.frame_range[0] == 1.0

    basis = addon.common.space.conversion_matrix()
    fk = np.einsum("ij,fkj->fki", basis, motion.world_positions())
    got = heads(bpy, obj, range(1, n_rows + 1))
    np.testing.assert_allclose(got, fk, atol=1e-4 * motion.rest_height())
    # The root follows OFFSET + channels: (1, 2, 3) + (0, 1, 2) in BVH axes on frame 0.
    np.testing.assert_allclose(got[0, 0], basis @ np.array([1.0, 3.0, 5.0]), atol=1e-5)

    back = addon.action_to_motion(obj)
    assert back.frame_count == n_rows
    assert back.channels() == motion.channels()
    assert back.end_sites() == motion.end_sites()
    np.testing.assert_allclose(back.world_positions(), motion.world_positions(), atol=1e-5)
    dots = np.abs(np.sum(back.local_rotations() * motion.local_rotations(), axis=-1))
    assert dots.min() > 1 - 1e-10

    # apply_motion finds the renamed bones (Spine.001, the 63-byte name) by itself.
    action = addon.apply_motion(obj, motion, frame_start=3, rotation_mode=rotation_mode)
    assert action.frame_range[0] == 3.0
    np.testing.assert_allclose(
        heads(bpy, obj, range(3, 3 + n_rows)), fk, atol=1e-4 * motion.rest_height()
    )


def test_apply_motion_rejects_other_skeletons(blank, addon, tmp_path):
    bpy = blank
    path = write_bvh(tmp_path, ROWS)
    motion = addon.common.native.load_motion(path)
    obj = addon.import_mocap(bpy.context, path)
    n_actions = len(bpy.data.actions)
    with pytest.raises(ValueError, match="needs an armature"):
        addon.apply_motion(None, motion)
    other = write_bvh(tmp_path, ROWS, "other.bvh")
    other.write_text(other.read_text().replace("JOINT Foot", "JOINT Toe"))
    with pytest.raises(ValueError, match="no bones named 'Toe'"):
        addon.apply_motion(obj, addon.common.native.load_motion(other))
    # Same names, another hierarchy: Foot under the second Spine instead of under the leg.
    moved = type(motion).from_arrays(
        list(motion.joint_names),
        [-1, 0, 1, 0, 2],
        motion.offsets(),
        motion.local_translations(),
        motion.local_rotations(),
        motion.fps,
    )
    with pytest.raises(ValueError, match="has parent"):
        addon.apply_motion(obj, moved)
    with pytest.raises(ValueError, match="rotation mode"):
        addon.apply_motion(obj, motion, rotation_mode="XYZZ")
    assert len(bpy.data.actions) == n_actions
