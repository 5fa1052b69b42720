//! SI ↔ lattice units, in one place. The lattice works with h = Δt = 1 and reference
//! density ρ₀ = 1; an SI quantity is converted with the powers of h (m), Δt (s) and
//! ρ₀ (kg/m³) of its dimension. 2D quantities are per metre of depth.
//!
//! Relations (docs/science.md §2): ν = c_s² (τ − ½) Δt with c_s² = h²/(3 Δt²), so
//! Δt = (τ − ½) h² / (3 ν); pressure p = c_s² ρ, i.e. a gauge pressure p (Pa) is a lattice
//! density ρ = 1 + p / (ρ₀ c_s²).

use serde::Serialize;

/// The three scales that fix the conversion.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct Units {
    /// Lattice spacing h, m.
    pub h: f64,
    /// Time step Δt, s.
    pub dt: f64,
    /// Reference fluid density ρ₀, kg/m³.
    pub rho0: f64,
}

impl Units {
    /// Time step giving relaxation time τ for kinematic viscosity ν (m²/s) at spacing h.
    pub fn dt_from_tau(h: f64, nu: f64, tau: f64) -> f64 {
        (tau - 0.5) * h * h / (3.0 * nu)
    }
    /// Relaxation time for time step Δt.
    pub fn tau_from_dt(h: f64, nu: f64, dt: f64) -> f64 {
        0.5 + 3.0 * nu * dt / (h * h)
    }
    /// Speed of sound c_s = h / (√3 Δt), m/s.
    pub fn sound_speed(&self) -> f64 {
        self.h / (crate::lbm::lattice::inverse_sound_speed() * self.dt)
    }
    /// m/s → lattice.
    pub fn velocity_to_lattice(&self, u: f64) -> f64 {
        u * self.dt / self.h
    }
    /// Lattice → m/s.
    pub fn velocity_to_si(&self, u: f64) -> f64 {
        u * self.h / self.dt
    }
    /// m²/s → lattice.
    pub fn viscosity_to_lattice(&self, nu: f64) -> f64 {
        nu * self.dt / (self.h * self.h)
    }
    /// Gauge pressure (Pa) → lattice density.
    pub fn pressure_to_density(&self, p: f64) -> f64 {
        1.0 + 3.0 * p * self.dt * self.dt / (self.rho0 * self.h * self.h)
    }
    /// Lattice density → gauge pressure (Pa).
    pub fn density_to_pressure(&self, rho: f64) -> f64 {
        (rho - 1.0) * self.rho0 * self.h * self.h / (3.0 * self.dt * self.dt)
    }
    /// Body force density (N/m³) → lattice.
    pub fn force_density_to_lattice(&self, f: f64) -> f64 {
        f * self.dt * self.dt / (self.rho0 * self.h)
    }
    /// Lattice force (momentum per step on a body) → N per metre of depth.
    pub fn force_to_si(&self, f: f64) -> f64 {
        f * self.rho0 * self.h.powi(3) / (self.dt * self.dt)
    }
    /// Lattice torque (angular momentum per step on a body, about its centre) → N (N·m
    /// per metre of depth): a force times a length.
    pub fn torque_to_si(&self, t: f64) -> f64 {
        self.force_to_si(t) * self.h
    }
    /// Lattice link damping β (force per lattice velocity, as summed over a body's links)
    /// → N·s/m per metre of depth (kg/(m·s)): the SI β with F = −β V.
    pub fn damping_to_si(&self, b: f64) -> f64 {
        self.force_to_si(b) * self.dt / self.h
    }
    /// Lattice rotational damping β_r (torque per lattice angular velocity) → N·s (N·m·s
    /// per metre of depth): the SI β_r with T = −β_r ω.
    pub fn rotational_damping_to_si(&self, b: f64) -> f64 {
        self.force_to_si(b) * self.h * self.dt
    }
    /// rad/s → lattice (rad per step).
    pub fn angular_velocity_to_lattice(&self, w: f64) -> f64 {
        w * self.dt
    }
    /// Lattice power (energy per step summed over nodes) → W per metre of depth.
    pub fn power_to_si(&self, p: f64) -> f64 {
        p * self.rho0 * self.h.powi(4) / self.dt.powi(3)
    }
    /// Lattice energy (summed over nodes) → J per metre of depth.
    pub fn energy_to_si(&self, e: f64) -> f64 {
        e * self.rho0 * self.h.powi(4) / self.dt.powi(2)
    }
    /// Lattice dissipation density → W/m³.
    pub fn power_density_to_si(&self, p: f64) -> f64 {
        p * self.rho0 * self.h * self.h / self.dt.powi(3)
    }
    /// Lattice flow rate (Σ u over a line of nodes) → m²/s (per metre of depth).
    pub fn flow_rate_to_si(&self, q: f64) -> f64 {
        q * self.h * self.h / self.dt
    }
    /// Lattice mass (Σ ρ over nodes) → kg per metre of depth.
    pub fn mass_to_si(&self, m: f64) -> f64 {
        m * self.rho0 * self.h * self.h
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// Round trips and the defining relations: ν = c_s²(τ − ½)Δt, p = c_s² (ρ − 1) ρ₀.
    #[test]
    fn conversions_are_consistent() {
        let (h, nu, tau) = (2.5e-5, 1e-6, 0.8);
        let dt = Units::dt_from_tau(h, nu, tau);
        assert_relative_eq!(Units::tau_from_dt(h, nu, dt), tau, epsilon = 1e-14);
        let u = Units {
            h,
            dt,
            rho0: 1000.0,
        };
        let cs2 = u.sound_speed().powi(2);
        assert_relative_eq!(nu, cs2 * (tau - 0.5) * dt, max_relative = 1e-14);
        assert_relative_eq!(
            u.viscosity_to_lattice(nu),
            (tau - 0.5) / 3.0,
            max_relative = 1e-14
        );
        let p = 0.37;
        assert_relative_eq!(
            u.density_to_pressure(u.pressure_to_density(p)),
            p,
            max_relative = 1e-10
        );
        assert_relative_eq!(
            u.pressure_to_density(p) - 1.0,
            p / (1000.0 * cs2),
            max_relative = 1e-12
        );
        assert_relative_eq!(
            u.velocity_to_si(u.velocity_to_lattice(0.003)),
            0.003,
            max_relative = 1e-14
        );
        // A body force F (N/m³) acting on a volume h² × 1 m for Δt gives momentum F h² Δt,
        // which in lattice momentum units ρ₀ h³/Δt is F Δt²/(ρ₀ h).
        let f = 12.0;
        assert_relative_eq!(
            u.force_to_si(u.force_density_to_lattice(f)),
            f * h * h,
            max_relative = 1e-12
        );
    }
}
