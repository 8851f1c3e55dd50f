"""Option groups declared once for both the scene settings (what the sidebar shows) and the
operators the sidebar's buttons run with them: :func:`with_options` adds a group's
properties to a PropertyGroup or an Operator class, :func:`copy_options` hands the scene's
values to the operator. :func:`choice`, :func:`count`, :func:`amount`, :func:`duration`,
:func:`file_path`, :func:`item_list` and :func:`readout` declare the kinds of option the
sections share."""

from bpy.props import (
    BoolProperty,
    CollectionProperty,
    EnumProperty,
    FloatProperty,
    IntProperty,
    StringProperty,
)

#: The largest count (frames, candidates, cycles) a count option accepts.
MAX_COUNT = 1000


def choice(name, items, description=""):
    """An option choosing one of ``items`` (enum items), the first by default."""
    return EnumProperty(name=name, items=items, default=items[0][0], description=description)


def _bounded(prop, name, description, default, low, soft_max, high=None, **extra):
    """A ``prop`` (Int/FloatProperty) option from ``low`` (to ``high`` when given), sliders
    stopping at ``soft_max``."""
    if high is not None:
        extra["max"] = high
    return prop(
        name=name, description=description, default=default, min=low, soft_max=soft_max, **extra
    )


def count(name, description, default, low, soft_max):
    """A whole-number option from ``low`` up to :data:`MAX_COUNT` (sliders stop at
    ``soft_max``)."""
    return _bounded(IntProperty, name, description, default, low, soft_max, MAX_COUNT)


def amount(name, description, default, soft_max):
    """A non-negative number option (a cost or a weight; sliders stop at ``soft_max``)."""
    return _bounded(FloatProperty, name, description, default, 0.0, soft_max)


def duration(name, description, default, low, soft_max, high):
    """A duration option in seconds, from ``low`` to ``high`` (sliders stop at ``soft_max``)."""
    return _bounded(
        FloatProperty, name, description, default, low, soft_max, high, unit="TIME_ABSOLUTE"
    )


def file_path(name, description):
    """A file path option (a file browser button in the UI)."""
    return StringProperty(name=name, subtype="FILE_PATH", description=description)


def item_list(items, item_type, index, index_label, **extra):
    """A list shown in a UI list: its ``items`` (a collection of ``item_type``) and the
    position of its active item (``index``, shown as ``index_label``)."""
    return {
        items: CollectionProperty(type=item_type, **extra),
        index: IntProperty(name=index_label, default=0),
    }


def readout(prop, name, **extra):
    """A ``prop`` the add-on sets and the UI only shows (not animatable, not a redo option)."""
    return prop(name=name, options=set(), **extra)


#: The output options of :func:`output_options`, in the order panels draw them.
OUTPUT_OPTIONS = ("frame_start", "use_fps_scale", "update_scene_fps", "update_scene_duration")
#: The output options of the operators that write generated motion (walks, styles): with Retarget.
WRITE_OPTIONS = OUTPUT_OPTIONS + ("retarget",)


def output_options(first, motion, source="", scene=True, retarget=False):
    """Where and how a motion is written onto the timeline: its Start Frame and Scale FPS,
    and with ``scene`` Update Scene FPS and Update Scene Duration. ``first`` names the
    motion's first frame ("the walk's first frame"), ``motion`` the motion ("the walk") and
    ``source`` (with ``scene``) where its frame rate comes from ("the graph"); with
    ``retarget`` the Retarget option too."""
    options = {
        "frame_start": IntProperty(name="Start Frame", description=f"Frame of {first}", default=1),
        "use_fps_scale": BoolProperty(
            name="Scale FPS",
            description=f"Resample {motion} to the scene's frame rate (keeps the real speed)",
            default=False,
        ),
    }
    if retarget:
        options["retarget"] = BoolProperty(
            name="Retarget",
            description=(
                f"Play {motion} on the armature's own bones (other names, rest pose and "
                "proportions: bones found by name rules, hips and chest by the hierarchy) instead "
                "of bones named like the mocap's joints"
            ),
            default=False,
        )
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
        path_prop: file_path(
            file_label,
            f"Save the {made} {result} to this file (and load it from here after reopening "
            "the .blend); empty: keep it in memory only",
        ),
        key_prop: StringProperty(
            name=key_label,
            description=f"Which in-memory {result} belongs to this scene",
            options=set(),
        ),
        "status": readout(StringProperty, "Status"),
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
