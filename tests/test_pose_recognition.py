"""The pose recogniser (issue 13's second method): trained on mocap seen by virtual cameras,
read against another renderer's labelled joints, and used through the one ActionRecognizer
API (save/load, evaluate, errors) and on a real clip through BlazePose."""

from __future__ import annotations

import json
import os
from pathlib import Path

import augmg
import numpy as np
import pytest
from augmg import _native
from augmg.recognition import TRACK_JOINTS, ActionRecognizer, joint_track, person_view

from tools.render import sources

# foreign_dev's joints3d columns for the track joints.
FOREIGN = {"pelvis": "root", "neck": "neck"} | {
    f"{s}_{j}": f"{s}_{k}"
    for s in ("left", "right")
    for j, k in (("shoulder", "shoulder"), ("hip", "hip"), ("elbow", "elbow"),
                 ("wrist", "elbow.tail"), ("knee", "knee"), ("ankle", "ankle"))
}  # fmt: skip


@pytest.fixture(scope="module")
def model(data_dir: Path) -> ActionRecognizer:
    """DeepMimic's labelled clips, 8 cameras x 2 elevations (fewer than the defaults' 36
    views, to keep the test short)."""
    library = sources.load_source_library("deepmimic", data_dir)
    motions = [m for clips in library.values() for m in clips]
    labels = [a for a, clips in library.items() for _ in clips]
    return ActionRecognizer.train_mocap(
        motions, labels, azimuth_step=45, elevation_max=10, svm_sample=8000
    )


def foreign_tracks(root: Path) -> list[tuple[np.ndarray, list[str]]]:
    """foreign_dev's true 3D joints through each view's own camera matrix, with its labels."""
    folder = root / "foreign_dev"
    j = json.loads((folder / "actorE_perf5.joints3d.json").read_text())
    cols = j["columns"]
    pos = np.asarray(j["frames"], dtype=np.float64)[
        :, [cols.index(FOREIGN[n]) for n in TRACK_JOINTS]
    ]
    out = []
    for view in ("front", "left", "right"):
        p = np.asarray(json.loads((folder / f"actorE_perf5_{view}.camera.json").read_text())["P"])
        h = np.concatenate([pos, np.ones(pos.shape[:2] + (1,))], axis=-1) @ p.T
        labels = json.loads((folder / f"actorE_perf5_{view}.labels.json").read_text())["labels"]
        n = min(len(h), len(labels))
        out.append((h[:n, :, :2] / h[:n, :, 2:], labels[:n]))
    return out


def test_mocap_views_are_the_clips_seen_from_every_camera(data_dir: Path) -> None:
    clip = sources.load_source_library("deepmimic", data_dir)["walk"][0]
    tracks, labels = _native.PoseRecognizer.mocap_tracks(
        [clip],
        [["walk"] * clip.frame_count],
        {"noise": 0.0, "azimuth_step": 90, "tempo_range": 0.0},
    )
    assert len(tracks) == 4 * 3 and all(lab == labels[0] for lab in labels)
    frames = round(clip.frame_count * augmg.WORKING_FPS / clip.fps)
    assert abs(tracks[0].shape[0] - frames) <= 1 and tracks[0].shape[1:] == (14, 2)
    # Orthographic views 180 degrees apart are mirror images: x negated, y kept.
    front, back = tracks[0], tracks[6]
    np.testing.assert_allclose(back[..., 0], -front[..., 0], atol=1e-9)
    np.testing.assert_allclose(back[..., 1], front[..., 1], atol=1e-9)
    # Up is up: the neck is above the ankles in every picture.
    assert (front[:, 0, 1] < front[:, 12:, 1].min(axis=1)).all()


def test_another_renderers_labelled_joints_are_read(
    model: ActionRecognizer, data_dir: Path
) -> None:
    """Trained on DeepMimic mocap alone; read on foreign_dev's joints seen by its cameras
    (its performer's motion and its labels, not ours)."""
    pairs = foreign_tracks(data_dir)
    known = [[lab if lab in model.labels else None for lab in labels] for _, labels in pairs]
    ev = model.evaluate([t for t, _ in pairs], known)
    print(f"foreign_dev true joints: raw {ev.raw_accuracy:.3f} smoothed {ev.smoothed_accuracy:.3f}")
    print(ev.table())
    assert ev.smoothed_accuracy >= 0.75


def test_saved_pose_recognisers_load_as_pose(
    model: ActionRecognizer, data_dir: Path, tmp_path: Path
) -> None:
    path = tmp_path / "pose.augmg"
    model.save(path)
    back = ActionRecognizer.load(path)
    assert back.method == "pose" and back == model
    assert back.summary()["window"] == [-12, -6, 0, 6, 12]
    track = foreign_tracks(data_dir)[0][0][:60]
    a, b = back.predict(track), model.predict(track)
    assert a.labels == b.labels and a.raw == b.raw
    np.testing.assert_array_equal(a.scores, b.scores)
    # A cut file is refused with a clear message and the original is untouched.
    cut = tmp_path / "cut.augmg"
    cut.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    with pytest.raises(ValueError):
        ActionRecognizer.load(cut)
    assert ActionRecognizer.load(path) == model
    # Joints a detector missed are bridged over time.
    gappy = track.copy()
    gappy[::4, 6:8] = np.nan
    assert len(model.predict(gappy).labels) == 60


def test_bad_tracks_and_settings_are_refused(model: ActionRecognizer) -> None:
    with pytest.raises(ValueError, match=r"\(frames, 14, 2\)"):
        model.predict(np.zeros((5, 13, 2)))
    with pytest.raises(ValueError, match="joint left_wrist is missing in all 5 frames"):
        t = np.ones((5, 14, 2))
        t[:, 6] = np.nan
        model.predict(t)
    with pytest.raises(ValueError, match='unknown recogniser setting "nosie"'):
        ActionRecognizer.train_tracks([np.ones((5, 14, 2))] * 2, [["a"] * 5, ["b"] * 5], nosie=0.1)
    with pytest.raises(ValueError, match="window must be in"):
        ActionRecognizer.train_tracks(
            [np.ones((5, 14, 2))] * 2, [["a"] * 5, ["b"] * 5], window=10**12
        )
    with pytest.raises(ValueError, match="method 'optical'"):
        ActionRecognizer.train([np.ones((5, 14, 2))], [["a"] * 5], method="optical")


def test_blazepose_follows_the_performer_once_the_tracker_box_is_lost(data_dir: Path) -> None:
    """foreign_dev front: the tracker's box is right on frame 0 only, then a 4 px box in the
    top-left corner. The network follows the performer from its own landmarks, so the pelvis
    it finds stays within 3 px of the true one (the person is ~26 px tall) in most frames."""
    from augmg.pose import pose_model_path

    truth, _ = foreign_tracks(data_dir)[0]
    n = 60
    video = augmg.load_video(data_dir / "foreign_dev" / "actorE_perf5_front.mp4", gray=False)
    frames = np.ascontiguousarray(video.frames[:n])
    assert frames.shape[1:] == (120, 160, 3)  # the renders' own size: no rescaling
    x0, y0 = truth[0].min(axis=0)
    x1, y1 = truth[0].max(axis=0)
    boxes = np.tile([1.0, 1.0, 5.0, 5.0], (n, 1))
    boxes[0] = (x0 - 4, y0 - 8, x1 + 4, y1 + 4)
    track = _native.estimate_joint_track_rgb(os.fspath(pose_model_path("full")), frames, boxes)
    error = np.linalg.norm(track[:, 1] - truth[:n, 1], axis=1)
    assert np.mean(error < 3.0) >= 0.8, np.round(error, 1)


def test_absurd_tracker_boxes_give_a_track_or_an_error_naming_the_frame(data_dir: Path) -> None:
    """Boxes of 1e300 pixels, of one pixel and over black frames: the track comes back (joints
    missing where nothing is seen), whatever crop the following makes of them; a NaN box is
    a ValueError that names its frame."""
    from augmg.pose import pose_model_path

    model = os.fspath(pose_model_path("full"))
    video = augmg.load_video(data_dir / "foreign_dev" / "actorE_perf5_front.mp4", gray=False)
    frames = np.ascontiguousarray(video.frames[:12]).copy()
    frames[6:] = 0
    boxes = np.tile([0.0, 0.0, 1e300, 1e300], (12, 1))
    boxes[3:9] = (80.0, 60.0, 81.0, 61.0)
    track = _native.estimate_joint_track_rgb(model, frames, boxes)
    assert track.shape == (12, 14, 2)
    boxes[5] = np.nan
    with pytest.raises(ValueError, match="frame 5: .*empty or non-finite box"):
        _native.estimate_joint_track_rgb(model, frames, boxes)


def test_a_real_clip_is_read_through_blazepose(model: ActionRecognizer, data_dir: Path) -> None:
    """sports2d: BlazePose in the tracked box of every frame; the pelvis it finds lies in
    that box, and the recogniser reads the clip (what it reads is printed)."""
    path = data_dir / "video" / "sports2d" / "demo.mp4"
    track = joint_track(path)
    boxes = person_view(path).corners()
    assert track.shape == (len(boxes), 14, 2)
    seen = np.isfinite(track[:, 1, 0])
    assert seen.mean() >= 0.9
    video = augmg.load_video(path)
    scale = min(640, video.source.width) / video.source.width
    pl = video.placement
    inside = 0
    for t in np.nonzero(seen)[0]:
        x, y = track[t, 1] / scale
        fx, fy = pl.to_frame(x, y)
        x0, y0, x1, y1 = boxes[t]
        inside += x0 - 4 <= fx <= x1 + 4 and y0 - 4 <= fy <= y1 + 4
    assert inside >= 0.8 * seen.sum()
    r = model.predict(track)
    assert len(r.labels) == len(track) and set(r.labels) <= set(model.labels)
    print("sports2d/demo.mp4 reads:", r.segments())


def test_the_cli_trains_a_pose_recogniser_from_mocap_files(data_dir: Path, tmp_path: Path) -> None:
    """``recognize train --method pose --mocap``: DeepMimic clips named by their action; the
    model it writes loads as a pose recogniser and reads another renderer's walk."""
    import subprocess
    import sys

    mocap = data_dir / "mocap" / "deepmimic" / "json"
    clips = {"walk": "humanoid3d_walk.txt", "jump": "humanoid3d_jump.txt"}
    args = [sys.executable, "-m", "augmg", "recognize", "train", "--method", "pose"]
    for action, name in clips.items():
        args += ["--mocap", str(mocap / name), "--mocap-label", action]
    model = tmp_path / "pose.augmg"
    args += ["--model", str(model), "--set", "azimuth_step=90", "--set", "svm_sample=3000"]
    run = subprocess.run(args, capture_output=True, text=True, check=False)
    assert run.returncode == 0, run.stderr
    assert json.loads(run.stdout)["method"] == "pose"
    back = ActionRecognizer.load(model)
    assert back.method == "pose" and back.labels == ["jump", "walk"]
    wrong = subprocess.run(
        [*args[:7], "--mocap", str(mocap / "humanoid3d_walk.txt"), "--mocap-label", "walk",
         "--model", str(model)],
        capture_output=True, text=True, check=False,
    )  # fmt: skip
    assert wrong.returncode != 0 and "at least 2 actions" in wrong.stderr
    no_method = subprocess.run(
        [*args[:5], "--mocap", str(mocap / "humanoid3d_walk.txt"), "--mocap-label", "walk",
         "--model", str(model)],
        capture_output=True, text=True, check=False,
    )  # fmt: skip
    assert no_method.returncode == 2 and "--method pose" in no_method.stderr
