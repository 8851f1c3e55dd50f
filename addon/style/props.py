"""Scene settings of the sidebar's Style section: where the action labels come from, learn and
generate options, and the behaviour model learned or loaded (kept as its JSON text in the
scene, so undo, saving and reopening the .blend bring it back with the rest of the scene)."""

from collections import OrderedDict

import bpy
from bpy.props import EnumProperty, IntProperty, PointerProperty, StringProperty

from ..common import native
from ..common.markers import PREFIX
from ..common.options import (
    WRITE_OPTIONS,
    choice,
    duration,
    file_path,
    output_options,
    readout,
    with_options,
)

MARKER_SOURCES = (
    (
        "AUTO",
        "Auto",
        f"Markers named '{PREFIX}<action>' when there are any, else every named marker",
        0,
    ),
    (
        "AUGMG",
        "AugMG Markers",
        f"Only markers named '{PREFIX}<action>' (as the Reference Video section writes)",
        1,
    ),
    (
        "PLAIN",
        "Named Markers",
        f"Markers named by action, ignoring '{PREFIX}' ones",
        2,
    ),
)

#: The Start Action choice that draws the first action from the model's start probabilities.
START_ANY = "__augmg_start_any__"

#: Settings copied one to one onto ``augmg.style_generate`` when the panel's button runs it
#: (the start action is handed over by :func:`start_action`).
GENERATE_SETTINGS = ("seconds", "seed") + WRITE_OPTIONS


def generate_options():
    """The length and seed of generated behaviour, and where its motion goes."""
    return {
        "seconds": duration(
            "Length", "Seconds of behaviour to generate", 20.0, 0.1, 600.0, 36000.0
        ),
        "seed": IntProperty(
            name="Seed", description="Seed of the sampled actions and of the walk's choices", min=0
        ),
        **output_options(
            "the generated motion's first frame", "the motion", "the graph", retarget=True
        ),
    }


_MAX_MODELS = 8
_models = OrderedDict()  # model JSON text -> augmg.BehaviourModel
_start_items = []  # the last enum items handed to Blender (it needs them kept alive)


def model_of(settings):
    """The behaviour model stored in ``settings`` (None when there is none); raises when its
    JSON text cannot be read."""
    text = settings.model_json
    if not text:
        return None
    model = _models.get(text)
    if model is None:
        model = native.augmg().BehaviourModel.from_json(text)
        _models[text] = model
        while len(_models) > _MAX_MODELS:
            _models.popitem(last=False)
    else:
        _models.move_to_end(text)
    return model


def store_model(settings, model):
    """Make ``model`` the one stored in ``settings`` (keeping the start action if it still
    names one of the model's actions)."""
    start = start_action(settings)
    text = model.to_json()
    _models[text] = model
    settings.model_json = text
    settings.start = start if start in model.labels else START_ANY


def forget_models():
    """Drop the decoded models (the scenes keep their JSON text)."""
    _models.clear()


def model_labels(settings):
    """The stored model's actions ([] when there is no readable model)."""
    try:
        model = model_of(settings)
    except Exception:
        return []
    return list(model.labels) if model is not None else []


def _start_enum_items(self, _context):
    items = [(START_ANY, "Any", "Draw the first action from the style's start probabilities")]
    items += [(x, x, f"Start with {x}") for x in model_labels(self)]
    if items != _start_items:
        _start_items[:] = items
    return _start_items


def start_action(settings):
    """The chosen start action's name, '' for one drawn from the start probabilities."""
    value = settings.start
    return "" if value in ("", START_ANY) else value


@with_options(generate_options())
class AUGMG_PG_style_settings(bpy.types.PropertyGroup):
    """Style learn and generate options, and the behaviour model learned or loaded."""

    marker_source: choice(
        "Markers",
        MARKER_SOURCES,
        "Which timeline markers label the actions (each starts a segment)",
    )
    confusion_path: file_path(
        "Confusion",
        "Optional JSON file of the recogniser's confusion matrix, {true: {observed: p}}, so "
        "learning sees through wrong labels; empty: the labels are the truth",
    )
    min_seconds: duration(
        "Min Duration",
        "Shortest action, in seconds: shorter runs of a label are taken as recognition errors "
        "when a confusion matrix is given",
        0.5,
        0.0,
        5.0,
        3600.0,
    )
    max_seconds: duration(
        "Max Duration",
        "Longest segment duration learned, in seconds (raised to the longest run)",
        10.0,
        0.1,
        60.0,
        3600.0,
    )

    # Generate options (the rest declared by generate_options; copied onto the operator by
    # the panel).
    start: EnumProperty(
        name="Start Action",
        items=_start_enum_items,
        description="The first action of the generated behaviour",
    )

    # The model learned or loaded, and what produced it (read-only in the UI).
    model_json: StringProperty(
        name="Behaviour Model",
        description="The behaviour model as JSON text (learned, or loaded from a file)",
        options={"HIDDEN"},
    )
    status: readout(StringProperty, "Status")
    segments: readout(IntProperty, "Segments", description="Marked segments learned from")
    frames: readout(IntProperty, "Frames", description="Labelled frames learned from")


classes = (AUGMG_PG_style_settings,)


def register():
    bpy.types.Scene.augmg_style = PointerProperty(type=AUGMG_PG_style_settings)


def unregister():
    del bpy.types.Scene.augmg_style
    forget_models()
    _start_items.clear()
