//! Many photos through `stereo`: the input list ([`inputs`]: files, folders, text lists, each
//! photo's output folder name), deterministic slices of it for parallel workers ([`shard`]:
//! `--shard i/n`, Kubernetes Indexed Jobs, Slurm arrays), and the record of what was done
//! ([`record`]: a JSONL log per slice, and a per-photo `done.json` written last, by rename, so a
//! killed run never leaves a folder that looks complete). The command itself is
//! `cylstereo batch` (`cli/batch.rs`).

pub mod inputs;
pub mod record;
pub mod shard;

pub use inputs::{InputError, Photo, collect_photos};
pub use record::{DONE, LOG_DIR, Record, Status, append_log, is_complete, log_path, write_done};
pub use shard::{Shard, ShardError, shard_from_env};
