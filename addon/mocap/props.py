"""Scene settings of the sidebar's Import Mocap panel, and the import options it shares with
the import and apply operators (declared once here); the Retarget panel's bone map."""

import bpy
from bpy.props import FloatProperty, PointerProperty, StringProperty
from bpy_extras.io_utils import orientation_helper

from ..common.options import choice, file_path, item_list, output_options, readout, with_options
from ..common.space import DEFAULT_AXIS_FORWARD, DEFAULT_AXIS_UP

ROTATION_ITEMS = (
    ("QUATERNION", "Quaternion", "Key rotations as quaternions"),
    ("XYZ", "Euler (XYZ)", "Key rotations as XYZ Euler angles, kept continuous over time"),
)

#: Settings copied one to one onto ``augmg.import_mocap`` when the panel's button runs it
#: (in the order the panel and the operator draw them).
IMPORT_SETTINGS = (
    "global_scale",
    "rotation_mode",
    "axis_forward",
    "axis_up",
    "frame_start",
    "use_fps_scale",
    "update_scene_fps",
    "update_scene_duration",
)


def motion_options(scene=True):
    """Scale, rotation keys and output options of a BVH import (``scene``: with the options
    that change the scene's frame rate and end frame)."""
    return {
        "global_scale": FloatProperty(
            name="Scale",
            description="Scale the BVH by this value",
            min=0.0001,
            max=1000000.0,
            soft_min=0.001,
            soft_max=100.0,
            default=1.0,
        ),
        "rotation_mode": choice("Rotation", ROTATION_ITEMS, "Rotation keys"),
        **output_options("the first BVH frame", "the motion", "the BVH", scene=scene),
    }


@orientation_helper(axis_forward=DEFAULT_AXIS_FORWARD, axis_up=DEFAULT_AXIS_UP)
@with_options(motion_options())
class AUGMG_PG_import_settings(bpy.types.PropertyGroup):
    """Import options shown in the 3D viewport's AugMG sidebar tab."""


class AUGMG_PG_retarget_role(bpy.types.PropertyGroup):
    """One role of a retarget (hips, left_elbow, ...) and the armature's bone that plays it."""

    role: readout(StringProperty, "Role")
    found: readout(StringProperty, "Found", description="What Find Bones found for the role")
    bone: StringProperty(
        name="Bone",
        description=(
            "The armature's bone for this role (found by Find Bones; pick another to correct "
            "it). Retargets onto this armature use it"
        ),
    )


@with_options(
    item_list("roles", AUGMG_PG_retarget_role, "role_index", "Role"),
    {
        "armature": readout(
            StringProperty, "Armature", description="The armature the bones were found on"
        ),
        "bone_map_file": file_path(
            "Bone Map",
            "A JSON bone map (roles of the mocap's joints and of the armature's bones) every "
            "Retarget reads; the list's bones override its armature side",
        ),
    },
)
class AUGMG_PG_retarget_settings(bpy.types.PropertyGroup):
    """The bone map writes with Retarget read (the Retarget panel)."""


classes = (AUGMG_PG_import_settings, AUGMG_PG_retarget_role, AUGMG_PG_retarget_settings)


def register():
    bpy.types.Scene.augmg_import = PointerProperty(type=AUGMG_PG_import_settings)
    bpy.types.Scene.augmg_retarget = PointerProperty(type=AUGMG_PG_retarget_settings)


def unregister():
    del bpy.types.Scene.augmg_retarget
    del bpy.types.Scene.augmg_import
