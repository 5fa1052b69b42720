//! Scenarios: the user's input (SI, TOML) and its resolution into a checked lattice set-up.

pub mod config;
pub mod error;
pub mod feasibility;
pub mod grains;
mod obstacles;
pub mod overrides;
mod report;
pub mod resolve;
mod sides;

pub use config::Scenario;
pub use error::ScenarioError;
pub use resolve::{resolve, Derived, Resolved, CHANNEL_SCENARIO, DEFAULT_SCENARIO};
