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
        Err(e) => {
            match e.downcast_ref::<erosim::run::StoppedBySignal>() {
                // A stop between steps was reported with its checkpoint; one that abandoned
                // work (a long step, the assembly's generation) says what here.
                Some(stop) if stop.during.is_some() => erosim::errln!("erosim: {stop}"),
                Some(_) => {}
                None => {
                    erosim::errln!("error: {e}");
                    for cause in e.chain().skip(1) {
                        erosim::errln!("  caused by: {cause}");
                    }
                }
            }
            ExitCode::from(erosim::cli::exit_code(&e))
        }
    }
}
