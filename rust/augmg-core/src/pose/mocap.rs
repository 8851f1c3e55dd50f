//! Mocap skeletons on the body model: which joint (or end site) is each body joint, their world
//! positions per frame, the person's facing, and pinhole cameras that look at the person from
//! one of the four viewpoints.

use std::collections::HashMap;

use glam::DVec3;

use super::body::{map_names, JointSource, BODY_EXTRAS, BODY_JOINTS};
use super::error::PoseError;
use super::keypoints::{KeypointFormat, Keypoints};
use super::viewpoint::Viewpoint;
use crate::motion::{Motion, Skeleton};

/// A point of a skeleton: a joint or one of its end sites.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SkeletonPoint {
    /// Joint `i`.
    Joint(usize),
    /// End site `k` of joint `i`.
    EndSite(usize, usize),
}

/// Where each body joint of a skeleton comes from.
#[derive(Debug, Clone, PartialEq)]
pub struct SkeletonBodyMap {
    /// Body joint names present (all of `BODY_JOINTS`, then the extras found).
    pub names: Vec<String>,
    /// For each name, the points averaged (one or two).
    pub sources: Vec<Vec<SkeletonPoint>>,
}

impl SkeletonBodyMap {
    /// Maps a skeleton onto the body model (see `body` for the naming rules). Fallbacks for
    /// skeletons without such joints: the wrist is the elbow's end site, the toe the ankle's end
    /// site, the head the neck's end site (DeepMimic); a head joint with an end site becomes the
    /// midpoint of the two (the head centre). `overrides` maps body names to joint names.
    pub fn new(
        skeleton: &Skeleton,
        overrides: &HashMap<String, String>,
    ) -> Result<Self, PoseError> {
        let joints = skeleton.joints();
        let names: Vec<String> = joints.iter().map(|j| j.name.clone()).collect();
        let map = map_names(&names, overrides);
        let end = |j: usize| -> Option<SkeletonPoint> {
            if !joints[j].end_sites.is_empty() {
                return Some(SkeletonPoint::EndSite(j, 0));
            }
            let kids: Vec<usize> = (0..joints.len())
                .filter(|&c| joints[c].parent == Some(j))
                .collect();
            (kids.len() == 1).then(|| SkeletonPoint::Joint(kids[0]))
        };
        let point_of = |js: Option<JointSource>| -> Option<Vec<SkeletonPoint>> {
            Some(match js? {
                JointSource::Point(i) => vec![SkeletonPoint::Joint(i)],
                JointSource::Mean(a, b) => vec![SkeletonPoint::Joint(a), SkeletonPoint::Joint(b)],
            })
        };
        let all: Vec<&str> = BODY_JOINTS
            .iter()
            .chain(BODY_EXTRAS.iter())
            .copied()
            .collect();
        let mut sources: Vec<Option<Vec<SkeletonPoint>>> =
            map.iter().map(|m| point_of(*m)).collect();
        let idx = |n: &str| all.iter().position(|x| *x == n).expect("body joint");
        let joint_of = |s: &Option<Vec<SkeletonPoint>>| -> Option<usize> {
            match s.as_deref() {
                Some([SkeletonPoint::Joint(i)]) => Some(*i),
                _ => None,
            }
        };
        // Head.
        let head = idx("head");
        let overridden = |n: &str| overrides.contains_key(n);
        match joint_of(&sources[head]) {
            Some(h) if !overridden("head") && !joints[h].end_sites.is_empty() => {
                sources[head] = Some(vec![SkeletonPoint::Joint(h), SkeletonPoint::EndSite(h, 0)]);
            }
            Some(_) => {}
            None => {
                let neck = names
                    .iter()
                    .position(|n| super::body::normalize_name(n) == "neck");
                sources[head] = neck.and_then(&end).map(|p| vec![p]);
            }
        }
        for side in ["left", "right"] {
            let wrist = idx(&format!("{side}_wrist"));
            if sources[wrist].is_none() {
                if let Some(e) = joint_of(&sources[idx(&format!("{side}_elbow"))]) {
                    sources[wrist] = end(e).map(|p| vec![p]);
                }
            }
            let toe = idx(&format!("{side}_toe"));
            if sources[toe].is_none() {
                if let Some(a) = joint_of(&sources[idx(&format!("{side}_ankle"))]) {
                    sources[toe] = end(a).map(|p| vec![p]);
                }
            }
        }
        let missing: Vec<&str> = BODY_JOINTS
            .iter()
            .enumerate()
            .filter(|(k, _)| sources[*k].is_none())
            .map(|(_, n)| *n)
            .collect();
        if !missing.is_empty() {
            return Err(PoseError::Invalid(format!(
                "skeleton joints {:?}...: no joint found for body joints {missing:?}; pass a mapping \
                 {{body joint: skeleton joint}}",
                &names[..names.len().min(6)]
            )));
        }
        let mut out_names = Vec::new();
        let mut out_sources = Vec::new();
        for (k, s) in sources.into_iter().enumerate() {
            if let Some(s) = s {
                out_names.push(all[k].to_string());
                out_sources.push(s);
            }
        }
        Ok(SkeletonBodyMap {
            names: out_names,
            sources: out_sources,
        })
    }

    /// Body joint world positions of every frame, frame-major (frame * names + joint).
    pub fn positions(&self, motion: &Motion) -> Vec<DVec3> {
        let (rot, pos) = motion.world_transforms();
        let joints = motion.skeleton().joints();
        let n = joints.len();
        let mut out = Vec::with_capacity(motion.frame_count() * self.names.len());
        for f in 0..motion.frame_count() {
            let r = &rot[f * n..(f + 1) * n];
            let p = &pos[f * n..(f + 1) * n];
            for src in &self.sources {
                let mut acc = DVec3::ZERO;
                for s in src {
                    acc += match *s {
                        SkeletonPoint::Joint(j) => p[j],
                        SkeletonPoint::EndSite(j, k) => p[j] + r[j] * joints[j].end_sites[k],
                    };
                }
                out.push(acc / src.len() as f64);
            }
        }
        out
    }
}

/// Index of a body joint in a list of names.
fn find(names: &[String], n: &str) -> Option<usize> {
    names.iter().position(|x| x == n)
}

/// The horizontal facing of a 3D body pose (Y up): the unit vector `left x up`, where `left`
/// is the mean of the hip and shoulder left-minus-right vectors, flattened.
pub fn facing(names: &[String], points: &[DVec3]) -> Option<DVec3> {
    let mut left = DVec3::ZERO;
    for (l, r) in [
        ("left_hip", "right_hip"),
        ("left_shoulder", "right_shoulder"),
    ] {
        left += points[find(names, l)?] - points[find(names, r)?];
    }
    left.y = 0.0;
    let f = left.cross(DVec3::Y);
    (f.length() > 1e-9).then(|| f.normalize())
}

/// A pinhole camera as a 3x4 projection matrix `P = K [R | -R c]` (image y down).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Rows of P.
    pub p: [[f64; 4]; 3],
}

impl Camera {
    /// A camera at `eye` looking at `target` with world up `up`, focal length `focal` pixels and
    /// principal point (`cx`, `cy`).
    pub fn look_at(eye: DVec3, target: DVec3, up: DVec3, focal: f64, cx: f64, cy: f64) -> Self {
        let fwd = (target - eye).normalize();
        let right = fwd.cross(up).normalize();
        let down = fwd.cross(right);
        let rows = [right, down, fwd];
        let mut p = [[0.0; 4]; 3];
        for (i, r) in rows.iter().enumerate() {
            let t = -r.dot(eye);
            let row = [r.x, r.y, r.z, t];
            // K = [[f, 0, cx], [0, f, cy], [0, 0, 1]]
            for c in 0..4 {
                p[i][c] = match i {
                    0 => focal * row[c],
                    1 => focal * row[c],
                    _ => row[c],
                };
            }
        }
        let third = p[2];
        for (c, z) in third.iter().enumerate() {
            p[0][c] += cx * z;
            p[1][c] += cy * z;
        }
        Camera { p }
    }

    /// Projects a world point to pixels; `None` behind the camera.
    pub fn project(&self, x: DVec3) -> Option<[f64; 2]> {
        let h = [x.x, x.y, x.z, 1.0];
        let row = |r: &[f64; 4]| r.iter().zip(h).map(|(a, b)| a * b).sum::<f64>();
        let w = row(&self.p[2]);
        (w > 1e-9).then(|| [row(&self.p[0]) / w, row(&self.p[1]) / w])
    }

    /// The camera's viewing direction in the world (third row of R).
    pub fn forward(&self) -> DVec3 {
        // P's third row is (R3, t3) since K's third row is (0, 0, 1).
        DVec3::new(self.p[2][0], self.p[2][1], self.p[2][2]).normalize()
    }
}

/// A camera `distance` from the pelvis at `height` above it, placed on the side of the
/// person named by `view` (turned by `extra_yaw` degrees about the vertical), looking at the
/// pelvis; image `width x height_px`, focal length `focal` pixels.
#[allow(clippy::too_many_arguments)]
pub fn viewpoint_camera(
    names: &[String],
    points: &[DVec3],
    view: Viewpoint,
    extra_yaw: f64,
    distance: f64,
    height: f64,
    focal: f64,
    size: (u32, u32),
) -> Option<Camera> {
    let f = facing(names, points)?;
    let pelvis = points[find(names, "pelvis")?];
    let yaw = (view.yaw() + extra_yaw).to_radians();
    // Rotate the facing about +Y by yaw: yaw +90 puts the camera at the person's left.
    let left = DVec3::Y.cross(f);
    let dir = f * yaw.cos() + left * yaw.sin();
    let eye = pelvis + dir * distance + DVec3::Y * height;
    Some(Camera::look_at(
        eye,
        pelvis,
        DVec3::Y,
        focal,
        size.0 as f64 / 2.0,
        size.1 as f64 / 2.0,
    ))
}

/// Projects a body pose (names and world points of one frame) into keypoints.
pub fn project_body(names: &[String], points: &[DVec3], camera: &Camera) -> Keypoints {
    let mut xy = Vec::with_capacity(names.len());
    let mut scores = Vec::with_capacity(names.len());
    for p in points {
        match camera.project(*p) {
            Some(q) => {
                xy.push(q);
                scores.push(1.0);
            }
            None => {
                xy.push([f64::NAN; 2]);
                scores.push(0.0);
            }
        }
    }
    Keypoints::new(names.to_vec(), xy, scores, KeypointFormat::Named)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn camera_projects_like_a_pinhole() {
        let cam = Camera::look_at(
            DVec3::new(0.0, 1.0, 5.0),
            DVec3::new(0.0, 1.0, 0.0),
            DVec3::Y,
            100.0,
            80.0,
            60.0,
        );
        let c = cam.project(DVec3::new(0.0, 1.0, 0.0)).unwrap();
        assert!((c[0] - 80.0).abs() < 1e-9 && (c[1] - 60.0).abs() < 1e-9);
        // +x is image right, +y image up (smaller v) for a camera looking along -z.
        let r = cam.project(DVec3::new(1.0, 2.0, 0.0)).unwrap();
        assert!(
            (r[0] - 100.0).abs() < 1e-9 && (r[1] - 40.0).abs() < 1e-9,
            "{r:?}"
        );
        assert!(cam.project(DVec3::new(0.0, 1.0, 6.0)).is_none());
        assert!((cam.forward() - DVec3::new(0.0, 0.0, -1.0)).length() < 1e-12);
    }
}
