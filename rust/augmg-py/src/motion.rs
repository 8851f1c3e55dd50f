//! `Motion`: the Python face of `augmg_core::motion::Motion`.

use std::path::PathBuf;

use augmg_core::motion::{read_bvh, write_bvh, Channel, Joint, Motion, MotionError, Skeleton};
use glam::{DMat3, DQuat, DVec3};
use numpy::{PyArray2, PyArray3, PyReadonlyArray2, PyReadonlyArray3};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::convert::{joint_array, matrix};
use crate::errors::guarded;
use crate::methods::class_methods;

/// An end site as (joint index, offset).
type EndSite = (usize, (f64, f64, f64));

/// A skeleton animated over frames at a fixed rate (immutable; operations return new motions).
#[pyclass(name = "Motion", module = "augmg._native", frozen)]
pub struct PyMotion {
    pub inner: Motion,
}

/// Reads a BVH file into a Motion; malformed files raise `BvhError` naming file and line.
#[pyfunction]
pub fn load_bvh(py: Python<'_>, path: PathBuf) -> PyResult<PyMotion> {
    guarded(py, || read_bvh(&path)).map(|inner| PyMotion { inner })
}

fn parse_channels(names: &[String], joint: &str) -> PyResult<Vec<Channel>> {
    names
        .iter()
        .map(|n| {
            Channel::parse(n).ok_or_else(|| {
                PyValueError::new_err(format!("joint '{joint}': unknown channel '{n}'"))
            })
        })
        .collect()
}

/// A rotation as (w, x, y, z).
fn wxyz(q: &DQuat) -> [f64; 4] {
    [q.w, q.x, q.y, q.z]
}

impl PyMotion {
    /// `W` values per frame and joint of this motion as a `(frames, joints, W)` array.
    fn per_joint<'py, const W: usize>(
        &self,
        py: Python<'py>,
        values: impl Iterator<Item = [f64; W]>,
    ) -> Bound<'py, PyArray3<f64>> {
        joint_array(
            py,
            self.inner.frame_count(),
            self.inner.joint_count(),
            values,
        )
    }
}

class_methods! {
    impl PyMotion;
    getters(inner) {
        /// Display name (the source file's stem for BVH files).
        name: &str = &inner.name;
        /// Frames per second.
        fps: f64 = inner.fps();
        /// Number of frames.
        frame_count: usize = inner.frame_count();
        /// Parent index per joint, -1 for roots; parents precede children.
        parents: Vec<i64> = inner.skeleton().parent_indices();
        /// Non-fatal problems found while reading.
        warnings: Vec<String> = inner.warnings.clone();
    }

    /// Joint names in hierarchy order.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.inner
            .skeleton()
            .joints()
            .iter()
            .map(|j| j.name.clone())
            .collect()
    }

    fn __len__(&self) -> usize {
        self.inner.frame_count()
    }

    fn __repr__(&self) -> String {
        format!(
            "Motion(name={:?}, frames={}, joints={}, fps={:.4})",
            self.inner.name,
            self.inner.frame_count(),
            self.inner.joint_count(),
            self.inner.fps()
        )
    }

    /// Rest offsets from the parent, (J, 3).
    fn offsets<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let joints = self.inner.skeleton().joints();
        let flat: Vec<f64> = joints.iter().flat_map(|j| j.offset.to_array()).collect();
        matrix(py, joints.len(), 3, flat)
    }

    /// End sites as (joint index, offset) pairs.
    fn end_sites(&self) -> Vec<EndSite> {
        self.inner
            .skeleton()
            .joints()
            .iter()
            .enumerate()
            .flat_map(|(i, j)| j.end_sites.iter().map(move |e| (i, (e.x, e.y, e.z))))
            .collect()
    }

    /// Channel names per joint.
    fn channels(&self) -> Vec<Vec<String>> {
        self.inner
            .skeleton()
            .joints()
            .iter()
            .map(|j| j.channels.iter().map(|c| c.name().to_string()).collect())
            .collect()
    }

    /// Local translations (offset + position channels), (F, J, 3).
    fn local_translations<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray3<f64>> {
        self.per_joint(py, self.inner.translations().iter().map(|p| p.to_array()))
    }

    /// Local rotations as unit quaternions (w, x, y, z), (F, J, 4).
    fn local_rotations<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray3<f64>> {
        self.per_joint(py, self.inner.rotations().iter().map(wxyz))
    }

    /// World joint positions, (F, J, 3), in the motion's own axes and units.
    fn world_positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let pos = guarded(py, || Ok::<_, MotionError>(self.inner.world_positions()))?;
        Ok(self.per_joint(py, pos.iter().map(|p| p.to_array())))
    }

    /// World joint rotations (w, x, y, z), (F, J, 4).
    fn world_rotations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let (rot, _) = guarded(py, || Ok::<_, MotionError>(self.inner.world_transforms()))?;
        Ok(self.per_joint(py, rot.iter().map(wxyz)))
    }

    /// Extent of the rest pose (joints and end sites) along the up axis Y.
    fn rest_height(&self) -> f64 {
        self.inner.skeleton().rest_extent(1)
    }

    /// The motion sampled at another frame rate (lerp translations, slerp rotations).
    fn resample(&self, py: Python<'_>, fps: f64) -> PyResult<PyMotion> {
        guarded(py, || self.inner.resample(fps)).map(|inner| PyMotion { inner })
    }

    /// The clip played `cycles` times in a row, each cycle placed where the last ended
    /// (yaw and floor translation of the root); `last_is_first` skips the repeated frame.
    #[pyo3(signature = (cycles, last_is_first=true))]
    fn looped(&self, py: Python<'_>, cycles: usize, last_is_first: bool) -> PyResult<PyMotion> {
        guarded(py, || self.inner.looped(cycles, last_is_first)).map(|inner| PyMotion { inner })
    }

    /// Frames start..end as a new motion.
    fn slice(&self, py: Python<'_>, start: usize, end: usize) -> PyResult<PyMotion> {
        guarded(py, || self.inner.slice(start, end)).map(|inner| PyMotion { inner })
    }

    /// The motion in other axes and units: p -> scale * basis @ p, R -> basis R basis^T.
    fn converted(
        &self,
        py: Python<'_>,
        basis: PyReadonlyArray2<'_, f64>,
        scale: f64,
    ) -> PyResult<PyMotion> {
        let b = basis.as_array();
        if b.shape() != [3, 3] {
            return Err(PyValueError::new_err(format!(
                "basis must be 3x3, got {:?}",
                b.shape()
            )));
        }
        let m = DMat3::from_cols_array_2d(&[
            [b[[0, 0]], b[[1, 0]], b[[2, 0]]],
            [b[[0, 1]], b[[1, 1]], b[[2, 1]]],
            [b[[0, 2]], b[[1, 2]], b[[2, 2]]],
        ]);
        guarded(py, || self.inner.converted(m, scale)).map(|inner| PyMotion { inner })
    }

    /// Writes the motion as BVH.
    fn to_bvh(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        guarded(py, || write_bvh(&self.inner, &path))
    }

    /// Builds a motion from arrays: offsets (J,3), local translations (F,J,3) and
    /// rotations (F,J,4, w x y z); channels default to 6 on roots and Z Y X rotations elsewhere.
    #[staticmethod]
    #[pyo3(signature = (joint_names, parents, offsets, local_translations, local_rotations, fps, name="", channels=None, end_sites=None))]
    #[allow(clippy::too_many_arguments)]
    fn from_arrays(
        py: Python<'_>,
        joint_names: Vec<String>,
        parents: Vec<i64>,
        offsets: PyReadonlyArray2<'_, f64>,
        local_translations: PyReadonlyArray3<'_, f64>,
        local_rotations: PyReadonlyArray3<'_, f64>,
        fps: f64,
        name: &str,
        channels: Option<Vec<Vec<String>>>,
        end_sites: Option<Vec<EndSite>>,
    ) -> PyResult<PyMotion> {
        let n = joint_names.len();
        let off = offsets.as_array();
        let tr = local_translations.as_array();
        let rot = local_rotations.as_array();
        if parents.len() != n || off.shape() != [n, 3] {
            return Err(PyValueError::new_err(format!(
                "{n} joint names need {n} parents and offsets of shape ({n}, 3); got {} parents, offsets {:?}",
                parents.len(),
                off.shape()
            )));
        }
        let frames = tr.shape()[0];
        if tr.shape() != [frames, n, 3] || rot.shape() != [frames, n, 4] {
            return Err(PyValueError::new_err(format!(
                "local_translations must be (F, {n}, 3) and local_rotations (F, {n}, 4); got {:?} and {:?}",
                tr.shape(),
                rot.shape()
            )));
        }
        if let Some(c) = &channels {
            if c.len() != n {
                return Err(PyValueError::new_err(format!(
                    "channels: {} lists for {n} joints",
                    c.len()
                )));
            }
        }
        let mut joints = Vec::with_capacity(n);
        for (i, joint_name) in joint_names.iter().enumerate() {
            let parent = match parents[i] {
                -1 => None,
                p if p >= 0 && (p as usize) < i => Some(p as usize),
                p => {
                    return Err(PyValueError::new_err(format!(
                        "joint {i} ({joint_name}): parent {p} must be -1 or an earlier joint"
                    )))
                }
            };
            let layout = match &channels {
                Some(c) => parse_channels(&c[i], joint_name)?,
                None if parent.is_none() => Channel::ROOT_LAYOUT.to_vec(),
                None => Channel::ZYX_ROTATION.to_vec(),
            };
            joints.push(Joint {
                name: joint_name.clone(),
                parent,
                offset: DVec3::new(off[[i, 0]], off[[i, 1]], off[[i, 2]]),
                channels: layout,
                end_sites: Vec::new(),
            });
        }
        for (j, (x, y, z)) in end_sites.unwrap_or_default() {
            let joint = joints.get_mut(j).ok_or_else(|| {
                PyValueError::new_err(format!("end site on joint {j}, which does not exist"))
            })?;
            joint.end_sites.push(DVec3::new(x, y, z));
        }
        let translations: Vec<DVec3> = tr
            .as_standard_layout()
            .as_slice()
            .expect("standard layout")
            .chunks_exact(3)
            .map(|c| DVec3::new(c[0], c[1], c[2]))
            .collect();
        let rotations: Vec<DQuat> = rot
            .as_standard_layout()
            .as_slice()
            .expect("standard layout")
            .chunks_exact(4)
            .map(|c| DQuat::from_xyzw(c[1], c[2], c[3], c[0]))
            .collect();
        let name = name.to_string();
        guarded(py, move || {
            let skeleton = Skeleton::new(joints)?;
            Motion::new(name, skeleton, fps, translations, rotations)
        })
        .map(|inner| PyMotion { inner })
    }
}
