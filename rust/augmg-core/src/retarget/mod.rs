//! Retargeting (beyond the thesis): a motion of one skeleton played by another, whatever
//! the names, rest poses (T or A pose, bone rolls, a contorted BVH rest), proportions and
//! extra bones of the two.
//!
//! Both skeletons are split into the same chains between key joints ([`BodyKeys`]). Each
//! frame, every target bone on a chain is aimed where the source's chain points at the same
//! share of its length (a limb bone exactly along the source's bone), with the least turn
//! from its parent (no added twist); the hips and the chest take the source's body frame
//! (up the spine, across the thighs or shoulders). The bones that hang off a body frame
//! (clavicles and neck off the chest, hip bones off the pelvis), whose shapes differ most
//! between skeletons, turn from their own typical direction in that frame as the source's
//! turn from theirs (a shrug is a shrug whatever the clavicle's shape). Bones off the chains (fingers, twist and
//! share bones, props) keep their reference pose (the target motion's typical pose, which is a
//! rig's rest pose, or a chosen frame) relative to
//! their parent. Nothing depends on the
//! source's rest pose or rotations: only its joint positions are read, so the result is the
//! same for any rest pose of the source. The hips follow the source's path scaled by the
//! ratio of the legs' lengths, turned from the source's up axis to the target's, and raised
//! or lowered by one height for the whole motion so that its planted ankles stand as high
//! as the target motion's own do ([`planted_height`]): feet stay on the floor whatever the
//! two skeletons' ankle heights and hip layouts.

mod keys;

pub use keys::{BodyKeys, ChainKind, Point, ROLES};

use std::collections::HashMap;

use glam::{DMat3, DQuat, DVec3};
use rayon::prelude::*;

use crate::graph::lock_feet;
use crate::motion::{Motion, MotionError, Skeleton};
use keys::{joint_of, rest_offset};

/// Role overrides for both sides of a retarget ([`ROLES`] to joint names).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct BoneMap {
    /// Roles of the source skeleton.
    pub source: HashMap<String, String>,
    /// Roles of the target skeleton.
    pub target: HashMap<String, String>,
}

/// The two body frames the hips and the chest take.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Frame {
    Pelvis,
    Chest,
}

/// How one target joint moves.
#[derive(Clone, Debug, PartialEq)]
enum Rule {
    /// Keeps its reference pose relative to its parent.
    Rest,
    /// Takes a body frame of the source.
    Frame(Frame),
    /// Aims its bone (towards `next`) along source chain `chain` from share `from` to `to`;
    /// on a chain that hangs off a body frame (`hang`: clavicles and neck off the chest, hip
    /// bones off the pelvis) it turns from its typical direction in that frame as the
    /// source's turns from its own.
    Aim {
        chain: usize,
        from: f64,
        to: f64,
        next: Point,
        hang: Option<Frame>,
    },
}

/// A chain: its points and each point's share of the chain's rest length.
#[derive(Clone, Debug, PartialEq)]
struct Chain {
    kind: ChainKind,
    points: Vec<Point>,
    shares: Vec<f64>,
}

impl Chain {
    fn new(skeleton: &Skeleton, kind: ChainKind, points: Vec<Point>) -> Chain {
        Chain {
            kind,
            shares: shares(skeleton, &points),
            points,
        }
    }

    /// The point at `share` of the chain's length in `pose` (linear between its points).
    fn sample(&self, pose: &Pose<'_>, share: f64) -> DVec3 {
        let s = &self.shares;
        let i = s.partition_point(|&x| x <= share).clamp(1, s.len() - 1);
        let span = s[i] - s[i - 1];
        let w = if span > 1e-12 {
            ((share - s[i - 1]) / span).clamp(0.0, 1.0)
        } else {
            1.0
        };
        pose.at(self.points[i - 1]).lerp(pose.at(self.points[i]), w)
    }

    /// The share of the first point past the chain's start (its first bone of any length).
    fn first_share(&self) -> f64 {
        self.shares
            .iter()
            .copied()
            .find(|&x| x > 1e-9)
            .unwrap_or(1.0)
    }
}

/// A body frame: y up the first bone of a chain (from its start to `share` of its length),
/// x across from the left to the right point.
#[derive(Clone, Debug, PartialEq)]
struct FrameSpec {
    chain: Chain,
    share: f64,
}

/// A retarget from one skeleton to another, made once and applied to any motion of the source
/// skeleton.
#[derive(Clone, Debug)]
pub struct Retarget {
    source: Skeleton,
    target: Skeleton,
    source_keys: BodyKeys,
    target_keys: BodyKeys,
    chains: Vec<Chain>,
    /// Pelvis and chest frames: which source chain and how far up it.
    frames: [FrameSpec; 2],
    rules: Vec<Rule>,
    /// Target reference frames (pelvis, chest), inverted.
    rest_frames: [DQuat; 2],
    /// The target's reference pose: local rotations, world rotations, local translations.
    reference: (Vec<DQuat>, Vec<DQuat>, Vec<DVec3>),
    /// From the target's root to its hips in the reference pose.
    root_to_hips: DVec3,
    /// Target up axis (unit, along a world axis).
    target_up: DVec3,
    /// Target legs' length over the source's.
    scale: f64,
    /// How high the target's planted ankles stand along `target_up` ([`planted_height`] over
    /// the target motion's frames).
    target_ankles: f64,
    /// Per target joint on a hanging chain: its bone's direction in its body frame in the
    /// reference pose.
    hanging: Vec<Option<DVec3>>,
}

/// Each point's share of the chain's length at rest (evenly spaced if it has none).
fn shares(skeleton: &Skeleton, points: &[Point]) -> Vec<f64> {
    let lengths: Vec<f64> = points[1..]
        .iter()
        .map(|&p| rest_offset(skeleton, p).length())
        .collect();
    let total: f64 = lengths.iter().sum();
    let n = lengths.len() as f64;
    let mut acc = 0.0;
    let mut out = vec![0.0];
    for (i, l) in lengths.iter().enumerate() {
        acc += l;
        out.push(if total > 1e-12 {
            acc / total
        } else {
            (i + 1) as f64 / n
        });
    }
    out
}

/// Per frame and foot of `feet`: planted, that is within 3% of the body's height above the
/// lowest 5% of the feet's heights along `up` and moving slower than 15% of the height per
/// second across it (the graph's contact rule, along any up axis). `pos` is frame-major.
pub fn planted(
    skeleton: &Skeleton,
    pos: &[DVec3],
    fps: f64,
    up: DVec3,
    feet: &[usize],
) -> Vec<Vec<bool>> {
    let n = skeleton.len();
    let frames = pos.len() / n.max(1);
    let rest = skeleton.rest_positions();
    let heights_at_rest = rest.iter().map(|p| p.dot(up));
    let (lo, hi) = heights_at_rest.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), h| {
        (a.min(h), b.max(h))
    });
    let body = (hi - lo).max(1e-9);
    let floor = planted_height(n, pos, up, feet);
    (0..frames)
        .map(|f| {
            feet.iter()
                .map(|&j| {
                    let (a, b) = (f.saturating_sub(1), (f + 1).min(frames - 1));
                    let v = pos[b * n + j] - pos[a * n + j];
                    let across = (v - v.dot(up) * up).length() * fps / (b - a).max(1) as f64;
                    pos[f * n + j].dot(up) <= floor + 0.03 * body && across <= 0.15 * body
                })
                .collect()
        })
        .collect()
}

/// A motion's typical pose, as one frame: every joint's local rotation averaged over the
/// frames (signs aligned, normalised) and its translation averaged. A BVH's rest pose can be
/// any pose at all (iClone's is contorted); the motion's own frames say how its joints
/// usually sit (for one frame, that frame).
pub fn typical_pose(motion: &Motion) -> Result<Motion, MotionError> {
    let n = motion.joint_count();
    let frames = motion.frame_count().max(1) as f64;
    let first = motion.frame_rotations(0).to_vec();
    let mut rot = vec![DQuat::from_xyzw(0.0, 0.0, 0.0, 0.0); n];
    let mut tr = vec![DVec3::ZERO; n];
    for f in 0..motion.frame_count() {
        for (j, (q, t)) in motion
            .frame_rotations(f)
            .iter()
            .zip(motion.frame_translations(f))
            .enumerate()
        {
            let q = if q.dot(first[j]) < 0.0 { -*q } else { *q };
            rot[j] += q;
            tr[j] += *t / frames;
        }
    }
    let rot = rot
        .iter()
        .zip(&first)
        .map(|(q, f)| if q.length() > 1e-9 { q.normalize() } else { *f })
        .collect();
    Motion::new("typical pose", motion.skeleton().clone(), 1.0, tr, rot)
}

/// How high planted feet stand along `up`: the lowest 5% of the heights of joints `feet`
/// (of `n`) over the frames of `pos` (frame-major; 0 without frames).
pub fn planted_height(n: usize, pos: &[DVec3], up: DVec3, feet: &[usize]) -> f64 {
    let mut heights: Vec<f64> = pos
        .chunks_exact(n.max(1))
        .flat_map(|f| feet.iter().map(move |&j| f[j].dot(up)))
        .collect();
    heights.sort_by(f64::total_cmp);
    heights.get(heights.len() / 20).copied().unwrap_or(0.0)
}

/// The world axis (signed) nearest to `v`.
fn snap(v: DVec3) -> DVec3 {
    let a = v.abs();
    let axis = if a.x >= a.y && a.x >= a.z {
        DVec3::X * v.x.signum()
    } else if a.y >= a.z {
        DVec3::Y * v.y.signum()
    } else {
        DVec3::Z * v.z.signum()
    };
    if v.length_squared() > 0.0 {
        axis
    } else {
        DVec3::Y
    }
}

/// The rotation of the frame with y along `up` and x along `across` (made orthogonal).
fn frame(up: DVec3, across: DVec3) -> Option<DQuat> {
    let y = up.try_normalize()?;
    let x = (across - across.dot(y) * y).try_normalize()?;
    Some(DQuat::from_mat3(&DMat3::from_cols(x, y, x.cross(y))).normalize())
}

/// World positions of a skeleton's points in one frame.
struct Pose<'a> {
    skeleton: &'a Skeleton,
    rot: &'a [DQuat],
    pos: &'a [DVec3],
}

impl Pose<'_> {
    fn at(&self, p: Point) -> DVec3 {
        match p {
            Point::Joint(j) => self.pos[j],
            Point::EndSite(j) => self.pos[j] + self.rot[j] * self.skeleton.joints()[j].end_sites[0],
        }
    }

    /// A body frame: up the first bone of `chain`, across the thighs or the shoulders.
    fn frame(&self, keys: &BodyKeys, which: Frame, chain: &Chain, share: f64) -> Option<DQuat> {
        let side = |k: usize| match which {
            Frame::Pelvis => self.at(Point::Joint(keys.leg[k][0])),
            Frame::Chest => self.at(keys.arm[k][0]),
        };
        let up = chain.sample(self, share) - chain.sample(self, 0.0);
        frame(up, side(1) - side(0))
    }
}

impl Retarget {
    /// Plans a retarget from `source` to the skeleton of `target`. Its reference pose is its
    /// pose at `reference_frame`, or its typical pose over its frames (`None`: see
    /// [`typical_pose`]; a rig's rest pose when `target` is that one frame): bones off the
    /// chains keep their part of it and the body frames are measured from it. `map` names any
    /// role the name rules miss.
    pub fn new(
        source: &Skeleton,
        target: &Motion,
        reference_frame: Option<usize>,
        map: &BoneMap,
    ) -> Result<Self, MotionError> {
        let reference = match reference_frame {
            Some(f) if f >= target.frame_count() => {
                return Err(MotionError::Invalid(format!(
                    "reference frame {f} of {}, which has {} frames",
                    target.name,
                    target.frame_count()
                )))
            }
            Some(f) => target.slice(f, f + 1)?,
            None => typical_pose(target)?,
        };
        let (ref_world, ref_pos) = reference.world_transforms();
        let target_motion = target;
        let target = target.skeleton();
        let named = |what: &str, e: MotionError| MotionError::Invalid(format!("{what}: {e}"));
        let source_keys =
            BodyKeys::find(source, &map.source).map_err(|e| named("source skeleton", e))?;
        let target_keys =
            BodyKeys::find(target, &map.target).map_err(|e| named("target skeleton", e))?;
        let source_chains: HashMap<ChainKind, Vec<Point>> =
            source_keys.chains(source).into_iter().collect();
        let n = target.len();
        let mut rules = vec![Rule::Rest; n];
        rules[target_keys.hips] = Rule::Frame(Frame::Pelvis);
        rules[target_keys.legs_root] = Rule::Frame(Frame::Pelvis);
        rules[target_keys.chest] = Rule::Frame(Frame::Chest);
        let frame_joints = |keys: &BodyKeys, p: Point| matches!(p, Point::Joint(j) if [keys.hips, keys.legs_root, keys.chest].contains(&j));
        let mut chains = Vec::new();
        let mut own = HashMap::new();
        for (kind, points) in target_keys.chains(target) {
            let Some(src) = source_chains.get(&kind) else {
                continue;
            };
            own.insert(kind, Chain::new(target, kind, points.clone()));
            // A chain from a body frame's joint: its first bone turns with the frame, the
            // rest follow the source's chain past its own first bone.
            let cut = |keys: &BodyKeys, p: &[Point]| -> Vec<Point> {
                p[usize::from(frame_joints(keys, p[0]))..].to_vec()
            };
            let (src, mine) = (cut(&source_keys, src), cut(&target_keys, &points));
            if src.len() < 2 || mine.len() < 2 {
                continue;
            }
            let index = chains.len();
            let hang = match kind {
                ChainKind::Clavicle(_) | ChainKind::Neck => Some(Frame::Chest),
                ChainKind::HipBone(_) | ChainKind::Pelvis => Some(Frame::Pelvis),
                _ => None,
            };
            chains.push(Chain::new(source, kind, src));
            let mine = Chain::new(target, kind, mine);
            for i in 0..mine.points.len() - 1 {
                if let Point::Joint(j) = mine.points[i] {
                    if rules[j] == Rule::Rest {
                        rules[j] = Rule::Aim {
                            chain: index,
                            from: mine.shares[i],
                            to: mine.shares[i + 1],
                            next: mine.points[i + 1],
                            hang,
                        };
                    }
                }
            }
        }
        let rest = Pose {
            skeleton: target,
            rot: &ref_world,
            pos: &ref_pos,
        };
        // Each frame's up runs along the target's first bone of the spine (pelvis) or the
        // neck (chest), read at the same share of the source's chain.
        let mut frames = Vec::new();
        let mut rest_frames = Vec::new();
        for (which, kind) in [
            (Frame::Pelvis, ChainKind::Spine),
            (Frame::Chest, ChainKind::Neck),
        ] {
            let (Some(mine), Some(src)) = (own.get(&kind), source_chains.get(&kind)) else {
                return Err(MotionError::Invalid(format!(
                    "the source skeleton has no {}",
                    kind.name()
                )));
            };
            let share = mine.first_share();
            let q = rest
                .frame(&target_keys, which, mine, share)
                .ok_or_else(|| {
                    MotionError::Invalid(format!(
                        "target skeleton: its reference pose has no {which:?} frame (the {} runs along \
                     the line through the hips or shoulders)",
                        kind.name()
                    ))
                })?;
            frames.push(FrameSpec {
                chain: Chain::new(source, kind, src.clone()),
                share,
            });
            rest_frames.push(q.inverse());
        }
        let frames: [FrameSpec; 2] = [frames[0].clone(), frames[1].clone()];
        let rest_frames = [rest_frames[0], rest_frames[1]];
        // Each hanging bone's direction in its body frame, in the reference pose.
        let hanging: Vec<Option<DVec3>> = (0..n)
            .map(|j| match &rules[j] {
                Rule::Aim {
                    next,
                    hang: Some(which),
                    ..
                } => (rest_frames[*which as usize] * (rest.at(*next) - ref_pos[j])).try_normalize(),
                _ => None,
            })
            .collect();
        let target_up = snap(ref_pos[target_keys.chest] - ref_pos[target_keys.hips]);
        let root_to_hips = ref_pos[target_keys.hips] - ref_pos[0];
        let target_ankles = planted_height(
            target.len(),
            &target_motion.world_transforms().1,
            target_up,
            &target_keys.leg.map(|l| l[2]),
        );
        let (leg_s, leg_t) = (
            source_keys.leg_length(source),
            target_keys.leg_length(target),
        );
        if !(leg_s > 0.0 && leg_t > 0.0) {
            return Err(MotionError::Invalid(
                "a skeleton's legs have no length at rest".into(),
            ));
        }
        Ok(Retarget {
            source: source.clone(),
            target: target.clone(),
            source_keys,
            target_keys,
            chains,
            frames,
            rules,
            rest_frames,
            reference: (
                reference.frame_rotations(0).to_vec(),
                ref_world,
                reference.frame_translations(0).to_vec(),
            ),
            root_to_hips,
            target_up,
            scale: leg_t / leg_s,
            target_ankles,
            hanging,
        })
    }

    /// Target legs' length over the source's: the scale of the root's path.
    pub fn scale(&self) -> f64 {
        self.scale
    }

    /// How each target joint moves, by name: `"pelvis frame"`, `"chest frame"`,
    /// `"forearm.L <- LeftForeArm"` (the chain and the source joints it reads) or `"rest"`.
    pub fn mapping(&self) -> Vec<(String, String)> {
        let name = |p: Point| self.source.joints()[joint_of(p)].name.clone();
        self.target
            .joints()
            .iter()
            .zip(&self.rules)
            .map(|(j, rule)| {
                let how = match rule {
                    Rule::Rest => "rest".to_string(),
                    Rule::Frame(Frame::Pelvis) => "pelvis frame".to_string(),
                    Rule::Frame(Frame::Chest) => "chest frame".to_string(),
                    Rule::Aim { chain, .. } => {
                        let c = &self.chains[*chain];
                        let joints: Vec<String> = c.points[..c.points.len() - 1]
                            .iter()
                            .map(|&p| name(p))
                            .collect();
                        format!("{} <- {}", c.kind.name(), joints.join(", "))
                    }
                };
                (j.name.clone(), how)
            })
            .collect()
    }

    /// The source's up axis over a motion: the world axis nearest the mean hips-to-chest line.
    fn source_up(&self, pos: &[DVec3]) -> DVec3 {
        let n = self.source.len();
        let sum: DVec3 = pos
            .chunks_exact(n)
            .map(|f| f[self.source_keys.chest] - f[self.source_keys.hips])
            .sum();
        snap(sum)
    }

    /// `motion` (of the source skeleton) played by the target skeleton: a new motion at the
    /// same rate and length. With `foot_lock`, a target ankle is held where it landed while
    /// the source's ankle is planted ([`planted`]), by two-bone IK on the target's leg
    /// ([`lock_feet`]; legs whose thigh has other children than the knee are left as aimed).
    pub fn apply(&self, motion: &Motion, foot_lock: bool) -> Result<Motion, MotionError> {
        let src = motion.skeleton();
        let same = src.len() == self.source.len()
            && src
                .joints()
                .iter()
                .zip(self.source.joints())
                .all(|(a, b)| a.name == b.name && a.parent == b.parent);
        if !same {
            return Err(MotionError::Invalid(format!(
                "{}: the motion's skeleton is not the retarget's source skeleton",
                motion.name
            )));
        }
        let (rot, pos) = motion.world_transforms();
        let up = self.source_up(&pos);
        let turn = DQuat::from_rotation_arc(up, self.target_up);
        let ankles = self.source_keys.leg.map(|l| l[2]);
        let (ns, nt) = (self.source.len(), self.target.len());
        let pose_at = |f: usize| Pose {
            skeleton: &self.source,
            rot: &rot[f * ns..(f + 1) * ns],
            pos: &pos[f * ns..(f + 1) * ns],
        };
        // The source's typical direction, in its body frame, of each hanging bone's part of
        // its chain (the mean over the motion).
        let mut typical = vec![DVec3::ZERO; nt];
        for f in 0..motion.frame_count() {
            let pose = pose_at(f);
            let frames = self.source_frames(&pose);
            for (j, rule) in self.rules.iter().enumerate() {
                if let Some(d) = self.hanging_part(&pose, &frames, rule) {
                    typical[j] += d;
                }
            }
        }
        let typical: Vec<Option<DVec3>> = typical.iter().map(|v| v.try_normalize()).collect();
        let mut translations = vec![DVec3::ZERO; motion.frame_count() * nt];
        let mut rotations = vec![DQuat::IDENTITY; motion.frame_count() * nt];
        translations
            .par_chunks_mut(nt)
            .zip(rotations.par_chunks_mut(nt))
            .enumerate()
            .for_each(|(f, (tr, lr))| {
                let pose = pose_at(f);
                self.frame_into(&pose, turn, &typical, lr);
                tr.copy_from_slice(&self.reference.2);
                tr[0] = self.scale * (turn * pose.pos[self.source_keys.hips]) - self.root_to_hips;
            });
        // One height for the whole motion puts the planted ankles where the target's stand.
        let feet = self.target_keys.leg.map(|l| l[2]);
        let played = |tr: &[DVec3], rot: &[DQuat]| {
            Motion::new(
                motion.name.clone(),
                self.target.clone(),
                motion.fps(),
                tr.to_vec(),
                rot.to_vec(),
            )
        };
        let aimed = played(&translations, &rotations)?;
        let low = planted_height(nt, &aimed.world_transforms().1, self.target_up, &feet);
        let lift = (self.target_ankles - low) * self.target_up;
        for tr in translations.chunks_exact_mut(nt) {
            tr[0] += lift;
        }
        let out = played(&translations, &rotations)?;
        if !foot_lock {
            return Ok(out);
        }
        let contacts = planted(&self.source, &pos, motion.fps(), up, &ankles);
        let every = vec![true; motion.frame_count()];
        lock_feet(&out, &feet, &contacts, &every, 0, true, &mut rotations);
        played(&translations, &rotations)
    }

    /// The source's body frames (pelvis, chest) in `pose`.
    fn source_frames(&self, pose: &Pose<'_>) -> [Option<DQuat>; 2] {
        [Frame::Pelvis, Frame::Chest].map(|which| {
            let spec = &self.frames[which as usize];
            pose.frame(&self.source_keys, which, &spec.chain, spec.share)
        })
    }

    /// For a hanging bone's `rule`: the direction, in the source's body frame (of `frames`),
    /// of its part of the source's chain in `pose`.
    fn hanging_part(
        &self,
        pose: &Pose<'_>,
        frames: &[Option<DQuat>; 2],
        rule: &Rule,
    ) -> Option<DVec3> {
        let Rule::Aim {
            chain,
            from,
            to,
            hang: Some(which),
            ..
        } = rule
        else {
            return None;
        };
        let c = &self.chains[*chain];
        let f = frames[*which as usize]?;
        (f.inverse() * (c.sample(pose, *to) - c.sample(pose, *from))).try_normalize()
    }

    /// One frame's local rotations of the target (`lr`) from the source pose; `typical` per
    /// target joint: the source's typical direction of a hanging bone's part of its chain.
    fn frame_into(
        &self,
        pose: &Pose<'_>,
        turn: DQuat,
        typical: &[Option<DVec3>],
        lr: &mut [DQuat],
    ) {
        let source = self.source_frames(pose);
        let frames = [Frame::Pelvis, Frame::Chest].map(|which| {
            source[which as usize].map(|f| turn * f * self.rest_frames[which as usize])
        });
        let mut world = vec![DQuat::IDENTITY; self.target.len()];
        for (j, joint) in self.target.joints().iter().enumerate() {
            let parent = joint.parent.map_or(DQuat::IDENTITY, |p| world[p]);
            world[j] = match &self.rules[j] {
                Rule::Rest => parent * self.reference.0[j],
                Rule::Frame(which) => frames[*which as usize]
                    .map_or(parent * self.reference.0[j], |f| f * self.reference.1[j]),
                rule @ Rule::Aim {
                    chain,
                    from,
                    to,
                    next,
                    hang,
                } => {
                    let c = &self.chains[*chain];
                    let absolute = || turn * (c.sample(pose, *to) - c.sample(pose, *from));
                    // A hanging bone turns from its typical direction as the source's does.
                    let relative = || -> Option<DVec3> {
                        let now = self.hanging_part(pose, &source, rule)?;
                        let usual = typical[j]?;
                        let mine = self.hanging[j]?;
                        let f = source[(*hang)? as usize]?;
                        Some(turn * f * (DQuat::from_rotation_arc(usual, now) * mine))
                    };
                    let want = relative().unwrap_or_else(absolute);
                    let now = parent * rest_offset(&self.target, *next);
                    match (now.try_normalize(), want.try_normalize()) {
                        (Some(a), Some(b)) => (DQuat::from_rotation_arc(a, b) * parent).normalize(),
                        _ => parent,
                    }
                }
            };
            lr[j] = (parent.inverse() * world[j]).normalize();
        }
    }
}
