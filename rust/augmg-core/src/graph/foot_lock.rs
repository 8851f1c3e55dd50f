//! Foot-contact lock on blended frames: a foot in contact in both poses of a blend stays
//! where the contact began, and a two-bone IK (hip, knee, ankle) bends the leg to reach it.
//!
//! Contact on a blended frame means contact in the source pose *and* in the target pose
//! (both motions agree the foot is planted; a foot lifting in either is left alone). A
//! lock starts on a blended frame and holds the foot at the position it had on the frame
//! before (if the contact began earlier) or where it lands, so it starts without a jump.
//! Because the target clip puts the planted foot elsewhere (the blend's alignment error),
//! a lock that is still on when the blend ends is carried into the target clip while the
//! contact lasts, at most `carry` frames, so the foot does not slide while it is planted.
//! On release the IK weight eases out over `EASE` frames. Only local rotations of the
//! hip, knee and ankle joints change (bone lengths are kept by construction); the ankle
//! keeps its world orientation. A target out of reach straightens the leg towards it
//! (the root is not lowered).

use glam::{DQuat, DVec3};

use crate::motion::{Motion, Skeleton};

/// Frames over which the IK weight falls from 1 to 0 after a lock ends.
pub const EASE: usize = 4;

/// Relative length under which a bone or distance counts as zero.
const TINY: f64 = 1e-9;

/// The joints of one leg: the hip (upper leg), knee and ankle (foot) joints.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LegChain {
    pub hip: usize,
    pub knee: usize,
    pub ankle: usize,
}

impl LegChain {
    /// The chain ending at `foot` (its parent and grandparent); `None` when the joints are
    /// missing, the hip is the root or has other children, or a bone has zero length.
    pub fn of(skeleton: &Skeleton, foot: usize) -> Option<LegChain> {
        let joints = skeleton.joints();
        let knee = joints.get(foot)?.parent?;
        let hip = joints[knee].parent?;
        joints[hip].parent?;
        let only_child = joints
            .iter()
            .enumerate()
            .all(|(j, x)| x.parent != Some(hip) || j == knee);
        let scale = skeleton.rest_extent(1).max(TINY);
        let long = |j: usize| joints[j].offset.length() > TINY * scale;
        (only_child && long(knee) && long(foot)).then_some(LegChain {
            hip,
            knee,
            ankle: foot,
        })
    }
}

/// Two-bone IK: new knee and ankle positions that keep both bone lengths, put the ankle
/// on `target` (or, out of reach, as near as a straight or fully folded leg allows, on
/// the line from the hip to the target) and keep the knee on its side of that line.
/// `None` when a bone has zero length or an input is not finite.
pub fn two_bone_ik(hip: DVec3, knee: DVec3, ankle: DVec3, target: DVec3) -> Option<(DVec3, DVec3)> {
    if !(hip.is_finite() && knee.is_finite() && ankle.is_finite() && target.is_finite()) {
        return None;
    }
    let (l1, l2) = ((knee - hip).length(), (ankle - knee).length());
    let scale = l1 + l2;
    if l1 <= TINY * scale || l2 <= TINY * scale || scale <= TINY {
        return None;
    }
    let to_target = target - hip;
    let dir = to_target
        .try_normalize()
        .filter(|_| to_target.length() > TINY * scale)
        .or_else(|| (ankle - hip).try_normalize())
        .or_else(|| (knee - hip).try_normalize())?;
    let reach = to_target.length().clamp((l1 - l2).abs(), scale);
    // The pole: the current knee's offset from the hip-target line; a knee on the line
    // falls back to the current bend plane, then to any direction across the line.
    let v = knee - hip;
    let across = v - v.dot(dir) * dir;
    let pole = across
        .try_normalize()
        .filter(|_| across.length() > TINY * scale)
        .or_else(|| {
            let n = v.cross(ankle - knee);
            n.cross(dir).try_normalize()
        })
        .unwrap_or_else(|| dir.any_orthonormal_vector());
    let cos = ((l1 * l1 + reach * reach - l2 * l2) / (2.0 * l1 * reach.max(TINY * scale)))
        .clamp(-1.0, 1.0);
    let sin = (1.0 - cos * cos).max(0.0).sqrt();
    let new_knee = hip + l1 * (cos * dir + sin * pole);
    let new_ankle = new_knee + l2 * (hip + reach * dir - new_knee).normalize_or(dir);
    Some((new_knee, new_ankle))
}

/// Local rotations of a chain's hip, knee and ankle that move its knee and ankle to the
/// given world positions, the ankle keeping its world rotation. `world` holds one
/// frame's world rotations and positions.
fn chain_rotations(
    chain: LegChain,
    parent_of_hip: usize,
    (rot, pos): (&[DQuat], &[DVec3]),
    (knee, ankle): (DVec3, DVec3),
) -> [DQuat; 3] {
    let (h, k, a) = (pos[chain.hip], pos[chain.knee], pos[chain.ankle]);
    let arc = |from: DVec3, to: DVec3| match (from.try_normalize(), to.try_normalize()) {
        (Some(f), Some(t)) => DQuat::from_rotation_arc(f, t),
        _ => DQuat::IDENTITY,
    };
    let q1 = arc(k - h, knee - h);
    let moved_ankle = h + q1 * (a - h);
    let q2 = arc(moved_ankle - knee, ankle - knee);
    let hip_world = (q1 * rot[chain.hip]).normalize();
    let knee_world = (q2 * q1 * rot[chain.knee]).normalize();
    [
        rot[parent_of_hip].conjugate() * hip_world,
        hip_world.conjugate() * knee_world,
        knee_world.conjugate() * rot[chain.ankle],
    ]
}

/// IK weight `step` frames after a lock ends (falling from 1 to 0 over [`EASE`] frames).
fn release_weight(step: usize) -> f64 {
    if step >= EASE {
        return 0.0;
    }
    let s = (step + 1) as f64 / (EASE + 1) as f64;
    1.0 - s * s * (3.0 - 2.0 * s)
}

/// Where a lock may hold a foot: within `shift` of the unlocked foot and `reach` of the
/// hip (both in world units).
#[derive(Clone, Copy, Debug)]
pub struct LockLimits {
    pub shift: f64,
    pub reach: f64,
}

impl LockLimits {
    /// Limits for a leg of length `leg` (thigh plus shin): shift 5% of it, reach 97%.
    pub fn of_leg(leg: f64) -> LockLimits {
        LockLimits {
            shift: 0.05 * leg,
            reach: 0.97 * leg,
        }
    }
}

/// Per frame, where one ankle should be (`None`: leave the frame alone), from its
/// unlocked world positions, its hip's, its contacts and which frames are blended. A lock
/// that would leave `limits` is released and not taken again in that contact.
pub fn lock_targets(
    (positions, hips): (&[DVec3], &[DVec3]),
    contact: &[bool],
    blended: &[bool],
    carry: usize,
    limits: LockLimits,
) -> Vec<Option<DVec3>> {
    let mut out: Vec<Option<DVec3>> = vec![None; positions.len()];
    // (lock position, frames held) and (the lock's offset from the unlocked foot on the
    // last held frame, frames since release): a released lock's offset decays while the
    // foot moves on, so a foot lifting off is not held back.
    let mut hold: Option<(DVec3, usize)> = None;
    let mut release: Option<(DVec3, usize)> = None;
    let mut after_blend = usize::MAX;
    let mut spent = false;
    let fits = |f: usize, at: DVec3| {
        (at - positions[f]).length() <= limits.shift && (at - hips[f]).length() <= limits.reach
    };
    for f in 0..positions.len() {
        after_blend = if blended[f] {
            0
        } else {
            after_blend.saturating_add(1)
        };
        spent &= contact[f];
        if let Some((at, age)) = hold {
            if contact[f] && after_blend <= carry && fits(f, at) {
                out[f] = Some(at);
                hold = Some((at, age + 1));
                continue;
            }
            spent = contact[f];
            hold = None;
            let last = out[f - 1].expect("a held frame has a target");
            release = Some((last - positions[f - 1], 0));
        }
        let eased = release.map(|(offset, s)| positions[f] + offset * release_weight(s));
        if contact[f] && blended[f] && !spent {
            let at = if f > 0 && contact[f - 1] {
                out[f - 1].unwrap_or(positions[f - 1])
            } else {
                eased.unwrap_or(positions[f])
            };
            if fits(f, at) {
                out[f] = Some(at);
                hold = Some((at, 1));
                release = None;
                continue;
            }
            spent = true;
        }
        if let Some((offset, s)) = release {
            out[f] = eased;
            release = (s + 1 < EASE).then_some((offset, s + 1));
        }
    }
    out
}

/// Applies the lock to `rotations` (local, frame-major, of `motion`'s frames):
/// `contacts[f][i]` tells whether `feet[i]` is in contact on frame `f`, `blended[f]`
/// whether frame `f` is blended; a lock lasts at most `carry` frames past a blend. A lock
/// holds a foot within 97% of the leg's length from the hip, or with `own_reach` as far as the
/// motion's own planted leg reaches (a retarget of a stiff-legged walk).
pub fn lock_feet(
    motion: &Motion,
    feet: &[usize],
    contacts: &[Vec<bool>],
    blended: &[bool],
    carry: usize,
    own_reach: bool,
    rotations: &mut [DQuat],
) {
    let skeleton = motion.skeleton();
    let n = motion.joint_count();
    let (world_rot, world_pos) = motion.world_transforms();
    for (i, &foot) in feet.iter().enumerate() {
        let Some(chain) = LegChain::of(skeleton, foot) else {
            continue;
        };
        let parent_of_hip = skeleton.joints()[chain.hip]
            .parent
            .expect("LegChain::of checks the hip has a parent");
        let ankle: Vec<DVec3> = (0..motion.frame_count())
            .map(|f| world_pos[f * n + foot])
            .collect();
        let hips: Vec<DVec3> = (0..motion.frame_count())
            .map(|f| world_pos[f * n + chain.hip])
            .collect();
        let leg =
            skeleton.joints()[chain.knee].offset.length() + skeleton.joints()[foot].offset.length();
        let contact: Vec<bool> = contacts.iter().map(|c| c[i]).collect();
        let mut limits = LockLimits::of_leg(leg);
        if own_reach {
            let own = (0..motion.frame_count())
                .filter(|&f| contact[f])
                .map(|f| (ankle[f] - hips[f]).length())
                .fold(0.0, f64::max);
            limits.reach = limits.reach.max(own.min(leg));
        }
        for (f, target) in lock_targets((&ankle, &hips), &contact, blended, carry, limits)
            .into_iter()
            .enumerate()
        {
            let Some(target) = target else { continue };
            let frame = (
                &world_rot[f * n..(f + 1) * n],
                &world_pos[f * n..(f + 1) * n],
            );
            let (h, k, a) = (
                frame.1[chain.hip],
                frame.1[chain.knee],
                frame.1[chain.ankle],
            );
            let Some(solved) = two_bone_ik(h, k, a, target) else {
                continue;
            };
            let [qh, qk, qa] = chain_rotations(chain, parent_of_hip, frame, solved);
            rotations[f * n + chain.hip] = qh;
            rotations[f * n + chain.knee] = qk;
            rotations[f * n + chain.ankle] = qa;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn vec3() -> impl Strategy<Value = DVec3> {
        (-2.0..2.0f64, -2.0..2.0f64, -2.0..2.0f64).prop_map(|(x, y, z)| DVec3::new(x, y, z))
    }

    /// A leg (hip, knee, ankle) with bones longer than 0.05, and a unit direction from the hip.
    fn leg_and_direction() -> impl Strategy<Value = (DVec3, DVec3, DVec3, DVec3)> {
        (vec3(), vec3(), vec3(), vec3())
            .prop_filter(
                "bones and direction longer than 0.05",
                |(_, d1, d2, dir)| d1.length() > 0.05 && d2.length() > 0.05 && dir.length() > 0.05,
            )
            .prop_map(|(hip, d1, d2, dir)| (hip, hip + d1, hip + d1 + d2, dir.normalize()))
    }

    /// Side of the knee relative to the hip-target line: the knee offset's projection on
    /// the old knee's offset from that line.
    fn pole_side(hip: DVec3, knee: DVec3, dir: DVec3, new_knee: DVec3) -> f64 {
        let v = knee - hip;
        let p = v - v.dot(dir) * dir;
        (new_knee - hip).dot(p)
    }

    proptest! {
        #[test]
        fn foot_ik_reaches_reachable_targets_keeping_lengths_and_pole(
            (hip, knee, ankle, dir) in leg_and_direction(), frac in 0.05..0.95f64,
        ) {
            let (d1, d2) = (knee - hip, ankle - knee);
            let (l1, l2) = (d1.length(), d2.length());
            // Bent leg: knee off the hip-ankle line, so the pole is defined.
            prop_assume!(d1.cross(d2).length() > 0.05 * l1 * l2);
            let (lo, hi) = ((l1 - l2).abs(), l1 + l2);
            let target = hip + dir * (lo + frac * (hi - lo));
            let (k2, a2) = two_bone_ik(hip, knee, ankle, target).unwrap();
            prop_assert!((a2 - target).length() <= 1e-6 * hi, "miss {}", (a2 - target).length());
            prop_assert!(((k2 - hip).length() - l1).abs() <= 1e-9 * hi);
            prop_assert!(((a2 - k2).length() - l2).abs() <= 1e-9 * hi);
            let to = (target - hip).normalize();
            let off = knee - hip - (knee - hip).dot(to) * to;
            prop_assume!(off.length() > 1e-3 * l1);
            prop_assert!(pole_side(hip, knee, to, k2) >= 0.0);
        }

        #[test]
        fn foot_ik_straightens_towards_unreachable_targets(
            (hip, knee, ankle, dir) in leg_and_direction(), extra in 0.01..5.0f64,
        ) {
            let (l1, l2) = ((knee - hip).length(), (ankle - knee).length());
            let target = hip + dir * (l1 + l2 + extra);
            let (k2, a2) = two_bone_ik(hip, knee, ankle, target).unwrap();
            let to = (target - hip).normalize();
            prop_assert!((a2 - (hip + to * (l1 + l2))).length() <= 1e-9 * (l1 + l2));
            prop_assert!((k2 - (hip + to * l1)).length() <= 1e-6 * (l1 + l2));
            prop_assert!(((a2 - k2).length() - l2).abs() <= 1e-9 * (l1 + l2));
        }

        #[test]
        fn foot_ik_never_gives_nan(
            hip in vec3(), knee in vec3(), ankle in vec3(), target in vec3(), pick in 0usize..5,
        ) {
            // Degenerate layouts: coincident joints, a straight leg, target on the hip.
            let (knee, ankle, target) = match pick {
                0 => (hip, ankle, target),
                1 => (knee, knee, target),
                2 => (knee, hip + 2.0 * (knee - hip), target),
                3 => (knee, ankle, hip),
                _ => (knee, ankle, target),
            };
            if let Some((k2, a2)) = two_bone_ik(hip, knee, ankle, target) {
                prop_assert!(k2.is_finite() && a2.is_finite());
                let (l1, l2) = ((knee - hip).length(), (ankle - knee).length());
                prop_assert!(((k2 - hip).length() - l1).abs() <= 1e-9 * (l1 + l2));
                prop_assert!(((a2 - k2).length() - l2).abs() <= 1e-9 * (l1 + l2));
            } else {
                prop_assert!(pick <= 1 || (knee - hip).length() < 1e-6 || (ankle - knee).length() < 1e-6);
            }
        }
    }

    #[test]
    fn foot_ik_refuses_zero_bones_and_non_finite_input() {
        let (h, k, a) = (
            DVec3::ZERO,
            DVec3::new(0.0, -1.0, 0.0),
            DVec3::new(0.0, -2.0, 0.1),
        );
        assert!(two_bone_ik(h, h, a, a).is_none());
        assert!(two_bone_ik(h, k, k, a).is_none());
        assert!(two_bone_ik(h, k, a, DVec3::new(f64::NAN, 0.0, 0.0)).is_none());
        // Target on the hip: folds the leg as far as the bones allow, finite.
        let (k2, a2) = two_bone_ik(h, k, a, h).unwrap();
        assert!(k2.is_finite() && a2.is_finite());
    }

    #[test]
    fn foot_lock_holds_at_once_and_eases_out() {
        // The ankle slides along x; contact on frames 2..14, blended frames 4..10, carry 2.
        let pos: Vec<DVec3> = (0..20).map(|f| DVec3::new(f as f64, 0.0, 0.0)).collect();
        let hips: Vec<DVec3> = pos.iter().map(|p| *p + DVec3::Y).collect();
        let contact: Vec<bool> = (0..20).map(|f| (2..14).contains(&f)).collect();
        let blended: Vec<bool> = (0..20).map(|f| (4..10).contains(&f)).collect();
        let limits = LockLimits {
            shift: 10.0,
            reach: 20.0,
        };
        // Weight of the lock at 3 (where the foot was before the blend) on each frame.
        let weights = |t: &[Option<DVec3>]| -> Vec<f64> {
            t.iter()
                .zip(&pos)
                .map(|(t, p)| t.map_or(0.0, |t| (t.x - p.x) / (3.0 - p.x)))
                .collect()
        };
        let t = lock_targets((&pos, &hips), &contact, &blended, 2, limits);
        let w = weights(&t);
        assert!(t[..4].iter().all(Option::is_none) && t[16..].iter().all(Option::is_none));
        // Held from the blend's first frame (the foot stays where it was on frame 3)
        // through the blend and two carried frames, falling after the release at frame 12.
        assert!(w[4..12].iter().all(|&x| (x - 1.0).abs() < 1e-12), "{w:?}");
        assert!(
            w[12..16]
                .windows(2)
                .all(|p| 1.0 > p[0] && p[0] > p[1] && p[1] > 0.0),
            "{w:?}"
        );
        // A lock that would hold the foot more than `shift` away lets go for the rest of
        // the contact (frame 8 is 5 away) and eases out from there.
        let near = LockLimits {
            shift: 4.5,
            ..limits
        };
        let w = weights(&lock_targets((&pos, &hips), &contact, &blended, 2, near));
        assert!(w[4..8].iter().all(|&x| (x - 1.0).abs() < 1e-12), "{w:?}");
        assert!(w[8..12].windows(2).all(|p| p[1] < p[0]) && w[12..].iter().all(|&x| x == 0.0));
        // Out of the hip's reach: never locked.
        let short = LockLimits {
            reach: 0.5,
            ..limits
        };
        let t = lock_targets((&pos, &hips), &contact, &blended, 2, short);
        assert!(t.iter().all(Option::is_none));
    }
}
