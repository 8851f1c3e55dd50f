//! Thin Python bindings for `augmg-core`, exposed as `augmg._native`.

mod augment;
mod behaviour;
mod convert;
mod deepmimic;
mod errors;
mod features;
mod graph;
mod images;
mod learn;
mod methods;
mod motion;
mod persist;
mod pose;
mod pose_recognition;
mod progress;
mod recognition;
mod retarget;
mod video;

use pyo3::prelude::*;

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("BvhError", m.py().get_type::<errors::BvhError>())?;
    m.add("Cancelled", m.py().get_type::<errors::Cancelled>())?;
    m.add_class::<progress::PyProgress>()?;
    m.add_class::<graph::PyMotionGraph>()?;
    m.add_class::<augment::PyAugmentCandidate>()?;
    m.add_function(wrap_pyfunction!(graph::distance_matrix, m)?)?;
    m.add_function(wrap_pyfunction!(graph::graph_build_plan, m)?)?;
    m.add_function(wrap_pyfunction!(graph::graph_build_part, m)?)?;
    m.add_function(wrap_pyfunction!(graph::graph_select, m)?)?;
    m.add_class::<motion::PyMotion>()?;
    m.add_function(wrap_pyfunction!(motion::load_bvh, m)?)?;
    m.add_function(wrap_pyfunction!(deepmimic::load_deepmimic, m)?)?;
    video::register(m)?;
    images::register(m)?;
    features::register(m)?;
    learn::register(m)?;
    behaviour::register(m)?;
    pose::register(m)?;
    recognition::register(m)?;
    retarget::register(m)?;
    Ok(())
}

/// Adds each `#[pyfunction]` to the module `m`, in order.
macro_rules! add_functions {
    ($m:expr; $($function:ident),+ $(,)?) => {
        $($m.add_function(::pyo3::wrap_pyfunction!($function, $m)?)?;)+
    };
}

pub(crate) use add_functions;
