//! Helpers shared by the fuzz targets and the seed writer.

use augmg_core::container::MAGIC;

/// Recomputes the CRC-32 of a container in place (as `container::seal` computes it), so that
/// mutated bytes reach the decoder instead of stopping at the checksum. Anything too short to
/// hold a header is left as it is.
pub fn reseal(bytes: &mut [u8]) {
    if !bytes.starts_with(MAGIC) || bytes.len() <= MAGIC.len() {
        return;
    }
    let kind_start = MAGIC.len() + 1;
    let version_end = kind_start + bytes[MAGIC.len()] as usize + 4;
    let payload_start = version_end + 4;
    if bytes.len() < payload_start {
        return;
    }
    let mut h = crc32fast::Hasher::new();
    h.update(&bytes[kind_start..version_end]);
    h.update(&bytes[payload_start..]);
    bytes[version_end..payload_start].copy_from_slice(&h.finalize().to_le_bytes());
}

/// A gray video of `frames` frames at `width x height`: a bright block sliding over a ramp.
pub fn sliding_block(width: usize, height: usize, frames: usize) -> Vec<u8> {
    let mut data = Vec::with_capacity(width * height * frames);
    for t in 0..frames {
        let x0 = 4 + (3 * t) % width.saturating_sub(10).max(1);
        for y in 0..height {
            for x in 0..width {
                let inside = (x0..x0 + 6).contains(&x) && (height / 4..height * 3 / 4).contains(&y);
                data.push(if inside { 235 } else { (30 + x + y) as u8 });
            }
        }
    }
    data
}
