"""Operators saving a scene's result (a motion graph, an action recogniser) to a file and
loading one, the file then being the scene's (see :class:`.store.SceneStore`)."""

import os

import bpy

from .jobs import fail


def _absolute(filepath):
    return os.path.abspath(bpy.path.abspath(filepath))


class SaveOperator:
    """Mixin of an ``ExportHelper`` operator saving the scene's result of ``store`` (a
    :class:`.store.SceneStore`) to its file, which becomes the scene's file. Subclasses set
    ``store``, ``noun`` (what the result is, for messages) and ``missing`` (the error when
    the scene has none in memory)."""

    bl_options = {"REGISTER", "UNDO"}

    store = None
    noun = ""
    missing = ""

    @classmethod
    def poll(cls, context):
        return cls.store.in_memory(context.scene) is not None

    def execute(self, context):
        result = self.store.in_memory(context.scene)
        if result is None:
            return fail(self, self.missing)
        if not self.filepath:
            return fail(self, f"choose a file to save the {self.noun} to ({self.filename_ext})")
        path = _absolute(self.filepath)
        try:
            result.save(path)
        except Exception as err:
            return fail(self, err)
        settings = getattr(context.scene, self.store.settings)
        setattr(settings, self.store.path_prop, self.filepath)
        settings.status = f"Saved to {path}"
        self.report({"INFO"}, f"Wrote {path}")
        return {"FINISHED"}


class LoadOperator:
    """Mixin of an ``ImportHelper`` operator loading a result of ``store`` from a file as the
    scene's (the file becomes the scene's file). Subclasses set ``store`` and define
    ``show(scene, result)`` (make it the scene's) and ``loaded(settings)`` (the report's
    summary of it)."""

    bl_options = {"REGISTER", "UNDO"}

    store = None

    def execute(self, context):
        path = _absolute(self.filepath)
        if not os.path.isfile(path):
            return fail(self, f"no file {path}")
        try:
            self.show(context.scene, self.store.load_file(path))
        except Exception as err:
            return fail(self, f"{path}: {err}")
        settings = getattr(context.scene, self.store.settings)
        setattr(settings, self.store.path_prop, self.filepath)
        settings.status = f"Loaded {path}"
        self.report({"INFO"}, f"Loaded {path}: {self.loaded(settings)}")
        return {"FINISHED"}
