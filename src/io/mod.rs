//! Files a run writes: time series (CSV), fields (VTK image data), pictures (PNG), all
//! written so that a killed run never leaves a corrupt file.

pub mod atomic;
pub mod png;
pub mod time_series;
pub mod vtk;
