//! `load_video`, `video_frames_rgb`, `video_backends`: video input as numpy arrays.
//!
//! Decoding runs without the GIL; Rust errors become `VideoError` (a `ValueError`) whose
//! message names the file and frame, and a panic becomes a `VideoError` too.

use std::path::{Path, PathBuf};

use augmg_core::video::{
    self, Backend, DecodeOptions, ExternalDecoder, ExternalOpener, ExternalStream, Fit, Opened,
    SourceKind,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{array4, cube, set_fields, vector};
use crate::errors::{guarded, VideoError};

fn parse_backend(name: &str) -> PyResult<Backend> {
    Backend::parse(name).ok_or_else(|| {
        PyValueError::new_err(format!(
            "unknown video backend {name:?}: use 'auto', 'native', 'cli' or 'pyav'"
        ))
    })
}

/// A Python container decoder (`augmg._pyav.Stream`) as the core's [`ExternalDecoder`]:
/// the pipeline runs without the GIL and takes it back for each frame.
struct PyDecoder {
    stream: Py<PyAny>,
    info: ExternalStream,
}

/// The message of a Python exception (with its type unless a `ValueError`).
fn describe(py: Python<'_>, e: PyErr) -> String {
    let kind = e
        .get_type(py)
        .name()
        .map(|n| n.to_string())
        .unwrap_or_default();
    if kind == "ValueError" {
        e.value(py).to_string()
    } else {
        format!("{kind}: {}", e.value(py))
    }
}

impl PyDecoder {
    fn open(opener: &Py<PyAny>, path: &Path, channels: usize) -> Opened {
        Python::attach(|py| {
            let stream = opener
                .call1(py, (path, channels))
                .map_err(|e| describe(py, e))?;
            let s = stream.bind(py);
            let get = |name: &str| s.getattr(name).map_err(|e| describe(py, e));
            let info = ExternalStream {
                codec: get("codec")?.extract().map_err(|e| describe(py, e))?,
                width: get("width")?.extract().map_err(|e| describe(py, e))?,
                height: get("height")?.extract().map_err(|e| describe(py, e))?,
                fps: get("fps")?.extract().map_err(|e| describe(py, e))?,
                declared_frames: get("declared_frames")?
                    .extract()
                    .map_err(|e| describe(py, e))?,
                estimated: get("estimated")?.extract().map_err(|e| describe(py, e))?,
                backend: "pyav",
            };
            Ok(Box::new(PyDecoder {
                stream: stream.clone_ref(py),
                info,
            }) as Box<dyn ExternalDecoder>)
        })
    }
}

impl ExternalDecoder for PyDecoder {
    fn stream(&self) -> &ExternalStream {
        &self.info
    }

    fn scale_to(&mut self, size: (u32, u32)) {
        Python::attach(|py| {
            // A decoder that cannot scale keeps the native size; the frame-size check
            // then names the file and frame.
            let _ = self.stream.call_method1(py, "scale_to", size);
        })
    }

    fn next_frame(&mut self) -> Result<Option<(Option<f64>, Vec<u8>)>, String> {
        Python::attach(|py| {
            let out = self
                .stream
                .call_method0(py, "read")
                .map_err(|e| describe(py, e))?;
            if out.is_none(py) {
                return Ok(None);
            }
            let (time, data): (Option<f64>, Vec<u8>) =
                out.extract(py).map_err(|e| describe(py, e))?;
            Ok(Some((time, data)))
        })
    }
}

/// The core's opener for the Python `decoder` callable, when given.
fn opener(decoder: &Option<Py<PyAny>>) -> Option<impl Fn(&Path, usize) -> Opened + Sync + '_> {
    decoder
        .as_ref()
        .map(|d| move |path: &Path, channels: usize| PyDecoder::open(d, path, channels))
}

/// Decodes a video file, image directory or printf pattern into
/// `(frames, info)`: frames (F, H, W) or (F, H, W, 3) uint8 and a dict of facts.
#[pyfunction]
#[pyo3(signature = (path, size=Some(augmg_core::WORKING_SIZE), fps=Some(augmg_core::WORKING_FPS), gray=true, fit="letterbox", sequence_fps=25.0, backend="auto", decoder=None))]
#[allow(clippy::too_many_arguments)]
pub fn load_video<'py>(
    py: Python<'py>,
    path: PathBuf,
    size: Option<(u32, u32)>,
    fps: Option<f64>,
    gray: bool,
    fit: &str,
    sequence_fps: f64,
    backend: &str,
    decoder: Option<Py<PyAny>>,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyDict>)> {
    let fit = Fit::parse(fit).ok_or_else(|| {
        PyValueError::new_err(format!("unknown fit {fit:?}: use 'letterbox' or 'stretch'"))
    })?;
    let opts = DecodeOptions {
        size,
        fps,
        gray,
        fit,
        sequence_fps,
        backend: parse_backend(backend)?,
    };
    let open = opener(&decoder);
    let v = guarded(py, || {
        video::load_video_with(&path, &opts, open.as_ref().map(|f| f as ExternalOpener<'_>))
    })?;
    let (n, h, w, c) = (
        v.frame_count(),
        v.height as usize,
        v.width as usize,
        v.channels as usize,
    );
    let frames = if c == 1 {
        cube(py, (n, h, w), v.frames).into_any()
    } else {
        array4(py, (n, h, w, c), v.frames).into_any()
    };
    let info = PyDict::new(py);
    info.set_item("fps", v.fps)?;
    let indices: Vec<i64> = v.source_indices.iter().map(|&i| i as i64).collect();
    info.set_item("source_indices", vector(py, indices))?;
    info.set_item("source_times", vector(py, v.source_times))?;
    let p = v.placement;
    let place = PyDict::new(py);
    set_fields!(place, p; scale_x, scale_y, offset_x, offset_y, content_width, content_height);
    info.set_item("placement", place)?;
    let s = v.source;
    let src = PyDict::new(py);
    set_fields!(src, s; path);
    src.set_item(
        "kind",
        match s.kind {
            SourceKind::Container => "container",
            SourceKind::ImageSequence => "image_sequence",
        },
    )?;
    set_fields!(src, s; codec, width, height, fps, frame_count, duration, backend);
    info.set_item("source", src)?;
    Ok((frames, info))
}

/// Frames `indices` (display order) at native size as RGB, stacked (K, H, W, 3) uint8;
/// the file is decoded once, up to the largest index.
#[pyfunction]
#[pyo3(signature = (path, indices, backend="auto", decoder=None))]
pub fn video_frames_rgb<'py>(
    py: Python<'py>,
    path: PathBuf,
    indices: Vec<usize>,
    backend: &str,
    decoder: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let backend = parse_backend(backend)?;
    let open = opener(&decoder);
    let frames = guarded(py, || {
        video::frames_rgb_with(
            &path,
            &indices,
            backend,
            open.as_ref().map(|f| f as ExternalOpener<'_>),
        )
    })?;
    let (h, w) = frames
        .first()
        .map(|f| (f.height as usize, f.width as usize))
        .unwrap_or((0, 0));
    let k = frames.len();
    let mut flat = Vec::with_capacity(k * h * w * 3);
    for f in &frames {
        if (f.height as usize, f.width as usize) != (h, w) {
            return Err(VideoError::new_err(format!(
                "{}: frames differ in size ({}x{} vs {w}x{h}); ask for them one by one",
                path.display(),
                f.width,
                f.height
            )));
        }
        flat.extend_from_slice(&f.data);
    }
    Ok(array4(py, (k, h, w, 3), flat).into_any())
}

/// Which container decoders this build has: `{"native": bool, "cli": bool, "default": str}`.
#[pyfunction]
pub fn video_backends(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("native", video::has_native_ffmpeg())?;
    d.set_item("cli", py.detach(video::cli::available))?;
    d.set_item(
        "default",
        match video::default_backend() {
            Backend::Native => "native",
            _ => "cli",
        },
    )?;
    let (ffmpeg, ffprobe) = video::cli::programs();
    d.set_item("ffmpeg", ffmpeg)?;
    d.set_item("ffprobe", ffprobe)?;
    Ok(d)
}

/// Registers the video functions, `VideoError` and the working rate and size on the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("WORKING_FPS", augmg_core::WORKING_FPS)?;
    m.add("WORKING_SIZE", augmg_core::WORKING_SIZE)?;
    m.add("VideoError", m.py().get_type::<VideoError>())?;
    crate::add_functions!(m; load_video, video_frames_rgb, video_backends);
    Ok(())
}
