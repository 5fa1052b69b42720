//! Discrete elements for the grains (2D disks, cylinders of 1 m depth), in SI units:
//! linear contacts with Mohr–Coulomb friction and brittle cohesion (docs/science.md §2),
//! straight walls, cell-list neighbour search, velocity-Verlet integration, and the
//! dense-assembly generator. Nothing here knows about the fluid.

pub mod contact;
pub mod grains;
pub mod neighbors;
pub mod packing;
pub mod pairs;
pub mod system;
pub mod walls;

pub use contact::{ContactLaw, ContactState};
pub use grains::Grains;
pub use pairs::{Pair, PairEnds, PairTable};
pub use system::{ContactCounts, Dem, Dissipation, ListedBond, DEFAULT_DT_FRACTION};
pub use walls::Wall;
