"""AugMG: augmented motion graphs for Blender, with a Rust core.

The Python API never imports ``bpy`` and knows nothing of the Blender extension that builds
on it.
"""

from __future__ import annotations

import os
import warnings

from augmg._native import WORKING_FPS, WORKING_SIZE, BvhError, Cancelled, Motion, Progress
from augmg._native import load_bvh as _load_bvh
from augmg.behaviour import BehaviourModel
from augmg.datasets import load_deepmimic
from augmg.graph import AugmentCandidate, MotionGraph, Walk, distance_matrix, select_transitions
from augmg.pose import (
    Keypoints,
    PoseMatch,
    estimate_pose,
    estimate_pose_in_video,
    estimate_viewpoint,
    load_keypoints,
    match_pose,
    poses_around,
)
from augmg.recognition import ActionRecognizer, Evaluation, Recognition
from augmg.retarget import ROLES as RETARGET_ROLES
from augmg.retarget import Retarget, find_roles, load_bone_map, retarget, save_bone_map
from augmg.video import (  # noqa: F401
    Video,
    VideoError,
    load_video,
    video_backends,
    video_frame_rgb,
    video_frames_rgb,
)

__all__ = [
    "ActionRecognizer",
    "AugmentCandidate",
    "BehaviourModel",
    "BvhError",
    "Cancelled",
    "Evaluation",
    "Keypoints",
    "Motion",
    "MotionGraph",
    "Progress",
    "Recognition",
    "RETARGET_ROLES",
    "Retarget",
    "WORKING_FPS",
    "WORKING_SIZE",
    "Walk",
    "distance_matrix",
    "estimate_pose",
    "estimate_pose_in_video",
    "estimate_viewpoint",
    "find_roles",
    "load_bone_map",
    "load_bvh",
    "load_deepmimic",
    "load_keypoints",
    "match_pose",
    "PoseMatch",
    "poses_around",
    "retarget",
    "save_bone_map",
    "select_transitions",
]
__version__ = "0.1.0"


def load_bvh(path: str | os.PathLike[str]) -> Motion:
    """Read a BVH file into a :class:`Motion`.

    Follows the BVH convention for translations: a joint's translation is its OFFSET plus
    its position channels (the root included). Non-fatal problems, such as a header frame
    count that differs from the rows, are issued as ``UserWarning`` and kept in
    ``Motion.warnings``. Malformed files raise :class:`BvhError` naming the file and line.
    """
    motion = _load_bvh(os.fspath(path))
    for message in motion.warnings:
        warnings.warn(message, UserWarning, stacklevel=2)
    return motion
