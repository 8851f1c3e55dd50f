//! numpy <-> Rust conversions shared by every binding module.

use std::borrow::Cow;

use augmg_core::recognition::{ConfusionCounts, Recognition};
use numpy::ndarray::{Array1, Array2, Array3, Array4, Dimension};
use numpy::{Element, IntoPyArray, PyArray1, PyArray2, PyArray3, PyArray4, PyReadonlyArray};
use pyo3::prelude::*;

use crate::errors::{guarded, ToPyErr};

/// The array's values in C order: borrowed when contiguous, else copied.
pub fn values<'a, T, D>(a: &'a PyReadonlyArray<'_, T, D>) -> Cow<'a, [T]>
where
    T: Element + Copy,
    D: Dimension,
{
    match a.as_slice() {
        Ok(s) => Cow::Borrowed(s),
        Err(_) => Cow::Owned(a.as_array().iter().copied().collect()),
    }
}

/// A `(len,)` array owning `v`.
pub fn vector<T: Element>(py: Python<'_>, v: Vec<T>) -> Bound<'_, PyArray1<T>> {
    Array1::from(v).into_pyarray(py)
}

/// A `(rows, cols)` array from row-major values.
pub fn matrix<T: Element>(
    py: Python<'_>,
    rows: usize,
    cols: usize,
    v: Vec<T>,
) -> Bound<'_, PyArray2<T>> {
    Array2::from_shape_vec((rows, cols), v)
        .expect("rows x cols values")
        .into_pyarray(py)
}

/// A `(a, b, c)` array from C-order values.
pub fn cube<T: Element>(
    py: Python<'_>,
    shape: (usize, usize, usize),
    v: Vec<T>,
) -> Bound<'_, PyArray3<T>> {
    Array3::from_shape_vec(shape, v)
        .expect("a x b x c values")
        .into_pyarray(py)
}

/// A `(a, b, c, d)` array from C-order values.
pub fn array4<T: Element>(
    py: Python<'_>,
    shape: (usize, usize, usize, usize),
    v: Vec<T>,
) -> Bound<'_, PyArray4<T>> {
    Array4::from_shape_vec(shape, v)
        .expect("a x b x c x d values")
        .into_pyarray(py)
}

/// `W` values per frame and joint (a point's x, y, z; a rotation's w, x, y, z) as a
/// `(frames, joints, W)` array.
pub fn joint_array<const W: usize>(
    py: Python<'_>,
    frames: usize,
    joints: usize,
    values: impl Iterator<Item = [f64; W]>,
) -> Bound<'_, PyArray3<f64>> {
    cube(py, (frames, joints, W), values.flatten().collect())
}

/// `dict[name] = source.name` for each field name, in order: dicts whose keys are the core
/// struct's field names (`?` on each `set_item`).
macro_rules! set_fields {
    ($dict:expr, $source:expr; $($field:ident),+ $(,)?) => {
        $($dict.set_item(stringify!($field), $source.$field)?;)+
    };
}

pub(crate) use set_fields;

/// `work` on the C-order values of `a`, run as `guarded` runs it (without the GIL; its error
/// or a panic as the matching exception).
pub fn on_values<T, D, R, E, F>(
    py: Python<'_>,
    a: &PyReadonlyArray<'_, T, D>,
    work: F,
) -> PyResult<R>
where
    T: Element + Copy + Sync,
    D: Dimension,
    R: Send,
    E: ToPyErr + Send,
    F: FnOnce(&[T]) -> Result<R, E> + Send,
{
    let v = values(a);
    let v = &*v;
    guarded(py, || work(v))
}

/// What a recogniser's `predict` returns: raw and smoothed classes (F,) uint32 and scores
/// (F, actions) float64.
pub type Prediction<'py> = (
    Bound<'py, PyArray1<u32>>,
    Bound<'py, PyArray1<u32>>,
    Bound<'py, PyArray2<f64>>,
);

/// A recognition of `actions` classes as arrays.
pub fn prediction(py: Python<'_>, r: Recognition, actions: usize) -> Prediction<'_> {
    let frames = r.raw.len();
    (
        vector(py, r.raw),
        vector(py, r.smoothed),
        matrix(py, frames, actions, r.scores),
    )
}

/// What a recogniser's `evaluate` returns: raw and smoothed confusion counts (actions,
/// actions) uint64.
pub type Confusions<'py> = (Bound<'py, PyArray2<u64>>, Bound<'py, PyArray2<u64>>);

/// Raw and smoothed confusion counts of `actions` classes as arrays.
pub fn confusions(
    py: Python<'_>,
    (raw, smoothed): (ConfusionCounts, ConfusionCounts),
    actions: usize,
) -> Confusions<'_> {
    let a = actions;
    (
        matrix(py, a, a, raw.counts),
        matrix(py, a, a, smoothed.counts),
    )
}
