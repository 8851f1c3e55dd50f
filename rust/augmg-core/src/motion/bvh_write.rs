//! BVH writer. Joints are written depth-first (the order a reader returns). Keeps each joint's channel layout when it can hold the motion and widens
//! it (position channels, Z Y X rotation) when it cannot. Euler angles are kept
//! continuous over time (the nearer of the two equivalent triples, then unwrapped).

use std::fmt::Write as _;
use std::path::Path;

use glam::DQuat;

use super::channel::{can_represent_any, rotation_from_channels, rotation_to_channels, Channel};
use super::clip::Motion;
use super::error::MotionError;

const TOLERANCE: f64 = 1e-9;

/// Writes `motion` as a BVH file.
pub fn write_bvh(motion: &Motion, path: &Path) -> Result<(), MotionError> {
    std::fs::write(path, bvh_string(motion)).map_err(|source| MotionError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// The BVH text of `motion`.
pub fn bvh_string(motion: &Motion) -> String {
    let layout = Layout {
        order: depth_first(motion),
        channels: channel_layouts(motion),
    };
    let mut out = String::new();
    layout.write_hierarchy(motion, &mut out);
    layout.write_rows(motion, &mut out);
    out
}

/// How the text lists a motion: joints depth-first as (index, depth), and each joint's channels.
struct Layout {
    order: Vec<(usize, usize)>,
    channels: Vec<Vec<Channel>>,
}

/// The channels written for each joint.
fn channel_layouts(motion: &Motion) -> Vec<Vec<Channel>> {
    let n = motion.joint_count();
    let frames = motion.frame_count();
    motion
        .skeleton()
        .joints()
        .iter()
        .enumerate()
        .map(|(j, joint)| {
            let axes = joint.rotation_channels();
            let rotation_fits = can_represent_any(&axes)
                || (0..frames).all(|f| {
                    let q = motion.rotations()[f * n + j];
                    rotation_to_channels(&axes, q)
                        .map(|d| rotation_from_channels(&axes, &d).dot(q).abs() > 1.0 - TOLERANCE)
                        .unwrap_or(false)
                });
            let mut covered = [false; 3];
            for c in joint.channels.iter().filter(|c| !c.is_rotation()) {
                covered[c.axis()] = true;
            }
            let position_fits = (0..frames).all(|f| {
                let d = motion.translations()[f * n + j] - joint.offset;
                (0..3)
                    .all(|a| covered[a] || d[a].abs() <= TOLERANCE * (1.0 + joint.offset[a].abs()))
            });
            if rotation_fits && position_fits {
                return joint.channels.clone();
            }
            let mut layout: Vec<Channel> = if position_fits {
                joint
                    .channels
                    .iter()
                    .copied()
                    .filter(|c| !c.is_rotation())
                    .collect()
            } else {
                vec![Channel::Xposition, Channel::Yposition, Channel::Zposition]
            };
            if rotation_fits {
                layout.extend(axes);
            } else {
                layout.extend(Channel::ZYX_ROTATION);
            }
            layout
        })
        .collect()
}

/// Joint indices depth-first, children in index order: the order BVH text lists them.
fn depth_first(motion: &Motion) -> Vec<(usize, usize)> {
    let joints = motion.skeleton().joints();
    let mut children = vec![Vec::new(); joints.len()];
    for (j, joint) in joints.iter().enumerate() {
        if let Some(p) = joint.parent {
            children[p].push(j);
        }
    }
    let mut order = Vec::with_capacity(joints.len());
    let mut stack: Vec<(usize, usize)> = (0..joints.len())
        .rev()
        .filter(|&j| joints[j].parent.is_none())
        .map(|j| (j, 0))
        .collect();
    while let Some((j, depth)) = stack.pop() {
        order.push((j, depth));
        stack.extend(children[j].iter().rev().map(|&c| (c, depth + 1)));
    }
    order
}

impl Layout {
    /// The HIERARCHY section and the MOTION header.
    fn write_hierarchy(&self, motion: &Motion, out: &mut String) {
        let joints = motion.skeleton().joints();
        out.push_str("HIERARCHY\n");
        let close = |out: &mut String, depth: usize| {
            let _ = writeln!(out, "{}}}", "\t".repeat(depth));
        };
        let mut open: Vec<usize> = Vec::new(); // depths of joints not yet closed
        for &(j, depth) in &self.order {
            while open.last().is_some_and(|&d| d >= depth) {
                close(out, open.pop().expect("open joint"));
            }
            let pad = "\t".repeat(depth);
            let joint = &joints[j];
            let keyword = if joint.parent.is_none() {
                "ROOT"
            } else {
                "JOINT"
            };
            let o = joint.offset;
            let _ = writeln!(out, "{pad}{keyword} {}\n{pad}{{", joint.name);
            let _ = writeln!(out, "{pad}\tOFFSET {:.6} {:.6} {:.6}", o.x, o.y, o.z);
            let names: Vec<&str> = self.channels[j].iter().map(|c| c.name()).collect();
            if !names.is_empty() {
                let _ = writeln!(out, "{pad}\tCHANNELS {} {}", names.len(), names.join(" "));
            }
            for e in &joint.end_sites {
                let _ = writeln!(
                    out,
                    "{pad}\tEnd Site\n{pad}\t{{\n{pad}\t\tOFFSET {:.6} {:.6} {:.6}\n{pad}\t}}",
                    e.x, e.y, e.z
                );
            }
            open.push(depth);
        }
        while let Some(depth) = open.pop() {
            close(out, depth);
        }
        let _ = writeln!(
            out,
            "MOTION\nFrames: {}\nFrame Time: {:.10}",
            motion.frame_count(),
            1.0 / motion.fps()
        );
    }

    /// One line of channel values a frame.
    fn write_rows(&self, motion: &Motion, out: &mut String) {
        let joints = motion.skeleton().joints();
        let mut previous: Vec<Option<Vec<f64>>> = vec![None; joints.len()];
        let mut row: Vec<String> = Vec::new();
        for f in 0..motion.frame_count() {
            row.clear();
            let translations = motion.frame_translations(f);
            let rotations = motion.frame_rotations(f);
            for &(j, _) in &self.order {
                let joint = &joints[j];
                let d = translations[j] - joint.offset;
                let axes: Vec<Channel> = self.channels[j]
                    .iter()
                    .copied()
                    .filter(|c| c.is_rotation())
                    .collect();
                let angles = continuous_angles(&axes, rotations[j], previous[j].as_deref());
                let mut k = 0;
                for c in &self.channels[j] {
                    if c.is_rotation() {
                        row.push(format!("{:.6}", angles[k]));
                        k += 1;
                    } else {
                        row.push(format!("{:.6}", d[c.axis()]));
                    }
                }
                previous[j] = Some(angles);
            }
            out.push_str(&row.join(" "));
            out.push('\n');
        }
    }
}

/// Channel angles for `q`, as close as possible to the previous frame's.
fn continuous_angles(axes: &[Channel], q: DQuat, previous: Option<&[f64]>) -> Vec<f64> {
    let Some(first) = rotation_to_channels(axes, q) else {
        return Vec::new();
    };
    let Some(prev) = previous else {
        return first;
    };
    let mut candidates = vec![first.clone()];
    if first.len() == 3 {
        candidates.push(vec![first[0] + 180.0, 180.0 - first[1], first[2] + 180.0]);
    }
    candidates
        .into_iter()
        .map(|c| {
            c.iter()
                .zip(prev)
                .map(|(&a, &p)| a + 360.0 * ((p - a) / 360.0).round())
                .collect::<Vec<f64>>()
        })
        .min_by(|a, b| distance(a, prev).total_cmp(&distance(b, prev)))
        .unwrap_or(first)
}

fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::{parse_bvh, Joint, Skeleton};
    use glam::DVec3;

    fn chain_motion(rotations: Vec<DQuat>, channels: Vec<Channel>) -> Motion {
        let joints = vec![Joint {
            name: "root".into(),
            parent: None,
            offset: DVec3::new(0.0, 1.0, 0.0),
            channels,
            end_sites: vec![DVec3::Y],
        }];
        let n = rotations.len();
        Motion::new(
            "m",
            Skeleton::new(joints).unwrap(),
            30.0,
            vec![DVec3::new(0.0, 1.0, 0.0); n],
            rotations,
        )
        .unwrap()
    }

    #[test]
    fn widens_a_single_axis_joint_that_turns_freely() {
        let q = DQuat::from_euler(glam::EulerRot::XYZ, 0.3, 0.2, 0.1);
        let m = chain_motion(vec![q], vec![Channel::Zrotation]);
        let back = parse_bvh(bvh_string(&m).as_bytes(), "t").unwrap();
        assert_eq!(back.skeleton().joints()[0].rotation_channels().len(), 3);
        assert!(back.rotations()[0].dot(q).abs() > 1.0 - 1e-10);
    }

    #[test]
    fn angles_stay_continuous_across_the_wrap() {
        let qs: Vec<DQuat> = (0..20)
            .map(|i| DQuat::from_rotation_y((150.0 + 5.0 * i as f64).to_radians()))
            .collect();
        let m = chain_motion(
            qs,
            vec![Channel::Zrotation, Channel::Yrotation, Channel::Xrotation],
        );
        let text = bvh_string(&m);
        let rows: Vec<Vec<f64>> = text
            .lines()
            .skip_while(|l| !l.starts_with("Frame Time"))
            .skip(1)
            .map(|l| l.split_whitespace().map(|v| v.parse().unwrap()).collect())
            .collect();
        // Each frame turns 5 degrees further; a wrap or a flipped triple would jump far more.
        for w in rows.windows(2) {
            assert!(distance(&w[0], &w[1]) < 5.0 + 1e-4, "{w:?}");
        }
    }
}
