"""Frame-wise action recognition from video: two methods behind one :class:`ActionRecognizer`.

``method="sift3d"`` (the thesis, ch. 4, §6.1): silhouettes by frame differencing, optical
flow, the top salient points per frame, 3D SIFT descriptors, a hierarchical k-means
vocabulary, word histograms over frames n-2..n+2, the word co-occurrence grouping histogram,
PCA, RBF SVMs (one-vs-all, one-vs-one to break ties) and window smoothing.

``method="pose"`` (beyond the thesis): per-frame 2D joints (the BlazePose network in the
tracked performer's box, :func:`joint_track`, or any keypoints) -> the 14 body joints
relative to the pelvis and scaled by the torso over a window of frames -> RBF SVMs -> window
smoothing. It trains on labelled video and, with no rendering, on labelled mocap seen by
virtual cameras (:meth:`ActionRecognizer.train_mocap`).

Settings of ``method="sift3d"`` (thesis values as defaults where it gives one):

========================  ======================================================  ==========
``fps``                   working frame rate videos are decoded at                WORKING_FPS
``size``                  working (width, height)                                 WORKING_SIZE
``person``                features on the performer, found, followed and scaled   None
                          into a square view: ``"silhouette"`` (the figure
                          only) or ``"masked"`` (its gray picture); None: on the
                          whole frame (thesis)
``person_size``           side of that view, pixels                               112
``person_margin``         the view's side over the performer's box height         1.25
``person_threshold``      difference (0-255) from the background median that      20
                          counts as the performer
``points``                salient points per frame                                10
``min_distance``          pixels between two points of a frame                    6
``min_magnitude``         slowest flow (pixels/frame) a point may have            0.25
``silhouette_threshold``  frame difference (0-255) that counts as motion          15
``difference``            ``"previous"`` or ``"central"`` frame differencing      previous
``flow_levels``           optical-flow pyramid levels                             3
``flow_window``           Lucas-Kanade window radius                              2
``sift_radius``           3D SIFT neighbourhood radius (voxels)                   8
``sift_grid``             sub-histograms per axis (2 = 2x2x2)                     2
``branching``/``depth``   vocabulary tree (10 x 3 levels = 1000 words)            10 / 3
``kmeans_iter``           Lloyd iterations per tree node                          100
``seed``                  seed of the vocabulary (the only random step)           0
``vocabulary_sample``     descriptors (evenly subsampled) for the vocabulary      60000
``histogram_window``      histogram over frames n-w..n+w                          2
``grouping_threshold``    co-occurrence correlation relating two words; None      0.9
                          skips the grouping histogram
``pca``                   components: an int, or the variance fraction kept       0.95
``svm_c``/``svm_gamma``   RBF SVM box constraint and width (float, "scale",       1 / scale
                          "auto")
``svm_strategy``          ``"ova_ovo"`` (thesis), ``"ovo"`` or ``"ova"``          ova_ovo
``svm_sample``            labelled frames (evenly subsampled) for the SVMs        20000
``smoothing_window``      majority-vote window over predicted labels              6
========================  ======================================================  ==========

Settings of ``method="pose"``:

====================  ==========================================================  ==========
``fps``               frame rate tracks are read at (mocap is resampled to it)    WORKING_FPS
``window``            features read frames t-window..t+window ...                 12
``window_step``       ... every this many frames                                  6
``scale_window``      body scale: median torso length over t +- this              10
``symmetric``         side-free features (1): each left / right pair as its       1
                      midpoint and absolute difference, so a detector's swapped
                      sides read alike; 0 keeps the sides
``azimuth_step``      mocap training views: a virtual camera every this many      30
                      degrees around the performer ...
``elevation_max``     ... at elevations 0, step, ... up to this (degrees)         20
``elevation_step``    step between those elevations                               10
``mirror``            train on mirror images too (1) or not (0)                   1
``noise``             jitter on the mocap views' joints, share of the torso       0.2
                      length (a keypoint detector's errors)
``seed``              seed of that jitter and of the body shapes                  0
``tempo_range``       mocap clips also played 1 + this times faster and slower    0.25
                      (people keep their own pace); 0: the clip's tempo only
``bodies``            extra body shapes per clip, every bone scaled by            0
                      exp(N(0, ``body_spread``))
``body_spread``       spread of those bone scales (log)                           0.12
``svm_c``             RBF SVM box constraint (``svm_gamma``, ``svm_strategy``,    10
                      ``svm_sample`` and ``smoothing_window`` as for ``sift3d``)
====================  ==========================================================  ==========
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Union

import numpy as np
import numpy.typing as npt

from augmg import _native
from augmg._native import TRACK_JOINTS, WORKING_FPS, WORKING_SIZE
from augmg._saved import SavedNative
from augmg.labels import spans, spans_to_frames
from augmg.video import Video, load_video

__all__ = [
    "ActionRecognizer",
    "Evaluation",
    "PersonTrack",
    "Recognition",
    "TRACK_JOINTS",
    "joint_track",
    "person_view",
    "read_labels",
]

VideoInput = Union[str, "os.PathLike[str]", Video, npt.NDArray[np.uint8]]
#: A joint track: (frames, 14, 2) pixels in ``TRACK_JOINTS`` order, NaN where not seen.
TrackInput = npt.NDArray[np.float64] | Sequence[Any]
LabelInput = Union[str, "os.PathLike[str]", Sequence[Any], Mapping[str, Any]]


def _per_frame(
    labels: Sequence[LabelInput], arrays: Sequence[npt.NDArray[Any]]
) -> list[list[str | None]]:
    """:func:`read_labels` of each entry for the array (frames first) beside it."""
    return [read_labels(lab, a.shape[0]) for lab, a in zip(labels, arrays, strict=True)]


def read_labels(labels: LabelInput, frames: int) -> list[str | None]:
    """Per-frame action names (``None`` = unlabelled) for a video of ``frames`` frames.

    ``labels`` is a list of names (one per frame), a list of segments
    ``{"start": f, "end": f, "label": name}`` (end exclusive), a dict holding ``labels`` or
    ``segments`` (the renderer's ``<view>.json``), or the path of such a JSON file. A label
    list longer than the video is cut; a shorter one leaves the last frames unlabelled.
    """
    where = ""
    if isinstance(labels, (str, os.PathLike)):
        where = f"{os.fspath(labels)}: "
        try:
            labels = json.loads(Path(labels).read_text())
        except (OSError, ValueError) as e:
            raise ValueError(f"{where}cannot read labels: {e}") from e
    try:
        if isinstance(labels, Mapping):
            if "labels" in labels:
                labels = labels["labels"]
            elif "segments" in labels:
                return spans_to_frames(labels["segments"], frames)
            else:
                raise ValueError("a labels dict needs 'labels' or 'segments'")
        seq = list(labels)
        if seq and all(isinstance(s, Mapping) for s in seq):
            return spans_to_frames(seq, frames)
        for t, x in enumerate(seq):
            if x is not None and not isinstance(x, str):
                raise ValueError(f"frame {t}: label {x!r} is not a str or None")
    except ValueError as e:
        raise ValueError(f"{where}{e}") from e
    out: list[str | None] = [None if x is None else str(x) for x in seq[:frames]]
    return out + [None] * (frames - len(out))


@dataclass(frozen=True)
class Recognition:
    """Per-frame results for one video."""

    labels: list[str]
    """Smoothed action of every frame."""
    raw: list[str]
    """The SVMs' action of every frame, before smoothing."""
    scores: npt.NDArray[np.float64]
    """(frames, actions) decision values, columns in ``ActionRecognizer.labels`` order."""

    def segments(self) -> list[dict[str, Any]]:
        """The smoothed labels as segments ``{"start", "end", "label"}`` (end exclusive)."""
        return spans(self.labels)


@dataclass(frozen=True)
class Evaluation:
    """Confusion matrices (rows: true action, columns: recognised) over labelled frames."""

    labels: list[str]
    raw: npt.NDArray[np.int64]
    smoothed: npt.NDArray[np.int64]

    @classmethod
    def of(
        cls,
        labels: Sequence[str],
        truth: Sequence[Sequence[str | None]],
        recognised: Sequence[Recognition],
    ) -> Evaluation:
        """The matrices of :meth:`ActionRecognizer.predict` results against per-frame true
        action names (``None``: unlabelled, not counted); ``labels`` orders the rows."""
        if len(truth) != len(recognised):
            raise ValueError(f"{len(truth)} true sequences but {len(recognised)} recognitions")
        index = {a: i for i, a in enumerate(labels)}
        true_i: list[int | None] = []
        raw_i: list[int] = []
        smoothed_i: list[int] = []
        for k, (t, r) in enumerate(zip(truth, recognised, strict=True)):
            if len(t) != len(r.labels):
                raise ValueError(f"video {k}: {len(t)} true labels but {len(r.labels)} frames")
            for a, x, y in zip(t, r.raw, r.labels, strict=True):
                if a is None:
                    continue
                if a not in index:
                    raise ValueError(f"video {k}: true action {a!r} is not one of {list(labels)}")
                true_i.append(index[a])
                raw_i.append(index[x])
                smoothed_i.append(index[y])
        n = len(labels)
        raw = _native.confusion_counts(n, true_i, raw_i).astype(np.int64)
        smoothed = _native.confusion_counts(n, true_i, smoothed_i).astype(np.int64)
        return cls(list(labels), raw, smoothed)

    @staticmethod
    def _accuracy(m: npt.NDArray[np.int64]) -> float:
        total = int(m.sum())
        return float(np.trace(m)) / total if total else 0.0

    @property
    def raw_accuracy(self) -> float:
        return self._accuracy(self.raw)

    @property
    def smoothed_accuracy(self) -> float:
        return self._accuracy(self.smoothed)

    def confusion(self, smoothed: bool = True) -> dict[str, dict[str, float]]:
        """``{true: {recognised: P(recognised | true)}}``, the form ``BehaviourModel`` takes."""
        m = (self.smoothed if smoothed else self.raw).astype(np.float64)
        out: dict[str, dict[str, float]] = {}
        for i, t in enumerate(self.labels):
            total = m[i].sum()
            if total > 0:
                out[t] = {p: float(m[i, j] / total) for j, p in enumerate(self.labels)}
        return out

    def table(self, smoothed: bool = True) -> str:
        """The row-normalised matrix in percent as text (as the thesis's Table 2)."""
        m = (self.smoothed if smoothed else self.raw).astype(np.float64)
        rows = m.sum(axis=1, keepdims=True)
        pct = np.divide(100.0 * m, rows, out=np.zeros_like(m), where=rows > 0)
        w = max(8, *(len(x) for x in self.labels))
        head = " " * w + "".join(f"{x[:w]:>{w + 1}}" for x in self.labels)
        lines = [head]
        for i, t in enumerate(self.labels):
            lines.append(f"{t:<{w}}" + "".join(f"{v:>{w + 1}.1f}" for v in pct[i]))
        acc = self.smoothed_accuracy if smoothed else self.raw_accuracy
        lines.append(f"accuracy {100.0 * acc:.1f}% over {int(m.sum())} frames")
        return "\n".join(lines)

    def save_png(self, path: str | os.PathLike[str], smoothed: bool = True) -> Path:
        """Writes the row-normalised matrix as a PNG (one cell per action pair, 48 px)."""
        from augmg.images import confusion_png

        m = self.smoothed if smoothed else self.raw
        return confusion_png(m, self.labels, path)

    def to_dict(self) -> dict[str, Any]:
        return {
            "labels": list(self.labels),
            "raw": self.raw.tolist(),
            "smoothed": self.smoothed.tolist(),
            "raw_accuracy": self.raw_accuracy,
            "smoothed_accuracy": self.smoothed_accuracy,
        }


class ActionRecognizer(SavedNative):
    """A trained recogniser of either method; build one with :meth:`train`,
    :meth:`train_mocap` (pose), :meth:`train_tracks` (pose) or :meth:`load`."""

    _native_class = _native.ActionRecognizer
    _native: _native.ActionRecognizer | _native.PoseRecognizer

    # -- inputs ------------------------------------------------------------------------------
    @property
    def method(self) -> str:
        """``"sift3d"`` or ``"pose"``."""
        return "pose" if isinstance(self._native, _native.PoseRecognizer) else "sift3d"

    def _input(self, video: VideoInput | TrackInput) -> npt.NDArray[Any]:
        """What the native model reads: gray frames (sift3d) or a joint track (pose)."""
        if isinstance(self._native, _native.PoseRecognizer):
            return _track(video, self.fps)
        return _gray_frames(video, self.size, self.fps)  # type: ignore[arg-type]

    # -- training ----------------------------------------------------------------------------
    @classmethod
    def train(
        cls,
        videos: Sequence[VideoInput | TrackInput],
        labels: Sequence[LabelInput],
        *,
        method: str = "sift3d",
        size: tuple[int, int] = WORKING_SIZE,
        progress: _native.Progress | None = None,
        **params: Any,
    ) -> ActionRecognizer:
        """Trains on ``videos`` with per-video ``labels`` (see :func:`read_labels`); ``params``
        are the settings of ``method`` in this module's tables. ``sift3d`` takes paths,
        :class:`Video` objects or gray (F, H, W) uint8 arrays; ``pose`` takes video paths
        (their :func:`joint_track`) or joint tracks (F, 14, 2). ``progress.cancel()`` stops
        it with ``Cancelled``."""
        if isinstance(videos, (str, os.PathLike)) or len(videos) != len(labels):
            raise ValueError("give a list of videos and one labels entry per video")
        fps = float(params.get("fps", WORKING_FPS))
        if method == "pose":
            tracks = [_track(v, fps, progress) for v in videos]
            return cls.train_tracks(tracks, labels, progress=progress, **params)
        if method != "sift3d":
            raise ValueError(f"method {method!r}: 'sift3d' or 'pose'")
        frames = [_gray_frames(v, tuple(size), fps) for v in videos]  # type: ignore[arg-type]
        per_frame = _per_frame(labels, frames)
        return cls(_native.ActionRecognizer.train(frames, per_frame, params, progress))

    @classmethod
    def train_tracks(
        cls,
        tracks: Sequence[TrackInput],
        labels: Sequence[LabelInput],
        *,
        progress: _native.Progress | None = None,
        **params: Any,
    ) -> ActionRecognizer:
        """A pose recogniser trained on joint tracks (F, 14, 2) in ``TRACK_JOINTS`` order
        (NaN: joint not seen) with per-track ``labels``."""
        if len(tracks) != len(labels):
            raise ValueError(f"{len(tracks)} tracks but {len(labels)} labels entries")
        arrays = [_track_array(t) for t in tracks]
        per_frame = _per_frame(labels, arrays)
        return cls(_native.PoseRecognizer.train(arrays, per_frame, params, progress))

    @classmethod
    def train_mocap(
        cls,
        motions: Sequence[Any],
        labels: Sequence[LabelInput],
        *,
        videos: Sequence[VideoInput | TrackInput] = (),
        video_labels: Sequence[LabelInput] = (),
        progress: _native.Progress | None = None,
        **params: Any,
    ) -> ActionRecognizer:
        """A pose recogniser trained on labelled mocap (:class:`augmg.Motion` clips) seen by
        virtual cameras all around the performer (no rendering), and on labelled ``videos``
        (their :func:`joint_track`, or tracks) when given. A clip's label is a ``str`` (the
        action of the whole clip), per-frame names, segments or a labels JSON ``Path``."""
        if len(motions) != len(labels) or len(videos) != len(video_labels):
            raise ValueError("give one labels entry per clip and one per video")
        per_frame = [
            [lab] * m.frame_count if isinstance(lab, str) else read_labels(lab, m.frame_count)
            for lab, m in zip(labels, motions, strict=True)
        ]
        if not videos:
            return cls(
                _native.PoseRecognizer.train_mocap(list(motions), per_frame, params, progress)
            )
        tracks, track_labels = _native.PoseRecognizer.mocap_tracks(list(motions), per_frame, params)
        fps = float(params.get("fps", WORKING_FPS))
        tracks += [_track(v, fps, progress) for v in videos]
        track_labels += _per_frame(video_labels, tracks[-len(videos) :])
        return cls(_native.PoseRecognizer.train(tracks, track_labels, params, progress))

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> ActionRecognizer:
        """Read a recogniser of either method written by :meth:`save`."""
        try:
            return cls(_native.ActionRecognizer.load(os.fspath(path)))
        except ValueError as e:
            if "found pose-recognizer" not in str(e):
                raise
        return cls(_native.PoseRecognizer.load(os.fspath(path)))

    # -- use ---------------------------------------------------------------------------------
    @property
    def labels(self) -> list[str]:
        """Action names, in score-column order."""
        return list(self._native.labels)

    @property
    def fps(self) -> float:
        return float(self._native.fps)

    @property
    def size(self) -> tuple[int, int]:
        """Working frame size of ``sift3d`` (``pose`` reads videos at their own size)."""
        if isinstance(self._native, _native.PoseRecognizer):
            return WORKING_SIZE
        w, h = self._native.size
        return int(w), int(h)

    def summary(self) -> dict[str, Any]:
        n = self._native
        out: dict[str, Any] = {
            "method": self.method,
            "labels": self.labels,
            "fps": self.fps,
            "feature_dim": n.feature_dim,
            "support_vectors": n.support_vector_count,
        }
        if isinstance(n, _native.ActionRecognizer):
            out |= {
                "size": self.size,
                "vocabulary_size": n.vocabulary_size,
                "grouping_pairs": n.grouping_pairs,
            }
        else:
            out["window"] = list(n.offsets)
        return out

    def predict(self, video: VideoInput | TrackInput) -> Recognition:
        """Per-frame actions (smoothed and raw) and scores of one video (a joint track for
        ``pose`` too)."""
        raw, smoothed, scores = self._native.predict(self._input(video))
        names = self.labels
        return Recognition(
            labels=[names[i] for i in smoothed],
            raw=[names[i] for i in raw],
            scores=scores,
        )

    def evaluate(
        self,
        videos: Sequence[VideoInput | TrackInput],
        labels: Sequence[LabelInput],
        *,
        progress: _native.Progress | None = None,
    ) -> Evaluation:
        """Raw and smoothed confusion matrices and accuracies over labelled videos."""
        if len(videos) != len(labels):
            raise ValueError(f"{len(videos)} videos but {len(labels)} labels entries")
        inputs = [self._input(v) for v in videos]
        per_frame = [read_labels(lab, f.shape[0]) for lab, f in zip(labels, inputs, strict=True)]
        raw, smoothed = self._native.evaluate(inputs, per_frame, progress)
        return Evaluation(self.labels, raw.astype(np.int64), smoothed.astype(np.int64))

    def features(self, video: VideoInput | TrackInput) -> npt.NDArray[np.float32]:
        """The (frames, feature_dim) features the SVMs see (PCA components for ``sift3d``,
        standardised joint windows for ``pose``)."""
        return self._native.features(self._input(video))

    # -- files -------------------------------------------------------------------------------

    def __eq__(self, other: object) -> bool:
        return (
            isinstance(other, ActionRecognizer)
            and type(self._native) is type(other._native)
            and self._native == other._native
        )

    def __hash__(self) -> int:
        return id(self)

    def __repr__(self) -> str:
        s = self.summary()
        if s["method"] == "pose":
            return (
                f"ActionRecognizer(pose: {', '.join(s['labels'])}; {s['feature_dim']} joint "
                f"features, {s['support_vectors']} support vectors)"
            )
        return (
            f"ActionRecognizer({', '.join(s['labels'])}; {s['vocabulary_size']} words, "
            f"{s['feature_dim']} PCA dims, {s['support_vectors']} support vectors)"
        )


def joint_track(
    video: str | os.PathLike[str],
    *,
    model: str | os.PathLike[str] = "full",
    fps: float = WORKING_FPS,
    max_width: int = 640,
    sequence_fps: float = 25.0,
    progress: _native.Progress | None = None,
) -> npt.NDArray[np.float64]:
    """The performer's 2D joints (frames, 14, 2) in ``TRACK_JOINTS`` order, pixels of the
    video at most ``max_width`` wide, at ``fps``: the performer followed by
    :func:`person_view`, then the BlazePose network (``model``, see
    :func:`augmg.pose.pose_model_path`) in the box of every frame, then a 3-frame median.
    NaN marks a joint the network did not see. ``sequence_fps`` is the rate of an image
    sequence (see :func:`augmg.load_video`). Releases the GIL; ``progress`` counts frames."""
    from augmg.pose import pose_model_path

    gray = load_video(video, size=WORKING_SIZE, fps=fps, gray=True, sequence_fps=sequence_fps)
    corners = person_view(gray).corners()
    src = gray.source
    width = min(int(max_width), src.width)
    height = max(1, round(width * src.height / src.width))
    rgb = load_video(
        video, size=(width, height), fps=fps, gray=False, fit="stretch", sequence_fps=sequence_fps
    )
    sx, sy = width / src.width, height / src.height
    pl = gray.placement
    boxes = np.empty((len(corners), 4))
    for i, (x0, y0, x1, y1) in enumerate(corners):
        a, b = pl.to_source(float(x0), float(y0))
        c, d = pl.to_source(float(x1), float(y1))
        boxes[i] = (a * sx, b * sy, c * sx, d * sy)
    n = min(len(boxes), rgb.frame_count)
    return _native.estimate_joint_track_rgb(
        os.fspath(pose_model_path(model)),
        np.ascontiguousarray(rgb.frames[:n]),
        np.ascontiguousarray(boxes[:n]),
        progress=progress,
    )


def _track_array(track: TrackInput) -> npt.NDArray[np.float64]:
    a = np.ascontiguousarray(np.asarray(track, dtype=np.float64))
    if a.ndim != 3 or a.shape[1:] != (len(TRACK_JOINTS), 2):
        raise ValueError(
            f"a joint track must be (frames, {len(TRACK_JOINTS)}, 2) in TRACK_JOINTS order, "
            f"got shape {a.shape}"
        )
    return a


def _track(
    video: VideoInput | TrackInput, fps: float, progress: _native.Progress | None = None
) -> npt.NDArray[np.float64]:
    """A joint track as given, or the :func:`joint_track` of a video file."""
    if isinstance(video, (str, os.PathLike)):
        return joint_track(video, fps=fps, progress=progress)
    if isinstance(video, Video):
        raise ValueError(
            f"{video.source.path}: the pose method reads the video file itself (give its path)"
        )
    return _track_array(video)


@dataclass(frozen=True)
class PersonTrack:
    """The performer found and followed in a video (``person_view``)."""

    #: (frames, size, size) uint8: the person-centred view the recogniser's features see.
    view: npt.NDArray[np.uint8]
    #: (frames, 4) float32 per frame: box centre x, centre y, width, height, in input pixels.
    boxes: npt.NDArray[np.float32]

    def corners(self) -> npt.NDArray[np.float32]:
        """(frames, 4) boxes as x0, y0, x1, y1."""
        c, s = self.boxes[:, :2], self.boxes[:, 2:] / 2
        return np.concatenate([c - s, c + s], axis=1)


def person_view(
    video: VideoInput,
    *,
    size: int = 112,
    margin: float = 1.25,
    appearance: str = "silhouette",
    threshold: int = 20,
    working_size: tuple[int, int] = WORKING_SIZE,
    fps: float = WORKING_FPS,
) -> PersonTrack:
    """Finds and follows the performer of ``video`` (still, panning or hand-held camera: see
    the ``person`` setting) and cuts the person-centred view of ``size`` pixels from each
    frame."""
    frames = _gray_frames(video, working_size, fps)
    view, boxes = _native.person_view(frames, size, margin, appearance, threshold)
    return PersonTrack(view, boxes)


def _gray_frames(video: VideoInput, size: tuple[int, int], fps: float) -> npt.NDArray[np.uint8]:
    if isinstance(video, (str, os.PathLike)):
        video = load_video(video, size=size, fps=fps, gray=True)
    if isinstance(video, Video):
        if not video.gray:
            raise ValueError(f"{video.source.path}: decode with gray=True for recognition")
        if abs(video.fps - fps) > 1e-6:
            raise ValueError(
                f"{video.source.path}: decoded at {video.fps:g} fps, the recogniser uses {fps:g}"
            )
        video = video.frames
    a = np.asarray(video)
    if a.dtype != np.uint8 or a.ndim != 3:
        raise ValueError(
            f"a video array must be gray uint8 (frames, height, width), got {a.dtype} {a.shape}"
        )
    if (a.shape[2], a.shape[1]) != tuple(size):
        raise ValueError(
            f"video frames are {a.shape[2]}x{a.shape[1]}, the recogniser works at "
            f"{size[0]}x{size[1]}"
        )
    return np.ascontiguousarray(a)
