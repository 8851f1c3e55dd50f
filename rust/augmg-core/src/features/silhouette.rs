//! Silhouettes by frame differencing (thesis §4.1: "a subtraction between two adjacent frames"):
//! threshold |I_a - I_b|, then a morphological opening (drops speckle) and closing (fills gaps).

/// Which frames are subtracted for the silhouette of frame t.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Difference {
    /// |I_t - I_(t-1)| (thesis §4.1, "two adjacent frames").
    Previous,
    /// |I_(t+1) - I_(t-1)| (thesis §6.1.1, "next and previous frames").
    Central,
}

/// Silhouette settings. The thesis gives no numbers for these; the defaults suit 160x120 video
/// of a figure on a static background.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SilhouetteParams {
    /// A pixel moves when its absolute difference exceeds this (0-255).
    pub threshold: u8,
    /// Radius of the square element of the opening (0 = none).
    pub open_radius: usize,
    /// Radius of the square element of the closing (0 = none).
    pub close_radius: usize,
    /// Which frames are subtracted.
    pub difference: Difference,
}

impl Default for SilhouetteParams {
    fn default() -> Self {
        Self {
            threshold: 15,
            open_radius: 1,
            close_radius: 1,
            difference: Difference::Previous,
        }
    }
}

/// The binary silhouette (1 = moving) of two frames of `width x height`.
pub fn silhouette(
    a: &[u8],
    b: &[u8],
    width: usize,
    height: usize,
    params: &SilhouetteParams,
) -> Vec<u8> {
    assert_eq!(a.len(), width * height, "frame a size");
    assert_eq!(b.len(), width * height, "frame b size");
    let mut mask: Vec<u8> = a
        .iter()
        .zip(b)
        .map(|(&p, &q)| u8::from(p.abs_diff(q) > params.threshold))
        .collect();
    if params.open_radius > 0 {
        mask = erode(&mask, width, height, params.open_radius);
        mask = dilate(&mask, width, height, params.open_radius);
    }
    if params.close_radius > 0 {
        mask = dilate(&mask, width, height, params.close_radius);
        mask = erode(&mask, width, height, params.close_radius);
    }
    mask
}

/// Binary erosion by a (2r+1)^2 square; pixels outside the frame do not count against a pixel.
pub fn erode(mask: &[u8], width: usize, height: usize, r: usize) -> Vec<u8> {
    // A pixel survives when every in-frame pixel of its window is set: window count == area.
    let rows = box_count(mask, width, height, r);
    let mut out = vec![0u8; mask.len()];
    for y in 0..height {
        let y0 = y.saturating_sub(r);
        let y1 = (y + r).min(height - 1);
        for x in 0..width {
            let x0 = x.saturating_sub(r);
            let x1 = (x + r).min(width - 1);
            let area = (y1 - y0 + 1) * (x1 - x0 + 1);
            out[y * width + x] = u8::from(rows[y * width + x] as usize == area);
        }
    }
    out
}

/// Binary dilation by a (2r+1)^2 square.
pub fn dilate(mask: &[u8], width: usize, height: usize, r: usize) -> Vec<u8> {
    box_count(mask, width, height, r)
        .into_iter()
        .map(|c| u8::from(c > 0))
        .collect()
}

/// Number of set pixels in the (2r+1)^2 window around each pixel (clipped to the frame).
fn box_count(mask: &[u8], width: usize, height: usize, r: usize) -> Vec<u16> {
    let mut horizontal = vec![0u16; mask.len()];
    for y in 0..height {
        let row = &mask[y * width..(y + 1) * width];
        let out = &mut horizontal[y * width..(y + 1) * width];
        let mut acc: u16 = row[..r.min(width - 1) + 1].iter().map(|&v| v as u16).sum();
        for x in 0..width {
            out[x] = acc;
            if x + r + 1 < width {
                acc += row[x + r + 1] as u16;
            }
            if x >= r {
                acc -= row[x - r] as u16;
            }
        }
    }
    let mut out = vec![0u16; mask.len()];
    for x in 0..width {
        let mut acc: u16 = (0..=r.min(height - 1))
            .map(|y| horizontal[y * width + x])
            .sum();
        for y in 0..height {
            out[y * width + x] = acc;
            if y + r + 1 < height {
                acc += horizontal[(y + r + 1) * width + x];
            }
            if y >= r {
                acc -= horizontal[(y - r) * width + x];
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moving_square_gives_its_trail_and_drops_noise() {
        let (w, h) = (40, 30);
        let mut a = vec![50u8; w * h];
        let mut b = a.clone();
        for y in 10..20 {
            for x in 10..20 {
                a[y * w + x] = 200;
                b[y * w + x + 3] = 200;
            }
        }
        b[2 * w + 2] = 255; // a single noisy pixel
        let m = silhouette(&a, &b, w, h, &SilhouetteParams::default());
        assert_eq!(m[2 * w + 2], 0, "speckle removed");
        assert_eq!(m[15 * w + 11], 1, "left edge region moved");
        assert_eq!(m[15 * w + 21], 1, "right edge region moved");
        assert_eq!(m[15 * w + 16], 0, "overlap did not change");
        assert_eq!(m[5 * w + 5], 0);
    }

    #[test]
    fn erode_and_dilate_are_duals_on_a_block() {
        let (w, h) = (10, 10);
        let mut m = vec![0u8; w * h];
        for y in 3..7 {
            for x in 3..7 {
                m[y * w + x] = 1;
            }
        }
        let e = erode(&m, w, h, 1);
        assert_eq!(e.iter().map(|&v| v as usize).sum::<usize>(), 4);
        let d = dilate(&m, w, h, 1);
        assert_eq!(d.iter().map(|&v| v as usize).sum::<usize>(), 36);
    }
}
