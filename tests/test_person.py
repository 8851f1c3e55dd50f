"""The performer tracker and the person-centred view on the shared real clips (issue 13, 5).

The reference is independent of the tracker: BlazePose keypoints found at the video's native
size from the moving region (``estimate_pose_in_video``), whose pelvis must lie in the tracked
box. Each clip also gets a check-frame strip with the box, under ``AUGMG_REPORT_DIR`` (default
``/tmp/augmg_person``), and a recogniser with the person view reads it without error.
"""

from __future__ import annotations

import os
from pathlib import Path

import augmg
import numpy as np
import pytest
from augmg.images import write_png
from augmg.recognition import person_view

CLIPS = (*(f"pose2sim_single/cam0{i}.mp4" for i in range(1, 5)), "sports2d/demo.mp4")
REPORT = Path(os.environ.get("AUGMG_REPORT_DIR", "/tmp/augmg_person"))


def strip(frames: np.ndarray, corners: np.ndarray, picks: np.ndarray) -> np.ndarray:
    """RGB tiles of ``frames[picks]`` with the boxes drawn in red, four per row."""
    h, w = frames.shape[1:]
    tiles = []
    for t in picks:
        img = np.repeat(frames[t][:, :, None], 3, axis=2)
        x0, y0, x1, y1 = np.clip(np.round(corners[t]), 0, [w - 1, h - 1, w - 1, h - 1]).astype(int)
        img[y0 : y1 + 1, [x0, x1]] = (255, 40, 40)
        img[[y0, y1], x0 : x1 + 1] = (255, 40, 40)
        tiles.append(img)
    tiles += [np.zeros_like(tiles[0])] * (-len(tiles) % 4)
    rows = [np.concatenate(tiles[i : i + 4], axis=1) for i in range(0, len(tiles), 4)]
    return np.concatenate(rows)


@pytest.mark.parametrize("name", CLIPS)
def test_the_performer_is_followed_in_real_clips(data_dir: Path, name: str) -> None:
    path = data_dir / "video" / name
    video = augmg.load_video(path)
    track = person_view(video.frames)
    n, h, w = video.frames.shape
    assert track.view.shape == (n, 112, 112) and track.boxes.shape == (n, 4)
    cx, cy, bw, bh = track.boxes.T
    assert np.isfinite(track.boxes).all() and (bw > 0).all() and (bh > 0).all()
    assert ((0 <= cx) & (cx < w) & (0 <= cy) & (cy < h)).all(), "a box centre left the frame"
    # Boxes are the performer's height, not the whole frame.
    assert np.median(bh) < 0.8 * h

    corners = track.corners()
    picks = np.linspace(0, n - 1, 8).round().astype(int)
    native = augmg.load_video(path, size=None, fps=None)
    model = data_dir / "models" / "pose_landmark_full.onnx"
    found = []
    for t in picks:
        frame = min(round(t / video.fps * native.fps), native.frame_count - 1)
        pelvis = augmg.estimate_pose_in_video(path, frame, model=model).body()["pelvis"]
        px, py = video.placement.to_frame(*pelvis)
        x0, y0, x1, y1 = corners[t]
        mx, my = 0.25 * (x1 - x0), 0.25 * (y1 - y0)
        found.append(x0 - mx <= px <= x1 + mx and y0 - my <= py <= y1 + my)
    REPORT.mkdir(parents=True, exist_ok=True)
    out = write_png(REPORT / f"person_{Path(name).parent.name}_{Path(name).stem}.png",
                    strip(video.frames, corners, picks))  # fmt: skip
    print(f"{name}: pelvis in the tracked box in {sum(found)}/{len(found)} frames, strip {out}")
    assert sum(found) >= 5, f"{name}: pelvis outside the box at frames {picks[~np.array(found)]}"


def test_a_person_view_recogniser_reads_real_clips(data_dir: Path) -> None:
    """Trained on synthetic figures (a slide and a bob), it runs on real footage of any length."""

    def figure(action: str, n: int = 60) -> np.ndarray:
        frames = np.tile(np.linspace(40, 120, 160, dtype=np.uint8), (n, 120, 1))
        for t in range(n):
            x, y = (20 + 2 * t, 50) if action == "slide" else (70, 40 + abs(t % 10 - 5) * 3)
            frames[t, y : y + 40, x : x + 12] = 230
        return frames

    model = augmg.ActionRecognizer.train(
        [figure("slide"), figure("bob")], [["slide"] * 60, ["bob"] * 60],
        person="silhouette", branching=3, depth=1,
    )  # fmt: skip
    for name in CLIPS:
        video = augmg.load_video(data_dir / "video" / name)
        read = model.predict(video.frames)
        assert len(read.labels) == video.frame_count
        assert set(read.labels) <= {"slide", "bob"}
