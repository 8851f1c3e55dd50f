//! DeepMimic motion clips (pybullet's `data/motions/humanoid3d_*.txt`) with the skeleton
//! taken from the humanoid's URDF (`pybullet_data/humanoid/humanoid.urdf`).
//!
//! A clip is JSON with `Loop` and `Frames`; each humanoid frame holds 44 numbers:
//! duration, root position (3), root rotation (w x y z), then chest, neck (quaternions),
//! right hip (quaternion), right knee (angle), right ankle, right shoulder (quaternions),
//! right elbow (angle), and the left hip, knee, ankle, shoulder, elbow alike. Y is up, units
//! are metres, quaternions are local to the parent and are normalised here (some clips hold
//! norms of 0.85-1.09). Bone offsets are the URDF joint origins x 0.25 (pybullet loads the
//! URDF with `globalScaling=0.25`); knees and elbows turn about their URDF axis. Like the
//! pybullet reader, the motion plays every frame at the duration of frame 0.
//!
//! The skeleton follows the URDF tree (children in file order): `root` with six channels,
//! then the twelve movable joints with `Zrotation Yrotation Xrotation`; fixed leaf joints
//! (the wrists) become End Sites of their parent, and a movable leaf joint gets an End Site
//! at its link's collision centre (head sphere, foot box). Fixed joints from the base link
//! fold into the root, which takes the last folded joint's name.
// Readers of user files and the walk code: no unwrap, expect or panic (issue 18's audit).
#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)
)]

use std::path::Path;

use glam::{DQuat, DVec3};
use serde::Deserialize;

use super::channel::Channel;
use super::clip::Motion;
use super::error::MotionError;
use super::skeleton::{Joint, Skeleton};
use super::urdf::{parse_urdf, JointKind, Urdf};

/// The scale pybullet applies when it loads the DeepMimic humanoid URDF.
pub const DEEPMIMIC_URDF_SCALE: f64 = 0.25;

/// How one joint is stored in a frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Dof {
    /// A quaternion, w x y z (spherical joint).
    Quat,
    /// One angle in radians about the URDF axis (revolute joint).
    Angle,
}

impl Dof {
    fn width(self) -> usize {
        match self {
            Dof::Quat => 4,
            Dof::Angle => 1,
        }
    }
}

/// The joints of a humanoid frame after duration, root position and root rotation.
const LAYOUT: [(&str, Dof); 12] = [
    ("chest", Dof::Quat),
    ("neck", Dof::Quat),
    ("right_hip", Dof::Quat),
    ("right_knee", Dof::Angle),
    ("right_ankle", Dof::Quat),
    ("right_shoulder", Dof::Quat),
    ("right_elbow", Dof::Angle),
    ("left_hip", Dof::Quat),
    ("left_knee", Dof::Angle),
    ("left_ankle", Dof::Quat),
    ("left_shoulder", Dof::Quat),
    ("left_elbow", Dof::Angle),
];

/// Numbers in one humanoid frame: duration, root position (3), root rotation (4), joints.
const FRAME_WIDTH: usize = 8 + 8 * 4 + 4;

/// Reads a DeepMimic humanoid clip with the skeleton from `urdf_path` (`humanoid.urdf`).
pub fn read_deepmimic(motion_path: &Path, urdf_path: &Path) -> Result<Motion, MotionError> {
    let read = |path: &Path| {
        crate::files::read(path, crate::files::DEEPMIMIC).map_err(|source| MotionError::Io {
            path: path.to_path_buf(),
            source,
        })
    };
    let json = read(motion_path)?;
    let urdf_bytes = read(urdf_path)?;
    let urdf_file = urdf_path.display().to_string();
    let urdf_text = std::str::from_utf8(&urdf_bytes).map_err(|e| {
        let line = urdf_bytes[..e.valid_up_to()]
            .iter()
            .filter(|&&b| b == b'\n')
            .count()
            + 1;
        MotionError::Invalid(format!("{urdf_file}:{line}: not text (invalid UTF-8)"))
    })?;
    parse_deepmimic(
        &json,
        urdf_text,
        &motion_path.display().to_string(),
        &urdf_file,
    )
}

/// Parses a DeepMimic humanoid clip (JSON bytes) against the URDF text of its skeleton;
/// `motion_file` and `urdf_file` name the sources in error messages, and the motion is
/// named after `motion_file`'s stem.
pub fn parse_deepmimic(
    json: &[u8],
    urdf_text: &str,
    motion_file: &str,
    urdf_file: &str,
) -> Result<Motion, MotionError> {
    let frames = parse_frames(json, motion_file)?;
    let urdf = parse_urdf(urdf_text, urdf_file)?;
    let built = build_skeleton(&urdf, urdf_file)?;
    let skeleton = Skeleton::new(built.joints)
        .map_err(|e| MotionError::Invalid(format!("{urdf_file}: {e}")))?;

    // Where each layout entry lands in the skeleton, checked against the URDF joint types.
    let mut slots: Vec<(usize, Dof, DVec3)> = Vec::with_capacity(LAYOUT.len());
    for (name, dof) in LAYOUT {
        let Some(index) = skeleton.index_of(name) else {
            return Err(MotionError::Invalid(format!(
                "{urdf_file}: not the DeepMimic humanoid: no movable joint '{name}'"
            )));
        };
        let (kind, axis) = built.kinds[index];
        let fits = match dof {
            Dof::Quat => kind == JointKind::Spherical,
            Dof::Angle => matches!(kind, JointKind::Revolute | JointKind::Continuous),
        };
        if !fits {
            return Err(MotionError::Invalid(format!(
                "{urdf_file}: not the DeepMimic humanoid: joint '{name}' is {kind:?}, \
                 expected {}",
                if dof == Dof::Quat {
                    "spherical"
                } else {
                    "revolute"
                }
            )));
        }
        slots.push((index, dof, axis));
    }
    if skeleton.len() != LAYOUT.len() + 1 {
        let extra: Vec<&str> = skeleton.joints()[1..]
            .iter()
            .map(|j| j.name.as_str())
            .filter(|n| !LAYOUT.iter().any(|(l, _)| l == n))
            .collect();
        return Err(MotionError::Invalid(format!(
            "{urdf_file}: not the DeepMimic humanoid: unexpected movable joints {}",
            extra.join(", ")
        )));
    }

    let duration = frames[0][0];
    if duration <= 0.0 {
        return Err(MotionError::Invalid(format!(
            "{motion_file}: frame 0 has duration {duration}; the frame rate is 1 / Frames[0][0], \
             so it must be positive"
        )));
    }
    let n = skeleton.len();
    let mut translations = Vec::with_capacity(frames.len() * n);
    let mut rotations = Vec::with_capacity(frames.len() * n);
    let offsets: Vec<DVec3> = skeleton.joints().iter().map(|j| j.offset).collect();
    let quat = |v: &[f64], f: usize, what: &str| -> Result<DQuat, MotionError> {
        let q = DQuat::from_xyzw(v[1], v[2], v[3], v[0]);
        let norm = q.length();
        if norm < 1e-6 {
            return Err(MotionError::Invalid(format!(
                "{motion_file}: frame {f}: the {what} quaternion has length {norm}"
            )));
        }
        Ok(q / norm)
    };
    for (f, frame) in frames.iter().enumerate() {
        let mut t = offsets.clone();
        let mut r = vec![DQuat::IDENTITY; n];
        let root_rot = quat(&frame[4..8], f, "root")?;
        t[0] = DVec3::new(frame[1], frame[2], frame[3]) + root_rot * built.root_offset;
        r[0] = root_rot;
        let mut k = 8;
        for (&(index, dof, axis), (name, _)) in slots.iter().zip(LAYOUT) {
            r[index] = match dof {
                Dof::Quat => quat(&frame[k..k + 4], f, name)?,
                Dof::Angle => DQuat::from_axis_angle(axis, frame[k]),
            };
            k += dof.width();
        }
        translations.extend(t);
        rotations.extend(r);
    }
    let name = Path::new(motion_file).file_stem().map_or_else(
        || motion_file.to_string(),
        |s| s.to_string_lossy().into_owned(),
    );
    let mut motion = Motion::new(name, skeleton, 1.0 / duration, translations, rotations)
        .map_err(|e| MotionError::Invalid(format!("{motion_file}: {e}")))?;
    if let Some(w) = duration_warning(&frames, motion_file) {
        motion.warnings.push(w);
    }
    Ok(motion)
}

#[derive(Deserialize)]
struct Clip {
    #[serde(rename = "Frames")]
    frames: Vec<Vec<f64>>,
}

/// The frames of the clip, each checked to be 44 finite numbers.
fn parse_frames(json: &[u8], file: &str) -> Result<Vec<Vec<f64>>, MotionError> {
    let json = json.strip_prefix("\u{feff}".as_bytes()).unwrap_or(json);
    let end = json
        .iter()
        .rposition(|&b| b != 0 && !b.is_ascii_whitespace())
        .map_or(0, |i| i + 1);
    let clip: Clip = serde_json::from_slice(&json[..end]).map_err(|e| {
        let text = e.to_string();
        let message = text
            .rsplit_once(" at line ")
            .map_or(text.as_str(), |(m, _)| m);
        MotionError::Invalid(format!(
            "{file}:{}:{}: not a DeepMimic motion (JSON with \"Frames\"): {message}",
            e.line(),
            e.column()
        ))
    })?;
    if clip.frames.is_empty() {
        return Err(MotionError::Invalid(format!(
            "{file}: \"Frames\" holds no frames"
        )));
    }
    for (f, frame) in clip.frames.iter().enumerate() {
        if frame.len() != FRAME_WIDTH {
            let what = if f == 0 { "not a humanoid clip: " } else { "" };
            return Err(MotionError::Invalid(format!(
                "{file}: {what}frame {f} has {} numbers, expected {FRAME_WIDTH}",
                frame.len()
            )));
        }
        if let Some(i) = frame.iter().position(|v| !v.is_finite()) {
            return Err(MotionError::Invalid(format!(
                "{file}: frame {f}, number {i} is not finite ({})",
                frame[i]
            )));
        }
    }
    Ok(clip.frames)
}

/// A note when key frames last other than frame 0's duration (the last frame's 0 aside).
fn duration_warning(frames: &[Vec<f64>], file: &str) -> Option<String> {
    let d0 = frames[0][0];
    let last = frames.len() - 1;
    let odd: Vec<usize> = frames
        .iter()
        .enumerate()
        .filter(|&(f, fr)| !(f == last && fr[0] == 0.0) && (fr[0] - d0).abs() > 1e-6 + 1e-3 * d0)
        .map(|(f, _)| f)
        .collect();
    let &first = odd.first()?;
    Some(format!(
        "{file}: {} frame(s) last other than frame 0's {d0} s (first: frame {first}, {} s); \
         every frame plays at 1 / {d0} fps, as in pybullet's reader",
        odd.len(),
        frames[first][0]
    ))
}

/// The skeleton read off the URDF, with each joint's URDF kind and axis.
struct Built {
    joints: Vec<Joint>,
    /// (kind, unit axis) per skeleton joint; the root's entry is (Floating, X).
    kinds: Vec<(JointKind, DVec3)>,
    /// Offset of the root from the base frame (fixed joints folded into the root), scaled.
    root_offset: DVec3,
}

fn build_skeleton(urdf: &Urdf, file: &str) -> Result<Built, MotionError> {
    let err =
        |line: usize, message: String| MotionError::Invalid(format!("{file}:{line}: {message}"));
    let mut link = urdf.root_link(file)?;
    let mut name = link.to_string();
    let mut root_offset = DVec3::ZERO;
    // Fold a chain of fixed joints hanging alone from the base into the root.
    loop {
        let children: Vec<_> = urdf.child_joints(link).collect();
        match children.as_slice() {
            [only]
                if only.kind == JointKind::Fixed
                    && urdf.child_joints(&only.child).next().is_some() =>
            {
                if only.rpy != DVec3::ZERO {
                    return Err(err(only.line, format!("joint '{}' has a fixed rotation (rpy); a BVH-style skeleton cannot hold it", only.name)));
                }
                root_offset += only.xyz * DEEPMIMIC_URDF_SCALE;
                name = only.name.clone();
                link = &only.child;
            }
            _ => break,
        }
    }
    let mut built = Built {
        joints: vec![Joint {
            name,
            parent: None,
            offset: DVec3::ZERO,
            channels: Channel::ROOT_LAYOUT.to_vec(),
            end_sites: Vec::new(),
        }],
        kinds: vec![(JointKind::Floating, DVec3::X)],
        root_offset,
    };
    add_children(urdf, file, link, 0, DVec3::ZERO, &mut built, 0)?;
    Ok(built)
}

/// Adds the joints below `link` (whose frame sits at `extra` in skeleton joint `parent`).
fn add_children(
    urdf: &Urdf,
    file: &str,
    link: &str,
    parent: usize,
    extra: DVec3,
    built: &mut Built,
    depth: usize,
) -> Result<(), MotionError> {
    let err =
        |line: usize, message: String| MotionError::Invalid(format!("{file}:{line}: {message}"));
    if depth > urdf.joints.len() {
        return Err(MotionError::Invalid(format!(
            "{file}: the URDF joints form a cycle"
        )));
    }
    for j in urdf.child_joints(link) {
        if j.rpy != DVec3::ZERO {
            return Err(err(
                j.line,
                format!(
                    "joint '{}' has a fixed rotation (rpy); a BVH-style skeleton cannot hold it",
                    j.name
                ),
            ));
        }
        let offset = extra + j.xyz * DEEPMIMIC_URDF_SCALE;
        let leaf = urdf.child_joints(&j.child).next().is_none();
        match j.kind {
            JointKind::Fixed if leaf => built.joints[parent].end_sites.push(offset),
            JointKind::Fixed => {
                add_children(urdf, file, &j.child, parent, offset, built, depth + 1)?
            }
            JointKind::Spherical | JointKind::Revolute | JointKind::Continuous => {
                let axis = j
                    .axis
                    .try_normalize()
                    .ok_or_else(|| err(j.line, format!("joint '{}' has a zero axis", j.name)))?;
                let index = built.joints.len();
                built.joints.push(Joint {
                    name: j.name.clone(),
                    parent: Some(parent),
                    offset,
                    channels: Channel::ZYX_ROTATION.to_vec(),
                    end_sites: Vec::new(),
                });
                built.kinds.push((j.kind, axis));
                add_children(urdf, file, &j.child, index, DVec3::ZERO, built, depth + 1)?;
                let has_children = built.joints[index + 1..]
                    .iter()
                    .any(|c| c.parent == Some(index));
                if !has_children && built.joints[index].end_sites.is_empty() {
                    if let Some(centre) = urdf
                        .link(&j.child)
                        .and_then(|l| l.collision_origins.first())
                    {
                        built.joints[index]
                            .end_sites
                            .push(*centre * DEEPMIMIC_URDF_SCALE);
                    }
                }
            }
            other => {
                return Err(err(j.line, format!("joint '{}' is {other:?}; only fixed, spherical and revolute joints are supported", j.name)));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn urdf() -> String {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let path = std::env::var_os("AUGMG_DATA")
            .map(std::path::PathBuf::from)
            .unwrap_or_else(|| dir.join("../../../shared/data"))
            .join("mocap/deepmimic/humanoid.urdf");
        String::from_utf8(std::fs::read(path).expect("shared humanoid.urdf")).unwrap()
    }

    fn frame() -> Vec<f64> {
        let mut v = vec![0.0; FRAME_WIDTH];
        v[0] = 0.5;
        v[2] = 1.0;
        for k in [4, 8, 12, 16, 21, 25, 30, 35, 39] {
            v[k] = 1.0;
        }
        v
    }

    fn clip(frames: &[Vec<f64>]) -> String {
        serde_json::json!({"Loop": "wrap", "Frames": frames}).to_string()
    }

    #[test]
    fn identity_pose_is_the_rest_pose_at_the_root_position() {
        let m = parse_deepmimic(clip(&[frame()]).as_bytes(), &urdf(), "c.txt", "h.urdf").unwrap();
        assert_eq!(m.fps(), 2.0);
        assert_eq!(m.joint_count(), 13);
        let world = m.world_positions();
        let rest = m.skeleton().rest_positions();
        for (w, r) in world.iter().zip(rest) {
            assert!((*w - (r + DVec3::Y)).length() < 1e-12);
        }
    }

    #[test]
    fn knee_angle_turns_about_z() {
        let mut f = frame();
        f[20] = -std::f64::consts::FRAC_PI_2;
        let m = parse_deepmimic(clip(&[f]).as_bytes(), &urdf(), "c.txt", "h.urdf").unwrap();
        let s = m.skeleton();
        let (knee, ankle) = (
            s.index_of("right_knee").unwrap(),
            s.index_of("right_ankle").unwrap(),
        );
        let p = m.world_positions();
        let shin = p[ankle] - p[knee];
        // The shin (rest -Y) turned by -90 degrees about Z points along -X.
        assert!((shin.normalize() - DVec3::NEG_X).length() < 1e-12, "{shin}");
    }

    #[test]
    fn errors_name_file_and_frame_or_line() {
        let u = urdf();
        let short = clip(&[frame(), vec![0.5; 20]]);
        let e = parse_deepmimic(short.as_bytes(), &u, "c.txt", "h.urdf")
            .unwrap_err()
            .to_string();
        assert_eq!(e, "c.txt: frame 1 has 20 numbers, expected 44");
        let laikago = clip(&[vec![0.5; 20]]);
        let e = parse_deepmimic(laikago.as_bytes(), &u, "l.txt", "h.urdf")
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "l.txt: not a humanoid clip: frame 0 has 20 numbers, expected 44"
        );
        let e = parse_deepmimic(b"{\n\"Frames\": [\n[1, 2,", &u, "t.txt", "h.urdf")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("t.txt:3:"), "{e}");
        let e = parse_deepmimic(b"{\"Frames\": []}", &u, "e.txt", "h.urdf")
            .unwrap_err()
            .to_string();
        assert!(e.contains("e.txt") && e.contains("no frames"), "{e}");
        let e = parse_deepmimic(b"{\"Frames\": [[1e999]]}", &u, "n.txt", "h.urdf")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("n.txt:1:"), "{e}");
        let mut zero = frame();
        zero[0] = 0.0;
        let e = parse_deepmimic(clip(&[zero]).as_bytes(), &u, "z.txt", "h.urdf")
            .unwrap_err()
            .to_string();
        assert!(e.contains("z.txt") && e.contains("duration"), "{e}");
        let mut degenerate = frame();
        degenerate[12] = 0.0;
        let e = parse_deepmimic(
            clip(&[frame(), degenerate]).as_bytes(),
            &u,
            "q.txt",
            "h.urdf",
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("q.txt: frame 1: the neck quaternion"), "{e}");
    }

    #[test]
    fn odd_durations_warn() {
        let mut f = frame();
        f[0] = 1.0;
        let m = parse_deepmimic(
            clip(&[frame(), f, frame()]).as_bytes(),
            &urdf(),
            "c.txt",
            "h.urdf",
        )
        .unwrap();
        assert_eq!(m.warnings.len(), 1);
        assert!(m.warnings[0].contains("frame 1"), "{:?}", m.warnings);
        let mut last = frame();
        last[0] = 0.0;
        let m = parse_deepmimic(
            clip(&[frame(), last]).as_bytes(),
            &urdf(),
            "c.txt",
            "h.urdf",
        )
        .unwrap();
        assert!(m.warnings.is_empty());
    }

    #[test]
    fn a_urdf_without_the_humanoid_joints_is_rejected() {
        let u = urdf().replace(
            "name=\"neck\" type=\"spherical\"",
            "name=\"neck\" type=\"revolute\"",
        );
        let e = parse_deepmimic(clip(&[frame()]).as_bytes(), &u, "c.txt", "h.urdf")
            .unwrap_err()
            .to_string();
        assert!(e.contains("h.urdf") && e.contains("'neck'"), "{e}");
    }
}
