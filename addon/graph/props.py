"""Scene settings of the sidebar's Motion Graph section: clips, build options, walk options
(declared once here for the scene and the Walk operator), and the summary of the last graph
built (the graph itself lives in :data:`common.store.graphs`)."""

import bpy
from bpy.props import (
    BoolProperty,
    FloatProperty,
    IntProperty,
    PointerProperty,
    StringProperty,
)

from ..common.options import (
    WRITE_OPTIONS,
    choice,
    count,
    file_path,
    item_list,
    output_options,
    readout,
    result_options,
    with_options,
)

CANDIDATES = (
    (
        "ALL",
        "All Pairs",
        "Compare every frame with every frame: the reference, for libraries "
        "up to some tens of thousands of frames",
        0,
    ),
    (
        "NEAREST",
        "Nearest Windows",
        "Compare frames only where a nearest-neighbour search over "
        "poses finds them alike: for libraries of hundreds of thousands of frames (needs a "
        "distance or height threshold, not a percentile)",
        1,
    ),
)

CLIP_KINDS = (
    ("ACTION", "Action", "An Action in this file, read on the armature it animates", "ACTION", 0),
    ("FILE", "File", "A BVH file (.bvh) or a DeepMimic motion file (.txt/.json)", "FILE", 1),
)

LABEL_SOURCES = (
    ("LABEL", "Label", "Every frame of the clip has its label", 0),
    (
        "POSE_MARKERS",
        "Action Markers",
        "The Action's pose markers: each labels the frames from its own until the next one "
        "(named by the label, or augmg:<label>); frames before the first have the clip's "
        "label, markers after the Action's last key are ignored",
        1,
    ),
    (
        "SCENE_MARKERS",
        "Scene Markers",
        "The timeline markers within the Action's keyed frames (as Generate Walk and "
        "Recognise write them): each labels the frames from its own until the next one; "
        "frames before the first have the clip's label",
        2,
    ),
)

#: How walks use the Augment section's accepted transitions (``MotionGraph.walk_detailed``).
AUGMENTED_USE = (
    ("COST", "Cost", "An augmented transition costs like its two blends", 0),
    ("PREFER", "Prefer", "An augmented transition costs nothing", 1),
    ("FORCE", "Force", "A label change an augmented transition makes takes it", 2),
)

#: The walk's own options, as the panel draws them.
WALK_OPTIONS = ("sequence", "seed", "foot_lock", "augmented")
#: Settings copied one to one onto ``augmg.graph_walk`` when the panel's button runs it.
WALK_SETTINGS = WALK_OPTIONS + WRITE_OPTIONS


def walk_options(sequence=""):
    """The options of a walk (``sequence``: the default label sequence) and where it goes."""
    return {
        "sequence": StringProperty(
            name="Sequence",
            description="Labels and their durations in seconds, e.g. walk:2, run:2, jump:1.5",
            default=sequence,
        ),
        "seed": IntProperty(name="Seed", description="Seed of the walk's random choices", min=0),
        "foot_lock": BoolProperty(
            name="Foot Lock",
            description="Keep feet planted on blended frames (two-bone IK on the legs)",
            default=True,
        ),
        "augmented": choice(
            "Augmented",
            AUGMENTED_USE,
            "How the walk uses accepted augmented transitions (Augment section)",
        ),
        **output_options("the walk's first frame", "the walk", "the graph", retarget=True),
    }


def _is_armature(_self, obj):
    return obj.type == "ARMATURE"


class AUGMG_PG_graph_clip(bpy.types.PropertyGroup):
    """One clip of the motion graph: an Action on an armature, or a mocap file."""

    kind: choice("Source", CLIP_KINDS)
    action: PointerProperty(
        name="Action", type=bpy.types.Action, description="The Action to take frames from"
    )
    armature: PointerProperty(
        name="Armature",
        type=bpy.types.Object,
        poll=_is_armature,
        description="The armature the Action animates (its bones are the skeleton)",
    )
    filepath: file_path("File", "A BVH file, or a DeepMimic motion file (humanoid.urdf next to it)")
    label: StringProperty(
        name="Label",
        description=(
            "Action label of every frame of the clip (empty: the clip's name); with markers, "
            "of the frames before the first marker"
        ),
    )
    label_source: choice(
        "Labels", LABEL_SOURCES, "Where an Action clip's per-frame labels come from"
    )
    loop_cycles: count(
        "Loop Cycles",
        "Play a cyclic clip (a walk or run cycle) this many times, each cycle placed where the "
        "last ended, before building: short cycles otherwise have few transitions. 1 = no "
        "looping",
        1,
        1,
        16,
    )


class AUGMG_PG_graph_pair(bpy.types.PropertyGroup):
    """A threshold for transitions from one label to another, overriding the global one."""

    source: StringProperty(name="From", description="Label of the frames a transition leaves")
    target: StringProperty(name="To", description="Label of the frames a transition enters")
    threshold: StringProperty(
        name="Threshold",
        description="An absolute distance, or a percentile of the local minima such as 100%",
        default="100%",
    )


#: The counts of a graph that pruning changes: property name -> label.
PRUNED_COUNTS = {"nodes": "Nodes", "edges": "Edges", "components": "Components"}


def pruned_counts():
    """The counts of the graph last built, and the same counts before pruning."""
    counts = {}
    for name, label in PRUNED_COUNTS.items():
        counts[name] = readout(IntProperty, label)
        counts[f"{name}_before"] = readout(IntProperty, f"{label} Before Pruning")
    return counts


@with_options(
    walk_options("walk:2, run:2, jump:1.5, walk:2"),
    item_list("clips", AUGMG_PG_graph_clip, "clip_index", "Active Clip"),
    item_list("pairs", AUGMG_PG_graph_pair, "pair_index", "Active Pair"),
    pruned_counts(),
    result_options("graph_path", "graph_key", "Graph File", "Graph Key", "graph", "built"),
)
class AUGMG_PG_graph_settings(bpy.types.PropertyGroup):
    """Motion graph clips and options (the walk's copied onto the operator by the panel),
    and the summary of the graph last built."""

    window: count("Window", "Frames compared (and blended) at each transition", 10, 2, 60)
    fps: FloatProperty(
        name="FPS",
        description="Frame rate every clip is resampled to before building",
        default=30.0,
        min=1.0,
        max=1000.0,
    )
    threshold: StringProperty(
        name="Threshold",
        description=(
            "Transitions are the local minima of the distance below this: a percentile of "
            "the local minima such as 25%, a root-mean-square joint distance as a percentage "
            "of the body's height such as 4%h, or an absolute distance such as 1.5"
        ),
        default="25%",
    )
    candidates: choice("Candidates", CANDIDATES, "Where the frame distance is computed")
    per_window: count(
        "Per Window",
        "Keep at most this many transitions (the cheapest) leaving each window of source "
        "frames, so that a large library's transitions stay few; 0: no bound",
        0,
        0,
        16,
    )

    # The graph last built or loaded (read-only in the UI; the counts before pruning are
    # declared by pruned_counts).
    transitions: readout(IntProperty, "Transitions")
    augmented_count: readout(IntProperty, "Augmented Transitions")
    frames: readout(IntProperty, "Frames")
    threshold_value: readout(FloatProperty, "Threshold Distance")
    threshold_height: readout(FloatProperty, "Threshold Height Percentage")
    labels: readout(StringProperty, "Labels")
    labels_dropped: readout(StringProperty, "Labels Dropped")
    histogram: PointerProperty(name="Histogram", type=bpy.types.Image)


classes = (AUGMG_PG_graph_clip, AUGMG_PG_graph_pair, AUGMG_PG_graph_settings)


def register():
    bpy.types.Scene.augmg_graph = PointerProperty(type=AUGMG_PG_graph_settings)


def unregister():
    del bpy.types.Scene.augmg_graph
