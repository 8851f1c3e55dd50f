//! The windowed distance against a brute-force minimiser, and its invariances.

mod common;

use augmg_core::graph::{DistanceInputs, PointCloud};
use augmg_core::motion::read_bvh;
use glam::DVec3;
use proptest::prelude::*;

fn cloud_from(frames: &[Vec<DVec3>], weights: &[f64]) -> PointCloud {
    let f = frames.len();
    let j = frames[0].len();
    let mut c = PointCloud {
        frames: f,
        joints: j,
        x: vec![0.0; f * j],
        y: vec![0.0; f * j],
        z: vec![0.0; f * j],
        weights: weights.to_vec(),
        centre: [0.0, 0.0],
    };
    for (t, frame) in frames.iter().enumerate() {
        for (k, p) in frame.iter().enumerate() {
            c.x[k * f + t] = p.x;
            c.y[k * f + t] = p.y;
            c.z[k * f + t] = p.z;
        }
    }
    c
}

fn frames_of(c: &PointCloud) -> Vec<Vec<DVec3>> {
    (0..c.frames)
        .map(|t| {
            (0..c.joints)
                .map(|k| {
                    DVec3::new(
                        c.x[k * c.frames + t],
                        c.y[k * c.frames + t],
                        c.z[k * c.frames + t],
                    )
                })
                .collect()
        })
        .collect()
}

/// Dense search over theta (then golden-section refinement) with the exact translation.
fn brute(a: &[Vec<DVec3>], b: &[Vec<DVec3>], w: &[f64], i: usize, j: usize, k: usize) -> f64 {
    let mut p = Vec::new();
    let mut q = Vec::new();
    let mut ws = Vec::new();
    for t in 0..k {
        for (jj, &wj) in w.iter().enumerate() {
            p.push(a[i + 1 - k + t][jj]);
            q.push(b[j + t][jj]);
            ws.push(wj);
        }
    }
    let wsum: f64 = ws.iter().sum();
    let cost = |theta: f64| {
        let (s, c) = theta.sin_cos();
        let rot = |v: DVec3| DVec3::new(v.x * c + v.z * s, v.y, -v.x * s + v.z * c);
        let mut ca = DVec3::ZERO;
        let mut cb = DVec3::ZERO;
        for ((pp, qq), &wi) in p.iter().zip(&q).zip(&ws) {
            ca += wi * *pp;
            cb += wi * rot(*qq);
        }
        let t = (ca - cb) / wsum;
        let t = DVec3::new(t.x, 0.0, t.z);
        p.iter()
            .zip(&q)
            .zip(&ws)
            .map(|((pp, qq), &wi)| wi * (*pp - rot(*qq) - t).length_squared())
            .sum::<f64>()
    };
    let steps = 3600;
    let (mut best, mut best_theta) = (f64::INFINITY, 0.0);
    for s in 0..steps {
        let th = s as f64 / steps as f64 * std::f64::consts::TAU;
        let v = cost(th);
        if v < best {
            best = v;
            best_theta = th;
        }
    }
    let h = std::f64::consts::TAU / steps as f64;
    let (mut lo, mut hi) = (best_theta - h, best_theta + h);
    let g = (5f64.sqrt() - 1.0) / 2.0;
    for _ in 0..100 {
        let m1 = hi - g * (hi - lo);
        let m2 = lo + g * (hi - lo);
        if cost(m1) < cost(m2) {
            hi = m2;
        } else {
            lo = m1;
        }
    }
    cost(0.5 * (lo + hi)).min(best)
}

fn check_against_brute(a: &PointCloud, b: &PointCloud, k: usize, sample: usize) {
    let inputs = DistanceInputs::new(a, b, k).unwrap();
    let w = &a.weights;
    let dense = inputs.dense();
    let (fa, fb) = (frames_of(a), frames_of(b));
    let (na, nb) = inputs.shape();
    let mut checked = 0;
    for i in 0..na {
        for j in 0..nb {
            let d = dense[i * nb + j];
            if !inputs.fits(i, j) {
                assert!(d.is_infinite(), "({i},{j}) should be +inf");
                continue;
            }
            if (i * 31 + j * 17) % sample != 0 {
                continue;
            }
            let r = brute(&fa, &fb, w, i, j, k);
            let scale = r.max(1e-9 * (1.0 + d.abs()));
            assert!(
                (d - r).abs() <= 1e-4 * scale + 1e-9,
                "({i},{j}): {d} vs brute {r}"
            );
            let (e, _) = inputs.entry(i, j).unwrap();
            assert!(
                (e - d).abs() <= 1e-9 * (1.0 + d.abs()),
                "entry ({i},{j}): {e} vs band {d}"
            );
            checked += 1;
        }
    }
    assert!(checked > 20, "checked only {checked}");
}

/// Seeded uniform numbers in [-1, 1) (a linear congruential generator).
fn uniform(mut seed: u64) -> impl FnMut() -> f64 {
    move || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
}

#[test]
fn random_clouds_match_brute_force() {
    let mut rnd = uniform(12345);
    let mut gen = |frames: usize, joints: usize| -> Vec<Vec<DVec3>> {
        (0..frames)
            .map(|_| {
                (0..joints)
                    .map(|_| DVec3::new(rnd(), rnd(), rnd()) * 10.0)
                    .collect()
            })
            .collect()
    };
    let w = [1.0, 0.5, 0.25, 2.0, 0.7];
    let a = cloud_from(&gen(70, 5), &w);
    let b = cloud_from(&gen(90, 5), &w);
    for k in [1, 3, 10] {
        check_against_brute(&a, &b, k, 7);
    }
}

#[test]
fn clips_longer_than_a_band_and_a_column_chunk_match_brute_force() {
    // 300 x 600 frames: several bands of rows and column chunks, the last ones partial.
    let mut rnd = uniform(99);
    let mut walk = |frames: usize| -> Vec<Vec<DVec3>> {
        let mut at = vec![DVec3::ZERO; 4];
        (0..frames)
            .map(|_| {
                for p in &mut at {
                    *p += DVec3::new(rnd(), rnd(), rnd());
                }
                at.clone()
            })
            .collect()
    };
    let w = [1.0, 0.3, 0.8, 0.5];
    let a = cloud_from(&walk(300), &w);
    let b = cloud_from(&walk(600), &w);
    for k in [1, 10] {
        check_against_brute(&a, &b, k, 61);
    }
}

#[test]
fn real_clips_match_brute_force() {
    let dir = common::data_dir().join("mocap");
    let walk = read_bvh(&dir.join("deepmimic/bvh/humanoid3d_walk.bvh")).unwrap();
    let run = read_bvh(&dir.join("deepmimic/bvh/humanoid3d_run.bvh")).unwrap();
    let w = augmg_core::graph::default_weights(&walk);
    let a = PointCloud::new(&walk, &w);
    let b = PointCloud::new(&run, &w);
    check_against_brute(&a, &b, 10, 13);
    check_against_brute(&a, &a, 5, 29);
}

fn turn(c: &PointCloud, theta: f64, dx: f64, dz: f64) -> PointCloud {
    let (s, co) = theta.sin_cos();
    let frames: Vec<Vec<DVec3>> = frames_of(c)
        .into_iter()
        .map(|f| {
            f.into_iter()
                .map(|p| DVec3::new(p.x * co - p.z * s + dx, p.y, p.x * s + p.z * co + dz))
                .collect()
        })
        .collect();
    cloud_from(&frames, &c.weights)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]
    #[test]
    fn floor_moves_of_either_clip_leave_distances_unchanged(theta in -3.2f64..3.2, dx in -500.0f64..500.0, dz in -500.0f64..500.0) {
        let dir = common::data_dir().join("mocap");
        let walk = read_bvh(&dir.join("deepmimic/bvh/humanoid3d_walk.bvh")).unwrap();
        let run = read_bvh(&dir.join("deepmimic/bvh/humanoid3d_run.bvh")).unwrap();
        let w = augmg_core::graph::default_weights(&walk);
        let a = PointCloud::new(&walk, &w);
        let b = PointCloud::new(&run, &w);
        let base = DistanceInputs::new(&a, &b, 8).unwrap().dense();
        let b2 = turn(&b, theta, dx, dz);
        let a2 = turn(&a, -0.5 * theta, dz, dx);
        for moved in [DistanceInputs::new(&a, &b2, 8).unwrap().dense(), DistanceInputs::new(&a2, &b, 8).unwrap().dense()] {
            for (x, y) in base.iter().zip(&moved) {
                if x.is_finite() {
                    prop_assert!((x - y).abs() <= 1e-6 * (1.0 + x.abs()), "{} vs {}", x, y);
                } else {
                    prop_assert!(y.is_infinite());
                }
            }
        }
    }
}

#[test]
fn blocks_match_the_bands() {
    let dir = common::data_dir().join("mocap");
    let walk = read_bvh(&dir.join("deepmimic/bvh/humanoid3d_walk.bvh")).unwrap();
    let run = read_bvh(&dir.join("deepmimic/bvh/humanoid3d_run.bvh")).unwrap();
    let w = augmg_core::graph::default_weights(&walk);
    let (a, b) = (PointCloud::new(&walk, &w), PointCloud::new(&run, &w));
    for k in [2, 10] {
        let inputs = DistanceInputs::new(&a, &b, k).unwrap();
        let dense = inputs.dense();
        let (na, nb) = inputs.shape();
        // Rectangles inside, across the edges of and beyond the matrix.
        for (rows, cols) in [
            (0..20, 0..20),
            (5..23, 40..58),
            (na - 7..na + 3, nb - 12..nb + 5),
            (na + 1..na + 4, 0..3),
        ] {
            let block = inputs.block(rows.clone(), cols.clone());
            for i in rows.clone() {
                for j in cols.clone() {
                    let got = block.at(i, j);
                    if i >= na || j >= nb {
                        assert_eq!(got, None, "({i},{j}) lies outside the matrix");
                        continue;
                    }
                    let (got, want) = (got.unwrap(), dense[i * nb + j]);
                    if want.is_infinite() {
                        assert!(got.is_infinite(), "({i},{j}): {got}, band +inf");
                    } else {
                        assert!(
                            (got - want).abs() <= 1e-9 * (1.0 + want.abs()),
                            "k {k} ({i},{j}): block {got}, band {want}"
                        );
                    }
                }
            }
        }
    }
}
