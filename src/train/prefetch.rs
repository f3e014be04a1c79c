//! Loading batches ahead of training on worker threads, delivered in order.
//!
//! Worker `i` of `n` loads batches `i, i + n, i + 2n, …` of a fixed schedule and sends them
//! through a bounded channel; the consumer reorders them, so the batch sequence is the same
//! whatever the number of workers.

use super::augment::Augmenter;
use super::data::{DataError, Dataset, Sample, load_sample};
use super::order::batch_indices;
use std::collections::BTreeMap;
use std::sync::Arc;
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::thread::JoinHandle;

/// Batches loaded ahead per worker: enough to hide decoding behind one training step.
const AHEAD_PER_WORKER: usize = 2;

/// What to load.
#[derive(Debug, Clone)]
pub struct PrefetchConfig {
    /// Order seed ([`super::order`]).
    pub seed: u64,
    /// Samples per batch.
    pub batch: usize,
    /// First batch (the data cursor).
    pub first: u64,
    /// One past the last batch.
    pub end: u64,
    /// Network input size `(W, H)`.
    pub size: (u32, u32),
    /// Worker threads (≥ 1).
    pub workers: usize,
    /// Augmentation of each loaded sample, when on.
    pub augment: Option<Augmenter>,
    /// Ground truth given to sky pixels (NaN when loaded) before augmentation, when set
    /// ([`super::loss::LossConfig::sky_depth`]).
    pub sky_depth: Option<f32>,
}

type Loaded = (u64, Result<Vec<Sample>, DataError>);

/// A running prefetcher; dropping it stops the workers.
pub struct Prefetcher {
    rx: Option<Receiver<Loaded>>,
    pending: BTreeMap<u64, Result<Vec<Sample>, DataError>>,
    next: u64,
    workers: Vec<JoinHandle<()>>,
}

fn work(ds: &Dataset, cfg: &PrefetchConfig, id: usize, tx: &SyncSender<Loaded>) {
    let n = ds.samples.len();
    let mut k = cfg.first + id as u64;
    while k < cfg.end {
        let batch = batch_indices(cfg.seed, k, cfg.batch, n)
            .into_iter()
            .enumerate()
            .map(|(j, i)| {
                let mut sample = load_sample(&ds.samples[i], cfg.size)?;
                if let (Some(sky), Some(gt)) = (cfg.sky_depth, sample.gt.as_mut()) {
                    fill_sky(gt, sky);
                }
                if let Some(a) = &cfg.augment {
                    a.apply(k, j, &mut sample);
                }
                Ok(sample)
            })
            .collect::<Result<Vec<_>, _>>();
        if tx.send((k, batch)).is_err() {
            return;
        }
        k += cfg.workers as u64;
    }
}

/// Gives every sky pixel of `gt` (NaN as loaded: the rays that hit nothing) the depth `sky`.
/// Done before augmentation, whose resampling marks pixels it has no data for as NaN too.
fn fill_sky(gt: &mut [f32], sky: f32) {
    gt.iter_mut().filter(|d| d.is_nan()).for_each(|d| *d = sky);
}

impl Prefetcher {
    /// Starts `cfg.workers` threads loading batches `cfg.first .. cfg.end` of `dataset`.
    pub fn start(dataset: Arc<Dataset>, cfg: PrefetchConfig) -> Self {
        let workers = cfg.workers.max(1);
        let cfg = PrefetchConfig { workers, ..cfg };
        let (tx, rx) = sync_channel(workers * AHEAD_PER_WORKER);
        let handles = (0..workers)
            .map(|id| {
                let (ds, cfg, tx) = (Arc::clone(&dataset), cfg.clone(), tx.clone());
                std::thread::spawn(move || work(&ds, &cfg, id, &tx))
            })
            .collect();
        Self { rx: Some(rx), pending: BTreeMap::new(), next: cfg.first, workers: handles }
    }

    /// The next batch in schedule order, or `None` past the end.
    pub fn next_batch(&mut self) -> Option<Result<Vec<Sample>, DataError>> {
        loop {
            if let Some(b) = self.pending.remove(&self.next) {
                self.next += 1;
                return Some(b);
            }
            let (k, b) = self.rx.as_ref()?.recv().ok()?;
            self.pending.insert(k, b);
        }
    }
}

impl Drop for Prefetcher {
    fn drop(&mut self) {
        // Closing the channel makes every blocked sender fail and its worker return.
        self.rx.take();
        for h in self.workers.drain(..) {
            let _ = h.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::fill_sky;

    #[test]
    fn only_the_sky_gets_the_sky_depth() {
        let mut gt = vec![2.0, f32::NAN, 0.05, 95.0, f32::NAN];
        fill_sky(&mut gt, 79.0);
        assert_eq!(gt, [2.0, 79.0, 0.05, 95.0, 79.0]);
    }
}
