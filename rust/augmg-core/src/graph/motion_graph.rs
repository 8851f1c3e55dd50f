//! `MotionGraph`: build from a clip database, walk, summarise, save and load.
// Readers of user files and the walk code: no unwrap, expect or panic (issue 18's audit).
#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)
)]

use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::Path;

use super::database::ClipDatabase;
use super::foot_lock::lock_feet;
use super::nearest::{nearest_candidates, NearestOptions};
use super::point_cloud::default_weights;
use super::quality::{assess, foot_joints, ContactRule, TransitionQuality};
use super::route::{AugmentedTransition, Route};
use super::structure::{EdgeKind, GraphStructure};
use super::synthesis::{render_blend, render_path, render_route, FloorTransform, Frames};
use super::transitions::{
    find_candidates, height_scale, select, threshold_value, Candidates, Histogram, SearchOptions,
    Threshold, Transition,
};
use super::walk::{plan_walk, random_walk, WalkCosts, WalkPlan};
use crate::container::{self, Refusal};
use crate::graph::GraphError;
use crate::motion::Motion;
use crate::progress::Progress;

/// Options for building a graph.
#[derive(Clone, Debug)]
pub struct BuildOptions {
    /// Window k of the distance and length of every blend, in frames.
    pub window: usize,
    /// Per-joint weights; `None` uses `default_weights`.
    pub weights: Option<Vec<f64>>,
    pub threshold: Threshold,
    /// Threshold overrides keyed by (source label, target label) names.
    pub per_label: HashMap<(String, String), Threshold>,
    /// Within one clip, ignore transitions that jump by fewer frames than this.
    pub min_self_gap: Option<usize>,
    /// How candidate pairs of frames are found.
    pub candidates: CandidateSearch,
    /// Keep at most this many transitions (the cheapest) to each label leaving each
    /// neighbourhood of `window` source frames, so that a library's transitions grow with its
    /// length, not with its square, while every label stays reachable (the cheapest few
    /// overall would all lead to near copies of the same motion); `None` keeps every
    /// transition under the threshold.
    pub per_window: Option<usize>,
}

/// Where the exact distance is computed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CandidateSearch {
    /// Every frame pair of every clip pair: the reference, quadratic in the library.
    AllPairs,
    /// Only near the pairs of windows a nearest-neighbour search proposes
    /// ([`crate::graph::nearest_candidates`]); needs a distance or height threshold.
    Nearest(NearestOptions),
}

impl Default for BuildOptions {
    fn default() -> Self {
        BuildOptions {
            window: 10,
            weights: None,
            threshold: Threshold::Percentile(super::transitions::DEFAULT_PERCENTILE),
            per_label: HashMap::new(),
            min_self_gap: None,
            candidates: CandidateSearch::AllPairs,
            per_window: None,
        }
    }
}

/// Counts that describe a graph before and after pruning.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Summary {
    pub clips: usize,
    pub frames: usize,
    pub local_minima: usize,
    pub threshold: f64,
    pub transitions_selected: usize,
    pub nodes_before: usize,
    pub edges_before: usize,
    pub components_before: usize,
    pub nodes: usize,
    pub edges: usize,
    pub transitions: usize,
    /// Labels with no edge left after pruning.
    pub labels_dropped: Vec<String>,
}

/// The longest walk, seconds: its frames are held in memory (an hour of a 100-joint
/// skeleton at 30 fps is about 600 MB).
pub const MAX_WALK_SECONDS: f64 = 3600.0;

/// Frames a foot lock may last past the end of its blend (longer carries, released in
/// the target clip, add angular-velocity jumps above the clips' own on CMU data).
pub const LOCK_CARRY: usize = 3;

/// Options for playing a walk.
#[derive(Clone, Copy, Debug)]
pub struct WalkOptions {
    /// Costs of the label-following search (`walk` only).
    pub costs: WalkCosts,
    /// Lock feet in contact on blended frames (two-bone IK on the legs).
    pub foot_lock: bool,
}

impl Default for WalkOptions {
    fn default() -> Self {
        WalkOptions {
            costs: WalkCosts::default(),
            foot_lock: true,
        }
    }
}

/// One labelled stretch of a generated motion: frames `start..end`.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Segment {
    pub label: String,
    pub start: usize,
    pub end: usize,
}

/// A generated motion with its labelled segments and where its blends start.
#[derive(Clone, Debug)]
pub struct Walk {
    pub motion: Motion,
    pub labels: Vec<String>,
    pub segments: Vec<Segment>,
    pub blend_starts: Vec<usize>,
    /// Per frame, the (clip, frame) it plays (for a blend: the pose nearer in the blend).
    pub sources: Vec<(usize, usize)>,
    pub cost: f64,
}

/// A motion graph over a clip database, pruned to its largest strongly connected component,
/// plus the augmented (two-part) transitions added to it.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct MotionGraph {
    db: ClipDatabase,
    window: usize,
    weights: Vec<f64>,
    /// The plain pruned graph.
    graph: GraphStructure,
    histogram: Histogram,
    summary: Summary,
    augmented: Vec<AugmentedTransition>,
    next_id: u32,
    /// `graph` with the augmented transitions' edges (rebuilt, not saved).
    #[serde(skip)]
    active: GraphStructure,
}

/// A version 1 file: the first six fields of [`MotionGraph`], in order (no augmented
/// transitions; postcard lays a tuple struct out as it does a struct).
#[derive(serde::Deserialize)]
struct StoredV1(
    ClipDatabase,
    usize,
    Vec<f64>,
    GraphStructure,
    Histogram,
    Summary,
);

/// Magic tag of the graph's own layout (versions 1 to 3, read only).
const LEGACY_MAGIC: &[u8; 8] = b"AUGMGGRF";
/// Kind of a graph in the project's container ([`crate::container`]).
const KIND: &str = "motion_graph";
/// Version of the saved format; bump on any change of the serialised types. Version 2 adds
/// augmented transitions, version 3 a CRC-32 of the body after the version, version 4 moves
/// the graph into the project's container (same body as versions 2 and 3); versions 1 to 3
/// (the graph's own `AUGMGGRF` layout) still load.
pub const FORMAT_VERSION: u32 = 4;

/// The `m` cheapest transitions to each target label leaving each neighbourhood of `k`
/// source frames (frames i / k of one clip), ties broken by position; in (source, i, target,
/// j) order.
fn best_per_window(
    db: &ClipDatabase,
    transitions: Vec<Transition>,
    k: usize,
    m: usize,
) -> Vec<Transition> {
    let mut groups: HashMap<(usize, usize, u32), Vec<Transition>> = HashMap::new();
    for t in transitions {
        let label = db.clips()[t.to_clip].labels[t.j];
        groups
            .entry((t.from_clip, t.i / k, label))
            .or_default()
            .push(t);
    }
    let mut kept: Vec<Transition> = groups
        .into_values()
        .flat_map(|mut g| {
            g.sort_by(|a, b| {
                a.cost
                    .total_cmp(&b.cost)
                    .then((a.i, a.to_clip, a.j).cmp(&(b.i, b.to_clip, b.j)))
            });
            g.truncate(m);
            g
        })
        .collect();
    kept.sort_by_key(|t| (t.from_clip, t.i, t.to_clip, t.j));
    kept
}

impl MotionGraph {
    /// Finds transitions between all clips, selects them by threshold and prunes.
    pub fn build(db: ClipDatabase, options: &BuildOptions) -> Result<MotionGraph, GraphError> {
        MotionGraph::build_with_progress(db, options, &Progress::new())
    }

    /// `build`, reporting progress and stopping with `GraphError::Cancelled` on request.
    pub fn build_with_progress(
        db: ClipDatabase,
        options: &BuildOptions,
        progress: &Progress,
    ) -> Result<MotionGraph, GraphError> {
        let candidates = Self::candidates(&db, options, progress)?;
        Self::from_candidates(db, options, candidates)
    }

    /// The local minima of D the search of `options.candidates` finds on `db`.
    pub fn candidates(
        db: &ClipDatabase,
        options: &BuildOptions,
        progress: &Progress,
    ) -> Result<Candidates, GraphError> {
        let search = Self::search_options(db, options)?;
        match options.candidates {
            CandidateSearch::AllPairs => find_candidates(db, &search, progress),
            CandidateSearch::Nearest(nearest) => {
                let scale = height_scale(db, search.window, &search.weights);
                let mut reach = 0.0f64;
                for th in std::iter::once(&options.threshold).chain(options.per_label.values()) {
                    if let Threshold::Percentile(p) = th {
                        return Err(GraphError::Invalid(format!(
                            "threshold {p}%: a percentile needs every local minimum, which only \
                             the all-pairs search finds; give a distance or a fraction of the \
                             height"
                        )));
                    }
                    reach = reach.max(threshold_value(*th, &[], scale));
                }
                nearest_candidates(db, &search, &nearest, reach, options.per_window, progress)
            }
        }
    }

    /// The transitions a graph of `candidates` keeps before pruning (the threshold, its label
    /// pair overrides, the per-window bound) and the threshold's value.
    pub fn select_transitions(
        db: &ClipDatabase,
        options: &BuildOptions,
        candidates: &Candidates,
    ) -> Result<(Vec<Transition>, f64), GraphError> {
        let search = Self::search_options(db, options)?;
        let (k, weights) = (search.window, search.weights);
        let frames = |c: usize| db.clips().get(c).map(|c| c.motion.frame_count());
        if let Some(t) = candidates.minima.iter().find(|t| {
            !(frames(t.from_clip).is_some_and(|n| t.i < n)
                && frames(t.to_clip).is_some_and(|n| t.j < n)
                && t.cost.is_finite())
        }) {
            return Err(GraphError::Invalid(format!(
                "candidate ({}, {}) -> ({}, {}) lies outside the {} clips",
                t.from_clip,
                t.i,
                t.to_clip,
                t.j,
                db.clips().len()
            )));
        }
        let mut per_label = HashMap::new();
        for ((a, b), th) in &options.per_label {
            let (Some(la), Some(lb)) = (db.label_id(a), db.label_id(b)) else {
                return Err(GraphError::Invalid(format!(
                    "threshold override for unknown labels ({a}, {b})"
                )));
            };
            per_label.insert((la, lb), *th);
        }
        let scale = height_scale(db, k, &weights);
        let (mut selected, threshold) =
            select(db, &candidates.minima, options.threshold, &per_label, scale);
        if let Some(m) = options.per_window {
            selected = best_per_window(db, selected, k, m);
        }
        Ok((selected, threshold))
    }

    /// The candidate search `options` ask for on `db` (window, weights, self gap), checked:
    /// what [`crate::graph::candidate_edges`] and [`crate::graph::clip_candidates`] take
    /// when a build is split into parts that run elsewhere.
    pub fn search_options(
        db: &ClipDatabase,
        options: &BuildOptions,
    ) -> Result<SearchOptions, GraphError> {
        let first = db
            .clips()
            .first()
            .ok_or_else(|| GraphError::Invalid("a motion graph needs at least one clip".into()))?;
        let k = options.window;
        if k < 2 {
            return Err(GraphError::Invalid(format!(
                "window must be at least 2 frames, got {k}"
            )));
        }
        let weights = options
            .weights
            .clone()
            .unwrap_or_else(|| default_weights(&first.motion));
        if weights.len() != first.motion.joint_count()
            || weights.iter().any(|w| !w.is_finite() || *w < 0.0)
        {
            return Err(GraphError::Invalid(format!(
                "weights: need {} finite non-negative values, one per joint",
                first.motion.joint_count()
            )));
        }
        if !weights.iter().any(|&w| w > 0.0) {
            return Err(GraphError::Invalid(
                "weights: at least one joint needs a positive weight".into(),
            ));
        }
        Ok(SearchOptions {
            window: k,
            weights,
            min_self_gap: options.min_self_gap.unwrap_or(k),
        })
    }

    /// The graph from the candidates of its search ([`crate::graph::find_candidates`], or
    /// [`crate::graph::merge_candidates`] of parts computed anywhere): the threshold, the
    /// transitions, the pruning; the same graph as `build` when the candidates are.
    pub fn from_candidates(
        db: ClipDatabase,
        options: &BuildOptions,
        candidates: Candidates,
    ) -> Result<MotionGraph, GraphError> {
        let search = Self::search_options(&db, options)?;
        let (k, weights) = (search.window, search.weights);
        let (selected, threshold) = Self::select_transitions(&db, options, &candidates)?;
        let full = GraphStructure::build(&db, &selected, k);
        let components_before = full.components().len();
        let graph = full.pruned();
        let present = graph.labels_present(&db, k);
        let summary = Summary {
            clips: db.clips().len(),
            frames: db.clips().iter().map(|c| c.motion.frame_count()).sum(),
            local_minima: candidates.minima.len(),
            threshold,
            transitions_selected: selected.len(),
            nodes_before: full.nodes.len(),
            edges_before: full.edges.len(),
            components_before,
            nodes: graph.nodes.len(),
            edges: graph.edges.len(),
            transitions: graph.transitions.len(),
            labels_dropped: (0..db.label_names().len() as u32)
                .filter(|l| !present.contains(l))
                .map(|l| db.label_names()[l as usize].clone())
                .collect(),
        };
        Ok(MotionGraph {
            db,
            window: k,
            weights,
            active: graph.clone(),
            graph,
            histogram: candidates.histogram,
            summary,
            augmented: Vec::new(),
            next_id: 0,
        })
    }

    /// A distance `d` as the root-mean-square joint distance it means, in fractions of the
    /// first clip's rest height (the unit of [`Threshold::Height`]).
    pub fn height_fraction(&self, d: f64) -> f64 {
        (d / height_scale(&self.db, self.window, &self.weights)).sqrt()
    }

    /// The clip database.
    pub fn database(&self) -> &ClipDatabase {
        &self.db
    }

    /// The pruned graph with the augmented transitions' edges.
    pub fn structure(&self) -> &GraphStructure {
        &self.active
    }

    /// The pruned graph without augmented transitions.
    pub fn plain_structure(&self) -> &GraphStructure {
        &self.graph
    }

    /// The augmented transitions, in the order they were added.
    pub fn augmented(&self) -> &[AugmentedTransition] {
        &self.augmented
    }

    /// Adds a two-part transition (e.g. a candidate of `augment::candidates`) and returns
    /// its id. Its clips, frames and labels must be valid for this graph, and its departure
    /// and arrival must lie on the pruned graph's segments.
    pub fn add_augmented(&mut self, route: Route) -> Result<u32, GraphError> {
        self.check_route(&route)?;
        let id = self.next_id;
        self.next_id += 1;
        self.augmented.push(AugmentedTransition { id, route });
        self.refresh();
        Ok(id)
    }

    /// Removes augmented transition `id` and returns it.
    pub fn discard_augmented(&mut self, id: u32) -> Result<AugmentedTransition, GraphError> {
        let at = self
            .augmented
            .iter()
            .position(|a| a.id == id)
            .ok_or_else(|| GraphError::Invalid(format!("no augmented transition {id}")))?;
        let removed = self.augmented.remove(at);
        self.refresh();
        Ok(removed)
    }

    fn refresh(&mut self) {
        let routes: Vec<Route> = self.augmented.iter().map(|a| a.route).collect();
        self.active = self.graph.with_routes(&routes, self.window);
    }

    /// What `load` checks beyond the encoding: the clips, the window and weights, the graph.
    fn check_loaded(&self) -> Result<(), String> {
        self.db.check()?;
        let Some(joints) = self.db.clips().first().map(|c| c.motion.joint_count()) else {
            return Err("the graph has no clips (a built graph has at least one)".into());
        };
        if self.window == 0 || self.weights.len() != joints {
            return Err("window or joint weights do not fit the clips".into());
        }
        if self.weights.iter().any(|w| !(w.is_finite() && *w >= 0.0)) {
            return Err("joint weights must be finite and non-negative".into());
        }
        self.graph.check(&self.db, self.window)
    }

    fn check_route(&self, r: &Route) -> Result<(), GraphError> {
        let k = self.window;
        let clips = self.db.clips();
        let len = |c: usize| clips.get(c).map(|c| c.motion.frame_count());
        let bad = |what: &str| Err(GraphError::Invalid(format!("augmented transition: {what}")));
        let (a, w, b) = (r.first.from_clip, r.via(), r.second.to_clip);
        let (Some(na), Some(nw), Some(nb)) = (len(a), len(w), len(b)) else {
            return bad("clip index out of range");
        };
        if r.first.to_clip != w || r.second.from_clip != w {
            return bad("both blends must use the reference clip");
        }
        let (z0, z) = (r.first.j + k, r.reference.frame);
        if r.first.i + 1 < k || r.first.i >= na || r.second.i + 1 < k + z || r.second.i >= nw {
            return bad("a blend window leaves its clip or z2 < z");
        }
        if z < z0 || r.second.j + k > nb {
            return bad("z0 > z or the arrival leaves clip B");
        }
        let labels = self.db.label_names().len() as u32;
        if r.from_label >= labels || r.to_label >= labels {
            return bad("unknown label id");
        }
        for node in [r.departure(k), r.arrival(k)] {
            if !self.graph.covers(node) {
                return bad(&format!(
                    "clip {} frame {} is not on the pruned graph",
                    node.clip, node.frame
                ));
            }
        }
        Ok(())
    }

    /// Augmented transition `id` played with `lead` frames of A before and of B after: the
    /// motion and the output frame where its first blend starts.
    pub fn augmented_clip(&self, id: u32, lead: usize) -> Result<(Motion, usize), GraphError> {
        let route = self
            .augmented
            .iter()
            .find(|a| a.id == id)
            .ok_or_else(|| GraphError::Invalid(format!("no augmented transition {id}")))?
            .route;
        self.route_clip(&route, lead)
    }

    /// A route (added or not) played with `lead` frames of A before and of B after.
    pub fn route_clip(&self, route: &Route, lead: usize) -> Result<(Motion, usize), GraphError> {
        self.check_route(route)?;
        let k = self.window;
        let (dep, arr) = (route.departure(k), route.arrival(k));
        let before = lead.min(dep.frame);
        let after = lead.min(self.db.clips()[arr.clip].motion.frame_count() - arr.frame);
        let (mut t, mut r) = (Vec::new(), Vec::new());
        let lead_in = self.clip_frames(
            dep.clip,
            dep.frame - before..dep.frame,
            FloorTransform::default(),
        );
        t.extend(lead_in.0);
        r.extend(lead_in.1);
        let played = render_route(&self.db, route, k, FloorTransform::default());
        t.extend(played.translations);
        r.extend(played.rotations);
        let lead_out = self.clip_frames(arr.clip, arr.frame..arr.frame + after, played.end);
        t.extend(lead_out.0);
        r.extend(lead_out.1);
        let skeleton = self.db.clips()[0].motion.skeleton().clone();
        let m = Motion::new(
            format!("augmented {}", self.db.clips()[route.via()].name),
            skeleton,
            self.db.fps(),
            t,
            r,
        )?;
        Ok((m, before))
    }

    /// Frames of one clip with its root placed by `place`.
    fn clip_frames(
        &self,
        clip: usize,
        frames: std::ops::Range<usize>,
        place: FloorTransform,
    ) -> (Vec<glam::DVec3>, Vec<glam::DQuat>) {
        let m = &self.db.clips()[clip].motion;
        let n = m.joint_count();
        let (mut t, mut r) = (Vec::new(), Vec::new());
        for f in frames {
            for j in 0..n {
                let (tr, q) = (m.translations()[f * n + j], m.rotations()[f * n + j]);
                if m.skeleton().joints()[j].parent.is_none() {
                    t.push(place.apply(tr));
                    r.push(place.yaw() * q);
                } else {
                    t.push(tr);
                    r.push(q);
                }
            }
        }
        (t, r)
    }

    /// Distance, foot skate and root velocity jump of a route played with 3 frames around
    /// it; `distance` is the route's enhanced total, the skate covers all its frames.
    pub fn route_quality(&self, route: &Route) -> Result<TransitionQuality, GraphError> {
        let (m, pre) = self.route_clip(route, 3)?;
        let motions: Vec<&Motion> = self.db.clips().iter().map(|c| &c.motion).collect();
        let rule = ContactRule::fit(&motions);
        Ok(assess(
            &m,
            pre,
            route.frames(self.window),
            route.cost.total,
            &rule,
        ))
    }

    /// The cheapest kept plain transition whose label pair is (from, to), by index.
    pub fn cheapest_transition(&self, from: u32, to: u32) -> Option<usize> {
        self.graph
            .transitions
            .iter()
            .enumerate()
            .filter(|(_, t)| super::transitions::label_pair(&self.db, t) == (from, to))
            .min_by(|a, b| a.1.cost.total_cmp(&b.1.cost))
            .map(|(i, _)| i)
    }

    /// Blend window k.
    pub fn window(&self) -> usize {
        self.window
    }

    /// Joint weights used by the distance.
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// The transitions kept after pruning.
    pub fn transitions(&self) -> &[Transition] {
        &self.graph.transitions
    }

    /// Counts before and after pruning.
    pub fn summary(&self) -> &Summary {
        &self.summary
    }

    /// Distance distribution (all entries and local minima).
    pub fn histogram(&self) -> &Histogram {
        &self.histogram
    }

    /// The cheapest walk playing `segments` of (label name, seconds) in order.
    pub fn walk(
        &self,
        segments: &[(String, f64)],
        options: &WalkOptions,
        seed: u64,
    ) -> Result<Walk, GraphError> {
        let fps = self.db.fps();
        let mut target = Vec::new();
        for (label, seconds) in segments {
            let id = self.db.label_id(label).ok_or_else(|| {
                GraphError::Invalid(format!(
                    "unknown label '{label}'; the graph has {:?}",
                    self.db.label_names()
                ))
            })?;
            if !(seconds.is_finite() && *seconds > 0.0) {
                return Err(GraphError::Invalid(format!(
                    "duration of '{label}' must be positive, got {seconds}"
                )));
            }
            // Bounded before anything is allocated.
            let frames = (seconds * fps).round().max(1.0);
            if target.len() as f64 + frames > MAX_WALK_SECONDS * fps {
                return Err(GraphError::Invalid(format!(
                    "a walk lasts at most {MAX_WALK_SECONDS} s; '{label}' for {seconds} s \
                     takes it past that"
                )));
            }
            target.extend(std::iter::repeat_n(id, frames as usize));
        }
        let plan = plan_walk(
            &self.active,
            &self.db,
            self.window,
            &target,
            options.costs,
            seed,
        )?;
        self.play(&plan, target.len(), "walk", options.foot_lock)
    }

    /// A random walk of `seconds` from a seeded random node (`options.costs` unused).
    pub fn random_walk(
        &self,
        seconds: f64,
        seed: u64,
        options: &WalkOptions,
    ) -> Result<Walk, GraphError> {
        if !(seconds.is_finite() && seconds > 0.0 && seconds <= MAX_WALK_SECONDS) {
            return Err(GraphError::Invalid(format!(
                "a random walk lasts more than 0 and at most {MAX_WALK_SECONDS} s, got {seconds}"
            )));
        }
        let frames = (seconds * self.db.fps()).round().max(1.0) as usize;
        let plan = random_walk(&self.active, frames, seed)?;
        self.play(&plan, frames, "random walk", options.foot_lock)
    }

    /// Locks feet in contact (by the clips' contact rule, in both poses of a blend) on
    /// the blended frames of `out`, rendered from this graph, carrying a lock at most
    /// [`LOCK_CARRY`] frames past its blend (see `lock_feet`); changes `out.rotations` only.
    pub fn lock_feet(&self, out: &mut Frames) -> Result<(), GraphError> {
        let clips: Vec<&Motion> = self.db.clips().iter().map(|c| &c.motion).collect();
        let rule = ContactRule::fit(&clips);
        let feet = foot_joints(clips[0].skeleton());
        let per_clip: Vec<Vec<Vec<bool>>> = clips.iter().map(|m| rule.contacts(m, &feet)).collect();
        let contacts: Vec<Vec<bool>> = out
            .sources
            .iter()
            .zip(&out.blended)
            .map(|(&(c, f), pair)| match pair {
                Some([(ca, fa), (cb, fb)]) => per_clip[*ca][*fa]
                    .iter()
                    .zip(&per_clip[*cb][*fb])
                    .map(|(a, b)| *a && *b)
                    .collect(),
                None => per_clip[c][f].clone(),
            })
            .collect();
        let blended: Vec<bool> = out.blended.iter().map(Option::is_some).collect();
        let unlocked = Motion::new(
            "unlocked",
            clips[0].skeleton().clone(),
            self.db.fps(),
            out.translations.clone(),
            out.rotations.clone(),
        )?;
        lock_feet(
            &unlocked,
            &feet,
            &contacts,
            &blended,
            LOCK_CARRY,
            false,
            &mut out.rotations,
        );
        Ok(())
    }

    fn play(
        &self,
        plan: &WalkPlan,
        frames: usize,
        name: &str,
        foot_lock: bool,
    ) -> Result<Walk, GraphError> {
        let mut out = render_path(
            &self.db,
            &self.active,
            self.window,
            &plan.edges,
            FloorTransform::default(),
            frames,
        );
        if foot_lock {
            self.lock_feet(&mut out)?;
        }
        let skeleton = self.db.clips()[0].motion.skeleton().clone();
        let motion = Motion::new(
            name,
            skeleton,
            self.db.fps(),
            out.translations,
            out.rotations,
        )?;
        let labels: Vec<String> = out
            .labels
            .iter()
            .map(|&l| self.db.label_names()[l as usize].clone())
            .collect();
        let mut segments: Vec<Segment> = Vec::new();
        for (f, l) in labels.iter().enumerate() {
            match segments.last_mut() {
                Some(s) if &s.label == l => s.end = f + 1,
                _ => segments.push(Segment {
                    label: l.clone(),
                    start: f,
                    end: f + 1,
                }),
            }
        }
        Ok(Walk {
            motion,
            labels,
            segments,
            blend_starts: out.blend_starts,
            sources: out.sources,
            cost: plan.cost,
        })
    }

    /// Transition `index` played with `lead` frames before and after: the motion and the
    /// output frame where its blend starts.
    pub fn transition_clip(
        &self,
        index: usize,
        lead: usize,
    ) -> Result<(Motion, usize), GraphError> {
        let t = *self
            .graph
            .transitions
            .get(index)
            .ok_or_else(|| GraphError::Invalid(format!("transition {index} out of range")))?;
        let k = self.window;
        let (start, arrive) = (t.i + 1 - k, t.j + k);
        let from = &self.db.clips()[t.from_clip].motion;
        let to = &self.db.clips()[t.to_clip].motion;
        let before = lead.min(start);
        let after = lead.min(to.frame_count() - arrive);
        let mut translations = Vec::new();
        let mut rotations = Vec::new();
        translations.extend_from_slice(
            &from.translations()[(start - before) * from.joint_count()..start * from.joint_count()],
        );
        rotations.extend_from_slice(
            &from.rotations()[(start - before) * from.joint_count()..start * from.joint_count()],
        );
        let blend = render_blend(&self.db, &t, k);
        translations.extend(blend.0);
        rotations.extend(blend.1);
        let place = FloorTransform::default().then_inner(&t.alignment);
        let lead_out = self.clip_frames(t.to_clip, arrive..arrive + after, place);
        translations.extend(lead_out.0);
        rotations.extend(lead_out.1);
        let m = Motion::new(
            format!("transition {index}"),
            from.skeleton().clone(),
            self.db.fps(),
            translations,
            rotations,
        )?;
        Ok((m, before))
    }

    /// Distance, foot skate and root velocity jump of every kept transition.
    pub fn transition_quality(&self) -> Result<Vec<TransitionQuality>, GraphError> {
        let motions: Vec<&Motion> = self.db.clips().iter().map(|c| &c.motion).collect();
        let rule = ContactRule::fit(&motions);
        (0..self.graph.transitions.len())
            .map(|i| {
                let (m, pre) = self.transition_clip(i, 3)?;
                Ok(assess(
                    &m,
                    pre,
                    self.window,
                    self.graph.transitions[i].cost,
                    &rule,
                ))
            })
            .collect()
    }

    /// Graphviz DOT text: nodes as clip:frame, segment edges solid, transitions dashed.
    pub fn to_dot(&self) -> String {
        let mut s = String::from("digraph motion_graph {\n  rankdir=LR;\n");
        for (i, n) in self.active.nodes.iter().enumerate() {
            let _ = writeln!(
                s,
                "  n{i} [label=\"{}:{}\"];",
                self.db.clips()[n.clip].name.replace('"', "'"),
                n.frame
            );
        }
        for e in &self.active.edges {
            match e.kind {
                EdgeKind::Segment => {
                    let _ = writeln!(s, "  n{} -> n{} [label=\"{}f\"];", e.from, e.to, e.frames);
                }
                EdgeKind::Transition(t) => {
                    let _ = writeln!(
                        s,
                        "  n{} -> n{} [style=dashed, label=\"{:.4e}\"];",
                        e.from, e.to, self.active.transitions[t].cost
                    );
                }
                EdgeKind::Augmented(r) => {
                    let route = &self.active.routes[r];
                    let _ = writeln!(
                        s,
                        "  n{} -> n{} [style=bold, label=\"via {}:{}\"];",
                        e.from,
                        e.to,
                        self.db.clips()[route.via()].name.replace('"', "'"),
                        route.reference.frame
                    );
                }
            }
        }
        s.push_str("}\n");
        s
    }

    /// Saves the graph (with its clips) in the project's checksummed container.
    pub fn save(&self, path: &Path) -> Result<(), GraphError> {
        let body = postcard::to_stdvec(self)
            .map_err(|e| GraphError::Invalid(format!("cannot encode graph: {e}")))?;
        let bytes = container::seal(KIND, FORMAT_VERSION, &body);
        std::fs::write(path, bytes).map_err(|source| GraphError::Io {
            path: path.to_path_buf(),
            source,
        })
    }

    /// Loads a graph saved by `save` (any format version); other files give a clear error.
    pub fn load(path: &Path) -> Result<MotionGraph, GraphError> {
        let bytes =
            crate::files::read(path, crate::files::GRAPH).map_err(|source| GraphError::Io {
                path: path.to_path_buf(),
                source,
            })?;
        Self::from_bytes(&bytes, &path.display().to_string())
    }

    /// A graph from the bytes of a saved file, checked like [`MotionGraph::load`] checks it;
    /// errors start with `shown` (the file's name).
    pub fn from_bytes(bytes: &[u8], shown: &str) -> Result<MotionGraph, GraphError> {
        let corrupt =
            |e: postcard::Error| GraphError::Invalid(format!("{shown}: corrupt motion graph: {e}"));
        let mut graph: MotionGraph = if container::is_container(bytes) {
            let sealed = container::open(KIND, FORMAT_VERSION, bytes).map_err(|r| {
                GraphError::Invalid(match r {
                    Refusal::Damaged => {
                        format!("{shown}: the motion graph file is damaged (checksum mismatch)")
                    }
                    Refusal::TooNew { version } => format!(
                        "{shown}: motion graph format version {version}, this build reads versions 1 to {FORMAT_VERSION}"
                    ),
                    Refusal::Truncated => format!("{shown}: truncated motion graph"),
                    other => format!("{shown}: not an AugMG motion graph file ({other})"),
                })
            })?;
            postcard::from_bytes(sealed.payload).map_err(corrupt)?
        } else {
            Self::decode_legacy(bytes, shown)?
        };
        graph
            .check_loaded()
            .map_err(|e| GraphError::Invalid(format!("{shown}: corrupt motion graph: {e}")))?;
        for a in &graph.augmented {
            graph.check_route(&a.route).map_err(|e| {
                GraphError::Invalid(format!("{shown}: augmented transition {}: {e}", a.id))
            })?;
        }
        graph.refresh();
        Ok(graph)
    }

    /// A graph in its own layout: `AUGMGGRF`, version (u32 LE), for version 3 a CRC-32 of the
    /// body, then the body (version 1 without augmented transitions).
    fn decode_legacy(bytes: &[u8], shown: &str) -> Result<MotionGraph, GraphError> {
        if bytes.len() < 12 || &bytes[..8] != LEGACY_MAGIC {
            return Err(GraphError::Invalid(format!(
                "{shown}: not an AugMG motion graph file"
            )));
        }
        let version = container::le_u32_at(bytes, 8).unwrap_or_default();
        let corrupt =
            |e: postcard::Error| GraphError::Invalid(format!("{shown}: corrupt motion graph: {e}"));
        Ok(match version {
            1 => {
                let StoredV1(db, window, weights, graph, histogram, summary) =
                    postcard::from_bytes(&bytes[12..]).map_err(corrupt)?;
                MotionGraph {
                    db,
                    window,
                    weights,
                    graph,
                    histogram,
                    summary,
                    augmented: Vec::new(),
                    next_id: 0,
                    active: GraphStructure::default(),
                }
            }
            2 => postcard::from_bytes(&bytes[12..]).map_err(corrupt)?,
            3 => {
                let (Some(stored), Some(body)) = (bytes.get(12..16), bytes.get(16..)) else {
                    return Err(GraphError::Invalid(format!("{shown}: truncated motion graph")));
                };
                if crc32fast::hash(body).to_le_bytes() != stored {
                    return Err(GraphError::Invalid(format!(
                        "{shown}: the motion graph file is damaged (checksum mismatch)"
                    )));
                }
                postcard::from_bytes(body).map_err(corrupt)?
            }
            _ => {
                return Err(GraphError::Invalid(format!(
                    "{shown}: motion graph format version {version}, this build reads versions 1 to {FORMAT_VERSION}"
                )))
            }
        })
    }
}
