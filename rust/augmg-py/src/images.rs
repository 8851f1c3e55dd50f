//! `read_png`, `write_png`: PNG files as (H, W, 3) uint8 arrays through the core's codec.

use std::path::PathBuf;

use augmg_core::png::{self, RgbPixels};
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

/// Writes an (H, W, 3) uint8 array as an 8-bit RGB PNG (filter type 0 on every row).
#[pyfunction]
pub fn write_png(py: Python<'_>, path: PathBuf, rgb: PyReadonlyArray3<'_, u8>) -> PyResult<()> {
    let shape = rgb.shape();
    let pixels = RgbPixels {
        width: shape[1] as u32,
        height: shape[0] as u32,
        data: if shape[2] == 3 {
            values(&rgb).into_owned()
        } else {
            Vec::new()
        },
    };
    guarded(py, || png::write_rgb(&path, &pixels))
}

/// Registers the PNG functions on the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(read_png, m)?)?;
    m.add_function(wrap_pyfunction!(write_png, m)?)?;
    Ok(())
}
