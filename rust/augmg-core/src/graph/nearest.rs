//! Transition candidates without all pairs. Each window of k frames becomes a point: its
//! joints in the window's own floor frame (centred on the window's weighted centroid, turned
//! to the root's heading) at a few frames, weighted so that squared distances between points
//! approximate Kovar's D, reduced by PCA (a projection: it never lengthens a distance). Window
//! starts on a grid of `stride` frames are searched for neighbours within reach of the
//! threshold (an exact blocked radius search, matrix products for the cross terms), and the
//! exact distance is computed only in tiles around those pairs, where its local minima are
//! found as the all-pairs search finds them. Work and memory grow with the library times its
//! near neighbours, not with its square; recall against all pairs is measured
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
    per_window.map(|m| 4 * m.max(1))
}

/// Frames of a window sampled for its point.
const TAPS: usize = 3;
/// Side of the tiles of D computed around neighbour pairs.
const TILE: usize = 16;
/// Query windows per block of the radius search.
const QUERY_BLOCK: usize = 512;
/// Indexed windows per block of the radius search.
const INDEX_BLOCK: usize = 4096;
/// Windows sampled to fit the PCA, and distance entries sampled for the histogram.
const SAMPLES: usize = 8192;

/// Local minima of D near the pairs of windows closer than the reach of `threshold` (a
/// value of D), for every ordered clip pair; with `per_window`, each query window keeps only
/// its nearest few pairs (see [`crate::graph::BuildOptions::per_window`]). The histogram's
/// "all" counts a random sample of entries. Progress: one unit per query block and per
/// batch of tiles.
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
    let queries = windows.len().div_ceil(QUERY_BLOCK) as u64;
    progress.add_total(queries + 1);
    let codes = project(&clouds, &headings, &windows, k, nearest.dims);
    let dims = codes.len() / windows.len().max(1);
    progress.advance(1);
    let clip_of: Vec<usize> = windows.iter().map(|w| w.0).collect();
    let cap = options_cap(per_window);
    let hits = radius_pairs(
        &codes,
        dims,
        nearest.reach * threshold,
        &clip_of,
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
    progress.add_total(batches.len() as u64);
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
            progress.advance(1);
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

/// The ordered pairs (q, p), q != p, of rows of `codes` within squared distance `reach`
/// where the distance from q is lowest among p's neighbours on the grid (p +- 1 in the same
/// clip; `clip_of[w]` is window w's clip): a run of windows near q yields its lowest points,
/// not its whole length. Neighbours outside an index block count as farther. (Minima over
/// q +- 1 as well would thin the pairs further but lose about 2% of the transitions.)
fn radius_pairs(
    codes: &[f64],
    dims: usize,
    reach: f64,
    clip_of: &[usize],
    cap: Option<usize>,
    progress: &Progress,
) -> Result<Vec<(u32, u32)>, GraphError> {
    let n = codes.len() / dims.max(1);
    let norms: Vec<f64> = codes
        .chunks_exact(dims.max(1))
        .map(|r| r.iter().map(|v| v * v).sum())
        .collect();
    let blocks: Vec<usize> = (0..n).step_by(QUERY_BLOCK).collect();
    let found: Vec<Vec<(u32, u32)>> = blocks
        .par_iter()
        .map(|&q0| {
            if progress.is_cancelled() {
                return Err(GraphError::Cancelled);
            }
            let qn = QUERY_BLOCK.min(n - q0);
            let mut g = vec![0.0; qn * INDEX_BLOCK];
            let mut rows: Vec<Vec<(f64, u32)>> = vec![Vec::new(); qn];
            for p0 in (0..n).step_by(INDEX_BLOCK) {
                let pn = INDEX_BLOCK.min(n - p0);
                // SAFETY: the query rows q0..q0+qn and index rows p0..p0+pn of codes (n x
                // dims, row-major) lie inside it; g holds qn x pn at stride pn.
                unsafe {
                    matrixmultiply::dgemm(
                        qn,
                        dims,
                        pn,
                        -2.0,
                        codes.as_ptr().add(q0 * dims),
                        dims as isize,
                        1,
                        codes.as_ptr().add(p0 * dims),
                        1,
                        dims as isize,
                        0.0,
                        g.as_mut_ptr(),
                        pn as isize,
                        1,
                    );
                }
                for r in 0..qn {
                    let row = &mut g[r * pn..(r + 1) * pn];
                    let nq = norms[q0 + r];
                    row.iter_mut()
                        .zip(&norms[p0..p0 + pn])
                        .for_each(|(v, np)| *v += nq + np);
                }
                // Index windows +- 1 are grid neighbours when they lie in the same clip.
                let same = |w: usize, v: usize| v < n && clip_of[v] == clip_of[w];
                for r in 0..qn {
                    let q = q0 + r;
                    let row = &g[r * pn..(r + 1) * pn];
                    for (c, &d) in row.iter().enumerate() {
                        let p = p0 + c;
                        if d > reach || q == p {
                            continue;
                        }
                        let lower_left = c > 0 && same(p, p - 1) && row[c - 1] <= d;
                        let lower_right = c + 1 < pn && same(p, p + 1) && row[c + 1] < d;
                        if !(lower_left || lower_right) {
                            rows[r].push((d, p as u32));
                        }
                    }
                }
            }
            let mut out = Vec::new();
            for (r, mut hits) in rows.into_iter().enumerate() {
                if let Some(cap) = cap.filter(|&c| c < hits.len()) {
                    hits.select_nth_unstable_by(cap, |a, b| {
                        a.0.total_cmp(&b.0).then(a.1.cmp(&b.1))
                    });
                    hits.truncate(cap);
                }
                out.extend(hits.into_iter().map(|(_, p)| ((q0 + r) as u32, p)));
            }
            progress.advance(1);
            Ok(out)
        })
        .collect::<Result<_, _>>()?;
    Ok(found.into_iter().flatten().collect())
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
