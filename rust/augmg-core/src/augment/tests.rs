//! The enhanced distance against a brute-force search, route continuity, insertion,
//! save/load and walks, on DeepMimic walk, run and jump clips.

use std::collections::HashMap;
use std::path::PathBuf;

use super::*;
use crate::graph::{
    plan_walk, BuildOptions, ClipDatabase, DistanceInputs, EdgeKind, FrameLabels, MotionGraph,
    Node, PointCloud, Route, RouteUse, Threshold, WalkCosts,
};
use crate::motion::{read_bvh, Motion};

fn data() -> PathBuf {
    std::env::var_os("AUGMG_DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data"))
        .join("mocap/deepmimic/bvh")
}

fn clip(name: &str) -> Motion {
    read_bvh(&data().join(format!("humanoid3d_{name}.bvh"))).unwrap()
}

/// Walk and run cycles (looped) and the standing jump split into crouch / jump / land
/// (source frames at 60 fps); every walk -> jump local minimum is kept.
fn graph() -> MotionGraph {
    let mut db = ClipDatabase::new(30.0).unwrap();
    for name in ["walk", "run"] {
        let m = clip(name).looped(3, true).unwrap();
        db.add(&m, FrameLabels::Whole(name.into())).unwrap();
    }
    let segments = vec![
        (0, 40, "crouch".to_string()),
        (40, 80, "jump".to_string()),
        (80, 107, "land".to_string()),
    ];
    db.add(
        &clip("jump"),
        FrameLabels::Segments {
            segments,
            fallback: "crouch".into(),
        },
    )
    .unwrap();
    let options = BuildOptions {
        threshold: Threshold::Percentile(50.0),
        per_label: HashMap::from([
            (("walk".into(), "jump".into()), Threshold::Percentile(100.0)),
            (("land".into(), "walk".into()), Threshold::Percentile(100.0)),
        ]),
        ..Default::default()
    };
    MotionGraph::build(db, &options).unwrap()
}

fn options() -> AugmentOptions {
    AugmentOptions {
        max_enter: 6,
        max_leave: 5,
        responsiveness: 0.7,
        ..Default::default()
    }
}

fn sides() -> (Side, Side) {
    (Side::Label("walk".into()), Side::Label("jump".into()))
}

/// Crouch frames of the jump clip (clip 2) as references.
fn references() -> Vec<Reference> {
    [6, 8, 11, 40]
        .iter()
        .map(|&frame| Reference {
            clip: 2,
            frame,
            match_cost: 0.1,
        })
        .collect()
}

/// The minimum of the full expression over every x, y, (a, i), (b, j), from single entries.
fn brute_force(g: &MotionGraph, r: &Reference, opts: &AugmentOptions) -> Option<f64> {
    let db = g.database();
    let k = g.window();
    let clouds: Vec<PointCloud> = db
        .clips()
        .iter()
        .map(|c| PointCloud::new(&c.motion, g.weights()))
        .collect();
    let (walk, jump) = (db.label_id("walk").unwrap(), db.label_id("jump").unwrap());
    let plain = g.plain_structure();
    let nw = clouds[r.clip].frames;
    let mut enter = Vec::new(); // (x, D)
    for x in 0..=opts.max_enter {
        let Some(z0) = r.frame.checked_sub(x).filter(|&z0| z0 >= k) else {
            continue;
        };
        for (a, ca) in clouds.iter().enumerate() {
            let inputs = DistanceInputs::new(ca, &clouds[r.clip], k).unwrap();
            for i in k - 1..ca.frames {
                let node = Node {
                    clip: a,
                    frame: i + 1 - k,
                };
                if db.clips()[a].labels[i] == walk && plain.covers(node) {
                    enter.push((x, inputs.entry(i, z0 - k).unwrap().0));
                }
            }
        }
    }
    let mut leave = Vec::new(); // (y, D)
    for y in 0..=opts.max_leave {
        let z2 = r.frame + y;
        if z2 + k > nw {
            continue;
        }
        for (b, cb) in clouds.iter().enumerate() {
            let inputs = DistanceInputs::new(&clouds[r.clip], cb, k).unwrap();
            for j in 0..(cb.frames + 1).saturating_sub(k) {
                let node = Node {
                    clip: b,
                    frame: j + k,
                };
                if db.clips()[b].labels[j] == jump && plain.covers(node) {
                    leave.push((y, inputs.entry(z2 + k - 1, j).unwrap().0));
                }
            }
        }
    }
    let tau = g.summary().threshold;
    let per_frame = opts.responsiveness * tau / db.fps();
    let mut best: Option<f64> = None;
    for &(x, d1) in &enter {
        for &(y, d2) in &leave {
            let total =
                d1 + d2 + per_frame * (x + y) as f64 + opts.match_weight * tau * r.match_cost;
            if best.is_none_or(|b| total < b) {
                best = Some(total);
            }
        }
    }
    best
}

#[test]
fn augment_enhanced_distance_equals_brute_force() {
    let g = graph();
    let mut opts = options();
    opts.match_weight = 0.3;
    let (from, to) = sides();
    let routes = enhanced_candidates(&g, &references(), &from, &to, &opts).unwrap();
    assert!(!routes.is_empty());
    for r in &references() {
        let expected = brute_force(&g, r, &opts);
        let got = routes.iter().find(|c| {
            c.reference
                == Node {
                    clip: r.clip,
                    frame: r.frame,
                }
        });
        match (expected, got) {
            (None, None) => {}
            (Some(e), Some(route)) => {
                let c = route.cost;
                eprintln!("reference {}: total {} (brute force {e})", r.frame, c.total);
                assert!(
                    (c.total - e).abs() <= 1e-9 * e.max(1.0),
                    "{} vs {e}",
                    c.total
                );
                let k = g.window();
                let x = r.frame - route.enter(k);
                let y = route.leave(k) - r.frame;
                assert!(x <= opts.max_enter && y <= opts.max_leave);
                let terms = c.enter
                    + c.leave
                    + c.responsiveness
                    + 0.3 * g.summary().threshold * c.match_cost;
                assert!((terms - c.total).abs() <= 1e-9 * c.total.max(1.0));
            }
            other => panic!(
                "reference {}: brute force and search disagree: {other:?}",
                r.frame
            ),
        }
    }
    let totals: Vec<f64> = routes.iter().map(|r| r.cost.total).collect();
    assert!(
        totals.windows(2).all(|w| w[0] <= w[1]),
        "sorted: {totals:?}"
    );
}

fn best_route(g: &MotionGraph) -> Route {
    let (from, to) = sides();
    enhanced_candidates(g, &references(), &from, &to, &options()).unwrap()[0]
}

/// Root positions and heading of every frame.
fn roots(m: &Motion) -> Vec<(glam::DVec3, f64)> {
    let n = m.joint_count();
    let world = m.world_positions();
    (0..m.frame_count())
        .map(|f| {
            (
                world[f * n],
                crate::motion::heading(m.frame_rotations(f)[0]),
            )
        })
        .collect()
}

fn angle(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(std::f64::consts::TAU);
    d.min(std::f64::consts::TAU - d)
}

#[test]
fn augment_route_blends_join_w_without_a_jump() {
    let g = graph();
    let route = best_route(&g);
    let k = g.window();
    let lead = 3;
    let (m, pre) = g.route_clip(&route, lead).unwrap();
    assert_eq!(pre, lead);
    assert_eq!(m.frame_count(), 2 * lead + route.frames(k));
    let out = roots(&m);
    let native = |clip: usize, f: usize| {
        let r = roots(&g.database().clips()[clip].motion);
        ((r[f + 1].0 - r[f].0).length(), angle(r[f + 1].1, r[f].1))
    };
    let step = |f: usize| {
        (
            (out[f + 1].0 - out[f].0).length(),
            angle(out[f + 1].1, out[f].1),
        )
    };
    // Pure w frames: the first blend's last frame (weight 0 on A) through z2 - 1.
    let (z0, z2) = (route.enter(k), route.leave(k));
    for (o, f) in (pre + k - 1..pre + k + z2 - z0 - 1).zip(z0 - 1..) {
        let (a, b) = (step(o), native(route.via(), f));
        assert!(
            (a.0 - b.0).abs() < 1e-9 && (a.1 - b.1).abs() < 1e-9,
            "w frame {f}: {a:?} vs {b:?}"
        );
    }
    // The second blend ends on B at j+k-1; the lead-out continues B from j+k.
    let last = pre + route.frames(k) - 1;
    let (a, b) = (
        step(last),
        native(route.second.to_clip, route.second.j + k - 1),
    );
    assert!(
        (a.0 - b.0).abs() < 1e-9 && (a.1 - b.1).abs() < 1e-9,
        "into B: {a:?} vs {b:?}"
    );
    // No step anywhere exceeds twice the largest step of the three source clips.
    let clips = [route.first.from_clip, route.via(), route.second.to_clip];
    let (mut move_max, mut turn_max) = (0.0f64, 0.0f64);
    for c in clips {
        let r = roots(&g.database().clips()[c].motion);
        for f in 0..r.len() - 1 {
            move_max = move_max.max((r[f + 1].0 - r[f].0).length());
            turn_max = turn_max.max(angle(r[f + 1].1, r[f].1));
        }
    }
    for f in 0..out.len() - 1 {
        let (d, t) = step(f);
        assert!(
            d <= 2.0 * move_max,
            "frame {f}: root moves {d}, clips at most {move_max}"
        );
        assert!(
            t <= 2.0 * turn_max + 1e-6,
            "frame {f}: root turns {t}, clips at most {turn_max}"
        );
    }
}

#[test]
fn augment_insert_discard_save_load_and_walk() {
    let mut g = graph();
    let plain = g.structure().clone();
    let route = best_route(&g);
    let id = g.add_augmented(route).unwrap();
    assert_eq!(g.augmented().len(), 1);
    assert_eq!(g.augmented()[0].route, route);
    let s = g.structure();
    assert_eq!(s.transitions, plain.transitions);
    assert!(s.nodes.len() >= plain.nodes.len());
    assert_eq!(
        s.components().len(),
        plain.components().len(),
        "still one component"
    );
    let aug = s
        .edges
        .iter()
        .filter(|e| matches!(e.kind, EdgeKind::Augmented(_)))
        .count();
    assert_eq!(aug, 1);

    // Forced, a walk -> jump request takes the route.
    let db = g.database();
    let (walk, jump) = (db.label_id("walk").unwrap(), db.label_id("jump").unwrap());
    let target: Vec<u32> = [vec![walk; 60], vec![jump; 25]].concat();
    let costs = WalkCosts {
        augmented: RouteUse::Force,
        ..Default::default()
    };
    let plan = plan_walk(g.structure(), db, g.window(), &target, costs, 1).unwrap();
    let used = plan
        .edges
        .iter()
        .any(|&e| matches!(g.structure().edges[e].kind, EdgeKind::Augmented(_)));
    assert!(used, "forced walk did not take the augmented transition");

    // Save and load keep it; a version 1 file (the same bytes without the augmented
    // list and id counter) still loads, without augmented transitions.
    let dir = std::env::temp_dir().join(format!("augmg-augment-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("g.augmg");
    g.save(&path).unwrap();
    let back = MotionGraph::load(&path).unwrap();
    assert_eq!(back.augmented(), g.augmented());
    assert_eq!(back.structure().edges, g.structure().edges);
    assert_eq!(back.structure().routes, g.structure().routes);

    let removed = g.discard_augmented(id).unwrap();
    assert_eq!(removed.route, route);
    assert!(g.discard_augmented(id).is_err());
    assert_eq!(g.structure().nodes, plain.nodes);
    assert_eq!(g.structure().edges, plain.edges);
    assert_eq!(g.structure().transitions, plain.transitions);
    assert!(g.structure().routes.is_empty());

    let mut without = MotionGraph::load(&path).unwrap();
    without.discard_augmented(id).unwrap();
    without.save(&path).unwrap();
    let saved = std::fs::read(&path).unwrap();
    // Version 1: the graph's own layout (magic, version, no checksum) around the container's
    // body (after its 27-byte header) without the empty list (0) and id counter (1) at the end.
    let mut bytes = b"AUGMGGRF".to_vec();
    bytes.extend_from_slice(&1u32.to_le_bytes());
    bytes.extend_from_slice(&saved[27..saved.len() - 2]);
    let v1 = dir.join("v1.augmg");
    std::fs::write(&v1, bytes).unwrap();
    let old = MotionGraph::load(&v1).unwrap();
    assert!(old.augmented().is_empty());
    assert_eq!(old.structure().edges, plain.edges);
    // Version 3: the graph's own layout with a CRC-32 of the body.
    let body = &saved[27..];
    let mut bytes = b"AUGMGGRF".to_vec();
    bytes.extend_from_slice(&3u32.to_le_bytes());
    bytes.extend_from_slice(&crc32fast::hash(body).to_le_bytes());
    bytes.extend_from_slice(body);
    let v3 = dir.join("v3.augmg");
    std::fs::write(&v3, bytes).unwrap();
    assert_eq!(
        MotionGraph::load(&v3).unwrap().structure().edges,
        plain.edges
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn augment_rejects_routes_off_the_graph() {
    let mut g = graph();
    let mut route = best_route(&g);
    route.second.to_clip = 99;
    assert!(g.add_augmented(route).is_err());
    let bad = Side::Label("swim".into());
    let err = enhanced_candidates(&g, &references(), &bad, &sides().1, &options());
    assert!(err.is_err());
}

#[test]
fn augment_blend_alignments_hold_in_clip_coordinates() {
    // D is sum w |p_a - T p_b|^2 over the window's joints; with T in the clips' own world
    // coordinates (as synthesis applies it) the sum from world positions equals D.
    let g = graph();
    let route = best_route(&g);
    let k = g.window();
    for t in [route.first, route.second] {
        let (ma, mb) = (
            &g.database().clips()[t.from_clip].motion,
            &g.database().clips()[t.to_clip].motion,
        );
        let (wa, wb, n) = (ma.world_positions(), mb.world_positions(), ma.joint_count());
        let place = crate::graph::FloorTransform::default().then_inner(&t.alignment);
        let mut sum = 0.0;
        for p in 0..k {
            let (fa, fb) = (t.i + 1 - k + p, t.j + p);
            for (j, w) in g.weights().iter().enumerate() {
                sum += w * (wa[fa * n + j] - place.apply(wb[fb * n + j])).length_squared();
            }
        }
        assert!(
            (sum - t.cost).abs() <= 1e-8 * t.cost.max(1.0),
            "{sum} vs D {}",
            t.cost
        );
    }
}
