//! Walks: the cheapest path that plays a label sequence with given durations (exact
//! dynamic programming over (node, frame)), and seeded random walks.
// Readers of user files and the walk code: no unwrap, expect or panic (issue 18's audit).
#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)
)]

use super::database::ClipDatabase;
use super::structure::{EdgeKind, GraphStructure};
use crate::graph::GraphError;
use crate::rng::SplitMix64;

/// Knobs of the label-following search.
#[derive(Clone, Copy, Debug, serde::Serialize, serde::Deserialize)]
pub struct WalkCosts {
    /// Cost of one output frame whose label differs from the requested one.
    pub mismatch: f64,
    /// Cost of the dearest transition in the graph, in mismatched frames; cheaper
    /// transitions cost proportionally less.
    pub transition: f64,
    /// How two-part (augmented) transitions compete with plain ones.
    pub augmented: RouteUse,
}

/// How a walk uses the graph's augmented transitions A -> w -> B.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum RouteUse {
    /// Costed like two plain transitions: `transition * (enter + leave) / dearest`.
    #[default]
    Cost,
    /// Free of transition cost, so any A -> B change the timing allows takes one.
    Prefer,
    /// `Prefer`, and every A -> B change that some route makes must take a route: plain
    /// edges that would change A to B (inside the edge or at its start node) are removed.
    Force,
}

impl Default for WalkCosts {
    fn default() -> Self {
        WalkCosts {
            mismatch: 1.0,
            transition: 0.5,
            augmented: RouteUse::Cost,
        }
    }
}

/// Per edge: true when `Force` removes it (a plain edge making a change some route makes).
fn forced_out(
    graph: &GraphStructure,
    db: &ClipDatabase,
    runs: &[Vec<(usize, usize, u32)>],
) -> Vec<bool> {
    let pairs: Vec<(u32, u32)> = graph
        .routes
        .iter()
        .map(|r| (r.from_label, r.to_label))
        .collect();
    graph
        .edges
        .iter()
        .zip(runs)
        .map(|(e, runs)| {
            if matches!(e.kind, EdgeKind::Augmented(_)) {
                return false;
            }
            let start = graph.nodes[e.from];
            let before = (start.frame > 0).then(|| db.clips()[start.clip].labels[start.frame - 1]);
            let labels: Vec<u32> = before.into_iter().chain(runs.iter().map(|r| r.2)).collect();
            labels.windows(2).any(|w| pairs.contains(&(w[0], w[1])))
        })
        .collect()
}

/// A planned walk: edge indices from `start`, its total cost and mismatched frames.
#[derive(Clone, Debug)]
pub struct WalkPlan {
    pub start: usize,
    pub edges: Vec<usize>,
    pub cost: f64,
}

/// Largest (frames x nodes) table searched at once; longer requests go in chunks.
const MAX_CELLS: usize = 30_000_000;

/// Label runs of an edge: (offset, length, label).
fn edge_runs(
    graph: &GraphStructure,
    db: &ClipDatabase,
    window: usize,
) -> Vec<Vec<(usize, usize, u32)>> {
    graph
        .edges
        .iter()
        .map(|e| {
            let mut runs: Vec<(usize, usize, u32)> = Vec::new();
            for f in 0..e.frames {
                let l = graph.edge_label(db, e, f, window);
                match runs.last_mut() {
                    Some(r) if r.2 == l => r.1 += 1,
                    _ => runs.push((f, 1, l)),
                }
            }
            runs
        })
        .collect()
}

/// The cheapest path whose frames carry `target` labels (one label id per output frame).
/// `seed` breaks ties between equally good starts.
pub fn plan_walk(
    graph: &GraphStructure,
    db: &ClipDatabase,
    window: usize,
    target: &[u32],
    costs: WalkCosts,
    seed: u64,
) -> Result<WalkPlan, GraphError> {
    let nodes = graph.nodes.len();
    if nodes == 0 || graph.edges.is_empty() {
        return Err(GraphError::Invalid(
            "the motion graph is empty: no transitions survived pruning".into(),
        ));
    }
    if target.is_empty() {
        return Err(GraphError::Invalid(
            "a walk needs at least one frame".into(),
        ));
    }
    let runs = edge_runs(graph, db, window);
    // Transition costs are scaled by the dearest transition (about the threshold), so a
    // transition never costs more than `costs.transition` mismatched frames.
    let dearest = graph
        .transitions
        .iter()
        .map(|t| t.cost)
        .fold(0.0, f64::max)
        .max(1e-12);
    let removed = match costs.augmented {
        RouteUse::Force => forced_out(graph, db, &runs),
        _ => vec![false; graph.edges.len()],
    };
    let penalty: Vec<f64> = graph
        .edges
        .iter()
        .zip(&removed)
        .map(|(e, &gone)| match e.kind {
            _ if gone => f64::INFINITY,
            EdgeKind::Segment => 0.0,
            EdgeKind::Transition(t) => costs.transition * graph.transitions[t].cost / dearest,
            EdgeKind::Augmented(r) => match costs.augmented {
                RouteUse::Cost => {
                    let c = graph.routes[r].cost;
                    costs.transition * (c.enter + c.leave) / dearest
                }
                RouteUse::Prefer | RouteUse::Force => 0.0,
            },
        })
        .collect();
    let labels = db.label_names().len();
    let chunk = (MAX_CELLS / nodes).max(1);
    let mut rng = SplitMix64::new(seed);
    let mut plan = WalkPlan {
        start: usize::MAX,
        edges: Vec::new(),
        cost: 0.0,
    };
    let mut t0 = 0;
    let mut at: Option<usize> = None;
    while t0 < target.len() {
        let part = &target[t0..(t0 + chunk).min(target.len())];
        // mism[l][t]: frames before t in this chunk whose target is not l.
        let mism: Vec<Vec<u32>> = (0..labels as u32)
            .map(|l| {
                let mut v = Vec::with_capacity(part.len() + 1);
                v.push(0);
                for &x in part {
                    v.push(v.last().copied().unwrap_or(0) + u32::from(x != l));
                }
                v
            })
            .collect();
        let edge_cost = |e: usize, t: usize| -> f64 {
            let mut c = penalty[e];
            for &(off, len, l) in &runs[e] {
                let (a, b) = ((t + off).min(part.len()), (t + off + len).min(part.len()));
                c += costs.mismatch * f64::from(mism[l as usize][b] - mism[l as usize][a]);
            }
            c
        };
        let cells = part.len() * nodes;
        let mut best = vec![f64::INFINITY; cells];
        let mut back = vec![u32::MAX; cells];
        match at {
            Some(n) => best[n] = 0.0,
            None => {
                for b in best.iter_mut().take(nodes) {
                    *b = 1e-6 * rng.next_f64();
                }
            }
        }
        let mut finish: Option<(f64, usize, usize)> = None; // (cost, t, edge)
        for t in 0..part.len() {
            for n in 0..nodes {
                let here = best[t * nodes + n];
                if !here.is_finite() {
                    continue;
                }
                for &e in &graph.out_edges[n] {
                    if removed[e] {
                        continue;
                    }
                    let c = here + edge_cost(e, t);
                    let t2 = t + graph.edges[e].frames;
                    if t2 >= part.len() {
                        if finish.is_none_or(|(fc, _, _)| c < fc) {
                            finish = Some((c, t, e));
                        }
                    } else {
                        let cell = t2 * nodes + graph.edges[e].to;
                        if c < best[cell] {
                            best[cell] = c;
                            back[cell] = e as u32;
                        }
                    }
                }
            }
        }
        let (cost, mut t, last) = finish.ok_or_else(|| {
            GraphError::Invalid(
                "no walk plays the requested frames: forcing augmented transitions removed \
                 every way on"
                    .into(),
            )
        })?;
        let mut chunk_edges = vec![last];
        let mut n = graph.edges[last].from;
        while back[t * nodes + n] != u32::MAX {
            let e = back[t * nodes + n] as usize;
            chunk_edges.push(e);
            t -= graph.edges[e].frames;
            n = graph.edges[e].from;
        }
        chunk_edges.reverse();
        if at.is_none() {
            plan.start = n;
        }
        plan.cost += cost;
        let played: usize = chunk_edges.iter().map(|&e| graph.edges[e].frames).sum();
        at = Some(graph.edges[last].to);
        plan.edges.extend(chunk_edges);
        t0 += played;
    }
    Ok(plan)
}

/// A random walk of at least `frames` frames from a random node, choosing edges uniformly.
pub fn random_walk(
    graph: &GraphStructure,
    frames: usize,
    seed: u64,
) -> Result<WalkPlan, GraphError> {
    if graph.nodes.is_empty() || graph.edges.is_empty() {
        return Err(GraphError::Invalid(
            "the motion graph is empty: no transitions survived pruning".into(),
        ));
    }
    let mut rng = SplitMix64::new(seed);
    let start = rng.below(graph.nodes.len());
    let mut n = start;
    let mut played = 0;
    let mut edges = Vec::new();
    while played < frames {
        let out = &graph.out_edges[n];
        let e = out[rng.below(out.len())];
        edges.push(e);
        played += graph.edges[e].frames;
        n = graph.edges[e].to;
    }
    Ok(WalkPlan {
        start,
        edges,
        cost: 0.0,
    })
}
