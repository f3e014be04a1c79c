//! `cylstereo batch INPUT… -o OUTROOT [-- STEREO OPTIONS]`: `stereo` for every photo of the
//! inputs (or of this worker's slice, [`cylstereo::batch::shard`]), one output folder each,
//! failures logged and skipped, complete photos skipped on reruns unless `--force`. Each photo
//! runs in its own `cylstereo stereo` process, so one photo's crash, memory or lost GPU device
//! cannot take the others down.

use super::progress_bar;
use anyhow::{Context, Result, bail};
use clap::Args;
use cylstereo::batch::record::DONE;
use cylstereo::batch::{
    Photo, Record, Shard, Status, append_log, collect_photos, is_complete, log_path, shard_from_env, write_done,
};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// Characters of a failed run's stderr kept in the log: the error lines, not a whole trace.
const ERROR_TAIL_CHARS: usize = 2000;

/// Arguments of `batch`.
#[derive(Debug, Args)]
pub struct BatchArgs {
    /// Photos, folders of photos (their JPEG/PNG/EXR/HDR files, not recursive) or text lists
    /// (.txt/.list: one photo or folder a line, relative to the list; `#` comments).
    #[arg(required = true, value_name = "INPUT")]
    pub inputs: Vec<PathBuf>,
    /// Output root: a folder per photo (named after its file) and `batch-logs/`.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Redo photos that are already complete.
    #[arg(long)]
    pub force: bool,
    /// Take slice INDEX/COUNT of the photos (photos k with k mod COUNT = INDEX); default: from
    /// JOB_COMPLETION_INDEX (with --shards) or SLURM_ARRAY_TASK_ID/SLURM_ARRAY_TASK_COUNT,
    /// else all.
    #[arg(long, value_parser = parse_shard)]
    pub shard: Option<Shard>,
    /// Number of slices when JOB_COMPLETION_INDEX gives the index (the Indexed Job's completions).
    #[arg(long)]
    pub shards: Option<u64>,
    /// Options for every `stereo` run, after `--` (e.g. `-- --ipd 0.07 --size 4096x2048`).
    #[arg(last = true, value_name = "STEREO OPTIONS")]
    pub stereo: Vec<String>,
}

fn parse_shard(s: &str) -> Result<Shard, String> {
    Shard::parse(s).map_err(|e| e.to_string())
}

/// Runs `batch`.
pub fn run(args: BatchArgs) -> Result<()> {
    for a in &args.stereo {
        let flag = a.split('=').next().unwrap_or(a);
        if ["-o", "--output", "--image", "--mesh"].contains(&flag) {
            bail!("{a}: batch chooses each photo's input and output folder; leave it out of the stereo options");
        }
    }
    let shard = match args.shard {
        Some(s) => s,
        None => shard_from_env(|k| std::env::var(k).ok(), args.shards)?.unwrap_or(Shard::ALL),
    };
    let photos = collect_photos(&args.inputs)?;
    let total = photos.len();
    let mine: Vec<&Photo> = photos.iter().enumerate().filter(|(k, _)| shard.takes(*k)).map(|(_, p)| p).collect();
    std::fs::create_dir_all(&args.output)
        .with_context(|| format!("{}: cannot create the output root", args.output.display()))?;
    let log = log_path(&args.output, &shard);
    let exe = std::env::current_exe().context("cannot find the cylstereo binary to run stereo")?;
    eprintln!("batch: shard {shard}: {} of {total} photos; log {}", mine.len(), log.display());

    let bar = progress_bar(mine.len() as u64, "batch");
    let mut failed = 0usize;
    for photo in mine {
        bar.set_message(photo.name.clone());
        let dir = args.output.join(&photo.name);
        let record = if !args.force && is_complete(&dir) {
            record_for(photo, &dir, &shard, Status::Skipped, 0.0, None)
        } else {
            let r = run_one(&exe, photo, &dir, &shard, &args.stereo);
            if r.status == Status::Done {
                write_done(&r)?;
            } else {
                failed += 1;
                bar.println(format!("{}: {}", photo.path.display(), r.error.as_deref().unwrap_or("failed")));
            }
            r
        };
        append_log(&log, &record)?;
        bar.inc(1);
    }
    bar.finish_and_clear();
    if failed > 0 {
        bail!("{failed} photo(s) failed (see {}); a rerun retries only them", log.display());
    }
    Ok(())
}

/// A record of `photo` with the folder's current files, the report's timings and `error`.
fn record_for(photo: &Photo, dir: &Path, shard: &Shard, status: Status, wall_s: f64, error: Option<String>) -> Record {
    let report: Option<serde_json::Value> =
        std::fs::read(dir.join(super::stereo::REPORT)).ok().and_then(|b| serde_json::from_slice(&b).ok());
    let mut outputs: Vec<String> = match (status, std::fs::read_dir(dir)) {
        (Status::Failed, _) | (_, Err(_)) => Vec::new(),
        (_, Ok(entries)) => entries
            .filter_map(|e| e.ok()?.file_name().into_string().ok())
            .filter(|n| n != DONE && !n.starts_with(".cylstereo-"))
            .collect(),
    };
    outputs.sort();
    let unix_time = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs());
    Record {
        input: photo.path.clone(),
        output: dir.to_owned(),
        status,
        outputs,
        timings_s: report.as_ref().filter(|_| status != Status::Failed).map(|r| r["timings_s"].clone()),
        wall_s,
        error,
        shard: shard.to_string(),
        unix_time,
    }
}

/// Runs `stereo` on `photo` into `dir` in a child process. `--force`: outputs left by a killed
/// earlier run (each written atomically, so whole) are overwritten, since without `done.json`
/// the folder is not complete.
fn run_one(exe: &Path, photo: &Photo, dir: &Path, shard: &Shard, extra: &[String]) -> Record {
    let started = Instant::now();
    let mut cmd = Command::new(exe);
    cmd.arg("stereo").arg(&photo.path).arg("-o").arg(dir).args(extra);
    if !extra.iter().any(|a| a == "--force") {
        cmd.arg("--force");
    }
    let result = cmd.output();
    let wall = started.elapsed().as_secs_f64();
    let error = match result {
        Err(e) => Some(format!("cannot run {}: {e}", exe.display())),
        Ok(out) if out.status.success() => None,
        Ok(out) => {
            let stderr = String::from_utf8_lossy(&out.stderr);
            let text = stderr.trim();
            let tail: String =
                text.chars().rev().take(ERROR_TAIL_CHARS).collect::<Vec<_>>().into_iter().rev().collect();
            Some(match out.status.code() {
                Some(code) => format!("stereo exited with status {code}: {tail}"),
                None => format!("stereo was killed by a signal: {tail}"),
            })
        }
    };
    let status = if error.is_none() { Status::Done } else { Status::Failed };
    record_for(photo, dir, shard, status, wall, error)
}
