//! Validation: depth metrics of the current depth network on validation samples that have
//! ground truth, spread evenly over `val.txt` ([`crate::eval`], median scaling as SfMLearner).
//!
//! The prediction is `1/D` at the network size; the ground truth is sampled at the network's
//! pixel centres (nearest ground-truth pixel) so both maps share one grid.

use super::data::{Dataset, load_sample, to_batch};
use crate::depth::DispNet;
use crate::eval::{DepthErrors, DepthEvalOptions, evaluate_depth, mean_errors};
use crate::pano::DepthMap;
use burn::module::Module;
use burn::tensor::Device;

/// `gt` resampled to `w×h` by taking, for each pixel centre, the ground-truth pixel under it.
pub fn sample_to_grid(gt: &DepthMap, w: u32, h: u32) -> DepthMap {
    let mut data = Vec::with_capacity(w as usize * h as usize);
    for y in 0..h {
        let gy = ((f64::from(y) + 0.5) * f64::from(gt.height) / f64::from(h)) as usize;
        for x in 0..w {
            let gx = ((f64::from(x) + 0.5) * f64::from(gt.width) / f64::from(w)) as usize;
            data.push(gt.data[gy * gt.width as usize + gx]);
        }
    }
    DepthMap { width: w, height: h, data }
}

/// Mean depth errors over up to `max_samples` samples of `val` with ground truth, evenly spaced
/// over the list (so they span its drives and world kinds, not the first drive alone), or
/// `None` when there are none (or none has a valid pixel).
pub fn validate(
    depth: &DispNet,
    val: &Dataset,
    size: (u32, u32),
    max_samples: usize,
    device: &Device,
) -> Option<DepthErrors> {
    let net = depth.valid();
    let opts = DepthEvalOptions::default();
    let mut results = Vec::new();
    let with_gt: Vec<_> = val.samples.iter().filter(|s| s.depth.is_some()).collect();
    for files in spread(&with_gt, max_samples) {
        let Ok(sample) = load_sample(files, size) else {
            continue;
        };
        let gt = sample.depth.clone()?;
        let batch = to_batch(vec![sample], size, device);
        let disp = net.forward(batch.target).0[0].clone();
        let pred: Vec<f32> = disp.recip().into_data().try_to_vec::<f32>().ok()?;
        let pred = DepthMap { width: size.0, height: size.1, data: pred };
        if let Ok(r) = evaluate_depth(&sample_to_grid(&gt, size.0, size.1), &pred, &opts) {
            results.push(r.errors);
        }
    }
    (!results.is_empty()).then(|| mean_errors(&results))
}

/// Up to `n` items of `items`, evenly spaced: item `⌊k·len/n⌋` for `k = 0 … n − 1` (all of
/// them when `n ≥ len`).
fn spread<T: Copy>(items: &[T], n: usize) -> Vec<T> {
    if n >= items.len() {
        return items.to_vec();
    }
    (0..n).map(|k| items[k * items.len() / n]).collect()
}

#[cfg(test)]
mod tests {
    use super::spread;

    #[test]
    fn spread_spans_the_list() {
        let items: Vec<u32> = (0..10).collect();
        assert_eq!(spread(&items, 5), [0, 2, 4, 6, 8]);
        assert_eq!(spread(&items, 3), [0, 3, 6]);
        assert_eq!(spread(&items, 10), items);
        assert_eq!(spread(&items, 64), items);
        assert!(spread(&items, 0).is_empty());
        assert!(spread::<u32>(&[], 4).is_empty());
    }
}
