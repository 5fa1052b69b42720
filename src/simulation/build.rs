//! Building a simulation's parts from a resolved scenario: the DEM system (assembly
//! generated or loaded, placed, bonded), the coupling and the eroded-mass tracker.

use crate::coupling::Coupling;
use crate::dem::packing::{generate, Packing};
use crate::dem::{Dem, Grains};
use crate::diagnostics::erosion::ErosionTracker;
use crate::scenario::config::Disk;
use crate::scenario::error::invalid;
use crate::scenario::grains::{check_fixed_overlaps, AssemblySource, ResolvedGrains};
use crate::scenario::Resolved;

/// Builds the DEM system: generates the assembly if needed, removes the band, places it in
/// the domain, adds the domain walls, bonds at start if asked. Returns the packing used.
pub fn dem(r: &ResolvedGrains, disks: &[Disk]) -> anyhow::Result<(Dem, Packing)> {
    let mut packing = match &r.source {
        AssemblySource::Generate(spec) => match generate(spec) {
            Ok((p, _)) => p,
            Err(e)
                if e.downcast_ref::<crate::signals::StoppedBySignal>()
                    .is_some() =>
            {
                return Err(e)
            }
            Err(e) => {
                return Err(invalid("grains.assembly", "(generation)", format!("{e:#}")).into())
            }
        },
        AssemblySource::Loaded(p) => p.clone(),
    };
    let a = &r.spec.assembly;
    if let Some(b) = &a.remove_band {
        packing.remove_band(b.y_m - a.y_m, b.width_m);
    }
    check_fixed_overlaps(r, &packing, disks)?;
    let mut grains = Grains::new();
    // The fixed disks come first, as fixed grains: the grains collide with them, and a
    // coupled run sees them through the same machinery (they keep indices 0..n_disks:
    // removals only ever take free grains).
    for d in disks {
        grains.push([d.x_m, d.y_m], d.radius_m, r.spec.density_kg_m3, true);
    }
    for (q, rad) in packing.pos.iter().zip(&packing.radius) {
        grains.push(
            [q[0] + a.x_m, q[1] + a.y_m],
            *rad,
            r.spec.density_kg_m3,
            false,
        );
    }
    let mut dem = Dem::new(grains, r.walls.clone(), r.law);
    dem.dt = r.derived.time_step_s;
    dem.gravity = r.spec.gravity_m_s2;
    dem.local_damping = r.spec.local_damping;
    if let Some(bonds) = &r.bonds {
        // The listed pairs: grains after the fixed disks, in the assembly file's order.
        let n = disks.len() as u32;
        let listed: Vec<crate::dem::ListedBond> = bonds
            .iter()
            .map(|b| crate::dem::ListedBond {
                a: b.a + n,
                b: if b.wall { b.b } else { b.b + n },
                ..*b
            })
            .collect();
        let missing = dem.bond_listed(&listed, r.spec.bond_gap_over_d * r.derived.mean_diameter_m);
        if let Some(m) = missing.first() {
            let what = if m.wall {
                format!("grain row {} and wall {}", m.a - n, m.b)
            } else {
                format!("rows {} and {}", m.a - n, m.b - n)
            };
            return Err(invalid(
                "grains.bonds_csv",
                r.spec.bonds_csv.clone().unwrap_or_default(),
                format!("{} of its pairs are farther apart than `grains.bond_gap_over_d` mean diameters (the first: {what})", missing.len()),
            )
            .into());
        }
        if r.spec.remove_rattlers {
            dem.remove_loose_grains();
        }
    } else if r.spec.bond_at_start {
        dem.bond_all(r.spec.bond_gap_over_d * r.derived.mean_diameter_m);
        if r.spec.remove_rattlers {
            dem.remove_loose_grains();
        }
    }
    Ok((dem, packing))
}

/// The grain–fluid coupling, when the grains are coupled. The fixed disks are the first
/// (fixed) grains: no separate obstacle map.
pub fn coupling(resolved: &Resolved) -> Option<Coupling> {
    let g = resolved.grains.as_ref().filter(|g| g.spec.coupled)?;
    let (nx, ny) = (resolved.derived.nx, resolved.derived.ny);
    let mut c = Coupling::new(
        resolved.units,
        resolved.derived.first_node_m,
        g.spec.hydrodynamic_radius_ratio,
        nx,
        ny,
    );
    c.full_radius_grains = resolved.disks.len();
    c.velocity_filter = g.spec.fluid_velocity_filter;
    c.fluid_velocity = g.spec.fluid_velocity;
    c.hydro_force = g.spec.hydrodynamic_force;
    Some(c)
}

/// The eroded-mass tracker, when `[erosion]` is set (and there are grains). M_0 is the
/// mass of the assembly, not of the fixed disks.
pub fn erosion_tracker(resolved: &Resolved, dem: Option<&Dem>) -> Option<ErosionTracker> {
    resolved.erosion.as_ref()?;
    let g = &dem?.grains;
    let m0 = (0..g.len())
        .filter(|&k| !g.fixed[k])
        .map(|k| g.mass[k])
        .sum();
    Some(ErosionTracker::new(m0))
}
