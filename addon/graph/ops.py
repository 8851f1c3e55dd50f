"""Motion graph operators: edit the clip list, build the graph (in a background thread with
progress and cancel, or synchronously in background mode and from scripts), save/load it,
save its histogram, and generate a walk onto the active armature as a new Action with
timeline markers per segment (see :mod:`.jobs` for the clips' labels and axes).
"""

import os
import re

import bpy
from bpy.props import CollectionProperty, IntProperty, StringProperty
from bpy_extras.io_utils import ExportHelper, ImportHelper

from ..common import actions, jobs
from ..common.armature import active_armature
from ..common.files import WriteOperator, file_operators
from ..common.graphs import check_labels
from ..common.images import image_rgba, write_png
from ..common.jobs import done, fail
from ..common.markers import collapse_runs
from ..common.options import WRITE_OPTIONS, with_options
from ..common.store import graphs
from ..common.ui import NEED_ARMATURE, NEED_GRAPH, RemoveActiveOperator, chosen_paths, require
from .jobs import BuildJob, prepare_build, show_graph
from .props import walk_options

#: File name extension of saved graphs (any name works for loading).
GRAPH_EXT = ".mgraph"


def _settings(context):
    return context.scene.augmg_graph


def parse_sequence(text):
    """'walk:2, run:2, jump:1.5' -> [('walk', 2.0), ('run', 2.0), ('jump', 1.5)].

    Items are separated by commas, semicolons or new lines; each is ``label:seconds``."""
    items = []
    for raw in re.split(r"[,;\n]", str(text)):
        part = raw.strip()
        if not part:
            continue
        label, sep, secs = part.rpartition(":")
        label = label.strip()
        if not sep or not label:
            raise ValueError(f"{part!r}: write each item as label:seconds, e.g. walk:2")
        try:
            seconds = float(secs)
        except ValueError:
            raise ValueError(f"{part!r}: {secs.strip()!r} is not a number of seconds") from None
        if not seconds > 0.0 or seconds == float("inf"):
            raise ValueError(f"{part!r}: the duration must be a positive number of seconds")
        items.append((label, seconds))
    if not items:
        raise ValueError("the label sequence is empty (write e.g. walk:2, run:2)")
    return items


# --------------------------------------------------------------------------------------------
# Clip list


class AUGMG_OT_graph_clip_add_action(bpy.types.Operator):
    """Add the active armature's Action to the motion graph's clips"""

    bl_idname = "augmg.graph_clip_add_action"
    bl_label = "Add Action Clip"
    bl_description = (
        "Add the active armature's Action to the motion graph's clips (choose another Action "
        "or armature in the list afterwards)"
    )
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        obj = active_armature(context)
        if obj is None or obj.animation_data is None or obj.animation_data.action is None:
            cls.poll_message_set("Make an armature with an Action active")
            return False
        return True

    def execute(self, context):
        obj = active_armature(context)
        if obj is None or obj.animation_data is None or obj.animation_data.action is None:
            return fail(self, "the active object is not an armature with an Action")
        settings = _settings(context)
        item = settings.clips.add()
        item.kind = "ACTION"
        item.armature = obj
        item.action = obj.animation_data.action
        item.label = item.action.name
        settings.clip_index = len(settings.clips) - 1
        return {"FINISHED"}


class AUGMG_OT_graph_clip_add_files(bpy.types.Operator, ImportHelper):
    """Add BVH or DeepMimic motion files to the motion graph's clips"""

    bl_idname = "augmg.graph_clip_add_files"
    bl_label = "Add Mocap Files"
    bl_description = (
        "Add BVH files, or DeepMimic motion files (.txt, humanoid.urdf next to them), to the "
        "motion graph's clips; each is labelled with its file name"
    )
    bl_options = {"REGISTER", "UNDO"}

    filter_glob: StringProperty(default="*.bvh;*.txt;*.json", options={"HIDDEN"})
    files: CollectionProperty(type=bpy.types.OperatorFileListElement, options={"HIDDEN"})
    directory: StringProperty(subtype="DIR_PATH", options={"HIDDEN"})
    loop_cycles: IntProperty(
        name="Loop Cycles", description="Loop cycles of the new clips", default=1, min=1
    )

    def execute(self, context):
        paths = chosen_paths(self)
        if not paths:
            return fail(self, "choose one or more files")
        missing = [p for p in paths if not os.path.isfile(bpy.path.abspath(p))]
        if missing:
            return fail(self, f"no file {missing[0]}")
        settings = _settings(context)
        for path in paths:
            item = settings.clips.add()
            item.kind = "FILE"
            item.filepath = path
            item.label = bpy.path.display_name_from_filepath(path)
            item.loop_cycles = self.loop_cycles
        settings.clip_index = len(settings.clips) - 1
        return done(self, f"Added {len(paths)} clip(s)")


class AUGMG_OT_graph_clip_remove(RemoveActiveOperator, bpy.types.Operator):
    """Remove the active clip from the motion graph's clips"""

    bl_idname = "augmg.graph_clip_remove"
    bl_label = "Remove Clip"
    settings, items, index, what = "augmg_graph", "clips", "clip_index", "clip"


class AUGMG_OT_graph_pair_add(bpy.types.Operator):
    """Add a threshold for transitions from one label to another"""

    bl_idname = "augmg.graph_pair_add"
    bl_label = "Add Label Pair Threshold"
    bl_description = (
        "Add a threshold for transitions from one label to another, overriding the global "
        "threshold (e.g. a looser one where clips meet rarely)"
    )
    bl_options = {"REGISTER", "UNDO"}

    source: StringProperty(name="From")
    target: StringProperty(name="To")
    threshold: StringProperty(name="Threshold", default="100%")

    def execute(self, context):
        s = _settings(context)
        pair = s.pairs.add()
        pair.source, pair.target, pair.threshold = self.source, self.target, self.threshold
        s.pair_index = len(s.pairs) - 1
        return {"FINISHED"}


class AUGMG_OT_graph_pair_remove(RemoveActiveOperator, bpy.types.Operator):
    """Remove the active label pair threshold"""

    bl_idname = "augmg.graph_pair_remove"
    bl_label = "Remove Label Pair Threshold"
    settings, items, index, what = "augmg_graph", "pairs", "pair_index", "label pair"


# --------------------------------------------------------------------------------------------
# Build


class AUGMG_OT_graph_build(jobs.JobOperator, bpy.types.Operator):
    """Build the motion graph from the clip list"""

    bl_idname = "augmg.graph_build"
    bl_label = "Build Motion Graph"
    bl_description = (
        "Build the motion graph from the clip list (in the background: Esc or Cancel stops "
        "it and leaves the scene as it was); shows its counts and distance histogram"
    )

    section = BuildJob.section
    busy_message = "A motion graph build is running"

    def prepare(self, context):
        return prepare_build(context.scene)


AUGMG_OT_graph_build_cancel = jobs.cancel_operator(
    "augmg.graph_build_cancel", "Cancel Build", BuildJob.section, "the motion graph build"
)


# --------------------------------------------------------------------------------------------
# Files


def _graph_summary(settings):
    return f"{settings.nodes} nodes"


AUGMG_OT_graph_save, AUGMG_OT_graph_load = file_operators(
    "augmg.graph",
    graphs,
    GRAPH_EXT,
    ("motion graph", "build", "graph file"),
    show_graph,
    _graph_summary,
)


class AUGMG_OT_graph_save_histogram(WriteOperator, bpy.types.Operator, ExportHelper):
    """Save the motion graph's distance histogram image as a PNG file"""

    bl_idname = "augmg.graph_save_histogram"
    bl_label = "Save Histogram"

    filename_ext = ".png"

    @classmethod
    def poll(cls, context):
        return _settings(context).histogram is not None

    @staticmethod
    def write(context, path):
        image = _settings(context).histogram
        if image is None:
            raise ValueError("there is no histogram image; build a graph first")
        write_png(path, image_rgba(image))


class AUGMG_OT_graph_save_picture(WriteOperator, bpy.types.Operator, ExportHelper):
    """Save a picture of the motion graph as a PNG file: each clip a row of frames coloured by
    label, the transitions as arcs between them"""

    bl_idname = "augmg.graph_save_picture"
    bl_label = "Save Graph Picture"

    filename_ext = ".png"

    @classmethod
    def poll(cls, context):
        return graphs.available(context.scene)

    @staticmethod
    def write(context, path):
        graph = graphs.get(context.scene)
        if graph is None:
            raise ValueError("there is no motion graph; build one first")
        graph.save_png(path)


# --------------------------------------------------------------------------------------------
# Walk


@with_options(walk_options())
class AUGMG_OT_graph_walk(bpy.types.Operator):
    """Generate a walk through the motion graph onto the active armature as a new Action"""

    bl_idname = "augmg.graph_walk"
    bl_label = "Generate Walk"
    bl_description = (
        "Generate the motion graph's cheapest walk playing the labels in order for their "
        "durations, onto the active armature as a new Action (existing Actions are not "
        "changed), with a timeline marker at the start of every labelled segment"
    )
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return require(
            cls,
            (active_armature(context) is not None, NEED_ARMATURE),
            (graphs.available(context.scene), NEED_GRAPH),
        )

    def execute(self, context):
        obj = active_armature(context)
        if obj is None:
            return fail(self, "the active object is not an armature")
        scene = context.scene
        try:
            items = parse_sequence(self.sequence)
            graph = graphs.get(scene)
            if graph is None:
                raise ValueError("the scene has no motion graph; build or load one first")
            labels = [x for x, _ in items]
            check_labels(graph, labels)
            walk = graph.walk_detailed(
                labels,
                [s for _, s in items],
                seed=self.seed,
                foot_lock=self.foot_lock,
                augmented=self.augmented.lower(),
            )
        except Exception as err:
            return fail(self, err)

        name = "Walk " + "-".join(collapse_runs(labels))
        options = {name: getattr(self, name) for name in WRITE_OPTIONS}
        try:
            with actions.writing(scene, obj, **options) as writer:
                action, motion = writer.write(walk.motion, name, walk.segments)
        except Exception as err:
            return fail(self, err)
        action["augmg_walk_sequence"] = self.sequence
        action["augmg_walk_seed"] = int(self.seed)
        got = [seg[0] for seg in walk.segments]
        if got != collapse_runs(labels):
            self.report({"WARNING"}, f"The walk plays {', '.join(got)}")
        return done(
            self,
            f"New action {action.name!r} on {obj.name!r}: {motion.frame_count} frames, "
            f"{len(walk.segments)} segments, cost {walk.cost:.3g}",
        )


classes = (
    AUGMG_OT_graph_clip_add_action,
    AUGMG_OT_graph_clip_add_files,
    AUGMG_OT_graph_clip_remove,
    AUGMG_OT_graph_pair_add,
    AUGMG_OT_graph_pair_remove,
    AUGMG_OT_graph_build,
    AUGMG_OT_graph_build_cancel,
    AUGMG_OT_graph_save,
    AUGMG_OT_graph_load,
    AUGMG_OT_graph_save_histogram,
    AUGMG_OT_graph_save_picture,
    AUGMG_OT_graph_walk,
)
