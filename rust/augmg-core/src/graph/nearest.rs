//! Transition candidates without all pairs. Each window of k frames becomes a point: its
//! joints in the window's own floor frame (centred on the window's weighted centroid, turned
//! to the root's heading) at a few frames, weighted so that squared distances between points
//! approximate Kovar's D, reduced by PCA (a projection: it never lengthens a distance). Window
//! starts on a grid of `stride` frames are searched for neighbours within reach of the
//! threshold (exactly: an inverted file of k-means cells visited nearest first, skipping cells
//! the triangle inequality rules out, matrix products for the distances), and the exact
//! distance is computed only in tiles around those pairs, where its local minima are found as
//! the all-pairs search finds them. With a per-window bound a query keeps its nearest few
//! pairs and stops once no cell can hold a nearer one. Recall against all pairs is measured
//! (`bench/graph_scale.py`), not assumed.

use std::collections::{BTreeMap, BTreeSet};

use nalgebra::{DMatrix, SymmetricEigen};
use rayon::prelude::*;

use super::database::ClipDatabase;
use super::distance::{DistanceInputs, PreparedCloud};
use super::point_cloud::PointCloud;
use super::transitions::{
    bin, is_minimum_among, log_edges, point_clouds, trivial, Candidates, Histogram, SearchOptions,
    Transition, BINS,
};
use crate::graph::GraphError;
use crate::progress::Progress;
use crate::rng::SplitMix64;

/// How the nearest-window search runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NearestOptions {
    /// PCA dimensions of a window's point.
    pub dims: usize,
    /// Window starts are indexed and queried every this many frames.
    pub stride: usize,
    /// Pairs of points closer than `reach` times the threshold (in D) mark a neighbourhood.
    pub reach: f64,
}

impl Default for NearestOptions {
    fn default() -> Self {
        NearestOptions {
            dims: 24,
            stride: 2,
            reach: 4.0,
        }
    }
}

/// Neighbours a query window keeps when the build keeps at most `per_window` transitions
/// per neighbourhood: four times as many, the nearest (on the development scale library,
/// CMU 01_01 and 01_03 to 20,000 frames, twice as many kept 97.6-98.8% of the transitions,
/// four times 99.7-99.96%, eight times 99.99-100%).
fn options_cap(per_window: Option<usize>) -> Option<usize> {
    per_window.map(|m| m.max(1).saturating_mul(4))
}

/// Frames of a window sampled for its point.
const TAPS: usize = 3;
/// Side of the tiles of D computed around neighbour pairs.
const TILE: usize = 16;
/// Rows of the matrix products of the radius search (queries, and points of a cell).
const CHUNK: usize = 1024;
/// Windows sampled to fit the PCA, and distance entries sampled for the histogram.
const SAMPLES: usize = 8192;

/// Local minima of D near the pairs of windows closer than the reach of `threshold` (a
/// value of D), for every ordered clip pair; with `per_window`, each query window keeps only
/// its nearest few pairs (see [`crate::graph::BuildOptions::per_window`]). The histogram's
/// "all" counts a random sample of entries. Progress: one unit for the descriptors, one per
/// cell of the radius search and per batch of tiles.
pub fn nearest_candidates(
    db: &ClipDatabase,
    options: &SearchOptions,
    nearest: &NearestOptions,
    threshold: f64,
    per_window: Option<usize>,
    progress: &Progress,
) -> Result<Candidates, GraphError> {
    if nearest.dims == 0
        || nearest.stride == 0
        || !(nearest.reach.is_finite() && nearest.reach > 0.0)
    {
        return Err(GraphError::Invalid(format!(
            "nearest-window search: dims and stride need at least 1 and reach a positive number, \
             got {nearest:?}"
        )));
    }
    if !(threshold.is_finite() && threshold >= 0.0) {
        return Err(GraphError::Invalid(format!(
            "nearest-window search needs a finite threshold distance, got {threshold}"
        )));
    }
    let k = options.window;
    let prepared: Vec<PreparedCloud> = point_clouds(db, options)
        .into_iter()
        .map(PreparedCloud::new)
        .collect();
    let clouds: Vec<&PointCloud> = prepared.iter().map(|p| &p.cloud).collect();
    for p in prepared.iter().skip(1) {
        DistanceInputs::prepared(&prepared[0], p, k)?;
    }
    let headings: Vec<Vec<[f64; 2]>> = db.clips().iter().map(|c| headings(&c.motion)).collect();
    let windows: Vec<(usize, usize)> = clouds
        .iter()
        .enumerate()
        .flat_map(|(c, cloud)| {
            let last = (cloud.frames + 1).saturating_sub(k);
            (0..last).step_by(nearest.stride).map(move |f| (c, f))
        })
        .collect();
    // Progress: one unit for the descriptors, one per cell of the radius search, and as
    // many again shared out over the batches of tiles (their count is known only later).
    let units = cell_count(windows.len()) as u64;
    progress.add_total(1 + 2 * units);
    let codes = project(&clouds, &headings, &windows, k, nearest.dims);
    let dims = codes.len() / windows.len().max(1);
    progress.advance(1);
    let clip_of: Vec<usize> = windows.iter().map(|w| w.0).collect();
    let label_of: Vec<u32> = windows
        .iter()
        .map(|&(c, f)| db.clips()[c].labels[f])
        .collect();
    let cap = options_cap(per_window);
    let hits = radius_pairs(
        &codes,
        dims,
        nearest.reach * threshold,
        &clip_of,
        &label_of,
        cap,
        progress,
    )?;
    let tiles = tiles_of(
        &hits,
        &windows,
        &clouds,
        k,
        nearest.stride,
        options.min_self_gap,
    );
    let batches: Vec<Vec<(usize, usize, usize, usize)>> = group_tiles(tiles);
    let batches_done = std::sync::atomic::AtomicU64::new(0);
    let share = |done: u64| done * units / (batches.len() as u64).max(1);
    if batches.is_empty() {
        progress.advance(units);
    }
    let found: Vec<Vec<Transition>> = batches
        .par_iter()
        .map(|batch| {
            if progress.is_cancelled() {
                return Err(GraphError::Cancelled);
            }
            let (a, b) = (batch[0].0, batch[0].1);
            let inputs = DistanceInputs::prepared(&prepared[a], &prepared[b], k)?;
            let mut out = Vec::new();
            for &(_, _, ti, tj) in batch {
                tile_minima(&inputs, (a, b), (ti, tj), options, &mut out);
            }
            let done = batches_done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            progress.advance(share(done) - share(done - 1));
            Ok(out)
        })
        .collect::<Result<_, _>>()?;
    let mut minima: Vec<Transition> = found.into_iter().flatten().collect();
    minima.sort_by_key(|t| (t.from_clip, t.i, t.to_clip, t.j));
    let samples = sampled_entries(&prepared, options)?;
    let edges = log_edges(&samples);
    let mut all = vec![0u64; BINS];
    samples.iter().for_each(|&d| all[bin(&edges, d)] += 1);
    let mut counts = vec![0u64; BINS];
    minima.iter().for_each(|t| counts[bin(&edges, t.cost)] += 1);
    Ok(Candidates {
        minima,
        histogram: Histogram {
            edges,
            all,
            minima: counts,
        },
    })
}

/// Per frame, the root's heading on the floor as a unit (x, z) vector: the root's X axis and
/// its Z axis turned a quarter back, summed, so that neither alone decides when it points up.
fn headings(motion: &crate::motion::Motion) -> Vec<[f64; 2]> {
    (0..motion.frame_count())
        .map(|f| {
            let q = motion.frame_rotations(f)[0];
            let (x, z) = (q * glam::DVec3::X, q * glam::DVec3::Z);
            let (hx, hz) = (x.x + z.z, x.z - z.x);
            let len = hx.hypot(hz);
            if len > 1e-9 {
                [hx / len, hz / len]
            } else {
                [1.0, 0.0]
            }
        })
        .collect()
}

/// The point of the window of `cloud` starting at `start`, written to `out` (TAPS x points x 3).
fn describe(cloud: &PointCloud, heading: &[[f64; 2]], start: usize, k: usize, out: &mut [f64]) {
    let n = cloud.frames;
    let total: f64 = cloud.weights.iter().sum::<f64>() * k as f64;
    let (mut cx, mut cz) = (0.0, 0.0);
    for (j, &w) in cloud.weights.iter().enumerate() {
        for f in start..start + k {
            cx += w * cloud.x[j * n + f];
            cz += w * cloud.z[j * n + f];
        }
    }
    let (cx, cz) = (cx / total, cz / total);
    let [hx, hz] = heading[start + k / 2];
    let scale = k as f64 / TAPS as f64;
    for t in 0..TAPS {
        let f = start + (t * (k - 1)).div_ceil(TAPS - 1);
        for (j, &w) in cloud.weights.iter().enumerate() {
            let s = (w * scale).sqrt();
            let (x, z) = (cloud.x[j * n + f] - cx, cloud.z[j * n + f] - cz);
            let o = (t * cloud.joints + j) * 3;
            out[o] = s * (x * hx + z * hz);
            out[o + 1] = s * cloud.y[j * n + f];
            out[o + 2] = s * (z * hx - x * hz);
        }
    }
}

/// The windows' points reduced to their `dims` principal components (row-major, windows x
/// dims, fewer when the points span fewer dimensions).
fn project(
    clouds: &[&PointCloud],
    headings: &[Vec<[f64; 2]>],
    windows: &[(usize, usize)],
    k: usize,
    dims: usize,
) -> Vec<f64> {
    let full = TAPS * clouds[0].joints * 3;
    let step = windows.len().div_ceil(SAMPLES).max(1);
    let sample: Vec<(usize, usize)> = windows.iter().step_by(step).copied().collect();
    let mut x = vec![0.0; sample.len() * full];
    x.par_chunks_mut(full)
        .zip(&sample)
        .for_each(|(row, &(c, f))| describe(clouds[c], &headings[c], f, k, row));
    let mean: Vec<f64> = (0..full)
        .map(|d| x.iter().skip(d).step_by(full).sum::<f64>() / sample.len().max(1) as f64)
        .collect();
    x.chunks_exact_mut(full)
        .for_each(|row| row.iter_mut().zip(&mean).for_each(|(v, m)| *v -= m));
    let mut cov = vec![0.0; full * full];
    // SAFETY: x is sample x full (row-major), its transpose full x sample; cov is full x
    // full; every slice holds the elements its strides address.
    unsafe {
        matrixmultiply::dgemm(
            full,
            sample.len(),
            full,
            1.0,
            x.as_ptr(),
            1,
            full as isize,
            x.as_ptr(),
            full as isize,
            1,
            0.0,
            cov.as_mut_ptr(),
            full as isize,
            1,
        );
    }
    let eig = SymmetricEigen::new(DMatrix::from_row_slice(full, full, &cov));
    let mut order: Vec<usize> = (0..full).collect();
    order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    let dims = dims.min(full);
    // Basis: full x dims, column c the c-th principal direction.
    let mut basis = vec![0.0; full * dims];
    for (c, &e) in order[..dims].iter().enumerate() {
        for d in 0..full {
            basis[d * dims + c] = eig.eigenvectors[(d, e)];
        }
    }
    let mut codes = vec![0.0; windows.len() * dims];
    codes
        .par_chunks_mut(dims * 256)
        .zip(windows.par_chunks(256))
        .for_each(|(out, part)| {
            let mut rows = vec![0.0; part.len() * full];
            for (row, &(c, f)) in rows.chunks_exact_mut(full).zip(part) {
                describe(clouds[c], &headings[c], f, k, row);
                row.iter_mut().zip(&mean).for_each(|(v, m)| *v -= m);
            }
            // SAFETY: rows is part x full, basis full x dims, out part x dims (row-major).
            unsafe {
                matrixmultiply::dgemm(
                    part.len(),
                    full,
                    dims,
                    1.0,
                    rows.as_ptr(),
                    full as isize,
                    1,
                    basis.as_ptr(),
                    dims as isize,
                    1,
                    0.0,
                    out.as_mut_ptr(),
                    dims as isize,
                    1,
                );
            }
        });
    codes
}

/// Cells of an inverted file over the codes: k-means centroids, each cell's members and the
/// largest distance of a member from its centroid. A query within `R` of a point in a cell is
/// within `R + radius` of its centroid (the triangle inequality), so cells farther than that
/// are skipped without losing a pair.
struct Cells {
    dims: usize,
    centroids: Vec<f64>,
    members: Vec<Vec<u32>>,
    radius: Vec<f64>,
}

/// Cells of the inverted file over `n` codes: about sqrt(n), at least one.
fn cell_count(n: usize) -> usize {
    ((n as f64).sqrt().ceil() as usize).max(1)
}

/// Lloyd iterations of the cells' k-means (on a sample).
const KMEANS_ROUNDS: usize = 8;

impl Cells {
    /// [`cell_count`] cells over the rows of `codes` (n x dims), seeded by evenly spaced rows.
    fn new(codes: &[f64], dims: usize) -> Cells {
        let n = codes.len() / dims;
        let count = cell_count(n);
        let row = |i: usize| &codes[i * dims..(i + 1) * dims];
        let mut centroids: Vec<f64> = (0..count)
            .flat_map(|c| row(c * n / count).to_vec())
            .collect();
        let step = n.div_ceil(64 * count).max(1);
        let sample: Vec<usize> = (0..n).step_by(step).collect();
        for _ in 0..KMEANS_ROUNDS {
            let nearest = nearest_centroids(&sample, codes, &centroids, dims);
            let mut sums = vec![0.0; count * dims];
            let mut sizes = vec![0usize; count];
            for (&i, &c) in sample.iter().zip(&nearest) {
                sizes[c] += 1;
                sums[c * dims..(c + 1) * dims]
                    .iter_mut()
                    .zip(row(i))
                    .for_each(|(s, v)| *s += v);
            }
            for c in (0..count).filter(|&c| sizes[c] > 0) {
                for d in 0..dims {
                    centroids[c * dims + d] = sums[c * dims + d] / sizes[c] as f64;
                }
            }
        }
        let all: Vec<usize> = (0..n).collect();
        let nearest = nearest_centroids(&all, codes, &centroids, dims);
        let mut members = vec![Vec::new(); count];
        let mut radius = vec![0.0f64; count];
        for (i, &c) in nearest.iter().enumerate() {
            members[c].push(i as u32);
            radius[c] = radius[c].max(dist2(row(i), &centroids[c * dims..(c + 1) * dims]).sqrt());
        }
        Cells {
            dims,
            centroids,
            members,
            radius,
        }
    }

    /// Per query row of `qm` (rows x dims), the squared distance below which no member of
    /// each cell can lie: (|q - centroid| - radius)^2, 0 inside the cell's ball.
    fn bounds(&self, qm: &[f64]) -> Vec<Vec<f64>> {
        qm.chunks_exact(self.dims)
            .map(|q| {
                self.centroids
                    .chunks_exact(self.dims)
                    .zip(&self.radius)
                    .map(|(c, r)| (dist2(q, c).sqrt() - r).max(0.0).powi(2))
                    .collect()
            })
            .collect()
    }
}

/// The `cap` nearest of `hits` (ties by index), in any order.
fn keep_nearest(hits: &mut Vec<(f64, u32)>, cap: usize) {
    if cap < hits.len() {
        hits.select_nth_unstable_by(cap, |a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        hits.truncate(cap);
    }
}

fn dist2(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

/// The nearest centroid of each of the `rows` of `codes`.
fn nearest_centroids(rows: &[usize], codes: &[f64], centroids: &[f64], dims: usize) -> Vec<usize> {
    rows.par_iter()
        .map(|&i| {
            let p = &codes[i * dims..(i + 1) * dims];
            let mut best = (f64::INFINITY, 0);
            for (c, centre) in centroids.chunks_exact(dims).enumerate() {
                let d = dist2(p, centre);
                if d < best.0 {
                    best = (d, c);
                }
            }
            best.1
        })
        .collect()
}

/// The ordered pairs (q, p), q != p, of rows of `codes` within squared distance `reach`
/// where the distance from q is lowest among p's neighbours on the grid (p +- 1 in the same
/// clip; `clip_of[w]` is window w's clip): a run of windows near q yields its lowest points,
/// not its whole length. (Minima over q +- 1 as well would thin the pairs further but lose
/// about 2% of the transitions.) With `cap`, each q keeps its nearest `cap` pairs of each
/// target label (`label_of[w]`: the label at window w's first frame). The search
/// visits the cells of an inverted file ([`Cells`]) nearest first and skips those that cannot
/// hold a pair within reach (or, once a query has `cap` pairs, a nearer one): exact, and far
/// below all pairs when the reach or the cap is small beside the library. `progress` advances
/// by one per cell.
fn radius_pairs(
    codes: &[f64],
    dims: usize,
    reach: f64,
    clip_of: &[usize],
    label_of: &[u32],
    cap: Option<usize>,
    progress: &Progress,
) -> Result<Vec<(u32, u32)>, GraphError> {
    let n = clip_of.len();
    let labels = label_of.iter().map(|&l| l as usize + 1).max().unwrap_or(1);
    if n == 0 || dims == 0 {
        progress.advance(cell_count(n) as u64);
        return Ok(Vec::new());
    }
    let cells = Cells::new(codes, dims);
    let row = |i: usize| &codes[i * dims..(i + 1) * dims];
    let norms: Vec<f64> = (0..n).map(|i| row(i).iter().map(|v| v * v).sum()).collect();
    let gather = |ids: &[u32]| -> Vec<f64> {
        ids.iter()
            .flat_map(|&i| row(i as usize).iter().copied())
            .collect()
    };
    let found: Vec<Vec<(u32, u32)>> = (0..cells.members.len())
        .into_par_iter()
        .map(|qc| {
            if progress.is_cancelled() {
                return Err(GraphError::Cancelled);
            }
            let mut out = Vec::new();
            for queries in cells.members[qc].chunks(CHUNK) {
                let qm = gather(queries);
                let bounds = cells.bounds(&qm);
                // Cells nearest the chunk first; a query's limit drops to its cap-th best
                // distance once it has that many, and a cell no query can reach ends the search.
                let lowest = |c: usize| bounds.iter().map(|b| b[c]).fold(f64::INFINITY, f64::min);
                let mut order: Vec<(f64, usize)> = (0..cells.members.len())
                    .filter(|&c| !cells.members[c].is_empty())
                    .map(|c| (lowest(c), c))
                    .collect();
                order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                // Per query and target label: the pairs so far and the distance a new one
                // must beat; per query, the largest of those (what a cell must come within).
                let mut limit = vec![vec![reach; labels]; queries.len()];
                let mut widest = vec![reach; queries.len()];
                let mut hits: Vec<Vec<Vec<(f64, u32)>>> =
                    vec![vec![Vec::new(); labels]; queries.len()];
                for &(low, c) in &order {
                    if low > widest.iter().copied().fold(0.0, f64::max) {
                        break;
                    }
                    if bounds.iter().zip(&widest).all(|(b, l)| b[c] > *l) {
                        continue;
                    }
                    for points in cells.members[c].chunks(CHUNK) {
                        let pm = gather(points);
                        let mut g = vec![0.0; queries.len() * points.len()];
                        // SAFETY: qm is queries x dims, pm points x dims (row-major; pm read
                        // transposed), g queries x points; each holds what its strides address.
                        unsafe {
                            matrixmultiply::dgemm(
                                queries.len(),
                                dims,
                                points.len(),
                                -2.0,
                                qm.as_ptr(),
                                dims as isize,
                                1,
                                pm.as_ptr(),
                                1,
                                dims as isize,
                                0.0,
                                g.as_mut_ptr(),
                                points.len() as isize,
                                1,
                            );
                        }
                        for (r, &q) in queries.iter().enumerate() {
                            let q = q as usize;
                            let d = |p: usize| dist2(row(q), row(p));
                            for (col, &p) in points.iter().enumerate() {
                                let p = p as usize;
                                // The product's value, then the exact one near the limit.
                                let rough = g[r * points.len() + col] + norms[q] + norms[p];
                                let label = label_of[p] as usize;
                                let bound = limit[r][label];
                                if rough > bound * (1.0 + 1e-9) + 1e-12 || p == q {
                                    continue;
                                }
                                let dp = d(p);
                                let same = |v: usize| v < n && clip_of[v] == clip_of[p];
                                let lower_left = p > 0 && same(p - 1) && d(p - 1) <= dp;
                                let lower_right = same(p + 1) && d(p + 1) < dp;
                                if dp <= bound && !(lower_left || lower_right) {
                                    let bucket = &mut hits[r][label];
                                    bucket.push((dp, p as u32));
                                    if let Some(cap) =
                                        cap.filter(|&m| bucket.len() >= m.saturating_mul(2))
                                    {
                                        keep_nearest(bucket, cap);
                                        limit[r][label] =
                                            bucket.iter().map(|h| h.0).fold(0.0, f64::max);
                                        widest[r] = limit[r].iter().copied().fold(0.0, f64::max);
                                    }
                                }
                            }
                        }
                    }
                }
                for (&q, buckets) in queries.iter().zip(hits) {
                    for mut h in buckets {
                        if let Some(cap) = cap {
                            keep_nearest(&mut h, cap);
                        }
                        out.extend(h.into_iter().map(|(_, p)| (q, p)));
                    }
                }
            }
            progress.advance(1);
            Ok(out)
        })
        .collect::<Result<_, _>>()?;
    let mut pairs: Vec<(u32, u32)> = found.into_iter().flatten().collect();
    pairs.sort_unstable();
    Ok(pairs)
}

/// The tiles (source clip, target clip, tile row, tile column) of D within `stride + 1`
/// entries of every neighbour pair; pairs inside one clip that only reach trivial entries
/// are left out.
fn tiles_of(
    hits: &[(u32, u32)],
    windows: &[(usize, usize)],
    clouds: &[&PointCloud],
    k: usize,
    stride: usize,
    gap: usize,
) -> BTreeSet<(usize, usize, usize, usize)> {
    let r = stride + 1;
    let mut tiles = BTreeSet::new();
    for &(q, p) in hits {
        let ((a, fa), (b, fb)) = (windows[q as usize], windows[p as usize]);
        if a == b && fa.abs_diff(fb) + 2 * r < gap {
            continue;
        }
        let i = fa + k - 1;
        let (rows, cols) = (clouds[a].frames, clouds[b].frames);
        for ti in i.saturating_sub(r) / TILE..=(i + r).min(rows - 1) / TILE {
            for tj in fb.saturating_sub(r) / TILE..=(fb + r).min(cols - 1) / TILE {
                tiles.insert((a, b, ti, tj));
            }
        }
    }
    tiles
}

/// Tiles in batches of one clip pair (at most 64 tiles each), for parallel work.
fn group_tiles(
    tiles: BTreeSet<(usize, usize, usize, usize)>,
) -> Vec<Vec<(usize, usize, usize, usize)>> {
    let mut by_pair: BTreeMap<(usize, usize), Vec<_>> = BTreeMap::new();
    for t in tiles {
        by_pair.entry((t.0, t.1)).or_default().push(t);
    }
    by_pair
        .into_values()
        .flat_map(|v| v.chunks(64).map(<[_]>::to_vec).collect::<Vec<_>>())
        .collect()
}

/// Local minima of D inside one tile (computed with a one-entry halo), with their exact
/// cost and alignment, as the all-pairs search keeps them.
fn tile_minima(
    inputs: &DistanceInputs<'_>,
    (a, b): (usize, usize),
    (ti, tj): (usize, usize),
    options: &SearchOptions,
    out: &mut Vec<Transition>,
) {
    let k = options.window;
    let (i0, j0) = (ti * TILE, tj * TILE);
    let block = inputs.block(
        i0.saturating_sub(1)..i0 + TILE + 1,
        j0.saturating_sub(1)..j0 + TILE + 1,
    );
    let (na, nb) = inputs.shape();
    for i in i0..(i0 + TILE).min(na) {
        for j in j0..(j0 + TILE).min(nb) {
            let Some(d) = block.at(i, j).filter(|d| d.is_finite()) else {
                continue;
            };
            if a == b && trivial(i, j, k, options.min_self_gap) {
                continue;
            }
            if is_minimum_among(i, j, d, |ni, nj| block.at(ni, nj)) {
                if let Some((cost, alignment)) = inputs.entry(i, j) {
                    out.push(Transition {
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
    }
}

/// Distance entries at random (clip pair, i, j), for the histogram's bins (seeded: the same
/// library gives the same sample).
fn sampled_entries(
    prepared: &[PreparedCloud],
    options: &SearchOptions,
) -> Result<Vec<f64>, GraphError> {
    let k = options.window;
    let fitting: Vec<usize> = (0..prepared.len())
        .filter(|&c| prepared[c].cloud.frames >= k)
        .collect();
    if fitting.is_empty() {
        return Ok(Vec::new());
    }
    let mut rng = SplitMix64::new(0x5EED_0017);
    let mut out = Vec::with_capacity(SAMPLES);
    for _ in 0..SAMPLES {
        let (a, b) = (
            fitting[rng.below(fitting.len())],
            fitting[rng.below(fitting.len())],
        );
        let inputs = DistanceInputs::prepared(&prepared[a], &prepared[b], k)?;
        let (na, nb) = inputs.shape();
        let i = k - 1 + rng.below(na + 1 - k);
        let j = rng.below(nb + 1 - k);
        if a == b && trivial(i, j, k, options.min_self_gap) {
            continue;
        }
        if let Some((d, _)) = inputs.entry(i, j) {
            out.push(d);
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Brute force: every pair within reach that is lowest among p's neighbours in its clip;
    /// with `cap`, each query's `cap` nearest of each target label.
    fn brute(
        codes: &[f64],
        dims: usize,
        reach: f64,
        clip_of: &[usize],
        label_of: &[u32],
        cap: Option<usize>,
    ) -> Vec<(u32, u32)> {
        let n = clip_of.len();
        let row = |a: usize| &codes[a * dims..(a + 1) * dims];
        let d = |a: usize, b: usize| dist2(row(a), row(b));
        let mut out = Vec::new();
        for q in 0..n {
            for label in 0..=*label_of.iter().max().unwrap() {
                let mut hits: Vec<(f64, u32)> = (0..n)
                    .filter(|&p| p != q && label_of[p] == label && d(q, p) <= reach)
                    .filter(|&p| {
                        let same = |v: usize| v < n && clip_of[v] == clip_of[p];
                        let left = p > 0 && same(p - 1) && d(q, p - 1) <= d(q, p);
                        let right = same(p + 1) && d(q, p + 1) < d(q, p);
                        !(left || right)
                    })
                    .map(|p| (d(q, p), p as u32))
                    .collect();
                if let Some(cap) = cap {
                    keep_nearest(&mut hits, cap);
                }
                out.extend(hits.into_iter().map(|(_, p)| (q as u32, p)));
            }
        }
        out.sort_unstable();
        out
    }

    #[test]
    fn the_radius_search_finds_what_brute_force_finds() {
        let mut rng = SplitMix64::new(7);
        let dims = 5;
        // Random walks (windows of a clip drift smoothly), five clips, labels changing
        // along them.
        let n = 3000;
        let clip_of: Vec<usize> = (0..n).map(|i| i * 5 / n).collect();
        let label_of: Vec<u32> = (0..n).map(|i| ((i / 170) % 3) as u32).collect();
        let mut codes = vec![0.0; n * dims];
        for i in 1..n {
            for d in 0..dims {
                let step = rng.next_f64() - 0.5;
                codes[i * dims + d] = if clip_of[i] == clip_of[i - 1] {
                    codes[(i - 1) * dims + d] + step
                } else {
                    10.0 * step
                };
            }
        }
        for (reach, cap) in [(0.5, None), (4.0, None), (4.0, Some(3)), (50.0, Some(8))] {
            let got = radius_pairs(
                &codes,
                dims,
                reach,
                &clip_of,
                &label_of,
                cap,
                &Progress::new(),
            )
            .unwrap();
            let want = brute(&codes, dims, reach, &clip_of, &label_of, cap);
            assert!(!want.is_empty());
            assert_eq!(got, want, "reach {reach}, cap {cap:?}");
        }
    }
}
