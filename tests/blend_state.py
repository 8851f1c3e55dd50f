"""What Blender tests compare before and after an operator: an Action's keys."""

from __future__ import annotations

import numpy as np


def action_keys(action):
    """Every key of an Action by (slot, data path, index), as bytes: slotted Actions, and
    Blender 4.2 files' Actions as a current Blender versions them on load."""
    curves = {}
    for layer in action.layers:
        for strip in layer.strips:
            for bag in strip.channelbags:
                for fc in bag.fcurves:
                    co = np.empty(2 * len(fc.keyframe_points), dtype=np.float32)
                    fc.keyframe_points.foreach_get("co", co)
                    curves[(bag.slot.identifier, fc.data_path, fc.array_index)] = co.tobytes()
    return curves
