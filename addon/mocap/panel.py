"""The Import Mocap and Armature Motion panels of the 3D viewport's AugMG sidebar tab, and
Armature Motion's Retarget subpanel (the bones a retarget onto the armature reads)."""

import bpy

from ..common.options import OUTPUT_OPTIONS, copy_options
from ..common.ui import GridUIList, draw_columns, sidebar_panel, split_properties
from .ops import (
    AUGMG_OT_apply_mocap,
    AUGMG_OT_export_bvh,
    AUGMG_OT_import_mocap,
    AUGMG_OT_retarget_find_bones,
    AUGMG_OT_retarget_save_map,
)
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


class AUGMG_UL_retarget_roles(GridUIList, bpy.types.UIList):
    """The roles of a retarget: what each is, what Find Bones found, the bone that plays it."""

    icon = "BONE_DATA"

    @staticmethod
    def draw_row(context, layout, item, icon, index):
        row = layout.row(align=True)
        row.label(text=item.role.replace("_", " ").capitalize(), icon=icon)
        obj = bpy.data.objects.get(context.scene.augmg_retarget.armature)
        if obj is not None and obj.type == "ARMATURE":
            row.prop_search(item, "bone", obj.data, "bones", text="")
        else:
            row.prop(item, "bone", text="")
        if item.found and item.found != item.bone:
            row.label(text=item.found, icon="INFO")  # an end of a bone, or what was found


def draw_retarget(layout, context):
    """The bones a Retarget onto the active armature reads (Apply BVH, walks, Style, Augment
    previews): find them, correct them, save them as a bone map."""
    settings = context.scene.augmg_retarget
    layout.prop(settings, "bone_map_file")
    row = layout.row(align=True)
    row.operator(AUGMG_OT_retarget_find_bones.bl_idname, icon="VIEWZOOM")
    row.operator(AUGMG_OT_retarget_save_map.bl_idname, icon="EXPORT")
    if not settings.roles:
        return
    obj = context.active_object
    if obj is not None and settings.armature != obj.name:
        layout.label(text=f"Bones of {settings.armature}; Find Bones for {obj.name}", icon="INFO")
    layout.template_list(
        AUGMG_UL_retarget_roles.bl_idname, "", settings, "roles", settings, "role_index", rows=6
    )


AUGMG_PT_retarget = sidebar_panel(
    "AUGMG_PT_retarget",
    "Retarget",
    draw_retarget,
    parent="AUGMG_PT_armature_motion",
    options={"DEFAULT_CLOSED"},
    poll=_armature_active,
)


classes = (
    AUGMG_PT_import_mocap,
    AUGMG_PT_armature_motion,
    AUGMG_UL_retarget_roles,
    AUGMG_PT_retarget,
)
