//! A borrowed gray video: contiguous `u8` frames of one size.

use super::FeatureError;

/// Gray frames, row-major, frame after frame (`frames * height * width` bytes).
#[derive(Debug, Clone, Copy)]
pub struct GrayVideo<'a> {
    data: &'a [u8],
    width: usize,
    height: usize,
}

impl<'a> GrayVideo<'a> {
    /// Wraps `data`; its length must be a whole number of `width x height` frames.
    pub fn new(data: &'a [u8], width: usize, height: usize) -> Result<Self, FeatureError> {
        if width == 0 || height == 0 {
            return Err(FeatureError::Invalid(format!(
                "frame size {width}x{height}"
            )));
        }
        if !data.len().is_multiple_of(width * height) {
            return Err(FeatureError::Invalid(format!(
                "{} bytes are not whole {width}x{height} frames",
                data.len()
            )));
        }
        Ok(Self {
            data,
            width,
            height,
        })
    }

    /// Frame width in pixels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Frame height in pixels.
    pub fn height(&self) -> usize {
        self.height
    }

    /// Number of frames.
    pub fn len(&self) -> usize {
        self.data.len() / (self.width * self.height)
    }

    /// Whether there are no frames.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// Frame `t` as `height x width` bytes.
    pub fn frame(&self, t: usize) -> &'a [u8] {
        let n = self.width * self.height;
        &self.data[t * n..(t + 1) * n]
    }

    /// All frames, contiguous.
    pub fn data(&self) -> &'a [u8] {
        self.data
    }
}
