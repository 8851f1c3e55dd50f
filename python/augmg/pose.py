"""2D pose (thesis §5.2.2-5.2.3): keypoints, the BlazePose network, keypoint files, viewpoint.

- :class:`Keypoints`: named 2D points of one person in one image (pixels, y down) with scores.
- :func:`estimate_pose`: the BlazePose GHUM landmark network (ONNX, run by tract in the native
  module) on a person crop of an RGB frame. The crop is the square around ``box`` (its longer
  side x 1.25), or the whole frame; two refinement passes re-crop from the network's own
  alignment points (rotated, as MediaPipe tracks), and the pass with the highest person score
  wins. Result: the 33 MediaPipe landmarks; ``scores`` are visibility probabilities,
  ``presence`` presence probabilities, ``person_score`` the network's person presence.
- :func:`estimate_pose_in_video`: the same on frame ``frame`` of a video, the box being the
  largest moving region (double frame difference against the frames ~0.1 s before and after).
- :func:`load_keypoints`: OpenPose BODY_25 / COCO-18, COCO-17 and MediaPipe-33 JSON.
- :meth:`Keypoints.body`: the thesis's 10-part body model (head, torso, upper and lower arms,
  upper and lower legs) on the 15 joints :data:`BODY_JOINTS`. ``neck`` is the midpoint of the
  shoulders and ``pelvis`` of the hips for every source; ``head`` the head centre (a skeleton's
  head joint, else the ears' midpoint, else the nose).
- :func:`estimate_viewpoint`: ``"front"``, ``"back"``, ``"left"`` or ``"right"`` from the 2D
  pose (rules in :func:`viewpoint_details`).
- :func:`match_pose`: the mocap frames whose projection best matches a 2D pose.
- :func:`body_positions`: a mocap :class:`~augmg.Motion`'s body joints in 3D, end sites
  included; :func:`look_at` and :func:`project` make and apply pinhole cameras.

Model files: ``model="full"`` or ``"lite"`` is looked up as ``pose_landmark_<name>.onnx`` in
``$AUGMG_MODELS``, ``$AUGMG_DATA/models``, ``<data_home>/models`` (``$AUGMG_HOME`` or
``~/.cache/augmg``) and, in a source checkout, ``../shared/data/models``; or pass a path.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from augmg import _args, _native

__all__ = [
    "BODY_EXTRAS",
    "BODY_JOINTS",
    "BODY_PARTS",
    "VIEWPOINTS",
    "Keypoints",
    "body_positions",
    "draw_keypoints",
    "estimate_pose",
    "estimate_pose_in_video",
    "estimate_viewpoint",
    "load_keypoints",
    "look_at",
    "match_pose",
    "motion_box",
    "pose_model_path",
    "project",
    "viewpoint_details",
]

_PathLike = str | os.PathLike[str]

BODY_JOINTS: tuple[str, ...] = _native.BODY_JOINTS
"""The 15 joints of the 10-part body model, in the order :meth:`Keypoints.body` gives them."""

BODY_EXTRAS: tuple[str, ...] = _native.BODY_EXTRAS
"""Optional extra body joints (used by the viewpoint rules when a source has them)."""

BODY_PARTS: tuple[tuple[str, str, str], ...] = _native.BODY_PARTS
"""The 10 parts as (name, proximal joint, distal joint)."""

VIEWPOINTS: tuple[str, ...] = _native.VIEWPOINTS
"""Viewpoint classes; ``left``: the camera is at the person's left (they face image-left)."""


def _opt_array(a: Any) -> npt.NDArray[np.float64] | None:
    return None if a is None else np.asarray(a, dtype=np.float64)


@dataclass(eq=False)
class Keypoints:
    """Named 2D points of one person in one image: pixels, y down; scores in 0..1.

    A missing point has score 0 and NaN coordinates. ``format`` names the layout
    (``"mediapipe33"``, ``"openpose25"``, ``"openpose18"``, ``"coco17"``, ``"body"`` or
    ``"named"``). ``z`` (relative depth, nearer is smaller, same scale as x), ``presence``,
    ``person_score``, ``box`` and ``crop`` (cx, cy, side, angle) are set by the network.
    """

    names: list[str]
    xy: npt.NDArray[np.float64]
    scores: npt.NDArray[np.float64]
    format: str = "named"
    frame: int | None = None
    image_size: tuple[int, int] | None = None
    z: npt.NDArray[np.float64] | None = None
    presence: npt.NDArray[np.float64] | None = None
    person_score: float | None = None
    box: tuple[float, float, float, float] | None = None
    crop: tuple[float, float, float, float] | None = None

    def __post_init__(self) -> None:
        self.names = [str(n) for n in self.names]
        n = len(self.names)
        self.xy = np.asarray(self.xy, dtype=np.float64).reshape(n, 2)
        self.scores = np.asarray(self.scores, dtype=np.float64).reshape(n)
        self.z = _opt_array(self.z)
        self.presence = _opt_array(self.presence)
        for name, arr in (("z", self.z), ("presence", self.presence)):
            if arr is not None and arr.shape != (n,):
                raise ValueError(f"Keypoints.{name} must have shape ({n},), got {arr.shape}")
        if self.image_size is not None:
            self.image_size = (int(self.image_size[0]), int(self.image_size[1]))

    @classmethod
    def _from_native(cls, d: Mapping[str, Any]) -> Keypoints:
        box = d.get("box")
        crop = d.get("crop")
        return cls(
            names=list(d["names"]),
            xy=d["xy"],
            scores=d["scores"],
            format=str(d["format"]),
            frame=d.get("frame"),
            image_size=d.get("image_size"),
            z=d.get("z"),
            presence=d.get("presence"),
            person_score=d.get("person_score"),
            box=None if box is None else tuple(float(v) for v in box),  # type: ignore[arg-type]
            crop=None if crop is None else tuple(float(v) for v in crop),  # type: ignore[arg-type]
        )

    @classmethod
    def from_dict(
        cls, points: Mapping[str, Sequence[float]], *, format: str = "named"
    ) -> Keypoints:
        """Keypoints from ``{name: (x, y)}`` or ``{name: (x, y, score)}`` (score 1 if absent)."""
        names = list(points)
        xy = np.full((len(names), 2), np.nan)
        scores = np.ones(len(names))
        for i, n in enumerate(names):
            p = [float(v) for v in points[n]]
            if len(p) not in (2, 3):
                raise ValueError(f"point {n!r}: expected (x, y) or (x, y, score), got {p}")
            xy[i] = p[:2]
            if len(p) == 3:
                scores[i] = p[2]
        scores[~np.isfinite(xy).all(axis=1)] = 0.0
        return cls(names=names, xy=xy, scores=scores, format=format)

    def __len__(self) -> int:
        return len(self.names)

    def __contains__(self, name: object) -> bool:
        return name in self.names and self.valid[self.names.index(str(name))]

    def __getitem__(self, name: str) -> tuple[float, float]:
        """The (x, y) of a named point (KeyError if absent or missing)."""
        p = self.get(name)
        if p is None:
            raise KeyError(name)
        return p

    def __repr__(self) -> str:
        n = int(self.valid.sum())
        return f"<Keypoints {self.format}: {n}/{len(self)} points, frame {self.frame}>"

    @property
    def valid(self) -> npt.NDArray[np.bool_]:
        """Per point: score > 0 and finite coordinates."""
        return (self.scores > 0) & np.isfinite(self.xy).all(axis=1)

    def get(self, name: str, default: Any = None) -> Any:
        """The (x, y) of a named point if it is present, else ``default``."""
        if name not in self.names:
            return default
        i = self.names.index(name)
        if not self.valid[i]:
            return default
        return float(self.xy[i, 0]), float(self.xy[i, 1])

    def to_dict(self, scores: bool = False, min_score: float = 0.0) -> dict[str, tuple[float, ...]]:
        """``{name: (x, y)}`` (``(x, y, score)`` with ``scores=True``) of the present points
        whose score exceeds ``min_score``."""
        out: dict[str, tuple[float, ...]] = {}
        for i, n in enumerate(self.names):
            if self.valid[i] and self.scores[i] > min_score:
                x, y = float(self.xy[i, 0]), float(self.xy[i, 1])
                out[n] = (x, y, float(self.scores[i])) if scores else (x, y)
        return out

    def body(self, mapping: Mapping[str, str] | None = None) -> Keypoints:
        """The pose on the 10-part body model: :data:`BODY_JOINTS` in order (missing ones with
        score 0), then the :data:`BODY_EXTRAS` the source has. Names are mapped automatically
        (OpenPose, COCO, MediaPipe, CMU, DeepMimic, iClone CC, Mixamo, ...); ``mapping``
        ``{body joint: source name}`` overrides. A midpoint joint takes the lower score."""
        d = _native.body_keypoints(
            self.names,
            self.xy,
            self.scores,
            self.format,
            dict(mapping) if mapping else None,
            self.z,
            self.presence,
        )
        kp = Keypoints._from_native(d)
        kp.box, kp.crop = self.box, self.crop
        return kp


def _as_keypoints(kp: Keypoints | Mapping[str, Sequence[float]]) -> Keypoints:
    if isinstance(kp, Keypoints):
        return kp
    if isinstance(kp, Mapping):
        return Keypoints.from_dict(kp)
    raise TypeError(f"expected Keypoints or a dict {{name: (x, y)}}, got {type(kp).__name__}")


# --- the network ---------------------------------------------------------------------------


def _model_dirs() -> list[Path]:
    dirs: list[Path] = []
    if os.environ.get("AUGMG_MODELS"):
        dirs.append(Path(os.environ["AUGMG_MODELS"]))
    if os.environ.get("AUGMG_DATA"):
        dirs.append(Path(os.environ["AUGMG_DATA"]) / "models")
    from augmg.datasets import get_data_home

    dirs.append(get_data_home() / "models")
    checkout = Path(__file__).resolve().parents[2] / ".." / "shared" / "data" / "models"
    dirs.append(checkout)
    return dirs


def pose_model_path(model: _PathLike = "full") -> Path:
    """The landmark model file: a path as given, or ``"full"``/``"lite"`` looked up as
    ``pose_landmark_<name>.onnx`` (see the module notes). Raises ``FileNotFoundError``."""
    if str(model) in ("full", "lite"):
        name = f"pose_landmark_{model}.onnx"
        dirs = _model_dirs()
        for d in dirs:
            if (d / name).is_file():
                return (d / name).resolve()
        searched = ", ".join(str(d) for d in dirs)
        raise FileNotFoundError(
            f"{name} not found in {searched}; set AUGMG_MODELS to the folder holding the "
            "BlazePose landmark ONNX models or pass model=<path>"
        )
    path = Path(os.fspath(model))
    if not path.is_file():
        raise FileNotFoundError(f"pose model {path} does not exist")
    return path


def estimate_pose(
    image: npt.ArrayLike,
    box: Sequence[float] | None = None,
    *,
    model: _PathLike = "full",
    refine: int = 2,
    box_scale: float = 1.25,
) -> Keypoints:
    """2D pose of the person in an RGB ``uint8`` image (H, W, 3), from the BlazePose network.

    ``box`` (x0, y0, x1, y1) in pixels places the first crop (its longer side x ``box_scale``,
    squared); without it the crop is the whole image. ``refine`` passes re-crop from the
    network's alignment points. Returns the 33 MediaPipe landmarks in image pixels (see
    :class:`Keypoints`; ``.body()`` for the 10-part model). Releases the GIL.
    """
    arr = np.asarray(image)
    if arr.dtype != np.uint8 or arr.ndim != 3 or arr.shape[2] != 3:
        raise ValueError(f"image must be a (H, W, 3) uint8 RGB array, got {arr.dtype} {arr.shape}")
    b = None if box is None else tuple(float(v) for v in box)
    if b is not None and len(b) != 4:
        raise ValueError(f"box must be (x0, y0, x1, y1), got {box}")
    d = _native.estimate_pose(
        os.fspath(pose_model_path(model)),
        np.ascontiguousarray(arr),
        b,
        int(refine),
        float(box_scale),
    )
    kp = Keypoints._from_native(d)
    kp.box = b  # type: ignore[assignment]
    return kp


def motion_box(
    prev: npt.ArrayLike,
    cur: npt.ArrayLike,
    next: npt.ArrayLike,
    *,
    threshold: int = 12,
    dilate: int = 3,
    min_fraction: float = 0.0005,
) -> tuple[float, float, float, float] | None:
    """Bounding box (x0, y0, x1, y1) of the largest moving region of gray frame ``cur``: the
    pixels that differ by more than ``threshold`` from both ``prev`` and ``next``, dilated by
    ``dilate`` pixels, largest 8-connected component. ``None`` when nothing moves."""
    frames = [np.ascontiguousarray(np.asarray(f, dtype=np.uint8)) for f in (prev, cur, next)]
    for f in frames:
        if f.ndim != 2:
            raise ValueError(f"motion_box takes gray (H, W) frames, got shape {f.shape}")
    return _native.motion_box(*frames, int(threshold), int(dilate), float(min_fraction))


def estimate_pose_in_video(
    path: _PathLike,
    frame: int,
    *,
    box: Sequence[float] | None = None,
    locate: str = "motion",
    gap: int | None = None,
    model: _PathLike = "full",
    refine: int = 2,
    work_width: int = 320,
    threshold: int = 12,
) -> Keypoints:
    """2D pose in frame ``frame`` (display order) of a video at its native size.

    Without ``box``, ``locate`` finds the crop: ``"motion"`` (default) takes the largest
    moving region (gray frames at ``work_width`` pixels wide, double difference against
    frames ``frame - gap`` and ``frame + gap``, ``gap`` defaulting to 0.1 s of frames; single
    difference at either end); ``"track"`` follows the performer through the whole video as
    recognition does (:func:`augmg.recognition.person_view`: a background model, the biggest
    steadiest foreground region) and takes its box in that frame, so a limb that keeps still
    is not cut off (landscape footage: the tracker works at 160x120, where a portrait video
    leaves the person a few pixels wide). Either falls back to the other, then to the whole
    frame. The keypoints' ``box`` is the box used (native pixels), or ``None``.
    """
    from augmg.video import video_frame_rgb

    rgb = video_frame_rgb(path, int(frame))
    if box is None:
        box = _person_boxes(path, [int(frame)], rgb.shape[1::-1], locate, work_width, gap,
                            threshold)[0]  # fmt: skip
    kp = estimate_pose(rgb, box, model=model, refine=refine)
    kp.frame = int(frame)
    return kp


_Box = tuple[float, float, float, float]


def _to_source(vid: Any, found: Sequence[float], size: Sequence[int]) -> _Box | None:
    pl = vid.placement
    x0, y0 = pl.to_source(float(found[0]), float(found[1]))
    x1, y1 = pl.to_source(float(found[2]), float(found[3]))
    w, h = size
    out = (max(0.0, x0), max(0.0, y0), min(float(w), x1), min(float(h), y1))
    return out if out[2] > out[0] + 1 and out[3] > out[1] + 1 else None


def _person_boxes(
    path: _PathLike,
    frames: Sequence[int],
    size: Sequence[int],
    locate: str,
    work_width: int,
    gap: int | None,
    threshold: int,
) -> list[_Box | None]:
    """The crop of each frame for :func:`estimate_pose_in_video` (see its ``locate``), in
    native pixels (``size`` = width, height); None where neither way finds the performer."""
    from augmg._native import WORKING_SIZE
    from augmg.recognition import person_view
    from augmg.video import load_video

    if locate not in ("track", "motion"):
        raise ValueError(f"locate must be 'track' or 'motion', got {locate!r}")

    def tracked() -> list[_Box | None]:
        vid = load_video(path, size=WORKING_SIZE, fps=None, gray=True)
        _check_frames(path, frames, vid.frame_count)
        try:
            corners = person_view(vid, fps=vid.fps).corners()
        except ValueError:  # nobody to follow
            return [None] * len(frames)
        return [_to_source(vid, corners[f], size) if f < len(corners) else None for f in frames]

    def moving() -> list[_Box | None]:
        w, h = size
        ww = max(16, min(int(work_width), w))
        vid = load_video(path, size=(ww, max(16, round(ww * h / w))), fps=None, gray=True,
                         fit="stretch")  # fmt: skip
        n = vid.frame_count
        _check_frames(path, frames, n)
        g = gap if gap is not None else max(1, round(vid.fps / 10))
        out: list[_Box | None] = []
        for f in frames:
            prev_i, next_i = max(0, f - g), min(n - 1, f + g)
            prev_i = next_i if prev_i == f else prev_i
            next_i = prev_i if next_i == f else next_i
            found = motion_box(
                vid.frames[prev_i], vid.frames[f], vid.frames[next_i], threshold=threshold
            )
            out.append(None if found is None else _to_source(vid, found, size))
        return out

    first, second = (tracked, moving) if locate == "track" else (moving, tracked)
    boxes = first()
    if any(b is None for b in boxes):
        other = second()
        boxes = [b if b is not None else o for b, o in zip(boxes, other, strict=True)]
    return boxes


def _check_frames(path: _PathLike, frames: Sequence[int], count: int) -> None:
    for f in frames:
        if not 0 <= f < count:
            raise ValueError(f"{os.fspath(path)}: frame {f} outside 0..{count - 1}")


def poses_around(
    path: _PathLike,
    frame: int,
    *,
    seconds: float = 0.1,
    frames: int = 3,
    locate: str = "motion",
    model: _PathLike = "full",
) -> list[tuple[float, Keypoints]]:
    """The 2D poses of the frames around ``frame`` of a video as :func:`match_pose`'s
    ``context``: ``[(seconds from frame, Keypoints)]``, ``frames`` frames either side spread
    over ``seconds`` (those outside the video left out), each found as
    :func:`estimate_pose_in_video` finds it (``locate``, ``model``)."""
    from augmg.video import load_video, video_frame_rgb

    if not (0 <= frames <= 60 and 0 < seconds < 60):
        raise ValueError(f"poses_around needs 0 <= frames <= 60 and 0 < seconds < 60, got "
                         f"{frames} and {seconds}")  # fmt: skip
    probe = load_video(path, size=(16, 16), fps=None, gray=True, fit="stretch")
    fps, count = probe.fps, probe.frame_count
    _check_frames(path, [int(frame)], count)
    step = max(1, round(seconds * fps / max(frames, 1)))
    picked = [int(frame) + k * step for k in range(-frames, frames + 1) if k != 0]
    picked = [f for f in picked if 0 <= f < count]
    if not picked:
        return []
    images = [video_frame_rgb(path, f) for f in picked]
    boxes = _person_boxes(path, picked, images[0].shape[1::-1], locate, 320, None, 12)
    out = []
    for f, rgb, box in zip(picked, images, boxes, strict=True):
        kp = estimate_pose(rgb, box, model=model)
        kp.frame = f
        out.append(((f - int(frame)) / fps, kp))
    return out


# --- files, body model, viewpoint ----------------------------------------------------------


def load_keypoints(
    path: _PathLike,
    format: str | None = None,
    image_size: tuple[int, int] | None = None,
) -> list[Keypoints]:
    """Keypoints from a JSON file or a directory of them (natural order), one per frame (or per
    COCO annotation).

    - OpenPose (``{"people": [{"pose_keypoints_2d": [x, y, c, ...]}]}``, BODY_25 or COCO-18):
      one file per frame, the most confident person; c = 0 means missing.
    - COCO-17: an annotation file (flags 0/1/2 become scores 0/0.5/1, ``frame`` is the image's
      position in ``images``), or bare 17 x 3 lists of (x, y, confidence).
    - MediaPipe-33: a list of 33 ``{"x", "y", "z", "visibility", "presence"}`` objects, a
      list of such lists, ``{"landmarks": [...]}`` or ``{"frames": [{"landmarks": [...]}]}``.
      Coordinates are normalised when the file says ``"normalized": true`` or, if it says
      nothing, when all lie in [-1, 2]; they become pixels with the file's
      ``image_width``/``image_height`` or ``image_size`` (else they stay normalised).
    - Bare N x 3 lists with N = 25, 18, 33 (BODY_25, COCO-18, MediaPipe) in pixels.

    ``format`` forces a layout (``"openpose25"``, ``"openpose18"``, ``"coco17"``,
    ``"mediapipe33"``, ``"body"``).
    """
    size = None if image_size is None else _args.size("image_size", image_size)
    return [
        Keypoints._from_native(d) for d in _native.read_keypoints(os.fspath(path), format, size)
    ]


def viewpoint_details(kp: Keypoints | Mapping[str, Sequence[float]]) -> dict[str, Any]:
    """The viewpoint and its evidence: ``viewpoint``, ``yaw`` (degrees: 0 front, +90 left,
    -90 right, 180 back), ``cos``, ``sin`` and ``has_side_cue``.

    Rules (on the body model, in the torso frame: ``up`` = pelvis -> neck of length T, ``a`` =
    ``up`` turned a quarter clockwise on screen): the cosine is the mean of (left - right) . a
    over shoulders and hips divided by 0.6 T (a front view shows the left side on the image
    right); the sine comes from the facing cues, toes ahead of heels or ankles (/ 0.3 T) and the
    nose ahead of the ears (/ 0.2 T), measured along ``a`` and negated, and the knees' forward
    bend, ``cross(ankle - hip, knee - hip) / |ankle - hip|`` (/ 0.2 T); each cue is clipped to
    [-1, 1] and weighted by its score times its strength (a straight knee shows nothing); with
    depth (BlazePose ``z``) it is the depth order of the same pairs instead,
    ``yaw = atan2(-0.3 (zL - zR), (L - R) . a)`` (BlazePose's z over-states depth). ``yaw``
    in (-45, 45] is front, (45, 135] left, (-135, -45] right, else back. Without any facing
    cue or depth only front/back are told.
    """
    k = _as_keypoints(kp)
    return dict(_native.estimate_viewpoint(k.names, k.xy, k.scores, k.format, k.z))


def estimate_viewpoint(kp: Keypoints | Mapping[str, Sequence[float]]) -> str:
    """``"front"``, ``"back"``, ``"left"`` or ``"right"`` from a 2D pose (see
    :func:`viewpoint_details` for the rules). ``left`` means the camera sees the person's left
    side. Raises ``ValueError`` without both shoulders or both hips."""
    return str(viewpoint_details(kp)["viewpoint"])


# --- mocap in 3D and cameras ----------------------------------------------------------------


def body_positions(
    motion: Any, mapping: Mapping[str, str] | None = None
) -> tuple[list[str], npt.NDArray[np.float64]]:
    """A :class:`~augmg.Motion`'s body-model joints in world space: ``(names, (F, J, 3))``.

    ``names`` are :data:`BODY_JOINTS` then the extras found (toes, eyes). End sites count:
    DeepMimic wrists, toes and head are end sites. ``mapping`` ``{body joint: skeleton joint}``
    overrides the automatic naming; ``ValueError`` names any body joint left unmapped.
    """
    names, pos = _native.body_positions(motion, dict(mapping) if mapping else None)
    return list(names), pos


def look_at(
    eye: Sequence[float],
    target: Sequence[float],
    *,
    focal: float,
    size: tuple[int, int],
    up: Sequence[float] = (0.0, 1.0, 0.0),
) -> npt.NDArray[np.float64]:
    """A 3x4 pinhole projection ``K [R | -R eye]`` looking from ``eye`` at ``target`` (image y
    down, principal point at the centre of ``size`` = (width, height), focal in pixels)."""

    def vec3(v: Sequence[float]) -> tuple[float, float, float]:
        x, y, z = (float(c) for c in v)
        return x, y, z

    return _native.look_at(
        vec3(eye), vec3(target), float(focal), (float(size[0]), float(size[1])), vec3(up)
    )


def project(camera: npt.ArrayLike, points: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """Projects world points (..., 3) with a 3x4 camera to pixels (..., 2); points behind the
    camera become NaN."""
    p = np.ascontiguousarray(np.asarray(camera, dtype=np.float64))
    x = np.asarray(points, dtype=np.float64)
    uv = _native.project(p, np.ascontiguousarray(x.reshape(-1, 3)))
    return uv.reshape(*x.shape[:-1], 2)


# --- drawing ----------------------------------------------------------------------------


def draw_keypoints(
    image: npt.ArrayLike,
    kp: Keypoints,
    *,
    color: tuple[int, int, int] = (255, 40, 40),
    min_score: float = 0.0,
    radius: int | None = None,
    box_color: tuple[int, int, int] | None = (40, 220, 40),
) -> npt.NDArray[np.uint8]:
    """A copy of an RGB image with the body-model parts drawn as lines, the points as dots and
    the keypoints' ``box`` as a rectangle (for overlays and thumbnails)."""
    img = np.array(image, dtype=np.uint8, copy=True)
    h, w = img.shape[:2]
    r = radius if radius is not None else max(2, round(max(h, w) / 200))

    def dot(x: float, y: float, rr: int, c: tuple[int, int, int]) -> None:
        x0, x1 = max(0, int(x) - rr), min(w, int(x) + rr + 1)
        y0, y1 = max(0, int(y) - rr), min(h, int(y) + rr + 1)
        if x0 < x1 and y0 < y1:
            img[y0:y1, x0:x1] = c

    def line(a: tuple[float, float], b: tuple[float, float], c: tuple[int, int, int]) -> None:
        n = int(max(abs(b[0] - a[0]), abs(b[1] - a[1]))) + 1
        for t in np.linspace(0.0, 1.0, min(n, 4000)):
            dot(a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), max(1, r // 2), c)

    if box_color is not None and kp.box is not None:
        x0, y0, x1, y1 = kp.box
        for a, b in (
            ((x0, y0), (x1, y0)),
            ((x1, y0), (x1, y1)),
            ((x1, y1), (x0, y1)),
            ((x0, y1), (x0, y0)),
        ):
            line(a, b, box_color)
    body = kp.body()
    for _, a, b in BODY_PARTS:
        pa, pb = body.get(a), body.get(b)
        ia, ib = body.names.index(a), body.names.index(b)
        if pa and pb and min(body.scores[ia], body.scores[ib]) > min_score:
            line(pa, pb, (255, 220, 0))
    for i, _ in enumerate(kp.names):
        if kp.valid[i] and kp.scores[i] > min_score:
            dot(kp.xy[i, 0], kp.xy[i, 1], r, color)
    return img


# --- 2D -> 3D matching ------------------------------------------------------------------


class PoseMatch(tuple):  # type: ignore[type-arg]
    """One :func:`match_pose` result: unpacks as ``(clip, frame, cost)``; also holds the
    camera that matched (``yaw_deg`` from the frame's facing with a search, else an offset;
    ``pitch_deg``), the ``viewpoint`` class that gives (a search only, else ``None``) and
    whether the 2D pose matched with its sides ``swapped``."""

    yaw_deg: float
    pitch_deg: float
    viewpoint: str | None
    swapped: bool

    def __new__(
        cls, clip: int, frame: int, cost: float, yaw: float, pitch: float, swapped: bool,
        searched: bool,
    ) -> PoseMatch:  # fmt: skip
        self = super().__new__(cls, (int(clip), int(frame), float(cost)))
        self.yaw_deg, self.pitch_deg, self.swapped = float(yaw), float(pitch), bool(swapped)
        self.viewpoint = viewpoint_of_yaw(self.yaw_deg) if searched else None
        return self

    @property
    def clip(self) -> int:
        return int(self[0])

    @property
    def frame(self) -> int:
        return int(self[1])

    @property
    def cost(self) -> float:
        return float(self[2])


def viewpoint_of_yaw(yaw: float) -> str:
    """The viewpoint class of a camera ``yaw`` degrees from a person's facing (0 = in front,
    90 = at their left): ``front`` within 45 degrees, ``left``, ``back`` or ``right``."""
    y = (yaw + 180.0) % 360.0 - 180.0
    if -45.0 < y <= 45.0:
        return "front"
    if 45.0 < y <= 135.0:
        return "left"
    if -135.0 < y <= -45.0:
        return "right"
    return "back"


def _context_poses(context: Sequence[tuple[float, Any]] | None) -> list[tuple[Any, ...]]:
    """Context poses ``[(seconds, keypoints)]`` as the native calls take them."""
    out = []
    for dt, other in context or ():
        o = _as_keypoints(other)
        out.append((float(dt), o.names, o.xy, o.scores, o.format, o.z))
    return out


def match_pose(
    kp: Keypoints | Mapping[str, Sequence[float]],
    clips: Any,
    viewpoint: str | None = None,
    camera: npt.ArrayLike | None = None,
    top: int = 10,
    *,
    mapping: Mapping[str, str] | None = None,
    length_weight: float = 0.25,
    context: Sequence[tuple[float, Keypoints | Mapping[str, Sequence[float]]]] | None = None,
    yaw_step: float = 15.0,
    pitches: Sequence[float] = (0.0, 15.0, 30.0),
    swap_sides: bool = True,
    swap_penalty: float = 0.01,
    part_cap: float = 2.0,
    cost: str = "positions",
    position_cap: float = 0.3,
    place_weight: float = 0.1,
    motion_weight: float = 0.3,
) -> list[PoseMatch]:
    """The ``top`` mocap frames whose projection best matches a 2D pose (thesis §5.2.3.1),
    lowest cost first: :class:`PoseMatch` items that unpack as ``(clip_index, frame, cost)``.

    ``kp`` is a :class:`Keypoints` or a dict ``{joint name: (x, y)}`` in pixels whose names are
    body-model names or the clips' own joint names (mapped by the same rules). ``clips`` is a
    :class:`~augmg.Motion` or a list of them; ``mapping`` ``{body joint: skeleton joint}``
    overrides their automatic mapping. ``camera`` (3x4, the clips' world coordinates) projects
    every frame as it stands. Else, with a ``viewpoint``, each frame is seen from that side of
    its own facing, turned by -40..40 degrees in steps of 10; with neither, the camera circles
    each frame's pelvis in ``yaw_step`` turns at each elevation of ``pitches`` (degrees) and the
    best camera gives the match's ``viewpoint``.

    ``cost="positions"`` (default): the projection is scaled and shifted onto the 2D joints
    (weighted least squares, the 2D scores as weights), then each joint's distance, in units
    of the pose's extent (the larger side of its box) and capped at ``position_cap``, is
    averaged with the same weights; with a ``camera``, ``place_weight`` times the shift
    (extents) and ``|log scale|`` is added, since a known camera also fixes where and how large
    each frame appears. ``cost="angles"`` (the thesis' §5.2.3.1): over the 10 body parts
    present in both, ``mean(min(1 - cos(angle difference), part_cap)) + length_weight *
    mean((r2d - r3d)^2)`` with ``r`` a part's projected length over the pose's mean part
    length. Points the network missed (score <= 0.2) are left out. ``swap_sides`` also tries
    the pose with left and right swapped (networks mislabel sides on back views and faceless
    heads), at ``swap_penalty`` more than the reading as labelled. ``context`` holds the 2D
    poses of neighbouring video frames as ``(seconds from this frame, keypoints)``: a
    candidate then costs the mean over its frame and the clip's frames at those offsets, seen
    by the same camera; without a camera each context frame also pays ``motion_weight`` times
    how far its shift and scale change against the matched frame's depart from what that
    camera predicts (one still camera over the window). Frames within 0.1 s of a better
    candidate of the same clip are dropped, so the list holds distinct poses.
    """
    k = _as_keypoints(kp)
    motions = list(clips) if isinstance(clips, (list, tuple)) else [clips]
    cam = None if camera is None else np.ascontiguousarray(np.asarray(camera, dtype=np.float64))
    around = _context_poses(context)
    found = _native.match_pose(
        k.names,
        k.xy,
        k.scores,
        motions,
        viewpoint,
        cam,
        int(top),
        k.format,
        k.z,
        dict(mapping) if mapping else None,
        float(length_weight),
        around,
        float(yaw_step),
        [float(p) for p in pitches],
        bool(swap_sides),
        float(swap_penalty),
        float(part_cap),
        str(cost),
        float(position_cap),
        float(place_weight),
        float(motion_weight),
    )
    searched = cam is None and viewpoint is None
    return [PoseMatch(*m, searched) for m in found]
