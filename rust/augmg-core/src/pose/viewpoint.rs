//! Viewpoint (thesis §5.2.3): from which side the camera sees the person, estimated from the
//! 2D pose alone.
//!
//! Conventions: `front` = the camera faces the person (sees the face); `back` = sees the back;
//! `left` = the camera is at the person's left side (sees the left arm; the person faces
//! image-left); `right` likewise.
//!
//! Rules. Work in the torso frame of the image: `up` runs pelvis -> neck, length `T`; `a` is
//! `up` turned a quarter clockwise on screen (image-right for an upright person). The person's
//! yaw `theta` relative to the camera (0 front, +90 left, -90 right, 180 back) has
//! - a cosine from the left-right order: `c = mean((L - R) . a) / (0.6 T)` over the shoulder
//!   and hip pairs (a front view shows the left side on the image right; 0.6 is the typical
//!   mean shoulder/hip width over torso height);
//! - a sine from cues that point the way the person faces, each measured along `a` and
//!   normalised by `T` and its typical length: toes ahead of heels (or of ankles; 0.3),
//!   the nose ahead of the ears' midpoint (0.2); and from the knees, which bend forward: the
//!   knee's signed offset from the hip-ankle line, `cross(ankle - hip, knee - hip) / |ankle -
//!   hip|` (0.2; a cross product, so it holds for a raised or inverted leg too). Each cue
//!   points left (facing image-left is a left view), is clipped to [-1, 1] (one cue can at
//!   most say "side-on") and `s` is their mean weighted by score times strength `|cue|`: a
//!   straight knee or a pointed foot shows nothing, which must not pull a side view to the
//!   front.
//!   When the points carry depth (BlazePose z) the sine comes instead from the depth order of
//!   the same pairs: `theta = atan2(-k (zL - zR), (L - R) . a)` with `k` = [`DEPTH_SCALE`].
//!
//! `theta` in (-45, 45] is front, (45, 135] left, (-135, -45] right, the rest back. Without
//! any sine cue only front and back can be told apart. The left/right labels of the points
//! must be right (detectors such as BlazePose and OpenPose label by anatomy, so they are).

use super::error::PoseError;
use super::keypoints::Keypoints;

/// One of the four viewpoint classes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum Viewpoint {
    /// The camera faces the person.
    Front,
    /// The camera sees the person's back.
    Back,
    /// The camera is at the person's left side.
    Left,
    /// The camera is at the person's right side.
    Right,
}

impl Viewpoint {
    /// All four, in the order front, back, left, right.
    pub const ALL: [Viewpoint; 4] = [
        Viewpoint::Front,
        Viewpoint::Back,
        Viewpoint::Left,
        Viewpoint::Right,
    ];

    /// `"front"`, `"back"`, `"left"` or `"right"`.
    pub fn name(&self) -> &'static str {
        match self {
            Viewpoint::Front => "front",
            Viewpoint::Back => "back",
            Viewpoint::Left => "left",
            Viewpoint::Right => "right",
        }
    }

    /// Parses a class name.
    pub fn parse(s: &str) -> Option<Self> {
        Some(match s.to_ascii_lowercase().as_str() {
            "front" => Viewpoint::Front,
            "back" => Viewpoint::Back,
            "left" => Viewpoint::Left,
            "right" => Viewpoint::Right,
            _ => return None,
        })
    }

    /// The class of a yaw angle in degrees (0 front, +90 left).
    pub fn from_yaw(deg: f64) -> Self {
        let d = (deg + 180.0).rem_euclid(360.0) - 180.0;
        if d > -45.0 && d <= 45.0 {
            Viewpoint::Front
        } else if d > 45.0 && d <= 135.0 {
            Viewpoint::Left
        } else if d > -135.0 && d <= -45.0 {
            Viewpoint::Right
        } else {
            Viewpoint::Back
        }
    }

    /// The yaw at the centre of the class, degrees.
    pub fn yaw(&self) -> f64 {
        match self {
            Viewpoint::Front => 0.0,
            Viewpoint::Left => 90.0,
            Viewpoint::Back => 180.0,
            Viewpoint::Right => -90.0,
        }
    }
}

/// Typical mean shoulder/hip width over torso height.
pub const WIDTH_RATIO: f64 = 0.6;
/// Typical forward toe offset (from heel or ankle) over torso height.
pub const TOE_RATIO: f64 = 0.3;
/// Typical forward nose offset from the ears' midpoint over torso height.
pub const NOSE_RATIO: f64 = 0.2;
/// BlazePose's z over-states depth differences against x: on mannequin renders of the
/// tuning clips (walk, run, punch; 12 azimuths) scaling it by 0.3 brings the median yaw error
/// from 27.8 to 13.9 degrees (checked on the calibrated four-camera real video: 28.6 to 12.7).
pub const DEPTH_SCALE: f64 = 0.3;
/// Typical forward knee offset from the hip-ankle line over torso height.
pub const KNEE_RATIO: f64 = 0.2;

/// What the viewpoint rules measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViewpointEstimate {
    /// The class.
    pub viewpoint: Viewpoint,
    /// The person's yaw relative to the camera, degrees (0 front, +90 left, +-180 back).
    pub yaw: f64,
    /// The cosine evidence (left-right order), about +1 front and -1 back.
    pub cos: f64,
    /// The sine evidence (facing cues or depth order), about +1 left and -1 right; 0 if none.
    pub sin: f64,
    /// True when some sine cue was available (else only front/back are possible).
    pub has_side_cue: bool,
}

fn sub(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] - b[0], a[1] - b[1]]
}

fn dot(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

/// The 2D cross product, positive when `b` lies clockwise of `a` on screen (y down).
fn cross(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

/// Estimates the viewpoint of a pose (any layout; it is mapped to the body model first).
pub fn estimate_viewpoint(kp: &Keypoints) -> Result<ViewpointEstimate, PoseError> {
    let b = kp.body();
    let get = |n: &str| b.get(n);
    let score = |n: &str| b.index_of(n).map_or(0.0, |i| b.scores[i]);
    let depth = |n: &str| -> Option<f64> {
        let i = b.index_of(n)?;
        b.z.as_ref().map(|z| z[i]).filter(|v| v.is_finite())
    };
    let pairs = [
        ("left_shoulder", "right_shoulder"),
        ("left_hip", "right_hip"),
    ];
    let present: Vec<(&str, &str)> = pairs
        .iter()
        .copied()
        .filter(|(l, r)| get(l).is_some() && get(r).is_some())
        .collect();
    if present.is_empty() {
        return Err(PoseError::Invalid(
            "viewpoint needs both shoulders or both hips".into(),
        ));
    }
    // Torso axis; without neck or pelvis, assume upright.
    let (up, t) = match (get("neck"), get("pelvis")) {
        (Some(n), Some(p)) if dot(sub(n, p), sub(n, p)) > 1e-12 => {
            let u = sub(n, p);
            let len = dot(u, u).sqrt();
            ([u[0] / len, u[1] / len], len)
        }
        _ => {
            let scale = present
                .iter()
                .map(|(l, r)| {
                    let d = sub(get(l).unwrap(), get(r).unwrap());
                    dot(d, d).sqrt()
                })
                .fold(0.0, f64::max);
            ([0.0, -1.0], scale.max(1e-9) / WIDTH_RATIO)
        }
    };
    // Quarter turn clockwise on screen (y down): up (0, -1) -> a (1, 0).
    let a = [-up[1], up[0]];
    let lateral: f64 = present
        .iter()
        .map(|(l, r)| dot(sub(get(l).unwrap(), get(r).unwrap()), a))
        .sum::<f64>()
        / present.len() as f64;
    let zpairs: Vec<f64> = present
        .iter()
        .filter_map(|(l, r)| Some(depth(l)? - depth(r)?))
        .collect();
    if !zpairs.is_empty() {
        let dz = DEPTH_SCALE * zpairs.iter().sum::<f64>() / zpairs.len() as f64;
        let yaw = (-dz).atan2(lateral).to_degrees();
        let w = WIDTH_RATIO * t;
        return Ok(ViewpointEstimate {
            viewpoint: Viewpoint::from_yaw(yaw),
            yaw,
            cos: lateral / w,
            sin: -dz / w,
            has_side_cue: true,
        });
    }
    let cos = lateral / (WIDTH_RATIO * t);
    // Facing cues: (leftward evidence / (T * typical), weight).
    let mut cues: Vec<(f64, f64)> = Vec::new();
    for side in ["left", "right"] {
        let toe = format!("{side}_toe");
        let Some(tp) = get(&toe) else { continue };
        let heel = format!("{side}_heel");
        let ankle = format!("{side}_ankle");
        let base = get(&heel)
            .map(|h| (h, score(&heel)))
            .or_else(|| get(&ankle).map(|p| (p, score(&ankle))));
        if let Some((bp, bs)) = base {
            let w = score(&toe).min(bs);
            cues.push((-dot(sub(tp, bp), a) / (TOE_RATIO * t), w));
        }
    }
    for side in ["left", "right"] {
        let [hip, knee, ankle] = [
            format!("{side}_hip"),
            format!("{side}_knee"),
            format!("{side}_ankle"),
        ];
        let (Some(h), Some(k), Some(an)) = (get(&hip), get(&knee), get(&ankle)) else {
            continue;
        };
        let leg = sub(an, h);
        let len = dot(leg, leg).sqrt();
        if len > 1e-9 * t {
            let w = score(&hip).min(score(&knee)).min(score(&ankle));
            cues.push((cross(leg, sub(k, h)) / (len * KNEE_RATIO * t), w));
        }
    }
    if let (Some(nose), Some(le), Some(re)) = (get("nose"), get("left_ear"), get("right_ear")) {
        let mid = [0.5 * (le[0] + re[0]), 0.5 * (le[1] + re[1])];
        let w = score("nose").min(score("left_ear")).min(score("right_ear"));
        cues.push((-dot(sub(nose, mid), a) / (NOSE_RATIO * t), w));
    }
    let has_side_cue = cues.iter().any(|c| c.1 > 0.0);
    let (num, den) = cues.iter().fold((0.0, 0.0), |(num, den), &(v, w)| {
        let v = v.clamp(-1.0, 1.0);
        (num + v * v.abs() * w, den + v.abs() * w)
    });
    let sin = if den > 0.0 { num / den } else { 0.0 };
    let yaw = sin.atan2(cos).to_degrees();
    Ok(ViewpointEstimate {
        viewpoint: Viewpoint::from_yaw(yaw),
        yaw,
        cos,
        sin,
        has_side_cue,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pose::keypoints::KeypointFormat;

    fn pose(points: &[(&str, f64, f64)]) -> Keypoints {
        Keypoints::new(
            points.iter().map(|p| p.0.to_string()).collect(),
            points.iter().map(|p| [p.1, p.2]).collect(),
            vec![1.0; points.len()],
            KeypointFormat::Named,
        )
    }

    #[test]
    fn front_back_and_sides() {
        // Upright person, left side on the image right: front; mirrored: back.
        let torso = |left_x: f64, right_x: f64| {
            pose(&[
                ("left_shoulder", left_x, 100.0),
                ("right_shoulder", right_x, 100.0),
                ("left_hip", (left_x + 100.0) / 2.0, 170.0),
                ("right_hip", (right_x + 100.0) / 2.0, 170.0),
            ])
        };
        for (torso, expected) in [
            (torso(120.0, 80.0), Viewpoint::Front),
            (torso(80.0, 120.0), Viewpoint::Back),
        ] {
            assert_eq!(estimate_viewpoint(&torso).unwrap().viewpoint, expected);
        }
        // Side: shoulders overlap, toes point image-left -> the camera sees the left side.
        let left = pose(&[
            ("left_shoulder", 101.0, 100.0),
            ("right_shoulder", 99.0, 100.0),
            ("left_hip", 100.0, 170.0),
            ("right_hip", 100.0, 170.0),
            ("left_ankle", 100.0, 300.0),
            ("left_toe", 80.0, 305.0),
            ("right_ankle", 100.0, 300.0),
            ("right_toe", 80.0, 305.0),
        ]);
        let e = estimate_viewpoint(&left).unwrap();
        assert_eq!(e.viewpoint, Viewpoint::Left, "{e:?}");
        // No feet or face: a knee bent towards image-left (ahead of the hip-ankle line) says
        // the same, and a kicking leg raised towards image-left keeps the cross-product sign.
        let knees = |dx: f64| {
            pose(&[
                ("left_shoulder", 101.0, 100.0),
                ("right_shoulder", 99.0, 100.0),
                ("left_hip", 100.0, 170.0),
                ("right_hip", 100.0, 170.0),
                ("left_knee", 100.0 + dx, 230.0),
                ("left_ankle", 100.0, 290.0),
                ("right_knee", 60.0, 170.0 - dx.abs()),
                ("right_ankle", 30.0, 170.0),
            ])
        };
        let e = estimate_viewpoint(&knees(-20.0)).unwrap();
        assert_eq!(e.viewpoint, Viewpoint::Left, "{e:?}");
        let mirrored = Keypoints::new(
            knees(-20.0).names.clone(),
            knees(-20.0)
                .xy
                .iter()
                .map(|p| [200.0 - p[0], p[1]])
                .collect(),
            vec![1.0; 8],
            KeypointFormat::Named,
        );
        let e = estimate_viewpoint(&mirrored).unwrap();
        assert_eq!(e.viewpoint, Viewpoint::Right, "{e:?}");
        assert_eq!(Viewpoint::from_yaw(-90.0), Viewpoint::Right);
        assert_eq!(Viewpoint::from_yaw(181.0), Viewpoint::Back);
    }
}
