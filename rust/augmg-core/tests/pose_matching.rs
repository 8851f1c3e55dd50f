//! 2D -> 3D matching on frames projected from known mocap frames (issue 6, acceptance 3).
//!
//! The database holds every DeepMimic clip and four CMU clips. Query frames come from held-out
//! clips (the matching weights were set looking at DeepMimic walk, run and punch only), seen
//! from the front, left and right with a camera unlike the matcher's own (nearer, higher,
//! another focal length, turned by up to +-15 degrees). A match is right when it is the source
//! frame (+-3 frames at 30 fps) or a frame whose 3D pose is as good: mean joint error after
//! pelvis centring and yaw alignment <= 5% of body height.

mod common;

use std::collections::HashMap;
use std::path::PathBuf;

use augmg_core::motion::read_bvh;
use augmg_core::pose::{
    match_pose, pose_error_3d, project_body, viewpoint_camera, MatchClip, MatchOptions, MatchView,
    Viewpoint,
};

const DATABASE: [&str; 24] = [
    "deepmimic/bvh/humanoid3d_backflip.bvh",
    "deepmimic/bvh/humanoid3d_cartwheel.bvh",
    "deepmimic/bvh/humanoid3d_crawl.bvh",
    "deepmimic/bvh/humanoid3d_dance_a.bvh",
    "deepmimic/bvh/humanoid3d_dance_b.bvh",
    "deepmimic/bvh/humanoid3d_getup_facedown.bvh",
    "deepmimic/bvh/humanoid3d_getup_faceup.bvh",
    "deepmimic/bvh/humanoid3d_jump.bvh",
    "deepmimic/bvh/humanoid3d_kick.bvh",
    "deepmimic/bvh/humanoid3d_punch.bvh",
    "deepmimic/bvh/humanoid3d_roll.bvh",
    "deepmimic/bvh/humanoid3d_run.bvh",
    "deepmimic/bvh/humanoid3d_spin.bvh",
    "deepmimic/bvh/humanoid3d_spinkick.bvh",
    "deepmimic/bvh/humanoid3d_walk.bvh",
    "deepmimic/bvh/walker/0walk_forward.bvh",
    "deepmimic/bvh/walker/turn_left0.bvh",
    "deepmimic/bvh/walker/turn_left1.bvh",
    "deepmimic/bvh/walker/turn_right0.bvh",
    "deepmimic/bvh/walker/turn_right1.bvh",
    "cmu_iclone/002_01.bvh",
    "cmu_iclone/002_03.bvh",
    "cmu_iclone/002_05.bvh",
    "cmu_iclone/007_01.bvh",
];

/// Held-out query clips (indices into DATABASE).
const QUERIES: [usize; 9] = [3, 7, 8, 12, 13, 16, 20, 22, 23];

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

#[test]
fn top_match_is_the_source_pose() {
    let data = common::data_dir().join("mocap");
    let paths: Vec<PathBuf> = DATABASE.iter().map(|p| data.join(p)).collect();
    let clips: Vec<MatchClip> = paths
        .iter()
        .map(|p| MatchClip::new(&read_bvh(p).unwrap(), &HashMap::new()).unwrap())
        .collect();
    let opts = MatchOptions::default();
    let mut rng = Lcg(11);
    let mut stats: HashMap<(&str, Viewpoint), (usize, usize)> = HashMap::new();
    for &q in &QUERIES {
        let clip = &clips[q];
        let tol = (3.0 * clip.fps / 30.0).round() as usize;
        let step = (clip.frames / 12).max(1);
        for f in (1..clip.frames).step_by(step) {
            let pts = clip.frame(f);
            for view in [Viewpoint::Front, Viewpoint::Left, Viewpoint::Right] {
                let yaw = 15.0 * (2.0 * rng.uniform() - 1.0);
                let cam = viewpoint_camera(
                    &clip.names,
                    pts,
                    view,
                    yaw,
                    2.2 * clip.height,
                    0.25 * clip.height,
                    180.0,
                    (160, 120),
                )
                .unwrap();
                let kp = project_body(&clip.names, pts, &cam);
                for (mode, mv) in [
                    ("camera", MatchView::Camera(cam)),
                    ("viewpoint", MatchView::Viewpoint(view)),
                ] {
                    let found = match_pose(&kp, &clips, mv, 1, &opts).unwrap();
                    let best = found[0];
                    let same = best.clip == q && best.frame.abs_diff(f) <= tol;
                    let err = pose_error_3d(pts, clips[best.clip].frame(best.frame));
                    let ok = same || err <= 0.05 * clip.height;
                    let e = stats.entry((mode, view)).or_default();
                    e.1 += 1;
                    if ok {
                        e.0 += 1;
                    } else {
                        println!(
                            "{mode} {}: {} frame {f} -> {} frame {} (cost {:.4}, 3D error {:.1}% of height)",
                            view.name(),
                            DATABASE[q],
                            DATABASE[best.clip],
                            best.frame,
                            best.cost,
                            100.0 * err / clip.height
                        );
                    }
                }
            }
        }
    }
    let mut rates = Vec::new();
    for mode in ["camera", "viewpoint"] {
        let mut line = format!("{mode}:");
        let (mut c, mut n) = (0, 0);
        for view in [Viewpoint::Front, Viewpoint::Left, Viewpoint::Right] {
            let (a, b) = stats[&(mode, view)];
            line += &format!(" {} {a}/{b}", view.name());
            c += a;
            n += b;
        }
        let r = c as f64 / n as f64;
        println!("{line}; overall {:.1}%", 100.0 * r);
        rates.push(r);
    }
    assert!(rates[0] >= 0.9, "with the camera: {:.3}", rates[0]);
    assert!(rates[1] >= 0.9, "with the viewpoint only: {:.3}", rates[1]);
}
