//! Viewpoint rules on pinhole projections of mocap frames seen from the four sides.
//!
//! Tuning clips (the constants in `pose::viewpoint` were checked on these only): DeepMimic walk,
//! run and punch. The assertion runs on the other clips; every frame is seen from exactly
//! front / back / left / right of the body's facing, and again with the camera turned by up to
//! +-20 degrees and raised, at 160x120 like the reference video.

mod common;

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use augmg_core::motion::read_bvh;
use augmg_core::pose::{
    estimate_viewpoint, project_body, viewpoint_camera, SkeletonBodyMap, Viewpoint,
};

pub const TUNING: [&str; 3] = ["humanoid3d_walk", "humanoid3d_run", "humanoid3d_punch"];

/// Upright clips held out from tuning: people standing, walking, fighting, dancing.
pub const HELD_OUT: [&str; 20] = [
    "deepmimic/bvh/humanoid3d_kick.bvh",
    "deepmimic/bvh/humanoid3d_jump.bvh",
    "deepmimic/bvh/humanoid3d_spinkick.bvh",
    "deepmimic/bvh/humanoid3d_spin.bvh",
    "deepmimic/bvh/humanoid3d_dance_a.bvh",
    "deepmimic/bvh/humanoid3d_dance_b.bvh",
    "deepmimic/bvh/walker/0walk_forward.bvh",
    "deepmimic/bvh/walker/turn_left0.bvh",
    "deepmimic/bvh/walker/turn_right1.bvh",
    "cmu_cgspeed/01_01.bvh",
    "cmu_iclone/002_01.bvh",
    "cmu_iclone/002_03.bvh",
    "cmu_iclone/002_05.bvh",
    "cmu_iclone/002_07.bvh",
    "cmu_iclone/002_10.bvh",
    "cmu_iclone/007_01.bvh",
    "cmu_iclone/007_02.bvh",
    "cmu_iclone/007_04.bvh",
    "assimp/Boxing_Toes.bvh",
    "cmu_iclone/002_06.bvh",
];

/// Acrobatics and floor work: the body is not upright, so "seen from the front" is not a
/// property of the 2D pose alone. Reported, not asserted.
pub const ACROBATIC: [&str; 6] = [
    "deepmimic/bvh/humanoid3d_backflip.bvh",
    "deepmimic/bvh/humanoid3d_cartwheel.bvh",
    "deepmimic/bvh/humanoid3d_roll.bvh",
    "deepmimic/bvh/humanoid3d_crawl.bvh",
    "deepmimic/bvh/humanoid3d_getup_facedown.bvh",
    "deepmimic/bvh/humanoid3d_getup_faceup.bvh",
];

/// A small deterministic generator for the camera jitter.
struct Lcg(u64);
impl Lcg {
    fn uniform(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Per-class (correct, total) over the clips, at most `stride`-spaced frames.
fn accuracy(clips: &[PathBuf], jitter: f64, stride: usize) -> HashMap<Viewpoint, (usize, usize)> {
    let mut out: HashMap<Viewpoint, (usize, usize)> = HashMap::new();
    let mut rng = Lcg(7);
    for path in clips {
        let motion = read_bvh(path).unwrap();
        let map = SkeletonBodyMap::new(motion.skeleton(), &HashMap::new()).unwrap();
        let pos = map.positions(&motion);
        let j = map.names.len();
        // Body height from the rest pose, for the camera distance.
        let height = motion.skeleton().rest_extent(1).max(1e-6);
        // Skip T-pose first frames (cgspeed, iClone 007_03/04).
        for f in (1..motion.frame_count()).step_by(stride) {
            let pts = &pos[f * j..(f + 1) * j];
            for view in Viewpoint::ALL {
                let yaw = jitter * (2.0 * rng.uniform() - 1.0);
                let rise = if jitter > 0.0 {
                    rng.uniform() * 0.25
                } else {
                    0.1
                } * height;
                let Some(cam) = viewpoint_camera(
                    &map.names,
                    pts,
                    view,
                    yaw,
                    2.5 * height,
                    rise,
                    140.0,
                    (160, 120),
                ) else {
                    continue;
                };
                let kp = project_body(&map.names, pts, &cam);
                let got = estimate_viewpoint(&kp).map(|e| e.viewpoint).ok();
                let e = out.entry(view).or_default();
                e.1 += 1;
                if got == Some(view) {
                    e.0 += 1;
                }
            }
        }
    }
    out
}

fn report(label: &str, acc: &HashMap<Viewpoint, (usize, usize)>) -> Vec<f64> {
    let mut rates = Vec::new();
    let mut line = format!("{label}:");
    for v in Viewpoint::ALL {
        let (c, n) = acc.get(&v).copied().unwrap_or_default();
        let r = c as f64 / n.max(1) as f64;
        rates.push(r);
        line += &format!(" {} {:.1}% ({c}/{n})", v.name(), 100.0 * r);
    }
    println!("{line}");
    rates
}

fn paths(data: &Path, list: &[&str]) -> Vec<PathBuf> {
    list.iter().map(|p| data.join("mocap").join(p)).collect()
}

#[test]
fn viewpoint_on_projected_mocap() {
    let data = common::data_dir();
    let tuning: Vec<PathBuf> = TUNING
        .iter()
        .map(|n| data.join(format!("mocap/deepmimic/bvh/{n}.bvh")))
        .collect();
    report("tuning clips, exact views", &accuracy(&tuning, 0.0, 1));
    let held = paths(&data, &HELD_OUT);
    let exact = report("held-out clips, exact views", &accuracy(&held, 0.0, 2));
    let jittered = report("held-out clips, views +-20 deg", &accuracy(&held, 20.0, 2));
    report(
        "acrobatic clips (not asserted), exact views",
        &accuracy(&paths(&data, &ACROBATIC), 0.0, 1),
    );
    for r in &exact {
        assert!(*r >= 0.95, "exact views: per-class accuracy {exact:?}");
    }
    for r in &jittered {
        assert!(
            *r >= 0.90,
            "jittered views: per-class accuracy {jittered:?}"
        );
    }
}
