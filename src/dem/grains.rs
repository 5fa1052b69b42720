//! The grains, as structure of arrays. 2D grains are cylinders of 1 m depth: masses are
//! ρ_p π r² (kg per metre of depth), rotational inertia ½ m r² (solid cylinder), forces
//! in N per metre of depth (the convention of YADE's 2D LBM, so fluid forces compare
//! directly with cohesions).

/// Marker of a removed id in the id → index map.
const REMOVED: u32 = u32::MAX;

/// All grains. Index order may change on removal; ids never do.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct Grains {
    /// Stable identifier of each grain.
    pub id: Vec<u32>,
    /// Centre position, m.
    pub pos: Vec<[f64; 2]>,
    /// Velocity, m/s.
    pub vel: Vec<[f64; 2]>,
    /// Rotation angle, rad (counter-clockwise).
    pub theta: Vec<f64>,
    /// Angular velocity, rad/s (counter-clockwise).
    pub omega: Vec<f64>,
    /// Radius, m.
    pub radius: Vec<f64>,
    /// Mass per metre of depth, kg/m.
    pub mass: Vec<f64>,
    /// Rotational inertia per metre of depth, kg·m.
    pub inertia: Vec<f64>,
    /// Force of the last evaluation (contacts + external + gravity), N/m.
    pub force: Vec<[f64; 2]>,
    /// Torque of the last evaluation, N (N·m per metre of depth).
    pub torque: Vec<f64>,
    /// External force held over the step (e.g. hydrodynamic), N/m.
    pub ext_force: Vec<[f64; 2]>,
    /// External torque held over the step, N.
    pub ext_torque: Vec<f64>,
    /// Linear damping by an outside medium, [β_xx, β_xy, β_yy (N·s/m), β_r (N·m·s)] per
    /// metre of depth: adds −β·V to the force and −β_r ω to the torque at every DEM step
    /// (the coupling's grain-velocity-dependent part of the hydrodynamic force).
    pub ext_damping: Vec<[f64; 4]>,
    /// Fixed grains keep their velocity (zero unless prescribed) whatever the forces.
    pub fixed: Vec<bool>,
    index_of: Vec<u32>,
}

impl Grains {
    pub fn new() -> Self {
        Self::default()
    }

    pub fn len(&self) -> usize {
        self.id.len()
    }

    /// Force (N/m) and torque (N) the outside medium exerts on grain `k` moving at `v`,
    /// `omega`: the held part minus the damping, `ext_force − β·v`, `ext_torque − β_r ω`.
    pub fn external_at(&self, k: usize, v: [f64; 2], omega: f64) -> ([f64; 2], f64) {
        let [bxx, bxy, byy, br] = self.ext_damping[k];
        let f = self.ext_force[k];
        (
            [
                f[0] - bxx * v[0] - bxy * v[1],
                f[1] - bxy * v[0] - byy * v[1],
            ],
            self.ext_torque[k] - br * omega,
        )
    }

    pub fn is_empty(&self) -> bool {
        self.id.is_empty()
    }

    /// Adds a grain of radius `r` (m) and density `rho` (kg/m³) at `pos`; returns its id.
    pub fn push(&mut self, pos: [f64; 2], r: f64, rho: f64, fixed: bool) -> u32 {
        let id = self.index_of.len() as u32;
        self.index_of.push(self.id.len() as u32);
        let m = rho * std::f64::consts::PI * r * r;
        self.id.push(id);
        self.pos.push(pos);
        self.vel.push([0.0; 2]);
        self.theta.push(0.0);
        self.omega.push(0.0);
        self.radius.push(r);
        self.mass.push(m);
        self.inertia.push(0.5 * m * r * r);
        self.force.push([0.0; 2]);
        self.torque.push(0.0);
        self.ext_force.push([0.0; 2]);
        self.ext_torque.push(0.0);
        self.ext_damping.push([0.0; 4]);
        self.fixed.push(fixed);
        id
    }

    /// Current index of grain `id`, if it is still there.
    pub fn index(&self, id: u32) -> Option<usize> {
        match self.index_of.get(id as usize) {
            Some(&i) if i != REMOVED => Some(i as usize),
            _ => None,
        }
    }

    /// Removes grain `id` (the last grain takes its index); returns whether it was there.
    pub fn remove(&mut self, id: u32) -> bool {
        let Some(i) = self.index(id) else {
            return false;
        };
        let last = self.len() - 1;
        macro_rules! swap_remove {
            ($($f:ident),*) => { $( self.$f.swap_remove(i); )* };
        }
        swap_remove!(
            id,
            pos,
            vel,
            theta,
            omega,
            radius,
            mass,
            inertia,
            force,
            torque,
            ext_force,
            ext_torque,
            ext_damping,
            fixed
        );
        self.index_of[id as usize] = REMOVED;
        if i != last {
            self.index_of[self.id[i] as usize] = i as u32;
        }
        true
    }

    /// Kinetic energy Σ ½ m v² + ½ I ω², J per metre of depth.
    pub fn kinetic_energy(&self) -> f64 {
        (0..self.len())
            .map(|i| {
                let v = self.vel[i];
                0.5 * self.mass[i] * (v[0] * v[0] + v[1] * v[1])
                    + 0.5 * self.inertia[i] * self.omega[i] * self.omega[i]
            })
            .sum()
    }

    /// Total grain area (m² per metre of depth = volume per metre).
    pub fn area(&self) -> f64 {
        self.radius
            .iter()
            .map(|r| std::f64::consts::PI * r * r)
            .sum()
    }

    /// Largest radius.
    pub fn max_radius(&self) -> f64 {
        self.radius.iter().cloned().fold(0.0, f64::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn removal_keeps_ids_stable() {
        let mut g = Grains::new();
        let ids: Vec<u32> = (0..5)
            .map(|k| g.push([k as f64, 0.0], 0.1, 2600.0, false))
            .collect();
        assert!(g.remove(ids[1]));
        assert!(!g.remove(ids[1]));
        assert_eq!(g.len(), 4);
        assert_eq!(g.index(ids[1]), None);
        for &id in &[ids[0], ids[2], ids[3], ids[4]] {
            let i = g.index(id).unwrap();
            assert_eq!(g.id[i], id);
            assert_eq!(g.pos[i][0], id as f64);
        }
        let new = g.push([9.0, 0.0], 0.1, 2600.0, false);
        assert_eq!(new, 5);
        assert_eq!(g.pos[g.index(new).unwrap()][0], 9.0);
    }
}
