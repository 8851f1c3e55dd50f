//! The thesis's 10-part body model (§5.2.2, Figure 12) and the mapping of named joints onto it.
//!
//! Parts: head, torso, left/right upper arm, left/right lower arm, left/right upper leg,
//! left/right lower leg. Their end points are the 15 body joints below. Two joints are defined
//! the same way for every source, so that 2D detectors and mocap skeletons agree: `neck` is the
//! midpoint of the shoulders and `pelvis` the midpoint of the hips. `head` is the head centre: a
//! skeleton's head joint (halfway to its end site when it has one), else the midpoint of the
//! ears, else the nose. Optional extra joints (nose, eyes, ears, heels, toes) serve the
//! viewpoint rules when a source has them.
//!
//! Names are matched after normalisation (lower case, letters and digits only, a namespace
//! such as `mixamorig:` and the prefixes `ccbase`/`bip01` dropped) against per-joint alias
//! lists in priority order, with the side written as a prefix (`left`, `l`) or a suffix
//! (`upperarml`). This covers OpenPose, COCO, MediaPipe, CMU, DeepMimic, iClone CC, Mixamo,
//! Biped and Rigify names; a caller can override any joint.

use std::collections::HashMap;

/// The 15 joints of the body model, in this fixed order.
#[rustfmt::skip]
pub const BODY_JOINTS: [&str; 15] = [
    "head", "neck", "pelvis", "left_shoulder", "right_shoulder", "left_elbow", "right_elbow",
    "left_wrist", "right_wrist", "left_hip", "right_hip", "left_knee", "right_knee", "left_ankle",
    "right_ankle",
];

/// Optional extra joints, used by the viewpoint rules when a source has them.
#[rustfmt::skip]
pub const BODY_EXTRAS: [&str; 9] = [
    "nose", "left_eye", "right_eye", "left_ear", "right_ear", "left_heel", "right_heel",
    "left_toe", "right_toe",
];

/// The 10 parts as (name, proximal joint, distal joint).
pub const BODY_PARTS: [(&str, &str, &str); 10] = [
    ("head", "neck", "head"),
    ("torso", "pelvis", "neck"),
    ("left_upper_arm", "left_shoulder", "left_elbow"),
    ("right_upper_arm", "right_shoulder", "right_elbow"),
    ("left_lower_arm", "left_elbow", "left_wrist"),
    ("right_lower_arm", "right_elbow", "right_wrist"),
    ("left_upper_leg", "left_hip", "left_knee"),
    ("right_upper_leg", "right_hip", "right_knee"),
    ("left_lower_leg", "left_knee", "left_ankle"),
    ("right_lower_leg", "right_knee", "right_ankle"),
];

/// Index of a body joint (core or extra) in `BODY_JOINTS ++ BODY_EXTRAS`.
pub fn body_index(name: &str) -> Option<usize> {
    BODY_JOINTS
        .iter()
        .chain(BODY_EXTRAS.iter())
        .position(|n| *n == name)
}

/// Where a body joint comes from among a source's points.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointSource {
    /// One source point.
    Point(usize),
    /// The midpoint of two source points.
    Mean(usize, usize),
}

impl JointSource {
    /// The source points this joint reads.
    pub fn indices(&self) -> Vec<usize> {
        match *self {
            JointSource::Point(i) => vec![i],
            JointSource::Mean(a, b) => vec![a, b],
        }
    }
}

/// For every joint of `BODY_JOINTS ++ BODY_EXTRAS`, its source (or `None`).
pub type BodyMap = Vec<Option<JointSource>>;

/// The canonical form of a joint name used for matching (see the module notes).
pub fn normalize_name(name: &str) -> String {
    let tail = name.rsplit([':', '|']).next().unwrap_or(name);
    let mut s: String = tail
        .chars()
        .filter(|c| c.is_ascii_alphanumeric())
        .map(|c| c.to_ascii_lowercase())
        .collect();
    for prefix in ["ccbase", "bip01", "bip001", "mixamorig", "def"] {
        if s.len() > prefix.len() && s.starts_with(prefix) {
            s = s[prefix.len()..].to_string();
            break;
        }
    }
    s
}

/// Side-free stems for each sided joint, in priority order. The shoulder prefers `arm` and
/// `upperarm` (CMU and Mixamo call the clavicle `LeftShoulder` and the shoulder `LeftArm`),
/// the elbow `elbow`/`forearm`, the knee `knee`/`leg`/`calf`/`shin`, the toe `toe`/`ball` (game rigs' `ball_l`).
fn sided_stems(joint: &str) -> &'static [&'static str] {
    match joint {
        "shoulder" => &["arm", "upperarm", "shoulder"],
        "elbow" => &["elbow", "forearm", "lowerarm"],
        "wrist" => &["wrist", "hand"],
        "hip" => &["hip", "upleg", "thigh", "upperleg"],
        "knee" => &["knee", "leg", "calf", "shin", "lowerleg"],
        "ankle" => &["ankle", "foot"],
        "toe" => &[
            "toe",
            "toes",
            "toebase",
            "bigtoe",
            "footindex",
            "toe0",
            "toetip",
            "ball",
        ],
        "heel" => &["heel"],
        "eye" => &["eye"],
        "ear" => &["ear"],
        _ => &[],
    }
}

/// Normalised aliases of a body joint name, best first.
pub fn aliases(joint: &str) -> Vec<String> {
    if let Some((side, stem)) = joint.split_once('_') {
        let (long, short) = match side {
            "left" => ("left", "l"),
            "right" => ("right", "r"),
            _ => return vec![normalize_name(joint)],
        };
        let mut out = Vec::new();
        for s in sided_stems(stem) {
            out.push(format!("{long}{s}"));
            out.push(format!("{short}{s}"));
            out.push(format!("{s}{long}"));
            out.push(format!("{s}{short}"));
        }
        out
    } else {
        match joint {
            // Rigify and Blender's metarig call the head `spine.006`.
            "head" => vec!["head".into(), "spine006".into()],
            "nose" => vec!["nose".into()],
            "neck" => vec!["neck".into()],
            "pelvis" => vec!["pelvis".into(), "midhip".into()],
            other => vec![normalize_name(other)],
        }
    }
}

/// Finds the first alias of `joint` among normalised source names.
fn find(joint: &str, index: &HashMap<String, usize>) -> Option<usize> {
    aliases(joint).iter().find_map(|a| index.get(a).copied())
}

/// Maps source point names onto the body model.
///
/// `overrides` maps body joint names to source names and wins over the aliases. `head` is the
/// override or a point named like a head, else the ears' midpoint, else the nose; `neck` and
/// `pelvis` are the shoulders' and hips' midpoints unless overridden.
pub fn map_names(names: &[String], overrides: &HashMap<String, String>) -> BodyMap {
    let mut index: HashMap<String, usize> = HashMap::new();
    for (i, n) in names.iter().enumerate() {
        index.entry(normalize_name(n)).or_insert(i);
    }
    let exact: HashMap<&str, usize> = names
        .iter()
        .enumerate()
        .map(|(i, n)| (n.as_str(), i))
        .collect();
    let total = BODY_JOINTS.len() + BODY_EXTRAS.len();
    let mut map: BodyMap = vec![None; total];
    let over = |joint: &str| -> Option<usize> {
        let src = overrides.get(joint)?;
        exact
            .get(src.as_str())
            .copied()
            .or_else(|| index.get(&normalize_name(src)).copied())
    };
    for (k, joint) in BODY_JOINTS.iter().chain(BODY_EXTRAS.iter()).enumerate() {
        if let Some(i) = over(joint) {
            map[k] = Some(JointSource::Point(i));
            continue;
        }
        if matches!(*joint, "head" | "neck" | "pelvis") {
            continue;
        }
        map[k] = find(joint, &index).map(JointSource::Point);
    }
    let get = |m: &BodyMap, name: &str| -> Option<usize> {
        match m[body_index(name).expect("body joint")] {
            Some(JointSource::Point(i)) => Some(i),
            _ => None,
        }
    };
    let pair = |m: &BodyMap, a: &str, b: &str| -> Option<JointSource> {
        Some(JointSource::Mean(get(m, a)?, get(m, b)?))
    };
    let head = body_index("head").expect("head");
    if map[head].is_none() {
        map[head] = find("head", &index)
            .map(JointSource::Point)
            .or_else(|| pair(&map, "left_ear", "right_ear"))
            .or_else(|| get(&map, "nose").map(JointSource::Point));
    }
    let neck = body_index("neck").expect("neck");
    if map[neck].is_none() {
        map[neck] = pair(&map, "left_shoulder", "right_shoulder");
    }
    let pelvis = body_index("pelvis").expect("pelvis");
    if map[pelvis].is_none() {
        map[pelvis] = pair(&map, "left_hip", "right_hip");
    }
    map
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(list: &[&str]) -> Vec<String> {
        list.iter().map(|s| s.to_string()).collect()
    }

    fn source_name(map: &BodyMap, names: &[String], joint: &str) -> Option<String> {
        match map[body_index(joint).unwrap()]? {
            JointSource::Point(i) => Some(names[i].clone()),
            JointSource::Mean(a, b) => Some(format!("{}+{}", names[a], names[b])),
        }
    }

    #[test]
    fn rigify_head_is_spine_006() {
        let n = names(&[
            "DEF-spine",
            "DEF-spine.005",
            "DEF-spine.006",
            "ORG-spine.006",
        ]);
        let m = map_names(&n, &HashMap::new());
        assert_eq!(source_name(&m, &n, "head").unwrap(), "DEF-spine.006");
    }

    #[test]
    fn cmu_shoulder_is_the_arm_joint() {
        let n = names(&[
            "Hips",
            "LeftUpLeg",
            "LeftLeg",
            "LeftFoot",
            "LeftToeBase",
            "LeftShoulder",
            "LeftArm",
            "LeftForeArm",
            "LeftHand",
            "Head",
        ]);
        let m = map_names(&n, &HashMap::new());
        assert_eq!(source_name(&m, &n, "left_shoulder").unwrap(), "LeftArm");
        assert_eq!(source_name(&m, &n, "left_elbow").unwrap(), "LeftForeArm");
        assert_eq!(source_name(&m, &n, "left_wrist").unwrap(), "LeftHand");
        assert_eq!(source_name(&m, &n, "left_hip").unwrap(), "LeftUpLeg");
        assert_eq!(source_name(&m, &n, "left_knee").unwrap(), "LeftLeg");
        assert_eq!(source_name(&m, &n, "left_ankle").unwrap(), "LeftFoot");
        assert_eq!(source_name(&m, &n, "left_toe").unwrap(), "LeftToeBase");
        assert_eq!(source_name(&m, &n, "head").unwrap(), "Head");
    }

    #[test]
    fn prefixed_and_suffixed_names() {
        let n = names(&[
            "CC_Base_L_Upperarm",
            "CC_Base_L_Forearm",
            "mixamorig:RightArm",
            "thigh.L",
            "shin.L",
        ]);
        let m = map_names(&n, &HashMap::new());
        assert_eq!(
            source_name(&m, &n, "left_shoulder").unwrap(),
            "CC_Base_L_Upperarm"
        );
        assert_eq!(
            source_name(&m, &n, "left_elbow").unwrap(),
            "CC_Base_L_Forearm"
        );
        assert_eq!(
            source_name(&m, &n, "right_shoulder").unwrap(),
            "mixamorig:RightArm"
        );
        assert_eq!(source_name(&m, &n, "left_hip").unwrap(), "thigh.L");
        assert_eq!(source_name(&m, &n, "left_knee").unwrap(), "shin.L");
    }

    #[test]
    fn game_rig_names() {
        let n = names(&[
            "pelvis",
            "upperarm_l",
            "upperarm_twist_01_l",
            "lowerarm_l",
            "hand_l",
            "thigh_r",
            "calf_r",
            "foot_r",
            "ball_r",
        ]);
        let m = map_names(&n, &HashMap::new());
        let found = |j| source_name(&m, &n, j).unwrap();
        assert_eq!(found("left_shoulder"), "upperarm_l");
        assert_eq!(found("left_elbow"), "lowerarm_l");
        assert_eq!(found("left_wrist"), "hand_l");
        assert_eq!(found("right_hip"), "thigh_r");
        assert_eq!(found("right_knee"), "calf_r");
        assert_eq!(found("right_ankle"), "foot_r");
        assert_eq!(found("right_toe"), "ball_r");
    }

    #[test]
    fn derived_joints_and_overrides() {
        let n = names(&[
            "nose",
            "left_ear",
            "right_ear",
            "left_shoulder",
            "right_shoulder",
            "left_hip",
            "right_hip",
        ]);
        let m = map_names(&n, &HashMap::new());
        assert_eq!(source_name(&m, &n, "head").unwrap(), "left_ear+right_ear");
        assert_eq!(
            source_name(&m, &n, "neck").unwrap(),
            "left_shoulder+right_shoulder"
        );
        assert_eq!(source_name(&m, &n, "pelvis").unwrap(), "left_hip+right_hip");
        let over = HashMap::from([("head".to_string(), "nose".to_string())]);
        let m = map_names(&n, &over);
        assert_eq!(source_name(&m, &n, "head").unwrap(), "nose");
    }
}
