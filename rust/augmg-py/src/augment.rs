//! AugMG bindings: candidate two-part transitions (`AugmentCandidate`) and their options;
//! the `MotionGraph` methods that use them live in `graph.rs`.

use augmg_core::graph::{MotionGraph, Route, RouteUse, TransitionQuality};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::set_fields;

/// A two-part transition A -> w -> B: a search candidate (`id` None) or one added to a
/// graph. Frames index the graph's resampled clips.
#[pyclass(name = "AugmentCandidate", module = "augmg._native", frozen)]
#[derive(Clone)]
pub struct PyAugmentCandidate {
    pub route: Route,
    pub window: usize,
    #[pyo3(get)]
    pub id: Option<u32>,
    /// Label names of the change.
    #[pyo3(get)]
    pub from_label: String,
    #[pyo3(get)]
    pub to_label: String,
}

impl PyAugmentCandidate {
    pub fn new(graph: &MotionGraph, route: Route, id: Option<u32>) -> Self {
        let names = graph.database().label_names();
        PyAugmentCandidate {
            route,
            window: graph.window(),
            id,
            from_label: names[route.from_label as usize].clone(),
            to_label: names[route.to_label as usize].clone(),
        }
    }
}

#[pymethods]
impl PyAugmentCandidate {
    /// (clip, frame z) of the reference point w_z.
    #[getter]
    fn reference(&self) -> (usize, usize) {
        (self.route.reference.clip, self.route.reference.frame)
    }

    /// Enhancement node (clip, z0): the first blend ends here.
    #[getter]
    fn enter(&self) -> (usize, usize) {
        (self.route.via(), self.route.enter(self.window))
    }

    /// Enhancement node (clip, z2): the second blend starts here.
    #[getter]
    fn leave(&self) -> (usize, usize) {
        (self.route.via(), self.route.leave(self.window))
    }

    /// (clip_a, i): the A frame the first blend's distance entry ends on.
    #[getter]
    fn departure(&self) -> (usize, usize) {
        (self.route.first.from_clip, self.route.first.i)
    }

    /// (clip_b, j): the B frame the second blend's distance entry starts on.
    #[getter]
    fn arrival(&self) -> (usize, usize) {
        (self.route.second.to_clip, self.route.second.j)
    }

    /// Cost terms: enter, leave (the two windowed distances), responsiveness, match_cost, total.
    #[getter]
    fn costs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let c = self.route.cost;
        let d = PyDict::new(py);
        set_fields!(d, c; enter, leave, responsiveness, match_cost, total);
        Ok(d)
    }

    /// The enhanced distance the candidate is ranked by.
    #[getter]
    fn total(&self) -> f64 {
        self.route.cost.total
    }

    /// Frames the transition plays (two blends and z2 - z0 frames of w).
    #[getter]
    fn frames(&self) -> usize {
        self.route.frames(self.window)
    }

    /// Offset of the reference pose from the transition's first frame.
    #[getter]
    fn reference_offset(&self) -> usize {
        self.route.reference_offset(self.window)
    }

    fn __repr__(&self) -> String {
        let r = &self.route;
        format!(
            "AugmentCandidate(id={:?}, {} -> {}, reference=({}, {}), enter={}, leave={}, total={:.4})",
            self.id,
            self.from_label,
            self.to_label,
            r.reference.clip,
            r.reference.frame,
            r.enter(self.window),
            r.leave(self.window),
            r.cost.total
        )
    }
}

/// "cost", "prefer" or "force".
pub fn parse_route_use(name: &str) -> PyResult<RouteUse> {
    match name {
        "cost" => Ok(RouteUse::Cost),
        "prefer" => Ok(RouteUse::Prefer),
        "force" => Ok(RouteUse::Force),
        _ => Err(PyValueError::new_err(format!(
            "augmented={name:?}: use 'cost', 'prefer' or 'force'"
        ))),
    }
}

/// A quality record as a dict (the keys of `transition_quality`).
pub fn quality_dict<'py>(py: Python<'py>, q: &TransitionQuality) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    set_fields!(d, q; distance, foot_skate, contact_frames, root_velocity_jump);
    Ok(d)
}
