//! Retargeting between the shared skeletons (CMU cgspeed, CMU on iClone CC_Base with both of
//! its roots, assimp, DeepMimic from BVH and from the URDF): bone directions and the root's
//! path against the source's own forward kinematics, and planted feet with the foot lock.

mod common;

use augmg_core::motion::{read_bvh, read_deepmimic, Motion};
use augmg_core::retarget::{BodyKeys, BoneMap, ChainKind, Point, Retarget};
use glam::DVec3;

/// One clip per shared skeleton, cut to at most 400 frames.
fn clips() -> Vec<Motion> {
    let dir = common::data_dir().join("mocap");
    let cut = |m: Motion| {
        let n = m.frame_count().min(400);
        m.slice(0, n).unwrap()
    };
    let mut out: Vec<Motion> = [
        "cmu_cgspeed/01_01.bvh",
        "cmu_iclone/002_01.bvh",
        "cmu_iclone/007_02.bvh",
        "assimp/Boxing_Toes.bvh",
        "deepmimic/bvh/humanoid3d_walk.bvh",
    ]
    .iter()
    .map(|p| cut(read_bvh(&dir.join(p)).unwrap()))
    .collect();
    let dm = dir.join("deepmimic");
    out.push(cut(read_deepmimic(
        &dm.join("json/humanoid3d_run.txt"),
        &dm.join("humanoid.urdf"),
    )
    .unwrap()));
    out
}

/// World position of a point per frame.
fn track(m: &Motion, p: Point) -> Vec<DVec3> {
    let (rot, pos) = m.world_transforms();
    let n = m.joint_count();
    (0..m.frame_count())
        .map(|f| match p {
            Point::Joint(j) => pos[f * n + j],
            Point::EndSite(j) => {
                pos[f * n + j] + rot[f * n + j] * m.skeleton().joints()[j].end_sites[0]
            }
        })
        .collect()
}

fn keys(m: &Motion) -> BodyKeys {
    BodyKeys::find(m.skeleton(), &Default::default()).unwrap()
}

/// The limb chains (one bone each on every skeleton) and their end points.
fn limbs(k: &BodyKeys) -> Vec<(ChainKind, Point, Point)> {
    let mut out = Vec::new();
    for s in 0..2 {
        out.push((ChainKind::UpperArm(s), k.arm[s][0], k.arm[s][1]));
        out.push((ChainKind::Forearm(s), k.arm[s][1], k.arm[s][2]));
        out.push((
            ChainKind::Thigh(s),
            Point::Joint(k.leg[s][0]),
            Point::Joint(k.leg[s][1]),
        ));
        out.push((
            ChainKind::Shin(s),
            Point::Joint(k.leg[s][1]),
            Point::Joint(k.leg[s][2]),
        ));
        if let Some(t) = k.toe[s] {
            out.push((ChainKind::Foot(s), Point::Joint(k.leg[s][2]), t));
        }
    }
    out
}

#[test]
fn every_mapped_bone_points_within_five_degrees_of_the_source_bone_and_the_root_scales() {
    let clips = clips();
    for a in &clips {
        let ka = keys(a);
        for b in &clips {
            if std::ptr::eq(a, b) {
                continue;
            }
            let r = Retarget::new(a.skeleton(), b, None, &BoneMap::default()).unwrap();
            let out = r.apply(a, false).unwrap();
            let kb = keys(b);
            // Source and target are both Y up here: no turn between them.
            let targets = limbs(&kb);
            for (kind, p, q) in limbs(&ka) {
                let Some(&(_, tp, tq)) = targets.iter().find(|t| t.0 == kind) else {
                    continue;
                };
                let (sp, sq, op, oq) = (track(a, p), track(a, q), track(&out, tp), track(&out, tq));
                for f in 0..a.frame_count() {
                    let (u, v) = (sq[f] - sp[f], oq[f] - op[f]);
                    let angle = u.angle_between(v).to_degrees();
                    assert!(
                        angle <= 5.0,
                        "{} -> {}: {} off by {angle:.1} deg at frame {f}",
                        a.name,
                        b.name,
                        kind.name()
                    );
                }
            }
            // The hips follow the source's path scaled by the legs, raised or lowered by one
            // height for the whole motion ...
            let (sh, oh) = (
                track(a, Point::Joint(ka.hips)),
                track(&out, Point::Joint(kb.hips)),
            );
            let lift = oh[0].y - sh[0].y * r.scale();
            for f in 0..a.frame_count() {
                let want = sh[f] * r.scale() + DVec3::Y * lift;
                assert!(
                    (oh[f] - want).length() <= 1e-6 * want.length().max(1.0),
                    "{} -> {}: hips at {} for {} at frame {f}",
                    a.name,
                    b.name,
                    oh[f],
                    want
                );
            }
            // ... so that its ankles stand as high where the source's are planted as the
            // target clip's own do where they are planted.
            let stance = |m: &Motion, k: &BodyKeys, on: &Motion, ko: &BodyKeys| {
                let (mut sum, mut n) = (0.0, 0usize);
                for side in 0..2 {
                    let mine = track(m, Point::Joint(k.leg[side][2]));
                    let others = track(on, Point::Joint(ko.leg[side][2]));
                    for f in planted_frames(m, &mine) {
                        sum += others[f].y;
                        n += 1;
                    }
                }
                sum / n.max(1) as f64
            };
            let low = |m: &Motion, k: &BodyKeys| stance(m, k, m, k);
            let got = stance(a, &ka, &out, &kb);
            let height = 2.0 * kb.leg_length(b.skeleton()); // about the standing height
            let off = (got - low(b, &kb)).abs() / height;
            eprintln!("{} -> {}: planted ankles {off:.4} x height", a.name, b.name);
            assert!(
                off <= 0.02,
                "{} -> {}: planted ankles {off:.3} x height off the target's own",
                a.name,
                b.name
            );
        }
    }
}

/// Mean speed across the up (Y) axis, per second, of the ankles over the frames the source's
/// ankle is planted (within 3% of the height of its lowest and slower than 15% of the
/// height per second: stated here, independent of the core's rule), in source units.
fn skate(source: &Motion, k: &BodyKeys, out: &Motion, ko: &BodyKeys, scale: f64) -> (f64, f64) {
    let h = source.skeleton().rest_extent(1);
    let fps = source.fps();
    let (mut s, mut o, mut n) = (0.0, 0.0, 0usize);
    for side in 0..2 {
        let a = track(source, Point::Joint(k.leg[side][2]));
        let b = track(out, Point::Joint(ko.leg[side][2]));
        let floor = a.iter().map(|p| p.y).fold(f64::INFINITY, f64::min);
        let flat = |v: DVec3| DVec3::new(v.x, 0.0, v.z).length() * fps;
        for f in 1..a.len() {
            let speed = flat(a[f] - a[f - 1]);
            if a[f].y <= floor + 0.03 * h && speed <= 0.15 * h {
                s += speed;
                o += flat(b[f] - b[f - 1]) / scale;
                n += 1;
            }
        }
    }
    assert!(n > 20, "{}: only {n} planted frames", source.name);
    (s / n as f64, o / n as f64)
}

/// Frames an ankle (`track` of motion `m`) is planted on: within 3% of the height of its
/// lowest and slower than 15% of the height per second across the up (Y) axis.
fn planted_frames(m: &Motion, track: &[DVec3]) -> Vec<usize> {
    let h = m.skeleton().rest_extent(1);
    let floor = track.iter().map(|p| p.y).fold(f64::INFINITY, f64::min);
    let flat = |v: DVec3| DVec3::new(v.x, 0.0, v.z).length() * m.fps();
    (1..track.len())
        .filter(|&f| track[f].y <= floor + 0.03 * h && flat(track[f] - track[f - 1]) <= 0.15 * h)
        .collect()
}

/// Walks onto every other shared skeleton: CMU 07_02 (a person's walk, on iClone's skeleton)
/// and DeepMimic's stiff-legged walk (looped to 4 cycles; its stance legs are straighter than
/// 97% of the leg, so the lock reaches as far as the motion's own planted leg does).
#[test]
fn with_the_foot_lock_planted_feet_skate_no_more_than_the_source_plus_ten_percent() {
    let mut clips = clips();
    let dm = clips
        .iter()
        .position(|c| c.name == "humanoid3d_walk")
        .unwrap();
    clips[dm] = clips[dm].looped(4, true).unwrap();
    for walk in clips
        .iter()
        .filter(|c| c.name == "007_02" || c.name == "humanoid3d_walk")
    {
        let k = keys(walk);
        for b in &clips {
            if std::ptr::eq(walk, b) {
                continue;
            }
            let r = Retarget::new(walk.skeleton(), b, None, &BoneMap::default()).unwrap();
            let (free, locked) = (r.apply(walk, false).unwrap(), r.apply(walk, true).unwrap());
            let (s, o) = skate(walk, &k, &locked, &keys(b), r.scale());
            let (_, unlocked) = skate(walk, &k, &free, &keys(b), r.scale());
            eprintln!(
                "{} -> {}: source {s:.4}, aimed {unlocked:.4}, locked {o:.4}",
                walk.name, b.name
            );
            assert!(
                o <= 1.1 * s,
                "{} -> {}: skate {s:.4} -> {o:.4} (without the lock {unlocked:.4})",
                walk.name,
                b.name
            );
        }
    }
}

/// Worst distance over the frames between the key joints (every role's joint) of `a` and of
/// `b` (the same skeleton), as a share of twice the leg length (about the standing height).
fn key_joint_error(a: &Motion, b: &Motion) -> f64 {
    let k = keys(a);
    let mut points = vec![k.hips, k.chest];
    for s in 0..2 {
        points.extend(k.leg[s]);
        points.extend(k.arm[s].iter().filter_map(|&p| match p {
            Point::Joint(j) => Some(j),
            Point::EndSite(_) => None,
        }));
    }
    let height = 2.0 * k.leg_length(a.skeleton());
    let (pa, pb) = (a.world_transforms().1, b.world_transforms().1);
    let n = a.joint_count();
    (0..a.frame_count())
        .flat_map(|f| points.iter().map(move |&j| f * n + j))
        .map(|i| (pa[i] - pb[i]).length() / height)
        .fold(0.0, f64::max)
}

/// A -> B -> A: exact (0.5% of the height) between skeletons with the same chains (DeepMimic
/// from BVH and from the URDF, iClone with either root); between skeletons that lack each
/// other's joints what one cannot hold is lost: DeepMimic has no clavicles, so a boxer's
/// shoulders come back at their typical place (measured up to 9.1%, assimp -> DeepMimic ->
/// assimp; the others 4.4% and less), held under 10% here. Open (issue 15).
#[test]
fn round_trips_come_back_where_the_source_was() {
    let clips = clips();
    let same = [("002_01", "007_02"), ("humanoid3d_walk", "humanoid3d_run")];
    let mut exact = 0;
    for a in &clips {
        for b in &clips {
            if std::ptr::eq(a, b) {
                continue;
            }
            let there = Retarget::new(a.skeleton(), b, None, &BoneMap::default()).unwrap();
            let ab = there.apply(a, false).unwrap();
            let back = Retarget::new(b.skeleton(), a, None, &BoneMap::default()).unwrap();
            let err = key_joint_error(a, &back.apply(&ab, false).unwrap());
            let alike = same
                .iter()
                .any(|&(x, y)| (a.name == x && b.name == y) || (a.name == y && b.name == x));
            exact += usize::from(alike);
            let bound = if alike { 0.005 } else { 0.10 };
            assert!(
                err <= bound,
                "{} -> {} -> {}: key joints {:.2}% of the height off",
                a.name,
                b.name,
                a.name,
                100.0 * err
            );
        }
    }
    assert_eq!(exact, 4, "the pairs with the same chains are in the clips");
}
