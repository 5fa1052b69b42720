//! The energy budget of the fluid (docs/science.md §5, the paper's Eqs 3–8), SI per metre of
//! depth: the powers of one instant and their time integrals.
//!
//! Balance of the fluid's kinetic energy E_k over the domain (no gravity):
//!
//!   E_F + E_ext = E_G + E_V + ΔE_k + ε,
//!
//! with E_F = ∫ P_F dt the flow energy (pressure work through the open sides, Eq 7),
//! E_ext = ∫ P_ext dt the work of a body force and of moving walls (zero in the hole
//! erosion test), E_G = ∫ I_G dt the work given to the grains, E_V = ∫ P_V dt the viscous
//! dissipation and ΔE_k the change of the fluid's kinetic energy. The residual ε, reported
//! relative to E_F + E_ext as `energy_balance_error`, holds what the budget leaves out:
//! the kinetic energy carried through the open sides (its own column), the pressure work
//! p ∇·u of a weakly compressible fluid (stored as compression energy, its own column),
//! and the discretisation errors of the integrals.
//!
//! Time integration: the trapezoid rule between the instants each power is evaluated —
//! every step for the surface terms (P_F, P_ext of walls, I_G) when the run steps one by
//! one (grains, ramps), and every `output.energy_every_steps` steps for the volume terms
//! (P_V, P_V^FB, the body force, E_k), which need a pass over the fluid.

use crate::coupling::GrainHydro;
use serde::{Deserialize, Serialize};

use crate::coupling::Coupling;
use crate::dem::Dem;
use crate::lbm::boundary::Side;
use crate::lbm::solver::LatticeEnergy;
use crate::lbm::{Real, SideCondition, Solver};
use crate::units::Units;

/// ∫ P dt by the trapezoid rule over the instants P was evaluated at.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Integral {
    /// ∫ P dt so far, J/m.
    pub energy: f64,
    /// Last value of P, W/m.
    pub power: f64,
    /// When it was evaluated, s.
    pub time: f64,
}

impl Integral {
    fn starting(time: f64, power: f64) -> Self {
        Integral {
            energy: 0.0,
            power,
            time,
        }
    }

    /// The integral extended to `time`, where P = `power`.
    pub fn extended(&self, time: f64, power: f64) -> Self {
        Integral {
            energy: self.energy + 0.5 * (self.power + power) * (time - self.time),
            power,
            time,
        }
    }

    fn add(&mut self, time: f64, power: f64) {
        *self = self.extended(time, power);
    }
}

/// Surface powers of one instant, W/m: cheap (the two end columns and the grains).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SurfacePowers {
    /// P_F = −∮ p v·n over the open sides (gauge pressure).
    pub flow: f64,
    /// Kinetic energy carried in through the open sides, −∮ ½ρ|v|² v·n.
    pub kinetic_flux: f64,
    /// Compression energy carried in through the open sides, −∮ e_c v·n, e_c = c_s²(ρ
    /// ln(ρ/ρ₀) − ρ + ρ₀): the weakly compressible fluid enters compressed at the inlet.
    pub compression_flux: f64,
    /// The lattice equilibrium's transport of its energy E_q in through the open sides
    /// beyond the pressure work, where the continuum carries the two fluxes above
    /// (`lbm::macroscopic::equilibrium_transport`, docs/science.md §5): its kinetic part
    /// −∮ ρ²|v|² v·n,
    pub equilibrium_kinetic_flux: f64,
    /// and its compression part −∮ c_s²(ρ − 1)² v·n.
    pub equilibrium_compression_flux: f64,
    /// Work of the viscous stress through the open sides, ∮ (σ'·v)·n: what a Newtonian
    /// fluid's energy flux (½ρ|v|² + e_c + p) v − σ'·v carries beyond the terms above.
    pub viscous_flux: f64,
    /// Work of the moving walls on the fluid.
    pub walls: f64,
    /// I_G = Σ (F·V + T ω) over the grains.
    pub grains: f64,
}

/// Volume terms of one instant (a pass over the fluid).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct VolumeTerms {
    /// P_V, W/m.
    pub dissipation: f64,
    /// P_V^FB, W/m.
    pub boundary_dissipation: f64,
    /// The strain-rate estimate of P_V, ∫ 2μS:S, W/m.
    pub strain_dissipation: f64,
    /// Power of the body force on the fluid, W/m.
    pub body_force: f64,
    /// E_k, J/m.
    pub kinetic: f64,
    /// Compression energy ∫ c_s²(ρ ln(ρ/ρ₀) − ρ + ρ₀) dA, J/m.
    pub compression: f64,
    /// The equilibrium's energy ∫ (½ρ²|v|²/ρ₀ + c_s²(ρ − ρ₀)²/(2ρ₀)) dA, J/m: what the
    /// complete balance stores (E_k + the compression energy to first order in ρ − ρ₀).
    pub equilibrium_energy: f64,
}

/// The running budget (part of a checkpoint).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EnergyBudget {
    pub flow: Integral,
    pub kinetic_flux: Integral,
    pub compression_flux: Integral,
    pub equilibrium_kinetic_flux: Integral,
    pub equilibrium_compression_flux: Integral,
    pub viscous_flux: Integral,
    pub walls: Integral,
    pub grains: Integral,
    pub dissipation: Integral,
    pub boundary_dissipation: Integral,
    pub body_force: Integral,
    /// The volume terms at the start and at their last evaluation.
    pub initial: VolumeTerms,
    pub volume: VolumeTerms,
    /// dE_k/dt between the last two evaluations of the volume terms, W/m.
    pub kinetic_rate: f64,
    /// The lattice's own energy balance (`lbm::solver::LatticeEnergy`, lattice units) over
    /// the two steps before the last evaluation of the volume terms, and over the steps
    /// measured so far towards the next one.
    pub lattice: LatticeEnergy,
    pub lattice_pending: LatticeEnergy,
    /// ∫ of what the collisions give back to the equilibrium (`LatticeEnergy::
    /// weighted_exchange` per unit time), by trapezoids between the evaluations of the
    /// volume terms.
    pub collision_return: Integral,
}

/// The cumulative energies at one instant, J/m.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EnergyTotals {
    /// E_F.
    pub flow: f64,
    /// Work of the body force and the moving walls.
    pub external: f64,
    /// E_G.
    pub grains: f64,
    /// E_V.
    pub dissipation: f64,
    /// E_V^FB.
    pub boundary_dissipation: f64,
    /// ΔE_k.
    pub kinetic_change: f64,
    /// Kinetic energy brought in through the open sides.
    pub kinetic_flux: f64,
    /// Compression energy brought in through the open sides.
    pub compression_flux: f64,
    /// The kinetic and compression parts of the lattice equilibrium's transport through
    /// the open sides ([`SurfacePowers::equilibrium_kinetic_flux`]).
    pub equilibrium_kinetic_flux: f64,
    pub equilibrium_compression_flux: f64,
    /// Work of the viscous stress through the open sides.
    pub viscous_flux: f64,
    /// Change of the compression energy.
    pub compression_change: f64,
    /// Change of the equilibrium's energy ([`VolumeTerms::equilibrium_energy`]).
    pub equilibrium_energy_change: f64,
    /// Energy of the fluid left by removed grains (`Coupling::removal_energy_j_m`).
    pub removal: f64,
    /// E_X: what the collisions gave back to the equilibrium, which E_V counts as
    /// dissipated (`EnergyBudget::collision_return`).
    pub collision_return: f64,
}

impl EnergyTotals {
    /// (E_F + E_ext + E_R − E_G − E_V − ΔE_k)/(E_F + E_ext + E_R), E_R the energy left in
    /// the fluid by removed grains; 0 before anything was supplied.
    pub fn balance_error(&self) -> f64 {
        let supplied = self.flow + self.external + self.removal;
        if supplied.abs() > 0.0 {
            (supplied - self.grains - self.dissipation - self.kinetic_change) / supplied
        } else {
            0.0
        }
    }

    /// The complete balance: the same with the terms the paper's steady-state balance
    /// leaves out, the kinetic, compression and viscous-stress energies carried in through
    /// the open sides (supplied) and the kinetic plus compression energy of the weakly
    /// compressible fluid (stored): (E_F + E_ext + E_R + E_kin,eq + E_c,eq + E_σ,flux − E_G − (E_V −
    /// E_X) − ΔE_eq) / (E_F + E_ext + E_R + E_kin,eq + E_c,eq + E_σ,flux); 0 before
    /// anything was supplied. E_V less E_X, what the collisions gave back to the
    /// equilibrium, is what they dissipated; the kinetic and compression energies carried
    /// in are the equilibrium's transport that pairs with it, not the continuum's ½ρ|v|² v
    /// and e_c v, and what is stored is the equilibrium's energy ½ρ²|v|² + c_s²(ρ − 1)²/2
    /// that this transport carries (ΔE_eq ≈ ΔE_k + ΔE_c; docs/science.md §5, "Which flux
    /// pairs with E_V − E_X").
    pub fn complete_balance_error(&self) -> f64 {
        let supplied = self.flow
            + self.external
            + self.removal
            + self.equilibrium_kinetic_flux
            + self.equilibrium_compression_flux
            + self.viscous_flux;
        if supplied.abs() > 0.0 {
            (supplied
                - self.grains
                - (self.dissipation - self.collision_return)
                - self.equilibrium_energy_change)
                / supplied
        } else {
            0.0
        }
    }
}

impl EnergyBudget {
    /// A budget starting at `time` from the given state.
    pub fn new(time: f64, surface: SurfacePowers, volume: VolumeTerms) -> Self {
        EnergyBudget {
            flow: Integral::starting(time, surface.flow),
            kinetic_flux: Integral::starting(time, surface.kinetic_flux),
            compression_flux: Integral::starting(time, surface.compression_flux),
            equilibrium_kinetic_flux: Integral::starting(time, surface.equilibrium_kinetic_flux),
            equilibrium_compression_flux: Integral::starting(
                time,
                surface.equilibrium_compression_flux,
            ),
            viscous_flux: Integral::starting(time, surface.viscous_flux),
            walls: Integral::starting(time, surface.walls),
            grains: Integral::starting(time, surface.grains),
            dissipation: Integral::starting(time, volume.dissipation),
            boundary_dissipation: Integral::starting(time, volume.boundary_dissipation),
            body_force: Integral::starting(time, volume.body_force),
            initial: volume,
            volume,
            kinetic_rate: 0.0,
            lattice: LatticeEnergy::default(),
            lattice_pending: LatticeEnergy::default(),
            collision_return: Integral::starting(time, 0.0),
        }
    }

    /// Adds the surface powers at `time`.
    pub fn add_surface(&mut self, time: f64, p: SurfacePowers) {
        self.flow.add(time, p.flow);
        self.kinetic_flux.add(time, p.kinetic_flux);
        self.compression_flux.add(time, p.compression_flux);
        self.equilibrium_kinetic_flux
            .add(time, p.equilibrium_kinetic_flux);
        self.equilibrium_compression_flux
            .add(time, p.equilibrium_compression_flux);
        self.viscous_flux.add(time, p.viscous_flux);
        self.walls.add(time, p.walls);
        self.grains.add(time, p.grains);
    }

    /// Adds the volume terms at `time`.
    pub fn add_volume(&mut self, time: f64, v: VolumeTerms) {
        let dt = time - self.dissipation.time;
        if dt > 0.0 {
            self.kinetic_rate = (v.kinetic - self.volume.kinetic) / dt;
        }
        self.dissipation.add(time, v.dissipation);
        self.boundary_dissipation.add(time, v.boundary_dissipation);
        self.body_force.add(time, v.body_force);
        self.volume = v;
    }

    /// Books the lattice energy balance of the steps just measured (`steps` of `dt` s each),
    /// at `time`: what the collisions gave back to the equilibrium (W/m, `units`) joins its
    /// integral.
    pub fn add_lattice(&mut self, time: f64, lattice: LatticeEnergy, units: &Units) {
        if lattice.steps > 0 {
            let power = units.power_to_si(lattice.weighted_exchange / lattice.steps as f64);
            self.collision_return.add(time, power);
        }
        self.lattice = lattice;
    }

    /// The cumulative energies at `time`, with the integrals extended from their last
    /// evaluations to `time` with the present values (the budget itself is unchanged).
    pub fn totals(&self, time: f64, s: SurfacePowers, v: VolumeTerms) -> EnergyTotals {
        let walls = self.walls.extended(time, s.walls).energy;
        let body = self.body_force.extended(time, v.body_force).energy;
        EnergyTotals {
            flow: self.flow.extended(time, s.flow).energy,
            external: walls + body,
            grains: self.grains.extended(time, s.grains).energy,
            dissipation: self.dissipation.extended(time, v.dissipation).energy,
            boundary_dissipation: self
                .boundary_dissipation
                .extended(time, v.boundary_dissipation)
                .energy,
            kinetic_change: v.kinetic - self.initial.kinetic,
            kinetic_flux: self.kinetic_flux.extended(time, s.kinetic_flux).energy,
            compression_flux: self
                .compression_flux
                .extended(time, s.compression_flux)
                .energy,
            equilibrium_kinetic_flux: self
                .equilibrium_kinetic_flux
                .extended(time, s.equilibrium_kinetic_flux)
                .energy,
            equilibrium_compression_flux: self
                .equilibrium_compression_flux
                .extended(time, s.equilibrium_compression_flux)
                .energy,
            viscous_flux: self.viscous_flux.extended(time, s.viscous_flux).energy,
            compression_change: v.compression - self.initial.compression,
            equilibrium_energy_change: v.equilibrium_energy - self.initial.equilibrium_energy,
            removal: 0.0,
            collision_return: self
                .collision_return
                .extended(time, self.collision_return.power)
                .energy,
        }
    }
}

/// The motion the fluid saw in the last step for each grain: the grains' mean velocity
/// over it (`Coupling::grain_motion_seen`), or their current velocity without coupling.
fn motion_seen<'a>(dem: &'a Dem, coupling: Option<&'a Coupling>) -> (&'a [[f64; 2]], &'a [f64]) {
    let g = &dem.grains;
    match coupling {
        Some(c) if c.grain_motion_seen().0.len() == g.len() => c.grain_motion_seen(),
        _ => (&g.vel[..], &g.omega[..]),
    }
}

/// The hydrodynamic force, torque and power of grain `k` at the motion (v, w) the fluid
/// saw: the force of the links with the self-damping part at that motion (the DEM applies
/// it at the current velocity, see `Coupling::transfer_forces`).
fn grain_hydro(dem: &Dem, k: usize, v: [f64; 2], w: f64) -> GrainHydro {
    let (force, torque) = dem.grains.external_at(k, v, w);
    GrainHydro {
        force,
        torque,
        power: force[0] * v[0] + force[1] * v[1] + torque * w,
    }
}

/// The hydrodynamic force, torque and power of every grain (see [`grain_hydro`]), the
/// power being what the fluid gave on the links.
pub fn grain_hydrodynamics(dem: &Dem, coupling: Option<&Coupling>) -> Vec<GrainHydro> {
    let (v, w) = motion_seen(dem, coupling);
    (0..dem.grains.len())
        .map(|k| grain_hydro(dem, k, v[k], w[k]))
        .collect()
}

/// Total hydrodynamic force (N/m) on the grains and the power I_G = Σ (F·V + T ω) (W/m)
/// (see [`grain_hydro`]); evaluated every step, so without building the per-grain list.
pub fn fluid_to_solid_power(dem: &Dem, coupling: Option<&Coupling>) -> ([f64; 2], f64) {
    let (v, w) = motion_seen(dem, coupling);
    (0..dem.grains.len()).fold(([0.0; 2], 0.0), |(f, p), k| {
        let h = grain_hydro(dem, k, v[k], w[k]);
        ([f[0] + h.force[0], f[1] + h.force[1]], p + h.power)
    })
}

/// The surface powers of the present state: P_F and the kinetic flux through the open
/// left and right sides, the work of moving walls, and I_G of `grains`.
pub fn surface_powers<T: Real>(
    fluid: &Solver<T>,
    units: &Units,
    grains: Option<(&Dem, Option<&Coupling>)>,
) -> SurfacePowers {
    let nx = fluid.grid().nx;
    let (mut flow, mut kinetic_flux, mut compression_flux) = (0.0, 0.0, 0.0);
    let (mut equilibrium_kinetic_flux, mut equilibrium_compression_flux) = (0.0, 0.0);
    let mut viscous_flux = 0.0;
    // The two open columns at once (each is latency-bound: one node per row), then summed
    // in the same order as one after the other.
    let column = |side: Side, x: usize| {
        fluid
            .sides()
            .get(side)
            .is_open()
            .then(|| fluid.column_flux(x))
    };
    let (left, right) = rayon::join(|| column(Side::Left, 0), || column(Side::Right, nx - 1));
    for (c, inward) in [(left, 1.0), (right, -1.0)] {
        if let Some(c) = c {
            flow += inward * c.pressure_work;
            kinetic_flux += inward * c.kinetic_flux;
            compression_flux += inward * c.compression_flux;
            equilibrium_kinetic_flux += inward * c.equilibrium_kinetic_flux;
            equilibrium_compression_flux += inward * c.equilibrium_compression_flux;
            viscous_flux -= inward * c.viscous_work;
        }
    }
    let mut walls = 0.0;
    for side in [Side::Bottom, Side::Top, Side::Left, Side::Right] {
        if let SideCondition::Wall { velocity } = fluid.sides().get(side) {
            let f = fluid.wall_force(side);
            walls -= f[0] * velocity[0] + f[1] * velocity[1];
        }
    }
    SurfacePowers {
        flow: units.power_to_si(flow),
        kinetic_flux: units.power_to_si(kinetic_flux),
        compression_flux: units.power_to_si(compression_flux),
        equilibrium_kinetic_flux: units.power_to_si(equilibrium_kinetic_flux),
        equilibrium_compression_flux: units.power_to_si(equilibrium_compression_flux),
        viscous_flux: units.power_to_si(viscous_flux),
        walls: units.power_to_si(walls),
        grains: grains.map_or(0.0, |(d, c)| fluid_to_solid_power(d, c).1),
    }
}

/// The volume terms of the present state (one pass over the fluid).
pub fn volume_terms<T: Real>(fluid: &Solver<T>, units: &Units) -> VolumeTerms {
    let s = fluid.energy_sums();
    VolumeTerms {
        dissipation: units.power_to_si(s.dissipation),
        boundary_dissipation: units.power_to_si(s.boundary_dissipation),
        strain_dissipation: units.power_to_si(s.strain_dissipation),
        body_force: units.power_to_si(s.body_force_power),
        kinetic: units.energy_to_si(s.kinetic),
        compression: units.energy_to_si(s.compression),
        equilibrium_energy: units.energy_to_si(s.equilibrium_energy),
    }
}

/// Levels of the near-grain dissipation curve per mean diameter.
const NEAR_GRAIN_LEVELS_PER_D: f64 = 20.0;

/// The d_limit/d_mean of the near-grain dissipation curve: 0, 0.05, …, 3.
pub fn near_grain_levels() -> Vec<f64> {
    (0..=60)
        .map(|k| k as f64 / NEAR_GRAIN_LEVELS_PER_D)
        .collect()
}

/// The fraction of a near-grain curve `curve` ((d_limit/d_mean, fraction) pairs at the
/// levels of [`near_grain_levels`]) at d_limit/d_mean = `x`: the level's value, or the
/// linear interpolation between the two levels around `x`; None where they are missing.
pub fn near_grain_fraction_at(curve: &[(f64, f64)], x: f64) -> Option<f64> {
    let at = |level: f64| {
        curve
            .iter()
            .find(|(l, _)| (l - level).abs() < 1e-9)
            .map(|(_, f)| *f)
    };
    let k = (x * NEAR_GRAIN_LEVELS_PER_D).floor();
    let lo = k / NEAR_GRAIN_LEVELS_PER_D;
    if x == lo {
        return at(lo);
    }
    let hi = (k + 1.0) / NEAR_GRAIN_LEVELS_PER_D;
    let step = 1.0 / NEAR_GRAIN_LEVELS_PER_D;
    at(hi)
        .zip(at(lo))
        .map(|(a, b)| b + (a - b) * (x - lo) / step)
}

/// The near-grain dissipation curve (the paper's Figs 12–13): for each d_limit/d_mean of
/// [`near_grain_levels`], the fraction of P_V dissipated at the fluid nodes within
/// d_limit of a grain boundary. The distance of a node at x to the grains is
/// min_k (|x − X_k| − r_k), with `disks` the grains' centres and radii as the fluid sees
/// them (hydrodynamic radii, m), over nodes at most 3 d_mean from a boundary; `weight`
/// is each node's area weight. Empty without dissipation.
pub fn near_grain_dissipation(
    fields: &crate::lbm::macroscopic::Fields,
    weight: impl Fn(usize, usize) -> f64,
    first_node_m: [f64; 2],
    h: f64,
    disks: &[([f64; 2], f64)],
    d_mean: f64,
) -> Vec<f64> {
    let (nx, ny) = (fields.nx, fields.ny);
    let cap = 3.0 * d_mean;
    let mut dist = vec![f64::INFINITY; nx * ny];
    for &(c, r) in disks {
        let reach = r + cap;
        let lo = |v: f64, first: f64| ((v - reach - first) / h).floor().max(0.0) as usize;
        let hi = |v: f64, first: f64, n: usize| {
            (((v + reach - first) / h).ceil().max(0.0) as usize).min(n - 1)
        };
        for y in lo(c[1], first_node_m[1])..=hi(c[1], first_node_m[1], ny) {
            let py = first_node_m[1] + y as f64 * h;
            for x in lo(c[0], first_node_m[0])..=hi(c[0], first_node_m[0], nx) {
                let px = first_node_m[0] + x as f64 * h;
                let d = (px - c[0]).hypot(py - c[1]) - r;
                let k = y * nx + x;
                if d < dist[k] {
                    dist[k] = d;
                }
            }
        }
    }
    let mut near: Vec<(f64, f64)> = Vec::new();
    let mut total = 0.0;
    for y in 0..ny {
        for x in 0..nx {
            let k = y * nx + x;
            if !fields.fluid[k] {
                continue;
            }
            let p = weight(x, y) * fields.dissipation[k];
            total += p;
            if dist[k].is_finite() {
                near.push((dist[k], p));
            }
        }
    }
    if total <= 0.0 {
        return Vec::new();
    }
    near.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut out = Vec::new();
    let (mut i, mut acc) = (0, 0.0);
    for level in near_grain_levels() {
        while i < near.len() && near[i].0 <= level * d_mean {
            acc += near[i].1;
            i += 1;
        }
        out.push(acc / total);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// The trapezoid rule integrates a linear power exactly at any spacing: P = 2 + 3t over
    /// [0, 1] gives 2 + 3/2.
    #[test]
    fn trapezoid_is_exact_for_linear_power() {
        let mut i = Integral::starting(0.0, 2.0);
        for t in [0.1, 0.35, 0.5, 1.0] {
            i.add(t, 2.0 + 3.0 * t);
        }
        assert_relative_eq!(i.energy, 3.5, max_relative = 1e-14);
        // Extending does not change the integral it extends.
        let e = i.extended(2.0, 8.0);
        assert_relative_eq!(e.energy, 3.5 + 0.5 * (5.0 + 8.0), max_relative = 1e-14);
        assert_relative_eq!(i.energy, 3.5, max_relative = 1e-14);
    }

    /// Uniform dissipation around one solid disk of radius R = 20 h (d_mean = 2R) in a
    /// 200 × 200 box: the fraction within d_limit = L of its boundary is the annulus area
    /// π((R + L)² − R²) over the fluid area, up to the lattice counting of the areas
    /// (≈ perimeter × h / area: 1/(2L) relative for the annulus, so 3 % from L = d/2, 4 % at d/4).
    #[test]
    fn near_grain_curve_of_uniform_dissipation_is_the_annulus_area() {
        use crate::lbm::macroscopic::Fields;
        let (n, r) = (200usize, 20.0);
        let c = [99.5, 99.5];
        let inside = |x: usize, y: usize| (x as f64 - c[0]).hypot(y as f64 - c[1]) < r;
        let fluid: Vec<bool> = (0..n * n).map(|k| !inside(k % n, k / n)).collect();
        let fields = Fields {
            nx: n,
            ny: n,
            dissipation: fluid.iter().map(|&f| if f { 1.0 } else { 0.0 }).collect(),
            fluid,
            ..Default::default()
        };
        let d = 2.0 * r;
        let curve = near_grain_dissipation(&fields, |_, _| 1.0, [0.0; 2], 1.0, &[(c, r)], d);
        let levels = near_grain_levels();
        assert_eq!(curve.len(), levels.len());
        let area = (n * n) as f64 - std::f64::consts::PI * r * r;
        for (level, got) in levels.iter().zip(&curve) {
            let l = level * d;
            if l < 0.25 * d || r + l > c[0] {
                continue; // too close for the counting, or clipped by the box
            }
            let exact = std::f64::consts::PI * ((r + l).powi(2) - r * r) / area;
            let tol = if l >= 0.5 * d { 0.03 } else { 0.04 };
            assert!(
                (got / exact - 1.0).abs() < tol,
                "L = {level} d: {got} vs {exact}"
            );
        }
        assert!(curve.windows(2).all(|w| w[1] >= w[0]), "monotone");
    }

    /// A closed budget has zero error: 10 J supplied, 4 to the grains, 5 dissipated, 1 kept.
    #[test]
    fn balance_error_of_a_closed_budget() {
        let t = EnergyTotals {
            flow: 8.0,
            external: 2.0,
            grains: 4.0,
            dissipation: 5.0,
            kinetic_change: 1.0,
            ..Default::default()
        };
        assert_eq!(t.balance_error(), 0.0);
        let leaky = EnergyTotals {
            dissipation: 4.9,
            ..t
        };
        assert_relative_eq!(leaky.balance_error(), 0.01, max_relative = 1e-12);
    }

    /// The complete balance adds the kinetic energy the equilibrium carries in to what is
    /// supplied and the equilibrium's energy to what is stored: a budget that closes only
    /// with both does, and its paper form shows the missing terms. The continuum's fluxes
    /// and stored compression energy (`kinetic_flux`, `compression_flux`,
    /// `compression_change`) are reported, not booked.
    #[test]
    fn complete_balance_counts_the_equilibrium_transport_and_compression() {
        let t = EnergyTotals {
            flow: 8.0,
            equilibrium_kinetic_flux: 2.0,
            grains: 4.0,
            dissipation: 3.0,
            kinetic_change: 1.0,
            equilibrium_energy_change: 3.0,
            ..Default::default()
        };
        assert_eq!(t.complete_balance_error(), 0.0);
        assert_relative_eq!(t.balance_error(), 0.0, epsilon = 1e-15);
        let stored = EnergyTotals {
            equilibrium_kinetic_flux: 0.0,
            ..t
        };
        assert_relative_eq!(
            stored.complete_balance_error(),
            -2.0 / 8.0,
            max_relative = 1e-12
        );
        assert_relative_eq!(stored.balance_error(), 0.0, epsilon = 1e-15);
        // The compression energy carried in is supplied as well.
        let carried = EnergyTotals {
            equilibrium_kinetic_flux: 1.5,
            equilibrium_compression_flux: 0.5,
            ..t
        };
        assert_eq!(carried.complete_balance_error(), 0.0);
        // The continuum's fluxes and stored energies do not enter it.
        let continuum = EnergyTotals {
            kinetic_flux: 1.0,
            compression_flux: 1.0,
            compression_change: 1.0,
            ..carried
        };
        assert_eq!(continuum.complete_balance_error(), 0.0);
    }

    /// The near-grain fraction at d_mean/3 interpolates linearly between the levels 0.30
    /// and 0.35 around it; at d_mean it is the level's own value; a missing level gives
    /// None. Curve f = level²: f(1/3) = 0.09 + (0.1225 − 0.09)(1/3 − 0.3)/0.05.
    #[test]
    fn near_grain_fraction_interpolates_between_levels() {
        let curve: Vec<(f64, f64)> = near_grain_levels().iter().map(|&l| (l, l * l)).collect();
        let expected = 0.09 + (0.1225 - 0.09) * (1.0 / 3.0 - 0.3) / 0.05;
        assert_relative_eq!(
            near_grain_fraction_at(&curve, 1.0 / 3.0).unwrap(),
            expected,
            max_relative = 1e-14
        );
        assert_eq!(near_grain_fraction_at(&curve, 1.0), Some(1.0));
        assert_eq!(near_grain_fraction_at(&curve[..6], 1.0 / 3.0), None);
    }
}
