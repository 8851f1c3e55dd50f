//! 2D -> 3D matching (thesis §5.2.3.1): project every mocap frame for a given camera, a
//! viewpoint or a camera search, compare the projection with the 2D pose, keep the best frames.
//!
//! The default cost ([`MatchCost::Positions`]) expects a pose network's errors: the
//! projection is scaled and shifted onto the 2D joints (weighted least squares on the trunk,
//! then on every joint that fit puts within `position_cap`), each joint's distance in units of
//! the pose's extent is capped, joints the network missed are left out, and the 2D pose is
//! also read with its sides swapped (networks mislabel sides on back views), at
//! `swap_penalty`. A given camera also fixes where and how large a frame appears
//! (`place_weight`). The thesis' cost ([`MatchCost::Angles`]) compares the 10 body parts'
//! image angles, `mean(min(1 - cos(angle difference), part_cap)) + length_weight *
//! mean((r2d - r3d)^2)` with `r` a part's projected length over the pose's mean part length.
//!
//! With only a viewpoint, the camera sits on that side of each frame's own facing, turned by
//! each of `yaw_offsets`; with neither ([`MatchView::Search`]) it circles each frame's pelvis
//! in `yaw_step` turns at every elevation of `pitches`, and the best camera gives the
//! viewpoint. Keypoints of neighbouring video frames (`context`, seconds from the matched
//! frame) add their costs against the clip's frames at the same offsets, seen by the same
//! camera (without a given camera, with `motion_weight` for shifts and scale changes the
//! camera does not predict). Neighbouring frames of one clip within `suppress` frames of a
//! better candidate are dropped, so the list shows distinct poses.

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
    /// No camera and no viewpoint: every turn and elevation of the search is tried.
    Search,
}

/// How a 2D pose and a projected mocap frame are compared.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MatchCost {
    /// The thesis' cost: image angles and relative lengths of the 10 body parts.
    Angles,
    /// Joint positions after the best scale and shift of the projection onto the pose,
    /// in units of the pose's extent, each joint's distance capped at `position_cap`; with a
    /// given camera the shift and scale themselves cost `place_weight`.
    Positions,
}

impl MatchCost {
    /// `"angles"` or `"positions"`.
    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "angles" => Some(MatchCost::Angles),
            "positions" => Some(MatchCost::Positions),
            _ => None,
        }
    }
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
    /// Turn between the cameras of a search ([`MatchView::Search`]), degrees.
    pub yaw_step: f64,
    /// Camera elevations of a search, degrees above the pelvis.
    pub pitches: Vec<f64>,
    /// Also try the 2D pose with its left and right joints swapped.
    pub swap_sides: bool,
    /// Added to the cost of the swapped reading: the network's own labels carry its reading
    /// of the facing, which a free swap would throw away.
    pub swap_penalty: f64,
    /// Upper bound of one part's angle term (`2` = uncapped).
    pub part_cap: f64,
    /// Candidates (best by the matched frame alone) whose context cost is computed.
    pub context_candidates: usize,
    /// The comparison.
    pub cost: MatchCost,
    /// Upper bound of one joint's distance ([`MatchCost::Positions`]), pose extents.
    pub position_cap: f64,
    /// Weight of the projection's shift (pose extents) and log scale with a given camera.
    pub place_weight: f64,
    /// Without a camera, weight of a context frame's shift and scale change against the
    /// matched frame's beyond what the candidate's projection predicts.
    pub motion_weight: f64,
}

impl Default for MatchOptions {
    fn default() -> Self {
        MatchOptions {
            yaw_offsets: vec![-40.0, -30.0, -20.0, -10.0, 0.0, 10.0, 20.0, 30.0, 40.0],
            length_weight: 0.25,
            suppress: None,
            min_score: 0.2,
            yaw_step: 15.0,
            pitches: vec![0.0, 15.0, 30.0],
            swap_sides: true,
            swap_penalty: 0.01,
            part_cap: 2.0,
            context_candidates: 64,
            cost: MatchCost::Positions,
            position_cap: 0.3,
            place_weight: 0.1,
            motion_weight: 0.3,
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
        if !(self.yaw_step.is_finite() && self.yaw_step >= 1.0 && self.yaw_step <= 180.0) {
            return bad(format!(
                "yaw_step must be 1..180 degrees, got {}",
                self.yaw_step
            ));
        }
        if self.pitches.is_empty() || self.pitches.len() > 16 {
            return bad(format!(
                "pitches must hold 1..16 elevations, got {}",
                self.pitches.len()
            ));
        }
        if let Some(p) = self
            .pitches
            .iter()
            .find(|p| !(p.is_finite() && p.abs() < 90.0))
        {
            return bad(format!("pitches must be degrees in (-90, 90), got {p}"));
        }
        for (name, v) in [
            ("position_cap", self.position_cap),
            ("place_weight", self.place_weight),
            ("swap_penalty", self.swap_penalty),
            ("motion_weight", self.motion_weight),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(format!("{name} must be finite and >= 0, got {v}"));
            }
        }
        if !(self.part_cap.is_finite() && self.part_cap > 0.0) {
            return bad(format!(
                "part_cap must be finite and > 0, got {}",
                self.part_cap
            ));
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
    /// The camera turn that matched best (0 with a given camera), degrees: an offset from
    /// the viewpoint's centre, or with a search the camera's direction from the frame's
    /// facing (0 front, 90 the person's left).
    pub yaw_offset: f64,
    /// The camera elevation that matched best (a search), degrees; 0 otherwise.
    pub pitch: f64,
    /// Whether the 2D pose matched with its sides swapped.
    pub swapped: bool,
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
    capped_part_cost(a, b, length_weight, 2.0)
}

/// [`part_cost`] with each part's angle term at most `cap`.
pub fn capped_part_cost(a: &PartFeatures, b: &PartFeatures, length_weight: f64, cap: f64) -> f64 {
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
            angle += w * (1.0 - (a.angle[k] - b.angle[k]).cos()).min(cap);
            let d = a.length[k] / ma - b.length[k] / mb;
            length += w * d * d;
        } else {
            // A part the 2D pose shows but the projection lacks (behind the camera) costs
            // as much as one pointing the opposite way.
            angle += 2.0f64.min(cap) * w;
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

/// A mocap frame's 15 body joints in the image (NaN behind the camera) and, for the angle
/// cost, their part features.
struct Projection {
    xy: [[f64; 2]; 15],
    parts: Option<PartFeatures>,
}

fn project_frame(cam: &Camera, pts: &[DVec3], opts: &MatchOptions) -> Projection {
    let mut xy = [[f64::NAN; 2]; 15];
    let mut scores = [0.0; 15];
    for (k, p) in pts.iter().take(15).enumerate() {
        if let Some(q) = cam.project(*p) {
            xy[k] = q;
            scores[k] = 1.0;
        }
    }
    let parts = (opts.cost == MatchCost::Angles)
        .then(|| part_features(&xy, &scores, opts.min_score.min(0.5)));
    Projection { xy, parts }
}

/// The 15 body joints of a 2D pose with weights (0 = missing) and the pose's extent.
#[derive(Debug, Clone, Copy)]
struct Joints2d {
    xy: [[f64; 2]; 15],
    weight: [f64; 15],
    extent: f64,
}

impl Joints2d {
    fn new(xy: &[[f64; 2]], scores: &[f64], min_score: f64) -> Self {
        let mut j = Joints2d {
            xy: [[0.0; 2]; 15],
            weight: [0.0; 15],
            extent: 0.0,
        };
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for k in 0..15 {
            let p = xy[k];
            if scores[k] > min_score && p[0].is_finite() && p[1].is_finite() {
                j.xy[k] = p;
                j.weight[k] = scores[k];
                for a in 0..2 {
                    lo[a] = lo[a].min(p[a]);
                    hi[a] = hi[a].max(p[a]);
                }
            }
        }
        j.extent = (hi[0] - lo[0]).max(hi[1] - lo[1]);
        j
    }

    fn count(&self) -> usize {
        self.weight.iter().filter(|w| **w > 0.0).count()
    }
}

/// The projection scaled and shifted onto a 2D pose: the mean capped joint distance, the
/// scale and the two weighted centroids.
#[derive(Debug, Clone, Copy)]
struct Fit {
    cost: f64,
    scale: f64,
    pose_centre: [f64; 2],
    projection_centre: [f64; 2],
}

/// [`MatchCost::Positions`] without the placement: the projection `b` scaled and shifted
/// onto the pose `a` (weighted least squares over the trunk, then over every joint that fit
/// puts within `cap`), then the weighted mean of each joint's distance over the pose's
/// extent, capped at `cap` (a joint the projection lacks costs `cap`). `None` when no joint
/// is shared.
fn position_fit(a: &Joints2d, b: &[[f64; 2]; 15], cap: f64) -> Option<Fit> {
    if a.extent <= 0.0 {
        return None;
    }
    // First the trunk (neck, pelvis, shoulders, hips: what networks find best), then once
    // more with every joint that trunk fit puts within the cap: a far-off wrist then moves
    // neither the scale nor the shift.
    let mut keep = [false; 15];
    for name in [
        "neck",
        "pelvis",
        "left_shoulder",
        "right_shoulder",
        "left_hip",
        "right_hip",
    ] {
        let k = BODY_JOINTS
            .iter()
            .position(|j| *j == name)
            .expect("trunk joint");
        keep[k] = true;
    }
    let trunk = (0..15)
        .filter(|&k| keep[k] && a.weight[k] > 0.0 && b[k][0].is_finite())
        .count();
    if trunk < 3 {
        keep = [true; 15];
    }
    let mut fit = align(a, b, &keep)?;
    let mut kept = 0;
    for (k, flag) in keep.iter_mut().enumerate() {
        *flag = fit.residual[k] < cap;
        kept += usize::from(*flag && a.weight[k] > 0.0 && b[k][0].is_finite());
    }
    if kept >= 4 {
        fit = align(a, b, &keep)?;
    }
    let (mut total, mut wall) = (0.0, 0.0);
    for (w, r) in a.weight.iter().zip(&fit.residual) {
        if *w > 0.0 {
            wall += w;
            total += w * r.min(cap);
        }
    }
    Some(Fit {
        cost: total / wall,
        scale: fit.scale,
        pose_centre: fit.pose_centre,
        projection_centre: fit.projection_centre,
    })
}

/// A weighted least-squares scale and shift of `b` onto `a` over the joints in `keep`, with
/// every joint's distance in extents afterwards (infinite where `b` lacks the joint).
struct Alignment {
    scale: f64,
    pose_centre: [f64; 2],
    projection_centre: [f64; 2],
    residual: [f64; 15],
}

fn align(a: &Joints2d, b: &[[f64; 2]; 15], keep: &[bool; 15]) -> Option<Alignment> {
    let used = |k: usize| a.weight[k] > 0.0 && keep[k] && b[k][0].is_finite();
    let (mut sw, mut ma, mut mb) = (0.0, [0.0; 2], [0.0; 2]);
    for k in (0..15).filter(|&k| used(k)) {
        let w = a.weight[k];
        sw += w;
        for c in 0..2 {
            ma[c] += w * a.xy[k][c];
            mb[c] += w * b[k][c];
        }
    }
    if sw <= 0.0 {
        return None;
    }
    for c in 0..2 {
        ma[c] /= sw;
        mb[c] /= sw;
    }
    let (mut num, mut den) = (0.0, 0.0);
    for k in (0..15).filter(|&k| used(k)) {
        let w = a.weight[k];
        for c in 0..2 {
            let (da, db) = (a.xy[k][c] - ma[c], b[k][c] - mb[c]);
            num += w * da * db;
            den += w * db * db;
        }
    }
    if den <= 0.0 {
        return None;
    }
    // A projection that fits only upside down still gets a (poor) finite cost.
    let scale = (num / den).max(1e-3);
    let mut residual = [f64::INFINITY; 15];
    for (k, r) in residual.iter_mut().enumerate() {
        if b[k][0].is_finite() {
            let dx = a.xy[k][0] - ma[0] - scale * (b[k][0] - mb[0]);
            let dy = a.xy[k][1] - ma[1] - scale * (b[k][1] - mb[1]);
            *r = (dx * dx + dy * dy).sqrt() / a.extent;
        }
    }
    Some(Alignment {
        scale,
        pose_centre: ma,
        projection_centre: mb,
        residual,
    })
}

/// [`MatchCost::Positions`]: [`position_fit`]'s cost, plus with `place` that weight times the
/// shift between the centroids (extents) and |log scale|.
fn position_cost(a: &Joints2d, b: &[[f64; 2]; 15], cap: f64, place: Option<f64>) -> f64 {
    let Some(fit) = position_fit(a, b, cap) else {
        return f64::INFINITY;
    };
    let mut cost = fit.cost;
    if let Some(weight) = place {
        let (ma, mb) = (fit.pose_centre, fit.projection_centre);
        let shift = ((ma[0] - mb[0]).powi(2) + (ma[1] - mb[1]).powi(2)).sqrt() / a.extent;
        cost += weight * (shift + fit.scale.ln().abs());
    }
    cost
}

/// How far a context frame's fit moves from the matched frame's beyond what the projection
/// predicts (one still camera): the pose's centroid shift against the projection's scaled by
/// the matched frame's scale (extents of the matched pose), and the change of scale.
fn motion_cost(centre: &Fit, other: &Fit, extent: f64) -> f64 {
    let mut d = 0.0;
    for c in 0..2 {
        let seen = other.pose_centre[c] - centre.pose_centre[c];
        let predicted = centre.scale * (other.projection_centre[c] - centre.projection_centre[c]);
        d += (seen - predicted).powi(2);
    }
    d.sqrt() / extent + (other.scale / centre.scale).ln().abs()
}

/// The `top` best mocap frames for a 2D pose (any layout; mapped to the body model).
pub fn match_pose(
    kp: &Keypoints,
    clips: &[MatchClip],
    view: MatchView,
    top: usize,
    opts: &MatchOptions,
) -> Result<Vec<MatchCandidate>, PoseError> {
    match_pose_in_context(kp, &[], clips, view, top, opts)
}

/// One reading of a 2D pose: its part features and joints.
struct Reading {
    parts: PartFeatures,
    joints: Joints2d,
}

impl Reading {
    fn new(xy: &[[f64; 2]], scores: &[f64], min_score: f64) -> Self {
        Reading {
            parts: part_features(xy, scores, min_score),
            joints: Joints2d::new(xy, scores, min_score),
        }
    }

    fn cost(&self, p: &Projection, opts: &MatchOptions, camera: bool) -> f64 {
        match (&p.parts, opts.cost) {
            (Some(parts), MatchCost::Angles) => {
                capped_part_cost(&self.parts, parts, opts.length_weight, opts.part_cap)
            }
            _ => position_cost(
                &self.joints,
                &p.xy,
                opts.position_cap,
                camera.then_some(opts.place_weight),
            ),
        }
    }
}

/// A 2D pose read as it is and with its sides swapped.
struct Target {
    plain: Reading,
    swapped: Reading,
}

impl Target {
    fn new(kp: &Keypoints, min_score: f64) -> Self {
        let body = kp.body();
        let (xy, scores) = (&body.xy[..15], &body.scores[..15]);
        let mut sxy = xy.to_vec();
        let mut ss = scores.to_vec();
        for (k, name) in BODY_JOINTS.iter().enumerate() {
            if let Some(side) = name.strip_prefix("left_") {
                let r = BODY_JOINTS
                    .iter()
                    .position(|n| *n == format!("right_{side}"))
                    .expect("a right joint for every left one");
                sxy.swap(k, r);
                ss.swap(k, r);
            }
        }
        Target {
            plain: Reading::new(xy, scores, min_score),
            swapped: Reading::new(&sxy, &ss, min_score),
        }
    }

    /// Parts with both ends found.
    fn parts(&self) -> usize {
        self.plain.parts.weight.iter().filter(|w| **w > 0.0).count()
    }

    /// The cost of a context frame's projection `p` given the matched frame's fit `centre`:
    /// the lower of the two readings, each with the motion term (`motion_weight`).
    fn context_cost(&self, p: &Projection, centre: &Fit, extent: f64, opts: &MatchOptions) -> f64 {
        let one = |r: &Reading| {
            position_fit(&r.joints, &p.xy, opts.position_cap).map_or(f64::INFINITY, |fit| {
                fit.cost + opts.motion_weight * motion_cost(centre, &fit, extent)
            })
        };
        let plain = one(&self.plain);
        if opts.swap_sides {
            plain.min(one(&self.swapped) + opts.swap_penalty)
        } else {
            plain
        }
    }

    /// The lower cost of the two readings against a projection, and whether it was swapped.
    fn cost(&self, p: &Projection, opts: &MatchOptions, camera: bool) -> (f64, bool) {
        let plain = self.plain.cost(p, opts, camera);
        if !opts.swap_sides {
            return (plain, false);
        }
        let swapped = self.swapped.cost(p, opts, camera) + opts.swap_penalty;
        if swapped < plain {
            (swapped, true)
        } else {
            (plain, false)
        }
    }
}

/// The cameras tried for one frame: (camera, yaw, pitch).
fn cameras(
    clip: &MatchClip,
    pts: &[DVec3],
    view: MatchView,
    opts: &MatchOptions,
) -> Vec<(Camera, f64, f64)> {
    let distance = 3.0 * clip.height;
    let place = |v: Viewpoint, yaw: f64, pitch: f64| {
        let (s, c) = pitch.to_radians().sin_cos();
        // Elevation 0 keeps the old camera a tenth of the height above the pelvis.
        let (d, h) = if pitch == 0.0 {
            (distance, 0.1 * clip.height)
        } else {
            (distance * c, distance * s)
        };
        viewpoint_camera(&clip.names, pts, v, yaw, d, h, 500.0, (640, 480))
            .map(|cam| (cam, yaw, pitch))
    };
    match view {
        MatchView::Camera(cam) => vec![(cam, 0.0, 0.0)],
        MatchView::Viewpoint(v) => opts
            .yaw_offsets
            .iter()
            .filter_map(|&yaw| place(v, yaw, 0.0))
            .collect(),
        MatchView::Search => {
            let turns = (360.0 / opts.yaw_step).round().max(1.0) as usize;
            let step = 360.0 / turns as f64;
            let mut out = Vec::with_capacity(turns * opts.pitches.len());
            for &pitch in &opts.pitches {
                for t in 0..turns {
                    let yaw = t as f64 * step;
                    let yaw = if yaw > 180.0 { yaw - 360.0 } else { yaw };
                    out.extend(place(Viewpoint::Front, yaw, pitch));
                }
            }
            out
        }
    }
}

/// [`match_pose`] for a frame of a video whose neighbouring frames' 2D poses are known:
/// `context` holds `(seconds from the matched frame, keypoints)`; a candidate's cost is the
/// mean of its own and the context frames' costs (clip frames at the same offsets, clamped
/// to the clip, seen by the candidate's camera). Context is scored for the
/// `context_candidates` best candidates of the matched frame alone.
pub fn match_pose_in_context(
    kp: &Keypoints,
    context: &[(f64, Keypoints)],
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
    if let Some((dt, _)) = context.iter().find(|(dt, _)| !dt.is_finite()) {
        return Err(PoseError::Invalid(format!(
            "context: offsets must be finite seconds, got {dt}"
        )));
    }
    let target = Target::new(kp, opts.min_score);
    let parts = target.parts();
    if parts < 3 || target.plain.joints.count() < 4 {
        return Err(PoseError::Invalid(format!(
            "the 2D pose has {parts} body parts with both ends found; matching needs at least 3"
        )));
    }
    let neighbours: Vec<(f64, Target)> = context
        .iter()
        .map(|(dt, k)| (*dt, Target::new(k, opts.min_score)))
        .filter(|(_, t)| t.parts() >= 3 && t.plain.joints.count() >= 4)
        .collect();
    let given = matches!(view, MatchView::Camera(_));
    let mut all: Vec<MatchCandidate> = Vec::new();
    for (ci, clip) in clips.iter().enumerate() {
        let best_of = |f: usize| -> Option<(MatchCandidate, Camera)> {
            let pts = clip.frame(f);
            let mut best: Option<(MatchCandidate, Camera)> = None;
            for (cam, yaw, pitch) in cameras(clip, pts, view, opts) {
                let projection = project_frame(&cam, pts, opts);
                let (cost, swapped) = target.cost(&projection, opts, given);
                if cost.is_finite() && best.as_ref().is_none_or(|b| cost < b.0.cost) {
                    let c = MatchCandidate {
                        clip: ci,
                        frame: f,
                        cost,
                        yaw_offset: yaw,
                        pitch,
                        swapped,
                    };
                    best = Some((c, cam));
                }
            }
            best
        };
        let mut costs: Vec<(MatchCandidate, Camera)> = (0..clip.frames)
            .into_par_iter()
            .filter_map(best_of)
            .collect();
        costs.sort_by(|a, b| a.0.cost.total_cmp(&b.0.cost));
        if !neighbours.is_empty() {
            costs.truncate(opts.context_candidates.max(top));
            let last = clip.frames.saturating_sub(1) as f64;
            costs.par_iter_mut().for_each(|(c, cam)| {
                // Without a camera the window still has one: the frames' shifts and scale
                // changes against the matched frame's must follow the projection's.
                let reading = if c.swapped {
                    &target.swapped
                } else {
                    &target.plain
                };
                let centre = (!given && opts.cost == MatchCost::Positions)
                    .then(|| {
                        let p = project_frame(cam, clip.frame(c.frame), opts);
                        position_fit(&reading.joints, &p.xy, opts.position_cap)
                    })
                    .flatten();
                let mut total = c.cost;
                let mut n = 1.0;
                for (dt, t) in &neighbours {
                    let g = (c.frame as f64 + dt * clip.fps).round().clamp(0.0, last) as usize;
                    let projection = project_frame(cam, clip.frame(g), opts);
                    let cost = match &centre {
                        Some(fit) => t.context_cost(&projection, fit, reading.joints.extent, opts),
                        None => t.cost(&projection, opts, given).0,
                    };
                    if cost.is_finite() {
                        total += cost;
                        n += 1.0;
                    }
                }
                c.cost = total / n;
            });
            costs.sort_by(|a, b| a.0.cost.total_cmp(&b.0.cost));
        }
        let window = opts
            .suppress
            .unwrap_or_else(|| (clip.fps / 10.0).round().max(1.0) as usize);
        let mut kept: Vec<MatchCandidate> = Vec::new();
        for (c, _) in costs {
            if kept.len() >= top {
                break;
            }
            if kept.iter().all(|k| k.frame.abs_diff(c.frame) > window) {
                kept.push(c);
            }
        }
        all.extend(kept);
    }
    if all.is_empty() && top > 0 && clips.iter().any(|c| c.frames > 0) {
        return Err(PoseError::Invalid(
            "no mocap frame could be compared with the 2D pose: its joint positions are too \
             large to measure"
                .into(),
        ));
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

    fn joints(xy: &[[f64; 2]; 15]) -> Joints2d {
        Joints2d::new(xy, &[1.0; 15], 0.1)
    }

    fn figure() -> [[f64; 2]; 15] {
        let mut xy = [[0.0; 2]; 15];
        for (k, p) in xy.iter_mut().enumerate() {
            *p = [
                (k as f64 * 1.7).sin() * 40.0 + 200.0,
                k as f64 * 12.0 + 50.0,
            ];
        }
        xy
    }

    #[test]
    fn position_cost_ignores_scale_and_shift_unless_placed() {
        let a = figure();
        let mut b = a;
        for p in &mut b {
            *p = [p[0] * 0.5 + 30.0, p[1] * 0.5 - 10.0];
        }
        let ja = joints(&a);
        assert!(position_cost(&ja, &a, 0.3, Some(1.0)).abs() < 1e-12);
        assert!(position_cost(&ja, &b, 0.3, None).abs() < 1e-12);
        // Placed: the shift (centroids, in extents) and |ln 2| count.
        let placed = position_cost(&ja, &b, 0.3, Some(1.0));
        assert!(placed > 2f64.ln(), "{placed}");
        // One joint far off costs at most the cap, shared over the 15 joints.
        let mut c = a;
        c[7] = [5000.0, -4000.0];
        let one = position_cost(&ja, &c, 0.3, None);
        assert!(one > 0.0 && one <= 0.3 / 15.0 + 0.05, "{one}");
        // Upside down: a finite, poor cost.
        let flipped: [[f64; 2]; 15] = a.map(|p| [400.0 - p[0], 300.0 - p[1]]);
        let poor = position_cost(&ja, &flipped, 0.3, None);
        assert!(poor.is_finite() && poor > 0.1, "{poor}");
    }

    #[test]
    fn motion_cost_follows_the_projection() {
        let a = figure();
        let ja = joints(&a);
        let centre = position_fit(&ja, &a, 0.3).unwrap();
        let moved: [[f64; 2]; 15] = a.map(|p| [p[0] + 25.0, p[1]]);
        let jm = joints(&moved);
        // The pose and the projection move alike: nothing to pay.
        let same = position_fit(&jm, &moved, 0.3).unwrap();
        assert!(motion_cost(&centre, &same, ja.extent) < 1e-12);
        // The pose moves, the projection stays: the shift in extents.
        let still = position_fit(&jm, &a, 0.3).unwrap();
        let d = motion_cost(&centre, &still, ja.extent);
        assert!((d - 25.0 / ja.extent).abs() < 1e-9, "{d}");
    }

    #[test]
    fn identical_features_cost_nothing() {
        let xy: Vec<[f64; 2]> = (0..15).map(|i| [i as f64 * 3.0, (i * i) as f64]).collect();
        let s = vec![1.0; 15];
        let f = part_features(&xy, &s, 0.1);
        assert!(part_cost(&f, &f, 0.25).abs() < 1e-12);
    }
}
