"""Training the action recogniser and recognising a clip, as jobs (no bpy data while they
work), and preparing and finishing them on the main thread.

Labels: every timeline marker of the scene starts a segment of the action it is named after,
and the next marker ends it; a marker named ``-`` only ends one; frames before the first
marker are unlabelled. Markers named ``augmg:<action>`` are this section's own: Recognise puts
them at the start of every recognised segment (replacing those it put over the same clip
before) and they never count as labels (see :mod:`..common.markers`). A clip's frames are
placed on the timeline by its Start Frame, and either by time (the scene's and the clip's
frame rates) or one scene frame per clip frame (``frame_mapping``, see
:mod:`..common.clips`); the recogniser decodes clips at the library's working rate and size
(``augmg.WORKING_FPS``, ``augmg.WORKING_SIZE``) and each of its frames takes the label of the
scene frame showing the same source frame.

The trained model lives in :data:`common.store.recognisers` (not bpy data): the scene's
settings hold a key into it (a fresh one per training), so undo brings the key, and with it
the model, back; after reopening a .blend the model comes from the scene's model file.
"""

import os

from ..common import jobs, markers, native
from ..common.clips import active_item, read_clip
from ..common.store import recognisers

#: Section name of the reference video jobs (see ``common.jobs``).
SECTION = "video"


def agreement(predicted, truth):
    """(fraction of labelled frames where ``predicted`` matches ``truth``, labelled frames)."""
    pairs = [(p, t) for p, t in zip(predicted, truth, strict=False) if t is not None]
    if not pairs:
        return -1.0, 0
    return sum(p == t for p, t in pairs) / len(pairs), len(pairs)


def _describe(counts):
    return ", ".join(f"{k} {v}" for k, v in sorted(counts.items()))


def _decode(clip, size, fps):
    return native.augmg().load_video(
        clip.path, size=tuple(size), fps=float(fps), gray=True, sequence_fps=clip.sequence_fps
    )


def _joints(clip, fps, progress):
    """The clip's joint track for the pose method (the frames ``_decode`` gives at ``fps``)."""
    return native.augmg().recognition.joint_track(
        clip.path, fps=float(fps), sequence_fps=clip.sequence_fps, progress=progress
    )


class _Job(jobs.Job):
    """A reference video job. Decoding and prediction cannot stop part way, so a cancel gives
    the scene back at once and the thread's result is dropped when it ends."""

    section = SECTION
    quits_at_once = True
    #: The share of the bar the native call fills, after the decoding stages' ``_stage``.
    native_share = 0.9

    def __init__(self):
        super().__init__()
        self._stage = 0.0

    @property
    def fraction(self):
        if self._ran:
            return 1.0
        return min(1.0, self._stage + self.native_share * float(self.progress.fraction))


class TrainJob(_Job):
    """``ActionRecognizer.train`` on clips labelled by their markers."""

    what = title = "Training"

    def __init__(self, clips, method="sift3d", params=None):
        super().__init__()
        self.clips = list(clips)
        self.method = method
        self.params = dict(params or {})
        self.model = None
        self.counts = {}  # action -> decoded frames labelled with it

    def work(self):
        augmg = native.augmg()
        fps = float(self.params.get("fps", native.working_fps()))
        size = tuple(self.params.get("size", native.working_size()))
        videos, labels = [], []
        for k, clip in enumerate(self.clips):
            self.check()
            video = _decode(clip, size, fps)
            per_frame = markers.frame_labels(clip.marks, clip.timing, video.source_indices)
            if not any(x is not None for x in per_frame):
                raise ValueError(f"clip {clip.name!r}: none of its frames is marked")
            if self.method == "pose":
                track = _joints(clip, fps, self.progress)
                per_frame = per_frame[: len(track)] + [None] * (len(track) - len(per_frame))
                videos.append(track)
            else:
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
            videos, labels, method=self.method, size=size, progress=self.progress, **params
        )
        self.counts = counts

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
    native_share = 0.7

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
        if self.model.method == "pose":
            rec = self.model.predict(_joints(self.clip, self.model.fps, self.progress))
        else:
            rec = self.model.predict(video)
        self.check()
        indices = video.source_indices
        self.named_frames = markers.segment_markers(rec.segments(), self.clip.timing, indices)
        truth = markers.frame_labels(self.clip.marks, self.clip.timing, indices)
        self.accuracy, self.accuracy_frames = agreement(rec.labels, truth)
        self.recognition = rec

    def finish(self, op, scene):
        """Put the recognised segments' markers on ``scene``, replacing the ``augmg:``
        markers over the same clip."""
        old = [m for m in scene.timeline_markers if in_clip(m, self.clip.timing)]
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
    marks = markers.label_markers(scene)
    if not any(name not in markers.END_NAMES for _, name in marks):
        raise ValueError(
            "there are no action markers: mark where each action starts with Mark Action"
        )
    total = {}
    for clip in clips:
        counts = markers.marked_frames(clip.marks, clip.timing)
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
    return TrainJob(clips, method=s.method.lower())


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
    s.model_method = model.method


def in_clip(marker, timing):
    """True for a marker Recognise made over the frames of the clip ``timing`` places."""
    return markers.is_recognised(marker.name) and timing.first <= marker.frame <= timing.last
