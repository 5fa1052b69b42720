//! VTK XML image data (`.vti`) of the fluid fields, for ParaView: one point per lattice
//! node, SI units. Arrays: `velocity_m_s` (3 components, z = 0), `pressure_pa` (gauge;
//! NaN inside solids), `dissipation_w_m3` (viscous dissipation density, as P_V), `solid` (1 inside obstacles, 0 in fluid).

use std::path::Path;

use vtkio::model::{
    Attribute, Attributes, ByteOrder, DataSet, Extent, ImageDataPiece, Piece, Version, Vtk,
};

use super::atomic::write_atomic;
use crate::lbm::macroscopic::Fields;
use crate::units::Units;

/// Writes the fields of one time as `.vti`.
pub fn write_fields_vti(
    path: &Path,
    fields: &Fields,
    units: &Units,
    first_node_m: [f64; 2],
    time_s: f64,
    title: &str,
) -> anyhow::Result<()> {
    let n = fields.nx * fields.ny;
    let mut velocity = Vec::with_capacity(3 * n);
    let mut pressure = Vec::with_capacity(n);
    let mut dissipation = Vec::with_capacity(n);
    let mut solid = Vec::with_capacity(n);
    for k in 0..n {
        velocity.extend_from_slice(&[
            units.velocity_to_si(fields.ux[k]),
            units.velocity_to_si(fields.uy[k]),
            0.0,
        ]);
        pressure.push(if fields.fluid[k] {
            units.density_to_pressure(fields.rho[k])
        } else {
            f64::NAN
        });
        dissipation.push(units.power_density_to_si(fields.dissipation[k]));
        solid.push(if fields.fluid[k] { 0u8 } else { 1u8 });
    }
    let h = units.h as f32;
    let vtk = Vtk {
        version: Version::new((1, 0)),
        title: format!("{title} t = {time_s:.6e} s"),
        byte_order: ByteOrder::LittleEndian,
        file_path: None,
        data: DataSet::ImageData {
            extent: Extent::Ranges([
                0..=(fields.nx as i32 - 1),
                0..=(fields.ny as i32 - 1),
                0..=0,
            ]),
            origin: [first_node_m[0] as f32, first_node_m[1] as f32, 0.0],
            spacing: [h, h, h],
            meta: None,
            pieces: vec![Piece::Inline(Box::new(ImageDataPiece {
                extent: Extent::Ranges([
                    0..=(fields.nx as i32 - 1),
                    0..=(fields.ny as i32 - 1),
                    0..=0,
                ]),
                data: Attributes {
                    point: vec![
                        Attribute::generic("velocity_m_s", 3).with_data(velocity),
                        Attribute::scalars("pressure_pa", 1).with_data(pressure),
                        Attribute::scalars("dissipation_w_m3", 1).with_data(dissipation),
                        Attribute::scalars("solid", 1).with_data(solid),
                    ],
                    cell: vec![],
                },
            }))],
        },
    };
    write_vtk_xml(path, vtk)
}

/// VTK XML poly data (`.vtp`) of the grains: one vertex per grain, SI units. Arrays: `id`,
/// `radius_m`, `velocity_m_s` (3 comp.), `angular_velocity_rad_s`, `force_n_m` (total, 3
/// comp., per metre of depth), `hydro_force_n_m`, `hydro_torque_n` and `hydro_power_w_m`
/// (from the fluid: `hydro`, one per grain, see `diagnostics::energy::grain_hydrodynamics`),
/// `bonds` (intact bonds of the grain). In ParaView, a Glyph filter
/// (sphere, scale by `radius_m`, factor 2) draws the disks.
pub fn write_grains_vtp(
    path: &Path,
    dem: &crate::dem::Dem,
    hydro: &[crate::coupling::GrainHydro],
    time_s: f64,
    title: &str,
) -> anyhow::Result<()> {
    use vtkio::model::{PolyDataPiece, VertexNumbers};
    let g = &dem.grains;
    let n = g.len();
    let mut bonds = vec![0u32; n];
    for p in dem.pairs().iter() {
        if p.state.active && p.state.bonded {
            bonds[p.a as usize] += 1;
            if !p.wall {
                bonds[p.b as usize] += 1;
            }
        }
    }
    let points: Vec<f64> = g.pos.iter().flat_map(|p| [p[0], p[1], 0.0]).collect();
    let vtk = Vtk {
        version: Version::new((1, 0)),
        title: format!("{title} grains t = {time_s:.6e} s"),
        byte_order: ByteOrder::LittleEndian,
        file_path: None,
        data: DataSet::PolyData {
            meta: None,
            pieces: vec![Piece::Inline(Box::new(PolyDataPiece {
                points: points.into(),
                verts: Some(VertexNumbers::XML {
                    connectivity: (0..n as u64).collect(),
                    offsets: (1..=n as u64).collect(),
                }),
                lines: None,
                polys: None,
                strips: None,
                data: Attributes {
                    point: vec![
                        Attribute::scalars("id", 1).with_data(g.id.clone()),
                        Attribute::scalars("radius_m", 1).with_data(g.radius.clone()),
                        Attribute::generic("velocity_m_s", 3).with_data(
                            g.vel
                                .iter()
                                .flat_map(|v| [v[0], v[1], 0.0])
                                .collect::<Vec<f64>>(),
                        ),
                        Attribute::scalars("angular_velocity_rad_s", 1).with_data(g.omega.clone()),
                        Attribute::generic("force_n_m", 3).with_data(
                            g.force
                                .iter()
                                .flat_map(|f| [f[0], f[1], 0.0])
                                .collect::<Vec<f64>>(),
                        ),
                        Attribute::generic("hydro_force_n_m", 3).with_data(
                            hydro
                                .iter()
                                .flat_map(|h| [h.force[0], h.force[1], 0.0])
                                .collect::<Vec<f64>>(),
                        ),
                        Attribute::scalars("hydro_torque_n", 1)
                            .with_data(hydro.iter().map(|h| h.torque).collect::<Vec<f64>>()),
                        Attribute::scalars("hydro_power_w_m", 1)
                            .with_data(hydro.iter().map(|h| h.power).collect::<Vec<f64>>()),
                        Attribute::scalars("bonds", 1).with_data(bonds),
                    ],
                    cell: vec![],
                },
            }))],
        },
    };
    write_vtk_xml(path, vtk)
}

/// A ParaView collection file (`.pvd`) listing `(time, file)` entries.
pub fn collection_xml(entries: &[(f64, String)]) -> String {
    let mut pvd = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n  <Collection>\n",
    );
    for (time, file) in entries {
        pvd.push_str(&format!(
            "    <DataSet timestep=\"{time:e}\" file=\"{file}\"/>\n"
        ));
    }
    pvd.push_str("  </Collection>\n</VTKFile>\n");
    pvd
}

/// Writes a VTK data set as XML, atomically.
fn write_vtk_xml(path: &Path, vtk: Vtk) -> anyhow::Result<()> {
    write_atomic(path, |w| {
        vtk.write_xml(w)
            .map_err(|e| anyhow::anyhow!("VTK export failed: {e:?}"))?;
        Ok(())
    })
}
