//! Building a simulation's parts from a resolved scenario: the DEM system (assembly
//! generated or loaded, placed, bonded), the coupling and the eroded-mass tracker.

use crate::coupling::Coupling;
use crate::dem::packing::{generate, in_band, Packing};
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
    // With `min_bonds` the band goes after the pruning, so that the hole's walls keep the
    // grains the cut left with fewer bonds.
    let prune = r.spec.bond_at_start && r.spec.min_bonds > 0;
    if let Some(b) = a.remove_band.as_ref().filter(|_| !prune) {
        packing.remove_band(b.y_m - a.y_m, b.width_m);
    }
    check_fixed_overlaps(r, &packing, disks)?;
    if r.spec.bond_at_start && r.spec.remove_overlaps_before_bonding {
        let offset = [a.x_m, a.y_m];
        let cut = overlap_reductions(&packing, offset, &r.walls, disks);
        for (rad, c) in packing.radius.iter_mut().zip(cut) {
            *rad -= c;
        }
    }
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
        if prune {
            dem.remove_underbonded_grains(r.spec.min_bonds as usize);
            if let Some(b) = &a.remove_band {
                let band: Vec<u32> = (0..dem.grains.len())
                    .filter(|&k| {
                        !dem.grains.fixed[k] && in_band(dem.grains.pos[k][1], b.y_m, b.width_m)
                    })
                    .map(|k| dem.grains.id[k])
                    .collect();
                dem.remove_grains(&band);
            }
        }
        if r.spec.remove_rattlers {
            dem.remove_loose_grains();
        }
    }
    Ok((dem, packing))
}

/// How much each grain of `packing` (placed at `offset`) must shrink for no overlap to
/// remain: half its largest overlap with another grain, all of its overlap with a wall or a
/// fixed disk (the YADE harness's preparation), with a margin of 10⁻⁴ of it so that the
/// grains are left just apart. Neighbours by a cell list of two largest radii.
pub fn overlap_reductions(
    packing: &Packing,
    offset: [f64; 2],
    walls: &[crate::dem::Wall],
    disks: &[Disk],
) -> Vec<f64> {
    let n = packing.len();
    let pos: Vec<[f64; 2]> = packing
        .pos
        .iter()
        .map(|p| [p[0] + offset[0], p[1] + offset[1]])
        .collect();
    let r = &packing.radius;
    let cell = 2.0 * r.iter().cloned().fold(0.0, f64::max);
    let key = |p: [f64; 2]| ((p[0] / cell).floor() as i64, (p[1] / cell).floor() as i64);
    let mut grid: std::collections::HashMap<(i64, i64), Vec<usize>> = Default::default();
    for (k, p) in pos.iter().enumerate() {
        grid.entry(key(*p)).or_default().push(k);
    }
    let margin = 1.0 + 1e-4;
    let mut cut = vec![0.0f64; n];
    for k in 0..n {
        let (cx, cy) = key(pos[k]);
        for gx in cx - 1..=cx + 1 {
            for gy in cy - 1..=cy + 1 {
                for &m in grid.get(&(gx, gy)).map_or(&[][..], |v| &v[..]) {
                    if m <= k {
                        continue;
                    }
                    let d = (pos[k][0] - pos[m][0]).hypot(pos[k][1] - pos[m][1]);
                    let overlap = r[k] + r[m] - d;
                    if overlap > 0.0 {
                        cut[k] = cut[k].max(0.5 * overlap * margin);
                        cut[m] = cut[m].max(0.5 * overlap * margin);
                    }
                }
            }
        }
        for w in walls {
            let overlap = r[k] - w.distance(pos[k]);
            if overlap > 0.0 {
                cut[k] = cut[k].max(overlap * margin);
            }
        }
        for d in disks {
            let overlap = r[k] + d.radius_m - (pos[k][0] - d.x_m).hypot(pos[k][1] - d.y_m);
            if overlap > 0.0 {
                cut[k] = cut[k].max(overlap * margin);
            }
        }
    }
    cut
}

/// The grain–fluid coupling, when the grains are coupled ([`Resolved::coupling_params`]).
pub fn coupling(resolved: &Resolved) -> Option<Coupling> {
    resolved.coupling_params().map(Coupling::new)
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
