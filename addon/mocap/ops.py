"""Operators: import a BVH file, apply one to the active armature (by bone names or
retargeted), export the active Action; find and save the bones a retarget reads."""

import bpy
from bpy.props import BoolProperty
from bpy_extras.io_utils import ExportHelper, ImportHelper, orientation_helper

from ..common import actions, bone_map, native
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


class OnActiveArmature:
    """Mixin of an operator on the active armature (unavailable without one)."""

    @classmethod
    def poll(cls, context):
        return active_armature(context) is not None


@orientation_helper(axis_forward=DEFAULT_AXIS_FORWARD, axis_up=DEFAULT_AXIS_UP)
@with_options(motion_options(scene=False))
class AUGMG_OT_apply_mocap(OnActiveArmature, FileFilter, bpy.types.Operator, ImportHelper):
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
    retarget: BoolProperty(
        name="Retarget",
        description=(
            "Play the motion on the armature's own bones (other names, rest pose and "
            "proportions: the Retarget panel's bones) instead of bones named like the BVH's "
            "joints; the axes and scale then come from the armature"
        ),
        default=False,
    )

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
            name = bpy.path.display_name_from_filepath(self.filepath)
            if self.retarget:
                played, bones = actions.retarget_motion(obj, motion, bone_map.bone_map(scene, obj))
                action = actions.apply_motion_blender_space(
                    obj, played, bones, self.frame_start, name, rotation_mode=self.rotation_mode
                )
            else:
                action = actions.apply_motion(
                    obj,
                    motion,
                    frame_start=self.frame_start,
                    name=name,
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


class AUGMG_OT_retarget_find_bones(OnActiveArmature, bpy.types.Operator):
    """Find the bones of the active armature that play each role of a retarget"""

    bl_idname = "augmg.retarget_find_bones"
    bl_label = "Find Bones"
    bl_description = (
        "List which bones of the active armature play the hips, chest, head, arms, legs and "
        "toes in a retarget (by their names and the hierarchy; bones already picked in the "
        "list and the bone map's armature side go first), to check and correct"
    )
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        obj = active_armature(context)
        if obj is None:
            return fail(self, "the active object is not an armature")
        scene = context.scene
        settings = scene.augmg_retarget
        try:
            overrides = bone_map.bone_map(scene, obj)["target"]
            target, _ = actions.rest_motion(obj)
        except Exception as err:
            return fail(self, err)
        api = native.augmg()
        try:
            found, problem = api.find_roles(target, overrides), None
        except ValueError as err:  # a role the names miss: list them all to pick
            found, problem = {r: overrides.get(r, "") for r in api.RETARGET_ROLES}, err
        settings.roles.clear()
        for role, bone in found.items():
            item = settings.roles.add()
            item.name, item.role, item.found = role, role, bone or ""
            item.bone = bone if bone in obj.data.bones else ""
        settings.armature = obj.name
        if problem is not None:
            self.report({"WARNING"}, f"{problem}: pick them in the list, then Find Bones again")
            return {"FINISHED"}
        return done(self, f"Found the bones of {obj.name!r} for {len(found)} roles")


def _listed_armature(context):
    settings = context.scene.augmg_retarget
    obj = bpy.data.objects.get(settings.armature)
    if not settings.roles or obj is None or obj.type != "ARMATURE":
        raise ValueError("no bones are listed: Find Bones on an armature first")
    return obj


class AUGMG_OT_retarget_save_map(WriteOperator, bpy.types.Operator, ExportHelper):
    """Save the bone map (the list's bones as its armature side) as a JSON file"""

    bl_idname = "augmg.retarget_save_map"
    bl_label = "Save Bone Map"
    bl_description = (
        "Save the bone map as a JSON file: the list's bones as its armature side, the mocap "
        "side from the Bone Map file (when one is set). Set it as the Bone Map of another "
        "scene or file to retarget the same way"
    )

    filename_ext = ".json"

    @classmethod
    def poll(cls, context):
        return bool(context.scene.augmg_retarget.roles)

    @staticmethod
    def write(context, path):
        obj = _listed_armature(context)
        scene = context.scene
        out = bone_map.file_map(scene)
        out["target"] = {**out["target"], **bone_map.list_roles(scene, obj)}
        native.augmg().save_bone_map(path, out)


def menu_import(self, context):
    self.layout.operator(AUGMG_OT_import_mocap.bl_idname, text="AugMG Motion Capture (.bvh)")


classes = (
    AUGMG_OT_import_mocap,
    AUGMG_OT_apply_mocap,
    AUGMG_OT_export_bvh,
    AUGMG_OT_retarget_find_bones,
    AUGMG_OT_retarget_save_map,
)
