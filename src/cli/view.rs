//! `cylstereo view`: serves the WebXR viewer ([`cylstereo::view`]) of a `stereo` output folder on
//! this machine, or converts a photo with `stereo` first and serves the result.

use anyhow::{Context, Result, bail};
use clap::Args;
use cylstereo::view::{ViewServer, is_loopback_host};
use std::io::Write;
use std::net::IpAddr;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// Arguments of `view`.
#[derive(Debug, Args)]
pub struct ViewArgs {
    /// A `stereo` output folder, or a photo to convert with `stereo` (into --output) first.
    #[arg(value_name = "OUTDIR|PHOTO")]
    pub target: PathBuf,
    /// Address to listen on. Only loopback by default; `--host 0.0.0.0` lets a headset or phone
    /// on the same network connect (and anyone else who can reach this machine).
    #[arg(long, default_value = "127.0.0.1")]
    pub host: IpAddr,
    /// Port (0: any free port; the one chosen is printed).
    #[arg(long, default_value_t = 8360)]
    pub port: u16,
    /// Open the viewer in the default browser.
    #[arg(long)]
    pub open: bool,
    /// Output folder when converting a photo (default: PHOTO's stem + `_stereo`, here).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
}

/// Runs `view`.
pub fn run(args: ViewArgs) -> Result<()> {
    let folder = if args.target.is_file() {
        convert(&args.target, args.output.as_deref())?
    } else if args.target.is_dir() {
        args.target.clone()
    } else {
        bail!("{}: no such folder or photo", args.target.display());
    };
    let server = ViewServer::bind(&folder, args.host, args.port)?;
    let addr = server.local_addr()?;
    let shown_host =
        if addr.ip().is_unspecified() { "THIS-MACHINE'S-ADDRESS".to_owned() } else { addr.ip().to_string() };
    let url = match addr {
        std::net::SocketAddr::V6(_) if !addr.ip().is_unspecified() => format!("http://[{shown_host}]:{}/", addr.port()),
        _ => format!("http://{shown_host}:{}/", addr.port()),
    };
    if !is_loopback_host(&addr.ip().to_string()) {
        eprintln!(
            "warning: listening on {} — any device that can reach this machine can view {} (read only, nothing else is served)",
            addr,
            folder.display()
        );
    }
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = Arc::clone(&stop);
        ctrlc::set_handler(move || stop.store(true, Ordering::SeqCst)).context("cannot install the Ctrl-C handler")?;
    }
    println!("serving {} at {url} (Ctrl-C stops)", folder.display());
    std::io::stdout().flush().ok();
    if args.open {
        let port = addr.port();
        open_browser(&if addr.ip().is_unspecified() { format!("http://127.0.0.1:{port}/") } else { url.clone() });
    }
    server.serve(&stop)?;
    println!("stopped");
    Ok(())
}

/// Runs `stereo PHOTO -o DIR` unless DIR already holds its outputs; returns DIR.
fn convert(photo: &Path, output: Option<&Path>) -> Result<PathBuf> {
    let dir = output.map_or_else(
        || {
            let stem = photo.file_stem().map_or_else(|| "photo".into(), |s| s.to_string_lossy().into_owned());
            PathBuf::from(format!("{stem}_stereo"))
        },
        Path::to_owned,
    );
    if dir.join(super::stereo::LEFT).is_file() {
        println!("using the outputs already in {} (remove it to convert again)", dir.display());
        return Ok(dir);
    }
    let (p, d) = (photo.as_os_str().to_owned(), dir.as_os_str().to_owned());
    super::run_args(["cylstereo".into(), "stereo".into(), p, "-o".into(), d])
        .with_context(|| format!("{}: converting with `cylstereo stereo`", photo.display()))?;
    Ok(dir)
}

fn open_browser(url: &str) {
    let cmd = if cfg!(target_os = "macos") { "open" } else { "xdg-open" };
    if let Err(e) = std::process::Command::new(cmd).arg(url).spawn() {
        eprintln!("warning: cannot open a browser ({cmd}: {e}); open {url} yourself");
    }
}
