//! erosim: grain-scale simulation of internal erosion in soils — discrete elements for the
//! grains, fully coupled with a lattice Boltzmann fluid (after Sibille et al. 2015).
//!
//! Modules mirror the physics: [`lbm`] (fluid, lattice units only), [`units`] (SI ↔ lattice),
//! [`scenario`] (SI input, validation, derived quantities), [`simulation`] (the staged
//! time step), [`diagnostics`] (what a run measures), [`io`] (files).

// Index loops mirror the index notation of the equations (Σ_i f_i c_iα c_iβ …).
#![allow(clippy::needless_range_loop)]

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
pub mod simulation;
pub mod threads;
pub mod units;
