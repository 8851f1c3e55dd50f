"""Video input through the Python API: frame counts against ffprobe, presentation order
against ffmpeg's own `select`, resampling, AVI and image sequences, clear errors, GIL; PyAV
(the default where it is installed) with no ffmpeg program against the program's frames."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path

import augmg
import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
DATA = Path(os.environ.get("AUGMG_DATA", REPO / ".." / "shared" / "data"))
VIDEOS = sorted((DATA / "video").rglob("*.mp4"))
HAVE_FFMPEG = shutil.which("ffmpeg") is not None and shutil.which("ffprobe") is not None
BACKENDS = ["pyav", "cli"]

pytestmark = pytest.mark.skipif(not HAVE_FFMPEG, reason="needs the ffmpeg and ffprobe programs")


def run(*cmd: str) -> bytes:
    return subprocess.run(cmd, check=True, capture_output=True).stdout


def ffprobe(path: Path, entries: str, *extra: str) -> list[str]:
    """Values of ``-show_entries stream=<entries>`` for the first video stream."""
    out = run("ffprobe", "-v", "error", *extra, "-select_streams", "v:0",
              "-show_entries", f"stream={entries}", "-of", "csv=p=0", str(path))  # fmt: skip
    return out.decode().strip().split(",")


def ffprobe_count(path: Path, decode: bool = False) -> tuple[int, float]:
    """Frames ffprobe reports (the container's count, or with ``-count_frames`` the frames
    it decodes) and the average rate."""
    if decode:
        rate, n = ffprobe(path, "avg_frame_rate,nb_read_frames", "-count_frames")
    else:
        rate, n = ffprobe(path, "avg_frame_rate,nb_frames")
    num, den = rate.split("/")
    return int(n), float(num) / float(den)


def ffmpeg_frames(path: Path, ks: list[int]) -> np.ndarray:
    """Display-order frames ``ks`` (sorted) as RGB by ffmpeg's ``select`` filter, one decode."""
    w, h = map(int, ffprobe(path, "width,height"))
    expr = "+".join(f"eq(n\\,{k})" for k in ks)
    raw = run("ffmpeg", "-v", "error", "-nostdin", "-i", str(path), "-map", "0:v:0",
              "-vf", f"select={expr}", "-fps_mode", "passthrough", "-pix_fmt", "rgb24",
              "-f", "rawvideo", "pipe:1")  # fmt: skip
    return np.frombuffer(raw, np.uint8).reshape(len(ks), h, w, 3)


def test_shared_videos_are_there() -> None:
    if not VIDEOS:
        pytest.fail(f"no shared videos under {DATA}")
    assert len(VIDEOS) == 5


def test_pyav_is_the_default_decoder_here() -> None:
    """The venvs install PyAV as the Blender extension bundles it, so ``auto`` reads through it."""
    info = augmg.video_backends()
    assert info["native"] is False and info["pyav"] == "18.1.1" and info["default"] == "pyav"
    assert augmg.load_video(VIDEOS[0], size=(16, 12)).source.backend == "pyav"


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("path", VIDEOS, ids=lambda p: p.stem)
def test_frame_counts_match_ffprobe(path: Path, backend: str) -> None:
    expected, fps = ffprobe_count(path)
    native = augmg.load_video(path, size=(32, 24), fps=None, backend=backend)  # type: ignore[arg-type]
    assert native.source.backend == {"pyav": "pyav", "cli": "ffmpeg-cli"}[backend]
    assert native.frame_count == expected == native.source.frame_count
    assert native.frames.shape == (expected, 24, 32) and native.frames.dtype == np.uint8
    assert native.source.fps == pytest.approx(fps)
    assert native.fps == pytest.approx(fps)
    # Presentation order: source times strictly increase by one frame.
    assert np.allclose(np.diff(native.source_times), 1.0 / fps, atol=1e-3)


def test_decoded_count_matches_ffprobe_count_frames() -> None:
    path = DATA / "video" / "pose2sim_single" / "cam03.mp4"
    assert (
        augmg.load_video(path, size=(32, 24), fps=None).frame_count == ffprobe_count(path, True)[0]
    )


def test_resampling_picks_the_nearest_frames() -> None:
    path = DATA / "video" / "pose2sim_single" / "cam02.mp4"  # VP9, 100 frames at 60 fps
    native = augmg.load_video(path, fps=None)
    work = augmg.load_video(path)  # the default: 160x120 at 20 fps, gray
    assert work.frames.shape == (34, 120, 160) and work.fps == 20.0 and work.gray
    assert list(work.source_indices[:4]) == [0, 3, 6, 9]
    assert np.array_equal(work.frames, native.frames[work.source_indices])
    assert work.source.codec == "vp9" and (work.source.width, work.source.height) == (1080, 1920)
    for fps, count in [(25.0, 42), (90.0, 150)]:
        v = augmg.load_video(path, size=(16, 12), fps=fps)
        assert v.frame_count == count == int(np.ceil(100 / 60 * fps - 1e-6))
        t = np.arange(count) / fps
        assert np.all(np.abs(native.source_times[v.source_indices] - t) <= 0.5 / 60 + 1e-4)


def test_b_frames_come_out_in_display_order() -> None:
    path = DATA / "video" / "pose2sim_single" / "cam01.mp4"  # H.264 High, has_b_frames=2
    ks = [1, 2, 37, 38, 50]
    ours = augmg.video_frames_rgb(path, ks)
    assert ours.shape == (len(ks), 1920, 1080, 3)
    ref = ffmpeg_frames(path, ks).astype(np.int16)
    for i, k in enumerate(ks):
        same = np.abs(ours[i].astype(np.int16) - ref[i]).mean()
        assert same < 1.0, (k, same)
        other = np.abs(ours[i - 1 if i else i + 1].astype(np.int16) - ref[i]).mean()
        assert other > same + 0.2, (k, same, other)
    one = augmg.video_frame_rgb(path, 37)
    assert np.array_equal(one, ours[2])


def test_letterbox_keeps_the_aspect_ratio(tmp_path: Path) -> None:
    path = make(tmp_path, "wide.mp4", "-s", "320x180", "-c:v", "libx264")  # 16:9 into 4:3
    v = augmg.load_video(path)
    p = v.placement
    assert (p.content_width, p.content_height) == (160, 90) and p.offset_y == 15
    assert v.frames[:, :15].max() == 0 and v.frames[:, 105:].max() == 0
    assert v.frames[:, 15:105].mean() > 20
    assert p.to_frame(320, 180) == pytest.approx((160, 105))
    s = augmg.load_video(path, fit="stretch")
    assert s.placement.content_height == 120 and s.frames[:, :15].max() > 0
    rgb = augmg.load_video(path, gray=False)
    assert rgb.frames.shape == (v.frame_count, 120, 160, 3) and not rgb.gray
    portrait = augmg.load_video(DATA / "video" / "pose2sim_single" / "cam01.mp4", fps=5.0)
    assert portrait.placement.content_width == 68 and portrait.frames[:, :, :46].max() == 0


def make(tmp: Path, name: str, *args: str) -> Path:
    out = tmp / name
    subprocess.run(
        [
            "ffmpeg",
            "-v",
            "error",
            "-nostdin",
            "-y",
            "-f",
            "lavfi",
            "-i",
            "testsrc=size=320x240:rate=25",
            "-frames:v",
            "30",
            *args,
            str(out),
        ],
        check=True,
    )
    return out


def test_avi_and_image_sequences(tmp_path: Path) -> None:
    avi = make(tmp_path, "clip.avi", "-c:v", "mjpeg")
    v = augmg.load_video(avi, size=None, fps=None)
    assert v.frames.shape == (30, 240, 320) and v.fps == 25.0
    assert augmg.load_video(avi).frame_count == 24  # 1.2 s at 20 fps
    seq = tmp_path / "seq"
    seq.mkdir()
    make(seq, "f_%03d.png")
    (seq / "labels.json").write_text("{}")  # not an image: ignored
    a = augmg.load_video(seq, size=None, fps=None, sequence_fps=25.0)
    b = augmg.load_video(seq / "f_%03d.png", size=None, fps=None)
    assert a.frame_count == 30 and a.source.kind == "image_sequence"
    assert np.array_equal(a.frames, b.frames)
    # The PNGs hold the same pictures as the (lossy) AVI.
    assert np.abs(a.frames.astype(int) - v.frames.astype(int)).mean() < 3.0


@pytest.mark.parametrize("backend", BACKENDS)
def test_truncated_and_garbage_files_raise_video_error(tmp_path: Path, backend: str) -> None:
    cases = []
    for name in ["pose2sim_single/cam01.mp4", "pose2sim_single/cam02.mp4"]:
        data = (DATA / "video" / name).read_bytes()
        half = tmp_path / f"half_{Path(name).name}"
        half.write_bytes(data[: len(data) // 2])
        cases.append(half)
    garbage = tmp_path / "garbage.mp4"
    garbage.write_bytes(np.random.default_rng(0).integers(0, 256, 100_000, np.uint8).tobytes())
    cases += [garbage, tmp_path / "missing.mp4"]
    b: dict = {"backend": backend}
    for path in cases:
        with pytest.raises(augmg.VideoError) as err:
            augmg.load_video(path, **b)
        msg = str(err.value)
        assert str(path) in msg and "frame" in msg, msg
        assert isinstance(err.value, ValueError)
    # cam02 keeps its index at the front: the error names the frame where the data ends.
    with pytest.raises(augmg.VideoError, match=r"frame 5[0-9]"):
        augmg.load_video(cases[1], fps=None, **b)
    # Frames before the damage can still be read one by one.
    assert augmg.video_frame_rgb(cases[1], 10, **b).shape == (1920, 1080, 3)
    small = make(tmp_path, "small.mp4", "-s", "64x48", "-c:v", "libx264")
    with pytest.raises(augmg.VideoError, match="frame 30: out of range"):
        augmg.video_frame_rgb(small, 30, **b)


NO_PROGRAM_DECODE = """
import shutil, sys
import numpy as np
import augmg
assert shutil.which("ffmpeg") is None and shutil.which("ffprobe") is None
info = augmg.video_backends()
assert info["cli"] is False and info["default"] == "pyav", info
out = {}
for i, path in enumerate(sys.argv[2:]):
    gray = augmg.load_video(path)
    rgb = augmg.load_video(path, gray=False)
    assert gray.source.backend == rgb.source.backend == "pyav"
    out[f"gray{i}"], out[f"rgb{i}"] = gray.frames, rgb.frames
    out[f"idx{i}"] = gray.source_indices
    out[f"full{i}"] = augmg.video_frames_rgb(path, [0, gray.source.frame_count - 1])
np.savez(sys.argv[1], **out)
"""


def test_every_shared_video_decodes_through_pyav_without_the_ffmpeg_programs(
    tmp_path: Path,
) -> None:
    """With no ffmpeg/ffprobe on PATH (and no AUGMG_FFMPEG), ``auto`` decodes every shared
    video through PyAV; its frames are the program's within rounding (same source frames,
    mean difference under 0.1 level; the native-size RGB frames identical)."""
    env = {k: v for k, v in os.environ.items() if not k.startswith("AUGMG_FF")}
    env["PATH"] = str(tmp_path / "empty")
    (tmp_path / "empty").mkdir()
    out = tmp_path / "frames.npz"
    paths = [str(p) for p in VIDEOS]
    subprocess.run([sys.executable, "-c", NO_PROGRAM_DECODE, str(out), *paths], check=True, env=env)
    got = np.load(out)
    for i, path in enumerate(paths):
        for gray in (True, False):
            ref = augmg.load_video(path, gray=gray, backend="cli")
            ours = got[f"gray{i}" if gray else f"rgb{i}"]
            assert ours.shape == ref.frames.shape, path
            d = np.abs(ours.astype(np.int16) - ref.frames.astype(np.int16))
            assert d.mean() < 0.1 and d.max() <= 8, (path, gray, d.mean(), d.max())
        assert np.array_equal(got[f"idx{i}"], ref.source_indices)
        full = augmg.video_frames_rgb(path, [0, ref.source.frame_count - 1], backend="cli")
        assert np.array_equal(got[f"full{i}"], full), path


def test_bad_arguments() -> None:
    path = DATA / "video" / "pose2sim_single" / "cam01.mp4"
    with pytest.raises(ValueError, match="fit"):
        augmg.load_video(path, fit="squash")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="backend"):
        augmg.load_video(path, backend="gpu")  # type: ignore[arg-type]
    with pytest.raises(augmg.VideoError, match="working size"):
        augmg.load_video(path, size=(0, 10))
    with pytest.raises(augmg.VideoError, match="indices"):
        augmg.video_frames_rgb(path, [-1])
    with pytest.raises(ValueError, match="backend"):
        augmg.load_video(path, backend="external")  # type: ignore[arg-type]
    info = augmg.video_backends()
    assert info["cli"] is True and info["default"] in ("native", "pyav", "cli")


def test_decoding_releases_the_gil() -> None:
    path = DATA / "video" / "pose2sim_single" / "cam04.mp4"
    done = threading.Event()
    result: list = []

    def work() -> None:
        result.append(augmg.load_video(path, fps=None))
        done.set()

    ticks = 0
    t = threading.Thread(target=work)
    start = time.perf_counter()
    t.start()
    while not done.is_set():
        ticks += 1
        time.sleep(0.002)
    t.join()
    elapsed = time.perf_counter() - start
    assert result[0].frame_count == 100
    # With the GIL held for the whole decode this loop could not run at all.
    assert ticks > 0.2 * elapsed / 0.002, (ticks, elapsed)
