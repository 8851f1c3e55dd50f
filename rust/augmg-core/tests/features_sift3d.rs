//! 3D SIFT: invariance to rotation about the time axis and to brightness scaling.

use augmg_core::features::{Sift3d, Sift3dParams, Volume};
use augmg_core::learn::Rng;

const N: usize = 41;

/// A smooth random volume (Gaussian blobs over an oblique ramp), N x N x N.
fn volume(seed: u64) -> Vec<f32> {
    let mut r = Rng::new(seed);
    let blobs: Vec<([f32; 3], f32, f32)> = (0..40)
        .map(|_| {
            let c = [
                r.next_f64() as f32 * N as f32,
                r.next_f64() as f32 * N as f32,
                r.next_f64() as f32 * N as f32,
            ];
            (
                c,
                2.0 + 4.0 * r.next_f64() as f32,
                40.0 * (r.next_f64() as f32 - 0.3),
            )
        })
        .collect();
    let mut v = Vec::with_capacity(N * N * N);
    for t in 0..N {
        for y in 0..N {
            for x in 0..N {
                let p = [x as f32, y as f32, t as f32];
                let mut s = 0.9 * p[0] + 0.4 * p[1] + 0.5 * p[2];
                for (c, sd, a) in &blobs {
                    let d2 = (p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) + (p[2] - c[2]).powi(2);
                    s += a * (-d2 / (2.0 * sd * sd)).exp();
                }
                v.push(s);
            }
        }
    }
    v
}

/// The volume rotated by +90 degrees about the t axis: V'(x', y') = V(y', N-1-x').
fn rotate90(v: &[f32]) -> Vec<f32> {
    let mut out = vec![0f32; v.len()];
    for t in 0..N {
        for y in 0..N {
            for x in 0..N {
                out[(t * N + y) * N + x] = v[(t * N + (N - 1 - x)) * N + y];
            }
        }
    }
    out
}

fn cosine(a: &[f32], b: &[f32]) -> f32 {
    let dot: f32 = a.iter().zip(b).map(|(x, y)| x * y).sum();
    let na: f32 = a.iter().map(|x| x * x).sum::<f32>().sqrt();
    let nb: f32 = b.iter().map(|x| x * x).sum::<f32>().sqrt();
    dot / (na * nb)
}

#[test]
fn rotation_about_time_axis_is_undone_by_the_dominant_orientation() {
    for grid in [2, 4] {
        let s = Sift3d::new(Sift3dParams {
            grid,
            ..Default::default()
        })
        .unwrap();
        let raw = Sift3d::new(Sift3dParams {
            grid,
            reorient: false,
            ..Default::default()
        })
        .unwrap();
        for seed in 0..4 {
            let v = volume(seed);
            let rv = rotate90(&v);
            let a = Volume::new(&v, N, N, N).unwrap();
            let b = Volume::new(&rv, N, N, N).unwrap();
            // Points and their images under the rotation (x, y) -> (N-1-y, x).
            for (x, y, t) in [(20, 20, 20), (15, 24, 18), (22, 13, 23)] {
                let (rx, ry) = (N - 1 - y, x);
                let da = s.describe(&a, x, y, t);
                let db = s.describe(&b, rx, ry, t);
                let c = cosine(&da, &db);
                assert!(
                    c > 0.995,
                    "grid {grid} seed {seed} point ({x},{y},{t}): cosine {c}"
                );
                let ua = raw.describe(&a, x, y, t);
                let ub = raw.describe(&b, rx, ry, t);
                assert!(cosine(&ua, &ub) < c, "reorientation should matter");
            }
        }
    }
}

#[test]
fn dominant_orientation_rotates_with_the_volume() {
    let s = Sift3d::new(Sift3dParams::default()).unwrap();
    let v = volume(7);
    let rv = rotate90(&v);
    let a = Volume::new(&v, N, N, N).unwrap();
    let b = Volume::new(&rv, N, N, N).unwrap();
    let u = s.dominant_orientation(&a, 20, 20, 20).unwrap();
    let w = s.dominant_orientation(&b, 20, 20, 20).unwrap();
    // A +90 degree turn maps (ux, uy, ut) to (-uy, ux, ut).
    assert!((w[0] + u[1]).abs() < 1e-5 && (w[1] - u[0]).abs() < 1e-5 && (w[2] - u[2]).abs() < 1e-5);
}

#[test]
fn brightness_scaling_changes_nothing() {
    let s = Sift3d::new(Sift3dParams::default()).unwrap();
    let v = volume(3);
    let bright: Vec<f32> = v.iter().map(|x| 1.7 * x).collect();
    let a = Volume::new(&v, N, N, N).unwrap();
    let b = Volume::new(&bright, N, N, N).unwrap();
    for (x, y, t) in [(20, 20, 20), (12, 30, 15)] {
        let da = s.describe(&a, x, y, t);
        let db = s.describe(&b, x, y, t);
        let worst = da
            .iter()
            .zip(&db)
            .map(|(p, q)| (p - q).abs())
            .fold(0f32, f32::max);
        assert!(worst < 1e-5, "max difference {worst}");
        let n: f32 = da.iter().map(|x| x * x).sum::<f32>().sqrt();
        assert!((n - 1.0).abs() < 1e-5, "L2-normalised, got {n}");
    }
}

#[test]
fn descriptor_length_and_u8_volumes() {
    let p = Sift3dParams::default();
    assert_eq!(p.dim(), 2 * 2 * 2 * 8 * 4);
    assert_eq!(
        Sift3dParams {
            grid: 4,
            ..p.clone()
        }
        .dim(),
        4 * 4 * 4 * 32
    );
    let v: Vec<u8> = volume(1)
        .iter()
        .map(|x| x.clamp(0.0, 255.0) as u8)
        .collect();
    let vol = Volume::new(&v, N, N, N).unwrap();
    let s = Sift3d::new(p).unwrap();
    let d = s.describe(&vol, 20, 20, 20);
    assert!(d.iter().all(|x| x.is_finite() && *x >= 0.0));
    assert!(Volume::new(&v, N, N, N + 1).is_err());
}
