//! The grain–fluid coupling (momentum exchange with moving grains, cover/refill impulses,
//! SI conversion of forces), checked by conservation laws.

use erosim::coupling::Coupling;
use erosim::dem::{ContactLaw, Dem, Grains};
use erosim::lbm::{Collision, Solver, SolverConfig, FLUID};
use erosim::units::Units;

/// A free disk at rest in a periodic box of fluid moving at U: fluid and grain exchange
/// momentum only through the coupling, so their total momentum Σρu (fluid) + m V (grain)
/// must stay what it was, and the disk is carried towards the fluid's velocity. Each
/// covered or uncovered node's momentum is handed to the grain, so the balance is exact:
/// round-off (1e-10 allowed; measured 2e-14).
#[test]
fn coupled_fluid_and_free_disk_conserve_momentum() {
    let n = 40usize;
    let units = Units {
        h: 1e-4,
        dt: Units::dt_from_tau(1e-4, 1e-6, 0.8),
        rho0: 1000.0,
    };
    let u0 = 0.02 * units.h / units.dt; // lattice velocity 0.02
    let cfg = SolverConfig::periodic(
        n,
        n,
        Collision::Trt {
            tau: 0.8,
            magic: 3.0 / 16.0,
        },
    );
    let mut fluid = Solver::<f64>::new(cfg).unwrap();
    fluid.initialize(|_, _| (1.0, [0.02, 0.0]));
    let mut g = Grains::new();
    g.push(
        [8.0 * units.h, 20.0 * units.h],
        5.5 * units.h,
        2600.0,
        false,
    );
    let mut dem = Dem::new(g, vec![], ContactLaw::paper(0.0));
    dem.dt = units.dt;
    let coupling = Coupling {
        units,
        first_node_m: [0.0, 0.0],
        radius_ratio: 1.0,
        fixed_solid: vec![FLUID; n * n],
        n_fixed: 0,
        nx: n,
        ny: n,
    };
    let lattice_momentum_si = units.rho0 * units.h.powi(3) / units.dt;
    let fluid_momentum = |f: &Solver<f64>| {
        let m = f.fields();
        (0..m.ux.len())
            .filter(|&k| m.fluid[k])
            .map(|k| m.rho[k] * m.ux[k])
            .sum::<f64>()
            * lattice_momentum_si
    };
    let p0 = fluid_momentum(&fluid);
    let mut worst: f64 = 0.0;
    // 1000 steps: the disk travels < 20 h and stays clear of the periodic edges (the grains
    // are not periodic).
    for step in 0..1000 {
        let impulse = coupling.map_grains(&mut fluid, &dem.grains).unwrap();
        fluid.step();
        coupling.transfer_forces(&fluid, &mut dem, &impulse);
        dem.step();
        if step % 50 == 49 {
            let p = fluid_momentum(&fluid) + dem.grains.mass[0] * dem.grains.vel[0][0];
            worst = worst.max((p / p0 - 1.0).abs());
        }
    }
    let v = dem.grains.vel[0][0];
    let fluid_mean = fluid_momentum(&fluid) / (units.mass_to_si(fluid.total_mass()));
    eprintln!(
        "free disk: momentum error ≤ {worst:e}; disk velocity {:.4} U, fluid mean {:.4} U",
        v / u0,
        fluid_mean / u0
    );
    assert!(worst < 1e-10, "total momentum drifts by {worst:e}");
    assert!(
        v > 0.8 * fluid_mean && v < 1.05 * fluid_mean,
        "the disk is carried with the fluid: {v} vs {fluid_mean}"
    );
    assert!(
        dem.grains.vel[0][1].abs() < 1e-3 * u0,
        "no transverse motion by symmetry"
    );
}
