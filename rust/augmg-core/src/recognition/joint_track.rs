//! Per-frame 2D joints of one performer, what the pose recogniser ([`super::PoseRecognizer`])
//! reads: from keypoints (a detector, a keypoints file) or from mocap seen by virtual cameras.

use super::RecognitionError;
use crate::motion::Motion;
use crate::pose::{
    estimate_pose, estimate_pose_from, BBox, CropRect, Keypoints, LandmarkModel, PoseEstimate,
    PoseOptions, RgbImage, SkeletonBodyMap,
};
use crate::progress::Progress;
use crate::rng::SplitMix64;
use glam::DVec3;
use std::collections::HashMap;

/// The joints of a track, in this order: the body model's without the head (detectors and
/// skeletons place it least alike).
#[rustfmt::skip]
pub const TRACK_JOINTS: [&str; 14] = [
    "neck", "pelvis", "left_shoulder", "right_shoulder", "left_elbow", "right_elbow",
    "left_wrist", "right_wrist", "left_hip", "right_hip", "left_knee", "right_knee",
    "left_ankle", "right_ankle",
];

/// Joints per frame of a track.
pub const JOINTS: usize = TRACK_JOINTS.len();
/// Index of the neck in [`TRACK_JOINTS`].
pub(super) const NECK: usize = 0;
/// Index of the pelvis in [`TRACK_JOINTS`].
pub(super) const PELVIS: usize = 1;

/// The joint that takes joint `j`'s place in a mirror image.
fn mirror_of(j: usize) -> usize {
    if j < 2 {
        j
    } else {
        j ^ 1
    }
}

/// 2D joints (x right, y down, any unit) of one performer over frames; NaN marks a joint
/// not seen in a frame.
#[derive(Debug, Clone, PartialEq)]
pub struct JointTrack {
    xy: Vec<[f64; 2]>,
}

impl JointTrack {
    /// A track from `frames x 14` points in [`TRACK_JOINTS`] order.
    pub fn new(xy: Vec<[f64; 2]>) -> Result<Self, RecognitionError> {
        if !xy.len().is_multiple_of(JOINTS) {
            return Err(RecognitionError::Invalid(format!(
                "a joint track holds {JOINTS} points per frame, got {} points",
                xy.len()
            )));
        }
        if let Some(i) = xy
            .iter()
            .position(|p| p[0].is_infinite() || p[1].is_infinite())
        {
            return Err(RecognitionError::Invalid(format!(
                "frame {}: joint {} is infinite",
                i / JOINTS,
                TRACK_JOINTS[i % JOINTS]
            )));
        }
        Ok(JointTrack { xy })
    }

    /// The track of per-frame keypoints in any layout (mapped onto the body model; a point
    /// with score 0 is missing).
    pub fn from_keypoints(frames: &[Keypoints]) -> Self {
        let mut xy = Vec::with_capacity(frames.len() * JOINTS);
        for kp in frames {
            let body = kp.body();
            xy.extend(
                TRACK_JOINTS
                    .iter()
                    .map(|n| body.get(n).unwrap_or([f64::NAN; 2])),
            );
        }
        JointTrack { xy }
    }

    /// Number of frames.
    pub fn len(&self) -> usize {
        self.xy.len() / JOINTS
    }

    /// True when the track has no frames.
    pub fn is_empty(&self) -> bool {
        self.xy.is_empty()
    }

    /// All points, frame-major.
    pub fn points(&self) -> &[[f64; 2]] {
        &self.xy
    }

    /// The 14 points of frame `t`.
    pub fn frame(&self, t: usize) -> &[[f64; 2]] {
        &self.xy[t * JOINTS..(t + 1) * JOINTS]
    }

    /// The same track with every missing point filled by linear interpolation between the
    /// frames that have it (held at either end); an error names a joint no frame has.
    pub fn filled(&self) -> Result<Self, RecognitionError> {
        let n = self.len();
        let mut xy = self.xy.clone();
        for j in 0..JOINTS {
            let seen: Vec<usize> = (0..n)
                .filter(|&t| xy[t * JOINTS + j][0].is_finite())
                .collect();
            if seen.len() == n {
                continue;
            }
            let (Some(&first), Some(&last)) = (seen.first(), seen.last()) else {
                return Err(RecognitionError::Invalid(format!(
                    "joint {} is missing in all {n} frames",
                    TRACK_JOINTS[j]
                )));
            };
            let at = |xy: &[[f64; 2]], t: usize| xy[t * JOINTS + j];
            for t in 0..first {
                xy[t * JOINTS + j] = at(&xy, first);
            }
            for t in last + 1..n {
                xy[t * JOINTS + j] = at(&xy, last);
            }
            for w in seen.windows(2) {
                let (a, b) = (w[0], w[1]);
                let (pa, pb) = (at(&xy, a), at(&xy, b));
                for t in a + 1..b {
                    let s = (t - a) as f64 / (b - a) as f64;
                    xy[t * JOINTS + j] = [pa[0] + s * (pb[0] - pa[0]), pa[1] + s * (pb[1] - pa[1])];
                }
            }
        }
        Ok(JointTrack { xy })
    }

    /// The mirror image: x negated, left and right joints swapped.
    pub fn mirrored(&self) -> Self {
        let mut xy = Vec::with_capacity(self.xy.len());
        for t in 0..self.len() {
            let f = self.frame(t);
            xy.extend((0..JOINTS).map(|j| {
                let p = f[mirror_of(j)];
                [-p[0], p[1]]
            }));
        }
        JointTrack { xy }
    }

    /// Each coordinate replaced by the median of its seen values over frames
    /// `t - radius ..= t + radius` (a detector's one-frame slips removed); missing stays missing.
    pub fn median_filtered(&self, radius: usize) -> Self {
        let n = self.len();
        let mut xy = self.xy.clone();
        let mut window = Vec::with_capacity(2 * radius + 1);
        for j in 0..JOINTS {
            for t in 0..n {
                let frames = t.saturating_sub(radius)..(t + radius + 1).min(n);
                for (d, v) in xy[t * JOINTS + j].iter_mut().enumerate() {
                    if !v.is_finite() {
                        continue;
                    }
                    window.clear();
                    window.extend(
                        frames
                            .clone()
                            .map(|u| self.xy[u * JOINTS + j][d])
                            .filter(|v| v.is_finite()),
                    );
                    *v = median(&mut window).expect("the frame's own value");
                }
            }
        }
        JointTrack { xy }
    }

    /// Median neck-to-pelvis length over the frames that have both (0 when none has).
    pub fn torso_length(&self) -> f64 {
        let mut d: Vec<f64> = (0..self.len())
            .map(|t| distance(self.frame(t)[NECK], self.frame(t)[PELVIS]))
            .filter(|d| d.is_finite())
            .collect();
        median(&mut d).unwrap_or(0.0)
    }

    /// Every point moved by independent Gaussian noise of standard deviation `share` times
    /// the track's torso length (what a keypoint detector's errors look like), seeded.
    pub fn jittered(&self, share: f64, seed: u64) -> Self {
        let sd = share * self.torso_length();
        let mut rng = SplitMix64::new(seed);
        let mut normal = move || {
            // Box-Muller; 1 - u keeps the logarithm finite.
            let (u, v) = (1.0 - rng.next_f64(), rng.next_f64());
            (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
        };
        let xy = self
            .xy
            .iter()
            .map(|p| [p[0] + sd * normal(), p[1] + sd * normal()])
            .collect();
        JointTrack { xy }
    }
}

/// A person probability at or above which the next frame starts from this frame's landmarks
/// (the network follows the performer) instead of the person tracker's box.
pub const FOLLOW_SCORE: f64 = 0.5;

/// The person tracker's boxes are grown (about their centre) to at least this share of the
/// frame height before the network sees them: a box that has lost part of the performer (a
/// moving camera, a cluttered floor) still holds the body, and the refinement passes close in.
pub const MIN_BOX_SHARE: f64 = 0.5;

/// The joint track of an RGB video from the BlazePose network, then a 3-frame median over
/// time. The person tracker's box of each frame (grown to [`MIN_BOX_SHARE`] of the frame
/// height) says who the performer is; the network follows them: after a frame whose person
/// probability is at least [`FOLLOW_SCORE`], the next starts from the crop that frame's
/// landmarks give (when that crop is plausible), and keeps it when it finds the person again
/// with the body centre inside the box. Otherwise the frame starts from the box: kept when it
/// finds a person, else the surer of the two starts. Joints the network does not see stay
/// missing; a box that is empty or not finite is an error naming its frame. `progress` gets
/// one unit per frame and cancelling stops with [`RecognitionError::Cancelled`].
pub fn estimate_joint_track(
    model: &LandmarkModel,
    frames: &[RgbImage<'_>],
    boxes: &[BBox],
    options: &PoseOptions,
    progress: &Progress,
) -> Result<JointTrack, RecognitionError> {
    check_box_count(frames.len(), boxes.len())?;
    progress.add_total(frames.len() as u64);
    let mut keypoints = Vec::with_capacity(frames.len());
    let mut follow: Option<CropRect> = None;
    for (t, (image, b)) in frames.iter().zip(boxes).enumerate() {
        if progress.is_cancelled() {
            return Err(RecognitionError::Cancelled);
        }
        let failed =
            |e: crate::pose::PoseError| RecognitionError::Invalid(format!("frame {t}: {e}"));
        let tracked = grown(b, image.height as f64);
        let from_box = || estimate_pose(model, image, Some(tracked), options).map_err(failed);
        let est = match follow {
            Some(rect) => {
                let followed = estimate_pose_from(model, image, rect, options).map_err(failed)?;
                let centre = followed.next_crop(options);
                if followed.person_score() >= FOLLOW_SCORE
                    && tracked.contains(centre.cx, centre.cy, 0.0)
                {
                    followed
                } else {
                    let boxed = from_box()?;
                    if boxed.person_score() >= FOLLOW_SCORE {
                        boxed
                    } else {
                        surer(followed, boxed)
                    }
                }
            }
            None => from_box()?,
        };
        let next = est.next_crop(options);
        follow = (est.person_score() >= FOLLOW_SCORE && next.plausible(image.width, image.height))
            .then_some(next);
        keypoints.push(est.keypoints);
        progress.advance(1);
    }
    Ok(JointTrack::from_keypoints(&keypoints).median_filtered(1))
}

/// Frames and boxes pair up.
fn check_box_count(frames: usize, boxes: usize) -> Result<(), RecognitionError> {
    if frames == boxes {
        return Ok(());
    }
    Err(RecognitionError::Invalid(format!(
        "{frames} frames but {boxes} boxes"
    )))
}

/// `b` grown about its centre to a square of at least [`MIN_BOX_SHARE`] of `frame_height`.
fn grown(b: &BBox, frame_height: f64) -> BBox {
    let side = b.width().max(b.height()).max(MIN_BOX_SHARE * frame_height);
    let (cx, cy) = (0.5 * (b.x0 + b.x1), 0.5 * (b.y0 + b.y1));
    BBox {
        x0: cx - side / 2.0,
        y0: cy - side / 2.0,
        x1: cx + side / 2.0,
        y1: cy + side / 2.0,
    }
}

/// The estimate with the higher person probability (`a` on a tie).
fn surer(a: PoseEstimate, b: PoseEstimate) -> PoseEstimate {
    if b.person_score() > a.person_score() {
        b
    } else {
        a
    }
}

/// Euclidean distance of two 2D points.
pub(super) fn distance(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

/// The median of `v` (reordered), `None` when empty.
pub(super) fn median(v: &mut [f64]) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    let m = v.len() / 2;
    v.select_nth_unstable_by(m, f64::total_cmp);
    Some(v[m])
}

/// The [`TRACK_JOINTS`] world positions of `motion` resampled to `fps`, frame-major, with the
/// label of each resampled frame (the source frame nearest in time).
pub fn mocap_joints(
    motion: &Motion,
    labels: &[Option<String>],
    fps: f64,
) -> Result<(Vec<DVec3>, Vec<Option<String>>), RecognitionError> {
    if labels.len() != motion.frame_count() {
        return Err(RecognitionError::Invalid(format!(
            "{} labels for a clip of {} frames",
            labels.len(),
            motion.frame_count()
        )));
    }
    let resampled = motion.resample(fps)?;
    let map = SkeletonBodyMap::new(resampled.skeleton(), &HashMap::new())?;
    let pick: Vec<usize> = TRACK_JOINTS
        .iter()
        .map(|n| {
            map.names
                .iter()
                .position(|m| m == n)
                .expect("every body joint is mapped")
        })
        .collect();
    let all = map.positions(&resampled);
    let per = map.names.len();
    let points = (0..resampled.frame_count())
        .flat_map(|f| pick.iter().map(move |&j| f * per + j))
        .map(|i| all[i])
        .collect();
    let last = labels.len().saturating_sub(1);
    let frame_labels = (0..resampled.frame_count())
        .map(|f| {
            let src = (f as f64 * motion.fps() / fps).round() as usize;
            labels[src.min(last)].clone()
        })
        .collect();
    Ok((points, frame_labels))
}

/// World positions (`frames x 14`, [`TRACK_JOINTS`] order) seen by an orthographic camera at
/// `azimuth` degrees about the up axis and `elevation` degrees above the horizon, looking at
/// the body: image x right, y down, world units. The up axis is the world axis along which
/// the neck stands highest above the ankles (so Y-up and Z-up sources both work).
pub fn project_orthographic(points: &[DVec3], azimuth: f64, elevation: f64) -> JointTrack {
    let frames: Vec<&[DVec3]> = points.chunks_exact(JOINTS).collect();
    let mut lift = DVec3::ZERO;
    for f in &frames {
        lift += f[NECK] - (f[12] + f[13]) * 0.5;
    }
    let a = lift.abs();
    let up_axis = if a.x >= a.y && a.x >= a.z {
        0
    } else if a.y >= a.z {
        1
    } else {
        2
    };
    let sign = if lift[up_axis] < 0.0 { -1.0 } else { 1.0 };
    let (g0, g1) = match up_axis {
        0 => (1, 2),
        1 => (2, 0),
        _ => (0, 1),
    };
    let (sa, ca) = azimuth.to_radians().sin_cos();
    let (se, ce) = elevation.to_radians().sin_cos();
    let xy = points
        .iter()
        .map(|p| {
            let (u, v, z) = (p[g0], p[g1], sign * p[up_axis]);
            let x = ca * u + sa * v;
            let depth = -sa * u + ca * v;
            [x, -(ce * z - se * depth)]
        })
        .collect();
    JointTrack { xy }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn track(frames: usize) -> JointTrack {
        let xy = (0..frames * JOINTS)
            .map(|i| {
                [
                    (i % JOINTS) as f64,
                    (i / JOINTS) as f64 + 0.5 * (i % 3) as f64,
                ]
            })
            .collect();
        JointTrack::new(xy).unwrap()
    }

    #[test]
    fn gaps_are_interpolated_and_held_at_the_ends() {
        let mut t = track(5);
        for f in [0, 2, 3] {
            t.xy[f * JOINTS + 4] = [f64::NAN; 2];
        }
        let full = t.filled().unwrap();
        let y = |f: usize| full.frame(f)[4][1];
        let orig = track(5);
        assert_eq!(full.frame(0)[4], orig.frame(1)[4]);
        // Frames 2 and 3 lie a third and two thirds of the way from frame 1 to frame 4.
        let (y1, y4) = (orig.frame(1)[4][1], orig.frame(4)[4][1]);
        assert!((y(2) - (y1 + (y4 - y1) / 3.0)).abs() < 1e-12);
        assert!((y(3) - (y1 + 2.0 * (y4 - y1) / 3.0)).abs() < 1e-12);
        assert_eq!(full.frame(4), orig.frame(4));
    }

    #[test]
    fn the_median_filter_removes_a_one_frame_slip_and_keeps_gaps() {
        let mut t = track(5);
        let clean = t.clone();
        t.xy[2 * JOINTS + 3][0] = 99.0;
        t.xy[4 * JOINTS + 6] = [f64::NAN; 2];
        let m = t.median_filtered(1);
        assert_eq!(m.frame(2)[3], clean.frame(2)[3]);
        assert!(m.frame(4)[6][0].is_nan());
    }

    #[test]
    fn a_joint_never_seen_is_named() {
        let mut t = track(3);
        for f in 0..3 {
            t.xy[f * JOINTS + 7] = [f64::NAN; 2];
        }
        let e = t.filled().unwrap_err().to_string();
        assert!(e.contains("right_wrist"), "{e}");
    }

    #[test]
    fn mirroring_twice_is_the_identity_and_swaps_sides() {
        let t = track(2);
        let m = t.mirrored();
        assert_eq!(m.mirrored(), t);
        assert_eq!(m.frame(1)[2], [-t.frame(1)[3][0], t.frame(1)[3][1]]);
        assert_eq!(
            m.frame(1)[PELVIS],
            [-t.frame(1)[PELVIS][0], t.frame(1)[PELVIS][1]]
        );
        for (j, name) in TRACK_JOINTS.iter().enumerate() {
            let other = name
                .replace("left", "#")
                .replace("right", "left")
                .replace('#', "right");
            assert_eq!(TRACK_JOINTS[mirror_of(j)], other);
        }
    }

    #[test]
    fn orthographic_views_match_the_closed_form() {
        // One frame, Y up: the ground axes are (Z, X), so x = cos a * Z + sin a * X and
        // y = -(cos e * Y - sin e * (cos a * X - sin a * Z)).
        let mut pts = vec![DVec3::ZERO; JOINTS];
        pts[NECK] = DVec3::new(0.0, 1.5, 0.0);
        pts[12] = DVec3::new(0.1, 0.0, 0.0);
        pts[13] = DVec3::new(-0.1, 0.0, 0.0);
        pts[5] = DVec3::new(0.3, 1.0, 0.7);
        for (az, el) in [(0.0, 0.0), (90.0, 0.0), (30.0, 20.0)] {
            let t = project_orthographic(&pts, az, el);
            let (a, e) = (f64::to_radians(az), f64::to_radians(el));
            let (u, v, z) = (0.7, 0.3, 1.0);
            let x = a.cos() * u + a.sin() * v;
            let depth = -a.sin() * u + a.cos() * v;
            let p = t.frame(0)[5];
            assert!(
                (p[0] - x).abs() < 1e-12 && (p[1] + e.cos() * z - e.sin() * depth).abs() < 1e-12
            );
            // Up is up in the picture: the neck is above (smaller y than) the ankles.
            assert!(t.frame(0)[NECK][1] < t.frame(0)[12][1]);
        }
        // A Z-up copy of the same body (turned 90 degrees about X) gives the same picture
        // from an azimuth 90 degrees less.
        let zup: Vec<DVec3> = pts.iter().map(|p| DVec3::new(p.x, -p.z, p.y)).collect();
        let a = project_orthographic(&pts, 30.0, 10.0);
        let b = project_orthographic(&zup, -60.0, 10.0);
        for (p, q) in a.points().iter().zip(b.points()) {
            assert!((p[0] - q[0]).abs() < 1e-12 && (p[1] - q[1]).abs() < 1e-12);
        }
    }

    #[test]
    fn jitter_is_seeded_and_scaled_by_the_torso() {
        let mut pts = vec![[0.0, 0.0]; JOINTS * 400];
        for f in 0..400 {
            pts[f * JOINTS + NECK] = [0.0, -10.0];
        }
        let t = JointTrack::new(pts).unwrap();
        assert_eq!(t.torso_length(), 10.0);
        let a = t.jittered(0.2, 7);
        assert_eq!(a, t.jittered(0.2, 7));
        assert_ne!(a, t.jittered(0.2, 8));
        let d: Vec<f64> = a
            .points()
            .iter()
            .zip(t.points())
            .map(|(p, q)| p[0] - q[0])
            .collect();
        let sd = (d.iter().map(|v| v * v).sum::<f64>() / d.len() as f64).sqrt();
        assert!((sd - 2.0).abs() < 0.1, "sd {sd}");
    }
}
