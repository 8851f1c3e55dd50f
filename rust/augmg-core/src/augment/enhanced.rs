//! The enhanced distance (thesis eq. 16, Fig. 15; docs/DESIGN.md §4) of candidate reference points.
//!
//! For a reference w_z (frame z of clip w) and offsets 0 <= x <= X, 0 <= y <= Y, the
//! enhancement nodes are z0 = z - x (where the path is fully in w) and z2 = z + y (where it
//! starts leaving w). With the graph's window k, joint weights and floor alignment:
//!
//!   E(w_z) = min over x, y, (a, i), (b, j) of
//!            D_aw(i, z0 - k) + D_wb(z2 + k - 1, j) + lambda * tau * (x + y) / fps
//!            + mu * tau * c2d(w_z)
//!
//! D_aw(i, z0 - k) compares A frames i-k+1..=i with w frames z0-k..=z0-1 (the blend into w
//! ends at z0) and D_wb(z2 + k - 1, j) compares w frames z2..=z2+k-1 with B frames
//! j..=j+k-1 (the blend out of w starts at z2), both the graph's own `DistanceInputs`
//! entries. i ranges over frames of A-side clips whose departure node i-k+1 lies on the
//! pruned graph, j over B-side frames whose arrival node j+k does; tau is the graph's
//! transition threshold, so lambda and mu are free of units; c2d is the 2D match cost. The
//! thesis writes the blends as alpha_i..alpha_{i+k} with omega_{z-k}..omega_z; this follows
//! the graph's window convention instead (docs/docs/DESIGN.md §4). The terms separate, so the x and y
//! searches run apart; each is one band of distances between the A (or B) clips and a
//! slice of w of X + k (or Y + k) frames, never an N x N matrix.

use rayon::prelude::*;

use super::options::{AugmentOptions, Side};
use crate::graph::GraphError;
use crate::graph::{
    DistanceInputs, EdgeKind, MotionGraph, Node, PointCloud, Route, RouteCost, Transition,
};

/// A candidate reference point: frame `frame` of graph clip `clip` and its 2D match cost.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reference {
    pub clip: usize,
    pub frame: usize,
    pub match_cost: f64,
}

/// The cheapest blend found for one enhancement node: D and the other clip's frame.
#[derive(Clone, Copy, Debug)]
struct Best {
    d: f64,
    clip: usize,
    frame: usize,
}

/// What the per-reference search shares.
struct Search<'a, F, G> {
    graph: &'a MotionGraph,
    clouds: Vec<PointCloud>,
    /// covered[c][f]: node (c, f) lies on a segment of the pruned graph.
    covered: Vec<Vec<bool>>,
    from: F,
    to: G,
    opts: &'a AugmentOptions,
    /// Cost of one frame spent in w: lambda * tau / fps.
    per_frame: f64,
    tau: f64,
}

/// Candidates for every reference with a feasible route, cheapest total first (ties by
/// reference clip and frame). References without room for the blends are skipped.
pub fn enhanced_candidates(
    graph: &MotionGraph,
    references: &[Reference],
    from: &Side,
    to: &Side,
    opts: &AugmentOptions,
) -> Result<Vec<Route>, GraphError> {
    opts.check()?;
    let db = graph.database();
    for r in references {
        if db
            .clips()
            .get(r.clip)
            .is_none_or(|c| r.frame >= c.motion.frame_count())
        {
            return Err(GraphError::Invalid(format!(
                "reference frame {} of clip {} is outside the graph's clips",
                r.frame, r.clip
            )));
        }
    }
    let threshold = graph.summary().threshold;
    let tau = if threshold.is_finite() && threshold > 0.0 {
        threshold
    } else {
        1.0
    };
    let search = Search {
        graph,
        clouds: db
            .clips()
            .iter()
            .map(|c| PointCloud::new(&c.motion, graph.weights()))
            .collect(),
        covered: coverage(graph),
        from: from.resolve(db)?,
        to: to.resolve(db)?,
        opts,
        per_frame: opts.responsiveness * tau / db.fps(),
        tau,
    };
    let found: Vec<Option<Route>> = references
        .par_iter()
        .map(|r| search.route(r))
        .collect::<Result<_, _>>()?;
    let mut routes: Vec<Route> = found.into_iter().flatten().collect();
    routes.sort_by(|a, b| {
        a.cost
            .total
            .total_cmp(&b.cost.total)
            .then((a.reference.clip, a.reference.frame).cmp(&(b.reference.clip, b.reference.frame)))
    });
    Ok(routes)
}

/// Per clip and frame (0..=frames): whether the node lies on a segment of the pruned graph.
fn coverage(graph: &MotionGraph) -> Vec<Vec<bool>> {
    let plain = graph.plain_structure();
    let mut out: Vec<Vec<bool>> = graph
        .database()
        .clips()
        .iter()
        .map(|c| vec![false; c.motion.frame_count() + 1])
        .collect();
    for e in plain.edges.iter().filter(|e| e.kind == EdgeKind::Segment) {
        let (a, b) = (plain.nodes[e.from], plain.nodes[e.to]);
        out[a.clip][a.frame..=b.frame]
            .iter_mut()
            .for_each(|c| *c = true);
    }
    out
}

/// The offset 0..len whose cost plus `per_frame` * offset is least (the smallest on ties).
fn cheapest(best: &[Option<Best>], per_frame: f64) -> Option<(usize, Best)> {
    let mut out: Option<(usize, Best, f64)> = None;
    for (x, b) in best.iter().enumerate() {
        if let Some(b) = b {
            let c = b.d + per_frame * x as f64;
            if out.is_none_or(|o| c < o.2) {
                out = Some((x, *b, c));
            }
        }
    }
    out.map(|(x, b, _)| (x, b))
}

fn keep_min(slot: &mut Option<Best>, d: f64, clip: usize, frame: usize) {
    if d.is_finite() && slot.is_none_or(|s| d < s.d) {
        *slot = Some(Best { d, clip, frame });
    }
}

impl<F, G> Search<'_, F, G>
where
    F: Fn(usize, usize) -> bool + Sync,
    G: Fn(usize, usize) -> bool + Sync,
{
    fn window(&self) -> usize {
        self.graph.window()
    }

    fn slice(&self, clip: usize, start: usize, end: usize) -> Result<PointCloud, GraphError> {
        let m = self.graph.database().clips()[clip]
            .motion
            .slice(start, end)?;
        Ok(PointCloud::new(&m, self.graph.weights()))
    }

    /// best[x]: the cheapest blend from an A-side frame into w ending at z0 = z - x.
    fn entering(&self, w: usize, z: usize) -> Result<Vec<Option<Best>>, GraphError> {
        let k = self.window();
        let lo = z.saturating_sub(self.opts.max_enter).max(k);
        if lo > z {
            return Ok(Vec::new());
        }
        let part = self.slice(w, lo - k, z)?;
        let mut best = vec![None; z - lo + 1];
        for (a, cloud) in self.clouds.iter().enumerate() {
            let inputs = DistanceInputs::new(cloud, &part, k)?;
            let band = inputs.band(0, cloud.frames);
            for i in k - 1..cloud.frames {
                if !(self.from)(a, i) || !self.covered[a][i + 1 - k] {
                    continue;
                }
                for (x, slot) in best.iter_mut().enumerate() {
                    keep_min(slot, band.at(i, z - x - lo), a, i);
                }
            }
        }
        Ok(best)
    }

    /// best[y]: the cheapest blend out of w starting at z2 = z + y into a B-side frame.
    fn leaving(&self, w: usize, z: usize) -> Result<Vec<Option<Best>>, GraphError> {
        let k = self.window();
        let nw = self.clouds[w].frames;
        if nw < k || z + k > nw {
            return Ok(Vec::new());
        }
        let hi = (z + self.opts.max_leave).min(nw - k);
        let part = self.slice(w, z, hi + k)?;
        let mut best = vec![None; hi - z + 1];
        for (b, cloud) in self.clouds.iter().enumerate() {
            let inputs = DistanceInputs::new(&part, cloud, k)?;
            let band = inputs.band(k - 1, hi - z + 1);
            for j in 0..(cloud.frames + 1).saturating_sub(k) {
                if !(self.to)(b, j) || !self.covered[b][j + k] {
                    continue;
                }
                for (y, slot) in best.iter_mut().enumerate() {
                    keep_min(slot, band.at(y + k - 1, j), b, j);
                }
            }
        }
        Ok(best)
    }

    /// The exact D and alignment of entry (i, j) between two graph clips.
    fn transition(&self, a: usize, i: usize, b: usize, j: usize) -> Result<Transition, GraphError> {
        let inputs = DistanceInputs::new(&self.clouds[a], &self.clouds[b], self.window())?;
        let (cost, alignment) = inputs
            .entry(i, j)
            .ok_or_else(|| GraphError::Invalid(format!("entry ({i}, {j}) does not fit")))?;
        Ok(Transition {
            from_clip: a,
            i,
            to_clip: b,
            j,
            cost,
            alignment,
        })
    }

    fn route(&self, r: &Reference) -> Result<Option<Route>, GraphError> {
        let (w, z, k) = (r.clip, r.frame, self.window());
        let (Some((x, inb)), Some((y, outb))) = (
            cheapest(&self.entering(w, z)?, self.per_frame),
            cheapest(&self.leaving(w, z)?, self.per_frame),
        ) else {
            return Ok(None);
        };
        let (z0, z2) = (z - x, z + y);
        let first = self.transition(inb.clip, inb.frame, w, z0 - k)?;
        let second = self.transition(w, z2 + k - 1, outb.clip, outb.frame)?;
        let labels = |c: usize, f: usize| self.graph.database().clips()[c].labels[f];
        let responsiveness = self.per_frame * (x + y) as f64;
        let total = first.cost
            + second.cost
            + responsiveness
            + self.opts.match_weight * self.tau * r.match_cost;
        Ok(Some(Route {
            from_label: labels(inb.clip, inb.frame),
            to_label: labels(outb.clip, outb.frame),
            reference: Node { clip: w, frame: z },
            first,
            second,
            cost: RouteCost {
                enter: first.cost,
                leave: second.cost,
                responsiveness,
                match_cost: r.match_cost,
                total,
            },
        }))
    }
}
