"""Video input: video files and PNG/JPEG sequences as numpy frames at a working size and rate.

``load_video`` decodes MP4/H.264 (B-frames in presentation order), VP9, AVI and anything
else FFmpeg reads, or image sequences (a directory of ``.png``/``.jpg`` files in natural
order, or a printf pattern such as ``frames/%04d.png``), to gray (or RGB) ``uint8`` frames
at a working size (default ``WORKING_SIZE``, 160x120) and rate (default ``WORKING_FPS``, 20 fps):

- Size: letterboxed by default (aspect kept, centred, black bars; ``fit="stretch"`` fills
  the frame instead), area-filtered. ``Video.placement`` maps source pixels to frame pixels.
- Rate: nearest timestamp. Output frame *i* at ``i / fps`` shows the source frame nearest in
  time (ties to the earlier one); ``ceil(frames / source_fps * fps)`` frames for a
  constant-rate source. ``fps=None`` keeps every frame, ``size=None`` the native size.

Containers are decoded by FFmpeg: the linked libraries when the native module was built with
the ``ffmpeg`` feature, else PyAV (``av``, whose wheels carry FFmpeg; the Blender extension
bundles it for every platform), else the ``ffmpeg``/``ffprobe`` programs (``AUGMG_FFMPEG``,
``AUGMG_FFPROBE`` or ``PATH``); ``backend=`` picks one and ``video_backends()`` says which
are there. The released wheels link no FFmpeg, so one abi3 wheel per platform serves every
Blender. Decoding releases the GIL (PyAV takes it back for each frame).
Errors raise :class:`VideoError` (a ``ValueError``) naming the file and the frame.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

from augmg import _args, _native, _pyav
from augmg._native import WORKING_FPS, WORKING_SIZE, VideoError

__all__ = [
    "Placement",
    "SourceInfo",
    "Video",
    "VideoError",
    "load_video",
    "video_backends",
    "video_frame_rgb",
    "video_frames_rgb",
]

_PathLike = str | os.PathLike[str]
Backend = Literal["auto", "native", "pyav", "cli"]


def _decoder(backend: str) -> tuple[str, Any]:
    """The native backend name and the PyAV decoder (or ``None``) for ``backend``."""
    if backend == "pyav":
        if not _pyav.available():
            raise ValueError("video backend 'pyav' needs the av package (pip install av)")
        return "external", _pyav.Stream
    if backend == "auto" and not _linked_ffmpeg() and _pyav.available():
        return "external", _pyav.Stream
    if backend == "external":
        raise ValueError("unknown video backend 'external': use 'auto', 'native', 'pyav' or 'cli'")
    return backend, None


_LINKED: list[bool] = []


def _linked_ffmpeg() -> bool:
    """Whether the native module links FFmpeg (asked once)."""
    if not _LINKED:
        _LINKED.append(bool(_native.video_backends()["native"]))
    return _LINKED[0]


@dataclass(frozen=True)
class SourceInfo:
    """What the source is: native size, rate, decoded frame count and the decoder used."""

    path: str
    kind: Literal["container", "image_sequence"]
    codec: str
    width: int
    height: int
    fps: float
    frame_count: int
    duration: float
    backend: str


@dataclass(frozen=True)
class Placement:
    """Where the source picture lies in a frame: ``frame = offset + scale * source`` (pixels)."""

    scale_x: float
    scale_y: float
    offset_x: int
    offset_y: int
    content_width: int
    content_height: int

    def to_frame(self, x: float, y: float) -> tuple[float, float]:
        """A source pixel position in frame pixels."""
        return self.offset_x + self.scale_x * x, self.offset_y + self.scale_y * y

    def to_source(self, x: float, y: float) -> tuple[float, float]:
        """A frame pixel position in source pixels."""
        return (x - self.offset_x) / self.scale_x, (y - self.offset_y) / self.scale_y


@dataclass(frozen=True, eq=False)
class Video:
    """Decoded frames: ``frames`` is (F, H, W) uint8 gray, or (F, H, W, 3) RGB."""

    frames: npt.NDArray[np.uint8]
    fps: float
    source: SourceInfo
    source_indices: npt.NDArray[np.int64]
    """For each frame, the display-order index of the source frame it shows."""
    source_times: npt.NDArray[np.float64]
    """For each frame, that source frame's time in seconds from the first frame."""
    placement: Placement

    @property
    def frame_count(self) -> int:
        return int(self.frames.shape[0])

    @property
    def width(self) -> int:
        return int(self.frames.shape[2])

    @property
    def height(self) -> int:
        return int(self.frames.shape[1])

    @property
    def gray(self) -> bool:
        return self.frames.ndim == 3

    @property
    def duration(self) -> float:
        return self.frame_count / self.fps

    def __len__(self) -> int:
        return self.frame_count

    def __repr__(self) -> str:
        s = self.source
        return (
            f"Video({self.frame_count} frames {self.width}x{self.height} @ {self.fps:g} fps "
            f"{'gray' if self.gray else 'rgb'}; source {s.codec} {s.width}x{s.height} "
            f"@ {s.fps:g} fps, {s.frame_count} frames, via {s.backend})"
        )


def load_video(
    path: _PathLike,
    size: tuple[int, int] | None = WORKING_SIZE,
    fps: float | None = WORKING_FPS,
    gray: bool = True,
    *,
    fit: Literal["letterbox", "stretch"] = "letterbox",
    sequence_fps: float = 25.0,
    backend: Backend = "auto",
) -> Video:
    """Decode a video file, image directory or printf pattern into a :class:`Video`.

    ``size`` is (width, height) or ``None`` for the native size; ``fps`` the working rate or
    ``None`` for every frame; ``sequence_fps`` the rate of image sequences (FFmpeg's image2
    default, 25). Raises :class:`VideoError` naming the file and frame for missing, garbage,
    truncated or corrupt input.
    """
    if size is not None:
        size = _args.size("size", size)
    name, decoder = _decoder(backend)
    frames, info = _native.load_video(
        os.fspath(path),
        size,
        None if fps is None else float(fps),
        bool(gray),
        fit,
        float(sequence_fps),
        name,
        decoder,
    )
    src: dict[str, Any] = dict(info["source"])
    src["path"] = os.fspath(src["path"])
    return Video(
        frames=frames,
        fps=float(info["fps"]),
        source=SourceInfo(**src),
        source_indices=info["source_indices"],
        source_times=info["source_times"],
        placement=Placement(**info["placement"]),
    )


def video_frames_rgb(
    path: _PathLike, indices: Sequence[int], *, backend: Backend = "auto"
) -> npt.NDArray[np.uint8]:
    """Frames ``indices`` (display order) at native size as RGB, (K, H, W, 3) uint8.

    The file is decoded once, up to the largest index; use this rather than calling
    :func:`video_frame_rgb` in a loop.
    """
    idx = [int(i) for i in indices]
    if any(i < 0 for i in idx):
        raise VideoError(f"{os.fspath(path)}: frame indices must be >= 0, got {min(idx)}")
    name, decoder = _decoder(backend)
    return _native.video_frames_rgb(os.fspath(path), idx, name, decoder)


def video_frame_rgb(
    path: _PathLike, index: int, *, backend: Backend = "auto"
) -> npt.NDArray[np.uint8]:
    """Frame ``index`` (display order) at native size as RGB, (H, W, 3) uint8."""
    return video_frames_rgb(path, [index], backend=backend)[0]


def video_backends() -> dict[str, Any]:
    """Which container decoders there are: ``native`` (linked FFmpeg), ``pyav`` (PyAV's
    version, or ``None``), ``cli`` (``ffmpeg`` program found), ``default`` (what ``"auto"``
    uses) and the program paths."""
    info = dict(_native.video_backends())
    for key in ("ffmpeg", "ffprobe"):
        info[key] = os.fspath(info[key])
    info["pyav"] = _pyav.version()
    if not info["native"] and info["pyav"]:
        info["default"] = "pyav"
    return info
