"""Operators: import a BVH file, apply one to the active armature, export the active Action."""

import bpy
from bpy.props import BoolProperty
from bpy_extras.io_utils import ExportHelper, ImportHelper, orientation_helper

from ..common import actions
from ..common.armature import active_armature
from ..common.files import FileFilter, WriteOperator
from ..common.jobs import done, fail
from ..common.native import load_motion
from ..common.options import with_options
from ..common.scene import same_fps, scene_fps
from ..common.space import DEFAULT_AXIS_FORWARD, DEFAULT_AXIS_UP
from ..common.ui import split_properties
from . import importer
from .props import IMPORT_SETTINGS, motion_options


@orientation_helper(axis_forward=DEFAULT_AXIS_FORWARD, axis_up=DEFAULT_AXIS_UP)
@with_options(motion_options())
class AUGMG_OT_import_mocap(FileFilter, bpy.types.Operator, ImportHelper):
    """Import a BVH file as a new armature with a new Action (AugMG's fast importer).
    Bone heads follow the file's forward kinematics. A root's position channels are taken
    relative to its OFFSET, as the BVH convention says (Blender's own importer ignores the root
    OFFSET when the root has position channels, e.g. in CC_Base_Hip-rooted iClone files)"""

    bl_idname = "augmg.import_mocap"
    bl_label = "Import Mocap (BVH)"
    bl_description = (
        "Import a BVH file as a new armature with a new Action (AugMG's fast importer). "
        "A root's position channels are taken relative to its OFFSET, as the BVH convention "
        "says (Blender's own importer ignores the root OFFSET when the root has position "
        "channels, e.g. in CC_Base_Hip-rooted iClone files)"
    )
    bl_options = {"REGISTER", "UNDO", "PRESET"}

    filename_ext = ".bvh"

    def draw(self, context):
        layout = self.layout
        split_properties(layout)
        for prop in IMPORT_SETTINGS:
            layout.prop(self, prop)

    def execute(self, context):
        try:
            options = {name: getattr(self, name) for name in IMPORT_SETTINGS}
            obj = importer.import_mocap(context, self.filepath, report=self.report, **options)
        except Exception as err:  # BvhError, OSError, anything from the native module
            return fail(self, err)
        return done(self, f"Imported {obj.name!r}: {len(obj.data.bones)} bones")


@orientation_helper(axis_forward=DEFAULT_AXIS_FORWARD, axis_up=DEFAULT_AXIS_UP)
@with_options(motion_options(scene=False))
class AUGMG_OT_apply_mocap(FileFilter, bpy.types.Operator, ImportHelper):
    """Apply a BVH file's motion to the active armature (bones named like the joints) as a new
    Action; the armature's other Actions are not changed"""

    bl_idname = "augmg.apply_mocap"
    bl_label = "Apply Mocap to Armature"
    bl_description = (
        "Apply a BVH file's motion to the active armature (bones named like the joints) as a "
        "new Action; the armature's other Actions are not changed (the replaced one gets a "
        "fake user so it stays in the file)"
    )
    bl_options = {"REGISTER", "UNDO"}

    filename_ext = ".bvh"

    use_armature_settings: BoolProperty(
        name="Armature's Axes and Scale",
        description="Use the axes and scale the armature was imported with by AugMG",
        default=True,
    )

    @classmethod
    def poll(cls, context):
        return active_armature(context) is not None

    def execute(self, context):
        obj = active_armature(context)
        if obj is None:
            return fail(self, "the active object is not an armature")
        stored = self.use_armature_settings and actions.PROP_SCALE in obj.data
        try:
            motion = load_motion(self.filepath)
            scene = context.scene
            if self.use_fps_scale and not same_fps(float(motion.fps), scene_fps(scene)):
                motion = motion.resample(scene_fps(scene))
            adt = obj.animation_data
            old = adt.action if adt is not None else None
            action = actions.apply_motion(
                obj,
                motion,
                frame_start=self.frame_start,
                name=bpy.path.display_name_from_filepath(self.filepath),
                axis_forward=None if stored else self.axis_forward,
                axis_up=None if stored else self.axis_up,
                global_scale=None if stored else self.global_scale,
                rotation_mode=self.rotation_mode,
            )
        except Exception as err:
            return fail(self, err)
        if old is not None and old.users == 0 and not old.use_fake_user:
            old.use_fake_user = True  # keep the replaced Action in the file
        return done(self, f"New action {action.name!r} on {obj.name!r}")


class AUGMG_OT_export_bvh(WriteOperator, bpy.types.Operator, ExportHelper):
    """Export the active armature's Action as a BVH file (the axes and scale it was imported
    with, else -Z forward, Y up, scale 1)"""

    bl_idname = "augmg.export_bvh"
    bl_label = "Export BVH"
    bl_description = "Export the active armature's Action as a BVH file"

    filename_ext = ".bvh"

    @classmethod
    def poll(cls, context):
        obj = active_armature(context)
        return obj is not None and obj.animation_data is not None and obj.animation_data.action

    @staticmethod
    def write(context, path):
        obj = active_armature(context)
        if obj is None or obj.animation_data is None or obj.animation_data.action is None:
            raise ValueError("the active object is not an armature with an action")
        actions.action_to_motion(obj, obj.animation_data.action).to_bvh(path)


def menu_import(self, context):
    self.layout.operator(AUGMG_OT_import_mocap.bl_idname, text="AugMG Motion Capture (.bvh)")


classes = (AUGMG_OT_import_mocap, AUGMG_OT_apply_mocap, AUGMG_OT_export_bvh)
