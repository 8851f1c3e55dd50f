//! Salient points (thesis §4.1, §6.1.1): the silhouette pixels with the largest optical-flow
//! magnitude, taken greedily from the largest down and kept at least a minimum distance apart.

/// Salient-point settings.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SalientParams {
    /// Points per frame (the thesis's empirical value: ten).
    pub count: usize,
    /// Smallest distance in pixels between two points of a frame ("sufficiently apart"; the
    /// thesis gives no number).
    pub min_distance: f32,
    /// Pixels moving less than this (pixels per frame) are never salient.
    pub min_magnitude: f32,
}

impl Default for SalientParams {
    fn default() -> Self {
        Self {
            count: 10,
            min_distance: 6.0,
            min_magnitude: 0.25,
        }
    }
}

/// A salient point: pixel (x, y) of frame t and its flow magnitude.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SalientPoint {
    /// Frame index.
    pub t: u32,
    /// Column.
    pub x: u16,
    /// Row.
    pub y: u16,
    /// Optical-flow magnitude there.
    pub magnitude: f32,
}

/// Up to `params.count` points of frame `t`: masked pixels (mask != 0) by decreasing
/// `magnitude` (ties by position), each at least `min_distance` from those already taken.
pub fn salient_points(
    magnitude: &[f32],
    mask: &[u8],
    width: usize,
    t: usize,
    params: &SalientParams,
) -> Vec<SalientPoint> {
    assert_eq!(magnitude.len(), mask.len(), "magnitude and mask sizes");
    let mut candidates: Vec<(f32, u32)> = magnitude
        .iter()
        .zip(mask)
        .enumerate()
        .filter(|(_, (&m, &k))| k != 0 && m >= params.min_magnitude && m.is_finite())
        .map(|(i, (&m, _))| (m, i as u32))
        .collect();
    candidates.sort_unstable_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    let d2 = params.min_distance * params.min_distance;
    let mut out: Vec<SalientPoint> = Vec::with_capacity(params.count);
    for (m, i) in candidates {
        if out.len() >= params.count {
            break;
        }
        let (x, y) = ((i as usize % width) as f32, (i as usize / width) as f32);
        let apart = out.iter().all(|p| {
            let (dx, dy) = (p.x as f32 - x, p.y as f32 - y);
            dx * dx + dy * dy >= d2
        });
        if apart {
            out.push(SalientPoint {
                t: t as u32,
                x: x as u16,
                y: y as u16,
                magnitude: m,
            });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strongest_first_and_apart() {
        let (w, h) = (20, 10);
        let mut mag = vec![0f32; w * h];
        mag[5 * w + 5] = 3.0;
        mag[5 * w + 6] = 2.9; // too close to the first
        mag[5 * w + 15] = 2.0;
        mag[0] = 9.0; // outside the mask
        let mut mask = vec![1u8; w * h];
        mask[0] = 0;
        let p = SalientParams {
            count: 2,
            min_distance: 3.0,
            min_magnitude: 0.1,
        };
        let pts = salient_points(&mag, &mask, w, 4, &p);
        assert_eq!(pts.len(), 2);
        assert_eq!((pts[0].x, pts[0].y, pts[0].t), (5, 5, 4));
        assert_eq!((pts[1].x, pts[1].y), (15, 5));
    }
}
