//! What a run measures, in SI units per metre of depth: the energy budget ([`energy`]), the
//! eroded mass, the hole profile and τ_s ([`erosion`]), where the bonds break
//! ([`breakage`]), and the end-of-run figures ([`summary`]). The time-series columns built from them are in `run::series`.

pub mod breakage;
pub mod energy;
pub mod erosion;
pub mod summary;
