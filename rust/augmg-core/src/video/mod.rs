//! Video input: containers through FFmpeg, PNG/JPEG sequences through `image`, resampled to
//! a working size and rate ([`WORKING_SIZE`] 160x120 at [`WORKING_FPS`] 20 fps, gray u8).
//!
//! # Inputs
//! - Containers FFmpeg reads (MP4/H.264 with B-frames, VP9 in MP4/WebM, AVI, ...): the best
//!   video stream, every frame in presentation (pts) order; audio is ignored.
//! - Image sequences: a directory (its `.png`/`.jpg`/`.jpeg` files in natural order, other
//!   files ignored), a printf pattern such as `frames/%04d.png` (first index 0..=4, then
//!   consecutive, like FFmpeg's image2), or a single image. They play at
//!   `DecodeOptions::sequence_fps` (default 25, FFmpeg's image2 default).
//!
//! # Working size: letterbox (default) or stretch
//! The default is [`Fit::Letterbox`]: scale to fit inside the working size, keep the aspect
//! ratio, centre, pad with black. The reference clips are portrait (1080x1920) and landscape
//! (1768x994) while the working size is 4:3; stretching a portrait frame into 160x120 squeezes
//! a body 3.2x horizontally, which distorts silhouettes, flow and 3D SIFT gradients and breaks
//! pose matching. Black bars are static, so frame differencing ignores them. `Video::placement`
//! maps source pixels to working pixels. [`Fit::Stretch`] is there when the whole frame must
//! be filled. Resizing is an area (box) filter in Rust, the same for every backend.
//!
//! # Frame rate
//! By nearest timestamp (see [`timing`]): output frame i at t = i / fps shows the source frame
//! whose presentation time is nearest (ties go to the earlier frame); the output covers the
//! source's duration, so there are ceil(frames / source_fps * fps) frames for a constant-rate
//! source. `fps: None` keeps every frame.
//!
//! # Gray
//! FFmpeg's swscale conversion to GRAY8 (the luma plane, expanded from video range to full
//! range); image sequences use the BT.601 weights swscale uses for RGB input.
//!
//! # Scaling
//! Containers are scaled by swscale's area filter inside the backend (`SWS_AREA`; the
//! program backend runs `scale=w:h:flags=area`, the same swscale call), straight from the
//! decoded picture to the letterboxed content size, so no native-size frame is copied;
//! image sequences and `size: None` go through the Rust area filter in [`resize`].
//!
//! # Errors
//! A missing, garbage or unopenable file, a corrupt or cut-short packet, a decoder error, a
//! stream that ends before the frame count its container declares: all are [`VideoError`]s
//! whose message names the file and the frame index (frames before the damage are still
//! delivered to `frames_rgb`). Nothing panics across the API (panics inside are caught and
//! reported as errors) and nothing waits on input that never comes.
//!
//! # Backends and packaging (decision)
//! Two container backends give the same frames (gray frames agree to within rounding on
//! every shared clip; see `tests/video_decode.rs`):
//! - `linked_ffmpeg`: `ffmpeg-next` linked against the system FFmpeg (docs/DESIGN.md §3), cargo feature
//!   `ffmpeg`, on by default in this crate, so `cargo test` exercises it;
//! - `cli`: the `ffmpeg`/`ffprobe` programs as subprocesses ([`cli`]);
//! - `external`: a decoder the caller supplies ([`ExternalDecoder`]): the Python bindings
//!   wrap PyAV, whose per-platform wheels (bundled in the Blender extension) carry FFmpeg.
//!
//! The Python wheel is built WITHOUT the `ffmpeg` feature (augmg-py depends on this crate
//! with `default-features = false`; its own `ffmpeg` feature is off by default), so Python
//! decodes containers through PyAV (its wheels carry their own FFmpeg; the Blender extension
//! bundles one per platform) or, without it, the `ffmpeg` program. Measured reasons:
//! - `maturin build --release --zig` (the one abi3 manylinux_2_28 wheel for Blender 4.2-5.x)
//!   fails with the feature on: ffmpeg-sys-next's build script compiles a probe against
//!   `/usr/include/x86_64-linux-gnu/libav*` with zig's glibc-2.28 headers, which clash with
//!   Debian 12's (`unknown type name '__time64_t'`).
//! - Even when linked, Debian's libavcodec.so.59 is not a manylinux system library: the wheel
//!   would have to bundle it and its codec libraries (x264, x265, vpx, dav1d, aom, ...), all
//!   built against glibc 2.36, so the wheel would no longer load on a glibc-2.28 Blender.
//!   Blender's own FFmpeg is linked statically with hidden symbols (`nm -D` on bpy's
//!   `__init__.so` shows no `av_*`), so there is nothing to reuse either.
//! - PyAV and the program cost little: both hand over frames already scaled to 160x120
//!   (~19 kB a frame); decoding dominates either way.
//!
//! A developer who wants the linked decoder in Python builds with
//! `maturin develop --features ffmpeg` (no `--zig`).

pub mod cli;
mod decode;
mod error;
mod external;
mod frames;
#[cfg(feature = "ffmpeg")]
pub mod linked_ffmpeg;
pub mod resize;
mod sequence;
mod source;
pub mod timing;

pub use decode::{
    default_backend, frame_rgb, frames_rgb, frames_rgb_with, has_native_ffmpeg, load_video,
    load_video_with,
};
pub use error::VideoError;
pub use external::{ExternalDecoder, ExternalOpener, ExternalStream, Opened};
pub use frames::{
    Backend, DecodeOptions, Fit, Placement, RgbFrame, SourceInfo, SourceKind, Video, WORKING_FPS,
    WORKING_SIZE,
};
