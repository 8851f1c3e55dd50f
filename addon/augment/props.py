"""Scene settings of the sidebar's Augment section: where the pose of a transition frame comes
from (a reference video frame or a keypoints file), the labels and search options of the
candidate search, the candidates last found (a summary per candidate; the candidates
themselves live in memory, see :mod:`.jobs`) and the preview options."""

import bpy
from bpy.props import (
    FloatProperty,
    IntProperty,
    PointerProperty,
    StringProperty,
)

from ..common.graphs import kept_labels
from ..common.options import (
    amount,
    choice,
    count,
    duration,
    file_path,
    item_list,
    output_options,
    readout,
    with_options,
)
from ..common.store import graphs

SOURCES = (
    (
        "CLIP",
        "Reference Video",
        "A frame of the Reference Video section's active movie clip (the pose is estimated "
        "from its pixels)",
        "FILE_MOVIE",
        0,
    ),
    (
        "FILE",
        "Keypoints File",
        "2D keypoints from a JSON file (OpenPose, COCO or MediaPipe)",
        "FILE",
        1,
    ),
)

FRAME_SOURCES = (
    (
        "MARKER",
        "Marker",
        "The timeline marker named as below nearest the current frame",
        "MARKER_HLT",
        0,
    ),
    ("CURRENT", "Current Frame", "The scene's current frame", "TIME", 1),
)

VIEWPOINTS = (
    ("AUTO", "Auto", "Estimated from the 2D pose", 0),
    ("FRONT", "Front", "The camera faces the person", 1),
    ("LEFT", "Left", "The camera sees the person's left side", 2),
    ("RIGHT", "Right", "The camera sees the person's right side", 3),
    ("BACK", "Back", "The camera is behind the person", 4),
)

#: Default name of the timeline markers at annotated transition frames.
TRANSITION_MARKER = "augmg:transition"


def graph_labels(context):
    """The labels of the scene's motion graph in memory (none when it is not in memory)."""
    graph = graphs.in_memory(context.scene)
    return [] if graph is None else kept_labels(graph)


def _search_labels(_self, context, edit_text):
    text = edit_text.lower()
    return [x for x in graph_labels(context) if text in x.lower()]


def _label_property(name, description):
    return StringProperty(name=name, description=description, search=_search_labels)


class AUGMG_PG_augment_candidate(bpy.types.PropertyGroup):
    """What the list shows of one candidate augmented transition (the candidate itself stays in
    memory, under the settings' ``candidates_key``)."""

    result: IntProperty(name="Result", description="Position in the search's results", min=0)
    reference_clip: StringProperty(name="Reference Clip")
    reference_frame: IntProperty(name="Reference Frame")
    total: FloatProperty(name="Total Cost", description="The enhanced distance")
    enter: FloatProperty(name="Enter Cost", description="Distance from the From frames into it")
    leave: FloatProperty(name="Leave Cost", description="Distance from it into the To frames")
    match_cost: FloatProperty(name="Match Cost", description="2D pose match cost")
    responsiveness: FloatProperty(name="Responsiveness Cost")
    frames: IntProperty(name="Frames", description="Frames the transition plays")


@with_options(
    output_options("a preview's first frame", "previews", scene=False, retarget=True),
    item_list(
        "found", AUGMG_PG_augment_candidate, "found_index", "Active Candidate", options=set()
    ),
)
class AUGMG_PG_augment_settings(bpy.types.PropertyGroup):
    """Augment section: the transition frame, the search options, the candidates found, the
    preview options."""

    source: choice("Pose From", SOURCES, "Where the pose of the transition frame comes from")
    frame_source: choice(
        "Frame", FRAME_SOURCES, "Which scene frame of the reference video shows the transition"
    )
    marker: StringProperty(
        name="Marker",
        description="Name of the timeline markers at transition frames",
        default=TRANSITION_MARKER,
    )
    keypoints_path: file_path(
        "Keypoints", "A keypoints JSON file (OpenPose, COCO or MediaPipe), or a folder of them"
    )
    keypoints_index: IntProperty(
        name="Pose",
        description="Which pose of the file (0: the first; one per frame or annotation)",
        min=0,
    )
    from_label: _label_property("From", "Label of the motion the transition leaves")
    to_label: _label_property("To", "Label of the motion the transition enters")
    candidates: count(
        "Candidates", "How many reference frames (the best 2D pose matches) to try", 10, 1, 50
    )
    max_offset: duration(
        "Max Offset",
        "Seconds the transition may play before and after the matched frame before it blends "
        "out of and into the labels' motion",
        0.5,
        0.0,
        2.0,
        60.0,
    )
    responsiveness: amount(
        "Responsiveness", "Cost per second the transition plays around the matched frame", 0.5, 5.0
    )
    match_weight: amount(
        "Match Weight",
        "Weight of the 2D pose match cost: ranks down frames that only look like the pose from "
        "this viewpoint",
        2.0,
        10.0,
    )
    viewpoint: choice(
        "Viewpoint",
        VIEWPOINTS,
        "Where the camera of the transition frame stands relative to the person",
    )

    # Preview options (with the start frame, Scale FPS and Retarget of output_options).
    lead: count(
        "Lead", "Frames of the From motion before and of the To motion after a preview", 10, 0, 60
    )

    # The last search (read-only in the UI).
    candidates_key: StringProperty(
        name="Candidates Key",
        description="Which in-memory candidate search belongs to this scene",
        options=set(),
    )
    status: readout(StringProperty, "Status")
    pose_viewpoint: readout(StringProperty, "Viewpoint Used")
    thumbnails: PointerProperty(
        name="Thumbnails",
        type=bpy.types.Image,
        description="The seen pose and the candidates' reference poses",
    )


classes = (AUGMG_PG_augment_candidate, AUGMG_PG_augment_settings)


def register():
    bpy.types.Scene.augmg_augment = PointerProperty(type=AUGMG_PG_augment_settings)


def unregister():
    del bpy.types.Scene.augmg_augment
