//! Files: time series (CSV), fields (VTK image data), pictures (PNG), assemblies (CSV),
//! all written so that a killed run never leaves a corrupt file.

pub mod assembly;
pub mod atomic;
pub mod figure;
pub mod table;
pub mod time_series;
pub mod vtk;
pub mod yade;
