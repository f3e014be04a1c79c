//! The `cylstereo` binary: the command line ([`cli`], one file per command) over the library.
//! It is built with the `cli` feature (on by default), which brings its own dependencies (clap,
//! indicatif, anyhow, ctrlc); the library uses none of them (docs/architecture.md).

mod cli;

/// Exit status of a run that hit a bug (a panic): `EX_SOFTWARE` from BSD's sysexits, "internal
/// software error", distinct from the 1 of an ordinary error so scripts and tests can tell.
const EXIT_BUG: u8 = 70;

fn main() -> std::process::ExitCode {
    quiet_headless_vulkan();
    report_panics_as_errors();
    match std::panic::catch_unwind(|| {
        // Lets tests/reliability.rs check what a user sees when there is a bug.
        if std::env::var_os("CYLSTEREO_TEST_PANIC").is_some() {
            panic!("CYLSTEREO_TEST_PANIC is set");
        }
        cli::run()
    }) {
        Ok(Ok(())) => std::process::ExitCode::SUCCESS,
        Ok(Err(e)) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
        // The hook has printed the one-line report.
        Err(_) => std::process::ExitCode::from(EXIT_BUG),
    }
}

/// Replaces the panic message and backtrace with one error line that says it is a bug and where
/// to report it; `RUST_BACKTRACE=1` still shows the backtrace for whoever debugs it. Every panic
/// is a bug: inputs and GPU failures are meant to give typed errors (docs/reliability.md).
fn report_panics_as_errors() {
    std::panic::set_hook(Box::new(|info| {
        let message = info
            .payload()
            .downcast_ref::<&str>()
            .map(|s| (*s).to_owned())
            .or_else(|| info.payload().downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".into());
        let place = info.location().map_or(String::new(), |l| format!(" at {}:{}", l.file(), l.line()));
        eprintln!(
            "error: internal error (a bug in cylstereo {}): {message}{place}; please open an issue \
             with the command line and input that caused it (RUST_BACKTRACE=1 shows a backtrace)",
            env!("CARGO_PKG_VERSION")
        );
        if std::env::var_os("RUST_BACKTRACE").is_some_and(|v| v != "0") {
            eprintln!("{}", std::backtrace::Backtrace::force_capture());
        }
    }));
}

/// Mesa's implicit Vulkan device-select layer asks Wayland for the display's GPU and, on a
/// headless machine (no `XDG_RUNTIME_DIR`), prints "error: XDG_RUNTIME_DIR is invalid or not set"
/// twice although rendering works. Without a session there is no display GPU to prefer, so the
/// layer is switched off (`NODEVICE_SELECT=1`) unless the user set it.
fn quiet_headless_vulkan() {
    if std::env::var_os("XDG_RUNTIME_DIR").is_none() && std::env::var_os("NODEVICE_SELECT").is_none() {
        // SAFETY: the first thing `main` does, before any other thread exists.
        unsafe { std::env::set_var("NODEVICE_SELECT", "1") };
    }
}
