"""Blender application handlers the add-on keeps while it is registered."""

import bpy


def add_load_pre(handler):
    """Run ``handler`` (``@persistent``) before another file replaces this one's scenes."""
    if handler not in bpy.app.handlers.load_pre:
        bpy.app.handlers.load_pre.append(handler)


def remove_load_pre(handler):
    """Stop running ``handler`` before files load."""
    if handler in bpy.app.handlers.load_pre:
        bpy.app.handlers.load_pre.remove(handler)
