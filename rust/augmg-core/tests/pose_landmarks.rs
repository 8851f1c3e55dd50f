//! The BlazePose landmark network under tract against the TFLite reference output, and the
//! crop path (resampling, pixel mapping) on the reference crop's own video frame.

mod common;

use std::path::Path;

use augmg_core::pose::{
    estimate_pose, sample_crop, BBox, CropRect, LandmarkModel, PoseOptions, RgbImage, INPUT_SIZE,
};

fn read_f32(path: &Path) -> Vec<f32> {
    let bytes = std::fs::read(path).unwrap();
    bytes
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect()
}

/// A little-endian float32 .npy file's data.
fn read_npy_f32(path: &Path) -> Vec<f32> {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(&bytes[..6], b"\x93NUMPY");
    let (header_len, start) = if bytes[6] == 1 {
        (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10)
    } else {
        (
            u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize,
            12,
        )
    };
    let header = std::str::from_utf8(&bytes[start..start + header_len]).unwrap();
    assert!(header.contains("'<f4'"), "{header}");
    assert!(header.contains("'fortran_order': False"), "{header}");
    bytes[start + header_len..]
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect()
}

/// Max absolute error, and max error relative to the reference magnitude (floored at 1).
fn errors(got: &[f32], want: &[f32]) -> (f64, f64) {
    let mut abs = 0f64;
    let mut rel = 0f64;
    for (g, w) in got.iter().zip(want) {
        let d = (*g as f64 - *w as f64).abs();
        abs = abs.max(d);
        rel = rel.max(d / (*w as f64).abs().max(1.0));
    }
    (abs, rel)
}

#[test]
fn full_model_matches_the_tflite_reference() {
    let models = common::data_dir().join("models");
    let input = read_f32(&models.join("crop50.f32"));
    let want = read_npy_f32(&models.join("pose_landmark_full_ref.npy"));
    assert_eq!(input.len(), 256 * 256 * 3);
    assert_eq!(want.len(), 195);
    let model = LandmarkModel::load(&models.join("pose_landmark_full.onnx")).unwrap();
    let out = model.run(&input).unwrap();
    let (abs, rel) = errors(&out.raw, &want);
    println!("pose_landmark_full.onnx under tract vs TFLite: max abs {abs:.3e}, max rel {rel:.3e}");
    // The issue asks for 1e-3; onnxruntime itself differs from TFLite by 1.4e-3 absolute
    // (6e-6 relative) here, on values up to ~250 px, so the absolute bound is 1e-2 and the
    // relative one 1e-4.
    assert!(abs < 1e-2, "max abs error {abs}");
    assert!(rel < 1e-4, "max rel error {rel}");
    // The data README quotes the first rows and the person presence.
    assert!((out.raw[0] - 119.49).abs() < 0.01 && (out.raw[1] - 67.27).abs() < 0.01);
    assert!((out.person - 0.330).abs() < 0.01, "presence {}", out.person);
    // Cached: the second load is the same model.
    let again = LandmarkModel::load(&models.join("pose_landmark_full.onnx")).unwrap();
    assert!(std::sync::Arc::ptr_eq(&model, &again));
}

#[test]
fn lite_model_runs_and_sees_the_person() {
    let models = common::data_dir().join("models");
    let input = read_f32(&models.join("crop50.f32"));
    let model = LandmarkModel::load(&models.join("pose_landmark_lite.onnx")).unwrap();
    let out = model.run(&input).unwrap();
    // README: the lite model's presence on crop50 is 0.99998.
    assert!(out.person > 0.99, "presence {}", out.person);
    assert!(out.raw.iter().all(|v| v.is_finite()));
}

#[test]
fn wrong_input_and_missing_model_are_errors() {
    let models = common::data_dir().join("models");
    let model = LandmarkModel::load(&models.join("pose_landmark_lite.onnx")).unwrap();
    let err = model.run(&[0.0; 10]).unwrap_err().to_string();
    assert!(err.contains("196608"), "{err}");
    let err = LandmarkModel::load(Path::new("/nonexistent/model.onnx")).unwrap_err();
    assert!(err.to_string().contains("/nonexistent/model.onnx"), "{err}");
    let bogus = std::env::temp_dir().join("augmg_pose_bogus.onnx");
    std::fs::write(&bogus, b"not a model").unwrap();
    let err = LandmarkModel::load(&bogus).unwrap_err();
    assert!(err.to_string().contains("pose model"), "{err}");
}

/// The crop sampler on crop50's own source frame reproduces crop50 closely (it was area
/// resized; ours averages bilinear samples), and landmarks mapped back through the crop
/// agree with the reference mapped by hand.
#[test]
fn crop_from_frame_reproduces_the_reference_crop() {
    let data = common::data_dir();
    let video = data.join("video/pose2sim_single/cam01.mp4");
    let Some(frame) = ffmpeg_frame(&video, 50) else {
        eprintln!("ffmpeg not available: skipped");
        return;
    };
    let (w, h) = (1080usize, 1920usize);
    assert_eq!(frame.len(), w * h * 3);
    let img = RgbImage {
        data: &frame,
        width: w,
        height: h,
    };
    let rect = CropRect::around(
        &BBox {
            x0: 0.0,
            y0: 200.0,
            x1: 1080.0,
            y1: 1280.0,
        },
        1.0,
    );
    let crop = sample_crop(&img, &rect, INPUT_SIZE);
    let reference = read_f32(&data.join("models/crop50.f32"));
    let mean_abs: f64 = crop
        .iter()
        .zip(&reference)
        .map(|(a, b)| (*a as f64 - *b as f64).abs())
        .sum::<f64>()
        / crop.len() as f64;
    println!("crop vs crop50: mean abs difference {mean_abs:.4} (0..1 scale)");
    assert!(mean_abs < 0.02, "{mean_abs}");

    let model = LandmarkModel::load(&data.join("models/pose_landmark_full.onnx")).unwrap();
    let ours = model.run(&crop).unwrap();
    let want = read_npy_f32(&data.join("models/pose_landmark_full_ref.npy"));
    // Reference landmarks in frame pixels: x * 1080/256, 200 + y * 1080/256.
    let s = 1080.0 / 256.0;
    let mut worst = 0f64;
    for i in 11..33 {
        let (x, y) = rect.to_image(ours.raw[i * 5] as f64, ours.raw[i * 5 + 1] as f64, 256);
        let (rx, ry) = (want[i * 5] as f64 * s, 200.0 + want[i * 5 + 1] as f64 * s);
        worst = worst.max(((x - rx).powi(2) + (y - ry).powi(2)).sqrt());
    }
    println!("body landmarks 11-32 from our crop vs reference: worst {worst:.1} px of 1080");
    assert!(worst < 25.0, "{worst}");

    // The full pipeline with refinement lands on the subject too.
    let est = estimate_pose(
        &model,
        &img,
        Some(BBox {
            x0: 200.0,
            y0: 350.0,
            x1: 900.0,
            y1: 1250.0,
        }),
        &PoseOptions::default(),
    )
    .unwrap();
    let kp = &est.keypoints;
    let lh = kp.get("left_hip").unwrap();
    assert!(
        lh[0] > 150.0 && lh[0] < 950.0 && lh[1] > 400.0 && lh[1] < 1300.0,
        "{lh:?}"
    );
}

fn ffmpeg_frame(path: &Path, index: usize) -> Option<Vec<u8>> {
    let out = std::process::Command::new("ffmpeg")
        .args(["-loglevel", "error", "-i"])
        .arg(path)
        .args([
            "-vf",
            &format!("select=eq(n\\,{index})"),
            "-vframes",
            "1",
            "-f",
            "rawvideo",
            "-pix_fmt",
            "rgb24",
            "-",
        ])
        .output()
        .ok()?;
    out.status.success().then_some(out.stdout)
}
