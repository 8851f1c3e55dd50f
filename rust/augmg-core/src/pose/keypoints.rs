//! `Keypoints`: named 2D joints of one person in one image, with scores.

use std::collections::HashMap;

use super::body::{map_names, JointSource, BODY_EXTRAS, BODY_JOINTS};

/// The layout a set of keypoints came in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum KeypointFormat {
    /// The 10-part body model (`BODY_JOINTS`, then any `BODY_EXTRAS`).
    Body,
    /// The 33 BlazePose / MediaPipe Pose landmarks.
    MediaPipe33,
    /// OpenPose BODY_25.
    OpenPose25,
    /// OpenPose COCO-18 (BODY_25 without the mid-hip and feet).
    OpenPose18,
    /// COCO-17 keypoints.
    Coco17,
    /// Names given by the caller (a dict, or a mocap skeleton's projection).
    Named,
}

impl KeypointFormat {
    /// The name used in files and in Python (`"body"`, `"mediapipe33"`, ...).
    pub fn name(&self) -> &'static str {
        match self {
            KeypointFormat::Body => "body",
            KeypointFormat::MediaPipe33 => "mediapipe33",
            KeypointFormat::OpenPose25 => "openpose25",
            KeypointFormat::OpenPose18 => "openpose18",
            KeypointFormat::Coco17 => "coco17",
            KeypointFormat::Named => "named",
        }
    }

    /// Parses a format name (also `"openpose"` = BODY_25, `"coco"`, `"mediapipe"`, `"blazepose"`).
    pub fn parse(name: &str) -> Option<Self> {
        Some(
            match name.to_ascii_lowercase().replace(['-', '_'], "").as_str() {
                "body" => KeypointFormat::Body,
                "mediapipe33" | "mediapipe" | "blazepose" => KeypointFormat::MediaPipe33,
                "openpose25" | "openpose" | "body25" => KeypointFormat::OpenPose25,
                "openpose18" | "coco18" => KeypointFormat::OpenPose18,
                "coco17" | "coco" => KeypointFormat::Coco17,
                "named" => KeypointFormat::Named,
                _ => return None,
            },
        )
    }

    /// The point names of a fixed layout (empty for `Named`; the core joints for `Body`).
    pub fn names(&self) -> &'static [&'static str] {
        match self {
            KeypointFormat::Body => &BODY_JOINTS,
            KeypointFormat::MediaPipe33 => &MEDIAPIPE33,
            KeypointFormat::OpenPose25 => &OPENPOSE25,
            KeypointFormat::OpenPose18 => &OPENPOSE18,
            KeypointFormat::Coco17 => &COCO17,
            KeypointFormat::Named => &[],
        }
    }
}

/// BlazePose / MediaPipe Pose landmark names, in model output order.
#[rustfmt::skip]
pub const MEDIAPIPE33: [&str; 33] = [
    "nose", "left_eye_inner", "left_eye", "left_eye_outer", "right_eye_inner", "right_eye",
    "right_eye_outer", "left_ear", "right_ear", "mouth_left", "mouth_right", "left_shoulder",
    "right_shoulder", "left_elbow", "right_elbow", "left_wrist", "right_wrist", "left_pinky",
    "right_pinky", "left_index", "right_index", "left_thumb", "right_thumb", "left_hip",
    "right_hip", "left_knee", "right_knee", "left_ankle", "right_ankle", "left_heel", "right_heel",
    "left_foot_index", "right_foot_index",
];

/// OpenPose BODY_25 names, in output order.
#[rustfmt::skip]
pub const OPENPOSE25: [&str; 25] = [
    "Nose", "Neck", "RShoulder", "RElbow", "RWrist", "LShoulder", "LElbow", "LWrist", "MidHip",
    "RHip", "RKnee", "RAnkle", "LHip", "LKnee", "LAnkle", "REye", "LEye", "REar", "LEar",
    "LBigToe", "LSmallToe", "LHeel", "RBigToe", "RSmallToe", "RHeel",
];

/// OpenPose COCO-18 names, in output order.
#[rustfmt::skip]
pub const OPENPOSE18: [&str; 18] = [
    "Nose", "Neck", "RShoulder", "RElbow", "RWrist", "LShoulder", "LElbow", "LWrist", "RHip",
    "RKnee", "RAnkle", "LHip", "LKnee", "LAnkle", "REye", "LEye", "REar", "LEar",
];

/// COCO-17 keypoint names, in annotation order.
#[rustfmt::skip]
pub const COCO17: [&str; 17] = [
    "nose", "left_eye", "right_eye", "left_ear", "right_ear", "left_shoulder", "right_shoulder",
    "left_elbow", "right_elbow", "left_wrist", "right_wrist", "left_hip", "right_hip", "left_knee",
    "right_knee", "left_ankle", "right_ankle",
];

/// Named 2D points of one person in one image (pixels, y down) with scores in 0..1.
///
/// A point that is missing has score 0 and NaN coordinates.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Keypoints {
    /// Point names.
    pub names: Vec<String>,
    /// (x, y) per point, pixels with y down.
    pub xy: Vec<[f64; 2]>,
    /// Confidence per point in 0..1 (BlazePose: sigmoid of the visibility logit).
    pub scores: Vec<f64>,
    /// The layout the points came in.
    pub format: KeypointFormat,
    /// The frame index in a sequence, when known.
    pub frame: Option<usize>,
    /// Image size (width, height) in pixels, when known.
    pub image_size: Option<(u32, u32)>,
    /// Relative depth per point (BlazePose: same scale as x, smaller is nearer), when known.
    pub z: Option<Vec<f64>>,
    /// Probability that each point lies inside the image (BlazePose presence), when known.
    pub presence: Option<Vec<f64>>,
    /// Probability that a person is in the crop (BlazePose `Identity_1`), when known.
    pub person_score: Option<f64>,
}

impl Keypoints {
    /// Points with names, coordinates and scores of one layout; other fields empty.
    pub fn new(
        names: Vec<String>,
        xy: Vec<[f64; 2]>,
        scores: Vec<f64>,
        format: KeypointFormat,
    ) -> Self {
        assert_eq!(names.len(), xy.len(), "one xy per name");
        assert_eq!(names.len(), scores.len(), "one score per name");
        Keypoints {
            names,
            xy,
            scores,
            format,
            frame: None,
            image_size: None,
            z: None,
            presence: None,
            person_score: None,
        }
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.names.len()
    }

    /// True when there are no points.
    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }

    /// Index of the point with this exact name.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// The position of a named point if it is present (score > 0 and finite).
    pub fn get(&self, name: &str) -> Option<[f64; 2]> {
        let i = self.index_of(name)?;
        self.valid(i).then_some(self.xy[i])
    }

    /// True when point `i` is present: score > 0 and finite coordinates.
    pub fn valid(&self, i: usize) -> bool {
        self.scores[i] > 0.0 && self.xy[i][0].is_finite() && self.xy[i][1].is_finite()
    }

    /// The same pose on the 10-part body model: the 15 `BODY_JOINTS` in order (missing ones
    /// with score 0 and NaN), then every `BODY_EXTRAS` joint the source has. A midpoint joint
    /// takes the lower score of its two points. `overrides` maps body names to source names.
    pub fn body_with(&self, overrides: &HashMap<String, String>) -> Keypoints {
        if self.format == KeypointFormat::Body && overrides.is_empty() {
            return self.clone();
        }
        let map = map_names(&self.names, overrides);
        let mut names = Vec::new();
        let mut xy = Vec::new();
        let mut scores = Vec::new();
        let mut z = self.z.as_ref().map(|_| Vec::new());
        let mut presence = self.presence.as_ref().map(|_| Vec::new());
        for (k, joint) in BODY_JOINTS.iter().chain(BODY_EXTRAS.iter()).enumerate() {
            let extra = k >= BODY_JOINTS.len();
            let src = map[k];
            if extra && src.is_none() {
                continue;
            }
            names.push(joint.to_string());
            let (p, s) = match src {
                None => ([f64::NAN; 2], 0.0),
                Some(JointSource::Point(i)) => (self.xy[i], self.scores[i]),
                Some(JointSource::Mean(a, b)) => (
                    [
                        0.5 * (self.xy[a][0] + self.xy[b][0]),
                        0.5 * (self.xy[a][1] + self.xy[b][1]),
                    ],
                    self.scores[a].min(self.scores[b]),
                ),
            };
            let average = |v: &[f64]| -> f64 {
                match src {
                    None => f64::NAN,
                    Some(js) => {
                        let idx = js.indices();
                        idx.iter().map(|&i| v[i]).sum::<f64>() / idx.len() as f64
                    }
                }
            };
            if let (Some(out), Some(v)) = (z.as_mut(), self.z.as_ref()) {
                out.push(average(v));
            }
            if let (Some(out), Some(v)) = (presence.as_mut(), self.presence.as_ref()) {
                out.push(average(v));
            }
            let s = if p[0].is_finite() && p[1].is_finite() {
                s
            } else {
                0.0
            };
            xy.push(p);
            scores.push(s);
        }
        Keypoints {
            names,
            xy,
            scores,
            format: KeypointFormat::Body,
            frame: self.frame,
            image_size: self.image_size,
            z,
            presence,
            person_score: self.person_score,
        }
    }

    /// The same pose on the 10-part body model with automatic name mapping.
    pub fn body(&self) -> Keypoints {
        self.body_with(&HashMap::new())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coco_to_body() {
        let names: Vec<String> = COCO17.iter().map(|s| s.to_string()).collect();
        let xy: Vec<[f64; 2]> = (0..17).map(|i| [i as f64, 2.0 * i as f64]).collect();
        let mut scores = vec![1.0; 17];
        scores[4] = 0.5;
        let kp = Keypoints::new(names, xy, scores, KeypointFormat::Coco17);
        let b = kp.body();
        assert_eq!(&b.names[..15], &BODY_JOINTS.map(String::from));
        // head = ears (3, 4) midpoint, lower score
        assert_eq!(b.get("head").unwrap(), [3.5, 7.0]);
        assert_eq!(b.scores[0], 0.5);
        assert_eq!(b.get("neck").unwrap(), [5.5, 11.0]);
        assert_eq!(b.get("pelvis").unwrap(), [11.5, 23.0]);
        assert_eq!(b.get("right_ankle").unwrap(), [16.0, 32.0]);
        assert!(b.index_of("nose").is_some());
        assert!(b.index_of("left_toe").is_none());
    }
}
