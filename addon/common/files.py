"""File browser operators: :class:`FileFilter` for every one, :class:`WriteOperator` for
those writing a file, and the Save and Load operators (:func:`file_operators`) of a scene's
result (a motion graph, an action recogniser) kept in a :class:`.store.SceneStore`, the file
then being the scene's."""

import os

import bpy
from bpy.props import StringProperty
from bpy_extras.io_utils import ExportHelper, ImportHelper

from .jobs import done, fail


class FileFilter:
    """Mixin of a file browser operator (an ``ExportHelper`` or ``ImportHelper``) showing only
    the files ending in its ``filename_ext``: adds its hidden ``filter_glob`` property (to
    each class that sets ``filename_ext``, not to mixins deriving from this one)."""

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        if "filename_ext" not in cls.__dict__:
            return
        annotations = dict(cls.__dict__.get("__annotations__", {}))
        annotations["filter_glob"] = StringProperty(
            default="*" + cls.filename_ext, options={"HIDDEN"}
        )
        cls.__annotations__ = annotations


def _absolute(filepath):
    return os.path.abspath(bpy.path.abspath(filepath))


class WriteOperator(FileFilter):
    """Mixin of an ``ExportHelper`` operator writing a file (and changing nothing in
    Blender): subclasses set ``filename_ext`` and define ``write(context, path)``, raising
    with the reason when it cannot write."""

    bl_options = {"REGISTER"}

    def execute(self, context):
        try:
            self.write(context, self.filepath)
        except Exception as err:
            return fail(self, err)
        return done(self, f"Wrote {self.filepath}")


class SaveOperator(FileFilter):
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
        return done(self, f"Wrote {path}")


class LoadOperator(FileFilter):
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
        return done(self, f"Loaded {path}: {self.loaded(settings)}")


def file_operators(prefix, store, ext, what, show, loaded):
    """The Save and Load operator classes (idnames ``prefix`` + "_save" and "_load") of the
    scenes' results kept in ``store``, in files ending in ``ext``. ``what``: the result's name,
    the verb making one and the name of the scene's file, e.g. ("motion graph", "build",
    "graph file"); ``show(scene, result)`` makes a loaded result the scene's and
    ``loaded(settings)`` sums it up for the report."""
    noun, make, file_label = what
    becomes = f"it becomes the scene's {file_label}"
    save = {
        "__doc__": f"Save the scene's {noun} to a file ({becomes})",
        "bl_label": f"Save {noun.title()}",
        "bl_description": f"Save the scene's {noun} to a file; {becomes}, so the {noun} is "
        "there again after reopening the .blend",
        "noun": noun,
        "missing": f"the scene has no {noun} in memory; {make} one first",
    }
    load = {
        "__doc__": f"Load a saved {noun} as the scene's",
        "bl_label": f"Load {noun.title()}",
        "bl_description": f"Load a {noun} saved by AugMG as the scene's ({becomes})",
        "show": staticmethod(show),
        "loaded": staticmethod(loaded),
    }
    return tuple(
        type(
            f"AUGMG_OT_{prefix.split('.', 1)[1]}_{verb}",
            (mixin, bpy.types.Operator, helper),
            {"bl_idname": f"{prefix}_{verb}", "filename_ext": ext, "store": store, **attrs},
        )
        for verb, mixin, helper, attrs in (
            ("save", SaveOperator, ExportHelper, save),
            ("load", LoadOperator, ImportHelper, load),
        )
    )
