//! Lattice Boltzmann method for the fluid (D2Q9, BGK/TRT, Guo forcing), in lattice units
//! (h = Δt = 1, ρ₀ = 1). Nothing here knows about grains or SI units.

pub mod boundary;
pub mod collide;
pub mod grid;
pub mod lattice;
pub mod macroscopic;
pub mod real;
pub mod shell;
pub mod solver;

pub use boundary::{RigidMotion, Side, SideCondition, Sides};
pub use collide::Collision;
pub use real::Real;
pub use solver::{
    BoundaryConfig, Kernel, Solver, SolverConfig, SolverError, DENSE_SPAN_GAP_MAX, FLUID,
};
