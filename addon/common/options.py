"""Option groups declared once for both the scene settings (what the sidebar shows) and the
operators the sidebar's buttons run with them: :func:`with_options` adds a group's
properties to a PropertyGroup or an Operator class, :func:`copy_options` hands the scene's
values to the operator."""

from bpy.props import BoolProperty, IntProperty, StringProperty

#: The output options of :func:`output_options`, in the order panels draw them.
OUTPUT_OPTIONS = ("frame_start", "use_fps_scale", "update_scene_fps", "update_scene_duration")


def output_options(first, motion, source, scene=True):
    """Where and how a motion is written onto the timeline: its Start Frame and Scale FPS,
    and with ``scene`` Update Scene FPS and Update Scene Duration. ``first`` names the
    motion's first frame ("the walk's first frame"), ``motion`` the motion ("the walk") and
    ``source`` where its frame rate comes from ("the graph")."""
    options = {
        "frame_start": IntProperty(name="Start Frame", description=f"Frame of {first}", default=1),
        "use_fps_scale": BoolProperty(
            name="Scale FPS",
            description=f"Resample {motion} to the scene's frame rate (keeps its real speed)",
            default=False,
        ),
    }
    if scene:
        options["update_scene_fps"] = BoolProperty(
            name="Update Scene FPS",
            description=(
                f"Set the scene's frame rate to {source}'s (then no resampling is needed)"
            ),
            default=False,
        )
        options["update_scene_duration"] = BoolProperty(
            name="Update Scene Duration",
            description=f"Extend the scene's end frame to {motion}'s last frame (never shortens)",
            default=False,
        )
    return options


def result_options(path_prop, key_prop, file_label, key_label, result, made):
    """The file a scene's ``result`` (kept in a :class:`.store.SceneStore`) is saved to and
    read back from (``path_prop``, shown as ``file_label``), the key of the scene's result in
    memory (``key_prop``) and the section's status line. ``made``: how the result comes about
    ("built", "trained")."""
    return {
        path_prop: StringProperty(
            name=file_label,
            subtype="FILE_PATH",
            description=(
                f"Save the {made} {result} to this file (and load it from here after "
                "reopening the .blend); empty: keep it in memory only"
            ),
        ),
        key_prop: StringProperty(
            name=key_label,
            description=f"Which in-memory {result} belongs to this scene",
            options=set(),
        ),
        "status": StringProperty(name="Status", options=set()),
    }


def with_options(*groups):
    """A class decorator adding the properties of ``groups`` (name -> property dicts) after
    the class's own ones."""

    def add(cls):
        annotations = dict(cls.__dict__.get("__annotations__", {}))
        for group in groups:
            annotations.update(group)
        cls.__annotations__ = annotations
        return cls

    return add


def copy_options(op, settings, names):
    """Set the operator properties ``op`` (as a button returns them) named ``names`` to the
    values of the same names in ``settings``."""
    for name in names:
        setattr(op, name, getattr(settings, name))
