//! 2D pose as thin numpy functions: the landmark network, person crops, motion boxes, keypoint
//! files, the body-model mapping, the viewpoint rules and mocap body positions.
//!
//! Keypoints cross the boundary as dicts of numpy arrays (the Python `Keypoints` class wraps
//! them). Work runs without the GIL; core errors become `ValueError` (`OSError` for files) and a
//! panic a `RuntimeError`.

use std::collections::HashMap;
use std::path::PathBuf;

use glam::DVec3;

use augmg_core::pose::{
    self, BBox, KeypointFormat, Keypoints, LandmarkModel, MotionBoxParams, PoseError, PoseOptions,
    RgbImage, SkeletonBodyMap, INPUT_SIZE,
};
use numpy::{
    PyArray2, PyReadonlyArray1, PyReadonlyArray2, PyReadonlyArray3, PyUntypedArrayMethods,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};

use crate::convert::{joint_array, matrix, set_fields, values, vector};
use crate::errors::guarded;
use crate::motion::PyMotion;

fn parse_format(name: Option<&str>) -> PyResult<Option<KeypointFormat>> {
    name.map(|n| {
        KeypointFormat::parse(n).ok_or_else(|| {
            PyValueError::new_err(format!(
                "unknown keypoint format {n:?}: use 'openpose25', 'openpose18', 'coco17', \
                 'mediapipe33', 'body' or 'named'"
            ))
        })
    })
    .transpose()
}

/// A core `Keypoints` as a dict of numpy arrays and plain values.
fn kp_dict<'py>(py: Python<'py>, kp: &Keypoints) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let n = kp.len();
    d.set_item("names", kp.names.clone())?;
    let xy: Vec<f64> = kp.xy.iter().flatten().copied().collect();
    d.set_item("xy", matrix(py, n, 2, xy))?;
    d.set_item("scores", vector(py, kp.scores.clone()))?;
    d.set_item("format", kp.format.name())?;
    d.set_item("frame", kp.frame)?;
    d.set_item("image_size", kp.image_size)?;
    d.set_item("z", kp.z.as_ref().map(|z| vector(py, z.clone())))?;
    d.set_item(
        "presence",
        kp.presence.as_ref().map(|p| vector(py, p.clone())),
    )?;
    d.set_item("person_score", kp.person_score)?;
    Ok(d)
}

/// A core `Keypoints` from arrays.
pub(crate) fn kp_from(
    names: Vec<String>,
    xy: &PyReadonlyArray2<'_, f64>,
    scores: &PyReadonlyArray1<'_, f64>,
    format: Option<&str>,
    z: Option<&PyReadonlyArray1<'_, f64>>,
) -> PyResult<Keypoints> {
    let n = names.len();
    if xy.shape() != [n, 2] || scores.shape() != [n] {
        return Err(PyValueError::new_err(format!(
            "keypoints: {n} names need xy of shape ({n}, 2) and scores of shape ({n},), got {:?} and {:?}",
            xy.shape(),
            scores.shape()
        )));
    }
    let flat = values(xy);
    let xy: Vec<[f64; 2]> = flat.chunks_exact(2).map(|c| [c[0], c[1]]).collect();
    let format = parse_format(format)?.unwrap_or(KeypointFormat::Named);
    let mut kp = Keypoints::new(names, xy, values(scores).into_owned(), format);
    if let Some(z) = z {
        if z.shape() != [n] {
            return Err(PyValueError::new_err(format!(
                "keypoints: z must have shape ({n},), got {:?}",
                z.shape()
            )));
        }
        kp.z = Some(values(z).into_owned());
    }
    Ok(kp)
}

/// Loads (once per path) and optimises a BlazePose landmark model; later calls are cached.
#[pyfunction]
pub fn pose_model_load(py: Python<'_>, path: PathBuf) -> PyResult<()> {
    guarded(py, || LandmarkModel::load(&path).map(|_| ()))
}

/// Runs the landmark network on a 256x256x3 float32 crop (RGB 0..1): returns
/// (Identity as (195,) float32, person presence).
#[pyfunction]
pub fn pose_landmarks<'py>(
    py: Python<'py>,
    path: PathBuf,
    crop: numpy::PyReadonlyArrayDyn<'py, f32>,
) -> PyResult<(Bound<'py, PyAny>, f32)> {
    let shape = crop.shape().to_vec();
    let ok = matches!(shape.as_slice(), [1, a, b, 3] | [a, b, 3] if *a == INPUT_SIZE && *b == INPUT_SIZE);
    if !ok {
        return Err(PyValueError::new_err(format!(
            "crop must be (256, 256, 3) or (1, 256, 256, 3) float32, got {shape:?}"
        )));
    }
    let input = values(&crop);
    let out = guarded(py, || LandmarkModel::load(&path)?.run(&input))?;
    Ok((vector(py, out.raw).into_any(), out.person))
}

/// Estimates the 2D pose in an RGB uint8 image (H, W, 3) around `box` (x0, y0, x1, y1), or
/// the whole image: a keypoints dict plus `crop` (cx, cy, side, angle), `passes` (one
/// (crop, person score) per pass) and `chosen` (the pass used).
#[pyfunction]
#[pyo3(signature = (model, image, r#box=None, refine_passes=2, box_scale=1.25))]
pub fn estimate_pose<'py>(
    py: Python<'py>,
    model: PathBuf,
    image: PyReadonlyArray3<'py, u8>,
    r#box: Option<(f64, f64, f64, f64)>,
    refine_passes: usize,
    box_scale: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let shape = image.shape().to_vec();
    if shape[2] != 3 {
        return Err(PyValueError::new_err(format!(
            "image must be (H, W, 3) uint8 RGB, got shape {shape:?}"
        )));
    }
    let data = values(&image);
    let bbox = r#box.map(|(x0, y0, x1, y1)| BBox { x0, y0, x1, y1 });
    let opts = PoseOptions {
        box_scale,
        refine_passes,
        ..PoseOptions::default()
    };
    let est = guarded(py, || {
        let m = LandmarkModel::load(&model)?;
        let img = RgbImage {
            data: &data,
            width: shape[1],
            height: shape[0],
        };
        pose::estimate_pose(&m, &img, bbox, &opts)
    })?;
    let d = kp_dict(py, &est.keypoints)?;
    let rect = |r: &pose::CropRect| (r.cx, r.cy, r.side, r.angle);
    d.set_item("crop", rect(&est.passes[est.chosen].rect))?;
    let passes: Vec<((f64, f64, f64, f64), f32)> = est
        .passes
        .iter()
        .map(|p| (rect(&p.rect), p.output.person))
        .collect();
    d.set_item("passes", passes)?;
    d.set_item("chosen", est.chosen)?;
    d.set_item("box", r#box)?;
    Ok(d)
}

/// The bounding box (x0, y0, x1, y1) of the largest moving region of gray frame `cur`
/// (double difference against `prev` and `next`), or None when nothing moves.
#[pyfunction]
#[pyo3(signature = (prev, cur, next, threshold=12, dilate=3, min_fraction=0.0005))]
pub fn motion_box<'py>(
    py: Python<'py>,
    prev: PyReadonlyArray2<'py, u8>,
    cur: PyReadonlyArray2<'py, u8>,
    next: PyReadonlyArray2<'py, u8>,
    threshold: u8,
    dilate: usize,
    min_fraction: f64,
) -> PyResult<Option<(f64, f64, f64, f64)>> {
    let shape = cur.shape().to_vec();
    if prev.shape() != shape.as_slice() || next.shape() != shape.as_slice() {
        return Err(PyValueError::new_err(format!(
            "frames differ in shape: {:?}, {:?}, {:?}",
            prev.shape(),
            shape,
            next.shape()
        )));
    }
    let (a, b, c) = (values(&prev), values(&cur), values(&next));
    let params = MotionBoxParams {
        threshold,
        dilate,
        min_fraction,
    };
    let b = guarded(py, || {
        Ok::<_, PoseError>(pose::motion_box(&a, &b, &c, shape[1], shape[0], &params))
    })?;
    Ok(b.map(|b| (b.x0, b.y0, b.x1, b.y1)))
}

/// Reads keypoint JSON (a file or a directory of them): a list of keypoints dicts.
#[pyfunction]
#[pyo3(signature = (path, format=None, image_size=None))]
pub fn read_keypoints<'py>(
    py: Python<'py>,
    path: PathBuf,
    format: Option<&str>,
    image_size: Option<(u32, u32)>,
) -> PyResult<Bound<'py, PyList>> {
    let format = parse_format(format)?;
    let all = guarded(py, || pose::read_keypoints(&path, format, image_size))?;
    let list = PyList::empty(py);
    for kp in &all {
        list.append(kp_dict(py, kp)?)?;
    }
    Ok(list)
}

/// Maps keypoints onto the 10-part body model; `overrides` maps body names to source names.
#[pyfunction]
#[pyo3(signature = (names, xy, scores, format=None, overrides=None, z=None, presence=None))]
#[allow(clippy::too_many_arguments)]
pub fn body_keypoints<'py>(
    py: Python<'py>,
    names: Vec<String>,
    xy: PyReadonlyArray2<'py, f64>,
    scores: PyReadonlyArray1<'py, f64>,
    format: Option<&str>,
    overrides: Option<HashMap<String, String>>,
    z: Option<PyReadonlyArray1<'py, f64>>,
    presence: Option<PyReadonlyArray1<'py, f64>>,
) -> PyResult<Bound<'py, PyDict>> {
    let mut kp = kp_from(names, &xy, &scores, format, z.as_ref())?;
    if let Some(p) = presence {
        if p.shape() != [kp.len()] {
            return Err(PyValueError::new_err(
                "presence must have one value per name",
            ));
        }
        kp.presence = Some(values(&p).into_owned());
    }
    let body = kp.body_with(&overrides.unwrap_or_default());
    kp_dict(py, &body)
}

/// Estimates the viewpoint of keypoints: a dict with `viewpoint` ('front', 'back', 'left',
/// 'right'), `yaw` (degrees, 0 front, +90 left), `cos`, `sin` and `has_side_cue`.
#[pyfunction]
#[pyo3(signature = (names, xy, scores, format=None, z=None))]
pub fn estimate_viewpoint<'py>(
    py: Python<'py>,
    names: Vec<String>,
    xy: PyReadonlyArray2<'py, f64>,
    scores: PyReadonlyArray1<'py, f64>,
    format: Option<&str>,
    z: Option<PyReadonlyArray1<'py, f64>>,
) -> PyResult<Bound<'py, PyDict>> {
    let kp = kp_from(names, &xy, &scores, format, z.as_ref())?;
    let e = guarded(py, || pose::estimate_viewpoint(&kp))?;
    let d = PyDict::new(py);
    d.set_item("viewpoint", e.viewpoint.name())?;
    set_fields!(d, e; yaw, cos, sin, has_side_cue);
    Ok(d)
}

/// Body-model joint names of a motion's skeleton and their world positions (F, J, 3),
/// end sites included; `mapping` maps body names to skeleton joint names.
#[pyfunction]
#[pyo3(signature = (motion, mapping=None))]
pub fn body_positions<'py>(
    py: Python<'py>,
    motion: PyRef<'py, PyMotion>,
    mapping: Option<HashMap<String, String>>,
) -> PyResult<(Vec<String>, Bound<'py, PyAny>)> {
    let m = &motion.inner;
    let (names, pos) = guarded(py, || {
        let map = SkeletonBodyMap::new(m.skeleton(), &mapping.unwrap_or_default())?;
        Ok::<_, PoseError>((map.names.clone(), map.positions(m)))
    })?;
    let (f, j) = (m.frame_count(), names.len());
    Ok((
        names,
        joint_array(py, f, j, pos.iter().map(|p| p.to_array())).into_any(),
    ))
}

/// A 3x4 projection matrix as a core camera.
fn camera_from(c: &PyReadonlyArray2<'_, f64>) -> PyResult<pose::Camera> {
    if c.shape() != [3, 4] {
        return Err(PyValueError::new_err(format!(
            "camera must be a 3x4 projection matrix, got shape {:?}",
            c.shape()
        )));
    }
    let v = values(c);
    let mut p = [[0.0; 4]; 3];
    for (i, row) in p.iter_mut().enumerate() {
        row.copy_from_slice(&v[i * 4..i * 4 + 4]);
    }
    Ok(pose::Camera { p })
}

/// A 3x4 camera or a viewpoint name as a match view; `None` when neither is given.
pub(crate) fn parse_view(
    camera: Option<&PyReadonlyArray2<'_, f64>>,
    viewpoint: Option<&str>,
) -> PyResult<Option<pose::MatchView>> {
    Ok(match (camera, viewpoint) {
        (Some(c), _) => Some(pose::MatchView::Camera(camera_from(c)?)),
        (None, Some(name)) => Some(pose::MatchView::Viewpoint(
            pose::Viewpoint::parse(name).ok_or_else(|| {
                PyValueError::new_err(format!(
                    "unknown viewpoint {name:?}: use 'front', 'back', 'left' or 'right'"
                ))
            })?,
        )),
        (None, None) => None,
    })
}

/// A 3x4 pinhole projection `K [R | -R eye]` looking from `eye` at `target` (image y down,
/// principal point at the centre of `size` = (width, height), `focal` in pixels).
#[pyfunction]
#[pyo3(signature = (eye, target, focal, size, up=(0.0, 1.0, 0.0)))]
pub fn look_at(
    py: Python<'_>,
    eye: (f64, f64, f64),
    target: (f64, f64, f64),
    focal: f64,
    size: (f64, f64),
    up: (f64, f64, f64),
) -> Bound<'_, PyArray2<f64>> {
    let v = |t: (f64, f64, f64)| DVec3::new(t.0, t.1, t.2);
    let cam = pose::Camera::look_at(v(eye), v(target), v(up), focal, size.0 / 2.0, size.1 / 2.0);
    matrix(py, 3, 4, cam.p.iter().flatten().copied().collect())
}

/// World points (N, 3) projected to pixels (N, 2) by a 3x4 camera; points behind it are NaN.
#[pyfunction]
pub fn project<'py>(
    py: Python<'py>,
    camera: PyReadonlyArray2<'py, f64>,
    points: PyReadonlyArray2<'py, f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let cam = camera_from(&camera)?;
    if points.shape()[1] != 3 {
        return Err(PyValueError::new_err(format!(
            "points must be (N, 3), got shape {:?}",
            points.shape()
        )));
    }
    let v = values(&points);
    let uv: Vec<f64> = v
        .chunks_exact(3)
        .flat_map(|p| {
            cam.project(DVec3::new(p[0], p[1], p[2]))
                .unwrap_or([f64::NAN, f64::NAN])
        })
        .collect();
    Ok(matrix(py, uv.len() / 2, 2, uv))
}

/// The `top` best mocap frames for a 2D pose: `[(clip index, frame, cost, yaw, pitch,
/// swapped)]`, lowest cost first. `camera` (3x4) projects every frame as it stands; else the
/// frames are seen from `viewpoint` relative to each frame's facing, or, with neither, from
/// every turn (`yaw_step`) and elevation (`pitches`) around it. `context`: the poses of
/// neighbouring frames (see `match_pose_in_context`).
#[pyfunction]
#[pyo3(signature = (names, xy, scores, clips, viewpoint=None, camera=None, top=10, format=None, z=None, mapping=None, length_weight=0.25, context=Vec::new(), yaw_step=15.0, pitches=vec![0.0, 15.0, 30.0], swap_sides=true, swap_penalty=0.01, part_cap=2.0, cost="positions", position_cap=0.3, place_weight=0.1, motion_weight=0.3))]
#[allow(clippy::too_many_arguments)]
pub fn match_pose<'py>(
    py: Python<'py>,
    names: Vec<String>,
    xy: PyReadonlyArray2<'py, f64>,
    scores: PyReadonlyArray1<'py, f64>,
    clips: Vec<PyRef<'py, PyMotion>>,
    viewpoint: Option<&str>,
    camera: Option<PyReadonlyArray2<'py, f64>>,
    top: usize,
    format: Option<&str>,
    z: Option<PyReadonlyArray1<'py, f64>>,
    mapping: Option<HashMap<String, String>>,
    length_weight: f64,
    context: Vec<ContextPose<'py>>,
    yaw_step: f64,
    pitches: Vec<f64>,
    swap_sides: bool,
    swap_penalty: f64,
    part_cap: f64,
    cost: &str,
    position_cap: f64,
    place_weight: f64,
    motion_weight: f64,
) -> PyResult<Vec<FoundPose>> {
    let cost = pose::MatchCost::parse(cost).ok_or_else(|| {
        PyValueError::new_err(format!(
            "unknown cost {cost:?}: use 'positions' or 'angles'"
        ))
    })?;
    let kp = kp_from(names, &xy, &scores, format, z.as_ref())?;
    let around = context_from(context)?;
    let view = parse_view(camera.as_ref(), viewpoint)?.unwrap_or(pose::MatchView::Search);
    let motions: Vec<&augmg_core::motion::Motion> = clips.iter().map(|c| &c.inner).collect();
    let overrides = mapping.unwrap_or_default();
    let opts = pose::MatchOptions {
        length_weight,
        yaw_step,
        pitches,
        swap_sides,
        swap_penalty,
        part_cap,
        cost,
        position_cap,
        place_weight,
        motion_weight,
        ..pose::MatchOptions::default()
    };
    let found = guarded(py, || {
        let prepared = motions
            .iter()
            .map(|m| pose::MatchClip::new(m, &overrides))
            .collect::<Result<Vec<_>, _>>()?;
        pose::match_pose_in_context(&kp, &around, &prepared, view, top, &opts)
    })?;
    Ok(found
        .iter()
        .map(|c| (c.clip, c.frame, c.cost, c.yaw_offset, c.pitch, c.swapped))
        .collect())
}

/// One `match_pose` result: (clip, frame, cost, yaw, pitch, swapped).
type FoundPose = (usize, usize, f64, f64, f64, bool);

/// Context poses as the core takes them.
pub(crate) fn context_from(context: Vec<ContextPose<'_>>) -> PyResult<Vec<(f64, Keypoints)>> {
    context
        .into_iter()
        .map(|(dt, n, xy, s, f, z)| Ok((dt, kp_from(n, &xy, &s, f.as_deref(), z.as_ref())?)))
        .collect()
}

/// A neighbouring frame's 2D pose for `match_pose`: (seconds from the matched frame, names,
/// xy, scores, format, z).
pub(crate) type ContextPose<'py> = (
    f64,
    Vec<String>,
    PyReadonlyArray2<'py, f64>,
    PyReadonlyArray1<'py, f64>,
    Option<String>,
    Option<PyReadonlyArray1<'py, f64>>,
);

/// Adds the pose functions to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    crate::add_functions!(m; pose_model_load, pose_landmarks, estimate_pose, motion_box,
        read_keypoints, body_keypoints, estimate_viewpoint, body_positions, match_pose, look_at,
        project);
    let py = m.py();
    m.add("BODY_JOINTS", PyTuple::new(py, pose::BODY_JOINTS)?)?;
    m.add("BODY_EXTRAS", PyTuple::new(py, pose::BODY_EXTRAS)?)?;
    m.add("BODY_PARTS", PyTuple::new(py, pose::BODY_PARTS)?)?;
    m.add(
        "VIEWPOINTS",
        PyTuple::new(py, pose::Viewpoint::ALL.map(|v| v.name()))?,
    )?;
    Ok(())
}
