//! `read_png`, `write_png`: PNG files as (H, W, 3) / (H, W, 4) uint8 arrays through the core's codec.

use std::path::PathBuf;

use augmg_core::png;
use numpy::{PyArray3, PyReadonlyArray3, PyUntypedArrayMethods};
use pyo3::prelude::*;

use crate::convert::{cube, values};
use crate::errors::guarded;

/// Reads a PNG as (H, W, 3) uint8 RGB (alpha dropped, gray expanded).
#[pyfunction]
pub fn read_png(py: Python<'_>, path: PathBuf) -> PyResult<Bound<'_, PyArray3<u8>>> {
    let p = guarded(py, || png::read_rgb(&path))?;
    Ok(cube(py, (p.height as usize, p.width as usize, 3), p.data))
}

/// Writes an (H, W, 3) or (H, W, 4) uint8 array as an 8-bit RGB or RGBA PNG (filter type 0 on
/// every row, one IDAT chunk).
#[pyfunction]
pub fn write_png(py: Python<'_>, path: PathBuf, pixels: PyReadonlyArray3<'_, u8>) -> PyResult<()> {
    let shape = pixels.shape();
    let data = values(&pixels).into_owned();
    let (height, width, channels) = (shape[0] as u32, shape[1] as u32, shape[2]);
    guarded(py, || png::write(&path, width, height, channels, &data))
}

/// Registers the PNG functions on the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    crate::add_functions!(m; read_png, write_png);
    Ok(())
}
