//! Container decoding through the linked FFmpeg libraries (`ffmpeg-next`; feature `ffmpeg`).
//!
//! Demux packets of the best video stream, decode with frame threading, flush the decoder at
//! the end (H.264 with B-frames holds `has_b_frames` frames back), and convert each frame
//! with swscale to GRAY8 or RGB24 at native size. Frames leave libavcodec in presentation
//! order; their best-effort timestamps give the times the pipeline orders and resamples by.
//! Read errors, corrupt (cut-short) packets and decoder errors are errors at the frame index
//! reached; a stream that ends before the frame count its container declares is `Truncated`.

use std::path::{Path, PathBuf};
use std::sync::Once;

use ff::packet::Ref as _;
use ffmpeg_next as ff;

use super::error::VideoError;
use super::frames::SourceKind;
use super::source::{tag_seconds, Declared, FrameReader, RawFrame, StreamInfo};

static INIT: Once = Once::new();

fn init() {
    INIT.call_once(|| {
        let _ = ff::init();
        ff::util::log::set_level(ff::util::log::Level::Fatal);
    });
}

/// The FFmpeg library version the crate is linked against, e.g. `"59.37.100"` (libavcodec).
pub fn library_version() -> String {
    let v = ff::codec::version();
    format!("{}.{}.{}", v >> 16, (v >> 8) & 0xff, v & 0xff)
}

pub(crate) struct NativeReader {
    path: PathBuf,
    input: ff::format::context::Input,
    stream_index: usize,
    time_base: f64,
    decoder: ff::decoder::Video,
    scaler: Option<ff::software::scaling::Context>,
    pixel: ff::format::Pixel,
    channels: usize,
    target: Option<(u32, u32)>,
    declared: Declared,
    discarded: usize,
    packets: usize,
    eof_sent: bool,
    /// Damage seen while demuxing: reported once the frames before it have been drained.
    damage: Option<String>,
    frames_out: usize,
    decoded: ff::frame::Video,
    converted: ff::frame::Video,
    info: StreamInfo,
}

/// Frames a stream without a frame count should hold: its duration (the stream's own, its
/// `DURATION` tag, or the file's when the video is the only stream) times its rate.
fn frames_from_duration(
    input: &ff::format::context::Input,
    stream: &ff::format::stream::Stream,
    fps: f64,
) -> Declared {
    let own = stream.duration() as f64 * f64::from(stream.time_base());
    let seconds = if stream.duration() > 0 && own.is_finite() {
        Some(own)
    } else if let Some(tagged) = stream.metadata().get("DURATION").and_then(tag_seconds) {
        Some(tagged)
    } else if input.streams().count() == 1 && input.duration() > 0 {
        Some(input.duration() as f64 / f64::from(ff::ffi::AV_TIME_BASE))
    } else {
        None
    };
    Declared::from_duration(seconds, fps)
}

fn rate(r: ff::Rational) -> f64 {
    if r.numerator() > 0 && r.denominator() > 0 {
        f64::from(r)
    } else {
        0.0
    }
}

impl NativeReader {
    /// Opens `path` and its decoder; `channels` is 1 (gray) or 3 (RGB).
    pub(crate) fn open(path: &Path, channels: usize) -> Result<Self, VideoError> {
        init();
        let open_err = |e: ff::Error| VideoError::open(path, e.to_string());
        let input = ff::format::input(path).map_err(open_err)?;
        let (stream_index, time_base, fps, declared, parameters) = {
            let stream = input
                .streams()
                .best(ff::media::Type::Video)
                .ok_or_else(|| VideoError::open(path, "no video stream"))?;
            let fps = match rate(stream.avg_frame_rate()) {
                f if f > 0.0 => f,
                _ => rate(stream.rate()),
            };
            let counted = stream.frames().max(0) as usize;
            let declared = if counted > 0 {
                Declared {
                    frames: counted,
                    estimated: false,
                }
            } else {
                frames_from_duration(&input, &stream, fps)
            };
            (
                stream.index(),
                f64::from(stream.time_base()),
                fps,
                declared,
                stream.parameters(),
            )
        };
        let mut ctx = ff::codec::context::Context::from_parameters(parameters).map_err(open_err)?;
        ctx.set_threading(ff::codec::threading::Config::kind(
            ff::codec::threading::Type::Frame,
        ));
        let decoder = ctx
            .decoder()
            .video()
            .map_err(|e| VideoError::open(path, format!("no decoder for this stream: {e}")))?;
        let codec = decoder
            .codec()
            .map(|c| c.name().to_string())
            .unwrap_or_else(|| format!("{:?}", decoder.id()).to_lowercase());
        let (width, height) = (decoder.width(), decoder.height());
        if width == 0 || height == 0 {
            return Err(VideoError::open(path, "video stream has no frame size"));
        }
        Ok(NativeReader {
            path: path.to_path_buf(),
            input,
            stream_index,
            time_base,
            decoder,
            scaler: None,
            pixel: if channels == 1 {
                ff::format::Pixel::GRAY8
            } else {
                ff::format::Pixel::RGB24
            },
            channels,
            target: None,
            declared,
            discarded: 0,
            packets: 0,
            eof_sent: false,
            damage: None,
            frames_out: 0,
            decoded: ff::frame::Video::empty(),
            converted: ff::frame::Video::empty(),
            info: StreamInfo {
                kind: SourceKind::Container,
                codec,
                width,
                height,
                fps,
                backend: "ffmpeg-next",
            },
        })
    }

    /// Stops feeding after damage: flush so the frames before it still come out.
    fn damaged(&mut self, message: String) {
        self.damage = Some(message);
        let _ = self.decoder.send_eof();
        self.eof_sent = true;
    }

    /// Sends the next packet of our stream to the decoder, or end-of-stream.
    fn feed(&mut self) {
        loop {
            let mut packet = ff::Packet::empty();
            match packet.read(&mut self.input) {
                Ok(()) => {
                    if packet.stream() != self.stream_index {
                        continue;
                    }
                    // SAFETY: the packet was just filled by av_read_frame and is valid.
                    let flags = unsafe { (*packet.as_ptr()).flags };
                    if flags & ff::ffi::AV_PKT_FLAG_DISCARD != 0 {
                        self.discarded += 1;
                    }
                    if packet.is_corrupt() {
                        let n = self.packets;
                        return self.damaged(format!(
                            "packet {n} is corrupt or cut short (truncated file?)"
                        ));
                    }
                    self.packets += 1;
                    if let Err(e) = self.decoder.send_packet(&packet) {
                        let n = self.packets - 1;
                        return self.damaged(format!("cannot decode packet {n}: {e}"));
                    }
                    return;
                }
                Err(ff::Error::Eof) => {
                    let _ = self.decoder.send_eof();
                    self.eof_sent = true;
                    return;
                }
                Err(e) => {
                    let n = self.packets;
                    return self.damaged(format!("cannot read packet {n}: {e}"));
                }
            }
        }
    }

    /// End of the stream: the damage that ended it, if any.
    fn end(&mut self) -> Result<Option<RawFrame>, VideoError> {
        match self.damage.take() {
            Some(m) => Err(VideoError::decode(&self.path, self.frames_out, m)),
            None => Ok(None),
        }
    }

    fn convert(&mut self) -> Result<RawFrame, VideoError> {
        let f = &self.decoded;
        let (sw, sh, fmt) = (f.width(), f.height(), f.format());
        let (w, h) = self.target.unwrap_or((sw, sh));
        let stale = self
            .scaler
            .as_ref()
            .map(|s| {
                let d = s.input();
                (d.format, d.width, d.height) != (fmt, sw, sh)
            })
            .unwrap_or(true);
        if stale {
            // The same swscale call as the ffmpeg program's `scale=w:h:flags=area`.
            let flags = if (w, h) == (sw, sh) {
                ff::software::scaling::Flags::BICUBIC
            } else {
                ff::software::scaling::Flags::AREA
            };
            self.scaler = Some(
                ff::software::scaling::Context::get(fmt, sw, sh, self.pixel, w, h, flags).map_err(
                    |e| {
                        VideoError::decode(
                            &self.path,
                            self.frames_out,
                            format!("cannot convert pixel format {fmt:?} ({sw}x{sh}): {e}"),
                        )
                    },
                )?,
            );
            self.converted = ff::frame::Video::empty();
        }
        let scaler = self.scaler.as_mut().expect("scaler was just set");
        scaler
            .run(&self.decoded, &mut self.converted)
            .map_err(|e| {
                VideoError::decode(&self.path, self.frames_out, format!("swscale: {e}"))
            })?;
        let row = w as usize * self.channels;
        let stride = self.converted.stride(0);
        let plane = self.converted.data(0);
        let mut data = Vec::with_capacity(row * h as usize);
        for y in 0..h as usize {
            data.extend_from_slice(&plane[y * stride..y * stride + row]);
        }
        let time = self
            .decoded
            .timestamp()
            .or_else(|| self.decoded.pts())
            .map(|t| t as f64 * self.time_base);
        self.frames_out += 1;
        Ok(RawFrame {
            time,
            width: w,
            height: h,
            data,
        })
    }
}

impl FrameReader for NativeReader {
    fn info(&self) -> &StreamInfo {
        &self.info
    }

    fn scale_to(&mut self, size: (u32, u32)) {
        self.target = Some(size);
    }

    fn next_frame(&mut self) -> Result<Option<RawFrame>, VideoError> {
        loop {
            match self.decoder.receive_frame(&mut self.decoded) {
                Ok(()) => return self.convert().map(Some),
                Err(ff::Error::Other { errno }) if errno == ff::util::error::EAGAIN => {}
                Err(ff::Error::Eof) => return self.end(),
                Err(e) => {
                    return Err(VideoError::decode(
                        &self.path,
                        self.frames_out,
                        format!("decoder: {e}"),
                    ))
                }
            }
            if self.eof_sent {
                return self.end();
            }
            self.feed();
        }
    }

    fn finish(&mut self, decoded: usize) -> Result<(), VideoError> {
        self.declared.check(&self.path, decoded, self.discarded)
    }
}
