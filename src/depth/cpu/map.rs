//! A feature map: `C` planes of `H × W` `f32`, row-major (`data[(c·H + y)·W + x]`), one image.

/// `[C, H, W]` activations of one image.
#[derive(Debug, Clone, PartialEq)]
pub struct FeatureMap {
    /// Channels.
    pub channels: usize,
    /// Rows.
    pub height: usize,
    /// Columns (the periodic axis on the cylinder).
    pub width: usize,
    /// `channels · height · width` values, channel-major.
    pub data: Vec<f32>,
}

impl FeatureMap {
    /// A map of zeros.
    pub fn zeros(channels: usize, height: usize, width: usize) -> Self {
        Self { channels, height, width, data: vec![0.0; channels * height * width] }
    }

    /// Wraps `data` (`channels · height · width` values).
    ///
    /// # Panics
    /// If the length does not match the shape.
    pub fn from_vec(channels: usize, height: usize, width: usize, data: Vec<f32>) -> Self {
        assert_eq!(data.len(), channels * height * width, "feature map data does not fit its shape");
        Self { channels, height, width, data }
    }

    /// Values per channel plane (`H · W`).
    pub fn plane(&self) -> usize {
        self.height * self.width
    }

    /// Channel `c`'s plane.
    pub fn channel(&self, c: usize) -> &[f32] {
        &self.data[c * self.plane()..(c + 1) * self.plane()]
    }

    /// Largest `|self − other|` over all values (`∞` when the shapes differ).
    pub fn max_abs_diff(&self, other: &FeatureMap) -> f32 {
        if (self.channels, self.height, self.width) != (other.channels, other.height, other.width) {
            return f32::INFINITY;
        }
        self.data.iter().zip(&other.data).map(|(a, b)| (a - b).abs()).fold(0.0, f32::max)
    }
}
