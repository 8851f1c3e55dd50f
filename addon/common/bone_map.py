"""The bone map a retarget onto an armature reads: the Retarget panel's map file and its list
of corrected bones (``scene.augmg_retarget``, declared by the Import Mocap section)."""

import bpy

from . import native


def _settings(scene):
    return getattr(scene, "augmg_retarget", None)


def file_map(scene):
    """The map file's bone map (``{"source": {...}, "target": {...}}``), empty without a
    file; a bad file raises ValueError naming it."""
    settings = _settings(scene)
    if settings is None or not settings.bone_map_file:
        return {"source": {}, "target": {}}
    return native.augmg().load_bone_map(bpy.path.abspath(settings.bone_map_file))


def list_roles(scene, obj):
    """The list's bones for armature ``obj`` (role -> bone; entries left empty are not
    given, and nothing when the list was found on another armature). A bone ``obj`` does not
    have raises ValueError naming it."""
    settings = _settings(scene)
    if settings is None or settings.armature != obj.name:
        return {}
    bones = obj.data.bones
    for item in settings.roles:
        if item.bone and item.bone not in bones:
            raise ValueError(
                f"the Retarget list names bone {item.bone!r} for {item.role}, "
                f"which {obj.name!r} does not have"
            )
    return {item.role: item.bone for item in settings.roles if item.bone}


def bone_map(scene, obj):
    """The bone map for retargeting onto armature ``obj``: the map file's, with the list's
    bones over its target side."""
    out = file_map(scene)
    out["target"].update(list_roles(scene, obj))
    return out
