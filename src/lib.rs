//! erosim: grain-scale simulation of internal erosion in soils — discrete elements for the
//! grains, fully coupled with a lattice Boltzmann fluid (after Sibille et al. 2015).
//!
//! Modules mirror the physics: [`lbm`] (fluid, lattice units only), [`units`] (SI ↔ lattice),
//! [`scenario`] (SI input, validation, derived quantities), [`simulation`] (the staged
//! time step), [`diagnostics`] (what a run measures), [`io`] (files).

// Index loops mirror the index notation of the equations (Σ_i f_i c_iα c_iβ …).
#![allow(clippy::needless_range_loop)]

/// `println!` that returns an error naming standard output, instead of panicking, when
/// it cannot be written (`erosim check F > /dev/full`, a full disk); for functions that
/// return `anyhow::Result`.
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        writeln!(std::io::stdout(), $($arg)*)
            .map_err(|e| anyhow::Error::new(e).context("cannot write to standard output"))?
    }};
}

/// `print!` as [`outln!`].
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        write!(std::io::stdout(), $($arg)*)
            .map_err(|e| anyhow::Error::new(e).context("cannot write to standard output"))?
    }};
}

/// `eprintln!` that never panics: progress, warnings and error messages go to standard
/// error as far as it can be written, and a full or closed standard error loses the
/// message, not the run (the run's files and exit code still tell).
#[macro_export]
macro_rules! errln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($arg)*);
    }};
}

pub mod analysis;
pub mod bench;
pub mod campaign;
pub mod cli;
pub mod counters;
pub mod coupling;
pub mod dem;
pub mod diagnostics;
pub mod io;
pub mod lbm;
pub mod run;
pub mod scenario;
pub mod signals;
pub mod simulation;
pub mod threads;
pub mod units;
