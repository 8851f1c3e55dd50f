//! Optical flow against known translations of a smooth textured image.

use augmg_core::features::flow::{optical_flow, optical_flow_f32};
use augmg_core::features::FlowParams;

/// A band-limited texture (sum of oriented sinusoids), 0..255.
fn texture(x: f32, y: f32) -> f32 {
    let waves = [
        (0.21f32, 0.07f32, 0.0f32),
        (-0.05, 0.26, 1.3),
        (0.13, -0.17, 2.1),
        (0.31, 0.19, 0.4),
        (0.04, 0.09, 2.9),
    ];
    let s: f32 = waves
        .iter()
        .map(|(a, b, p)| (a * x + b * y + p).sin())
        .sum();
    128.0 + 22.0 * s
}

fn frames(w: usize, h: usize, dx: f32, dy: f32) -> (Vec<f32>, Vec<f32>) {
    let mut a = Vec::with_capacity(w * h);
    let mut b = Vec::with_capacity(w * h);
    for y in 0..h {
        for x in 0..w {
            a.push(texture(x as f32, y as f32));
            // b(x) = a(x - d): pixel x of a moves to x + d.
            b.push(texture(x as f32 - dx, y as f32 - dy));
        }
    }
    (a, b)
}

/// Mean and worst flow error over pixels at least `margin` from the border.
fn errors(w: usize, h: usize, dx: f32, dy: f32, params: &FlowParams) -> (f32, f32) {
    let (a, b) = frames(w, h, dx, dy);
    let f = optical_flow_f32(&a, &b, w, h, params);
    let margin = 12;
    let (mut sum, mut worst, mut n) = (0f32, 0f32, 0);
    for y in margin..h - margin {
        for x in margin..w - margin {
            let i = y * w + x;
            let e = (f.u[i] - dx).hypot(f.v[i] - dy);
            sum += e;
            worst = worst.max(e);
            n += 1;
        }
    }
    (sum / n as f32, worst)
}

#[test]
fn subpixel_translation_within_a_tenth_of_a_pixel() {
    for (dx, dy) in [(0.4, -0.3), (1.3, -0.7), (-0.8, 1.6)] {
        let (mean, worst) = errors(160, 120, dx, dy, &FlowParams::default());
        assert!(
            mean < 0.02 && worst < 0.1,
            "d=({dx},{dy}) mean {mean} worst {worst}"
        );
    }
}

#[test]
fn large_translation_needs_and_gets_the_pyramid() {
    let (mean, worst) = errors(160, 120, 3.6, -2.4, &FlowParams::default());
    assert!(mean < 0.02 && worst < 0.1, "mean {mean} worst {worst}");
    let flat = FlowParams {
        levels: 1,
        ..FlowParams::default()
    };
    let (mean1, _) = errors(160, 120, 3.6, -2.4, &flat);
    assert!(mean1 > mean, "single level {mean1} vs pyramid {mean}");
}

#[test]
fn u8_frames_of_a_moving_square() {
    let (w, h) = (64, 48);
    let mut a = vec![40u8; w * h];
    let mut b = vec![40u8; w * h];
    for y in 0..h {
        for x in 0..w {
            let t = texture(x as f32, y as f32) as u8;
            if (16..32).contains(&x) && (16..32).contains(&y) {
                a[y * w + x] = t;
            }
            if (18..34).contains(&x) && (17..33).contains(&y) {
                b[y * w + x] = texture(x as f32 - 2.0, y as f32 - 1.0) as u8;
            }
        }
    }
    let f = optical_flow(&a, &b, w, h, &FlowParams::default());
    let i = 24 * w + 24;
    assert!(
        (f.u[i] - 2.0).abs() < 0.2 && (f.v[i] - 1.0).abs() < 0.2,
        "({}, {})",
        f.u[i],
        f.v[i]
    );
}
