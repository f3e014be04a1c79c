//! The `cylstereo` binary: a thin shell over [`cylstereo::cli`].

fn main() -> std::process::ExitCode {
    match cylstereo::cli::run() {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
