"""Motion graph operators: edit the clip list, build the graph (in a background thread with
progress and cancel, or synchronously in background mode and from scripts), save/load it,
save its histogram, and generate a walk onto the active armature as a new Action with
timeline markers per segment.

Labels: a clip has one label, or an Action clip takes one per frame from markers (its pose
markers, or the scene's timeline markers over its keyed frames), each named by its label or
``augmg:<label>``: a marker labels the frames from its own until the next one, frames before
the first have the clip's label. Labels are per Action frame; the build resamples them with
the clip to the graph's frame rate.

Axes: the graph works in BVH axes (Y up, -Z forward). Action clips are read back into those
axes with the armature's scale, and walks are written with them, as the importer does.
"""

import os
import re

import bpy
from bpy.props import (
    BoolProperty,
    CollectionProperty,
    EnumProperty,
    IntProperty,
    StringProperty,
)
from bpy_extras.io_utils import ExportHelper, ImportHelper

from . import action_io, histogram_image, importer, jobs, markers
from .graph_props import AUGMENTED_USE
from .jobs import fail
from .space import DEFAULT_AXIS_FORWARD, DEFAULT_AXIS_UP
from .store import graphs

#: File name extension of saved graphs (any name works for loading).
GRAPH_EXT = ".mgraph"
DEEPMIMIC_EXTS = (".txt", ".json")


def _settings(context):
    return context.scene.augmg_graph


def _active_armature(context):
    obj = context.active_object
    return obj if obj is not None and obj.type == "ARMATURE" else None


# --------------------------------------------------------------------------------------------
# Parsing


def parse_threshold(text, what="threshold"):
    """A threshold field: '' -> None (the default, 25%), 'p%' -> 'p%', else a float."""
    text = str(text).strip()
    if not text:
        return None
    if text.endswith("%"):
        try:
            p = float(text[:-1])
        except ValueError:
            p = -1.0
        if not 0.0 <= p <= 100.0:
            raise ValueError(f"{what} {text!r}: a percentile must be between 0% and 100%")
        return f"{p:g}%"
    try:
        value = float(text)
    except ValueError:
        raise ValueError(
            f"{what} {text!r}: use a percentile such as 25% or a distance such as 1.5"
        ) from None
    if not value >= 0.0:
        raise ValueError(f"{what} {text!r} must not be negative")
    return value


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
# Clips


def clip_name(item):
    """The display name of a clip item (its Action's name or file name)."""
    if item.kind == "ACTION":
        return item.action.name if item.action is not None else ""
    return bpy.path.display_name_from_filepath(item.filepath) if item.filepath else ""


def clip_label(item):
    """The clip's label: its label field, else its name."""
    return item.label.strip() or clip_name(item)


def marker_labels(marks, first, count, default, where="clip"):
    """One label per Motion frame (Blender frames ``first + i``, ``i < count``) from
    ``marks``, (marker name, frame) pairs: a marker labels the frames from its own until the
    next marker (markers past the last frame label none); frames before the first marker get
    ``default``. Names are labels, or ``augmg:<label>``. Raises ValueError (starting with
    ``where``) on a marker without a name and on two labels at one frame."""
    starts = []  # (frame, label), by frame
    for name, frame in sorted(marks, key=lambda m: m[1]):
        label = markers.label_of(name)
        if not label:
            raise ValueError(
                f"{where}: the marker at frame {frame} has no name; name it by the label it "
                "starts (or augmg:<label>)"
            )
        if starts and starts[-1][0] == frame and starts[-1][1] != label:
            raise ValueError(
                f"{where}: markers {starts[-1][1]!r} and {label!r} are both at frame {frame}: "
                "keep one of them"
            )
        starts.append((frame, label))
    out, k, current = [], 0, default
    for i in range(count):
        while k < len(starts) and starts[k][0] <= first + i + 1e-4:
            current = starts[k][1]
            k += 1
        out.append(current)
    return out


def action_labels(item, motion, scene, where):
    """Per-frame labels of Action clip ``item`` (read as ``motion``, not looped) from the
    markers its label source names."""
    action, obj = item.action, item.armature
    first, last = action_io.key_range(obj, action)
    where = f"{where} (Action {action.name!r})"
    if item.label_source == "POSE_MARKERS":
        marks = [(m.name, int(m.frame)) for m in action.pose_markers]
        if not marks:
            raise ValueError(
                f"{where}: the Action has no pose markers; add them in the Action Editor "
                "(Marker > Add Marker with Show Pose Markers on), or use the clip's Label"
            )
        where += ", pose markers"
    else:
        marks = [(m.name, int(m.frame)) for m in scene.timeline_markers]
        marks = [m for m in marks if first <= m[1] <= last and not markers.is_annotation(m[0])]
        if not marks:
            raise ValueError(
                f"{where}: no timeline marker lies within its keyed frames {first:g}..{last:g}"
            )
        where += ", scene markers"
    return marker_labels(marks, first, motion.frame_count, clip_label(item), where)


def _looped_labels(labels, cycles):
    """``labels`` of a clip's frames for the clip looped ``cycles`` times (``Motion.looped``:
    the last frame of each cycle is the first of the next)."""
    period = labels[:-1]
    return period * cycles + labels[-1:]


def load_clip(item, index, scene):
    """(Motion in graph axes (BVH: Y up), looped as the item says; its labels: one for the
    whole clip, or one per frame for an Action clip labelled by markers)."""
    where = f"clip {index + 1}"
    labels = clip_label(item)
    if item.kind == "ACTION":
        if item.action is None:
            raise ValueError(f"{where}: choose an Action")
        obj = item.armature
        if obj is None or obj.type != "ARMATURE":
            raise ValueError(f"{where} ({item.action.name}): choose the armature it animates")
        motion = action_io.action_to_motion(
            obj, item.action, axis_forward=DEFAULT_AXIS_FORWARD, axis_up=DEFAULT_AXIS_UP
        )
    else:
        if not item.filepath:
            raise ValueError(f"{where}: choose a file")
        path = bpy.path.abspath(item.filepath)
        if not os.path.isfile(path):
            raise ValueError(f"{where}: no file {path}")
        if path.lower().endswith(DEEPMIMIC_EXTS):
            motion = action_io._native().load_deepmimic(path)
        else:
            motion = importer.load_motion(path)
    if motion.frame_count < 2:
        raise ValueError(f"{where} ({clip_name(item)}): fewer than 2 frames")
    if item.kind == "ACTION" and item.label_source != "LABEL":
        labels = action_labels(item, motion, scene, where)
    elif not labels:
        raise ValueError(f"{where}: give it a label")
    if item.loop_cycles > 1:
        motion = motion.looped(item.loop_cycles)
        if not isinstance(labels, str):
            labels = _looped_labels(labels, item.loop_cycles)
    return motion, labels


def build_options(settings):
    """Keyword arguments of ``MotionGraph.build`` from the scene settings (raises on bad ones)."""
    pairs = {}
    for k, pair in enumerate(settings.pairs):
        src, dst = pair.source.strip(), pair.target.strip()
        if not src or not dst:
            raise ValueError(f"label pair {k + 1}: give both labels")
        pairs[(src, dst)] = parse_threshold(pair.threshold, f"threshold of {src} -> {dst}")
        if pairs[(src, dst)] is None:
            raise ValueError(f"label pair {src} -> {dst}: give a threshold")
    return {
        "window": int(settings.window),
        "threshold": parse_threshold(settings.threshold),
        "fps": float(settings.fps),
        "pair_thresholds": pairs or None,
    }


def prepare_build(scene):
    """A :class:`BuildJob` for the scene's clips and settings (not started).

    Reads every clip now (Blender data is only read here, on the main thread); raises
    ValueError (or the loaders' errors) on bad input."""
    settings = scene.augmg_graph
    if not len(settings.clips):
        raise ValueError("the clip list is empty: add Actions or mocap files first")
    clips, labels = [], []
    for k, item in enumerate(settings.clips):
        motion, clip_labels = load_clip(item, k, scene)
        clips.append(motion)
        labels.append(clip_labels)
    options = build_options(settings)
    save_path = graphs.file(scene)
    if save_path and not os.path.isdir(os.path.dirname(save_path)):
        raise ValueError(f"graph file {save_path}: its folder does not exist")
    return BuildJob(clips, labels, save_path=save_path, **options)


#: Motion Graph settings shown from a graph's ``summary()``: (setting, summary key).
COUNTS = (
    ("nodes", "nodes"),
    ("edges", "edges"),
    ("transitions", "transitions"),
    ("augmented_count", "augmented"),
    ("components", "components"),
    ("nodes_before", "nodes_before"),
    ("edges_before", "edges_before"),
    ("components_before", "components_before"),
    ("frames", "frames"),
)


def show_counts(settings, summary):
    """Copy the counts of a graph's ``summary()`` into the Motion Graph settings."""
    for name, key in COUNTS:
        setattr(settings, name, int(summary.get(key, 0)))


def refresh_counts(graph):
    """Show ``graph``'s counts in every scene whose graph it is (after its augmented
    transitions changed)."""
    summary = graph.summary()
    for scene in bpy.data.scenes:
        if graphs.in_memory(scene) is graph:
            show_counts(scene.augmg_graph, summary)


def show_graph(scene, graph):
    """Make ``graph`` the scene's: keep it in memory under a new key, copy its summary into
    the scene settings and draw its histogram into the scene's histogram Image."""
    settings = scene.augmg_graph
    summary = graph.summary()
    dropped = [str(x) for x in summary.get("labels_dropped", ())]
    edges, all_counts, minima = graph.histogram()
    threshold = float(summary.get("threshold", float("nan")))
    rgba = histogram_image.render(edges, all_counts, minima, threshold)
    settings.histogram = histogram_image.store_image(rgba, settings.histogram)
    settings.graph_key = graphs.put(graph)
    show_counts(settings, summary)
    settings.threshold_value = threshold if threshold == threshold and threshold < 3e38 else 0.0
    settings.labels = ", ".join(x for x in graph.labels if x not in dropped)
    settings.labels_dropped = ", ".join(dropped)
    return summary


class BuildJob(jobs.Job):
    """``MotionGraph.build`` on prepared clips; ``graph`` is the result. When ``save_path``
    is given the graph is saved there too (a failed save is an error)."""

    section = "graph"
    what = "Motion graph build"
    title = "Building"

    def __init__(self, clips, labels, save_path="", **options):
        super().__init__()
        self.clips, self.labels, self.options, self.save_path = clips, labels, options, save_path
        self.graph = None

    def work(self):
        graph = action_io._native().MotionGraph.build(
            self.clips, self.labels, progress=self.progress, **self.options
        )
        self.check()
        if self.save_path:
            graph.save(self.save_path)
        self.graph = graph

    def finish(self, op, scene):
        summary = show_graph(scene, self.graph)
        scene.augmg_graph.status = f"Built in {self.seconds:.2f} s" + (
            f", saved to {self.save_path}" if self.save_path else ""
        )
        if summary.get("nodes", 0) == 0:
            op.report(
                {"WARNING"},
                "The graph is empty: raise the threshold, loop cyclic clips or add clips",
            )
        else:
            op.report(
                {"INFO"},
                f"Motion graph: {summary['nodes']} nodes, {summary['edges']} edges, "
                f"{summary['transitions']} transitions",
            )
        for note in summary.get("notes", ()):
            op.report({"INFO"}, str(note))
        return {"FINISHED"}


def job_for(scene):
    """The motion graph build running for ``scene`` (None when there is none)."""
    return jobs.running(scene, BuildJob.section)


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
        obj = _active_armature(context)
        if obj is None or obj.animation_data is None or obj.animation_data.action is None:
            cls.poll_message_set("Make an armature with an Action active")
            return False
        return True

    def execute(self, context):
        obj = _active_armature(context)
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
        names = [f.name for f in self.files if f.name]
        if names:
            paths = [os.path.join(self.directory, n) for n in names]
        elif self.filepath:
            paths = [self.filepath]
        else:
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
        self.report({"INFO"}, f"Added {len(paths)} clip(s)")
        return {"FINISHED"}


def _has_active(settings, items, index):
    """True when ``settings.<index>`` points at an item of ``settings.<items>``."""
    return 0 <= getattr(settings, index) < len(getattr(settings, items))


def _remove_active(op, settings, items, index, what):
    """Remove the active item of a list property and keep the index inside the list."""
    if not _has_active(settings, items, index):
        return fail(op, f"no {what} is selected")
    collection = getattr(settings, items)
    collection.remove(getattr(settings, index))
    setattr(settings, index, min(getattr(settings, index), len(collection) - 1))
    return {"FINISHED"}


class AUGMG_OT_graph_clip_remove(bpy.types.Operator):
    """Remove the active clip from the motion graph's clips"""

    bl_idname = "augmg.graph_clip_remove"
    bl_label = "Remove Clip"
    bl_description = "Remove the active clip from the motion graph's clips"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return _has_active(_settings(context), "clips", "clip_index")

    def execute(self, context):
        return _remove_active(self, _settings(context), "clips", "clip_index", "clip")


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


class AUGMG_OT_graph_pair_remove(bpy.types.Operator):
    """Remove the active label pair threshold"""

    bl_idname = "augmg.graph_pair_remove"
    bl_label = "Remove Label Pair Threshold"
    bl_description = "Remove the active label pair threshold"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return _has_active(_settings(context), "pairs", "pair_index")

    def execute(self, context):
        return _remove_active(self, _settings(context), "pairs", "pair_index", "label pair")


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


class AUGMG_OT_graph_build_cancel(jobs.CancelOperator, bpy.types.Operator):
    """Stop the motion graph build running for this scene"""

    bl_idname = "augmg.graph_build_cancel"
    bl_label = "Cancel Build"
    bl_description = "Stop the motion graph build running for this scene (nothing changes)"

    section = BuildJob.section


# --------------------------------------------------------------------------------------------
# Files


class AUGMG_OT_graph_save(bpy.types.Operator, ExportHelper):
    """Save the scene's motion graph to a file (it becomes the scene's graph file)"""

    bl_idname = "augmg.graph_save"
    bl_label = "Save Motion Graph"
    bl_description = (
        "Save the scene's motion graph (clips included) to a file; it becomes the scene's "
        "graph file, so the graph is there again after reopening the .blend"
    )
    bl_options = {"REGISTER", "UNDO"}

    filename_ext = GRAPH_EXT
    filter_glob: StringProperty(default="*" + GRAPH_EXT, options={"HIDDEN"})

    @classmethod
    def poll(cls, context):
        return graphs.in_memory(context.scene) is not None

    def execute(self, context):
        graph = graphs.in_memory(context.scene)
        if graph is None:
            return fail(self, "the scene has no motion graph in memory; build one first")
        if not self.filepath:
            return fail(self, f"choose a file to save the graph to ({GRAPH_EXT})")
        path = os.path.abspath(bpy.path.abspath(self.filepath))
        try:
            graph.save(path)
        except Exception as err:
            return fail(self, err)
        s = _settings(context)
        s.graph_path = self.filepath
        s.status = f"Saved to {path}"
        self.report({"INFO"}, f"Wrote {path}")
        return {"FINISHED"}


class AUGMG_OT_graph_load(bpy.types.Operator, ImportHelper):
    """Load a saved motion graph as the scene's graph"""

    bl_idname = "augmg.graph_load"
    bl_label = "Load Motion Graph"
    bl_description = (
        "Load a motion graph saved by AugMG as the scene's graph (its file becomes the "
        "scene's graph file); shows its counts and histogram"
    )
    bl_options = {"REGISTER", "UNDO"}

    filename_ext = GRAPH_EXT
    filter_glob: StringProperty(default="*" + GRAPH_EXT, options={"HIDDEN"})

    def execute(self, context):
        path = os.path.abspath(bpy.path.abspath(self.filepath))
        if not os.path.isfile(path):
            return fail(self, f"no file {path}")
        try:
            graph = graphs.load_file(path)
            show_graph(context.scene, graph)
        except Exception as err:
            return fail(self, err)
        s = _settings(context)
        s.graph_path = self.filepath
        s.status = f"Loaded {path}"
        self.report({"INFO"}, f"Loaded {path}: {s.nodes} nodes")
        return {"FINISHED"}


class AUGMG_OT_graph_save_histogram(bpy.types.Operator, ExportHelper):
    """Save the motion graph's distance histogram image as a PNG file"""

    bl_idname = "augmg.graph_save_histogram"
    bl_label = "Save Histogram"
    bl_description = "Save the motion graph's distance histogram image as a PNG file"
    bl_options = {"REGISTER"}

    filename_ext = ".png"
    filter_glob: StringProperty(default="*.png", options={"HIDDEN"})

    @classmethod
    def poll(cls, context):
        return _settings(context).histogram is not None

    def execute(self, context):
        image = _settings(context).histogram
        if image is None:
            return fail(self, "there is no histogram image; build a graph first")
        try:
            histogram_image.write_png(self.filepath, histogram_image.image_rgba(image))
        except Exception as err:
            return fail(self, err)
        self.report({"INFO"}, f"Wrote {self.filepath}")
        return {"FINISHED"}


# --------------------------------------------------------------------------------------------
# Walk


def check_labels(graph, labels):
    """Raise ValueError naming labels the graph lacks or lost in pruning."""
    summary = graph.summary()
    dropped = set(map(str, summary.get("labels_dropped", ())))
    known = [x for x in graph.labels if x not in dropped]
    for label in labels:
        if label in dropped:
            raise ValueError(
                f"label {label!r} was pruned from the graph (too few transitions to and from "
                f"it): raise the threshold, add a label pair threshold or loop its clips; "
                f"the graph has {', '.join(known) or 'no labels'}"
            )
        if label not in graph.labels:
            raise ValueError(
                f"unknown label {label!r}; the graph has {', '.join(known) or 'no labels'}"
            )


def _collapse(labels):
    out = []
    for x in labels:
        if not out or out[-1] != x:
            out.append(x)
    return out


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

    sequence: StringProperty(
        name="Sequence",
        description="Labels and their durations in seconds, e.g. walk:2, run:2, jump:1.5",
    )
    seed: IntProperty(name="Seed", description="Seed of the walk's random choices", min=0)
    foot_lock: BoolProperty(
        name="Foot Lock",
        description="Keep feet planted on blended frames (two-bone IK on the legs)",
        default=True,
    )
    augmented: EnumProperty(
        name="Augmented",
        items=AUGMENTED_USE,
        default="COST",
        description="How the walk uses accepted augmented transitions (Augment section)",
    )
    frame_start: IntProperty(
        name="Start Frame", description="Frame of the walk's first frame", default=1
    )
    use_fps_scale: BoolProperty(
        name="Scale FPS",
        description="Resample the walk to the scene's frame rate (keeps its real speed)",
        default=False,
    )
    update_scene_fps: BoolProperty(
        name="Update Scene FPS",
        description="Set the scene's frame rate to the graph's (then no resampling is needed)",
        default=False,
    )
    update_scene_duration: BoolProperty(
        name="Update Scene Duration",
        description="Extend the scene's end frame to the walk's last frame (never shortens)",
        default=False,
    )

    @classmethod
    def poll(cls, context):
        if _active_armature(context) is None:
            cls.poll_message_set("Make an armature active")
            return False
        if not graphs.available(context.scene):
            cls.poll_message_set("Build or load a motion graph first")
            return False
        return True

    def execute(self, context):
        obj = _active_armature(context)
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

        name = "Walk " + "-".join(_collapse(labels))
        try:
            action, motion = write_walk(
                scene,
                obj,
                walk,
                name,
                frame_start=self.frame_start,
                use_fps_scale=self.use_fps_scale,
                update_scene_fps=self.update_scene_fps,
                update_scene_duration=self.update_scene_duration,
            )
        except Exception as err:
            return fail(self, err)
        action["augmg_walk_sequence"] = self.sequence
        action["augmg_walk_seed"] = int(self.seed)
        got = [seg[0] for seg in walk.segments]
        if got != _collapse(labels):
            self.report({"WARNING"}, f"The walk plays {', '.join(got)}")
        self.report(
            {"INFO"},
            f"New action {action.name!r} on {obj.name!r}: {motion.frame_count} frames, "
            f"{len(walk.segments)} segments, cost {walk.cost:.3g}",
        )
        return {"FINISHED"}

    @staticmethod
    def _restore(obj, had_adt, action, slot):
        if not had_adt:
            obj.animation_data_clear()
            return
        adt = obj.animation_data
        if adt is None:
            return
        adt.action = action
        if action is not None and slot is not None:
            adt.action_slot = slot


def write_walk(
    scene,
    obj,
    walk,
    name,
    frame_start=1,
    use_fps_scale=False,
    update_scene_fps=False,
    update_scene_duration=False,
):
    """Write ``walk`` (an ``augmg.Walk``) onto armature ``obj`` as a new Action with a
    timeline marker per segment, (the Walk operator's and the Style section's writer).

    Returns (Action, motion written); on failure the armature, the Actions and the markers
    are as before and the error propagates."""
    motion = walk.motion
    graph_fps = float(motion.fps)
    time_scale = 1.0
    new_fps = None
    if update_scene_fps:
        new_fps = graph_fps
    elif use_fps_scale and not importer.same_fps(graph_fps, importer.scene_fps(scene)):
        fps = importer.scene_fps(scene)
        motion = motion.resample(fps)
        time_scale = fps / graph_fps

    restore = AUGMG_OT_graph_walk._restore
    adt = obj.animation_data
    had_adt = adt is not None
    old_action = adt.action if adt is not None else None
    old_slot = adt.action_slot if adt is not None else None
    try:
        action = action_io.apply_motion(
            obj,
            motion,
            frame_start=frame_start,
            name=name,
            axis_forward=DEFAULT_AXIS_FORWARD,
            axis_up=DEFAULT_AXIS_UP,
        )
    except BaseException:
        restore(obj, had_adt, old_action, old_slot)
        raise
    try:
        markers.add_markers(scene, markers.segment_frames(walk.segments, frame_start, time_scale))
    except BaseException:  # add_markers removed its own markers
        restore(obj, had_adt, old_action, old_slot)
        bpy.data.actions.remove(action)
        raise

    if old_action is not None and old_action.users == 0 and not old_action.use_fake_user:
        old_action.use_fake_user = True  # keep the replaced Action in the file
    if new_fps is not None:
        importer.set_scene_fps(scene, new_fps)
    if update_scene_duration:
        last = frame_start + int(motion.frame_count) - 1
        if scene.frame_end < last:
            scene.frame_end = last
    return action, motion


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
    AUGMG_OT_graph_walk,
)
