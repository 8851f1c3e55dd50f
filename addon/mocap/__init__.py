"""The Import Mocap section: BVH files onto new or existing armatures, Actions out as BVH."""

import bpy

from . import importer, ops, panel, props

#: The modules, each after those it imports ("Reload Scripts" reloads them in this order).
MODULES = (props, importer, ops, panel)

classes = props.classes + ops.classes + panel.classes


def register():
    props.register()
    bpy.types.TOPBAR_MT_file_import.append(ops.menu_import)


def unregister():
    bpy.types.TOPBAR_MT_file_import.remove(ops.menu_import)
    props.unregister()
