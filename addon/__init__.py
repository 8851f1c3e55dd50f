"""AugMG Blender extension: fast mocap (BVH) import onto armatures, Actions <-> Motions, and
the sidebar's sections (one package each, over the shared :mod:`.common`).

Python API (no operator needed): :func:`apply_motion`, :func:`action_to_motion`,
:func:`import_mocap`. The native ``augmg`` module comes from the bundled wheel.
"""

if "bpy" in locals():  # "Reload Scripts": the shared modules first, then the sections
    import importlib

    for _module in (*common.MODULES, common):  # noqa: F821
        importlib.reload(_module)
    for _section in SECTIONS:  # noqa: F821
        for _module in (*_section.MODULES, _section):
            importlib.reload(_module)

import bpy

from . import augment, common, graph, mocap, style, video
from .common import jobs, store
from .common.actions import action_to_motion, apply_motion
from .mocap.importer import import_mocap

#: The sidebar's sections, registered in this order (and unregistered in reverse).
SECTIONS = (mocap, graph, video, style, augment)

__all__ = [
    "SECTIONS",
    "action_to_motion",
    "apply_motion",
    "augment",
    "common",
    "graph",
    "import_mocap",
    "mocap",
    "register",
    "style",
    "unregister",
    "video",
]


def register():
    for section in SECTIONS:
        for cls in section.classes:
            bpy.utils.register_class(cls)
    for section in SECTIONS:
        section.register()
    jobs.register()
    store.register()


def unregister():
    jobs.unregister()
    store.unregister()
    for section in reversed(SECTIONS):
        section.unregister()
    for section in reversed(SECTIONS):
        for cls in reversed(section.classes):
            bpy.utils.unregister_class(cls)
