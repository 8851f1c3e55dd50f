"""Import a BVH file as a new armature object with a new Action (no operator, no UI)."""

import bpy
import numpy as np

from ..common import actions, armature
from ..common import scene as timeline
from ..common.native import load_motion
from ..common.space import DEFAULT_AXIS_FORWARD, DEFAULT_AXIS_UP, conversion_matrix


def import_mocap(
    context,
    filepath,
    *,
    global_scale=1.0,
    frame_start=1,
    use_fps_scale=False,
    update_scene_fps=False,
    update_scene_duration=False,
    axis_forward=DEFAULT_AXIS_FORWARD,
    axis_up=DEFAULT_AXIS_UP,
    rotation_mode="QUATERNION",
    report=None,
):
    """Load ``filepath`` and make a new armature object (named after the file) with a new
    Action; returns the object. Nothing is left behind when it raises.

    Follows the BVH convention that a root's position channels are relative to its OFFSET
    (Blender's own importer takes them as absolute; the results differ by that constant offset
    on files whose root has both, such as the CC_Base_Hip-rooted iClone files).
    """
    if not global_scale > 0.0:
        raise ValueError(f"scale must be positive, got {global_scale}")
    basis = conversion_matrix(axis_forward, axis_up)
    motion = load_motion(filepath)
    if report is not None:
        for w in motion.warnings:
            report({"WARNING"}, str(w))
    if motion.frame_count < 1:
        raise ValueError(f"{filepath}: the file has no frames")

    scene = context.scene
    new_fps = None
    if update_scene_fps:
        new_fps = float(motion.fps)  # frames map 1:1, so no resampling
        timeline.check_scene_fps(new_fps, f"{filepath}")
    elif use_fps_scale and not timeline.same_fps(float(motion.fps), timeline.scene_fps(scene)):
        motion = motion.resample(timeline.scene_fps(scene))
    # Checked before anything is made: a failure here leaves the scene as it was.
    timeline.check_frames(frame_start, int(motion.frame_count), f"{filepath}")

    motion_bl = motion.converted(basis, float(global_scale))
    name = bpy.path.display_name_from_filepath(str(filepath)) or "Mocap"
    channels = motion_bl.channels()
    position_joints = [j for j, ch in enumerate(channels) if any("position" in c for c in ch)]
    obj, bone_names = armature.build_armature(
        context,
        name,
        list(motion_bl.joint_names),
        list(motion_bl.parents),
        np.asarray(motion_bl.offsets()),
        list(motion_bl.end_sites()),
        position_joints,
    )
    try:
        actions.store_conversion(obj, axis_forward, axis_up, global_scale)
        bones = obj.data.bones
        offsets = np.asarray(motion_bl.offsets(), dtype=np.float64)
        for j, bone_name in enumerate(bone_names):
            bones[bone_name][actions.PROP_CHANNELS] = " ".join(channels[j])
            bones[bone_name][actions.PROP_OFFSET] = [float(v) for v in offsets[j]]
        ends = {}
        for j, off in motion_bl.end_sites():
            ends.setdefault(j, []).extend(float(v) for v in off)
        for j, flat in ends.items():
            bones[bone_names[j]][actions.PROP_END_SITE] = flat
        actions.apply_motion_blender_space(
            obj, motion_bl, bone_names, frame_start, name, rotation_mode=rotation_mode
        )
    except BaseException:
        armature.remove_armature_object(obj)
        raise

    if new_fps is not None:
        timeline.set_scene_fps(scene, new_fps)
    if update_scene_duration:
        timeline.extend_frame_end(scene, frame_start + int(motion_bl.frame_count) - 1)
    return obj
