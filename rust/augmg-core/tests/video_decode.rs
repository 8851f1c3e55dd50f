//! Video decoding against FFmpeg's own programs: frame counts (ffprobe), frame content in
//! presentation order (ffmpeg `select`), resampled counts, both backends, AVI, image
//! sequences, and clear errors for truncated and garbage files.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use augmg_core::video::{
    frames_rgb, load_video, timing, Backend, DecodeOptions, Fit, SourceKind, VideoError,
};

fn videos() -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![common::data_dir().join("video")];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|e| {
                ["mp4", "avi", "webm", "mkv", "mov"].contains(&e.to_str().unwrap())
            }) {
                out.push(p);
            }
        }
    }
    out.sort();
    assert_eq!(out.len(), 5, "expected the 5 shared clips: {out:?}");
    out
}

/// `ffprobe -count_frames`: frames decoded and the average rate of the first video stream.
fn ffprobe_count(path: &Path) -> (usize, f64) {
    let out = Command::new("ffprobe")
        .args(["-v", "error", "-count_frames", "-select_streams", "v:0"])
        .args([
            "-show_entries",
            "stream=nb_read_frames,avg_frame_rate",
            "-of",
            "csv=p=0",
        ])
        .arg(path)
        .output()
        .expect("ffprobe runs");
    let text = String::from_utf8(out.stdout).unwrap();
    let mut parts = text.trim().split(',');
    let rate = parts.next().unwrap();
    let (n, d) = rate.split_once('/').unwrap();
    let fps = n.parse::<f64>().unwrap() / d.parse::<f64>().unwrap();
    (parts.next().unwrap().parse().unwrap(), fps)
}

/// Frame `k` (display order) as gray at native size, by the ffmpeg program's `select`.
fn ffmpeg_frame(path: &Path, k: usize, pix: &str) -> Vec<u8> {
    let out = Command::new("ffmpeg")
        .args(["-v", "error", "-nostdin", "-i"])
        .arg(path)
        .args(["-map", "0:v:0", "-vf", &format!("select=eq(n\\,{k})")])
        .args([
            "-fps_mode",
            "passthrough",
            "-frames:v",
            "1",
            "-pix_fmt",
            pix,
        ])
        .args(["-f", "rawvideo", "pipe:1"])
        .output()
        .expect("ffmpeg runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

fn mean_abs_diff(a: &[u8], b: &[u8]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (*x as f64 - *y as f64).abs())
        .sum::<f64>()
        / a.len() as f64
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("augmg-video-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn opts(size: Option<(u32, u32)>, fps: Option<f64>, backend: Backend) -> DecodeOptions {
    DecodeOptions {
        size,
        fps,
        backend,
        ..Default::default()
    }
}

#[test]
fn every_shared_video_decodes_with_ffprobes_frame_count() {
    for path in videos() {
        let (expected, fps) = ffprobe_count(&path);
        let v = load_video(&path, &opts(Some((160, 120)), None, Backend::Auto)).unwrap();
        assert_eq!(v.frame_count(), expected, "{}", path.display());
        assert_eq!(v.source.frame_count, expected);
        assert_eq!(v.source.kind, SourceKind::Container);
        assert!((v.source.fps - fps).abs() < 1e-6);
        assert_eq!((v.width, v.height, v.channels), (160, 120, 1));
        assert_eq!(v.frames.len(), expected * 160 * 120);
        assert_eq!(v.source_indices, (0..expected).collect::<Vec<_>>());
        // Presentation order: times strictly increase, one nominal frame apart.
        for w in v.source_times.windows(2) {
            assert!(
                (w[1] - w[0] - 1.0 / fps).abs() < 1e-3,
                "{}: {w:?}",
                path.display()
            );
        }
        // Resampled to 20 fps by nearest timestamp.
        let r = load_video(&path, &DecodeOptions::default()).unwrap();
        assert_eq!(
            r.frame_count(),
            timing::resampled_count(expected, fps, 20.0)
        );
        assert_eq!(r.fps, 20.0);
        for (i, &k) in r.source_indices.iter().enumerate() {
            let t = i as f64 / 20.0;
            assert!((v.source_times[k] - t).abs() <= 0.5 / fps + 1e-6);
            assert_eq!(r.frame(i), v.frame(k), "{} out {i} src {k}", path.display());
        }
    }
}

#[test]
fn resampled_counts_of_the_shared_clips() {
    let dir = common::data_dir().join("video");
    let cam01 = dir.join("pose2sim_single/cam01.mp4");
    let demo = dir.join("sports2d/demo.mp4");
    assert_eq!(
        load_video(&cam01, &DecodeOptions::default())
            .unwrap()
            .frame_count(),
        34
    );
    assert_eq!(
        load_video(&demo, &DecodeOptions::default())
            .unwrap()
            .frame_count(),
        154
    );
    let at = |fps| opts(Some((32, 24)), Some(fps), Backend::Auto);
    assert_eq!(load_video(&cam01, &at(60.0)).unwrap().frame_count(), 100);
    assert_eq!(load_video(&cam01, &at(25.0)).unwrap().frame_count(), 42);
    assert_eq!(load_video(&demo, &at(60.0)).unwrap().frame_count(), 460);
}

#[test]
fn b_frame_video_matches_ffmpeg_select_frame_by_frame() {
    // cam01 is H.264 High with B-frames: decode order differs from display order.
    let path = common::data_dir().join("video/pose2sim_single/cam01.mp4");
    let v = load_video(&path, &DecodeOptions::native()).unwrap();
    assert_eq!((v.width, v.height), (1080, 1920));
    for k in [0usize, 1, 2, 3, 37, 50, 98, 99] {
        let reference = ffmpeg_frame(&path, k, "gray");
        let d = mean_abs_diff(v.frame(k), &reference);
        assert!(d < 0.5, "frame {k}: mean abs diff {d}");
        if k > 0 {
            // The comparison can tell neighbouring frames apart.
            let other = mean_abs_diff(v.frame(k - 1), &reference);
            assert!(other > d + 0.1, "frame {k}: neighbour {other} vs {d}");
        }
    }
}

#[test]
fn cli_backend_gives_the_same_frames() {
    for path in videos() {
        let o = opts(Some((160, 120)), Some(20.0), Backend::Cli);
        let a = load_video(&path, &o).unwrap();
        let b = load_video(&path, &DecodeOptions::default()).unwrap();
        assert_eq!(a.source.backend, "ffmpeg-cli");
        assert_eq!(a.source_indices, b.source_indices, "{}", path.display());
        assert_eq!(a.source.frame_count, b.source.frame_count);
        let d = mean_abs_diff(&a.frames, &b.frames);
        assert!(d < 0.05, "{}: {d}", path.display());
    }
}

#[test]
fn rgb_frames_at_native_size_match_ffmpeg() {
    let path = common::data_dir().join("video/pose2sim_single/cam02.mp4"); // VP9
    let frames = frames_rgb(&path, &[60, 5, 60], Backend::Auto).unwrap();
    assert_eq!(frames.len(), 3);
    assert_eq!((frames[0].width, frames[0].height), (1080, 1920));
    assert_eq!(frames[0], frames[2]);
    let reference = ffmpeg_frame(&path, 60, "rgb24");
    let d = mean_abs_diff(&frames[0].data, &reference);
    assert!(d < 2.0, "mean abs diff {d}");
    let one = augmg_core::video::frame_rgb(&path, 5).unwrap();
    assert_eq!(one, frames[1]);
    let err = frames_rgb(&path, &[100], Backend::Auto).unwrap_err();
    assert!(
        matches!(
            err,
            VideoError::OutOfRange {
                index: 100,
                count: 100,
                ..
            }
        ),
        "{err}"
    );
}

#[test]
fn letterbox_and_stretch() {
    let path = common::data_dir().join("video/pose2sim_single/cam03.mp4");
    let v = load_video(&path, &opts(Some((160, 120)), Some(20.0), Backend::Auto)).unwrap();
    let p = v.placement;
    assert_eq!(
        (p.content_width, p.content_height, p.offset_x, p.offset_y),
        (68, 120, 46, 0)
    );
    let f = v.frame(10);
    for y in 0..120 {
        assert!(f[y * 160..y * 160 + 46].iter().all(|&x| x == 0));
        assert!(f[y * 160 + 114..y * 160 + 160].iter().all(|&x| x == 0));
    }
    assert!(f.iter().map(|&x| x as u64).sum::<u64>() > 0);
    let s = load_video(
        &path,
        &DecodeOptions {
            fit: Fit::Stretch,
            ..DecodeOptions::default()
        },
    )
    .unwrap();
    assert_eq!(s.placement.content_width, 160);
    let rgb = load_video(
        &path,
        &DecodeOptions {
            gray: false,
            ..DecodeOptions::default()
        },
    )
    .unwrap();
    assert_eq!(rgb.channels, 3);
    assert_eq!(rgb.frames.len(), rgb.frame_count() * 160 * 120 * 3);
}

fn make_avi(dir: &Path, codec: &str) -> PathBuf {
    let out = dir.join(format!("test_{codec}.avi"));
    let st = Command::new("ffmpeg")
        .args(["-v", "error", "-nostdin", "-y", "-f", "lavfi", "-i"])
        .arg("testsrc=size=320x240:rate=25")
        .args(["-frames:v", "30", "-c:v", codec])
        .arg(&out)
        .status()
        .unwrap();
    assert!(st.success());
    out
}

#[test]
fn avi_files_decode() {
    let dir = scratch("avi");
    for codec in ["mjpeg", "mpeg4"] {
        let avi = make_avi(&dir, codec);
        for backend in [Backend::Auto, Backend::Cli] {
            let v = load_video(&avi, &opts(None, None, backend)).unwrap();
            assert_eq!(v.frame_count(), 30, "{codec} {backend:?}");
            assert_eq!((v.width, v.height), (320, 240));
            assert_eq!(v.source.fps, 25.0);
            let r = load_video(&avi, &opts(Some((160, 120)), Some(20.0), backend)).unwrap();
            assert_eq!(r.frame_count(), 24);
        }
    }
    std::fs::remove_dir_all(dir).unwrap();
}

fn write_sequence(dir: &Path, ext: &str, n: usize) {
    for i in 0..n {
        let img = image::RgbImage::from_fn(64, 48, |x, y| {
            let on = x >= 4 * i as u32 && x < 4 * i as u32 + 10 && (10..30).contains(&y);
            if on {
                image::Rgb([250, 250, 250])
            } else {
                image::Rgb([20, 40, 60])
            }
        });
        img.save(dir.join(format!("frame_{i:04}.{ext}"))).unwrap();
    }
}

#[test]
fn image_sequences_from_a_directory_and_a_pattern() {
    for ext in ["png", "jpg"] {
        let dir = scratch(&format!("seq-{ext}"));
        write_sequence(&dir, ext, 12);
        std::fs::write(dir.join("labels.json"), "{}").unwrap(); // ignored
        let native = DecodeOptions {
            sequence_fps: 20.0,
            ..DecodeOptions::native()
        };
        let a = load_video(&dir, &native).unwrap();
        let pattern = dir.join(format!("frame_%04d.{ext}"));
        let b = load_video(&pattern, &native).unwrap();
        assert_eq!(a.frame_count(), 12);
        assert_eq!(a.frames, b.frames);
        assert_eq!(a.source.kind, SourceKind::ImageSequence);
        assert_eq!((a.width, a.height, a.fps), (64, 48, 20.0));
        // BT.601 gray of (20, 40, 60) and of the white square.
        let f = a.frame(3);
        let bg = f[0] as i32;
        assert!((bg - 36).abs() <= 2, "{bg}");
        assert!(f[20 * 64 + 14] > 240);
        // Default sequence rate 25 fps resampled to 20: 12 frames last 0.48 s -> 10 frames.
        let r = load_video(&dir, &DecodeOptions::default()).unwrap();
        assert_eq!(r.frame_count(), 10);
        assert_eq!((r.width, r.height), (160, 120));
        std::fs::remove_dir_all(dir).unwrap();
    }
}

#[test]
fn corrupt_image_in_a_sequence_names_the_file_and_frame() {
    let dir = scratch("seq-bad");
    write_sequence(&dir, "png", 6);
    let bad = dir.join("frame_0004.png");
    let bytes = std::fs::read(&bad).unwrap();
    std::fs::write(&bad, &bytes[..bytes.len() / 2]).unwrap();
    let err = load_video(&dir, &DecodeOptions::default()).unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("frame 4") && msg.contains("frame_0004.png"),
        "{msg}"
    );
    assert_eq!(err.frame(), Some(4));
    std::fs::remove_dir_all(dir).unwrap();
}

fn half_copy(src: &Path, dir: &Path) -> PathBuf {
    let bytes = std::fs::read(src).unwrap();
    let out = dir.join(format!(
        "half_{}",
        src.file_name().unwrap().to_string_lossy()
    ));
    std::fs::write(&out, &bytes[..bytes.len() / 2]).unwrap();
    out
}

#[test]
fn truncated_and_garbage_files_give_clear_errors() {
    let dir = scratch("bad");
    let data = common::data_dir().join("video");
    let garbage = dir.join("garbage.mp4");
    let mut x: u64 = 0x9e3779b97f4a7c15;
    let noise: Vec<u8> = (0..200_000)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x as u8
        })
        .collect();
    std::fs::write(&garbage, &noise).unwrap();
    let empty = dir.join("empty.mp4");
    std::fs::write(&empty, b"").unwrap();
    let cases = [
        // moov box at the end: half the file has no index at all.
        (
            half_copy(&data.join("pose2sim_single/cam01.mp4"), &dir),
            "open",
        ),
        // moov box first (VP9, with audio): the index promises frames the file lacks.
        (
            half_copy(&data.join("pose2sim_single/cam02.mp4"), &dir),
            "stream",
        ),
        (half_copy(&data.join("sports2d/demo.mp4"), &dir), "stream"),
        (garbage, "open"),
        (empty, "open"),
        (dir.join("missing.mp4"), "open"),
    ];
    for (file, kind) in &cases {
        for backend in [Backend::Auto, Backend::Cli] {
            let err = load_video(file, &opts(Some((160, 120)), Some(20.0), backend))
                .expect_err(&format!("{} must fail", file.display()));
            let msg = err.to_string();
            assert!(msg.contains(&file.display().to_string()), "{msg}");
            assert!(msg.contains("frame"), "{msg}");
            match *kind {
                "open" => assert!(matches!(err, VideoError::Open { .. }), "{backend:?}: {msg}"),
                _ => {
                    let f = err.frame().unwrap();
                    assert!(
                        matches!(
                            err,
                            VideoError::Truncated { .. } | VideoError::Decode { .. }
                        ),
                        "{backend:?}: {msg}"
                    );
                    assert!(f > 0, "{backend:?}: {msg}");
                }
            }
            eprintln!("{backend:?}: {msg}");
        }
    }
    std::fs::remove_dir_all(dir).unwrap();
}

/// A Matroska file made by the ffmpeg program: `frames` of test pattern at 60 fps, with
/// `audio_s` seconds of tone beside them when > 0.
fn make_mkv(dir: &Path, name: &str, frames: usize, audio_s: f64) -> PathBuf {
    let out = dir.join(name);
    let mut cmd = Command::new("ffmpeg");
    cmd.args(["-v", "error", "-nostdin", "-y", "-f", "lavfi", "-i"])
        .arg("testsrc=size=320x240:rate=60");
    if audio_s > 0.0 {
        cmd.args([
            "-f",
            "lavfi",
            "-t",
            &audio_s.to_string(),
            "-i",
            "sine=frequency=440",
        ]);
    }
    let st = cmd
        .args([
            "-frames:v",
            &frames.to_string(),
            "-c:v",
            "libx264",
            "-g",
            "10",
        ])
        .arg(&out)
        .status()
        .unwrap();
    assert!(st.success());
    out
}

/// Issue 18: Matroska declares no frame count; its duration tells that half a file is cut.
#[test]
fn a_truncated_matroska_file_is_an_error_and_whole_ones_are_not() {
    let dir = scratch("mkv");
    let whole = make_mkv(&dir, "whole.mkv", 100, 0.0);
    let long_audio = make_mkv(&dir, "long_audio.mkv", 100, 3.0);
    let half = half_copy(&whole, &dir);
    // Both backends: the linked FFmpeg and the `ffmpeg` program (the wheel's).
    for backend in [Backend::Native, Backend::Cli] {
        for file in [&whole, &long_audio] {
            let v = load_video(file, &opts(None, None, backend)).unwrap();
            assert_eq!(v.frame_count(), 100, "{} {backend:?}", file.display());
        }
        let err = load_video(&half, &opts(None, None, backend)).unwrap_err();
        let msg = err.to_string();
        assert!(
            matches!(err, VideoError::Truncated { .. }),
            "{backend:?}: {msg}"
        );
        assert!(
            msg.contains("half_whole.mkv") && msg.contains("100 frames"),
            "{backend:?}: {msg}"
        );
    }
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn bad_options_are_rejected() {
    let path = common::data_dir().join("video/pose2sim_single/cam01.mp4");
    for o in [
        opts(Some((0, 120)), Some(20.0), Backend::Auto),
        opts(Some((160, 120)), Some(0.0), Backend::Auto),
        opts(Some((160, 120)), Some(f64::NAN), Backend::Auto),
    ] {
        assert!(matches!(load_video(&path, &o), Err(VideoError::Invalid(_))));
    }
}

/// Decoding rate of both backends on every shared clip (run with `--ignored --nocapture`).
#[test]
#[ignore]
fn decode_speed() {
    for path in videos() {
        for backend in [Backend::Native, Backend::Cli] {
            let t = std::time::Instant::now();
            let v = load_video(&path, &opts(Some((160, 120)), Some(20.0), backend)).unwrap();
            let s = t.elapsed().as_secs_f64();
            println!(
                "{} {:?}: {} source frames {}x{} in {:.2} s = {:.0} frames/s",
                path.file_name().unwrap().to_string_lossy(),
                backend,
                v.source.frame_count,
                v.source.width,
                v.source.height,
                s,
                v.source.frame_count as f64 / s
            );
        }
    }
}
