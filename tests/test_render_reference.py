"""The labelled reference-video renderer (tools/render): clip sequencing without Blender,
then real Workbench renders from two viewpoints decoded back with ``augmg.load_video``."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import augmg
import numpy as np
import pytest

from tools import render

REPO = Path(__file__).resolve().parents[1]
DATA = Path(os.environ.get("AUGMG_DATA", REPO / ".." / "shared" / "data"))
DM = DATA / "mocap" / "deepmimic" / "bvh"

CLIPS = [(DM / "humanoid3d_walk.bvh", "walk"), (DM / "humanoid3d_punch.bvh", "punch", (0, 45))]


def test_performance_concatenates_labels_and_segments() -> None:
    perf = render.build_performance(CLIPS, fps=20.0)
    walk = augmg.load_bvh(CLIPS[0][0]).resample(20.0).frame_count
    punch = augmg.load_bvh(CLIPS[1][0]).slice(0, 45).resample(20.0).frame_count
    assert perf.frame_count == walk + punch == len(perf.labels)
    assert perf.labels == ["walk"] * walk + ["punch"] * punch
    assert [(s["start"], s["end"], s["label"]) for s in perf.label_segments] == [
        (0, walk, "walk"),
        (walk, walk + punch, "punch"),
    ]
    # 13 joints + 5 end sites; Z up: the head end site is the highest point at frame 0.
    assert perf.positions.shape == (perf.frame_count, 18, 3)
    assert perf.point_names[int(np.argmax(perf.positions[0, :, 2]))] == "neck_end"
    assert {s.kind for s in perf.segments} == {"torso", "head", "arm", "leg"}


def test_clips_continue_where_the_last_ended() -> None:
    perf = render.build_performance(CLIPS, fps=20.0)
    root = perf.root_track
    b = perf.label_segments[1]["start"]
    # The first clip starts at the origin facing -Y (so "front" sees the face).
    assert np.allclose(root[0, :2], 0.0)
    lat = perf.positions[0, [10, 5]].mean(0) - perf.positions[0, [7, 3]].mean(0)  # left - right
    assert math.degrees(math.atan2(-lat[0], lat[1])) == pytest.approx(-90.0, abs=1e-6)
    # On the floor the root moves on by one walking step, not a jump back to the origin.
    step = np.linalg.norm(root[b, :2] - root[b - 1, :2])
    usual = np.linalg.norm(np.diff(root[:b, :2], axis=0), axis=1).max()
    assert step <= usual + 1e-9
    assert np.linalg.norm(root[b - 1, :2]) > 0.5  # the walk went somewhere


def test_crossfade_shortens_and_blends() -> None:
    hard = render.build_performance(CLIPS, fps=20.0)
    soft = render.build_performance(CLIPS, fps=20.0, crossfade=4)
    assert soft.frame_count == hard.frame_count - 4
    assert len(soft.labels) == soft.frame_count
    b = soft.label_segments[1]["start"]
    assert soft.labels[b - 1] == "walk" and soft.labels[b] == "punch"

    def jumps(perf):  # largest joint step between consecutive frames, metres
        return np.linalg.norm(np.diff(perf.positions, axis=0), axis=-1).max(axis=1)

    seam = jumps(hard)[hard.label_segments[1]["start"] - 1]
    assert seam > 0.4  # a hard cut: the pose jumps
    assert jumps(soft)[b - 6 : b + 4].max() < 0.5 * seam


def test_views_and_camera_fit() -> None:
    assert render.parse_view("front") == ("front", 0.0)
    assert render.parse_view("left") == ("left", 90.0)
    assert render.parse_view("right") == ("right", 270.0)
    assert render.parse_view("-45") == ("az315", 315.0)
    assert render.parse_view(30) == ("az30", 30.0)
    with pytest.raises(ValueError):
        render.parse_view("top")
    perf = render.build_performance(CLIPS, fps=20.0)
    front = render.place_camera(perf.positions, 0.0, (160, 120))
    left = render.place_camera(perf.positions, 90.0, (160, 120))
    # Front stands on -Y, left on +X (the performer's left while facing -Y).
    c = perf.positions.reshape(-1, 3).mean(0)
    assert front.matrices[0, 1, 3] < c[1] - 1.0 and abs(front.matrices[0, 0, 3] - c[0]) < 1.0
    assert left.matrices[0, 0, 3] > c[0] + 1.0
    track = render.place_camera(perf.positions, 0.0, (160, 120), mode="track")
    assert track.distance < front.distance  # following the root needs less room
    assert not np.allclose(track.matrices[0, :3, 3], track.matrices[-1, :3, 3])


def silhouette(frames: np.ndarray) -> np.ndarray:
    """Pixels brighter than the dark background, per frame (fraction of the frame)."""
    return (frames > 90).mean(axis=(1, 2))


@pytest.mark.blender
def test_render_two_views_decode_with_labels(tmp_path: Path) -> None:
    pytest.importorskip("bpy")
    out = tmp_path / "ref"
    manifest = render.render_reference(CLIPS, out, views=["front", "left"], check_frames=2)
    perf = render.build_performance(CLIPS, fps=20.0)
    n = perf.frame_count
    assert manifest["frames"] == n and [v["viewpoint"] for v in manifest["views"]] == [
        "front",
        "left",
    ]
    videos = {}
    for view in ("front", "left"):
        info = json.loads((out / f"{view}.json").read_text())
        assert info["frames"] == n and info["fps"] == 20.0
        assert info["labels"] == perf.labels
        assert info["viewpoint"] == view
        assert info["azimuth_deg"] == {"front": 0.0, "left": 90.0}[view]
        assert [s["label"] for s in info["segments"]] == ["walk", "punch"]
        assert info["render_frames_per_second"] > 0
        v = augmg.load_video(out / info["video"], size=None, fps=None)
        assert v.frames.shape == (n, 120, 160)
        assert v.fps == pytest.approx(20.0)
        area = silhouette(v.frames)
        assert area.min() > 0.005 and area.max() < 0.5, (area.min(), area.max())
        # Something moves in every stretch of a second.
        diff = np.abs(np.diff(v.frames.astype(np.int16), axis=0)).mean(axis=(1, 2))
        assert np.all(np.convolve(diff, np.ones(20), "valid") > 0)
        # The check stills are the video's frames.
        for name in info["check_frames"]:
            f = int(Path(name).stem.rsplit("_", 1)[1])
            still = augmg.load_video(out / name, size=None, fps=None).frames[0]
            assert np.abs(still.astype(int) - v.frames[f]).mean() < 2.0
        videos[view] = v.frames
    differ = np.abs(videos["front"].astype(np.int16) - videos["left"]).mean()
    assert differ > 1.0, differ


@pytest.mark.blender
def test_render_png_sequence_with_azimuth(tmp_path: Path) -> None:
    pytest.importorskip("bpy")
    out = tmp_path / "png"
    clips = [(DM / "humanoid3d_kick.bvh", "kick", (0, 20))]
    manifest = render.render_reference(
        clips, out, views=[45], size=(96, 72), video_format="png", camera="track", check_frames=0
    )
    view = manifest["views"][0]
    assert view["viewpoint"] == "az45" and view["video"] == "az45/%04d.png"
    info = json.loads((out / "az45.json").read_text())
    v = augmg.load_video(out / "az45", size=None, fps=None, sequence_fps=info["fps"])
    assert v.frames.shape == (info["frames"], 72, 96) and v.fps == info["fps"]
    assert set(info["labels"]) == {"kick"}
    assert silhouette(v.frames).min() > 0.01


@pytest.mark.blender
def test_blender_decodes_a_movie_for_load_video(tmp_path: Path) -> None:
    """The fallback for a Blender without the ffmpeg program: Blender's own FFmpeg."""
    pytest.importorskip("bpy")
    import subprocess

    # Frame n is flat gray 16 + 10 n (video range): the frame index is in the picture.
    movie = tmp_path / "clip.mp4"
    subprocess.run(
        ["ffmpeg", "-v", "error", "-nostdin", "-y", "-f", "lavfi", "-i",
         "color=c=black:s=320x180:r=25,format=yuv420p,geq=lum='16+N*10':cb=128:cr=128",
         "-frames:v", "20", "-c:v", "libx264", "-pix_fmt", "yuv420p", str(movie)],
        check=True,
    )  # fmt: skip
    from tools.render.transcode import load_movie_with_blender

    v = load_movie_with_blender(movie, tmp_path / "frames", fps=None)
    info = json.loads((tmp_path / "frames" / "frames.json").read_text())
    assert (info["frames"], info["fps"]) == (20, 25.0)
    ours = augmg.load_video(movie, fps=None)
    assert v.frames.shape == ours.frames.shape == (20, 120, 160)
    # Letterboxed alike (16:9 into 4:3: bars of 15 rows) and frame for frame the same.
    assert v.frames[:, :14].max() < 4 and ours.frames[:, :15].max() == 0
    centre = v.frames[:, 60, 80].astype(int)
    assert np.abs(centre - ours.frames[:, 60, 80]).max() <= 2
    assert np.all(np.diff(centre) > 5)
