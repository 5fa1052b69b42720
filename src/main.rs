//! The `erosim` binary: a thin shell over the library's command line.

use std::process::ExitCode;

fn main() -> ExitCode {
    match erosim::cli::main_with_args(std::env::args()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            for cause in e.chain().skip(1) {
                eprintln!("  caused by: {cause}");
            }
            ExitCode::FAILURE
        }
    }
}
