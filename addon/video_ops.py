"""Reference video operators: the clip list, action labels as timeline markers, training the
action recogniser and recognising a clip (in a background thread with progress and cancel, or
synchronously in background mode and from scripts), and saving/loading the model.

Labels: every timeline marker of the scene starts a segment of the action it is named after,
and the next marker ends it; a marker named ``-`` only ends one; frames before the first
marker are unlabelled. Markers named ``augmg:<action>`` are this section's own: Recognise puts
them at the start of every recognised segment (replacing those it put over the same clip
before) and they never count as labels. A clip's frames are placed on the timeline by its
Start Frame, and either by time (the scene's and the clip's frame rates) or one scene frame
per clip frame (``frame_mapping``); the recogniser decodes clips at its own rate and size
(``augmg.load_video`` defaults, 160x120 at 20 fps) and each of its frames takes the label of
the scene frame showing the same source frame.

The trained model lives in :data:`store.recognisers` (not bpy data): the scene's settings hold
a key into it (a fresh one per training), so undo brings the key, and with it the model, back;
after reopening a .blend the model comes from the scene's model file.
"""

import math
import os
from bisect import bisect_right
from dataclasses import dataclass

import bpy
from bpy.props import CollectionProperty, StringProperty
from bpy_extras.io_utils import ExportHelper, ImportHelper

from . import importer, jobs, markers
from .jobs import fail
from .store import recognisers

#: Name prefix of the markers Recognise makes (they are never labels).
PREFIX = "augmg:"
#: Marker names that end a segment without starting another.
END_NAMES = ("", "-")
#: File name extension of saved models (any name works for loading).
MODEL_EXT = ".augmgrec"
MOVIE_GLOB = (
    "*.mp4;*.m4v;*.mov;*.avi;*.mkv;*.webm;*.mpg;*.mpeg;*.ogv;*.ogg;*.dv;*.flv;*.wmv;"
    "*.png;*.jpg;*.jpeg;*.tif;*.tiff;*.exr;*.bmp"
)
_EPS = 1e-6


def _native():
    import augmg

    return augmg


def _settings(context):
    return context.scene.augmg_video


# --------------------------------------------------------------------------------------------
# Frames and labels (no bpy data below this line until the operators)


@dataclass(frozen=True)
class ClipTiming:
    """Where a clip's footage frames fall on the scene's timeline."""

    start: int  # scene frame showing clip frame 1 (the clip's Start Frame)
    offset: int  # the clip's Frame Offset: footage frame shown at the start frame
    clip_fps: float
    scene_fps: float
    mapping: str  # "TIME" or "CLIP" (see video_props.FRAME_MAPPINGS)
    duration: int  # footage frames

    def scene_frame(self, j):
        """The (fractional) scene frame showing footage frame ``j`` (0-based)."""
        if self.mapping == "CLIP":
            return float(self.start + j - self.offset)
        return self.start + (j - self.offset) * self.scene_fps / self.clip_fps

    def scene_frame_int(self, j):
        """The scene frame showing footage frame ``j``: its whole part, so a marker there is at
        or before the footage frame (and after the footage frame before it)."""
        return int(math.floor(self.scene_frame(j) + _EPS))

    @property
    def first(self):
        """First scene frame of the footage."""
        return self.scene_frame_int(0)

    @property
    def last(self):
        """Last scene frame of the footage."""
        return self.scene_frame_int(max(self.duration - 1, 0))


def is_recognised(name):
    """True for the markers Recognise made (not the annotations, such as transition frames)."""
    return name.startswith(PREFIX) and not markers.is_annotation(name)


def label_markers(scene):
    """(frame, name) of the scene's label markers (all but Recognise's and annotations)."""
    return sorted(
        (int(m.frame), m.name.strip())
        for m in scene.timeline_markers
        if not is_recognised(m.name) and not markers.is_annotation(m.name)
    )


def _frames(marks):
    return [f for f, _ in marks]


def label_at(marks, frame, frames=None):
    """The action at (fractional) scene ``frame``: the last marker at or before it (None
    before the first one or after an end marker)."""
    frames = _frames(marks) if frames is None else frames
    k = bisect_right(frames, frame + _EPS) - 1
    if k < 0:
        return None
    name = marks[k][1]
    return None if name in END_NAMES else name


def frame_labels(marks, timing, source_indices):
    """The label of every decoded frame, from the footage frame it shows."""
    frames = _frames(marks)
    return [label_at(marks, timing.scene_frame(int(j)), frames) for j in source_indices]


def marked_frames(marks, timing):
    """{action: scene frames of the clip it covers} (end markers and gaps left out)."""
    first, last = timing.first, timing.last
    out = {}
    for k, (frame, name) in enumerate(marks):
        if name in END_NAMES:
            continue
        stop = marks[k + 1][0] - 1 if k + 1 < len(marks) else last
        n = min(stop, last) - max(frame, first) + 1
        if n > 0:
            out[name] = out.get(name, 0) + n
    return out


def segment_markers(segments, timing, source_indices):
    """(``augmg:<action>``, scene frame) at the start of every recognised segment (when two
    starts fall on one scene frame the later segment keeps it)."""
    out = []
    for seg in segments:
        frame = timing.scene_frame_int(int(source_indices[int(seg["start"])]))
        name = PREFIX + str(seg["label"])
        if out and out[-1][1] == frame:
            out[-1] = (name, frame)
        else:
            out.append((name, frame))
    return out


def agreement(predicted, truth):
    """(fraction of labelled frames where ``predicted`` matches ``truth``, labelled frames)."""
    pairs = [(p, t) for p, t in zip(predicted, truth, strict=False) if t is not None]
    if not pairs:
        return -1.0, 0
    return sum(p == t for p, t in pairs) / len(pairs), len(pairs)


# --------------------------------------------------------------------------------------------
# Clips


def clip_file(clip):
    """What the decoder reads for ``clip``: its movie file, or the folder of its images."""
    path = os.path.abspath(bpy.path.abspath(clip.filepath, library=clip.library))
    if clip.source == "SEQUENCE":
        return os.path.dirname(path)
    return path


def clip_timing(clip, scene, mapping):
    return ClipTiming(
        start=int(clip.frame_start),
        offset=int(clip.frame_offset),
        clip_fps=float(clip.fps),
        scene_fps=float(importer.scene_fps(scene)),
        mapping=mapping,
        duration=int(clip.frame_duration),
    )


@dataclass(frozen=True)
class ClipInput:
    """What a job needs of one clip, read from Blender on the main thread."""

    name: str
    path: str
    sequence_fps: float
    timing: ClipTiming
    marks: tuple


def read_clip(clip, scene, mapping, where="clip"):
    """A :class:`ClipInput` of ``clip``; raises ValueError when it cannot be read."""
    if clip is None:
        raise ValueError(f"{where}: choose a movie clip")
    path = clip_file(clip)
    if not clip.filepath or not os.path.exists(path):
        raise ValueError(f"clip {clip.name!r}: no file {path}")
    if clip.frame_duration < 1 or not clip.fps > 0:
        raise ValueError(f"clip {clip.name!r}: Blender cannot read {path} as a video")
    timing = clip_timing(clip, scene, mapping)
    return ClipInput(clip.name, path, float(clip.fps), timing, tuple(label_markers(scene)))


def _describe(counts):
    return ", ".join(f"{k} {v}" for k, v in sorted(counts.items()))


# --------------------------------------------------------------------------------------------
# Jobs (no bpy data)


def _decode(clip, size=(160, 120), fps=20.0):
    return _native().load_video(
        clip.path, size=tuple(size), fps=float(fps), gray=True, sequence_fps=clip.sequence_fps
    )


class _Job(jobs.Job):
    """A reference video job. Decoding and prediction cannot stop part way, so a cancel gives
    the scene back at once and the thread's result is dropped when it ends."""

    section = "video"
    quits_at_once = True

    def __init__(self):
        super().__init__()
        self._stage = 0.0


class TrainJob(_Job):
    """``ActionRecognizer.train`` on clips labelled by their markers."""

    what = title = "Training"

    def __init__(self, clips, params=None):
        super().__init__()
        self.clips = list(clips)
        self.params = dict(params or {})
        self.model = None
        self.counts = {}  # action -> decoded frames labelled with it

    def work(self):
        augmg = _native()
        fps = float(self.params.get("fps", 20.0))
        size = tuple(self.params.get("size", (160, 120)))
        videos, labels = [], []
        for k, clip in enumerate(self.clips):
            self.check()
            video = _decode(clip, size, fps)
            per_frame = frame_labels(clip.marks, clip.timing, video.source_indices)
            if not any(x is not None for x in per_frame):
                raise ValueError(f"clip {clip.name!r}: none of its frames is marked")
            videos.append(video)
            labels.append(per_frame)
            self._stage = 0.1 * (k + 1) / len(self.clips)
        counts = {}
        for per_frame in labels:
            for x in per_frame:
                if x is not None:
                    counts[x] = counts.get(x, 0) + 1
        if len(counts) < 2:
            raise ValueError(
                f"only one action ({', '.join(counts)}) is marked: the recogniser needs at "
                "least two different actions"
            )
        self.check()
        params = {k: v for k, v in self.params.items() if k != "size"}
        self.model = augmg.ActionRecognizer.train(
            videos, labels, size=size, progress=self.progress, **params
        )
        self.counts = counts

    @property
    def fraction(self):
        if self.model is not None:
            return 1.0
        return min(1.0, self._stage + 0.9 * float(self.progress.fraction))

    def finish(self, op, scene):
        save_path = recognisers.file(scene)
        if save_path:
            self.model.save(save_path)
        show_model(scene, self.model)
        s = scene.augmg_video
        s.model_frames = sum(self.counts.values())
        s.status = f"Trained in {self.seconds:.1f} s on {s.model_frames} frames" + (
            f", saved to {save_path}" if save_path else ""
        )
        op.report(
            {"INFO"},
            f"Action recogniser: {len(self.model.labels)} actions "
            f"({_describe(self.counts)} frames)",
        )
        return {"FINISHED"}


class RecogniseJob(_Job):
    """``ActionRecognizer.predict`` on one clip, and its agreement with the clip's markers."""

    what = "Recognition"
    title = "Recognising"

    def __init__(self, model, clip):
        super().__init__()
        self.model, self.clip = model, clip
        self.recognition = None
        self.named_frames = []  # (marker name, scene frame) to add
        self.accuracy, self.accuracy_frames = -1.0, 0

    def work(self):
        video = _decode(self.clip, self.model.size, self.model.fps)
        self._stage = 0.3
        self.check()
        rec = self.model.predict(video)
        self.check()
        indices = video.source_indices
        self.named_frames = segment_markers(rec.segments(), self.clip.timing, indices)
        truth = frame_labels(self.clip.marks, self.clip.timing, indices)
        self.accuracy, self.accuracy_frames = agreement(rec.labels, truth)
        self.recognition = rec

    @property
    def fraction(self):
        return 1.0 if self.recognition is not None else self._stage

    def finish(self, op, scene):
        """Put the recognised segments' markers on ``scene``, replacing the ``augmg:``
        markers over the same clip."""
        old = [m for m in scene.timeline_markers if _in_clip(m, self.clip.timing)]
        markers.add_markers(scene, self.named_frames)
        markers.remove_markers(scene, old)
        s = scene.augmg_video
        s.recognised_clip = self.clip.name
        s.recognised_segments = len(self.named_frames)
        s.accuracy, s.accuracy_frames = float(self.accuracy), int(self.accuracy_frames)
        msg = f"Recognised {len(self.named_frames)} segments in {self.clip.name!r}"
        if self.accuracy_frames:
            msg += (
                f"; {100 * self.accuracy:.1f}% agree with the markers "
                f"({self.accuracy_frames} frames)"
            )
        s.status = f"Recognised in {self.seconds:.1f} s"
        op.report({"INFO"}, msg)
        return {"FINISHED"}


def job_for(scene):
    """The reference video job running for ``scene`` (None when there is none)."""
    return jobs.running(scene, _Job.section)


# --------------------------------------------------------------------------------------------
# Preparing and finishing jobs (main thread)


def active_item(scene):
    s = scene.augmg_video
    return s.clips[s.clip_index] if 0 <= s.clip_index < len(s.clips) else None


def prepare_train(scene):
    """A :class:`TrainJob` for the scene's clips and markers (not started); raises ValueError
    on bad input (no clips, unreadable clips, no markers, one action only)."""
    s = scene.augmg_video
    items = [(k, item) for k, item in enumerate(s.clips) if item.use_train]
    if not len(s.clips):
        raise ValueError("the clip list is empty: load a movie clip first")
    if not items:
        raise ValueError("no clip is ticked for training")
    clips = [read_clip(item.clip, scene, s.frame_mapping, f"clip {k + 1}") for k, item in items]
    marks = label_markers(scene)
    if not any(name not in END_NAMES for _, name in marks):
        raise ValueError(
            "there are no action markers: mark where each action starts with Mark Action"
        )
    total = {}
    for clip in clips:
        counts = marked_frames(clip.marks, clip.timing)
        if not counts:
            raise ValueError(
                f"clip {clip.name!r}: no marked frames in its scene frames "
                f"{clip.timing.first}-{clip.timing.last} (mark actions there, or untick it)"
            )
        for name, n in counts.items():
            total[name] = total.get(name, 0) + n
    if len(total) < 2:
        raise ValueError(
            f"only one action ({', '.join(total)}) is marked: the recogniser needs at least "
            "two different actions"
        )
    save_path = recognisers.file(scene)
    if save_path and not os.path.isdir(os.path.dirname(save_path)):
        raise ValueError(f"model file {save_path}: its folder does not exist")
    return TrainJob(clips)


def prepare_recognise(scene):
    """A :class:`RecogniseJob` for the active clip and the scene's model (not started)."""
    s = scene.augmg_video
    item = active_item(scene)
    if item is None:
        raise ValueError("no clip is selected in the clip list")
    clip = read_clip(item.clip, scene, s.frame_mapping, f"clip {s.clip_index + 1}")
    try:
        model = recognisers.get(scene)
    except Exception as err:
        raise ValueError(f"model file {recognisers.file(scene)}: {err}") from err
    if model is None:
        raise ValueError("the scene has no action recogniser: train or load one first")
    return RecogniseJob(model, clip)


def show_model(scene, model):
    """Make ``model`` the scene's: keep it in memory under a new key, copy its summary."""
    s = scene.augmg_video
    s.model_key = recognisers.put(model)
    s.model_labels = ", ".join(model.labels)


def _in_clip(marker, timing):
    return is_recognised(marker.name) and timing.first <= marker.frame <= timing.last


# --------------------------------------------------------------------------------------------
# Clip list


def _has_active(settings):
    return 0 <= settings.clip_index < len(settings.clips)


def _add_item(settings, clip):
    item = settings.clips.add()
    item.clip = clip
    settings.clip_index = len(settings.clips) - 1
    return item


class AUGMG_OT_video_clip_load(bpy.types.Operator, ImportHelper):
    """Load movie files as movie clips and add them to the reference videos"""

    bl_idname = "augmg.video_clip_load"
    bl_label = "Load Reference Video"
    bl_description = (
        "Load movie files (or an image sequence) as movie clips and add them to the "
        "reference videos (a file already loaded is reused)"
    )
    bl_options = {"REGISTER", "UNDO"}

    filter_glob: StringProperty(default=MOVIE_GLOB, options={"HIDDEN"})
    files: CollectionProperty(type=bpy.types.OperatorFileListElement, options={"HIDDEN"})
    directory: StringProperty(subtype="DIR_PATH", options={"HIDDEN"})

    def execute(self, context):
        names = [f.name for f in self.files if f.name]
        if names:
            paths = [os.path.join(self.directory, n) for n in names]
        elif self.filepath:
            paths = [self.filepath]
        else:
            return fail(self, "choose one or more movie files")
        paths = [os.path.abspath(bpy.path.abspath(p)) for p in paths]
        missing = [p for p in paths if not os.path.isfile(p)]
        if missing:
            return fail(self, f"no file {missing[0]}")
        before = {c.session_uid for c in bpy.data.movieclips}
        loaded = []
        try:
            for path in paths:
                clip = bpy.data.movieclips.load(path, check_existing=True)
                loaded.append(clip)
                if clip.frame_duration < 1 or not clip.fps > 0:
                    raise ValueError(f"Blender cannot read {path} as a video")
        except Exception as err:
            for clip in loaded:
                if clip.session_uid not in before:
                    bpy.data.movieclips.remove(clip)
            return fail(self, err)
        settings = _settings(context)
        for clip in loaded:
            _add_item(settings, clip)
        self.report({"INFO"}, f"Added {len(loaded)} clip(s)")
        return {"FINISHED"}


class AUGMG_OT_video_clip_add(bpy.types.Operator):
    """Add a movie clip of this file to the reference videos"""

    bl_idname = "augmg.video_clip_add"
    bl_label = "Add Movie Clip"
    bl_description = (
        "Add a movie clip of this file to the reference videos: the Movie Clip Editor's clip, "
        "else an empty entry to choose a clip in"
    )
    bl_options = {"REGISTER", "UNDO"}

    clip: StringProperty(name="Clip", description="Name of the movie clip (empty: see above)")

    def execute(self, context):
        clip = None
        if self.clip:
            clip = bpy.data.movieclips.get(self.clip)
            if clip is None:
                return fail(self, f"no movie clip named {self.clip!r}")
        else:
            clip = getattr(context, "edit_movieclip", None)
        _add_item(_settings(context), clip)
        return {"FINISHED"}


class AUGMG_OT_video_clip_remove(bpy.types.Operator):
    """Remove the active clip from the reference videos (the movie clip stays in the file)"""

    bl_idname = "augmg.video_clip_remove"
    bl_label = "Remove Reference Video"
    bl_description = "Remove the active clip from the reference videos (the movie clip stays)"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return _has_active(_settings(context))

    def execute(self, context):
        s = _settings(context)
        if not _has_active(s):
            return fail(self, "no clip is selected")
        s.clips.remove(s.clip_index)
        s.clip_index = min(s.clip_index, len(s.clips) - 1)
        return {"FINISHED"}


class AUGMG_OT_video_match_scene(bpy.types.Operator):
    """Set the scene's frame rate and frame range to the active clip's"""

    bl_idname = "augmg.video_match_scene"
    bl_label = "Match Scene to Clip"
    bl_description = (
        "Set the scene's frame rate to the active clip's and its frame range to the clip's "
        "frames (then both frame mappings agree)"
    )
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        item = active_item(context.scene)
        return item is not None and item.clip is not None and item.clip.fps > 0

    def execute(self, context):
        scene = context.scene
        item = active_item(scene)
        if item is None or item.clip is None or not item.clip.fps > 0:
            return fail(self, "the active entry has no readable movie clip")
        clip = item.clip
        importer.set_scene_fps(scene, float(clip.fps))
        scene.frame_start = int(clip.frame_start)
        scene.frame_end = int(clip.frame_start + clip.frame_duration - 1)
        return {"FINISHED"}


# --------------------------------------------------------------------------------------------
# Labels


class AUGMG_OT_video_mark_action(bpy.types.Operator):
    """Mark the current frame as the start of an action (a timeline marker named after it)"""

    bl_idname = "augmg.video_mark_action"
    bl_label = "Mark Action"
    bl_description = (
        "Add a timeline marker named after the action at the current frame: the action lasts "
        "until the next marker (name '-' ends an action without starting another). A label "
        "marker already at this frame is renamed"
    )
    bl_options = {"REGISTER", "UNDO"}

    action: StringProperty(name="Action", description="The action starting at this frame")

    def execute(self, context):
        scene = context.scene
        name = self.action.strip()
        if not name:
            return fail(self, "type the name of the action first")
        if is_recognised(name):
            return fail(self, f"action names must not start with {PREFIX!r} (Recognise's)")
        frame = scene.frame_current
        here = [m for m in scene.timeline_markers if m.frame == frame and not is_recognised(m.name)]
        if here:
            old = here[0].name
            here[0].name = name
            self.report({"INFO"}, f"Frame {frame}: {old!r} renamed to {name!r}")
        else:
            scene.timeline_markers.new(name, frame=frame)
            self.report({"INFO"}, f"Frame {frame}: {name!r} starts")
        return {"FINISHED"}


class AUGMG_OT_video_clear_recognised(bpy.types.Operator):
    """Remove the markers Recognise made (named augmg:...)"""

    bl_idname = "augmg.video_clear_recognised"
    bl_label = "Clear Recognised Markers"
    bl_description = "Remove the timeline markers Recognise made (named augmg:...), no other"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return any(is_recognised(m.name) for m in context.scene.timeline_markers)

    def execute(self, context):
        scene = context.scene
        ours = [m for m in scene.timeline_markers if is_recognised(m.name)]
        markers.remove_markers(scene, ours)
        s = _settings(context)
        s.recognised_clip, s.recognised_segments = "", 0
        s.accuracy, s.accuracy_frames = -1.0, 0
        self.report({"INFO"}, f"Removed {len(ours)} marker(s)")
        return {"FINISHED"}


# --------------------------------------------------------------------------------------------
# Train and recognise (modal with a thread; synchronous in background mode)


class _JobOperator(jobs.JobOperator):
    section = _Job.section
    busy_message = "A reference video job is running"


class AUGMG_OT_video_train(_JobOperator, bpy.types.Operator):
    """Train the action recogniser on the marked reference videos"""

    bl_idname = "augmg.video_train"
    bl_label = "Train Action Recogniser"
    bl_description = (
        "Train the action recogniser on the ticked reference videos, labelled by the timeline "
        "markers over their frames (in the background: Esc or Cancel stops it and leaves the "
        "scene as it was); saves it to the model file when one is set"
    )

    def prepare(self, context):
        return prepare_train(context.scene)


class AUGMG_OT_video_recognise(_JobOperator, bpy.types.Operator):
    """Recognise the actions of the active reference video as timeline markers"""

    bl_idname = "augmg.video_recognise"
    bl_label = "Recognise Actions"
    bl_description = (
        "Recognise the actions of the active reference video: a timeline marker "
        "augmg:<action> at the start of every recognised segment, replacing those made over "
        "the same frames before (your own markers are kept); shows the agreement with your "
        "markers when the clip has some"
    )

    def prepare(self, context):
        return prepare_recognise(context.scene)

    @classmethod
    def poll(cls, context):
        if not cls.idle(context):
            return False
        if not recognisers.available(context.scene):
            cls.poll_message_set("Train or load an action recogniser first")
            return False
        if active_item(context.scene) is None:
            cls.poll_message_set("Select a reference video")
            return False
        return True


class AUGMG_OT_video_cancel(jobs.CancelOperator, bpy.types.Operator):
    """Stop the training or recognition running for this scene"""

    bl_idname = "augmg.video_cancel"
    bl_label = "Cancel"
    bl_description = "Stop the training or recognition running for this scene (nothing changes)"

    section = _Job.section


# --------------------------------------------------------------------------------------------
# Model files


class AUGMG_OT_video_model_save(bpy.types.Operator, ExportHelper):
    """Save the scene's action recogniser to a file (it becomes the scene's model file)"""

    bl_idname = "augmg.video_model_save"
    bl_label = "Save Action Recogniser"
    bl_description = (
        "Save the scene's action recogniser to a file; it becomes the scene's model file, so "
        "the model is there again after reopening the .blend"
    )
    bl_options = {"REGISTER", "UNDO"}

    filename_ext = MODEL_EXT
    filter_glob: StringProperty(default="*" + MODEL_EXT, options={"HIDDEN"})

    @classmethod
    def poll(cls, context):
        return recognisers.in_memory(context.scene) is not None

    def execute(self, context):
        model = recognisers.in_memory(context.scene)
        if model is None:
            return fail(self, "the scene has no action recogniser in memory; train one first")
        try:
            model.save(bpy.path.abspath(self.filepath))
        except Exception as err:
            return fail(self, err)
        s = _settings(context)
        s.model_path = self.filepath
        s.status = f"Saved to {self.filepath}"
        self.report({"INFO"}, f"Wrote {self.filepath}")
        return {"FINISHED"}


class AUGMG_OT_video_model_load(bpy.types.Operator, ImportHelper):
    """Load a saved action recogniser as the scene's"""

    bl_idname = "augmg.video_model_load"
    bl_label = "Load Action Recogniser"
    bl_description = (
        "Load an action recogniser saved by AugMG as the scene's (its file becomes the "
        "scene's model file)"
    )
    bl_options = {"REGISTER", "UNDO"}

    filename_ext = MODEL_EXT
    filter_glob: StringProperty(default="*" + MODEL_EXT, options={"HIDDEN"})

    def execute(self, context):
        path = os.path.abspath(bpy.path.abspath(self.filepath))
        if not os.path.isfile(path):
            return fail(self, f"no file {path}")
        try:
            model = recognisers.load_file(path)
            show_model(context.scene, model)
        except Exception as err:
            return fail(self, f"{path}: {err}")
        s = _settings(context)
        s.model_path = self.filepath
        s.model_frames = 0
        s.status = f"Loaded {path}"
        self.report({"INFO"}, f"Loaded {path}: {s.model_labels}")
        return {"FINISHED"}


classes = (
    AUGMG_OT_video_clip_load,
    AUGMG_OT_video_clip_add,
    AUGMG_OT_video_clip_remove,
    AUGMG_OT_video_match_scene,
    AUGMG_OT_video_mark_action,
    AUGMG_OT_video_clear_recognised,
    AUGMG_OT_video_train,
    AUGMG_OT_video_recognise,
    AUGMG_OT_video_cancel,
    AUGMG_OT_video_model_save,
    AUGMG_OT_video_model_load,
)
