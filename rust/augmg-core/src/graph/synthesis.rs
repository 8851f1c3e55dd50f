//! Turning a path of edges into frames: clips placed by 2D rigid transforms, transitions
//! blended over k frames (root lerp after alignment, joint slerp, C1 weights).

use glam::{DQuat, DVec3};

use super::database::ClipDatabase;
use super::distance::Alignment;
use super::route::Route;
use super::structure::{EdgeKind, GraphStructure};
use super::transitions::Transition;
use crate::motion::slerp_shortest;

/// A floor-plane rigid transform: p -> R_y(theta) p + (x, 0, z).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FloorTransform {
    pub theta: f64,
    pub x: f64,
    pub z: f64,
}

impl FloorTransform {
    /// Applies the transform to a point.
    pub fn apply(&self, p: DVec3) -> DVec3 {
        self.yaw() * p + DVec3::new(self.x, 0.0, self.z)
    }

    /// The rotation part as a quaternion about +Y.
    pub fn yaw(&self) -> DQuat {
        DQuat::from_rotation_y(self.theta)
    }

    /// `self` after `inner`: p -> self(inner(p)).
    pub fn then_inner(&self, inner: &Alignment) -> FloorTransform {
        let t = self.yaw() * DVec3::new(inner.x0, 0.0, inner.z0);
        FloorTransform {
            theta: self.theta + inner.theta,
            x: self.x + t.x,
            z: self.z + t.z,
        }
    }
}

/// Weight of the source clip on blended frame p of k: 1 before the blend, 0 after, C1.
pub fn blend_weight(p: usize, k: usize) -> f64 {
    let s = (p + 1) as f64 / k as f64;
    2.0 * s * s * s - 3.0 * s * s + 1.0
}

/// Frames produced by a path: local translations and rotations (frame-major), and for
/// each frame its label id and the clip and frame it comes from (for blends: the source).
pub struct Frames {
    pub translations: Vec<DVec3>,
    pub rotations: Vec<DQuat>,
    pub labels: Vec<u32>,
    pub sources: Vec<(usize, usize)>,
    /// Output frame index where each transition of the path starts its blend.
    pub blend_starts: Vec<usize>,
    /// For blended frames, the (clip, frame) of the source and of the target pose.
    pub blended: Vec<Option<[(usize, usize); 2]>>,
}

fn push_frame(
    db: &ClipDatabase,
    clip: usize,
    frame: usize,
    place: &FloorTransform,
    t: &mut Vec<DVec3>,
    r: &mut Vec<DQuat>,
) {
    let motion = &db.clips()[clip].motion;
    let joints = motion.skeleton().joints();
    let (lt, lr) = (
        motion.frame_translations(frame),
        motion.frame_rotations(frame),
    );
    for (j, joint) in joints.iter().enumerate() {
        if joint.parent.is_none() {
            t.push(place.apply(lt[j]));
            r.push(place.yaw() * lr[j]);
        } else {
            t.push(lt[j]);
            r.push(lr[j]);
        }
    }
}

/// Appends blended frame `p` of transition `t`: the source placed by `place`, the target
/// by `target`.
fn push_blended(
    db: &ClipDatabase,
    t: &Transition,
    window: usize,
    p: usize,
    (place, target): (&FloorTransform, &FloorTransform),
    out: (&mut Vec<DVec3>, &mut Vec<DQuat>),
) {
    let (mut ta, mut ra, mut tb, mut rb) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    push_frame(
        db,
        t.from_clip,
        t.i + 1 - window + p,
        place,
        &mut ta,
        &mut ra,
    );
    push_frame(db, t.to_clip, t.j + p, target, &mut tb, &mut rb);
    let a = blend_weight(p, window);
    for j in 0..ta.len() {
        out.0.push(tb[j] + (ta[j] - tb[j]) * a);
        out.1.push(slerp_shortest(ra[j], rb[j], 1.0 - a));
    }
}

/// The k blended frames of transition `t` with the source placed at the identity.
pub fn render_blend(db: &ClipDatabase, t: &Transition, window: usize) -> (Vec<DVec3>, Vec<DQuat>) {
    let place = FloorTransform::default();
    let target = place.then_inner(&t.alignment);
    let (mut translations, mut rotations) = (Vec::new(), Vec::new());
    for p in 0..window {
        push_blended(
            db,
            t,
            window,
            p,
            (&place, &target),
            (&mut translations, &mut rotations),
        );
    }
    (translations, rotations)
}

/// The frames of a played route (frame-major local transforms).
pub struct RouteFrames {
    pub translations: Vec<DVec3>,
    pub rotations: Vec<DQuat>,
    /// (clip, frame) each output frame comes from (for blends: the nearer half's source).
    pub sources: Vec<(usize, usize)>,
    /// B's placement, where the path continues.
    pub end: FloorTransform,
}

/// A route played from `place`: the first blend (A placed by `place`, w by place then
/// first.alignment), w frames z0..z2-1, the second blend (B placed by w's placement then
/// second.alignment).
pub fn render_route(
    db: &ClipDatabase,
    route: &Route,
    window: usize,
    place: FloorTransform,
) -> RouteFrames {
    let w_place = place.then_inner(&route.first.alignment);
    let b_place = w_place.then_inner(&route.second.alignment);
    let (mut t, mut r, mut sources) = (Vec::new(), Vec::new(), Vec::new());
    let halves = |p: usize, tr: &Transition| {
        if 2 * p < window {
            (tr.from_clip, tr.i + 1 - window + p)
        } else {
            (tr.to_clip, tr.j + p)
        }
    };
    for p in 0..window {
        let pair = (&place, &w_place);
        push_blended(db, &route.first, window, p, pair, (&mut t, &mut r));
        sources.push(halves(p, &route.first));
    }
    for f in route.enter(window)..route.leave(window) {
        push_frame(db, route.via(), f, &w_place, &mut t, &mut r);
        sources.push((route.via(), f));
    }
    for p in 0..window {
        let pair = (&w_place, &b_place);
        push_blended(db, &route.second, window, p, pair, (&mut t, &mut r));
        sources.push(halves(p, &route.second));
    }
    RouteFrames {
        translations: t,
        rotations: r,
        sources,
        end: b_place,
    }
}

/// The (source, target) poses blended on frame `f` of a route (None on w's own frames).
fn route_blend_pair(route: &Route, window: usize, f: usize) -> Option<[(usize, usize); 2]> {
    let middle = route.leave(window) - route.enter(window);
    let (t, p) = if f < window {
        (&route.first, f)
    } else if f >= window + middle {
        (&route.second, f - window - middle)
    } else {
        return None;
    };
    Some([(t.from_clip, t.i + 1 - window + p), (t.to_clip, t.j + p)])
}

/// Plays `path` (edge indices) from `start` placement, stopping after `max_frames`.
pub fn render_path(
    db: &ClipDatabase,
    graph: &GraphStructure,
    window: usize,
    path: &[usize],
    start: FloorTransform,
    max_frames: usize,
) -> Frames {
    let mut out = Frames {
        translations: Vec::new(),
        rotations: Vec::new(),
        labels: Vec::new(),
        sources: Vec::new(),
        blend_starts: Vec::new(),
        blended: Vec::new(),
    };
    let mut place = start;
    'edges: for &e in path {
        let edge = graph.edges[e];
        match edge.kind {
            EdgeKind::Segment => {
                let node = graph.nodes[edge.from];
                for f in node.frame..node.frame + edge.frames {
                    if out.labels.len() >= max_frames {
                        break 'edges;
                    }
                    push_frame(
                        db,
                        node.clip,
                        f,
                        &place,
                        &mut out.translations,
                        &mut out.rotations,
                    );
                    out.labels.push(db.clips()[node.clip].labels[f]);
                    out.sources.push((node.clip, f));
                    out.blended.push(None);
                }
            }
            EdgeKind::Transition(ti) => {
                let t = graph.transitions[ti];
                let target = place.then_inner(&t.alignment);
                out.blend_starts.push(out.labels.len());
                for p in 0..window {
                    if out.labels.len() >= max_frames {
                        break 'edges;
                    }
                    let (fa, fb) = (t.i + 1 - window + p, t.j + p);
                    push_blended(
                        db,
                        &t,
                        window,
                        p,
                        (&place, &target),
                        (&mut out.translations, &mut out.rotations),
                    );
                    out.labels.push(graph.edge_label(db, &edge, p, window));
                    out.sources.push(if 2 * p < window {
                        (t.from_clip, fa)
                    } else {
                        (t.to_clip, fb)
                    });
                    out.blended.push(Some([(t.from_clip, fa), (t.to_clip, fb)]));
                }
                place = target;
            }
            EdgeKind::Augmented(ri) => {
                let route = &graph.routes[ri];
                let RouteFrames {
                    translations: t,
                    rotations: r,
                    sources,
                    end,
                } = render_route(db, route, window, place);
                let joints = t.len() / sources.len().max(1);
                let first = out.labels.len();
                let second = first + window + route.leave(window) - route.enter(window);
                out.blend_starts.push(first);
                if second < max_frames {
                    out.blend_starts.push(second);
                }
                for (f, source) in sources.into_iter().enumerate() {
                    if out.labels.len() >= max_frames {
                        break 'edges;
                    }
                    out.translations
                        .extend_from_slice(&t[f * joints..(f + 1) * joints]);
                    out.rotations
                        .extend_from_slice(&r[f * joints..(f + 1) * joints]);
                    out.labels.push(route.label(f, window));
                    out.sources.push(source);
                    out.blended.push(route_blend_pair(route, window, f));
                }
                place = end;
            }
        }
    }
    out
}
