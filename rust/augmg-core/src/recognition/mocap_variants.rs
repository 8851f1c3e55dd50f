//! Variations of a training clip that a camera would see on other people: the same action at
//! another tempo, or on a body of other proportions.

use crate::motion::{Motion, MotionError};
use crate::rng::SplitMix64;

/// `motion` played `tempo` times as fast (the same frames at `tempo` times the rate).
pub fn at_tempo(motion: &Motion, tempo: f64) -> Result<Motion, MotionError> {
    Motion::new(
        motion.name.clone(),
        motion.skeleton().clone(),
        motion.fps() * tempo,
        motion.translations().to_vec(),
        motion.rotations().to_vec(),
    )
}

/// `motion` on a body whose every bone (each joint's offset from its parent, each end site)
/// is scaled by `exp(N(0, spread))`, drawn from `seed`; the root's path is scaled by the
/// median bone scale, so the feet still meet the floor about as before.
pub fn with_body(motion: &Motion, spread: f64, seed: u64) -> Result<Motion, MotionError> {
    let mut rng = SplitMix64::new(seed);
    let mut draw = move || {
        // Box-Muller; 1 - u keeps the logarithm finite.
        let (u, v) = (1.0 - rng.next_f64(), rng.next_f64());
        (spread * (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()).exp()
    };
    let mut joints = motion.skeleton().joints().to_vec();
    let scales: Vec<f64> = joints.iter().map(|_| draw()).collect();
    let mut sorted = scales.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[sorted.len() / 2];
    let factor: Vec<f64> = joints
        .iter()
        .zip(&scales)
        .map(|(j, &s)| if j.parent.is_some() { s } else { median })
        .collect();
    for (j, &s) in joints.iter_mut().zip(&factor) {
        j.offset *= s;
        for e in &mut j.end_sites {
            *e *= draw();
        }
    }
    let n = joints.len();
    let translations = motion
        .translations()
        .iter()
        .enumerate()
        .map(|(i, &t)| t * factor[i % n])
        .collect();
    Motion::new(
        motion.name.clone(),
        crate::motion::Skeleton::new(joints)?,
        motion.fps(),
        translations,
        motion.rotations().to_vec(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::{Channel, Joint, Skeleton};
    use glam::{DQuat, DVec3};

    fn chain() -> Motion {
        let joint = |name: &str, parent, offset| Joint {
            name: name.into(),
            parent,
            offset,
            channels: Channel::ZYX_ROTATION.to_vec(),
            end_sites: vec![],
        };
        let joints = vec![
            joint("root", None, DVec3::ZERO),
            joint("a", Some(0), DVec3::new(0.0, 1.0, 0.0)),
            joint("b", Some(1), DVec3::new(0.0, 2.0, 0.0)),
        ];
        let t: Vec<DVec3> = (0..4)
            .flat_map(|f| [DVec3::new(f as f64, 1.0, 0.0), DVec3::Y, DVec3::Y * 2.0])
            .collect();
        let r = vec![DQuat::IDENTITY; t.len()];
        Motion::new("c", Skeleton::new(joints).unwrap(), 30.0, t, r).unwrap()
    }

    #[test]
    fn tempo_changes_the_rate_only() {
        let m = chain();
        let fast = at_tempo(&m, 1.25).unwrap();
        assert_eq!(fast.fps(), 37.5);
        assert_eq!(fast.translations(), m.translations());
    }

    #[test]
    fn a_body_scales_each_bone_by_its_own_seeded_factor() {
        let m = chain();
        let a = with_body(&m, 0.12, 7).unwrap();
        assert_eq!(
            a.translations(),
            with_body(&m, 0.12, 7).unwrap().translations()
        );
        let n = 3;
        let ratio = |i: usize| a.translations()[i].length() / m.translations()[i].length();
        for f in 0..4 {
            for j in 1..n {
                let i = f * n + j;
                // Every frame's bone keeps the scale of the skeleton's offset.
                let s = a.skeleton().joints()[j].offset.length()
                    / m.skeleton().joints()[j].offset.length();
                assert!((ratio(i) - s).abs() < 1e-12);
            }
        }
        let s1 = ratio(1);
        let s2 = ratio(2);
        assert!((s1 - s2).abs() > 1e-6, "bones scale independently");
        assert!(s1 > 0.5 && s1 < 2.0 && s2 > 0.5 && s2 < 2.0);
        assert_eq!(
            with_body(&m, 0.0, 7).unwrap().translations(),
            m.translations()
        );
    }
}
