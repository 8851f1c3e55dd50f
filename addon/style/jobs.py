"""Style jobs: learning a behaviour model (``augmg.BehaviourModel``) from the action labels
the timeline's markers give, and generating new behaviour with it played through the scene's
motion graph onto the active armature (a new Action with a timeline marker per segment, as the
Motion Graph section's Walk writes it).

Learning and generating run in a background thread (Esc or Cancel stops them), or
synchronously in background mode and from scripts (docs/docs/DESIGN.md §5). Blender data is read
before the thread starts and written after it ends, on the main thread, and only a finished,
uncancelled run changes the scene.

Markers: a marker named ``augmg:<action>`` (what the Reference Video section writes) or named
by its action starts a segment of that action; the next marker ends it, the scene's end frame
ends the last one (:func:`common.markers.marked_segments`). Frames before the first marker,
and outside the scene's frame range, are not labelled.
"""

import json
import os

import bpy

from ..common import actions, jobs, native
from ..common.armature import active_armature
from ..common.graphs import check_labels
from ..common.markers import collapse_runs, marked_segments, segment_labels
from ..common.scene import scene_fps
from ..common.store import graphs
from . import props


def load_confusion(path):
    """A confusion matrix JSON file ``{true action: {observed label: probability}}``."""
    path = os.path.abspath(bpy.path.abspath(path))
    if not os.path.isfile(path):
        raise ValueError(f"no confusion file {path}")
    shape = "write it as {true action: {observed label: probability}}"
    try:
        with open(path, encoding="utf-8") as f:
            data = json.load(f)
    except (UnicodeDecodeError, json.JSONDecodeError) as err:
        raise ValueError(f"confusion file {path} is not JSON ({err}): {shape}") from None
    if not isinstance(data, dict) or not data:
        raise ValueError(f"confusion file {path}: {shape}")
    out = {}
    for true, row in data.items():
        if not isinstance(row, dict) or not row:
            raise ValueError(
                f"confusion file {path}: the row of {true!r} is not an object; {shape}"
            )
        for seen, p in row.items():
            if isinstance(p, bool) or not isinstance(p, int | float):
                raise ValueError(
                    f"confusion file {path}: {true!r} -> {seen!r} is {p!r}, not a number"
                )
        out[str(true)] = {str(seen): float(p) for seen, p in row.items()}
    return out


class StyleJob(jobs.Job):
    """``compute()`` on data read from the scene (no bpy data); ``result`` is what it returns
    and ``apply(op, scene, job)`` puts it in the scene on the main thread."""

    section = "style"

    def __init__(self, what, compute, apply, **info):
        super().__init__()
        self.what = self.title = what
        self.info = info
        self._compute, self._apply = compute, apply
        self.result = None

    def work(self):
        self.result = self._compute()

    def finish(self, op, scene):
        return self._apply(op, scene, self)


def job_for(scene):
    """The style job running for ``scene`` (None when there is none)."""
    return jobs.running(scene, StyleJob.section)


def prepare_learn(scene, source=None, confusion_path=None):
    """A :class:`StyleJob` fitting a behaviour model to the scene's marked actions (not
    started); raises ValueError on bad input."""
    s = scene.augmg_style
    source = s.marker_source if source is None else source
    confusion_path = s.confusion_path if confusion_path is None else confusion_path
    segs = marked_segments(scene, source)
    labels = segment_labels(segs)
    confusion = load_confusion(confusion_path) if confusion_path.strip() else None
    fps = scene_fps(scene)
    min_seconds, max_seconds = float(s.min_seconds), float(s.max_seconds)

    def compute():
        return native.augmg().BehaviourModel.fit(
            [labels], confusion, fps=fps, min_seconds=min_seconds, max_seconds=max_seconds
        )

    return StyleJob(
        "Style learning",
        compute,
        finish_learn,
        segments=len(segs),
        frames=len(labels),
        fps=fps,
        confusion=confusion_path if confusion else "",
    )


def finish_learn(op, scene, job):
    model = job.result
    s = scene.augmg_style
    props.store_model(s, model)
    s.segments, s.frames = job.info["segments"], job.info["frames"]
    kind = f"confusion {os.path.basename(job.info['confusion'])}" if job.info["confusion"] else ""
    s.status = (
        f"Learned from {s.segments} segments, {s.frames} frames at {job.info['fps']:g} fps"
        + (f", {kind}, {model.iterations} EM iterations" if kind else "")
        + f" in {job.seconds:.2f} s"
    )
    op.report(
        {"INFO"}, f"Style: {len(model.labels)} actions ({', '.join(model.labels)}); {s.status}"
    )
    if not model.plain and not model.converged:
        op.report({"WARNING"}, f"EM stopped after {model.iterations} iterations unconverged")
    return {"FINISHED"}


def plan_text(plan, fps):
    """'walk:1.5, run:2' of sampled [(action, frames)] at ``fps`` (the Walk's sequence)."""
    return ", ".join(f"{action}:{frames / fps:.6g}" for action, frames in plan)


def prepare_generate(context, start, seconds, seed, **options):
    """A :class:`StyleJob` walking the motion graph through behaviour sampled from the scene's
    style (not started); raises ValueError on bad input. ``options``: those of
    ``common.actions.writing``."""
    obj = active_armature(context)
    if obj is None:
        raise ValueError("make the target armature the active object")
    scene = context.scene
    model = props.model_of(scene.augmg_style)
    if model is None:
        raise ValueError("the scene has no style yet: learn one from the markers or load one")
    start = str(start).strip()
    if start and start not in model.labels:
        raise ValueError(f"unknown start action {start!r}; the style has {', '.join(model.labels)}")
    if not seconds > 0:
        raise ValueError("the length must be a positive number of seconds")
    graph = graphs.get(scene)
    if graph is None:
        raise ValueError(
            "the scene has no motion graph: build or load one in the Motion Graph section"
        )
    plan = model.sample(start or None, float(seconds), int(seed))
    labels = [action for action, _ in plan]
    durations = [frames / model.fps for _, frames in plan]
    try:
        check_labels(graph, sorted(set(labels)))
    except ValueError as err:
        raise ValueError(f"the style's actions must be motion graph labels: {err}") from None

    def compute():
        return graph.walk_detailed(labels, durations, seed=int(seed))

    return StyleJob(
        "Style generation",
        compute,
        finish_generate,
        armature=obj.session_uid,
        plan=plan,
        sequence=plan_text(plan, model.fps),
        start=start,
        seconds=float(seconds),
        seed=int(seed),
        options=options,
    )


def finish_generate(op, scene, job):
    info = job.info
    obj = next((o for o in bpy.data.objects if o.session_uid == info["armature"]), None)
    if obj is None or obj.type != "ARMATURE":
        raise ValueError("the armature was removed while the style was generated")
    walk = job.result
    name = f"Style {info['seconds']:g}s seed {info['seed']}"
    with actions.writing(scene, obj, **info["options"]) as writer:
        action, motion = writer.write(walk.motion, name, walk.segments)
    action["augmg_walk_sequence"] = info["sequence"]
    action["augmg_walk_seed"] = info["seed"]
    action["augmg_style_start"] = info["start"]
    action["augmg_style_seconds"] = info["seconds"]
    wanted = [action for action, _ in info["plan"]]
    got = [seg[0] for seg in walk.segments]
    if got != collapse_runs(wanted):
        op.report(
            {"WARNING"},
            f"The walk plays {len(got)} segments for the {len(wanted)} sampled: the graph "
            "has no good transition for some (raise its threshold or add clips)",
        )
    op.report(
        {"INFO"},
        f"New action {action.name!r} on {obj.name!r}: {motion.frame_count} frames, "
        f"{len(walk.segments)} segments, cost {walk.cost:.3g}",
    )
    return {"FINISHED"}
