//! The `cylstereo` binary: a thin shell over [`cylstereo::cli`].

fn main() -> std::process::ExitCode {
    quiet_headless_vulkan();
    match cylstereo::cli::run() {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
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
