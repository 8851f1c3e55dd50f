"""Style operators: learn a behaviour model (``augmg.BehaviourModel``) from the action labels
the timeline's markers give, generate new behaviour with it and play it through the scene's
motion graph onto the active armature (a new Action with a timeline marker per segment, as
the Motion Graph section's Walk writes it), and save or load the model.

Learning and generating run in a background thread (Esc or Cancel stops them), or
synchronously in background mode and from scripts (DESIGN.md §5). Blender data is read
before the thread starts and written after it ends, on the main thread, and only a finished,
uncancelled run changes the scene.

Markers: a marker named ``augmg:<action>`` (what the Reference Video section writes) or named
by its action starts a segment of that action; the next marker ends it, the scene's end frame
ends the last one. Frames before the first marker, and outside the scene's frame range, are
not labelled.
"""

import json
import os

import bpy
from bpy.props import BoolProperty, FloatProperty, IntProperty, StringProperty
from bpy_extras.io_utils import ExportHelper, ImportHelper

from . import importer, jobs, markers, style_props
from .graph_ops import _active_armature, _collapse, check_labels, write_walk
from .jobs import fail
from .store import graphs

#: File name extension of saved behaviour models (versioned JSON; any name loads).
MODEL_EXT = ".json"


def _native():
    import augmg

    return augmg


def _settings(context):
    return context.scene.augmg_style


# --------------------------------------------------------------------------------------------
# Labels from the timeline


def action_markers(scene, source="AUTO"):
    """(action, frame) of the markers that name actions, by frame.

    ``source``: 'AUGMG' takes the ``augmg:<action>`` markers, 'PLAIN' every other named
    marker, 'AUTO' the former when there are any, else the latter."""
    prefix = style_props.MARKER_PREFIX
    tagged, plain = [], []
    for m in scene.timeline_markers:
        name = m.name.strip()
        if markers.is_annotation(name):
            continue
        if name.startswith(prefix):
            action = name[len(prefix) :].strip()
            if action:
                tagged.append((action, int(m.frame)))
        elif name:
            plain.append((name, int(m.frame)))
    chosen = {"AUGMG": tagged, "PLAIN": plain}.get(source, tagged or plain)
    return sorted(chosen, key=lambda item: item[1])


def marked_segments(scene, source="AUTO"):
    """(action, first frame, end frame exclusive) of the marked segments inside the scene's
    frame range, neighbours of one action merged. Raises ValueError when the markers do not
    give at least two actions."""
    prefix = style_props.MARKER_PREFIX
    marks = action_markers(scene, source)
    if not marks:
        what = {
            "AUGMG": f"markers named '{prefix}<action>'",
            "PLAIN": f"markers named by action (other than '{prefix}' ones)",
        }.get(source, "action markers")
        raise ValueError(
            f"the timeline has no {what}: add a marker named by its action (e.g. walk, or "
            f"{prefix}walk) at the frame where each action starts"
        )
    for (a, fa), (b, fb) in zip(marks, marks[1:], strict=False):
        if fa == fb and a != b:
            raise ValueError(f"markers {a!r} and {b!r} are both at frame {fa}: keep one of them")
    first, last = int(scene.frame_start), int(scene.frame_end)
    segs = []
    for k, (action, frame) in enumerate(marks):
        end = marks[k + 1][1] if k + 1 < len(marks) else last + 1
        start, end = max(frame, first), min(end, last + 1)
        if end <= start:
            continue
        if segs and segs[-1][0] == action:
            segs[-1] = (action, segs[-1][1], end)
        else:
            segs.append((action, start, end))
    if not segs:
        raise ValueError(
            f"no action marker lies within the scene's frame range {first}..{last}: move the "
            "markers or the range"
        )
    actions = sorted({a for a, _, _ in segs})
    if len(actions) < 2:
        raise ValueError(
            f"the markers name only one action ({actions[0]!r}): a style needs at least two "
            "actions, each marked where it starts"
        )
    return segs


def segment_labels(segments):
    """One action name per frame of ``marked_segments`` output."""
    return [action for action, start, end in segments for _ in range(end - start)]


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


# --------------------------------------------------------------------------------------------
# Jobs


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


class _JobOperator(jobs.JobOperator):
    section = StyleJob.section
    busy_message = "A style job is running for this scene"


# --------------------------------------------------------------------------------------------
# Learn


def prepare_learn(scene, source=None, confusion_path=None):
    """A :class:`StyleJob` fitting a behaviour model to the scene's marked actions (not
    started); raises ValueError on bad input."""
    s = scene.augmg_style
    source = s.marker_source if source is None else source
    confusion_path = s.confusion_path if confusion_path is None else confusion_path
    segs = marked_segments(scene, source)
    labels = segment_labels(segs)
    confusion = load_confusion(confusion_path) if confusion_path.strip() else None
    fps = importer.scene_fps(scene)
    min_seconds, max_seconds = float(s.min_seconds), float(s.max_seconds)

    def compute():
        return _native().BehaviourModel.fit(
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
    style_props.store_model(s, model)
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


class AUGMG_OT_style_learn(_JobOperator, bpy.types.Operator):
    """Learn the style (a behaviour model) from the actions the timeline's markers label"""

    bl_idname = "augmg.style_learn"
    bl_label = "Learn Style"
    bl_description = (
        "Learn which action follows which, and for how long, from the timeline's markers "
        "(each named by its action, or augmg:<action>, where the action starts; the scene's "
        "end frame ends the last); in the background, Esc or Cancel stops it"
    )

    def prepare(self, context):
        return prepare_learn(context.scene)


# --------------------------------------------------------------------------------------------
# Generate


def plan_text(plan, fps):
    """'walk:1.5, run:2' of sampled [(action, frames)] at ``fps`` (the Walk's sequence)."""
    return ", ".join(f"{action}:{frames / fps:.6g}" for action, frames in plan)


def prepare_generate(context, start, seconds, seed, **options):
    """A :class:`StyleJob` walking the motion graph through behaviour sampled from the scene's
    style (not started); raises ValueError on bad input. ``options``: ``write_walk``'s."""
    obj = _active_armature(context)
    if obj is None:
        raise ValueError("make the target armature the active object")
    scene = context.scene
    model = style_props.model_of(scene.augmg_style)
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
    action, motion = write_walk(scene, obj, walk, name, **info["options"])
    action["augmg_walk_sequence"] = info["sequence"]
    action["augmg_walk_seed"] = info["seed"]
    action["augmg_style_start"] = info["start"]
    action["augmg_style_seconds"] = info["seconds"]
    wanted = [action for action, _ in info["plan"]]
    got = [seg[0] for seg in walk.segments]
    if got != _collapse(wanted):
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


class AUGMG_OT_style_generate(_JobOperator, bpy.types.Operator):
    """Generate behaviour in the learned style onto the active armature as a new Action"""

    bl_idname = "augmg.style_generate"
    bl_label = "Generate Style"
    bl_description = (
        "Sample a sequence of actions from the style, play it through the motion graph and "
        "write it onto the active armature as a new Action (existing Actions are not "
        "changed), with a timeline marker at the start of every segment; in the background, "
        "Esc or Cancel stops it"
    )

    seconds: FloatProperty(
        name="Length",
        description="Seconds of behaviour to generate",
        default=20.0,
        min=0.1,
        max=36000.0,
        unit="TIME_ABSOLUTE",
    )
    start: StringProperty(
        name="Start Action",
        description="The first action (empty: drawn from the style's start probabilities)",
    )
    seed: IntProperty(
        name="Seed", description="Seed of the sampled actions and of the walk's choices", min=0
    )
    frame_start: IntProperty(
        name="Start Frame", description="Frame of the generated motion's first frame", default=1
    )
    use_fps_scale: BoolProperty(
        name="Scale FPS",
        description="Resample the motion to the scene's frame rate (keeps its real speed)",
        default=False,
    )
    update_scene_fps: BoolProperty(
        name="Update Scene FPS",
        description="Set the scene's frame rate to the graph's (then no resampling is needed)",
        default=False,
    )
    update_scene_duration: BoolProperty(
        name="Update Scene Duration",
        description="Extend the scene's end frame to the motion's last frame (never shortens)",
        default=False,
    )

    @classmethod
    def poll(cls, context):
        if not cls.idle(context):
            return False
        if _active_armature(context) is None:
            cls.poll_message_set("Make an armature active")
            return False
        if not _settings(context).model_json:
            cls.poll_message_set("Learn or load a style first")
            return False
        if not graphs.available(context.scene):
            cls.poll_message_set("Build or load a motion graph first")
            return False
        return True

    def prepare(self, context):
        return prepare_generate(
            context,
            self.start,
            self.seconds,
            self.seed,
            frame_start=self.frame_start,
            use_fps_scale=self.use_fps_scale,
            update_scene_fps=self.update_scene_fps,
            update_scene_duration=self.update_scene_duration,
        )


class AUGMG_OT_style_cancel(jobs.CancelOperator, bpy.types.Operator):
    """Stop the style learning or generation running for this scene"""

    bl_idname = "augmg.style_cancel"
    bl_label = "Cancel"
    bl_description = (
        "Stop the style learning or generation running for this scene (nothing changes)"
    )

    section = StyleJob.section


# --------------------------------------------------------------------------------------------
# Files


class AUGMG_OT_style_save(bpy.types.Operator, ExportHelper):
    """Save the scene's style (behaviour model) to a JSON file"""

    bl_idname = "augmg.style_save"
    bl_label = "Save Style"
    bl_description = "Save the scene's style (its behaviour model) to a versioned JSON file"
    bl_options = {"REGISTER"}

    filename_ext = MODEL_EXT
    filter_glob: StringProperty(default="*" + MODEL_EXT, options={"HIDDEN"})

    @classmethod
    def poll(cls, context):
        return bool(_settings(context).model_json)

    def execute(self, context):
        try:
            model = style_props.model_of(_settings(context))
            if model is None:
                raise ValueError("the scene has no style; learn or load one first")
            model.save(self.filepath)
        except Exception as err:
            return fail(self, err)
        self.report({"INFO"}, f"Wrote {self.filepath}")
        return {"FINISHED"}


class AUGMG_OT_style_load(bpy.types.Operator, ImportHelper):
    """Load a saved style (behaviour model) as the scene's style"""

    bl_idname = "augmg.style_load"
    bl_label = "Load Style"
    bl_description = "Load a style (behaviour model) saved by AugMG as the scene's style"
    bl_options = {"REGISTER", "UNDO"}

    filename_ext = MODEL_EXT
    filter_glob: StringProperty(default="*" + MODEL_EXT, options={"HIDDEN"})

    @classmethod
    def poll(cls, context):
        return job_for(context.scene) is None

    def execute(self, context):
        path = os.path.abspath(bpy.path.abspath(self.filepath))
        if not os.path.isfile(path):
            return fail(self, f"no file {path}")
        try:
            model = _native().BehaviourModel.load(path)
        except Exception as err:
            return fail(self, f"{path}: {err}")
        s = _settings(context)
        style_props.store_model(s, model)
        s.segments = s.frames = 0
        s.status = f"Loaded {path}"
        self.report({"INFO"}, f"Loaded {path}: {len(model.labels)} actions")
        return {"FINISHED"}


classes = (
    AUGMG_OT_style_learn,
    AUGMG_OT_style_generate,
    AUGMG_OT_style_cancel,
    AUGMG_OT_style_save,
    AUGMG_OT_style_load,
)
