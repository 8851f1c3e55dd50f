"""Viewpoint on real video (issue 6, acceptance 2, the report): the four calibrated cameras of
the shared pose2sim take. The truth comes from the calibration alone: BlazePose keypoints of
the four views are triangulated (DLT) with the Qualisys cameras, the person's facing is taken
from the 3D hips and shoulders, and each camera's side of the person follows from where it
stands. ``augmg.viewpoint_details`` then sees each view on its own.

The cameras stand near the diagonals of the person (about -20, +25, +145 and -135 degrees
from the facing, and the performer turns while lunging), so many true classes sit within a
few degrees of a class boundary: the yaw error is the measure, the class agreement is
reported with it.
"""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from pathlib import Path

import augmg
import numpy as np
from augmg.pose import Keypoints, viewpoint_details

FRAMES = range(2, 100, 12)
TORSO = ("left_shoulder", "right_shoulder", "left_hip", "right_hip")
REPORT = Path("/tmp/augmg_pose/viewpoint_cameras.json")


def qualisys_cameras(path: Path) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """(serial, 3x4 projection in pixels, centre in metres) per camera of a Qualisys .qca.

    The transform's rows map world axes to a camera that looks down its -z with y up, so the
    image frame (x right, y down, z ahead) is diag(1, -1, -1) R; intrinsics are in 1/64 px
    (the shared data README). Lens distortion is left out."""
    cams = []
    for cam in ET.parse(path).getroot().iter("camera"):
        t, i = cam.find("transform").attrib, cam.find("intrinsic").attrib
        r = np.array([[float(t[f"r{a}{b}"]) for b in "123"] for a in "123"])
        centre = np.array([float(t[k]) for k in "xyz"]) / 1000.0
        k = np.array(
            [
                [float(i["focalLengthU"]) / 64, 0.0, float(i["centerPointU"]) / 64],
                [0.0, float(i["focalLengthV"]) / 64, float(i["centerPointV"]) / 64],
                [0.0, 0.0, 1.0],
            ]
        )
        rot = np.diag([1.0, -1.0, -1.0]) @ r
        cams.append((cam.attrib["serial"], k @ np.hstack([rot, -(rot @ centre)[:, None]]), centre))
    return cams


def triangulate(projections: list[np.ndarray], uvs: list[np.ndarray]) -> np.ndarray:
    """Linear (DLT) triangulation of one point seen at ``uvs`` by ``projections``."""
    rows = []
    for p, (u, v) in zip(projections, uvs, strict=True):
        rows += [u * p[2] - p[0], v * p[2] - p[1]]
    x = np.linalg.svd(np.array(rows))[2][-1]
    return x[:3] / x[3]


def reproject(p: np.ndarray, x: np.ndarray) -> np.ndarray:
    h = p @ np.append(x, 1.0)
    return h[:2] / h[2]


def _class(yaw: float) -> str:
    d = (yaw + 180.0) % 360.0 - 180.0
    if -45.0 < d <= 45.0:
        return "front"
    if 45.0 < d <= 135.0:
        return "left"
    if -135.0 < d <= -45.0:
        return "right"
    return "back"


def _angle(a: float, b: float) -> float:
    return abs((a - b + 180.0) % 360.0 - 180.0)


def test_viewpoint_agrees_with_the_camera_calibration(data_dir: Path) -> None:
    root = data_dir / "video" / "pose2sim_single"
    cams = qualisys_cameras(root / "Calib.qca.txt")
    assert [c[0] for c in cams] == ["cam01", "cam02", "cam03", "cam04"]
    projections = [c[1] for c in cams]
    model = data_dir / "models" / "pose_landmark_full.onnx"
    rows, residuals = [], []
    for f in FRAMES:
        kps = [augmg.estimate_pose_in_video(root / f"{c[0]}.mp4", f, model=model) for c in cams]
        bodies = [kp.body() for kp in kps]
        x = {j: triangulate(projections, [np.asarray(b[j]) for b in bodies]) for j in TORSO}
        residuals += [
            float(np.linalg.norm(reproject(p, x[j]) - np.asarray(b[j])))
            for p, b in zip(projections, bodies, strict=True)
            for j in TORSO
        ]
        left = x["left_hip"] - x["right_hip"] + x["left_shoulder"] - x["right_shoulder"]
        left[2] = 0.0  # Qualisys: z up
        left /= np.linalg.norm(left)
        forward = np.cross(left, [0.0, 0.0, 1.0])
        pelvis = 0.5 * (x["left_hip"] + x["right_hip"])
        for (serial, _, centre), kp in zip(cams, kps, strict=True):
            d = centre - pelvis
            truth = float(np.degrees(np.arctan2(d @ left, d @ forward)))
            with_depth = viewpoint_details(kp)
            flat = viewpoint_details(Keypoints(kp.names, kp.xy, kp.scores))
            rows.append(
                {
                    "frame": f,
                    "camera": serial,
                    "yaw": round(truth, 1),
                    "class": _class(truth),
                    "depth": [with_depth["viewpoint"], round(with_depth["yaw"], 1)],
                    "2d": [flat["viewpoint"], round(flat["yaw"], 1)],
                }
            )
    summary = {"frames": len(FRAMES), "views": len(rows)}
    summary["reprojection_px_median"] = round(float(np.median(residuals)), 1)
    for key in ("depth", "2d"):
        errors = [_angle(r[key][1], r["yaw"]) for r in rows]
        summary[key] = {
            "class_agreement": round(float(np.mean([r[key][0] == r["class"] for r in rows])), 3),
            "yaw_error_median_deg": round(float(np.median(errors)), 1),
            "yaw_error_p90_deg": round(float(np.percentile(errors, 90)), 1),
        }
    REPORT.parent.mkdir(parents=True, exist_ok=True)
    REPORT.write_text(json.dumps({"summary": summary, "views": rows}, indent=1))
    print(f"\nviewpoint vs calibration: {summary} (report {REPORT})")

    # The calibration convention holds (the others reproject >= 88 px off) ...
    assert summary["reprojection_px_median"] < 50.0, summary
    # ... and the estimate follows the calibrated side (a random guess: 90 deg median).
    assert summary["depth"]["yaw_error_median_deg"] < 25.0, summary
    assert summary["depth"]["class_agreement"] >= 0.5, summary
    # The cameras see at least three sides, so no single answer could pass.
    assert len({r["class"] for r in rows}) >= 3
