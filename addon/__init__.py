"""AugMG Blender extension: fast mocap (BVH) import onto armatures, Actions <-> Motions.

Python API (no operator needed): :func:`apply_motion`, :func:`action_to_motion`,
:func:`import_mocap`. The native ``augmg`` module comes from the bundled wheel.
"""

if "bpy" in locals():  # "Reload Scripts"
    import importlib

    for _mod in (maths, space, armature_build, action_io, importer, operators, props, panels):  # noqa: F821
        importlib.reload(_mod)
    for _mod in (markers, histogram_image, store, jobs, graph_props, graph_ops, graph_panel):  # noqa: F821
        importlib.reload(_mod)
    for _mod in (style_props, style_ops, style_panel):  # noqa: F821
        importlib.reload(_mod)
    for _mod in (video_props, video_ops, video_panel):  # noqa: F821
        importlib.reload(_mod)
    for _mod in (augment_props, augment_ops, augment_panel):  # noqa: F821
        importlib.reload(_mod)

import bpy

from . import (
    action_io,
    armature_build,
    augment_ops,
    augment_panel,
    augment_props,
    graph_ops,
    graph_panel,
    graph_props,
    histogram_image,
    importer,
    jobs,
    markers,
    maths,
    operators,
    panels,
    props,
    space,
    store,
    style_ops,
    style_panel,
    style_props,
    video_ops,
    video_panel,
    video_props,
)
from .action_io import action_to_motion, apply_motion
from .importer import import_mocap

__all__ = [
    "action_io",
    "action_to_motion",
    "apply_motion",
    "armature_build",
    "augment_ops",
    "augment_panel",
    "augment_props",
    "graph_ops",
    "graph_panel",
    "graph_props",
    "histogram_image",
    "import_mocap",
    "importer",
    "jobs",
    "markers",
    "maths",
    "operators",
    "panels",
    "props",
    "register",
    "space",
    "store",
    "style_ops",
    "style_panel",
    "style_props",
    "unregister",
    "video_ops",
    "video_panel",
    "video_props",
]

_classes = (
    props.classes
    + operators.classes
    + panels.classes
    + graph_props.classes
    + graph_ops.classes
    + graph_panel.classes
    + style_props.classes
    + style_ops.classes
    + style_panel.classes
    + video_props.classes
    + video_ops.classes
    + video_panel.classes
    + augment_props.classes
    + augment_ops.classes
    + augment_panel.classes
)


def register():
    for cls in _classes:
        bpy.utils.register_class(cls)
    props.register_properties()
    graph_props.register_properties()
    jobs.register()
    store.register()
    style_props.register_properties()
    video_props.register_properties()
    augment_props.register_properties()
    bpy.types.TOPBAR_MT_file_import.append(operators.menu_import)


def unregister():
    bpy.types.TOPBAR_MT_file_import.remove(operators.menu_import)
    augment_props.unregister_properties()
    video_props.unregister_properties()
    style_props.unregister_properties()
    jobs.unregister()
    store.unregister()
    graph_props.unregister_properties()
    props.unregister_properties()
    for cls in reversed(_classes):
        bpy.utils.unregister_class(cls)
