//! Turning runs into erosion laws (docs/science.md §4–6): fits of the shear-stress and power
//! laws ([`fit`]), the per-run figures and the table over runs ([`runs`]), and laboratory
//! tests read with the same energy terms ([`lab`]).

pub mod fit;
pub mod lab;
pub mod runs;
