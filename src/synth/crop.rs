//! Horizontal field-of-view crops of a cylindrical frame, centred on the forward direction.
//!
//! A crop of `fov` degrees keeps the `n = W·fov/360` columns (rounded to the parity of `W`, so
//! the crop stays symmetric about `θ = 0`) starting at column `x0 = (W − n)/2`. Column `x` of the
//! crop is column `x0 + x` of the full frame, so it looks along `θ = 2π(x0 + x + 0.5)/W − π`
//! (see [`crate::camera::Cylinder`]); rows are unchanged.

use serde::Serialize;

/// One crop of a `W`-column cylindrical frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Crop {
    /// Horizontal field of view (degrees), in `(0, 360]`.
    pub fov_deg: u32,
    /// First column of the full frame.
    pub x0: u32,
    /// Number of columns.
    pub width: u32,
}

impl Crop {
    /// The crop of `fov_deg` degrees of a frame `full_width` columns wide, or `None` when the
    /// angle is outside `(0, 360]` or the crop would have no column.
    ///
    /// ```
    /// use cylstereo::synth::crop::Crop;
    /// let c = Crop::centred(512, 180).unwrap();
    /// assert_eq!((c.x0, c.width), (128, 256));
    /// assert_eq!(Crop::centred(512, 100).unwrap().width, 142);
    /// ```
    pub fn centred(full_width: u32, fov_deg: u32) -> Option<Self> {
        if fov_deg == 0 || fov_deg > 360 {
            return None;
        }
        let exact = f64::from(full_width) * f64::from(fov_deg) / 360.0;
        // Nearest count with the parity of the full width, so both margins are equal.
        let parity = full_width % 2;
        let n = (((exact - f64::from(parity)) / 2.0).round() * 2.0) as u32 + parity;
        let n = n.min(full_width);
        (n > 0).then(|| Self { fov_deg, x0: (full_width - n) / 2, width: n })
    }

    /// Folder name of the crop inside a drive (`fov360`, `fov270`, …).
    pub fn dir_name(&self) -> String {
        format!("fov{}", self.fov_deg)
    }

    /// The crop of a row-major image with `channels` interleaved values per pixel, `full_width`
    /// columns wide.
    pub fn apply<T: Copy>(&self, data: &[T], full_width: u32, channels: usize) -> Vec<T> {
        let row_len = full_width as usize * channels;
        let (a, b) = (self.x0 as usize * channels, (self.x0 + self.width) as usize * channels);
        data.chunks_exact(row_len).flat_map(|row| row[a..b].iter().copied()).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crops_are_centred_and_cover_the_fov() {
        assert_eq!(Crop::centred(512, 360), Some(Crop { fov_deg: 360, x0: 0, width: 512 }));
        assert_eq!(Crop::centred(512, 270), Some(Crop { fov_deg: 270, x0: 64, width: 384 }));
        let odd = Crop::centred(101, 100).unwrap();
        assert_eq!(odd.width % 2, 1);
        assert_eq!(odd.x0 * 2 + odd.width, 101);
        assert!(Crop::centred(512, 0).is_none() && Crop::centred(512, 361).is_none());
        assert!(Crop::centred(2, 1).is_none());
    }

    #[test]
    fn apply_keeps_the_middle_columns() {
        let c = Crop::centred(4, 180).unwrap();
        let rgb: Vec<u8> = (0..24).collect(); // 4×2 pixels, 3 channels
        assert_eq!(c.apply(&rgb, 4, 3), vec![3, 4, 5, 6, 7, 8, 15, 16, 17, 18, 19, 20]);
    }
}
