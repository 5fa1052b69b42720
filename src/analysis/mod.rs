//! Turning runs into erosion laws (docs/science.md §4–6): fits of the shear-stress and power
//! laws ([`fit`]), the per-run figures and the table over runs ([`runs`]), replicate
//! ensembles with confidence intervals ([`ensemble`]), and laboratory tests read with the
//! same energy terms ([`lab`]).

pub mod engine_comparison;
pub mod ensemble;
pub mod fit;
pub mod lab;
pub mod reproduce;
pub mod runs;
pub mod runs_report;
