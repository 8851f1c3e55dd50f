//! Building, pruning and walking motion graphs on constructed and real clips.

mod common;

use std::collections::BTreeSet;

use augmg_core::graph::{
    Alignment, BuildOptions, CandidateSearch, ClipDatabase, FrameLabels, GraphStructure,
    MotionGraph, NearestOptions, Threshold, Transition, WalkOptions,
};
use augmg_core::motion::{read_bvh, Motion};
use augmg_core::progress::Progress;

fn clip(name: &str) -> Motion {
    read_bvh(&common::data_dir().join(format!("mocap/deepmimic/bvh/humanoid3d_{name}.bvh")))
        .unwrap()
}

/// Cyclic clips (walk, run) unrolled to four cycles; the others as they are.
fn real_db(names: &[&str]) -> ClipDatabase {
    let mut db = ClipDatabase::new(30.0).unwrap();
    for n in names {
        let m = clip(n);
        let m = if ["walk", "run"].contains(n) {
            m.looped(4, true).unwrap()
        } else {
            m
        };
        db.add(&m, FrameLabels::Whole(n.to_string())).unwrap();
    }
    db
}

#[test]
fn looped_cycles_continue_where_the_last_ended() {
    let m = clip("walk");
    let l = m.looped(3, true).unwrap();
    let n = m.joint_count();
    assert_eq!(l.frame_count(), 3 * (m.frame_count() - 1) + 1);
    let p = m.frame_count() - 1;
    // The second cycle starts on the original last frame (the same pose in the same
    // place, up to the clip's own mismatch between its first and last frames), within one
    // frame step of the clip's fastest joint.
    let (a, b) = (m.world_positions(), l.world_positions());
    let fastest = (1..m.frame_count())
        .flat_map(|f| (0..n).map(move |j| (f, j)))
        .map(|(f, j)| (a[f * n + j] - a[(f - 1) * n + j]).length())
        .fold(0.0, f64::max);
    for j in 0..n {
        let err = (a[p * n + j] - b[p * n + j]).length();
        assert!(err < fastest, "joint {j}: {err} vs fastest step {fastest}");
    }
    // Root speed stays steady across the seams: no jump back to the start.
    let root: Vec<_> = (0..l.frame_count())
        .map(|f| l.translations()[f * n])
        .collect();
    let steps: Vec<f64> = root.windows(2).map(|w| (w[1] - w[0]).length()).collect();
    let max = steps.iter().copied().fold(0.0, f64::max);
    let mean = steps.iter().sum::<f64>() / steps.len() as f64;
    assert!(max < 3.0 * mean, "max step {max}, mean {mean}");
}

/// Six actions; run -> jump gets a looser threshold (its best blends are poor).
fn real_graph() -> MotionGraph {
    let db = real_db(&["walk", "run", "jump", "kick", "punch", "spinkick"]);
    let mut options = BuildOptions {
        threshold: Threshold::Percentile(60.0),
        ..Default::default()
    };
    options
        .per_label
        .insert(("run".into(), "jump".into()), Threshold::Percentile(100.0));
    MotionGraph::build(db, &options).unwrap()
}

#[test]
fn real_graph_is_one_component_with_every_label_reachable() {
    let g = real_graph();
    let s = g.summary();
    eprintln!("{s:#?}");
    assert!(s.transitions > 0);
    let comps = g.structure().components();
    assert_eq!(
        comps.len(),
        1,
        "pruned graph has {} components",
        comps.len()
    );
    let db = g.database();
    let present = g.structure().labels_present(db, g.window());
    for reach in g.structure().reachable_labels(db, g.window()) {
        assert_eq!(reach, present);
    }
}

/// Three one-label clips; transitions: a -> b, b -> a (a cycle), b -> c (c is a dead end).
#[test]
fn pruning_removes_dead_ends_and_sinks() {
    let mut db = ClipDatabase::new(30.0).unwrap();
    let m = clip("walk").slice(0, 30).unwrap();
    for l in ["a", "b", "c", "d"] {
        db.add(&m, FrameLabels::Whole(l.into())).unwrap();
    }
    let k = 5;
    let t = |from_clip, i, to_clip, j| Transition {
        from_clip,
        i,
        to_clip,
        j,
        cost: 1.0,
        alignment: Alignment::default(),
    };
    // a <-> b cycle; b -> c dead end; d -> a (a source only: d is not reachable back).
    let transitions = vec![
        t(0, 20, 1, 2),
        t(1, 25, 0, 1),
        t(1, 12, 2, 3),
        t(3, 10, 0, 3),
    ];
    let full = GraphStructure::build(&db, &transitions, k);
    assert!(full.components().len() > 1);
    let pruned = full.pruned();
    assert_eq!(pruned.components().len(), 1);
    let clips: BTreeSet<usize> = pruned.nodes.iter().map(|n| n.clip).collect();
    assert_eq!(
        clips,
        [0, 1].into_iter().collect(),
        "only the a/b cycle survives"
    );
    assert_eq!(pruned.transitions.len(), 2);
    for n in 0..pruned.nodes.len() {
        assert!(!pruned.out_edges[n].is_empty(), "node {n} is a dead end");
    }
}

#[test]
fn walk_follows_the_label_sequence_and_is_deterministic() {
    let g = real_graph();
    let labels = ["walk", "run", "jump", "walk"];
    let request: Vec<(String, f64)> = labels.iter().map(|l| (l.to_string(), 2.0)).collect();
    let w = g.walk(&request, &WalkOptions::default(), 7).unwrap();
    assert_eq!(w.motion.frame_count(), 240);
    let order: Vec<&str> = w
        .segments
        .iter()
        .filter(|s| s.end - s.start >= 10)
        .map(|s| s.label.as_str())
        .collect();
    eprintln!("{:?}", w.segments);
    let mut dedup = order.clone();
    dedup.dedup();
    assert_eq!(dedup, labels.to_vec());
    let again = g.walk(&request, &WalkOptions::default(), 7).unwrap();
    assert_eq!(again.labels, w.labels);
    assert_eq!(again.motion.translations(), w.motion.translations());
}

/// Angular velocity (rotation vector per frame) of each joint's local rotation.
fn angular_velocities(m: &Motion) -> Vec<Vec<glam::DVec3>> {
    let n = m.joint_count();
    (0..m.frame_count() - 1)
        .map(|f| {
            (0..n)
                .map(|j| {
                    let (a, b) = (m.rotations()[f * n + j], m.rotations()[(f + 1) * n + j]);
                    let d = a.conjugate() * b;
                    let d = if d.w < 0.0 { -d } else { d };
                    d.to_scaled_axis()
                })
                .collect()
        })
        .collect()
}

/// Per joint, |omega(t+1) - omega(t)| for every t.
fn jumps(m: &Motion) -> Vec<Vec<f64>> {
    let w = angular_velocities(m);
    w.windows(2)
        .map(|p| {
            p[0].iter()
                .zip(&p[1])
                .map(|(a, b)| (*b - *a).length())
                .collect()
        })
        .collect()
}

fn percentile_per_joint(rows: &[Vec<f64>], p: f64) -> Vec<f64> {
    let n = rows[0].len();
    (0..n)
        .map(|j| {
            let mut v: Vec<f64> = rows.iter().map(|r| r[j]).collect();
            v.sort_by(f64::total_cmp);
            v[((v.len() - 1) as f64 * p).round() as usize]
        })
        .collect()
}

/// Plays a few frames before, the blend, and a few after, for every transition of `g`;
/// at both ends the angular-velocity jump of every joint exceeds the uninterrupted
/// source's own jump there by no more than the source clips' 99th percentile. With
/// `foot_lock`, the lock is applied and the frames after the blend that a carried lock
/// and its release may change are checked too.
fn check_blend_continuity(g: &MotionGraph, foot_lock: bool) {
    use augmg_core::graph::{render_path, EdgeKind, FloorTransform, GraphStructure, Node, EASE};
    let db = g.database();
    let k = g.window();
    let inside: Vec<Vec<f64>> = db.clips().iter().flat_map(|c| jumps(&c.motion)).collect();
    let limit = percentile_per_joint(&inside, 0.99);
    let lead = 3;
    let after = if foot_lock { k + EASE } else { 0 };
    let mut worst: f64 = 0.0;
    let mut checked = 0;
    for t in g.transitions() {
        let (start, arrive) = (t.i + 1 - k, t.j + k);
        let (na, nb) = (
            db.clips()[t.from_clip].motion.frame_count(),
            db.clips()[t.to_clip].motion.frame_count(),
        );
        if start < lead || arrive + lead > nb || start > na {
            continue;
        }
        let one = GraphStructure::build(db, std::slice::from_ref(t), k);
        let find = |clip, frame| one.nodes.binary_search(&Node { clip, frame }).unwrap();
        let (dep, arr) = (find(t.from_clip, start), find(t.to_clip, arrive));
        let into = one
            .edges
            .iter()
            .position(|e| e.to == dep && e.kind == EdgeKind::Segment)
            .unwrap();
        let blend = one
            .edges
            .iter()
            .position(|e| matches!(e.kind, EdgeKind::Transition(_)))
            .unwrap();
        let out = one
            .edges
            .iter()
            .position(|e| e.from == arr && e.kind == EdgeKind::Segment)
            .unwrap();
        let pre = one.edges[into].frames;
        let mut frames = render_path(
            db,
            &one,
            k,
            &[into, blend, out],
            FloorTransform::default(),
            pre + k + after + lead,
        );
        if foot_lock {
            g.lock_feet(&mut frames).unwrap();
        }
        let skeleton = db.clips()[0].motion.skeleton().clone();
        let m = Motion::new(
            "t",
            skeleton,
            db.fps(),
            frames.translations,
            frames.rotations,
        )
        .unwrap();
        let jm = jumps(&m);
        let (ja, jb) = (
            jumps(&db.clips()[t.from_clip].motion),
            jumps(&db.clips()[t.to_clip].motion),
        );
        // jm[f] is the jump between the velocities into and out of frame f + 1. At each end
        // of the blend, compare with the jump the uninterrupted source has at that frame:
        // the transition may add at most the clips' own 99th percentile.
        let mut ends = vec![(pre - 2, &ja, start - 2), (pre - 1, &ja, start - 1)];
        for d in 0..=after + 1 {
            if pre + k - 2 + d < jm.len() && arrive - 2 + d < jb.len() {
                ends.push((pre + k - 2 + d, &jb, arrive - 2 + d));
            }
        }
        for (f, own, g) in ends {
            for (j, &v) in jm[f].iter().enumerate() {
                let added = v - own[g][j];
                worst = worst.max(added / limit[j].max(1e-9));
                assert!(
                    added <= limit[j] + 1e-9,
                    "transition {t:?} frame {f} (blend {pre}..{}) joint {j}: jump {v} (source alone {}) adds more than p99 {}",
                    pre + k,
                    own[g][j],
                    limit[j]
                );
            }
        }
        checked += 1;
    }
    eprintln!("checked {checked} transitions; worst jump / p99 = {worst:.3}");
    assert!(checked > 10, "only {checked} transitions checked");
}

#[test]
fn blends_are_continuous_on_deepmimic_clips() {
    check_blend_continuity(&real_graph(), false);
}

#[test]
fn foot_locked_blends_are_continuous_on_deepmimic_clips() {
    check_blend_continuity(&real_graph(), true);
}

#[test]
fn blends_are_continuous_on_cmu_clips() {
    let dir = common::data_dir().join("mocap/cmu_cgspeed");
    let mut db = ClipDatabase::new(30.0).unwrap();
    for name in ["01_01", "01_03"] {
        db.add(
            &read_bvh(&dir.join(format!("{name}.bvh"))).unwrap(),
            FrameLabels::Whole(name.into()),
        )
        .unwrap();
    }
    assert_eq!(
        db.notes.len(),
        2,
        "both T-pose first frames dropped: {:?}",
        db.notes
    );
    let g = MotionGraph::build(db, &BuildOptions::default()).unwrap();
    eprintln!("{:#?}", g.summary());
    check_blend_continuity(&g, false);
    check_blend_continuity(&g, true);
}

/// A frozen pose sliding at a known speed, with a velocity step at `step`.
fn sliding(speed_before: f64, speed_after: f64, step: usize) -> Motion {
    let m = clip("walk");
    let n = m.joint_count();
    let (t0, r0) = (
        m.frame_translations(0).to_vec(),
        m.frame_rotations(0).to_vec(),
    );
    let (mut t, mut r) = (Vec::new(), Vec::new());
    let mut x = 0.0;
    for f in 0..30 {
        for j in 0..n {
            t.push(if j == 0 {
                t0[0] + glam::DVec3::new(x, 0.0, 0.0)
            } else {
                t0[j]
            });
            r.push(r0[j]);
        }
        x += if f < step { speed_before } else { speed_after } / 30.0;
    }
    Motion::new("slide", m.skeleton().clone(), 30.0, t, r).unwrap()
}

#[test]
fn quality_measures_known_skate_and_velocity_jump() {
    use augmg_core::graph::{assess, foot_joints, ContactRule};
    let m = sliding(0.1, 0.1, 0);
    let feet = foot_joints(m.skeleton());
    assert_eq!(feet.len(), 2, "DeepMimic ankles");
    let rule = ContactRule::fit(&[&clip("walk")]);
    let q = assess(&m, 10, 10, 1.5, &rule);
    assert_eq!(q.distance, 1.5);
    assert!(q.contact_frames > 0);
    assert!((q.foot_skate - 0.1).abs() < 1e-9, "skate {}", q.foot_skate);
    assert!(q.root_velocity_jump < 1e-9);
    let stepped = assess(&sliding(0.1, 0.2, 10), 10, 10, 1.5, &rule);
    assert!(
        (stepped.root_velocity_jump - 0.1).abs() < 1e-9,
        "{}",
        stepped.root_velocity_jump
    );
    // Feet moving faster than the contact speed are not in contact: no skate counted.
    let fast = assess(&sliding(2.0, 2.0, 0), 10, 10, 1.5, &rule);
    assert_eq!(fast.contact_frames, 0);
}

#[test]
fn every_transition_has_a_quality() {
    let g = real_graph();
    let q = g.transition_quality().unwrap();
    assert_eq!(q.len(), g.transitions().len());
    for (t, x) in g.transitions().iter().zip(&q) {
        assert_eq!(x.distance, t.cost);
        assert!(x.foot_skate.is_finite() && x.root_velocity_jump.is_finite());
    }
}

#[test]
fn a_build_split_into_parts_per_source_clip_is_the_same_graph() {
    use augmg_core::graph::{candidate_edges, clip_candidates, find_candidates, merge_candidates};
    use augmg_core::progress::Progress;

    let names = ["walk", "run", "jump", "punch"];
    let options = BuildOptions {
        threshold: Threshold::Percentile(50.0),
        ..BuildOptions::default()
    };
    let whole = MotionGraph::build(real_db(&names), &options).unwrap();
    let db = real_db(&names);
    let search = MotionGraph::search_options(&db, &options).unwrap();
    let edges = candidate_edges(&db, &search).unwrap();
    // Parts in any order, each from its own copy of the database (as on another machine).
    let parts: Vec<_> = [2, 0, 3, 1]
        .into_iter()
        .map(|a| clip_candidates(&real_db(&names), &search, &edges, a, &Progress::new()).unwrap())
        .collect();
    let merged = merge_candidates(edges, parts);
    let local = find_candidates(&db, &search, &Progress::new()).unwrap();
    assert_eq!(merged.minima, local.minima);
    assert_eq!(merged.histogram.all, local.histogram.all);
    assert_eq!(merged.histogram.minima, local.histogram.minima);
    let split = MotionGraph::from_candidates(db, &options, merged).unwrap();
    assert_eq!(split.summary(), whole.summary());
    assert_eq!(split.structure().transitions, whole.structure().transitions);
    // Parts that do not fit the database are refused, not trusted.
    let db = real_db(&names);
    let mut bad = find_candidates(&db, &search, &Progress::new()).unwrap();
    bad.minima[0].j = 10_000;
    let e = MotionGraph::from_candidates(db, &options, bad)
        .unwrap_err()
        .to_string();
    assert!(e.contains("outside"), "{e}");
    assert!(clip_candidates(&real_db(&names), &search, &[1.0; 3], 0, &Progress::new()).is_err());
}

#[test]
fn a_build_plan_and_its_parts_travel_as_bytes() {
    use augmg_core::graph::{BuildPlan, SourceCandidates};
    use augmg_core::progress::Progress;

    let names = ["walk", "jump", "kick"];
    let options = BuildOptions::default();
    let whole = MotionGraph::build(real_db(&names), &options).unwrap();
    let bytes = BuildPlan::new(real_db(&names), &options)
        .unwrap()
        .to_bytes()
        .unwrap();
    let parts: Vec<Vec<u8>> = (0..3)
        .rev()
        .map(|a| {
            let plan = BuildPlan::from_bytes(&bytes).unwrap(); // a worker's own copy
            plan.part(a, &Progress::new()).unwrap().to_bytes().unwrap()
        })
        .collect();
    let decoded: Vec<_> = parts
        .iter()
        .map(|p| SourceCandidates::from_bytes(p).unwrap())
        .collect();
    let plan = BuildPlan::from_bytes(&bytes).unwrap();
    let graph = plan.finish(&options, decoded.clone()).unwrap();
    assert_eq!(graph.summary(), whole.summary());
    assert_eq!(graph.structure().transitions, whole.structure().transitions);
    // Missing or repeated parts, damaged bytes and the wrong kind are refused.
    let plan = || BuildPlan::from_bytes(&bytes).unwrap();
    let e = plan()
        .finish(&options, decoded[..2].to_vec())
        .unwrap_err()
        .to_string();
    assert!(e.contains("missing"), "{e}");
    let twice = vec![decoded[0].clone(), decoded[0].clone(), decoded[1].clone()];
    assert!(plan()
        .finish(&options, twice)
        .unwrap_err()
        .to_string()
        .contains("repeated"));
    let mut damaged = parts[0].clone();
    let last = damaged.len() - 1;
    damaged[last] ^= 1;
    assert!(SourceCandidates::from_bytes(&damaged)
        .unwrap_err()
        .to_string()
        .contains("damaged"));
    assert!(BuildPlan::from_bytes(&parts[0]).is_err());
}

/// CMU 01_01 and 01_03 (31 joints), resampled to 30 fps, in one database.
fn cmu_db() -> ClipDatabase {
    let dir = common::data_dir().join("mocap/cmu_cgspeed");
    let mut db = ClipDatabase::new(30.0).unwrap();
    for name in ["01_01", "01_03"] {
        let m = read_bvh(&dir.join(format!("{name}.bvh"))).unwrap();
        db.add(&m, FrameLabels::Whole(name.into())).unwrap();
    }
    db
}

fn selected(db: &ClipDatabase, options: &BuildOptions) -> (Vec<Transition>, f64) {
    let found = MotionGraph::candidates(db, options, &Progress::new()).unwrap();
    MotionGraph::select_transitions(db, options, &found).unwrap()
}

#[test]
fn a_height_threshold_is_the_rms_joint_distance_over_the_rest_height() {
    let db = cmu_db();
    let options = BuildOptions {
        threshold: Threshold::Height(0.05),
        ..Default::default()
    };
    let (kept, value) = selected(&db, &options);
    let motion = &db.clips()[0].motion;
    let weights = augmg_core::graph::default_weights(motion);
    let h = motion.skeleton().rest_extent(1);
    let want = 0.05 * 0.05 * h * h * 10.0 * weights.iter().sum::<f64>();
    assert!((value - want).abs() <= 1e-12 * want, "{value} vs {want}");
    assert!(!kept.is_empty() && kept.iter().all(|t| t.cost <= value));
}

#[test]
fn the_nearest_window_search_finds_the_all_pairs_transitions() {
    let db = cmu_db();
    for threshold in [Threshold::Height(0.03), Threshold::Height(0.06)] {
        let exact = BuildOptions {
            threshold,
            ..Default::default()
        };
        let near = BuildOptions {
            candidates: CandidateSearch::Nearest(NearestOptions::default()),
            ..exact.clone()
        };
        let (all, _) = selected(&db, &exact);
        let (found, _) = selected(&db, &near);
        let key = |t: &Transition| (t.from_clip, t.i, t.to_clip, t.j);
        let by_key: std::collections::HashMap<_, _> = all.iter().map(|t| (key(t), t)).collect();
        // Everything found is an all-pairs transition with the same cost and alignment.
        for t in &found {
            let e = by_key
                .get(&key(t))
                .unwrap_or_else(|| panic!("{t:?} is not all-pairs'"));
            assert_eq!((t.cost, t.alignment), (e.cost, e.alignment));
        }
        let recall = found.len() as f64 / all.len() as f64;
        assert!(
            all.len() > 100 && recall >= 0.99,
            "{threshold:?}: recall {recall} of {}",
            all.len()
        );
    }
}

#[test]
fn the_per_window_bound_keeps_the_cheapest_transitions_of_each_neighbourhood() {
    let db = cmu_db();
    let free = BuildOptions {
        threshold: Threshold::Height(0.06),
        ..Default::default()
    };
    let bounded = BuildOptions {
        per_window: Some(2),
        ..free.clone()
    };
    let (all, _) = selected(&db, &free);
    let (kept, _) = selected(&db, &bounded);
    // Brute force: group by (clip, i / k, target label), sort by cost, keep two.
    let mut groups: std::collections::BTreeMap<(usize, usize, u32), Vec<&Transition>> =
        Default::default();
    for t in &all {
        let label = db.clips()[t.to_clip].labels[t.j];
        groups
            .entry((t.from_clip, t.i / 10, label))
            .or_default()
            .push(t);
    }
    let mut want: Vec<_> = groups
        .into_values()
        .flat_map(|mut g| {
            g.sort_by(|a, b| a.cost.total_cmp(&b.cost));
            g.into_iter()
                .take(2)
                .map(|t| (t.from_clip, t.i, t.to_clip, t.j))
        })
        .collect();
    want.sort();
    let got: Vec<_> = kept
        .iter()
        .map(|t| (t.from_clip, t.i, t.to_clip, t.j))
        .collect();
    assert!(kept.len() < all.len());
    assert_eq!(got, want);
}

#[test]
fn the_nearest_window_search_refuses_a_percentile() {
    let options = BuildOptions {
        threshold: Threshold::Percentile(25.0),
        candidates: CandidateSearch::Nearest(NearestOptions::default()),
        ..Default::default()
    };
    let err = MotionGraph::build(cmu_db(), &options)
        .unwrap_err()
        .to_string();
    assert!(err.contains("percentile"), "{err}");
}

#[test]
fn the_nearest_window_search_takes_clips_shorter_than_the_window() {
    let mut db = ClipDatabase::new(30.0).unwrap();
    let m = clip("walk");
    db.add(&m.slice(0, 6).unwrap(), FrameLabels::Whole("a".into()))
        .unwrap();
    let options = BuildOptions {
        threshold: Threshold::Height(0.05),
        candidates: CandidateSearch::Nearest(NearestOptions::default()),
        ..Default::default()
    };
    let (kept, _) = selected(&db, &options);
    assert!(kept.is_empty());
}
