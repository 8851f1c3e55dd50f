"""The Reference Video section's movie clips as the sections read them: where a clip's footage
frames fall on the scene's timeline, and what a job needs of a clip (read on the main thread)."""

import math
import os
from dataclasses import dataclass

import bpy

from . import markers
from .scene import scene_fps

_EPS = 1e-6


@dataclass(frozen=True)
class ClipTiming:
    """Where a clip's footage frames fall on the scene's timeline."""

    start: int  # scene frame showing clip frame 1 (the clip's Start Frame)
    offset: int  # the clip's Frame Offset: footage frame shown at the start frame
    clip_fps: float
    scene_fps: float
    mapping: str  # "TIME" or "CLIP" (see video.props.FRAME_MAPPINGS)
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

    def footage_frame(self, frame):
        """The footage frame (0-based) scene ``frame`` shows: the last one starting at or
        before it. Raises ValueError outside the clip."""
        if self.mapping == "CLIP":
            j = int(frame) - self.start + self.offset
        else:
            j = int(
                math.floor(
                    self.offset + (frame - self.start) * self.clip_fps / self.scene_fps + _EPS
                )
            )
        if not 0 <= j < self.duration:
            raise ValueError(
                f"scene frame {frame} is outside the clip (its scene frames are "
                f"{self.first}-{self.last})"
            )
        return j

    @property
    def first(self):
        """First scene frame of the footage."""
        return self.scene_frame_int(0)

    @property
    def last(self):
        """Last scene frame of the footage."""
        return self.scene_frame_int(max(self.duration - 1, 0))


def clip_file(clip):
    """What the decoder reads for ``clip``: its movie file, or the folder of its images."""
    path = os.path.abspath(bpy.path.abspath(clip.filepath, library=clip.library))
    if clip.source == "SEQUENCE":
        return os.path.dirname(path)
    return path


def clip_timing(clip, scene, mapping):
    """The :class:`ClipTiming` of movie clip ``clip`` on ``scene`` by frame ``mapping``."""
    return ClipTiming(
        start=int(clip.frame_start),
        offset=int(clip.frame_offset),
        clip_fps=float(clip.fps),
        scene_fps=float(scene_fps(scene)),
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
    return ClipInput(clip.name, path, float(clip.fps), timing, tuple(markers.label_markers(scene)))


def active_item(scene):
    """The Reference Video section's active clip list entry (None when there is none)."""
    s = scene.augmg_video
    return s.clips[s.clip_index] if 0 <= s.clip_index < len(s.clips) else None
