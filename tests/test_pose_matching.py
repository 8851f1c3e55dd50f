"""2D -> 3D matching that expects the pose network's errors (``augmg.match_pose``): the camera
search without a viewpoint, the side-swap reading, capped joint costs, missing joints, the
placement of a given camera and the context of neighbouring frames. The 2D poses are the
clips' own joints projected by cameras built here (``look_at`` / ``project``), so every answer
is known exactly."""

from __future__ import annotations

import math
import os
from pathlib import Path

import augmg
import numpy as np
import pytest
from augmg.pose import BODY_JOINTS, Keypoints, body_positions, look_at, project

DATA = Path(os.environ.get("AUGMG_DATA", Path(__file__).resolve().parents[2] / "shared" / "data"))
DM = DATA / "mocap" / "deepmimic" / "bvh"
CORE = len(BODY_JOINTS)
#: Each body joint's index after swapping left and right.
SWAP = [
    BODY_JOINTS.index(n.replace("left_", "@").replace("right_", "left_").replace("@", "right_"))
    for n in BODY_JOINTS
]


@pytest.fixture(scope="module")
def clips() -> list[augmg.Motion]:
    return [
        augmg.load_bvh(DM / f"humanoid3d_{name}.bvh").resample(30.0)
        for name in ("walk", "run", "punch", "kick", "jump")
    ]


def _camera(motion: augmg.Motion, frame: int, yaw_deg: float, pitch_deg: float) -> np.ndarray:
    """A camera ``yaw_deg`` from the frame's facing (90 = the person's left), ``pitch_deg`` up,
    3.5 heights from the pelvis (Y up)."""
    names, pos = body_positions(motion)
    p = pos[frame]
    i = {n: k for k, n in enumerate(names)}
    left = (p[i["left_hip"]] + p[i["left_shoulder"]]) - (p[i["right_hip"]] + p[i["right_shoulder"]])
    left[1] = 0.0
    fwd = np.cross(left, [0.0, 1.0, 0.0])
    fwd /= np.linalg.norm(fwd)
    side = np.cross([0.0, 1.0, 0.0], fwd)
    yaw, pitch = math.radians(yaw_deg), math.radians(pitch_deg)
    height = float(np.ptp(pos[0, :, 1]))
    direction = (fwd * math.cos(yaw) + side * math.sin(yaw)) * math.cos(pitch)
    direction = direction + np.array([0.0, math.sin(pitch), 0.0])
    pelvis = p[i["pelvis"]]
    return look_at(pelvis + 3.5 * height * direction, pelvis, focal=900.0, size=(640, 480))


def _keypoints(motion: augmg.Motion, frame: int, camera: np.ndarray) -> Keypoints:
    _, pos = body_positions(motion)
    xy = project(camera, pos[frame, :CORE])
    return Keypoints(names=list(BODY_JOINTS), xy=xy, scores=np.ones(CORE), format="body")


def _pose_distance(clips: list[augmg.Motion], a: tuple[int, int], b: tuple[int, int]) -> float:
    """Mean core-joint distance in % of height, both centred on the pelvis, b turned about Y."""
    pa = body_positions(clips[a[0]])[1][a[1], :CORE]
    pb = body_positions(clips[b[0]])[1][b[1], :CORE]
    p, q = pa - pa[2], pb - pb[2]
    t = math.atan2(float((q[:, 2] * p[:, 0] - q[:, 0] * p[:, 2]).sum()),
                   float((q[:, 0] * p[:, 0] + q[:, 2] * p[:, 2]).sum()))  # fmt: skip
    r = np.stack([q[:, 0] * math.cos(t) + q[:, 2] * math.sin(t), q[:, 1],
                  -q[:, 0] * math.sin(t) + q[:, 2] * math.cos(t)], axis=1)  # fmt: skip
    height = float(np.ptp(body_positions(clips[a[0]])[1][0, :, 1]))
    return float(np.linalg.norm(p - r, axis=1).mean()) / height * 100.0


def _right(clips: list[augmg.Motion], found: augmg.PoseMatch, clip: int, frame: int) -> bool:
    return (found.clip == clip and abs(found.frame - frame) <= 3) or _pose_distance(
        clips, (clip, frame), (found.clip, found.frame)
    ) < 5.0


# (clip, frame, yaw, pitch): every side, level and from above.
VIEWS = [(0, 10, 0.0, 0.0), (1, 7, 100.0, 20.0), (2, 30, 180.0, 10.0), (3, 25, -80.0, 30.0),
         (4, 20, 35.0, 5.0), (2, 55, -150.0, 25.0)]  # fmt: skip


@pytest.mark.parametrize("clip,frame,yaw,pitch", VIEWS)
def test_search_finds_pose_and_viewpoint(
    clips: list[augmg.Motion], clip: int, frame: int, yaw: float, pitch: float
) -> None:
    kp = _keypoints(clips[clip], frame, _camera(clips[clip], frame, yaw, pitch))
    found = augmg.match_pose(kp, clips, top=3)
    best = found[0]
    assert _right(clips, best, clip, frame), (best, clip, frame)
    assert [c for c, _, _ in found] and all(
        a.cost <= b.cost for a, b in zip(found, found[1:], strict=False)
    )
    truth = {0: "front", 1: "left", 2: "back", 3: "right"}[round(((yaw + 45) % 360) // 90)]
    if abs(((yaw + 180) % 90) - 45) > 10:  # away from a class boundary
        assert best.viewpoint == truth, (best.yaw_deg, yaw)
    # The camera's turn is found within a step of the search either way round
    # (a front view with sides swapped reads as a back view).
    assert min(abs((best.yaw_deg - yaw + 180) % 360 - 180),
               abs((best.yaw_deg - yaw) % 360 - 180)) <= 20.0  # fmt: skip


def test_swapped_sides_are_read_back(clips: list[augmg.Motion]) -> None:
    clip, frame = 3, 25
    cam = _camera(clips[clip], frame, 30.0, 10.0)
    kp = _keypoints(clips[clip], frame, cam)
    swapped = Keypoints(names=list(BODY_JOINTS), xy=kp.xy[SWAP], scores=kp.scores, format="body")
    found = augmg.match_pose(swapped, clips, camera=cam, top=1)[0]
    assert found.swapped and _right(clips, found, clip, frame), found
    plain = augmg.match_pose(kp, clips, camera=cam, top=1)[0]
    assert not plain.swapped and plain.cost < 1e-9 and (plain.clip, plain.frame) == (clip, frame)
    # Without the swap reading the mislabelled pose costs more than with it.
    strict = augmg.match_pose(swapped, clips, camera=cam, top=1, swap_sides=False)[0]
    assert strict.cost > found.cost


def test_one_wrong_wrist_does_not_decide(clips: list[augmg.Motion]) -> None:
    clip, frame = 2, 40
    cam = _camera(clips[clip], frame, -60.0, 10.0)
    kp = _keypoints(clips[clip], frame, cam)
    xy = kp.xy.copy()
    wrist = BODY_JOINTS.index("right_wrist")
    xy[wrist] += [260.0, -180.0]  # far off, as a network's wrong wrist
    bad = Keypoints(names=list(BODY_JOINTS), xy=xy, scores=kp.scores, format="body")
    found = augmg.match_pose(bad, clips, camera=cam, top=1)[0]
    assert _right(clips, found, clip, frame), found
    # A missing joint (score 0) is left out: the rest still find the frame exactly.
    scores = kp.scores.copy()
    scores[wrist] = 0.0
    xy[wrist] = np.nan
    gone = Keypoints(names=list(BODY_JOINTS), xy=xy, scores=scores, format="body")
    found = augmg.match_pose(gone, clips, camera=cam, top=1)[0]
    assert (found.clip, found.frame) == (clip, frame) and found.cost < 1e-9


def test_given_camera_also_places_the_frame(clips: list[augmg.Motion]) -> None:
    """A given camera fixes where a frame appears: the same pose shifted across the picture
    costs more by the placement term, and not at all with place_weight 0."""
    clip, frame = 0, 12
    cam = _camera(clips[clip], frame, 20.0, 5.0)
    kp = _keypoints(clips[clip], frame, cam)
    moved = Keypoints(names=list(BODY_JOINTS), xy=kp.xy + [120.0, 0.0], scores=kp.scores,
                      format="body")  # fmt: skip
    here = augmg.match_pose(kp, [clips[clip]], camera=cam, top=1)[0]
    there = augmg.match_pose(moved, [clips[clip]], camera=cam, top=1)[0]
    free = augmg.match_pose(moved, [clips[clip]], camera=cam, top=1, place_weight=0.0)[0]
    assert here.cost < 1e-9 and free.cost < 1e-9 and free.frame == frame
    assert there.cost > 0.01


def test_context_tells_the_direction_of_motion(clips: list[augmg.Motion]) -> None:
    """A walk frame and its neighbours match exactly; the same neighbours in reverse order
    (time running backwards, the same poses) cost more, so context tells the motion's
    direction, which one picture cannot."""
    walk = clips[0]
    frame = 15
    cam = _camera(walk, frame, 70.0, 10.0)
    around = [(k / 30.0, _keypoints(walk, frame + k, cam)) for k in (-3, -2, -1, 1, 2, 3)]
    kp = _keypoints(walk, frame, cam)
    forward = augmg.match_pose(kp, [walk], camera=cam, top=1, context=around)[0]
    assert (forward.clip, forward.frame) == (0, frame) and forward.cost < 1e-9
    wrong = [(-dt, k) for dt, k in around]
    backward = augmg.match_pose(kp, [walk], camera=cam, top=1, context=wrong)[0]
    assert backward.cost > 0.005


@pytest.mark.parametrize(
    "kwargs,message",
    [
        ({"cost": "pixels"}, "unknown cost"),
        ({"pitches": []}, "pitches"),
        ({"pitches": [95.0]}, "pitches"),
        ({"yaw_step": 0.0}, "yaw_step"),
        ({"position_cap": -1.0}, "position_cap"),
        ({"place_weight": float("nan")}, "place_weight"),
        ({"part_cap": 0.0}, "part_cap"),
    ],
)
def test_bad_settings_are_refused(clips: list[augmg.Motion], kwargs: dict, message: str) -> None:
    kp = _keypoints(clips[0], 5, _camera(clips[0], 5, 0.0, 0.0))
    with pytest.raises(ValueError, match=message):
        augmg.match_pose(kp, clips, **kwargs)


def test_bad_context_is_refused(clips: list[augmg.Motion]) -> None:
    kp = _keypoints(clips[0], 5, _camera(clips[0], 5, 0.0, 0.0))
    with pytest.raises(ValueError, match="context"):
        augmg.match_pose(kp, clips, context=[(float("nan"), kp)])


def test_a_pose_too_large_to_measure_is_an_error(clips: list[augmg.Motion]) -> None:
    """Finite but enormous pixel positions: an error naming why, never an empty answer."""
    for xy in (np.full((CORE, 2), 1e308), np.linspace(-1e308, 1e308, 2 * CORE).reshape(CORE, 2)):
        huge = Keypoints(names=list(BODY_JOINTS), xy=xy, scores=np.ones(CORE), format="body")
        with pytest.raises(ValueError, match="too large to measure|matching needs at least 3"):
            augmg.match_pose(huge, clips)


def test_angle_cost_stays_selectable(clips: list[augmg.Motion]) -> None:
    clip, frame = 4, 20
    cam = _camera(clips[clip], frame, 45.0, 0.0)
    kp = _keypoints(clips[clip], frame, cam)
    found = augmg.match_pose(kp, clips, camera=cam, top=1, cost="angles")[0]
    assert (found.clip, found.frame) == (clip, frame) and found.cost < 1e-9


VIDEO = DATA / "video" / "pose2sim_single" / "cam01.mp4"


def test_poses_around_a_video_frame() -> None:
    around = augmg.poses_around(VIDEO, 30, seconds=0.1, frames=3)
    # 60 fps: 3 frames either side, 2 frames apart, over 0.1 s.
    assert [round(dt * 60) for dt, _ in around] == [-6, -4, -2, 2, 4, 6]
    assert [kp.frame for _, kp in around] == [24, 26, 28, 32, 34, 36]
    for _, kp in around:
        single = augmg.estimate_pose_in_video(VIDEO, kp.frame)
        np.testing.assert_allclose(kp.xy, single.xy)
    # At the start the frames before it are left out.
    assert [kp.frame for _, kp in augmg.poses_around(VIDEO, 1, frames=2)] == [4, 7]


@pytest.mark.parametrize(
    "kwargs,message",
    [
        ({"seconds": 0.0}, "seconds"),
        ({"frames": -1}, "frames"),
        ({"frames": 10**9}, "frames"),
        ({"seconds": float("nan")}, "seconds"),
        ({"locate": "nose"}, "locate"),
    ],
)
def test_poses_around_refuses_bad_settings(kwargs: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        augmg.poses_around(VIDEO, 30, **kwargs)


def test_frames_outside_the_video_are_named() -> None:
    with pytest.raises(ValueError, match="cam01.mp4: frame 100000 outside"):
        augmg.poses_around(VIDEO, 100000)
    with pytest.raises(ValueError, match="cam01.mp4: frame indices must be >= 0"):
        augmg.estimate_pose_in_video(VIDEO, -1, locate="track")
