//! Motion graph bindings: `distance_matrix` and `MotionGraph`.

use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::{RwLock, RwLockReadGuard, RwLockWriteGuard};

use augmg_core::augment::{self, AugmentOptions, Side};
use augmg_core::graph::{
    default_weights, BuildOptions, BuildPlan, CandidateSearch, ClipDatabase, DistanceInputs,
    FrameLabels, GraphError, MotionGraph, NearestOptions, PointCloud, SourceCandidates, Threshold,
    Walk, WalkCosts, WalkOptions, DEFAULT_HEIGHT,
};
use numpy::{PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};

use crate::augment::{parse_route_use, quality_dict, PyAugmentCandidate};
use crate::convert::{matrix, set_fields};
use crate::errors::{guarded, to_py};
use crate::motion::PyMotion;
use crate::pose::{context_from, kp_from, parse_view, ContextPose};
use crate::progress::{progress_of, PyProgress};

/// Largest matrix `distance_matrix` returns (per side).
const MAX_DENSE: usize = 5000;

fn check_weights(
    weights: Option<Vec<f64>>,
    joints: usize,
    default: impl FnOnce() -> Vec<f64>,
) -> PyResult<Vec<f64>> {
    let w = weights.unwrap_or_else(default);
    if w.len() != joints
        || w.iter().any(|x| !x.is_finite() || *x < 0.0)
        || !w.iter().any(|&x| x > 0.0)
    {
        return Err(PyValueError::new_err(format!(
            "weights: need {joints} finite non-negative values (one per joint, at least one positive), got {}",
            w.len()
        )));
    }
    Ok(w)
}

/// Windowed point-cloud distance between every frame of `a` and every frame of `b`:
/// entry (i, j) compares frames i-k+1..i of `a` with j..j+k-1 of `b` after the best
/// rotation about Y and floor translation; +inf where a window does not fit.
#[pyfunction]
#[pyo3(signature = (a, b, window=10, weights=None))]
pub fn distance_matrix<'py>(
    py: Python<'py>,
    a: &PyMotion,
    b: &PyMotion,
    window: usize,
    weights: Option<Vec<f64>>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (ma, mb) = (&a.inner, &b.inner);
    if ma.joint_count() != mb.joint_count() {
        return Err(PyValueError::new_err(format!(
            "motions have {} and {} joints; the distance needs the same skeleton",
            ma.joint_count(),
            mb.joint_count()
        )));
    }
    if ma.frame_count() > MAX_DENSE || mb.frame_count() > MAX_DENSE {
        return Err(PyValueError::new_err(format!(
            "distance_matrix is for small inputs: {} x {} frames exceeds {MAX_DENSE} x {MAX_DENSE}; \
             build a MotionGraph, which streams the distance in tiles",
            ma.frame_count(),
            mb.frame_count()
        )));
    }
    if window == 0 {
        return Err(PyValueError::new_err("window must be at least 1 frame"));
    }
    let w = check_weights(weights, ma.joint_count(), || default_weights(ma))?;
    let (na, nb) = (ma.frame_count(), mb.frame_count());
    let values = guarded(py, || {
        let (ca, cb) = (PointCloud::new(ma, &w), PointCloud::new(mb, &w));
        Ok::<_, GraphError>(DistanceInputs::new(&ca, &cb, window)?.dense())
    })?;
    Ok(matrix(py, na, nb, values))
}

/// Parses "25%" (percentile of the local minima), "4%h" (root-mean-square joint distance as
/// a percentage of the rest height) or a number (absolute distance).
fn parse_threshold(value: &Bound<'_, PyAny>) -> PyResult<Threshold> {
    if let Ok(s) = value.extract::<String>() {
        let text = s.trim();
        let (digits, height) = match text.strip_suffix("%h") {
            Some(d) => (Some(d), true),
            None => (text.strip_suffix('%'), false),
        };
        let p = digits
            .and_then(|v| v.trim().parse::<f64>().ok())
            .filter(|p| (0.0..=100.0).contains(p))
            .ok_or_else(|| {
                PyValueError::new_err(format!(
                    "threshold '{s}': use a number, a percentile of the local minima like \
                     '25%' or a percentage of the height like '4%h' (0 to 100)"
                ))
            })?;
        return Ok(if height {
            Threshold::Height(p / 100.0)
        } else {
            Threshold::Percentile(p)
        });
    }
    let v: f64 = value.extract()?;
    if !(v.is_finite() && v >= 0.0) {
        return Err(PyValueError::new_err(format!(
            "threshold must be a non-negative number, got {v}"
        )));
    }
    Ok(Threshold::Absolute(v))
}

/// Parses the candidate search: "all" (every frame pair) or "nearest".
fn parse_candidates(value: Option<&str>) -> PyResult<CandidateSearch> {
    match value.unwrap_or("all") {
        "all" => Ok(CandidateSearch::AllPairs),
        "nearest" => Ok(CandidateSearch::Nearest(NearestOptions::default())),
        other => Err(PyValueError::new_err(format!(
            "candidates '{other}': use 'all' (every frame pair) or 'nearest'"
        ))),
    }
}

/// A motion graph over labelled clips (see the Python `augmg.MotionGraph`). Augmented
/// transitions change it in place, behind a lock.
#[pyclass(name = "MotionGraph", module = "augmg._native", frozen)]
pub struct PyMotionGraph {
    inner: RwLock<MotionGraph>,
}

impl PyMotionGraph {
    fn new(graph: MotionGraph) -> Self {
        PyMotionGraph {
            inner: RwLock::new(graph),
        }
    }

    fn graph(&self) -> RwLockReadGuard<'_, MotionGraph> {
        self.inner.read().unwrap_or_else(|e| e.into_inner())
    }

    fn graph_mut(&self) -> RwLockWriteGuard<'_, MotionGraph> {
        self.inner.write().unwrap_or_else(|e| e.into_inner())
    }
}

/// A change's end: a label name, or (clip, start, end) frames of one graph clip.
fn parse_side(label: &str, frames: Option<(usize, usize, usize)>) -> Side {
    match frames {
        Some((clip, start, end)) => Side::Frames { clip, start, end },
        None => Side::Label(label.to_string()),
    }
}

fn motion_pair(m: augmg_core::motion::Motion, start: usize) -> (PyMotion, usize) {
    (PyMotion { inner: m }, start)
}

fn walk_dict<'py>(py: Python<'py>, walk: Walk) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("labels", walk.labels)?;
    let segments: Vec<(String, usize, usize)> = walk
        .segments
        .into_iter()
        .map(|s| (s.label, s.start, s.end))
        .collect();
    d.set_item("segments", segments)?;
    d.set_item("blend_starts", walk.blend_starts)?;
    d.set_item("sources", walk.sources)?;
    d.set_item("cost", walk.cost)?;
    d.set_item("motion", Py::new(py, PyMotion { inner: walk.motion })?)?;
    Ok(d)
}

/// The build options of `MotionGraph.build`'s keywords.
fn build_options(
    window: usize,
    threshold: Option<Bound<'_, PyAny>>,
    weights: Option<Vec<f64>>,
    pair_thresholds: Option<HashMap<(String, String), Bound<'_, PyAny>>>,
    min_self_gap: Option<usize>,
    candidates: Option<&str>,
    per_window: Option<usize>,
) -> PyResult<BuildOptions> {
    if per_window == Some(0) {
        return Err(PyValueError::new_err(
            "per_window must be at least 1 (or None: no bound)",
        ));
    }
    let mut options = BuildOptions {
        window,
        weights,
        min_self_gap,
        candidates: parse_candidates(candidates)?,
        per_window,
        ..Default::default()
    };
    match threshold {
        Some(t) => options.threshold = parse_threshold(&t)?,
        None if matches!(options.candidates, CandidateSearch::Nearest(_)) => {
            options.threshold = Threshold::Height(DEFAULT_HEIGHT);
        }
        None => {}
    }
    for ((a, b), t) in pair_thresholds.unwrap_or_default() {
        options.per_label.insert((a, b), parse_threshold(&t)?);
    }
    Ok(options)
}

type Clips = (Vec<augmg_core::motion::Motion>, Vec<Vec<String>>);

/// The motions of `clips`, checked against one label list each.
fn clips_and_labels(clips: &[PyRef<'_, PyMotion>], labels: Vec<Vec<String>>) -> PyResult<Clips> {
    if clips.len() != labels.len() {
        return Err(PyValueError::new_err(format!(
            "{} clips but {} label lists",
            clips.len(),
            labels.len()
        )));
    }
    Ok((clips.iter().map(|c| c.inner.clone()).collect(), labels))
}

/// The clips resampled to `fps` with their per-frame labels.
fn database(
    fps: f64,
    motions: Vec<augmg_core::motion::Motion>,
    labels: Vec<Vec<String>>,
) -> Result<ClipDatabase, GraphError> {
    let mut db = ClipDatabase::new(fps)?;
    // Each copy is dropped once the database holds its clip: a large library is never held
    // three times (Python's, the copies, the database's).
    for (m, l) in motions.into_iter().zip(labels) {
        db.add(&m, FrameLabels::PerFrame(l))?;
    }
    Ok(db)
}

/// Plans a build split into parts (`MotionGraph.build(executor=...)`): `(plan, parts)`, the
/// plan as checksummed bytes (the resampled clips, checked search options, bin edges) and
/// the number of parts (one per clip), each made by `graph_build_part(plan, i)` anywhere.
#[pyfunction]
#[pyo3(signature = (clips, labels, window=10, fps=30.0, weights=None, min_self_gap=None))]
pub fn graph_build_plan<'py>(
    py: Python<'py>,
    clips: Vec<PyRef<'py, PyMotion>>,
    labels: Vec<Vec<String>>,
    window: usize,
    fps: f64,
    weights: Option<Vec<f64>>,
    min_self_gap: Option<usize>,
) -> PyResult<(Bound<'py, PyBytes>, usize)> {
    let options = build_options(window, None, weights, None, min_self_gap, None, None)?;
    let (motions, labels) = clips_and_labels(&clips, labels)?;
    let (bytes, parts) = guarded(py, move || {
        let plan = BuildPlan::new(database(fps, motions, labels)?, &options)?;
        Ok::<_, GraphError>((plan.to_bytes()?, plan.parts()))
    })?;
    Ok((PyBytes::new(py, &bytes), parts))
}

/// A transition as Python sees it: (clip_a, frame_a, clip_b, frame_b, cost).
type TransitionRow = (usize, usize, usize, usize, f64);

/// The transitions `MotionGraph.build` with these arguments keeps before pruning, as
/// (clip_a, frame_a, clip_b, frame_b, cost), and the threshold's value.
#[pyfunction]
#[pyo3(signature = (clips, labels, window=10, threshold=None, fps=30.0, weights=None, pair_thresholds=None, min_self_gap=None, progress=None, candidates=None, per_window=None))]
#[allow(clippy::too_many_arguments)]
pub fn graph_select(
    py: Python<'_>,
    clips: Vec<PyRef<'_, PyMotion>>,
    labels: Vec<Vec<String>>,
    window: usize,
    threshold: Option<Bound<'_, PyAny>>,
    fps: f64,
    weights: Option<Vec<f64>>,
    pair_thresholds: Option<HashMap<(String, String), Bound<'_, PyAny>>>,
    min_self_gap: Option<usize>,
    progress: Option<PyRef<'_, PyProgress>>,
    candidates: Option<&str>,
    per_window: Option<usize>,
) -> PyResult<(Vec<TransitionRow>, f64)> {
    let options = build_options(
        window,
        threshold,
        weights,
        pair_thresholds,
        min_self_gap,
        candidates,
        per_window,
    )?;
    let (motions, labels) = clips_and_labels(&clips, labels)?;
    let progress = progress_of(progress);
    guarded(py, move || {
        let db = database(fps, motions, labels)?;
        let found = MotionGraph::candidates(&db, &options, &progress)?;
        let (kept, threshold) = MotionGraph::select_transitions(&db, &options, &found)?;
        let rows = kept
            .iter()
            .map(|t| (t.from_clip, t.i, t.to_clip, t.j, t.cost))
            .collect();
        Ok::<_, GraphError>((rows, threshold))
    })
}

/// Part `clip` of a planned build (the candidates whose source is that clip), as bytes.
#[pyfunction]
pub fn graph_build_part<'py>(
    py: Python<'py>,
    plan: Vec<u8>,
    clip: usize,
) -> PyResult<Bound<'py, PyBytes>> {
    let bytes = guarded(py, move || {
        BuildPlan::from_bytes(&plan)?
            .part(clip, &augmg_core::progress::Progress::new())?
            .to_bytes()
    })?;
    Ok(PyBytes::new(py, &bytes))
}

#[pymethods]
impl PyMotionGraph {
    /// Builds a graph. `labels[c]` holds one label per source frame of `clips[c]`.
    #[staticmethod]
    #[pyo3(signature = (clips, labels, window=10, threshold=None, fps=30.0, weights=None, pair_thresholds=None, min_self_gap=None, progress=None, candidates=None, per_window=None))]
    #[allow(clippy::too_many_arguments)]
    fn build(
        py: Python<'_>,
        clips: Vec<PyRef<'_, PyMotion>>,
        labels: Vec<Vec<String>>,
        window: usize,
        threshold: Option<Bound<'_, PyAny>>,
        fps: f64,
        weights: Option<Vec<f64>>,
        pair_thresholds: Option<HashMap<(String, String), Bound<'_, PyAny>>>,
        min_self_gap: Option<usize>,
        progress: Option<PyRef<'_, PyProgress>>,
        candidates: Option<&str>,
        per_window: Option<usize>,
    ) -> PyResult<PyMotionGraph> {
        let options = build_options(
            window,
            threshold,
            weights,
            pair_thresholds,
            min_self_gap,
            candidates,
            per_window,
        )?;
        let (motions, labels) = clips_and_labels(&clips, labels)?;
        let progress = progress_of(progress);
        let inner = guarded(py, move || {
            MotionGraph::build_with_progress(database(fps, motions, labels)?, &options, &progress)
        })?;
        Ok(PyMotionGraph::new(inner))
    }

    /// The graph of a planned build from all its parts (`graph_build_plan`,
    /// `graph_build_part`), with `build`'s threshold keywords: the graph `build` makes.
    #[staticmethod]
    #[pyo3(signature = (plan, parts, window=10, threshold=None, weights=None, pair_thresholds=None, min_self_gap=None, per_window=None))]
    #[allow(clippy::too_many_arguments)]
    fn from_parts(
        py: Python<'_>,
        plan: Vec<u8>,
        parts: Vec<Vec<u8>>,
        window: usize,
        threshold: Option<Bound<'_, PyAny>>,
        weights: Option<Vec<f64>>,
        pair_thresholds: Option<HashMap<(String, String), Bound<'_, PyAny>>>,
        min_self_gap: Option<usize>,
        per_window: Option<usize>,
    ) -> PyResult<PyMotionGraph> {
        let options = build_options(
            window,
            threshold,
            weights,
            pair_thresholds,
            min_self_gap,
            None,
            per_window,
        )?;
        let inner = guarded(py, move || {
            let parts = parts
                .iter()
                .map(|p| SourceCandidates::from_bytes(p))
                .collect::<Result<Vec<_>, _>>()?;
            BuildPlan::from_bytes(&plan)?.finish(&options, parts)
        })?;
        Ok(PyMotionGraph::new(inner))
    }

    /// Transitions kept after pruning: (clip_a, frame_a, clip_b, frame_b, cost), frames of
    /// the graph's resampled clips (`clip(i)`), indexed like `distance_matrix`.
    fn transitions(&self) -> Vec<TransitionRow> {
        self.graph()
            .transitions()
            .iter()
            .map(|t| (t.from_clip, t.i, t.to_clip, t.j, t.cost))
            .collect()
    }

    /// Per kept transition: distance, foot_skate (units/s of feet in contact on the
    /// blended frames), contact_frames and root_velocity_jump (units/s).
    fn transition_quality<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        let g = self.graph();
        let q = guarded(py, || g.transition_quality())?;
        q.iter().map(|x| quality_dict(py, x)).collect()
    }

    /// Walk through `segments` of (label, seconds): dict with motion, labels, segments,
    /// blend_starts, sources, cost. `augmented`: "cost", "prefer" or "force" (see `RouteUse`);
    /// `foot_lock` locks feet in contact on blended frames.
    #[pyo3(signature = (segments, seed=0, mismatch_cost=1.0, transition_cost=0.5, augmented="cost", foot_lock=true))]
    #[allow(clippy::too_many_arguments)]
    fn walk<'py>(
        &self,
        py: Python<'py>,
        segments: Vec<(String, f64)>,
        seed: u64,
        mismatch_cost: f64,
        transition_cost: f64,
        augmented: &str,
        foot_lock: bool,
    ) -> PyResult<Bound<'py, PyDict>> {
        let options = WalkOptions {
            costs: WalkCosts {
                mismatch: mismatch_cost,
                transition: transition_cost,
                augmented: parse_route_use(augmented)?,
            },
            foot_lock,
        };
        let g = self.graph();
        let walk = guarded(py, || g.walk(&segments, &options, seed))?;
        walk_dict(py, walk)
    }

    /// Candidate two-part transitions for the 2D pose (names, xy, scores as `match_pose`)
    /// of an annotated transition frame, cheapest enhanced distance first; `context` as
    /// `match_pose`'s, and without camera or viewpoint the camera search.
    #[pyo3(signature = (names, xy, scores, from_label, to_label, viewpoint=None, camera=None, candidates=10, max_enter=15, max_leave=15, responsiveness=0.5, match_weight=2.0, format=None, z=None, mapping=None, length_weight=0.25, from_frames=None, to_frames=None, context=Vec::new()))]
    #[allow(clippy::too_many_arguments)]
    fn augment_candidates(
        &self,
        py: Python<'_>,
        names: Vec<String>,
        xy: PyReadonlyArray2<'_, f64>,
        scores: PyReadonlyArray1<'_, f64>,
        from_label: &str,
        to_label: &str,
        viewpoint: Option<&str>,
        camera: Option<PyReadonlyArray2<'_, f64>>,
        candidates: usize,
        max_enter: usize,
        max_leave: usize,
        responsiveness: f64,
        match_weight: f64,
        format: Option<&str>,
        z: Option<PyReadonlyArray1<'_, f64>>,
        mapping: Option<HashMap<String, String>>,
        length_weight: f64,
        from_frames: Option<(usize, usize, usize)>,
        to_frames: Option<(usize, usize, usize)>,
        context: Vec<ContextPose<'_>>,
    ) -> PyResult<Vec<PyAugmentCandidate>> {
        let kp = kp_from(names, &xy, &scores, format, z.as_ref())?;
        let around = context_from(context)?;
        let view =
            parse_view(camera.as_ref(), viewpoint)?.unwrap_or(augmg_core::pose::MatchView::Search);
        let (from, to) = (
            parse_side(from_label, from_frames),
            parse_side(to_label, to_frames),
        );
        let mut opts = AugmentOptions {
            candidates,
            max_enter,
            max_leave,
            responsiveness,
            match_weight,
            ..Default::default()
        };
        opts.matching.length_weight = length_weight;
        let overrides = mapping.unwrap_or_default();
        let g = self.graph();
        let routes = guarded(py, || {
            augment::augment_candidates(&g, &kp, &around, view, &overrides, (&from, &to), &opts)
        })?;
        Ok(routes
            .into_iter()
            .map(|r| PyAugmentCandidate::new(&g, r, None))
            .collect())
    }

    /// Enhanced-distance candidates for given reference frames [(clip, frame, match_cost)].
    #[pyo3(signature = (references, from_label, to_label, max_enter=15, max_leave=15, responsiveness=0.5, match_weight=2.0, from_frames=None, to_frames=None))]
    #[allow(clippy::too_many_arguments)]
    fn enhanced_candidates(
        &self,
        py: Python<'_>,
        references: Vec<(usize, usize, f64)>,
        from_label: &str,
        to_label: &str,
        max_enter: usize,
        max_leave: usize,
        responsiveness: f64,
        match_weight: f64,
        from_frames: Option<(usize, usize, usize)>,
        to_frames: Option<(usize, usize, usize)>,
    ) -> PyResult<Vec<PyAugmentCandidate>> {
        let refs: Vec<augment::Reference> = references
            .into_iter()
            .map(|(clip, frame, match_cost)| augment::Reference {
                clip,
                frame,
                match_cost,
            })
            .collect();
        let (from, to) = (
            parse_side(from_label, from_frames),
            parse_side(to_label, to_frames),
        );
        let opts = AugmentOptions {
            max_enter,
            max_leave,
            responsiveness,
            match_weight,
            ..Default::default()
        };
        let g = self.graph();
        let routes = guarded(py, || {
            augment::enhanced_candidates(&g, &refs, &from, &to, &opts)
        })?;
        Ok(routes
            .into_iter()
            .map(|r| PyAugmentCandidate::new(&g, r, None))
            .collect())
    }

    /// Adds a candidate as an augmented transition; returns its id.
    fn add_augmented(&self, candidate: PyRef<'_, PyAugmentCandidate>) -> PyResult<u32> {
        self.graph_mut()
            .add_augmented(candidate.route)
            .map_err(to_py)
    }

    /// The augmented transitions, in the order added.
    fn augmented(&self) -> Vec<PyAugmentCandidate> {
        let g = self.graph();
        g.augmented()
            .iter()
            .map(|a| PyAugmentCandidate::new(&g, a.route, Some(a.id)))
            .collect()
    }

    /// Removes augmented transition `id`.
    fn discard_augmented(&self, id: u32) -> PyResult<()> {
        self.graph_mut()
            .discard_augmented(id)
            .map(|_| ())
            .map_err(to_py)
    }

    /// A candidate (added or not) played with `lead` frames of A before and of B after:
    /// (motion, frame where its first blend starts).
    #[pyo3(signature = (candidate, lead=10))]
    fn candidate_clip(
        &self,
        py: Python<'_>,
        candidate: PyRef<'_, PyAugmentCandidate>,
        lead: usize,
    ) -> PyResult<(PyMotion, usize)> {
        let g = self.graph();
        let route = candidate.route;
        let (m, start) = guarded(py, || g.route_clip(&route, lead))?;
        Ok(motion_pair(m, start))
    }

    /// Augmented transition `id` played like `candidate_clip`.
    #[pyo3(signature = (id, lead=10))]
    fn augmented_clip(&self, py: Python<'_>, id: u32, lead: usize) -> PyResult<(PyMotion, usize)> {
        let g = self.graph();
        let (m, start) = guarded(py, || g.augmented_clip(id, lead))?;
        Ok(motion_pair(m, start))
    }

    /// Plain transition `index` (order of `transitions()`) with `lead` frames before and
    /// after: (motion, frame where its blend starts).
    #[pyo3(signature = (index, lead=10))]
    fn transition_clip(
        &self,
        py: Python<'_>,
        index: usize,
        lead: usize,
    ) -> PyResult<(PyMotion, usize)> {
        let g = self.graph();
        let (m, start) = guarded(py, || g.transition_clip(index, lead))?;
        Ok(motion_pair(m, start))
    }

    /// Index of the cheapest kept plain transition from `from_label` to `to_label`, if any.
    fn cheapest_transition(&self, from_label: &str, to_label: &str) -> PyResult<Option<usize>> {
        let g = self.graph();
        let id = |name: &str| {
            g.database()
                .label_id(name)
                .ok_or_else(|| PyValueError::new_err(format!("unknown label '{name}'")))
        };
        Ok(g.cheapest_transition(id(from_label)?, id(to_label)?))
    }

    /// Quality of a candidate as `transition_quality` measures plain ones (distance = its
    /// enhanced total; skate over all its frames).
    fn candidate_quality<'py>(
        &self,
        py: Python<'py>,
        candidate: PyRef<'_, PyAugmentCandidate>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let g = self.graph();
        let route = candidate.route;
        let q = guarded(py, || g.route_quality(&route))?;
        quality_dict(py, &q)
    }

    /// A seeded random walk of `seconds`: the same dict as `walk`.
    #[pyo3(signature = (seconds, seed=0, foot_lock=true))]
    fn random_walk<'py>(
        &self,
        py: Python<'py>,
        seconds: f64,
        seed: u64,
        foot_lock: bool,
    ) -> PyResult<Bound<'py, PyDict>> {
        let options = WalkOptions {
            foot_lock,
            ..Default::default()
        };
        let g = self.graph();
        let walk = guarded(py, || g.random_walk(seconds, seed, &options))?;
        walk_dict(py, walk)
    }

    /// Counts before and after pruning, the threshold, dropped labels; `nodes`, `edges` and
    /// `components` count the graph walks use (with the accepted augmented transitions,
    /// `augmented`).
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let g = self.graph();
        let s = g.summary();
        let active = g.structure();
        let d = PyDict::new(py);
        set_fields!(d, s; clips, frames, local_minima, threshold, transitions_selected);
        d.set_item("threshold_height", g.height_fraction(s.threshold))?;
        set_fields!(d, s; nodes_before, edges_before, components_before);
        d.set_item("nodes", active.nodes.len())?;
        d.set_item("edges", active.edges.len())?;
        set_fields!(d, s; transitions);
        d.set_item("augmented", g.augmented().len())?;
        d.set_item("components", active.components().len())?;
        d.set_item("labels_dropped", s.labels_dropped.clone())?;
        d.set_item("notes", g.database().notes.clone())?;
        Ok(d)
    }

    /// Distance distribution: (bin edges, counts of all entries, counts of local minima).
    fn histogram(&self) -> (Vec<f64>, Vec<u64>, Vec<u64>) {
        let g = self.graph();
        let h = g.histogram();
        (h.edges.clone(), h.all.clone(), h.minima.clone())
    }

    /// Label names.
    #[getter]
    fn labels(&self) -> Vec<String> {
        self.graph().database().label_names().to_vec()
    }

    /// Clip names in build order.
    #[getter]
    fn clip_names(&self) -> Vec<String> {
        self.graph()
            .database()
            .clips()
            .iter()
            .map(|c| c.name.clone())
            .collect()
    }

    /// The graph's frame rate.
    #[getter]
    fn fps(&self) -> f64 {
        self.graph().database().fps()
    }

    /// Blend window in frames.
    #[getter]
    fn window(&self) -> usize {
        self.graph().window()
    }

    /// Joint weights of the distance.
    #[getter]
    fn weights(&self) -> Vec<f64> {
        self.graph().weights().to_vec()
    }

    /// Clip `index` as resampled into the graph.
    fn clip(&self, index: usize) -> PyResult<PyMotion> {
        let g = self.graph();
        let clips = g.database().clips();
        let c = clips.get(index).ok_or_else(|| {
            PyValueError::new_err(format!("clip {index} out of range 0..{}", clips.len()))
        })?;
        Ok(PyMotion {
            inner: c.motion.clone(),
        })
    }

    /// Per-frame labels of clip `index` in the graph.
    fn clip_labels(&self, index: usize) -> PyResult<Vec<String>> {
        let g = self.graph();
        let db = g.database();
        let c = db.clips().get(index).ok_or_else(|| {
            PyValueError::new_err(format!("clip {index} out of range 0..{}", db.clips().len()))
        })?;
        Ok(c.labels
            .iter()
            .map(|&l| db.label_names()[l as usize].clone())
            .collect())
    }

    /// Graphviz DOT text.
    fn to_dot(&self) -> String {
        self.graph().to_dot()
    }

    /// Save to a versioned binary file.
    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let g = self.graph();
        guarded(py, || g.save(&path))
    }

    /// Load a file written by `save`.
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<PyMotionGraph> {
        guarded(py, || MotionGraph::load(&path)).map(PyMotionGraph::new)
    }
}
