//! Transition candidates: local minima of the windowed distance over every clip pair,
//! the distance distribution, and the threshold that selects transitions.

use std::collections::HashMap;
use std::sync::Mutex;

use super::database::ClipDatabase;
use super::distance::{Alignment, DistanceInputs, PreparedCloud};
use super::point_cloud::PointCloud;
use crate::graph::GraphError;
use crate::progress::Progress;

/// A transition from clip `from_clip` to `to_clip` at distance entry (i, j): frames
/// i-k+1..=i of the source are blended with frames j..=j+k-1 of the target.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Transition {
    pub from_clip: usize,
    pub i: usize,
    pub to_clip: usize,
    pub j: usize,
    pub cost: f64,
    pub alignment: Alignment,
}

/// How the transition threshold is chosen.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Threshold {
    /// Keep local minima up to this percentile (0..100) of all local-minimum values.
    Percentile(f64),
    /// Keep local minima with D at most this value.
    Absolute(f64),
    /// Keep local minima whose root-mean-square joint distance after the alignment,
    /// sqrt(D / (k sum w)), is at most this fraction of the skeleton's rest height: a
    /// physical bound that means the same on every skeleton and library size.
    Height(f64),
}

/// Default: a quarter of the local minima, the cheapest ones.
pub const DEFAULT_PERCENTILE: f64 = 25.0;

/// Default of the nearest-window search, which cannot rank every minimum: joints a
/// root-mean-square 4% of the rest height apart (on the shared CMU clips the 25th percentile
/// of the local minima lies at 4.8-6.9%).
pub const DEFAULT_HEIGHT: f64 = 0.04;

/// Log-spaced histogram of distance values.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct Histogram {
    /// Bin edges, len bins + 1.
    pub edges: Vec<f64>,
    /// Finite distance entries per bin, of every `HISTOGRAM_ROW_STEP`-th row.
    pub all: Vec<u64>,
    /// Local minima per bin.
    pub minima: Vec<u64>,
}

/// What candidate search found.
pub struct Candidates {
    pub minima: Vec<Transition>,
    pub histogram: Histogram,
}

/// Options for candidate search.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct SearchOptions {
    pub window: usize,
    /// Per-joint weights (all joints of the skeleton).
    pub weights: Vec<f64>,
    /// Within one clip, ignore pairs whose blend starts fewer than this many frames apart.
    pub min_self_gap: usize,
}

pub(super) const BINS: usize = 64;
/// The histogram of all entries counts every this many rows (it is for display).
pub const HISTOGRAM_ROW_STEP: usize = 4;

/// Local minima of D for every ordered clip pair, computed band by band in parallel.
/// Reports one unit of `progress` per band and stops early when it is cancelled.
pub fn find_candidates(
    db: &ClipDatabase,
    options: &SearchOptions,
    progress: &Progress,
) -> Result<Candidates, GraphError> {
    let clouds = prepared_clouds(db, options);
    let edges = edges_of(&clouds, options)?;
    progress.add_total(bands(&clouds, 0..clouds.len()));
    let parts = (0..clouds.len())
        .map(|a| source_candidates(&clouds, options, &edges, a, progress))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(merge_candidates(edges, parts))
}

/// The candidates whose source is one clip: its local minima against every clip and its
/// rows' histogram counts; the independent unit of work of a distributed build
/// ([`candidate_edges`], this per clip anywhere, then [`merge_candidates`]).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SourceCandidates {
    /// The source clip.
    pub clip: usize,
    pub minima: Vec<Transition>,
    /// Sampled distance entries per histogram bin.
    pub counts: Vec<u64>,
}

pub(super) fn point_clouds(db: &ClipDatabase, options: &SearchOptions) -> Vec<PointCloud> {
    db.clips()
        .iter()
        .map(|c| PointCloud::new(&c.motion, &options.weights))
        .collect()
}

/// [`point_clouds`] prepared for distances (their window sums made once).
fn prepared_clouds(db: &ClipDatabase, options: &SearchOptions) -> Vec<PreparedCloud> {
    point_clouds(db, options)
        .into_iter()
        .map(PreparedCloud::new)
        .collect()
}

/// Distance bands of the source clips `sources` against every clip (the progress units).
fn bands(clouds: &[PreparedCloud], sources: std::ops::Range<usize>) -> u64 {
    (clouds[sources]
        .iter()
        .map(|c| c.cloud.frames.div_ceil(super::distance::BAND))
        .sum::<usize>()
        * clouds.len()) as u64
}

/// The histogram's bin edges, from a coarse sample of the distance entries (every 31st row
/// and column of every clip pair): the first step of a build, shared by every part.
pub fn candidate_edges(db: &ClipDatabase, options: &SearchOptions) -> Result<Vec<f64>, GraphError> {
    edges_of(&prepared_clouds(db, options), options)
}

fn edges_of(clouds: &[PreparedCloud], options: &SearchOptions) -> Result<Vec<f64>, GraphError> {
    let k = options.window;
    let mut samples: Vec<f64> = Vec::new();
    for (a, ca) in clouds.iter().enumerate() {
        for (b, cb) in clouds.iter().enumerate() {
            let inputs = DistanceInputs::prepared(ca, cb, k)?;
            let (na, nb) = inputs.shape();
            for i in (k.saturating_sub(1)..na).step_by(31) {
                for j in (0..nb.saturating_sub(k) + 1).step_by(31) {
                    if inputs.fits(i, j) && !(a == b && trivial(i, j, k, options.min_self_gap)) {
                        samples.push(inputs.entry(i, j).expect("fits").0);
                    }
                }
            }
        }
    }
    Ok(log_edges(&samples))
}

/// [`SourceCandidates`] of clip `a` against every clip of `db`, with the bin `edges` of
/// [`candidate_edges`]; `progress` counts its distance bands and cancels.
pub fn clip_candidates(
    db: &ClipDatabase,
    options: &SearchOptions,
    edges: &[f64],
    a: usize,
    progress: &Progress,
) -> Result<SourceCandidates, GraphError> {
    if a >= db.clips().len() || edges.len() != BINS + 1 {
        return Err(GraphError::Invalid(format!(
            "candidates of clip {a}: the graph has {} clips and needs {} bin edges, got {}",
            db.clips().len(),
            BINS + 1,
            edges.len()
        )));
    }
    let clouds = prepared_clouds(db, options);
    progress.add_total(bands(&clouds, a..a + 1));
    source_candidates(&clouds, options, edges, a, progress)
}

fn source_candidates(
    clouds: &[PreparedCloud],
    options: &SearchOptions,
    edges: &[f64],
    a: usize,
    progress: &Progress,
) -> Result<SourceCandidates, GraphError> {
    let k = options.window;
    let ca = &clouds[a];
    let found = Mutex::new(Vec::new());
    let all = Mutex::new(vec![0u64; BINS]);
    for (b, cb) in clouds.iter().enumerate() {
        let inputs = DistanceInputs::prepared(ca, cb, k)?;
        let (_, nb) = inputs.shape();
        inputs.for_each_band(|band, rows| {
            if progress.is_cancelled() {
                return;
            }
            let mut local = Vec::new();
            let mut counts = vec![0u64; BINS];
            for i in rows {
                let row = band.row(i);
                for (j, &d) in row.iter().enumerate() {
                    if !d.is_finite() || (a == b && trivial(i, j, k, options.min_self_gap)) {
                        continue;
                    }
                    if i % HISTOGRAM_ROW_STEP == 0 {
                        counts[bin(edges, d)] += 1;
                    }
                    // Most entries lose to a neighbour in their row: the full test's
                    // comparisons for (i, j - 1) and (i, j + 1), made first.
                    if (j > 0 && row[j - 1] <= d) || (j + 1 < nb && row[j + 1] < d) {
                        continue;
                    }
                    if is_local_minimum(band, i, j, d) {
                        let (cost, alignment) = inputs.entry(i, j).expect("finite entry fits");
                        local.push(Transition {
                            from_clip: a,
                            i,
                            to_clip: b,
                            j,
                            cost,
                            alignment,
                        });
                    }
                }
            }
            found.lock().expect("no poisoned lock").extend(local);
            let mut total = all.lock().expect("no poisoned lock");
            total.iter_mut().zip(&counts).for_each(|(t, c)| *t += c);
            progress.advance(1);
        });
        if progress.is_cancelled() {
            return Err(GraphError::Cancelled);
        }
    }
    let mut minima = found.into_inner().expect("no poisoned lock");
    minima.sort_by_key(|t| (t.from_clip, t.i, t.to_clip, t.j));
    Ok(SourceCandidates {
        clip: a,
        minima,
        counts: all.into_inner().expect("no poisoned lock"),
    })
}

/// The candidates of a whole build from its parts (one per source clip, any order): minima
/// in (source, i, target, j) order and summed histogram counts, as [`find_candidates`] gives.
pub fn merge_candidates(edges: Vec<f64>, mut parts: Vec<SourceCandidates>) -> Candidates {
    parts.sort_by_key(|p| p.clip);
    let mut all = vec![0u64; BINS];
    let mut minima = Vec::new();
    for p in parts {
        all.iter_mut().zip(&p.counts).for_each(|(t, c)| *t += c);
        minima.extend(p.minima);
    }
    let mut minima_counts = vec![0u64; BINS];
    for t in &minima {
        minima_counts[bin(&edges, t.cost)] += 1;
    }
    Candidates {
        minima,
        histogram: Histogram {
            edges,
            all,
            minima: minima_counts,
        },
    }
}

/// Same-clip pairs that would jump by less than `gap` frames.
pub(super) fn trivial(i: usize, j: usize, k: usize, gap: usize) -> bool {
    let start = i + 1 - k;
    start.abs_diff(j) < gap
}

/// D(i, j) is no larger than its 8 neighbours, ties broken by position so that a flat
/// valley yields one minimum.
fn is_local_minimum(band: &super::distance::Band, i: usize, j: usize, d: f64) -> bool {
    let last_row = band.first_row + band.rows;
    is_minimum_among(i, j, d, |ni, nj| {
        (ni >= band.first_row && ni < last_row && nj < band.cols).then(|| band.at(ni, nj))
    })
}

/// [`is_local_minimum`] over any store of entries: `at(i, j)` is D(i, j), or `None` where
/// (i, j) lies outside the matrix.
pub(super) fn is_minimum_among(
    i: usize,
    j: usize,
    d: f64,
    at: impl Fn(usize, usize) -> Option<f64>,
) -> bool {
    for di in -1i64..=1 {
        for dj in -1i64..=1 {
            if di == 0 && dj == 0 {
                continue;
            }
            let (ni, nj) = (i as i64 + di, j as i64 + dj);
            if ni < 0 || nj < 0 {
                continue;
            }
            let Some(e) = at(ni as usize, nj as usize) else {
                continue;
            };
            if e < d || (e == d && (di, dj) < (0, 0)) {
                return false;
            }
        }
    }
    true
}

pub(super) fn log_edges(samples: &[f64]) -> Vec<f64> {
    let positive: Vec<f64> = samples.iter().copied().filter(|&d| d > 0.0).collect();
    let (lo, hi) = if positive.is_empty() {
        (1e-6, 1.0)
    } else {
        let lo = positive.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = positive.iter().copied().fold(0.0, f64::max);
        (lo * 0.5, hi * 2.0)
    };
    let (a, b) = (lo.ln(), hi.max(lo * 10.0).ln());
    (0..=BINS)
        .map(|i| (a + (b - a) * i as f64 / BINS as f64).exp())
        .collect()
}

pub(super) fn bin(edges: &[f64], d: f64) -> usize {
    edges[1..BINS].partition_point(|&e| e <= d)
}

/// The threshold value (in D) for a set of local-minimum costs; `height_scale` is D of a
/// root-mean-square joint distance of one rest height ([`height_scale`]).
pub fn threshold_value(threshold: Threshold, minima: &[f64], height_scale: f64) -> f64 {
    match threshold {
        Threshold::Absolute(v) => v,
        Threshold::Height(f) => f * f * height_scale,
        Threshold::Percentile(p) => {
            if minima.is_empty() {
                return f64::INFINITY;
            }
            let mut v = minima.to_vec();
            v.sort_by(f64::total_cmp);
            let rank = (p.clamp(0.0, 100.0) / 100.0 * (v.len() - 1) as f64).round() as usize;
            v[rank]
        }
    }
}

/// D of two windows whose every joint lies one rest height apart: k sum(w) h^2, with h the
/// first clip's rest height ([`Threshold::Height`] f is f^2 times this).
pub fn height_scale(db: &ClipDatabase, window: usize, weights: &[f64]) -> f64 {
    let h = db
        .clips()
        .first()
        .map_or(1.0, |c| c.motion.skeleton().rest_extent(1));
    window as f64 * weights.iter().sum::<f64>() * h * h
}

/// Keeps the minima under their threshold: the default, or a per label pair override keyed
/// by (label of the source's last blended frame, label of the target's first).
pub fn select(
    db: &ClipDatabase,
    minima: &[Transition],
    default: Threshold,
    per_label: &HashMap<(u32, u32), Threshold>,
    height_scale: f64,
) -> (Vec<Transition>, f64) {
    let costs: Vec<f64> = minima.iter().map(|t| t.cost).collect();
    let base = threshold_value(default, &costs, height_scale);
    let mut by_pair: HashMap<(u32, u32), f64> = HashMap::new();
    for (&pair, &th) in per_label {
        let pair_costs: Vec<f64> = minima
            .iter()
            .filter(|t| label_pair(db, t) == pair)
            .map(|t| t.cost)
            .collect();
        by_pair.insert(pair, threshold_value(th, &pair_costs, height_scale));
    }
    let kept = minima
        .iter()
        .filter(|t| t.cost <= *by_pair.get(&label_pair(db, t)).unwrap_or(&base))
        .copied()
        .collect();
    (kept, base)
}

/// (source label at frame i, target label at frame j) of a transition.
pub fn label_pair(db: &ClipDatabase, t: &Transition) -> (u32, u32) {
    (
        db.clips()[t.from_clip].labels[t.i],
        db.clips()[t.to_clip].labels[t.j],
    )
}
