"""The Import Mocap and Armature Motion panels of the 3D viewport's AugMG sidebar tab."""

import bpy

from ..common.options import OUTPUT_OPTIONS, copy_options
from ..common.ui import SidebarPanel, draw_columns, split_properties
from .ops import AUGMG_OT_apply_mocap, AUGMG_OT_export_bvh, AUGMG_OT_import_mocap
from .props import IMPORT_SETTINGS


class AUGMG_PT_import_mocap(SidebarPanel, bpy.types.Panel):
    """Import a BVH file with the options below."""

    bl_label = "Import Mocap"

    def draw(self, context):
        layout = self.layout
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


class AUGMG_PT_armature_motion(SidebarPanel, bpy.types.Panel):
    """Apply a BVH file to, or export the Action of, the active armature."""

    bl_label = "Armature Motion"

    @classmethod
    def poll(cls, context):
        obj = context.active_object
        return obj is not None and obj.type == "ARMATURE"

    def draw(self, context):
        layout = self.layout
        obj = context.active_object
        adt = obj.animation_data
        layout.label(text=f"Action: {adt.action.name}" if adt and adt.action else "No action")
        layout.operator(AUGMG_OT_apply_mocap.bl_idname, text="Apply BVH...", icon="ARMATURE_DATA")
        layout.operator(AUGMG_OT_export_bvh.bl_idname, text="Export BVH...", icon="EXPORT")


classes = (AUGMG_PT_import_mocap, AUGMG_PT_armature_motion)
