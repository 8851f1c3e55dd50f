//! The graph itself: nodes are cut points in clips, edges are clip segments or
//! transitions; pruned to its largest strongly connected component.

use std::collections::BTreeSet;

use petgraph::algo::tarjan_scc;
use petgraph::graph::DiGraph;

use super::database::ClipDatabase;
use super::route::Route;
use super::transitions::Transition;

/// A cut point: frame `frame` of clip `clip`.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
pub struct Node {
    pub clip: usize,
    pub frame: usize,
}

/// What an edge plays.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum EdgeKind {
    /// Frames `from.frame..to.frame` of one clip.
    Segment,
    /// The k blended frames of `transitions[index]`.
    Transition(usize),
    /// The two blends and the w frames of `routes[index]`.
    Augmented(usize),
}

/// A directed edge between node indices.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Edge {
    pub from: usize,
    pub to: usize,
    pub kind: EdgeKind,
    /// Frames the edge plays.
    pub frames: usize,
}

/// Nodes, edges and the transitions they use.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct GraphStructure {
    pub nodes: Vec<Node>,
    pub edges: Vec<Edge>,
    pub transitions: Vec<Transition>,
    /// Outgoing edge indices per node.
    pub out_edges: Vec<Vec<usize>>,
    /// Two-part transitions of `Augmented` edges; derived from the graph's augmented list,
    /// never saved (a saved structure holds plain edges only).
    #[serde(skip)]
    pub routes: Vec<Route>,
}

impl GraphStructure {
    /// Builds nodes at clip starts and ends, at every transition's departure (the first
    /// blended source frame i-k+1) and arrival (j+k, the first target frame after the
    /// blend), and wherever a clip's label changes; then segment and transition edges.
    pub fn build(db: &ClipDatabase, transitions: &[Transition], window: usize) -> GraphStructure {
        let mut cuts: Vec<BTreeSet<usize>> = db
            .clips()
            .iter()
            .map(|c| {
                let n = c.motion.frame_count();
                let mut s: BTreeSet<usize> = [0, n].into_iter().collect();
                s.extend((1..n).filter(|&f| c.labels[f] != c.labels[f - 1]));
                s
            })
            .collect();
        for t in transitions {
            cuts[t.from_clip].insert(t.i + 1 - window);
            cuts[t.to_clip].insert(t.j + window);
        }
        let mut nodes = Vec::new();
        for (clip, frames) in cuts.iter().enumerate() {
            nodes.extend(frames.iter().map(|&frame| Node { clip, frame }));
        }
        let index = |n: Node| nodes.binary_search(&n).expect("cut point is a node");
        let mut edges = Vec::new();
        for w in nodes.windows(2) {
            if w[0].clip == w[1].clip {
                edges.push(Edge {
                    from: index(w[0]),
                    to: index(w[1]),
                    kind: EdgeKind::Segment,
                    frames: w[1].frame - w[0].frame,
                });
            }
        }
        for (ti, t) in transitions.iter().enumerate() {
            edges.push(Edge {
                from: index(Node {
                    clip: t.from_clip,
                    frame: t.i + 1 - window,
                }),
                to: index(Node {
                    clip: t.to_clip,
                    frame: t.j + window,
                }),
                kind: EdgeKind::Transition(ti),
                frames: window,
            });
        }
        GraphStructure::from_parts(nodes, edges, transitions.to_vec())
    }

    /// Checks a structure read from a file against its clips: nodes inside the clips, each
    /// edge between the nodes it plays (a segment within one clip, a transition from the
    /// start of its first blend window to the end of its second, inside both clips), the
    /// out-edge lists those of the edges, and a way on from every node.
    pub(crate) fn check(&self, db: &ClipDatabase, window: usize) -> Result<(), String> {
        let len = |c: usize| db.clips().get(c).map(|c| c.motion.frame_count());
        for (k, n) in self.nodes.iter().enumerate() {
            if len(n.clip).is_none_or(|l| n.frame > l) {
                return Err(format!(
                    "node {k} (clip {}, frame {}) is outside the clips",
                    n.clip, n.frame
                ));
            }
        }
        for (k, t) in self.transitions.iter().enumerate() {
            let (Some(na), Some(nb)) = (len(t.from_clip), len(t.to_clip)) else {
                return Err(format!("transition {k} names a clip that does not exist"));
            };
            let a = &t.alignment;
            let finite = [t.cost, a.theta, a.x0, a.z0].iter().all(|v| v.is_finite());
            if t.i + 1 < window || t.i >= na || t.j + window > nb || !finite {
                return Err(format!("transition {k} leaves its clips or is not finite"));
            }
        }
        let node = |i: usize| self.nodes.get(i).copied();
        for (k, e) in self.edges.iter().enumerate() {
            let (Some(a), Some(b)) = (node(e.from), node(e.to)) else {
                return Err(format!("edge {k} joins nodes that do not exist"));
            };
            let fits = match e.kind {
                EdgeKind::Segment => {
                    a.clip == b.clip && a.frame < b.frame && e.frames == b.frame - a.frame
                }
                EdgeKind::Transition(t) => self.transitions.get(t).is_some_and(|t| {
                    a == Node {
                        clip: t.from_clip,
                        frame: t.i + 1 - window,
                    } && b
                        == Node {
                            clip: t.to_clip,
                            frame: t.j + window,
                        }
                        && e.frames == window
                }),
                EdgeKind::Augmented(_) => false,
            };
            if !fits {
                return Err(format!("edge {k} does not play what its nodes say"));
            }
        }
        let mut out_edges = vec![Vec::new(); self.nodes.len()];
        for (k, e) in self.edges.iter().enumerate() {
            out_edges[e.from].push(k);
        }
        if out_edges != self.out_edges {
            return Err("the out-edge lists do not match the edges".into());
        }
        if let Some(n) = out_edges.iter().position(Vec::is_empty) {
            return Err(format!("node {n} has no edge leaving it"));
        }
        Ok(())
    }

    fn from_parts(
        nodes: Vec<Node>,
        edges: Vec<Edge>,
        transitions: Vec<Transition>,
    ) -> GraphStructure {
        let mut out_edges = vec![Vec::new(); nodes.len()];
        for (e, edge) in edges.iter().enumerate() {
            out_edges[edge.from].push(e);
        }
        GraphStructure {
            nodes,
            edges,
            transitions,
            out_edges,
            routes: Vec::new(),
        }
    }

    /// True when `node` lies on a segment edge (ends included), so a route may leave or
    /// arrive there without leaving the strongly connected component.
    pub fn covers(&self, node: Node) -> bool {
        self.edges.iter().any(|e| {
            let (a, b) = (self.nodes[e.from], self.nodes[e.to]);
            e.kind == EdgeKind::Segment
                && a.clip == node.clip
                && a.frame <= node.frame
                && node.frame <= b.frame
        })
    }

    /// This (plain) structure with `routes` added: segment edges are split at the routes'
    /// departure and arrival nodes, then one `Augmented` edge per route. Nodes, segments
    /// and transitions of the plain structure keep their order; every endpoint must be
    /// `covers`ed, so the result stays strongly connected.
    pub fn with_routes(&self, routes: &[Route], window: usize) -> GraphStructure {
        let mut all: BTreeSet<Node> = self.nodes.iter().copied().collect();
        for r in routes {
            all.insert(r.departure(window));
            all.insert(r.arrival(window));
        }
        let nodes: Vec<Node> = all.into_iter().collect();
        let index = |n: Node| nodes.binary_search(&n).expect("route endpoint is a node");
        let mut edges = Vec::new();
        for e in &self.edges {
            let (a, b) = (self.nodes[e.from], self.nodes[e.to]);
            match e.kind {
                EdgeKind::Segment => {
                    let (lo, hi) = (index(a), index(b));
                    for n in lo..hi {
                        edges.push(Edge {
                            from: n,
                            to: n + 1,
                            kind: EdgeKind::Segment,
                            frames: nodes[n + 1].frame - nodes[n].frame,
                        });
                    }
                }
                _ => edges.push(Edge {
                    from: index(a),
                    to: index(b),
                    ..*e
                }),
            }
        }
        for (ri, r) in routes.iter().enumerate() {
            edges.push(Edge {
                from: index(r.departure(window)),
                to: index(r.arrival(window)),
                kind: EdgeKind::Augmented(ri),
                frames: r.frames(window),
            });
        }
        let mut out = GraphStructure::from_parts(nodes, edges, self.transitions.clone());
        out.routes = routes.to_vec();
        out
    }

    /// Strongly connected components as lists of node indices, largest first.
    pub fn components(&self) -> Vec<Vec<usize>> {
        let mut g = DiGraph::<(), ()>::with_capacity(self.nodes.len(), self.edges.len());
        let ids: Vec<_> = (0..self.nodes.len()).map(|_| g.add_node(())).collect();
        for e in &self.edges {
            g.add_edge(ids[e.from], ids[e.to], ());
        }
        let mut sccs: Vec<Vec<usize>> = tarjan_scc(&g)
            .into_iter()
            .map(|c| {
                let mut v: Vec<usize> = c.into_iter().map(|n| n.index()).collect();
                v.sort_unstable();
                v
            })
            .collect();
        sccs.sort_by(|a, b| b.len().cmp(&a.len()).then(a.cmp(b)));
        sccs
    }

    /// Only the largest strongly connected component: no dead ends, no sinks. Transitions
    /// no kept edge uses are dropped and the rest renumbered.
    pub fn pruned(&self) -> GraphStructure {
        let Some(keep) = self.components().into_iter().next() else {
            return GraphStructure::default();
        };
        if keep.len() < 2 {
            return GraphStructure::default();
        }
        let mut new_index = vec![usize::MAX; self.nodes.len()];
        for (k, &n) in keep.iter().enumerate() {
            new_index[n] = k;
        }
        let nodes: Vec<Node> = keep.iter().map(|&n| self.nodes[n]).collect();
        let mut transitions = Vec::new();
        let mut edges = Vec::new();
        for e in &self.edges {
            let (from, to) = (new_index[e.from], new_index[e.to]);
            if from == usize::MAX || to == usize::MAX {
                continue;
            }
            let kind = match e.kind {
                EdgeKind::Segment | EdgeKind::Augmented(_) => e.kind,
                EdgeKind::Transition(t) => {
                    transitions.push(self.transitions[t]);
                    EdgeKind::Transition(transitions.len() - 1)
                }
            };
            edges.push(Edge {
                from,
                to,
                kind,
                frames: e.frames,
            });
        }
        let mut out = GraphStructure::from_parts(nodes, edges, transitions);
        out.routes = self.routes.clone();
        out
    }

    /// Label id of frame `f` (0-based) of an edge.
    pub fn edge_label(&self, db: &ClipDatabase, edge: &Edge, f: usize, window: usize) -> u32 {
        match edge.kind {
            EdgeKind::Segment => {
                let n = self.nodes[edge.from];
                db.clips()[n.clip].labels[n.frame + f]
            }
            EdgeKind::Transition(t) => {
                let t = &self.transitions[t];
                if 2 * f < window {
                    db.clips()[t.from_clip].labels[t.i + 1 - window + f]
                } else {
                    db.clips()[t.to_clip].labels[t.j + f]
                }
            }
            EdgeKind::Augmented(r) => self.routes[r].label(f, window),
        }
    }

    /// Labels that some edge plays.
    pub fn labels_present(&self, db: &ClipDatabase, window: usize) -> BTreeSet<u32> {
        let mut out = BTreeSet::new();
        for e in &self.edges {
            for f in 0..e.frames {
                out.insert(self.edge_label(db, e, f, window));
            }
        }
        out
    }

    /// For each node, the set of labels reachable from it (breadth-first over edges).
    pub fn reachable_labels(&self, db: &ClipDatabase, window: usize) -> Vec<BTreeSet<u32>> {
        let edge_labels: Vec<BTreeSet<u32>> = self
            .edges
            .iter()
            .map(|e| {
                (0..e.frames)
                    .map(|f| self.edge_label(db, e, f, window))
                    .collect()
            })
            .collect();
        (0..self.nodes.len())
            .map(|start| {
                let mut seen = vec![false; self.nodes.len()];
                let mut stack = vec![start];
                seen[start] = true;
                let mut labels = BTreeSet::new();
                while let Some(n) = stack.pop() {
                    for &e in &self.out_edges[n] {
                        labels.extend(&edge_labels[e]);
                        let to = self.edges[e].to;
                        if !seen[to] {
                            seen[to] = true;
                            stack.push(to);
                        }
                    }
                }
                labels
            })
            .collect()
    }
}
