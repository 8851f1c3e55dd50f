"""The Import Mocap and Armature Motion panels of the 3D viewport's AugMG sidebar tab."""

from ..common.options import OUTPUT_OPTIONS, copy_options
from ..common.ui import draw_columns, sidebar_panel, split_properties
from .ops import AUGMG_OT_apply_mocap, AUGMG_OT_export_bvh, AUGMG_OT_import_mocap
from .props import IMPORT_SETTINGS


def draw_import_mocap(layout, context):
    """Import a BVH file with the options below."""
    split_properties(layout)
    settings = context.scene.augmg_import
    draw_columns(
        layout,
        settings,
        ("global_scale", "rotation_mode", "axis_forward", "axis_up"),
        OUTPUT_OPTIONS,
    )
    op = layout.operator(AUGMG_OT_import_mocap.bl_idname, text="Import BVH...", icon="IMPORT")
    copy_options(op, settings, IMPORT_SETTINGS)


AUGMG_PT_import_mocap = sidebar_panel("AUGMG_PT_import_mocap", "Import Mocap", draw_import_mocap)


def _armature_active(context):
    obj = context.active_object
    return obj is not None and obj.type == "ARMATURE"


def draw_armature_motion(layout, context):
    """Apply a BVH file to, or export the Action of, the active armature."""
    obj = context.active_object
    adt = obj.animation_data
    layout.label(text=f"Action: {adt.action.name}" if adt and adt.action else "No action")
    layout.operator(AUGMG_OT_apply_mocap.bl_idname, text="Apply BVH...", icon="ARMATURE_DATA")
    layout.operator(AUGMG_OT_export_bvh.bl_idname, text="Export BVH...", icon="EXPORT")


AUGMG_PT_armature_motion = sidebar_panel(
    "AUGMG_PT_armature_motion", "Armature Motion", draw_armature_motion, poll=_armature_active
)


classes = (AUGMG_PT_import_mocap, AUGMG_PT_armature_motion)
