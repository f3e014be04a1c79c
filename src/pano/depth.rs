//! Depth maps: `d` (distance from the cylinder's vertical axis) per pixel.
//!
//! Units are scene units: metres for synthetic ground truth, the network's arbitrary unit for
//! learned depth until a scale is chosen. `NaN` marks "no depth" (e.g. rows of an
//! equirectangular map outside the cylinder's band).

use std::path::{Path, PathBuf};

/// A depth value that cannot be used.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum DepthError {
    /// Depth and image sizes differ.
    #[error("{}: depth is {dw}x{dh} but the image is {iw}x{ih}", path.display())]
    SizeMismatch {
        /// The depth file.
        path: PathBuf,
        /// Depth width.
        dw: u32,
        /// Depth height.
        dh: u32,
        /// Image width.
        iw: u32,
        /// Image height.
        ih: u32,
    },
    /// A value is ±∞ or ≤ 0 (NaN is allowed and means "no depth").
    #[error(
        "{}: depth at pixel ({x}, {y}) is {value}; depth must be finite and > 0 (whole NaN rows \
         mark rows without depth; pass --allow-missing to accept scattered NaN)",
        path.display()
    )]
    BadValue {
        /// The depth file.
        path: PathBuf,
        /// Column.
        x: u32,
        /// Row.
        y: u32,
        /// The value found.
        value: f32,
    },
    /// Every value is missing.
    #[error("{}: depth map has no valid value", path.display())]
    Empty {
        /// The depth file.
        path: PathBuf,
    },
}

/// A row-major `width×height` depth map.
#[derive(Debug, Clone, PartialEq)]
pub struct DepthMap {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Row-major depth values, `NaN` where unknown.
    pub data: Vec<f32>,
}

impl DepthMap {
    /// A map filled with `value`.
    pub fn filled(width: u32, height: u32, value: f32) -> Self {
        Self { width, height, data: vec![value; width as usize * height as usize] }
    }

    /// A map from a function of the pixel `(x, y)`.
    pub fn from_fn(width: u32, height: u32, f: impl Fn(u32, u32) -> f32) -> Self {
        let mut data = Vec::with_capacity(width as usize * height as usize);
        for y in 0..height {
            for x in 0..width {
                data.push(f(x, y));
            }
        }
        Self { width, height, data }
    }

    /// The value at `(x, y)`.
    pub fn get(&self, x: u32, y: u32) -> f32 {
        self.data[y as usize * self.width as usize + x as usize]
    }

    /// Checks every value is finite and > 0, except that whole rows may be NaN (the rows of an
    /// equirectangular map outside the cylinder's band), and that at least one value is valid.
    /// A NaN among valid values in a row is reported as a bad value unless `allow_missing`.
    pub fn validate(&self, path: &Path) -> Result<(), DepthError> {
        self.validate_with(path, false)
    }

    /// [`validate`](Self::validate), optionally accepting scattered NaN as "no depth here".
    pub fn validate_with(&self, path: &Path, allow_missing: bool) -> Result<(), DepthError> {
        let bad = |i: usize, value: f32| {
            let w = self.width as usize;
            Err(DepthError::BadValue { path: path.to_owned(), x: (i % w) as u32, y: (i / w) as u32, value })
        };
        let mut any = false;
        for (r, row) in self.data.chunks_exact(self.width.max(1) as usize).enumerate() {
            let base = r * self.width as usize;
            let nan_row = row.iter().all(|v| v.is_nan());
            for (i, &v) in row.iter().enumerate() {
                if v.is_nan() {
                    if nan_row || allow_missing {
                        continue;
                    }
                    return bad(base + i, v);
                }
                if !(v.is_finite() && v > 0.0) {
                    return bad(base + i, v);
                }
                any = true;
            }
        }
        if any { Ok(()) } else { Err(DepthError::Empty { path: path.to_owned() }) }
    }

    /// Checks the map is `width×height`.
    pub fn check_size(&self, path: &Path, width: u32, height: u32) -> Result<(), DepthError> {
        if (self.width, self.height) != (width, height) {
            return Err(DepthError::SizeMismatch {
                path: path.to_owned(),
                dw: self.width,
                dh: self.height,
                iw: width,
                ih: height,
            });
        }
        Ok(())
    }

    /// Median of the valid values (`None` if there is none).
    pub fn median(&self) -> Option<f32> {
        let mut v: Vec<f32> = self.data.iter().copied().filter(|d| d.is_finite()).collect();
        if v.is_empty() {
            return None;
        }
        let k = v.len() / 2;
        Some(*v.select_nth_unstable_by(k, f32::total_cmp).1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validate_names_the_pixel() {
        let mut d = DepthMap::filled(3, 2, 1.0);
        d.data[4] = -2.0;
        let e = d.validate(Path::new("d.exr")).unwrap_err();
        assert_eq!(e, DepthError::BadValue { path: "d.exr".into(), x: 1, y: 1, value: -2.0 });
        d.data[4] = f32::INFINITY;
        assert!(d.validate(Path::new("d.exr")).is_err());
        d.data[4] = f32::NAN;
        assert!(d.validate(Path::new("d.exr")).is_err());
        assert!(d.validate_with(Path::new("d.exr"), true).is_ok());
        d.data[3] = f32::NAN;
        d.data[5] = f32::NAN;
        assert!(d.validate(Path::new("d.exr")).is_ok(), "a whole NaN row is allowed");
        assert!(DepthMap::filled(2, 2, f32::NAN).validate(Path::new("d")).is_err());
    }
}
