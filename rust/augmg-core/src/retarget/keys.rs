//! The key joints of a skeleton that a retarget maps (hips, chest, head, arms, legs) and the
//! chains of joints between them.
//!
//! Limb joints are found by name through the body model's aliases ([`map_names`]: CMU,
//! DeepMimic, iClone CC, assimp, Mixamo, Rigify and more); the hips are where the legs and
//! the spine part (the lowest common ancestor of both thighs and the chest), the chest where
//! the arms part (that of both upper arms). Any role can be named by the caller instead.

use std::collections::HashMap;

use glam::DVec3;

use crate::motion::{MotionError, Skeleton};
use crate::pose::{body_index, map_names, normalize_name, JointSource};

/// A point of a skeleton: a joint, or the end site of one.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Point {
    /// A joint's position.
    Joint(usize),
    /// The first end site of a joint.
    EndSite(usize),
}

/// The roles a caller may name (`overrides`), besides the body model's joint names.
pub const ROLES: [&str; 17] = [
    "hips",
    "chest",
    "head",
    "left_shoulder",
    "right_shoulder",
    "left_elbow",
    "right_elbow",
    "left_wrist",
    "right_wrist",
    "left_hip",
    "right_hip",
    "left_knee",
    "right_knee",
    "left_ankle",
    "right_ankle",
    "left_toe",
    "right_toe",
];

/// What a chain of the body is; both skeletons of a retarget have the same kinds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ChainKind {
    /// Hips to chest.
    Spine,
    /// Hips to the joint where the legs part, when that is below the hips.
    Pelvis,
    /// Chest to head.
    Neck,
    /// The head's own bone.
    Head,
    /// Chest to upper arm (the clavicle), per side.
    Clavicle(usize),
    /// Upper arm to elbow, per side.
    UpperArm(usize),
    /// Elbow to wrist, per side.
    Forearm(usize),
    /// The hand's own bone, per side.
    Hand(usize),
    /// Where the legs part to the thigh, per side.
    HipBone(usize),
    /// Thigh to knee, per side.
    Thigh(usize),
    /// Knee to ankle, per side.
    Shin(usize),
    /// Ankle to toe, per side.
    Foot(usize),
    /// The toe's own bone, per side.
    Toe(usize),
}

impl ChainKind {
    /// A readable name (`"forearm.L"`).
    pub fn name(self) -> String {
        let sided = |s: &str, k: usize| format!("{s}.{}", ["L", "R"][k]);
        match self {
            ChainKind::Spine => "spine".into(),
            ChainKind::Pelvis => "pelvis".into(),
            ChainKind::Neck => "neck".into(),
            ChainKind::Head => "head".into(),
            ChainKind::Clavicle(k) => sided("clavicle", k),
            ChainKind::UpperArm(k) => sided("upper_arm", k),
            ChainKind::Forearm(k) => sided("forearm", k),
            ChainKind::Hand(k) => sided("hand", k),
            ChainKind::HipBone(k) => sided("hip", k),
            ChainKind::Thigh(k) => sided("thigh", k),
            ChainKind::Shin(k) => sided("shin", k),
            ChainKind::Foot(k) => sided("foot", k),
            ChainKind::Toe(k) => sided("toe", k),
        }
    }
}

/// The key joints of one skeleton (index 0 of a pair is the left side).
#[derive(Clone, Debug, PartialEq)]
pub struct BodyKeys {
    /// Where the spine and the legs part.
    pub hips: usize,
    /// Where the legs part (the hips or a pelvis joint below them).
    pub legs_root: usize,
    /// Where the arms part.
    pub chest: usize,
    /// The head joint, or the end of the neck's bone.
    pub head: Point,
    /// Upper arm, elbow, wrist point.
    pub arm: [[Point; 3]; 2],
    /// Thigh, knee, ankle.
    pub leg: [[usize; 3]; 2],
    /// The toe, when the skeleton has one.
    pub toe: [Option<Point>; 2],
}

/// The point at the end of joint `j`'s bone: its end site, or its only child.
pub fn tip(skeleton: &Skeleton, j: usize) -> Option<Point> {
    let joints = skeleton.joints();
    if !joints[j].end_sites.is_empty() {
        return Some(Point::EndSite(j));
    }
    let mut kids = (0..joints.len()).filter(|&c| joints[c].parent == Some(j));
    match (kids.next(), kids.next()) {
        (Some(c), None) => Some(Point::Joint(c)),
        _ => None,
    }
}

/// Joints from `top` down to `bottom` (both included), or `None` when `bottom` does not
/// descend from `top`.
pub fn path(skeleton: &Skeleton, top: usize, bottom: usize) -> Option<Vec<usize>> {
    let joints = skeleton.joints();
    let mut out = vec![bottom];
    let mut j = bottom;
    while j != top {
        j = joints[j].parent?;
        out.push(j);
    }
    out.reverse();
    Some(out)
}

fn ancestors(skeleton: &Skeleton, j: usize) -> Vec<usize> {
    let mut out = vec![j];
    let mut k = j;
    while let Some(p) = skeleton.joints()[k].parent {
        out.push(p);
        k = p;
    }
    out
}

/// The deepest joint both `a` and `b` descend from (or are).
fn common_ancestor(skeleton: &Skeleton, a: usize, b: usize) -> Option<usize> {
    let up = ancestors(skeleton, a);
    ancestors(skeleton, b).into_iter().find(|j| up.contains(j))
}

/// The joint of a point (the end site's owner for an end site).
pub fn joint_of(p: Point) -> usize {
    match p {
        Point::Joint(j) | Point::EndSite(j) => j,
    }
}

impl BodyKeys {
    /// Finds the key joints of `skeleton`; `overrides` maps roles ([`ROLES`]) to joint names.
    /// An error names the roles not found and how to name them.
    pub fn find(
        skeleton: &Skeleton,
        overrides: &HashMap<String, String>,
    ) -> Result<BodyKeys, MotionError> {
        let names: Vec<String> = skeleton.joints().iter().map(|j| j.name.clone()).collect();
        if let Some(bad) = overrides.keys().find(|k| !ROLES.contains(&k.as_str())) {
            return Err(MotionError::Invalid(format!(
                "unknown role {bad:?} in the bone map; roles: {}",
                ROLES.join(", ")
            )));
        }
        let named = |role: &str| -> Result<Option<usize>, MotionError> {
            let Some(name) = overrides.get(role) else {
                return Ok(None);
            };
            let exact = names.iter().position(|n| n == name);
            let loose = || {
                let want = normalize_name(name);
                names.iter().position(|n| normalize_name(n) == want)
            };
            exact.or_else(loose).map(Some).ok_or_else(|| {
                MotionError::Invalid(format!(
                    "the bone map names {name:?} for {role}, which the skeleton does not have"
                ))
            })
        };
        for role in overrides.keys() {
            named(role)?;
        }
        let body = map_names(&names, overrides);
        let point = |role: &str| -> Option<usize> {
            match body[body_index(role)?] {
                Some(JointSource::Point(i)) => Some(i),
                _ => None,
            }
        };
        let roles = |list: [&'static str; 5]| -> Result<[usize; 5], MotionError> {
            let found: Vec<Option<usize>> = list.iter().map(|r| point(r)).collect();
            let missing: Vec<&str> = list
                .iter()
                .zip(&found)
                .filter(|(_, f)| f.is_none())
                .map(|(r, _)| *r)
                .collect();
            if !missing.is_empty() {
                return Err(MotionError::Invalid(format!(
                    "no joint found for {}; name them in the bone map (roles: {})",
                    missing.join(", "),
                    ROLES.join(", ")
                )));
            }
            Ok(std::array::from_fn(|i| found[i].unwrap_or(0)))
        };
        let sides = ["left", "right"];
        let mut limbs = [[0; 5]; 2];
        for (k, side) in sides.iter().enumerate() {
            limbs[k] = roles(match *side {
                "left" => [
                    "left_shoulder",
                    "left_elbow",
                    "left_hip",
                    "left_knee",
                    "left_ankle",
                ],
                _ => [
                    "right_shoulder",
                    "right_elbow",
                    "right_hip",
                    "right_knee",
                    "right_ankle",
                ],
            })?;
        }
        let arm_joints: Vec<[usize; 2]> = limbs.iter().map(|l| [l[0], l[1]]).collect();
        let leg_joints: Vec<[usize; 3]> = limbs.iter().map(|l| [l[2], l[3], l[4]]).collect();
        let fail = |what: String| MotionError::Invalid(what);
        let legs_root = common_ancestor(skeleton, leg_joints[0][0], leg_joints[1][0])
            .ok_or_else(|| fail("the two thighs have no common ancestor".into()))?;
        let chest = match named("chest")? {
            Some(c) => c,
            None => common_ancestor(skeleton, arm_joints[0][0], arm_joints[1][0])
                .ok_or_else(|| fail("the two upper arms have no common ancestor".into()))?,
        };
        let hips = match named("hips")? {
            Some(h) => h,
            None => common_ancestor(skeleton, legs_root, chest)
                .ok_or_else(|| fail("the legs and the chest have no common ancestor".into()))?,
        };
        let head = match point("head") {
            Some(h) => Point::Joint(h),
            None => names
                .iter()
                .position(|n| normalize_name(n) == "neck")
                .and_then(|n| tip(skeleton, n))
                .ok_or_else(|| fail("no joint found for head; name it in the bone map".into()))?,
        };
        let descends = |top: usize, p: Point| path(skeleton, top, joint_of(p)).is_some();
        let mut arm = [[Point::Joint(0); 3]; 2];
        let mut leg = [[0; 3]; 2];
        let mut toe = [None, None];
        for k in 0..2 {
            let [shoulder, elbow] = arm_joints[k];
            let wrist = point(&format!("{}_wrist", sides[k]))
                .map(Point::Joint)
                .filter(|&w| descends(elbow, w))
                .or_else(|| tip(skeleton, elbow))
                .ok_or_else(|| {
                    fail(format!(
                        "no {} wrist: the elbow has no child or end site",
                        sides[k]
                    ))
                })?;
            arm[k] = [Point::Joint(shoulder), Point::Joint(elbow), wrist];
            leg[k] = leg_joints[k];
            let ankle = leg[k][2];
            toe[k] = point(&format!("{}_toe", sides[k]))
                .map(Point::Joint)
                .filter(|&t| descends(ankle, t))
                .or_else(|| match tip(skeleton, ankle) {
                    Some(Point::EndSite(a)) => Some(Point::EndSite(a)),
                    _ => None,
                });
        }
        let keys = BodyKeys {
            hips,
            legs_root,
            chest,
            head,
            arm,
            leg,
            toe,
        };
        keys.check(skeleton)?;
        Ok(keys)
    }

    /// The joint found for every role of [`ROLES`], in that order, by name: a point at the
    /// end of a bone is `"<joint> (end)"`; `None` for a toe the skeleton does not have.
    pub fn roles(&self, skeleton: &Skeleton) -> Vec<(&'static str, Option<String>)> {
        let joints = skeleton.joints();
        let name = |p: Point| match p {
            Point::Joint(j) => joints[j].name.clone(),
            Point::EndSite(j) => format!("{} (end)", joints[j].name),
        };
        let [l, r] = [0, 1].map(|k| {
            let arm = self.arm[k].map(name);
            let leg = self.leg[k].map(|j| joints[j].name.clone());
            (arm, leg, self.toe[k].map(name))
        });
        let found = [
            Some(joints[self.hips].name.clone()),
            Some(joints[self.chest].name.clone()),
            Some(name(self.head)),
        ]
        .into_iter()
        .chain((0..3).flat_map(|i| [Some(l.0[i].clone()), Some(r.0[i].clone())]))
        .chain((0..3).flat_map(|i| [Some(l.1[i].clone()), Some(r.1[i].clone())]))
        .chain([l.2, r.2]);
        ROLES.iter().copied().zip(found).collect()
    }

    /// The chains every body has must run down the hierarchy.
    fn check(&self, skeleton: &Skeleton) -> Result<(), MotionError> {
        let found: Vec<ChainKind> = self.chains(skeleton).into_iter().map(|c| c.0).collect();
        let mut needed = vec![ChainKind::Spine, ChainKind::Neck];
        for k in 0..2 {
            needed.extend([
                ChainKind::Clavicle(k),
                ChainKind::UpperArm(k),
                ChainKind::Forearm(k),
                ChainKind::HipBone(k),
                ChainKind::Thigh(k),
                ChainKind::Shin(k),
            ]);
        }
        match needed.into_iter().find(|k| !found.contains(k)) {
            Some(kind) => Err(MotionError::Invalid(format!(
                "{}: its joints do not run down the hierarchy; check the bone map",
                kind.name()
            ))),
            None => Ok(()),
        }
    }

    /// The chains of this skeleton, each as its points from the top key point down to the
    /// bottom one. Chains whose ends the skeleton lacks (a hand or toe bone) are left out.
    pub fn chains(&self, skeleton: &Skeleton) -> Vec<(ChainKind, Vec<Point>)> {
        let run = |top: usize, bottom: Point| -> Option<Vec<Point>> {
            let end = joint_of(bottom);
            let mut p: Vec<Point> = path(skeleton, top, end)?
                .into_iter()
                .map(Point::Joint)
                .collect();
            if let Point::EndSite(_) = bottom {
                p.push(bottom);
            }
            Some(p)
        };
        let own = |p: Point| -> Option<(usize, Point)> {
            match p {
                Point::Joint(j) => tip(skeleton, j).map(|t| (j, t)),
                Point::EndSite(_) => None,
            }
        };
        let mut out: Vec<(ChainKind, Option<Vec<Point>>)> = vec![
            (ChainKind::Spine, run(self.hips, Point::Joint(self.chest))),
            (ChainKind::Neck, run(self.chest, self.head)),
        ];
        if self.legs_root != self.hips {
            out.push((
                ChainKind::Pelvis,
                run(self.hips, Point::Joint(self.legs_root)),
            ));
        }
        if let Some((h, t)) = own(self.head) {
            out.push((ChainKind::Head, run(h, t)));
        }
        for k in 0..2 {
            let [shoulder, elbow, wrist] = self.arm[k];
            let [thigh, knee, ankle] = self.leg[k];
            out.push((ChainKind::Clavicle(k), run(self.chest, shoulder)));
            out.push((ChainKind::UpperArm(k), run(joint_of(shoulder), elbow)));
            out.push((ChainKind::Forearm(k), run(joint_of(elbow), wrist)));
            if let Some((w, t)) = own(wrist) {
                out.push((ChainKind::Hand(k), run(w, t)));
            }
            out.push((
                ChainKind::HipBone(k),
                run(self.legs_root, Point::Joint(thigh)),
            ));
            out.push((ChainKind::Thigh(k), run(thigh, Point::Joint(knee))));
            out.push((ChainKind::Shin(k), run(knee, Point::Joint(ankle))));
            if let Some(toe) = self.toe[k] {
                out.push((ChainKind::Foot(k), run(ankle, toe)));
                if let Some((t, e)) = own(toe) {
                    out.push((ChainKind::Toe(k), run(t, e)));
                }
            }
        }
        out.into_iter()
            .map(|(k, p)| (k, p.unwrap_or_default()))
            .filter(|(_, p)| p.len() >= 2)
            .collect()
    }

    /// Hips-to-ankle length of the legs at rest (the mean of both sides): the scale of the
    /// root's path.
    pub fn leg_length(&self, skeleton: &Skeleton) -> f64 {
        let joints = skeleton.joints();
        let side = |k: usize| -> f64 {
            let [thigh, _, ankle] = self.leg[k];
            path(skeleton, thigh, ankle)
                .unwrap_or_default()
                .iter()
                .skip(1)
                .map(|&j| joints[j].offset.length())
                .sum()
        };
        (side(0) + side(1)) / 2.0
    }
}

/// Rest offset from a point's joint to the point itself, or from the parent for a joint.
pub fn rest_offset(skeleton: &Skeleton, p: Point) -> DVec3 {
    let j = &skeleton.joints()[joint_of(p)];
    match p {
        Point::Joint(_) => j.offset,
        Point::EndSite(_) => j.end_sites[0],
    }
}
