"""Import parity with Blender's own BVH importer, over every BVH file in the shared data.

For every frame of every file, the world-space bone heads of AugMG's armature, of the armature
made by ``bpy.ops.import_anim.bvh`` (defaults: -Z forward, Y up, scale 1) and the Motion's own
forward kinematics (``Motion.world_positions()`` turned into Blender axes) agree within
1e-4 x the skeleton's height.

Known difference: when the root has position channels AND a nonzero OFFSET (the
CC_Base_Hip-rooted cmu_iclone files), Blender's importer ignores the OFFSET, while AugMG follows
the BVH convention (translation = OFFSET + channels); for those files Blender's heads are compared
after adding that constant offset.

Runtime: about 40 s per bpy version on this machine for the 37 files, most of it in Blender's
importer (it keys one value at a time) and one ``scene.frame_set`` per frame.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
DATA = Path(os.environ.get("AUGMG_DATA", REPO / ".." / "shared" / "data"))
MOCAP = sorted((DATA / "mocap").rglob("*.bvh"))
TOL = 1e-4  # x skeleton height


def world_heads(scene, objects, n_frames, frame_start=1):
    """World-space pose-bone heads (F, B, 3) of each armature object on every frame."""
    bufs = [np.empty(len(o.pose.bones) * 3, dtype=np.float32) for o in objects]
    out = [np.empty((n_frames, len(o.pose.bones), 3)) for o in objects]
    for i in range(n_frames):
        scene.frame_set(frame_start + i)
        for o, buf, arr in zip(objects, bufs, out, strict=True):
            o.pose.bones.foreach_get("head", buf)
            arr[i] = buf.reshape(-1, 3)
    result = []
    for o, arr in zip(objects, out, strict=True):
        m = np.array(o.matrix_world, dtype=np.float64)
        result.append(arr @ m[:3, :3].T + m[:3, 3])
    return result


def root_offset_ignored_by_blender(motion) -> np.ndarray:
    """The constant Blender's importer drops (root OFFSET, when the root has position channels)."""
    root = list(motion.parents).index(-1)
    has_pos = any(c.endswith("position") for c in motion.channels()[root])
    return np.asarray(motion.offsets()[root]) if has_pos else np.zeros(3)


@pytest.mark.blender
@pytest.mark.parametrize("path", MOCAP, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_heads_match_blender_importer_and_fk(blank, addon, path):
    bpy = blank
    scene = bpy.context.scene
    assert bpy.ops.import_anim.bvh(filepath=str(path)) == {"FINISHED"}
    theirs = bpy.context.object
    assert bpy.ops.augmg.import_mocap(filepath=str(path)) == {"FINISHED"}
    ours = bpy.context.object
    assert ours is not theirs and ours.type == "ARMATURE"

    motion = addon.common.native.load_motion(path)
    basis = addon.common.space.conversion_matrix("-Z", "Y")
    height = motion.rest_height()
    n = motion.frame_count

    # Same bones, same frames.
    our_names = [b.name for b in ours.pose.bones]
    their_names = [b.name for b in theirs.pose.bones]
    assert sorted(our_names) == sorted(their_names)
    their_index = [their_names.index(name) for name in our_names]
    joint_index = [list(motion.joint_names).index(name) for name in our_names]
    assert tuple(ours.animation_data.action.frame_range) == (1.0, float(n))
    assert theirs.animation_data.action.frame_range[1] == float(n)

    ours_h, theirs_h = world_heads(scene, [ours, theirs], n)
    theirs_h = theirs_h[:, their_index] + basis @ root_offset_ignored_by_blender(motion)
    fk = np.einsum("ij,fkj->fki", basis, np.asarray(motion.world_positions()))[:, joint_index]

    err_blender = np.abs(ours_h - theirs_h).max() / height
    err_fk = np.abs(ours_h - fk).max() / height
    err_fk_blender = np.abs(fk - theirs_h).max() / height
    assert err_blender < TOL, f"AugMG vs Blender: {err_blender:.2e} x height"
    assert err_fk < TOL, f"AugMG vs Motion FK: {err_fk:.2e} x height"
    assert err_fk_blender < TOL, f"Motion FK vs Blender: {err_fk_blender:.2e} x height"
