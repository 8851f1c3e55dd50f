"""Container decoding through PyAV (the ``av`` package, whose wheels carry FFmpeg's libraries
for Windows, macOS and Linux), for native builds without linked FFmpeg: the Blender extension
bundles ``av`` for each platform, so reference video needs no ``ffmpeg`` program.

The native pipeline drives a :class:`Stream` (``augmg._native.load_video(..., backend=
"external", decoder=Stream)``): it orders, times, resamples and letterboxes the frames exactly
as for the other backends. Pictures are converted and scaled by swscale's area filter in one
call, as the ``ffmpeg`` program's ``scale=w:h:flags=area`` does.
"""

from __future__ import annotations

import importlib.util
from typing import Any


def available() -> bool:
    """Whether ``av`` can be imported."""
    return importlib.util.find_spec("av") is not None


def version() -> str | None:
    """PyAV's version, or ``None`` without it."""
    if not available():
        return None
    import av

    return str(av.__version__)


class Stream:
    """The first video stream of a container, decoded frame by frame to packed gray
    (``channels`` 1) or RGB (3) bytes."""

    def __init__(self, path: str, channels: int) -> None:
        import av

        try:
            self._container: Any = av.open(str(path), metadata_errors="ignore")
        except (av.FFmpegError, OSError, UnicodeDecodeError) as e:
            raise ValueError(f"PyAV cannot open it: {e}") from None
        video = [s for s in self._container.streams if s.type == "video"]
        if not video:
            self._container.close()
            raise ValueError("the file holds no video stream")
        stream = video[0]
        stream.thread_type = "AUTO"
        ctx = stream.codec_context
        rate = stream.average_rate or stream.guessed_rate or stream.base_rate
        self.codec: str = str(ctx.name)
        self.width: int = int(ctx.width)
        self.height: int = int(ctx.height)
        self.fps: float = float(rate) if rate else 0.0
        self.declared_frames: int = int(stream.frames or 0)
        self.estimated: bool = False
        if self.declared_frames == 0 and stream.duration and stream.time_base and self.fps:
            seconds = float(stream.duration * stream.time_base)
            if 0 < seconds * self.fps < 1e9:
                self.declared_frames = round(seconds * self.fps)
                self.estimated = True
        self._format = "gray" if channels == 1 else "rgb24"
        self._size = (self.width, self.height)
        self._frames = self._container.decode(stream)

    def scale_to(self, width: int, height: int) -> None:
        """Deliver frames of ``width`` x ``height`` from now on."""
        self._size = (int(width), int(height))

    def read(self) -> tuple[float | None, bytes] | None:
        """The next frame in decoder output order: (presentation seconds, pixels), or
        ``None`` at the end (the container is then closed)."""
        try:
            frame = next(self._frames)
        except StopIteration:
            self._container.close()
            return None
        w, h = self._size
        # As the ffmpeg program converts: RGB by the stream's colour tags (PyAV's default),
        # gray by swscale's default matrix (BT.601), which the program uses for gray whatever
        # the tags say (BT.709 streams would otherwise come out ~2 levels darker).
        picture = frame.reformat(
            width=w,
            height=h,
            format=self._format,
            src_colorspace="ITU601" if self._format == "gray" else None,
            interpolation="AREA",
        )
        pixels = picture.to_ndarray()
        time = frame.time
        return (None if time is None else float(time)), pixels.tobytes()
