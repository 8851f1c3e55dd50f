//! `Retarget`: the Python face of `augmg_core::retarget::Retarget`.

use std::collections::HashMap;

use augmg_core::retarget::{BodyKeys, BoneMap, Retarget, ROLES};
use pyo3::prelude::*;

use crate::errors::guarded;
use crate::motion::PyMotion;

/// A retarget from the skeleton of one motion to the skeleton of another.
#[pyclass(name = "Retarget", module = "augmg._native", frozen)]
pub struct PyRetarget {
    inner: Retarget,
}

#[pymethods]
impl PyRetarget {
    /// Plans a retarget from `source`'s skeleton to `target`'s, with `target`'s pose at
    /// `reference_frame` (or its rest pose) as its reference; the maps name roles (`ROLES`)
    /// the name rules miss, per side.
    #[new]
    #[pyo3(signature = (source, target, source_map=None, target_map=None, reference_frame=None))]
    fn new(
        py: Python<'_>,
        source: &PyMotion,
        target: &PyMotion,
        source_map: Option<HashMap<String, String>>,
        target_map: Option<HashMap<String, String>>,
        reference_frame: Option<usize>,
    ) -> PyResult<Self> {
        let map = BoneMap {
            source: source_map.unwrap_or_default(),
            target: target_map.unwrap_or_default(),
        };
        guarded(py, || {
            Retarget::new(
                source.inner.skeleton(),
                &target.inner,
                reference_frame,
                &map,
            )
        })
        .map(|inner| PyRetarget { inner })
    }

    /// `motion` (of the source skeleton) played by the target skeleton.
    #[pyo3(signature = (motion, foot_lock=true))]
    fn apply(&self, py: Python<'_>, motion: &PyMotion, foot_lock: bool) -> PyResult<PyMotion> {
        guarded(py, || self.inner.apply(&motion.inner, foot_lock)).map(|inner| PyMotion { inner })
    }

    /// How each target joint moves: (joint name, rule) in joint order.
    fn mapping(&self) -> Vec<(String, String)> {
        self.inner.mapping()
    }

    /// Target legs' length over the source's (the scale of the root's path).
    #[getter]
    fn scale(&self) -> f64 {
        self.inner.scale()
    }
}

/// The joint the name rules (and `overrides`, role -> joint name) find for every role of
/// `ROLES` in `motion`'s skeleton, in that order (`None`: a toe it does not have).
#[pyfunction]
#[pyo3(signature = (motion, overrides=None))]
fn retarget_roles(
    py: Python<'_>,
    motion: &PyMotion,
    overrides: Option<HashMap<String, String>>,
) -> PyResult<Vec<(String, Option<String>)>> {
    let skeleton = motion.inner.skeleton();
    guarded(py, || {
        let keys = BodyKeys::find(skeleton, &overrides.unwrap_or_default())?;
        Ok::<_, augmg_core::motion::MotionError>(
            keys.roles(skeleton)
                .into_iter()
                .map(|(role, joint)| (role.to_string(), joint))
                .collect(),
        )
    })
}

/// Registers the retarget class, its role names and the role finder.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyRetarget>()?;
    m.add_function(wrap_pyfunction!(retarget_roles, m)?)?;
    m.add("RETARGET_ROLES", ROLES.to_vec())?;
    Ok(())
}
