"""Building the motion graph: the clips read from the scene (main thread), the build in a
job, and showing the built graph in the scene.

Labels: a clip has one label, or an Action clip takes one per frame from markers (its pose
markers, or the scene's timeline markers over its keyed frames), each named by its label or
``augmg:<label>``: a marker labels the frames from its own until the next one, frames before
the first have the clip's label. Labels are per Action frame; the build resamples them with
the clip to the graph's frame rate.

Axes: the graph works in BVH axes (Y up, -Z forward). Action clips are read back into those
axes with the armature's scale, and walks are written with them, as the importer does.
"""

import os

import bpy

from ..common import actions, jobs, markers, native
from ..common.graphs import show_counts
from ..common.images import store_image
from ..common.native import load_motion
from ..common.space import DEFAULT_AXIS_FORWARD, DEFAULT_AXIS_UP
from ..common.store import graphs
from . import histogram

DEEPMIMIC_EXTS = (".txt", ".json")


def parse_threshold(text, what="threshold"):
    """A threshold field: '' -> None (the default, 25%), 'p%' -> 'p%', 'p%h' -> 'p%h' (of
    the height), else a float."""
    text = str(text).strip()
    if not text:
        return None
    for suffix, kind in (("%h", "a percentage of the height"), ("%", "a percentile")):
        if text.endswith(suffix):
            try:
                p = float(text[: -len(suffix)])
            except ValueError:
                p = -1.0
            if not 0.0 <= p <= 100.0:
                raise ValueError(
                    f"{what} {text!r}: {kind} must be between 0{suffix} and 100{suffix}"
                )
            return f"{p:g}{suffix}"
    try:
        value = float(text)
    except ValueError:
        raise ValueError(
            f"{what} {text!r}: use a percentile such as 25%, a percentage of the height such "
            "as 4%h or a distance such as 1.5"
        ) from None
    if not value >= 0.0:
        raise ValueError(f"{what} {text!r} must not be negative")
    return value


def clip_name(item):
    """The display name of a clip item (its Action's name or file name)."""
    if item.kind == "ACTION":
        return item.action.name if item.action is not None else ""
    return bpy.path.display_name_from_filepath(item.filepath) if item.filepath else ""


def clip_label(item):
    """The clip's label: its label field, else its name."""
    return item.label.strip() or clip_name(item)


def action_labels(item, motion, scene, where):
    """Per-frame labels of Action clip ``item`` (read as ``motion``, not looped) from the
    markers its label source names."""
    action, obj = item.action, item.armature
    first, last = actions.key_range(obj, action)
    where = f"{where} (Action {action.name!r})"
    if item.label_source == "POSE_MARKERS":
        marks = markers.named_frames(action.pose_markers)
        if not marks:
            raise ValueError(
                f"{where}: the Action has no pose markers; add them in the Action Editor "
                "(Marker > Add Marker with Show Pose Markers on), or use the clip's Label"
            )
        where += ", pose markers"
    else:
        marks = markers.timeline_labels_between(scene, first, last)
        if not marks:
            raise ValueError(
                f"{where}: no timeline marker lies within its keyed frames {first:g}..{last:g}"
            )
        where += ", scene markers"
    return markers.marker_labels(marks, first, motion.frame_count, clip_label(item), where)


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
        motion = actions.action_to_motion(
            obj, item.action, axis_forward=DEFAULT_AXIS_FORWARD, axis_up=DEFAULT_AXIS_UP
        )
    else:
        if not item.filepath:
            raise ValueError(f"{where}: choose a file")
        path = bpy.path.abspath(item.filepath)
        if not os.path.isfile(path):
            raise ValueError(f"{where}: no file {path}")
        if path.lower().endswith(DEEPMIMIC_EXTS):
            motion = native.augmg().load_deepmimic(path)
        else:
            motion = load_motion(path)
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
    threshold = parse_threshold(settings.threshold)
    candidates = settings.candidates.lower()
    if candidates == "nearest":
        percentiles = [t for t in (threshold, *pairs.values()) if str(t).endswith("%")]
        if threshold is None or percentiles:
            raise ValueError(
                "Nearest Windows needs a distance or height threshold such as 4%h, not a "
                f"percentile ({threshold or 'the default 25%'})"
            )
    return {
        "window": int(settings.window),
        "threshold": threshold,
        "fps": float(settings.fps),
        "pair_thresholds": pairs or None,
        "candidates": candidates,
        "per_window": int(settings.per_window) or None,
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


def show_graph(scene, graph):
    """Make ``graph`` the scene's: keep it in memory under a new key, copy its summary into
    the scene settings and draw its histogram into the scene's histogram Image."""
    settings = scene.augmg_graph
    summary = graph.summary()
    dropped = [str(x) for x in summary.get("labels_dropped", ())]
    edges, all_counts, minima = graph.histogram()
    threshold = float(summary.get("threshold", float("nan")))
    rgba = histogram.render(edges, all_counts, minima, threshold)
    settings.histogram = store_image(rgba, settings.histogram, histogram.IMAGE_NAME)
    settings.graph_key = graphs.put(graph)
    show_counts(settings, summary)
    settings.threshold_value = threshold if threshold == threshold and threshold < 3e38 else 0.0
    height = float(summary.get("threshold_height", 0.0))
    settings.threshold_height = 100.0 * height if height == height and height < 3e38 else 0.0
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
        graph = native.augmg().MotionGraph.build(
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
