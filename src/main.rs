//! The `erosim` binary: a thin shell over the library's command line.

use std::process::ExitCode;

fn main() -> ExitCode {
    // A closed stdout (`erosim check F | head -1`) ends the program quietly, as for any Unix
    // tool, instead of a panic of `println!` on EPIPE (Rust ignores SIGPIPE by default).
    // SAFETY: restoring the default disposition of a signal, before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    match erosim::cli::main_with_args(std::env::args()) {
        Ok(()) => ExitCode::SUCCESS,
        // Stopped by SIGINT/SIGTERM with checkpoints written (already said on stderr).
        Err(e) if e.downcast_ref::<erosim::run::StoppedBySignal>().is_some() => {
            let signal = e
                .downcast_ref::<erosim::run::StoppedBySignal>()
                .map_or(0, |s| s.0);
            ExitCode::from((128 + signal).clamp(0, 255) as u8)
        }
        Err(e) => {
            eprintln!("error: {e}");
            for cause in e.chain().skip(1) {
                eprintln!("  caused by: {cause}");
            }
            ExitCode::FAILURE
        }
    }
}
