//! Public entry points: `load_video`, `frame_rgb`, `frames_rgb`, and the ordering and
//! resampling pipeline shared by every backend.

use std::path::Path;

use super::cli::CliReader;
use super::error::VideoError;
use super::external::{ExternalOpener, ExternalReader};
use super::frames::{Backend, DecodeOptions, Placement, RgbFrame, SourceInfo, Video};
use super::resize::{placement, Resizer};
use super::sequence::SequenceReader;
use super::source::{classify, FrameReader, Input, RawFrame, StreamInfo};
use super::timing::NearestSelector;

/// Frames held back to put decoder output into presentation order (libavcodec already
/// reorders B-frames; this only guards against a decoder or muxer that does not).
const REORDER_DEPTH: usize = 4;

/// Whether this build links FFmpeg (`ffmpeg` feature).
pub fn has_native_ffmpeg() -> bool {
    cfg!(feature = "ffmpeg")
}

/// The backend `Backend::Auto` resolves to in this build.
pub fn default_backend() -> Backend {
    if has_native_ffmpeg() {
        Backend::Native
    } else {
        Backend::Cli
    }
}

fn open_reader(
    path: &Path,
    channels: usize,
    opts: &DecodeOptions,
    external: Option<ExternalOpener<'_>>,
) -> Result<Box<dyn FrameReader>, VideoError> {
    match classify(path)? {
        Input::Images(files) => Ok(Box::new(SequenceReader::open(
            path,
            files,
            channels,
            opts.sequence_fps,
        )?)),
        Input::Container(file) => {
            let backend = match opts.backend {
                Backend::Auto => default_backend(),
                b => b,
            };
            match backend {
                Backend::Cli => Ok(Box::new(CliReader::open(&file, channels)?)),
                Backend::External => match external {
                    Some(open) => Ok(Box::new(ExternalReader::open(&file, channels, open)?)),
                    None => Err(VideoError::Backend {
                        file,
                        message: "the external backend was asked for but no decoder was given"
                            .into(),
                    }),
                },
                _ => open_native(&file, channels),
            }
        }
    }
}

#[cfg(feature = "ffmpeg")]
fn open_native(path: &Path, channels: usize) -> Result<Box<dyn FrameReader>, VideoError> {
    Ok(Box::new(super::linked_ffmpeg::NativeReader::open(
        path, channels,
    )?))
}

#[cfg(not(feature = "ffmpeg"))]
fn open_native(path: &Path, _channels: usize) -> Result<Box<dyn FrameReader>, VideoError> {
    Err(VideoError::Backend {
        file: path.to_path_buf(),
        message: "this build has no linked FFmpeg (cargo feature `ffmpeg`); use Backend::Cli"
            .into(),
    })
}

/// A frame in presentation order with its time from the first frame.
struct Timed {
    index: usize,
    time: f64,
    frame: RawFrame,
}

/// Pulls frames from a backend, assigns times and yields them in presentation order.
struct Ordered {
    reader: Box<dyn FrameReader>,
    pending: Vec<(f64, usize, RawFrame)>,
    arrived: usize,
    emitted: usize,
    first_time: Option<f64>,
    last_arrival: f64,
    nominal: f64,
    done: bool,
}

impl Ordered {
    fn new(reader: Box<dyn FrameReader>) -> Self {
        let fps = reader.info().fps;
        Ordered {
            reader,
            pending: Vec::new(),
            arrived: 0,
            emitted: 0,
            first_time: None,
            last_arrival: 0.0,
            nominal: if fps.is_finite() && fps > 0.0 {
                1.0 / fps
            } else {
                0.0
            },
            done: false,
        }
    }

    fn info(&self) -> &StreamInfo {
        self.reader.info()
    }

    /// One nominal frame (seconds); 1/25 s when the container gives no rate.
    fn frame_duration(&self) -> f64 {
        if self.nominal > 0.0 {
            self.nominal
        } else {
            0.04
        }
    }

    fn next(&mut self) -> Result<Option<Timed>, VideoError> {
        while !self.done && self.pending.len() <= REORDER_DEPTH {
            match self.reader.next_frame()? {
                Some(frame) => {
                    let t = match frame.time.filter(|t| t.is_finite()) {
                        Some(t) => t,
                        None if self.arrived == 0 => 0.0,
                        None => self.last_arrival + self.frame_duration(),
                    };
                    self.last_arrival = t;
                    self.pending.push((t, self.arrived, frame));
                    self.arrived += 1;
                }
                None => self.done = true,
            }
        }
        if self.pending.is_empty() {
            return Ok(None);
        }
        let best = (0..self.pending.len())
            .min_by(|&a, &b| {
                let (ta, sa, _) = &self.pending[a];
                let (tb, sb, _) = &self.pending[b];
                ta.total_cmp(tb).then(sa.cmp(sb))
            })
            .expect("not empty");
        let (t, _, frame) = self.pending.swap_remove(best);
        let t0 = *self.first_time.get_or_insert(t);
        let index = self.emitted;
        self.emitted += 1;
        Ok(Some(Timed {
            index,
            time: (t - t0).max(0.0),
            frame,
        }))
    }

    fn finish(&mut self) -> Result<(), VideoError> {
        self.reader.finish(self.emitted)
    }
}

/// Runs `work`, turning a panic anywhere in decoding into an error naming the file.
fn guarded<T>(path: &Path, work: impl FnOnce() -> Result<T, VideoError>) -> Result<T, VideoError> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(work)).unwrap_or_else(|panic| {
        let what = panic
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| panic.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".into());
        Err(VideoError::open(path, format!("internal error: {what}")))
    })
}

/// Fits frames into the working size and stores them.
struct Collector {
    opts_size: Option<(u32, u32)>,
    fit: super::frames::Fit,
    channels: usize,
    resizer: Option<Resizer>,
    /// Where the source picture goes, from the source's native size.
    placement: Placement,
    out_size: (u32, u32),
    started: bool,
    frames: Vec<u8>,
    buffer: Vec<u8>,
    indices: Vec<usize>,
    times: Vec<f64>,
}

impl Collector {
    fn push(&mut self, path: &Path, item: &Timed, copies: usize) -> Result<(), VideoError> {
        if copies == 0 {
            return Ok(());
        }
        let f = &item.frame;
        let dst = self.opts_size.unwrap_or((f.width, f.height));
        if !self.started {
            self.started = true;
            if self.opts_size.is_none() {
                self.out_size = dst;
            }
        } else if self.opts_size.is_none() && dst != self.out_size {
            return Err(VideoError::decode(
                path,
                item.index,
                format!(
                    "frame size changed from {}x{} to {}x{}; ask for a working size",
                    self.out_size.0, self.out_size.1, f.width, f.height
                ),
            ));
        }
        let fresh = self
            .resizer
            .as_ref()
            .map(|r| r.source_size() != (f.width, f.height))
            .unwrap_or(true);
        if fresh {
            // A frame the backend already scaled to the content size is only padded.
            let p = self.placement;
            let content = (p.content_width, p.content_height);
            let fit = if (f.width, f.height) == content {
                super::frames::Fit::Letterbox
            } else {
                self.fit
            };
            self.resizer = Some(Resizer::new(
                (f.width, f.height),
                self.out_size,
                fit,
                self.channels,
            ));
        }
        let r = self.resizer.as_mut().expect("set above");
        self.buffer.resize(r.output_len(), 0);
        r.run(&f.data, f.width as usize * self.channels, &mut self.buffer);
        for _ in 0..copies {
            self.frames.extend_from_slice(&self.buffer);
            self.indices.push(item.index);
            self.times.push(item.time);
        }
        Ok(())
    }
}

/// Decodes `path` (a video file, a directory of PNG/JPEG images, or a printf pattern such as
/// `frames/%04d.png`) into frames at the working size and rate of `opts`.
pub fn load_video(path: impl AsRef<Path>, opts: &DecodeOptions) -> Result<Video, VideoError> {
    load_video_with(path, opts, None)
}

/// [`load_video`], with `external` opening containers when `opts.backend` is
/// [`Backend::External`].
pub fn load_video_with(
    path: impl AsRef<Path>,
    opts: &DecodeOptions,
    external: Option<ExternalOpener<'_>>,
) -> Result<Video, VideoError> {
    let path = path.as_ref();
    opts.validate()?;
    guarded(path, || {
        let channels = opts.channels();
        let mut reader = open_reader(path, channels, opts, external)?;
        let (sw, sh) = (reader.info().width, reader.info().height);
        let out_size = opts.size.unwrap_or((sw, sh));
        let place = placement(sw, sh, out_size.0, out_size.1, opts.fit);
        if opts.size.is_some() {
            reader.scale_to((place.content_width, place.content_height));
        }
        let mut src = Ordered::new(reader);
        let mut col = Collector {
            opts_size: opts.size,
            fit: opts.fit,
            channels,
            resizer: None,
            placement: place,
            out_size,
            started: false,
            frames: Vec::new(),
            buffer: Vec::new(),
            indices: Vec::new(),
            times: Vec::new(),
        };
        let mut count = 0usize;
        let mut last_time = 0.0;
        match opts.fps {
            None => {
                while let Some(item) = src.next()? {
                    count += 1;
                    last_time = item.time;
                    col.push(path, &item, 1)?;
                }
            }
            Some(fps) => {
                let mut sel = NearestSelector::new(fps);
                let mut held: Option<Timed> = None;
                while let Some(item) = src.next()? {
                    count += 1;
                    last_time = item.time;
                    if let Some(h) = held.take() {
                        let n = sel.emit_before(h.time, item.time);
                        col.push(path, &h, n)?;
                    }
                    held = Some(item);
                }
                if let Some(h) = held {
                    let n = sel.emit_last(h.time + src.frame_duration());
                    col.push(path, &h, n)?;
                }
            }
        }
        src.finish()?;
        if count == 0 {
            return Err(VideoError::decode(path, 0, "the stream holds no frames"));
        }
        let info = src.info().clone();
        let duration = last_time + src.frame_duration();
        let source = SourceInfo {
            path: path.to_path_buf(),
            kind: info.kind,
            codec: info.codec,
            width: info.width,
            height: info.height,
            fps: if info.fps > 0.0 {
                info.fps
            } else {
                count as f64 / duration
            },
            frame_count: count,
            duration,
            backend: info.backend,
        };
        let fps = opts.fps.unwrap_or(source.fps);
        Ok(Video {
            width: col.out_size.0,
            height: col.out_size.1,
            channels: channels as u32,
            fps,
            frames: col.frames,
            source_indices: col.indices,
            source_times: col.times,
            placement: col.placement,
            source,
        })
    })
}

/// Frames `indices` (display order, native size) as RGB, decoding the file once up to the
/// largest index; returned in the order asked.
pub fn frames_rgb(
    path: impl AsRef<Path>,
    indices: &[usize],
    backend: Backend,
) -> Result<Vec<RgbFrame>, VideoError> {
    frames_rgb_with(path, indices, backend, None)
}

/// [`frames_rgb`], with `external` opening containers when `backend` is
/// [`Backend::External`].
pub fn frames_rgb_with(
    path: impl AsRef<Path>,
    indices: &[usize],
    backend: Backend,
    external: Option<ExternalOpener<'_>>,
) -> Result<Vec<RgbFrame>, VideoError> {
    let path = path.as_ref();
    guarded(path, || {
        let opts = DecodeOptions {
            backend,
            ..DecodeOptions::native()
        };
        let Some(&max) = indices.iter().max() else {
            return Ok(Vec::new());
        };
        let mut src = Ordered::new(open_reader(path, 3, &opts, external)?);
        let mut found: Vec<Option<RgbFrame>> = vec![None; max + 1];
        let mut wanted = vec![false; max + 1];
        for &i in indices {
            wanted[i] = true;
        }
        let mut count = 0;
        while let Some(item) = src.next()? {
            count += 1;
            if wanted[item.index] {
                found[item.index] = Some(RgbFrame {
                    width: item.frame.width,
                    height: item.frame.height,
                    data: item.frame.data,
                });
            }
            if item.index == max {
                break;
            }
        }
        if count <= max {
            src.finish()?;
            return Err(VideoError::OutOfRange {
                file: path.to_path_buf(),
                index: max,
                count,
            });
        }
        Ok(indices
            .iter()
            .map(|&i| found[i].clone().expect("decoded above"))
            .collect())
    })
}

/// Frame `index` (display order) at native size as RGB, (height, width, 3).
pub fn frame_rgb(path: impl AsRef<Path>, index: usize) -> Result<RgbFrame, VideoError> {
    let mut v = frames_rgb(path, &[index], Backend::Auto)?;
    Ok(v.pop().expect("one frame"))
}
