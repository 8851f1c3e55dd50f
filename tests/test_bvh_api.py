"""The Python BVH API: loading, FK, round trips and errors on bad input."""

from __future__ import annotations

import os
from pathlib import Path

import augmg
import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
DATA = Path(os.environ.get("AUGMG_DATA", REPO / ".." / "shared" / "data"))
MOCAP = sorted((DATA / "mocap").rglob("*.bvh"))

SMALL = """HIERARCHY
ROOT Hips
{
\tOFFSET 0 0 0
\tCHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
\tJOINT Leg
\t{
\t\tOFFSET 1 -2 0
\t\tCHANNELS 3 Zrotation Xrotation Yrotation
\t\tEnd Site
\t\t{
\t\t\tOFFSET 0 -3 0
\t\t}
\t}
}
MOTION
Frames: 2
Frame Time: 0.04
0 1 2 10 20 30 5 6 7
1 1 2 11 21 31 6 7 8
"""


def quat_rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate vectors v (..., 3) by unit quaternions q (..., 4) in w, x, y, z order."""
    w, u = q[..., :1], q[..., 1:]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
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


def numpy_fk(m: augmg.Motion) -> np.ndarray:
    t, r = m.local_translations(), m.local_rotations()
    pos = np.zeros_like(t)
    rot = np.zeros_like(r)
    for j, p in enumerate(m.parents):
        if p < 0:
            pos[:, j], rot[:, j] = t[:, j], r[:, j]
        else:
            pos[:, j] = pos[:, p] + quat_rotate(rot[:, p], t[:, j])
            rot[:, j] = quat_mul(rot[:, p], r[:, j])
    return pos


def euler_matrix(axes: str, degrees: list[float]) -> np.ndarray:
    out = np.eye(3)
    for axis, d in zip(axes, degrees, strict=True):
        c, s = np.cos(np.radians(d)), np.sin(np.radians(d))
        m = {
            "X": [[1, 0, 0], [0, c, -s], [0, s, c]],
            "Y": [[c, 0, s], [0, 1, 0], [-s, 0, c]],
            "Z": [[c, -s, 0], [s, c, 0], [0, 0, 1]],
        }[axis]
        out = out @ np.array(m)
    return out


def test_small_file_closed_form(tmp_path: Path) -> None:
    path = tmp_path / "small.bvh"
    path.write_text(SMALL)
    m = augmg.load_bvh(path)
    assert m.joint_names == ["Hips", "Leg"]
    assert m.parents == [-1, 0]
    assert m.frame_count == 2 and abs(m.fps - 25.0) < 1e-12
    world = m.world_positions()
    assert world.shape == (2, 2, 3) and world.dtype == np.float64
    for f, row in enumerate([[0, 1, 2, 10, 20, 30, 5, 6, 7], [1, 1, 2, 11, 21, 31, 6, 7, 8]]):
        hips = np.array(row[:3], float)
        leg = hips + euler_matrix("ZYX", row[3:6]) @ np.array([1.0, -2.0, 0.0])
        np.testing.assert_allclose(world[f, 0], hips, atol=1e-12)
        np.testing.assert_allclose(world[f, 1], leg, atol=1e-12)


@pytest.mark.parametrize("path", MOCAP, ids=lambda p: p.name)
def test_world_positions_match_numpy_fk_and_round_trip(path: Path, tmp_path: Path) -> None:
    m = augmg.load_bvh(path) if "Boxing" not in path.name else _load_warned(path)
    world = m.world_positions()
    assert world.shape == (m.frame_count, len(m.joint_names), 3)
    height = m.rest_height()
    assert np.abs(world - numpy_fk(m)).max() <= 1e-9 * height
    out = tmp_path / "again.bvh"
    m.to_bvh(out)
    back = augmg.load_bvh(out)
    again = tmp_path / "twice.bvh"
    back.to_bvh(again)
    twice = augmg.load_bvh(again)
    assert back.joint_names == m.joint_names and back.parents == m.parents
    for other in (back, twice):
        assert np.abs(other.world_positions() - world).max() <= 1e-5 * height
        dots = np.abs(np.sum(other.local_rotations() * m.local_rotations(), axis=-1))
        assert dots.min() > 1 - 1e-10


def _load_warned(path: Path) -> augmg.Motion:
    with pytest.warns(UserWarning, match="3069"):
        return augmg.load_bvh(path)


def test_boxing_frame_count_mismatch_warns_and_uses_rows() -> None:
    m = _load_warned(DATA / "mocap/assimp/Boxing_Toes.bvh")
    assert m.frame_count == 3070


def test_resample_halves_and_keeps_duration() -> None:
    m = augmg.load_bvh(DATA / "mocap/cmu_iclone/002_01.bvh")
    r = m.resample(30.0)
    assert r.frame_count == (m.frame_count - 1) // 2 + 1
    # 59.9988 fps: frame 2i of the source sits a hair after frame i at 30 fps.
    np.testing.assert_allclose(r.world_positions()[10], m.world_positions()[20], atol=0.05)


@pytest.mark.parametrize(
    ("text", "line", "needle"),
    [
        (SMALL[: SMALL.index("JOINT")], 6, "file ends inside the header"),
        (SMALL[:-8], 20, "cut inside frame 1"),
        (SMALL.replace("CHANNELS 3", "CHANNELS 4"), 9, "declares 4 channels"),
        (SMALL.replace("11 21", "11 x21"), 20, "is not a number"),
        (SMALL.replace("11 21", "11 NaN"), 20, "not finite"),
        (SMALL[: SMALL.index("MOTION")], 16, "before the MOTION section"),
        (SMALL[: SMALL.index("0 1 2")], 18, "no frames"),
        (SMALL.replace("Xrotation Yrotation\n", "Qrotation Yrotation\n"), 9, "unknown channel"),
    ],
    ids=[
        "cut-header",
        "cut-row",
        "channels-count",
        "non-numeric",
        "nan",
        "no-motion",
        "zero-frames",
        "unknown-channel",
    ],
)
def test_bad_input_names_file_and_line(tmp_path: Path, text: str, line: int, needle: str) -> None:
    path = tmp_path / "bad.bvh"
    path.write_text(text)
    with pytest.raises(augmg.BvhError, match=needle) as info:
        augmg.load_bvh(path)
    assert str(info.value).startswith(f"{path}:{line}:")
    assert isinstance(info.value, ValueError)


def test_binary_garbage_is_a_bvh_error(tmp_path: Path) -> None:
    path = tmp_path / "garbage.bvh"
    path.write_bytes(np.random.default_rng(0).integers(0, 256, 4096, dtype=np.uint8).tobytes())
    with pytest.raises(augmg.BvhError, match="garbage.bvh:"):
        augmg.load_bvh(path)


def test_missing_file_is_an_os_error(tmp_path: Path) -> None:
    with pytest.raises(OSError, match="nope.bvh"):
        augmg.load_bvh(tmp_path / "nope.bvh")


def test_from_arrays_validates_and_round_trips() -> None:
    m = augmg.load_bvh(DATA / "mocap/cmu_cgspeed/01_01.bvh").slice(0, 50)
    copy = augmg.Motion.from_arrays(
        m.joint_names,
        m.parents,
        m.offsets(),
        m.local_translations(),
        m.local_rotations(),
        m.fps,
        name="copy",
        channels=m.channels(),
        end_sites=m.end_sites(),
    )
    assert copy.name == "copy" and copy.end_sites() == m.end_sites()
    np.testing.assert_allclose(copy.world_positions(), m.world_positions(), atol=1e-12)
    with pytest.raises(ValueError, match="parent"):
        augmg.Motion.from_arrays(
            ["a"],
            [3],
            np.zeros((1, 3)),
            np.zeros((1, 1, 3)),
            np.tile([1.0, 0, 0, 0], (1, 1, 1)),
            30.0,
        )
    with pytest.raises(ValueError, match="quaternion"):
        augmg.Motion.from_arrays(
            ["a"], [-1], np.zeros((1, 3)), np.zeros((1, 1, 3)), np.zeros((1, 1, 4)), 30.0
        )
