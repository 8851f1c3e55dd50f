//! 2D -> 3D matching (thesis §5.2.3.1): project every mocap frame for the viewpoint (or a given
//! camera), compare the 10 body parts' image angles with the 2D pose, keep the best frames.
//!
//! Cost of a frame: over the parts present in both poses, weighted by the 2D part's score,
//! `mean(1 - cos(angle difference)) + length_weight * mean((r2d - r3d)^2)`, where `r` is a
//! part's projected length over the mean part length of that pose (angles are free of scale
//! and limb length, as the thesis wants; the length term tells a limb pointing at the camera
//! from one across the image). With only a viewpoint, the camera sits on that side of each
//! frame's own facing, turned by each of `yaw_offsets` (the class is 90 degrees wide), and the
//! best offset counts. Neighbouring frames of one clip within `suppress` frames of a better
//! candidate are dropped, so the list shows distinct poses.

use glam::DVec3;
use rayon::prelude::*;

use super::body::{BODY_JOINTS, BODY_PARTS};
use super::error::PoseError;
use super::keypoints::Keypoints;
use super::mocap::{viewpoint_camera, Camera, SkeletonBodyMap};
use super::viewpoint::Viewpoint;
use crate::motion::Motion;

const PARTS: usize = BODY_PARTS.len();

/// How the mocap frames are projected.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MatchView {
    /// One camera for every frame (world coordinates of the clips).
    Camera(Camera),
    /// A viewpoint class relative to each frame's facing.
    Viewpoint(Viewpoint),
}

/// Settings of [`match_pose`].
#[derive(Debug, Clone, PartialEq)]
pub struct MatchOptions {
    /// Camera turns tried around the viewpoint's centre, degrees.
    pub yaw_offsets: Vec<f64>,
    /// Weight of the relative-length term.
    pub length_weight: f64,
    /// Candidates closer than this many frames to a better one of the same clip are dropped
    /// (`None`: a tenth of a second at the clip's rate).
    pub suppress: Option<usize>,
    /// 2D points with a lower score are ignored.
    pub min_score: f64,
}

impl Default for MatchOptions {
    fn default() -> Self {
        MatchOptions {
            yaw_offsets: vec![-40.0, -30.0, -20.0, -10.0, 0.0, 10.0, 20.0, 30.0, 40.0],
            length_weight: 0.25,
            suppress: None,
            min_score: 0.2,
        }
    }
}

impl MatchOptions {
    /// Refuses settings no match can use (NaN or negative weights, NaN turns or scores),
    /// naming the setting.
    pub fn check(&self) -> Result<(), PoseError> {
        let bad = |what: String| Err(PoseError::Invalid(what));
        if !(self.length_weight.is_finite() && self.length_weight >= 0.0) {
            return bad(format!(
                "length_weight must be finite and >= 0, got {}",
                self.length_weight
            ));
        }
        if let Some(y) = self.yaw_offsets.iter().find(|y| !y.is_finite()) {
            return bad(format!("yaw_offsets must be finite degrees, got {y}"));
        }
        if self.min_score.is_nan() {
            return bad("min_score must be a number, got NaN".into());
        }
        Ok(())
    }
}

/// One matched mocap frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MatchCandidate {
    /// Index of the clip in the list given.
    pub clip: usize,
    /// Frame of that clip.
    pub frame: usize,
    /// The matching cost (0 = identical part angles and lengths).
    pub cost: f64,
    /// The camera turn that matched best (0 with a given camera), degrees.
    pub yaw_offset: f64,
}

/// Part angles, relative lengths and weights of a 2D pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PartFeatures {
    /// Image angle of each part, radians (proximal -> distal).
    pub angle: [f64; PARTS],
    /// Projected length of each part.
    pub length: [f64; PARTS],
    /// Weight (0 = part missing).
    pub weight: [f64; PARTS],
}

/// Features of 15 body-joint positions (in `BODY_JOINTS` order) with per-joint scores.
pub fn part_features(xy: &[[f64; 2]], scores: &[f64], min_score: f64) -> PartFeatures {
    let index = |n: &str| {
        BODY_JOINTS
            .iter()
            .position(|j| *j == n)
            .expect("body joint")
    };
    let mut f = PartFeatures {
        angle: [0.0; PARTS],
        length: [0.0; PARTS],
        weight: [0.0; PARTS],
    };
    for (k, (_, a, b)) in BODY_PARTS.iter().enumerate() {
        let (ia, ib) = (index(a), index(b));
        let s = scores[ia].min(scores[ib]);
        let (pa, pb) = (xy[ia], xy[ib]);
        let (dx, dy) = (pb[0] - pa[0], pb[1] - pa[1]);
        if !(s > min_score && dx.is_finite() && dy.is_finite()) {
            continue;
        }
        f.angle[k] = dy.atan2(dx);
        f.length[k] = (dx * dx + dy * dy).sqrt();
        f.weight[k] = s;
    }
    f
}

/// Cost between a 2D pose (`a`, whose weights count) and a projected mocap pose (`b`); parts
/// of `a` missing from `b` cost the maximum angle term.
pub fn part_cost(a: &PartFeatures, b: &PartFeatures, length_weight: f64) -> f64 {
    let mut wsum = 0.0;
    let mut la = 0.0;
    let mut lb = 0.0;
    let mut n = 0.0;
    for k in 0..PARTS {
        if a.weight[k] > 0.0 && b.weight[k] > 0.0 {
            la += a.length[k];
            lb += b.length[k];
            n += 1.0;
        }
    }
    if n == 0.0 || la <= 0.0 || lb <= 0.0 {
        return f64::INFINITY;
    }
    let (ma, mb) = (la / n, lb / n);
    let mut angle = 0.0;
    let mut length = 0.0;
    for k in 0..PARTS {
        let w = a.weight[k];
        if w <= 0.0 {
            continue;
        }
        wsum += w;
        if b.weight[k] > 0.0 {
            angle += w * (1.0 - (a.angle[k] - b.angle[k]).cos());
            let d = a.length[k] / ma - b.length[k] / mb;
            length += w * d * d;
        } else {
            // A part the 2D pose shows but the projection lacks (behind the camera) costs
            // as much as one pointing the opposite way.
            angle += 2.0 * w;
        }
    }
    (angle + length_weight * length) / wsum
}

/// A clip prepared for matching: its body map and body positions.
#[derive(Debug, Clone)]
pub struct MatchClip {
    /// Body joint names of the clip (core joints first, in `BODY_JOINTS` order).
    pub names: Vec<String>,
    /// Body joint world positions, frame-major.
    pub positions: Vec<DVec3>,
    /// Frames.
    pub frames: usize,
    /// Frames per second.
    pub fps: f64,
    /// Rest height (Y extent of the rest pose), for the camera distance.
    pub height: f64,
}

impl MatchClip {
    /// Maps a motion onto the body model (see [`SkeletonBodyMap::new`]).
    pub fn new(
        motion: &Motion,
        overrides: &std::collections::HashMap<String, String>,
    ) -> Result<Self, PoseError> {
        let map = SkeletonBodyMap::new(motion.skeleton(), overrides)?;
        let positions = map.positions(motion);
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for p in &positions {
            lo = lo.min(p.y);
            hi = hi.max(p.y);
        }
        Ok(MatchClip {
            names: map.names,
            positions,
            frames: motion.frame_count(),
            fps: motion.fps(),
            height: (hi - lo).max(1e-6),
        })
    }

    /// Body joint positions of one frame.
    pub fn frame(&self, f: usize) -> &[DVec3] {
        let j = self.names.len();
        &self.positions[f * j..(f + 1) * j]
    }
}

fn projected_features(cam: &Camera, pts: &[DVec3], min_score: f64) -> PartFeatures {
    let mut xy = [[f64::NAN; 2]; 15];
    let mut scores = [0.0; 15];
    for (k, p) in pts.iter().take(15).enumerate() {
        if let Some(q) = cam.project(*p) {
            xy[k] = q;
            scores[k] = 1.0;
        }
    }
    part_features(&xy, &scores, min_score.min(0.5))
}

/// The `top` best mocap frames for a 2D pose (any layout; mapped to the body model).
pub fn match_pose(
    kp: &Keypoints,
    clips: &[MatchClip],
    view: MatchView,
    top: usize,
    opts: &MatchOptions,
) -> Result<Vec<MatchCandidate>, PoseError> {
    opts.check()?;
    if let MatchView::Camera(cam) = view {
        if !cam.p.iter().flatten().all(|v| v.is_finite()) {
            return Err(PoseError::Invalid(
                "camera: the projection matrix holds a NaN or infinite value".into(),
            ));
        }
    }
    let body = kp.body();
    let target = part_features(&body.xy[..15], &body.scores[..15], opts.min_score);
    let parts = target.weight.iter().filter(|w| **w > 0.0).count();
    if parts < 3 {
        return Err(PoseError::Invalid(format!(
            "the 2D pose has {parts} body parts with both ends found; matching needs at least 3"
        )));
    }
    let mut all: Vec<MatchCandidate> = Vec::new();
    for (ci, clip) in clips.iter().enumerate() {
        let mut costs: Vec<MatchCandidate> = (0..clip.frames)
            .into_par_iter()
            .filter_map(|f| {
                let pts = clip.frame(f);
                let best = match view {
                    MatchView::Camera(cam) => {
                        let feat = projected_features(&cam, pts, opts.min_score);
                        (part_cost(&target, &feat, opts.length_weight), 0.0)
                    }
                    MatchView::Viewpoint(v) => opts
                        .yaw_offsets
                        .iter()
                        .filter_map(|&yaw| {
                            let cam = viewpoint_camera(
                                &clip.names,
                                pts,
                                v,
                                yaw,
                                3.0 * clip.height,
                                0.1 * clip.height,
                                500.0,
                                (640, 480),
                            )?;
                            let feat = projected_features(&cam, pts, opts.min_score);
                            Some((part_cost(&target, &feat, opts.length_weight), yaw))
                        })
                        .min_by(|a, b| a.0.total_cmp(&b.0))?,
                };
                best.0.is_finite().then_some(MatchCandidate {
                    clip: ci,
                    frame: f,
                    cost: best.0,
                    yaw_offset: best.1,
                })
            })
            .collect();
        costs.sort_by(|a, b| a.cost.total_cmp(&b.cost));
        let window = opts
            .suppress
            .unwrap_or_else(|| (clip.fps / 10.0).round().max(1.0) as usize);
        let mut kept: Vec<MatchCandidate> = Vec::new();
        for c in costs {
            if kept.len() >= top {
                break;
            }
            if kept.iter().all(|k| k.frame.abs_diff(c.frame) > window) {
                kept.push(c);
            }
        }
        all.extend(kept);
    }
    all.sort_by(|a, b| a.cost.total_cmp(&b.cost));
    all.truncate(top);
    Ok(all)
}

/// Mean body-joint distance between two 3D poses after centring both on the pelvis and turning
/// `b` about the vertical (Y) to fit `a` best (closed form), over the 15 core joints.
pub fn pose_error_3d(a: &[DVec3], b: &[DVec3]) -> f64 {
    let pelvis = BODY_JOINTS
        .iter()
        .position(|j| *j == "pelvis")
        .expect("pelvis");
    let (ca, cb) = (a[pelvis], b[pelvis]);
    let n = 15.min(a.len()).min(b.len());
    let mut s = 0.0;
    let mut c = 0.0;
    for k in 0..n {
        let p = a[k] - ca;
        let q = b[k] - cb;
        // Rotation about Y by t maps (x, z) to (x cos t + z sin t, -x sin t + z cos t).
        s += q.z * p.x - q.x * p.z;
        c += q.x * p.x + q.z * p.z;
    }
    let t = s.atan2(c);
    let (st, ct) = t.sin_cos();
    let mut total = 0.0;
    for k in 0..n {
        let p = a[k] - ca;
        let q = b[k] - cb;
        let r = DVec3::new(q.x * ct + q.z * st, q.y, -q.x * st + q.z * ct);
        total += (p - r).length();
    }
    total / n as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn yaw_alignment_removes_a_turn() {
        let a: Vec<DVec3> = (0..15)
            .map(|i| DVec3::new((i as f64).sin(), i as f64 * 0.1, (i as f64 * 0.7).cos()))
            .collect();
        let t = 0.8f64;
        let b: Vec<DVec3> = a
            .iter()
            .map(|p| {
                DVec3::new(
                    p.x * t.cos() - p.z * t.sin(),
                    p.y,
                    p.x * t.sin() + p.z * t.cos(),
                ) + DVec3::new(3.0, 0.0, -2.0)
            })
            .collect();
        assert!(pose_error_3d(&a, &b) < 1e-9, "{}", pose_error_3d(&a, &b));
    }

    #[test]
    fn identical_features_cost_nothing() {
        let xy: Vec<[f64; 2]> = (0..15).map(|i| [i as f64 * 3.0, (i * i) as f64]).collect();
        let s = vec![1.0; 15];
        let f = part_features(&xy, &s, 0.1);
        assert!(part_cost(&f, &f, 0.25).abs() < 1e-12);
    }
}
