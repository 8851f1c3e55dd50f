"""A mocap library of any size made from the shared clips of one skeleton, for scale runs.

Every clip of the library is a variant of a shared clip, so that no two frames repeat: a
random stretch of the source, time-warped (its speed drifting smoothly between 0.8x and
1.25x), mirrored left to right half of the time, turned about the vertical and moved on
the floor, with smooth per-joint rotation noise of about a degree. Seeded: the same
arguments give the same library.

    from tools.scale_library import scale_library
    clips = scale_library(sources, frames=100_000, seed=0)
"""

from __future__ import annotations

from collections.abc import Sequence

import augmg
import numpy as np

#: Frames per library clip (before the time warp), the longest stretch taken from a source.
CLIP_FRAMES = (240, 1200)
#: Rotation noise amplitude, radians (about a degree).
NOISE = 0.02


def _qmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product of (..., 4) quaternions (w, x, y, z)."""
    aw, ax, ay, az = np.moveaxis(a, -1, 0)
    bw, bx, by, bz = np.moveaxis(b, -1, 0)
    return np.stack(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ],
        axis=-1,
    )


def _axis_angle(v: np.ndarray) -> np.ndarray:
    """Quaternions of rotation vectors (..., 3)."""
    angle = np.linalg.norm(v, axis=-1, keepdims=True)
    half = 0.5 * angle
    axis = np.divide(v, angle, out=np.zeros_like(v), where=angle > 1e-12)
    return np.concatenate([np.cos(half), np.sin(half) * axis], axis=-1)


def _smooth_noise(rng: np.random.Generator, frames: int, shape: tuple[int, ...]) -> np.ndarray:
    """Noise of unit amplitude varying over about a second: a few random sinusoids."""
    t = np.arange(frames)[:, None] / 30.0
    out = np.zeros((frames, *shape))
    for _ in range(3):
        freq = rng.uniform(0.2, 1.5, size=shape)
        phase = rng.uniform(0, 2 * np.pi, size=shape)
        out += np.sin(2 * np.pi * freq * t.reshape(-1, *[1] * len(shape)) + phase)
    return out / 3.0


def _time_warp(rng: np.random.Generator, frames: int) -> np.ndarray:
    """Source times (in frames) of a warped clip: speed drifting between 0.8x and 1.25x."""
    speed = np.exp(np.log(1.25) * _smooth_noise(rng, 4 * frames, ()))
    times = np.concatenate([[0.0], np.cumsum(speed)])
    return times[times <= frames - 1]


def _resample(rot: np.ndarray, trans: np.ndarray, times: np.ndarray) -> tuple[np.ndarray, ...]:
    """Rotations (nlerp, hemisphere-aligned) and translations (lerp) at fractional frames."""
    lo = np.floor(times).astype(int)
    hi = np.minimum(lo + 1, len(rot) - 1)
    u = (times - lo)[:, None, None]
    a, b = rot[lo], rot[hi]
    b = np.where((a * b).sum(-1, keepdims=True) < 0, -b, b)
    q = (1 - u) * a + u * b
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    return q, (1 - u) * trans[lo] + u * trans[hi]


def variant(source: augmg.Motion, rng: np.random.Generator, name: str) -> augmg.Motion:
    """One library clip from `source` (see the module docs)."""
    n = source.frame_count
    length = int(rng.integers(min(CLIP_FRAMES[0], n), min(CLIP_FRAMES[1], n) + 1))
    start = int(rng.integers(0, n - length + 1))
    rot = source.local_rotations()[start : start + length]
    trans = source.local_translations()[start : start + length]
    offsets = source.offsets().copy()
    rot, trans = _resample(rot, trans, _time_warp(rng, length))
    frames, joints = rot.shape[:2]
    noise = _axis_angle(NOISE * _smooth_noise(rng, frames, (joints, 3)))
    rot = _qmul(rot, noise)
    if rng.random() < 0.5:
        # Mirror x -> -x: positions flip x, rotations R -> M R M (quaternion y, z negated).
        rot = rot * np.array([1.0, 1.0, -1.0, -1.0])
        trans = trans * np.array([-1.0, 1.0, 1.0])
        offsets = offsets * np.array([-1.0, 1.0, 1.0])
    yaw = rng.uniform(-np.pi, np.pi)
    turn = _axis_angle(np.array([0.0, yaw, 0.0]))
    c, s = np.cos(yaw), np.sin(yaw)
    root = trans[:, 0].copy()
    shift = rng.uniform(-2.0, 2.0, size=2) * source.rest_height()
    trans[:, 0, 0] = c * root[:, 0] + s * root[:, 2] + shift[0]
    trans[:, 0, 2] = -s * root[:, 0] + c * root[:, 2] + shift[1]
    rot[:, 0] = _qmul(np.broadcast_to(turn, rot[:, 0].shape), rot[:, 0])
    return augmg.Motion.from_arrays(
        source.joint_names,
        source.parents,
        offsets,
        np.ascontiguousarray(trans),
        np.ascontiguousarray(rot),
        source.fps,
        name=name,
        channels=source.channels(),
        end_sites=source.end_sites(),
    )


def scale_library(
    sources: Sequence[augmg.Motion], frames: int, seed: int = 0
) -> list[augmg.Motion]:
    """Variants of `sources` (one skeleton, same frame rate) until `frames` frames in all;
    the last clip is cut to make the total exact."""
    if not sources:
        raise ValueError("scale_library needs at least one source clip")
    rng = np.random.default_rng(seed)
    out: list[augmg.Motion] = []
    total = 0
    while total < frames:
        src = sources[int(rng.integers(len(sources)))]
        clip = variant(src, rng, f"{src.name or 'clip'}~{len(out)}")
        if total + clip.frame_count > frames:
            clip = clip.slice(0, frames - total)
        out.append(clip)
        total += clip.frame_count
    return out
