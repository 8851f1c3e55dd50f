"""Axis conversion between a mocap file's axes and Blender's (Z up, -Y forward)."""

import numpy as np
from bpy_extras.io_utils import axis_conversion

#: Defaults of Blender's own BVH importer: BVH (x, y, z) maps to Blender (x, -z, y).
DEFAULT_AXIS_FORWARD = "-Z"
DEFAULT_AXIS_UP = "Y"


def conversion_matrix(axis_forward=DEFAULT_AXIS_FORWARD, axis_up=DEFAULT_AXIS_UP):
    """3x3 rotation (numpy float64) taking file axes to Blender axes, as Blender's importer."""
    if axis_forward[-1] == axis_up[-1]:
        raise ValueError(f"forward axis {axis_forward!r} and up axis {axis_up!r} must differ")
    m = axis_conversion(from_forward=axis_forward, from_up=axis_up)
    return np.array(m, dtype=np.float64).reshape(3, 3)
