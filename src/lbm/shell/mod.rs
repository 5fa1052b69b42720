//! The paper's engine as a lattice: the D2Q9 step of YADE's `HydrodynamicsLawLBM`
//! (Lominé, Scholtès, Sibille & Poullain 2013, the engine of Sibille et al. 2015), rule for
//! rule, in lattice units (h = Δt = 1, ρ₀ = 1). `../shared/yade/README.md` lists the rules;
//! each is named below where the step applies it.
//!
//! * Every node, solid or fluid, is collided (BGK) and streamed (push, along links).
//! * A node is solid when its distance to a disc centre is < r_h (`RadFactor`·r, lattice
//!   units); of a disc's solid nodes only the *shell* (those with a fluid neighbour) stays
//!   solid: the interior evolves as fluid (Ladd's shell method, 1994), so a node a disc
//!   leaves keeps its populations (no refill).
//! * Bounce-back on a link from fluid node x_f to shell node x_s in direction σ:
//!   f_f(σ̄) = f*_f(σ) − 2 c_t and f_s(σ) = f*_s(σ̄) + 2 c_t, c_t = 3 w_σ ρ_s (e_σ·u_b), ρ_s
//!   the density of the shell node and u_b the disc's velocity at the link midpoint.
//! * The momentum exchanged, e_σ (f*_f(σ) − c_t) per link (×2 in SI, `SI_FORCE_FACTOR`),
//!   and its torque with the lever arm from the disc centre to the link midpoint.
//! * At a fluid node with ≥ 5 solid or outside neighbours c_t is set to 0 after the force
//!   was summed (the engine's "modified bounce-back rule").
//! * Walls are solid rows (every node of them solid, at rest); the inlet column i = 0 and
//!   the outlet column i = nx − 1 are Zou–He pressure nodes (ρ_in = 1 + ΔP/(ρ c_s²), ρ_out
//!   = 1), the corners take the density of their row neighbour.
//!
//! Populations are full f (not f − w): the force on a link carries the absolute pressure
//! ρ c_s² of the fluid, which cancels over a closed surface but not over a shell whose
//! links are hidden by a touching neighbour ([`ShellRules::absolute_pressure`] switches
//! that off for comparisons).

mod fast;
mod map;
mod reference;
#[cfg(test)]
mod tests;

use crate::lbm::lattice::{C, W};

/// The engine's rules that can be switched one at a time (the engine: [`Self::ENGINE`]).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ShellRules {
    /// Ladd's moving term with ρ_s of the shell node (the engine) instead of ρ₀ = 1.
    pub shell_density: bool,
    /// The moving term set to 0 at fluid nodes with ≥ 5 solid or outside neighbours.
    pub crowded_switch_off: bool,
    /// The momentum exchange from the full populations (the engine) instead of f − w: with
    /// `false`, a link counts e_σ (f*_f(σ) − w_σ − c_t), so the rest state exerts no force.
    pub absolute_pressure: bool,
}

impl ShellRules {
    /// Every rule as the engine has it.
    pub const ENGINE: ShellRules = ShellRules {
        shell_density: true,
        crowded_switch_off: true,
        absolute_pressure: true,
    };
}

/// One of the engine's rules, by the name `erosim yade … --without` and
/// `grains.engine_rules_off` give it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EngineRule {
    /// [`ShellRules::shell_density`].
    ShellDensity,
    /// [`ShellRules::crowded_switch_off`].
    CrowdedSwitchOff,
    /// [`ShellRules::absolute_pressure`].
    AbsolutePressure,
    /// The force averaged over the last two LB steps (`coupling::yade_lbm`).
    TwoStepMean,
}

impl EngineRule {
    pub const NAMES: &'static str =
        "shell_density, crowded_switch_off, absolute_pressure, two_step_mean";

    /// The rule of `name`, None for a name that is not one.
    pub fn from_name(name: &str) -> Option<Self> {
        serde::Deserialize::deserialize(
            serde::de::value::StrDeserializer::<serde::de::value::Error>::new(name),
        )
        .ok()
    }

    /// The engine's rules less those `off`, and whether the two-step mean stays.
    pub fn engine_without(off: &[EngineRule]) -> (ShellRules, bool) {
        let mut rules = ShellRules::ENGINE;
        let mut mean = true;
        for r in off {
            match r {
                EngineRule::ShellDensity => rules.shell_density = false,
                EngineRule::CrowdedSwitchOff => rules.crowded_switch_off = false,
                EngineRule::AbsolutePressure => rules.absolute_pressure = false,
                EngineRule::TwoStepMean => mean = false,
            }
        }
        (rules, mean)
    }
}

/// The engine returns twice the momentum it sums (its forces are `2 ρ c² h` times the sum).
pub const SI_FORCE_FACTOR: f64 = 2.0;

/// A disc as the lattice sees it, lattice units: centre, radius the fluid sees (r_h),
/// velocity (h per Δt) and angular velocity (rad per Δt).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ShellDisc {
    pub centre: [f64; 2],
    pub radius: f64,
    pub velocity: [f64; 2],
    pub omega: f64,
}

impl ShellDisc {
    /// The nodes the engine tests for this disc: from (int)(x − r − 1) to (int)(x + r + 1)
    /// (truncated, as its C++ casts do) in each direction, clipped to the lattice.
    fn node_box(
        &self,
        nx: usize,
        ny: usize,
    ) -> (std::ops::RangeInclusive<i64>, std::ops::RangeInclusive<i64>) {
        let r = self.radius;
        let span = |c: f64, n: usize| {
            ((c - r - 1.0) as i64).max(0)..=((c + r + 1.0) as i64).min(n as i64 - 1)
        };
        (span(self.centre[0], nx), span(self.centre[1], ny))
    }
}

/// A lattice's state as a checkpoint keeps it ([`ShellLattice::snapshot`]).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct ShellSnapshot {
    f: Vec<f64>,
    steps: u64,
    inlet_density: f64,
}

/// Which implementation of the step a lattice runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShellKernel {
    /// Row by row: collide a row into a buffer, stream it into the second lattice with
    /// shifted row copies, then the boundary links; the map is updated where the discs are.
    Fast,
    /// The engine's loops written plainly (every node, every link), for testing.
    Reference,
}

/// Who owns a solid node.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Owner {
    None,
    Wall,
    Disc(u32),
}

/// A boundary link of the present step: fluid node, shell node, direction σ (fluid →
/// solid), owner, lever arm to the link midpoint and the wall velocity there.
#[derive(Clone, Copy, Debug)]
struct Link {
    fluid: u32,
    solid: u32,
    sigma: u8,
    owner: Owner,
    arm: [f64; 2],
    velocity: [f64; 2],
    /// Where the fast map lists it in its row (the order of a full map).
    order: u64,
}

impl Link {
    /// The link from fluid node `fluid` to solid node `solid` = (i, j) in direction σ, with
    /// the lever arm to the link midpoint (the solid node less half of e_σ, from the disc's
    /// centre) and the disc's velocity there; at rest for a wall.
    fn new(
        fluid: usize,
        solid: usize,
        (i, j): (usize, usize),
        sigma: usize,
        owner: Owner,
        discs: &[ShellDisc],
    ) -> Self {
        let (arm, velocity) = match owner {
            Owner::Disc(id) => Self::kinematics((i, j), sigma, &discs[id as usize]),
            _ => ([0.0; 2], [0.0; 2]),
        };
        Link {
            fluid: fluid as u32,
            solid: solid as u32,
            sigma: sigma as u8,
            owner,
            arm,
            velocity,
            order: 0,
        }
    }
}

impl Link {
    /// The lever arm from disc d's centre to the midpoint of the link from shell node (i, j)
    /// in direction σ (the node less half of e_σ), and the disc's velocity there.
    fn kinematics((i, j): (usize, usize), sigma: usize, d: &ShellDisc) -> ([f64; 2], [f64; 2]) {
        let arm = [
            i as f64 - 0.5 * C[sigma][0] as f64 - d.centre[0],
            j as f64 - 0.5 * C[sigma][1] as f64 - d.centre[1],
        ];
        (
            arm,
            [
                d.velocity[0] - d.omega * arm[1],
                d.velocity[1] + d.omega * arm[0],
            ],
        )
    }
}

/// What a link gives: the momentum it exchanged (the engine's sum) and the two
/// populations the bounce-back leaves, f_f(σ̄) at the fluid node and f_s(σ) at the shell.
struct Exchange {
    force: [f64; 2],
    to_fluid: f64,
    to_shell: f64,
}

impl ShellRules {
    /// The engine's link rule: `from_fluid` = f*_f(σ), `from_shell` = f*_s(σ̄), `rho_shell`
    /// the shell node's density, `crowded` whether the fluid node has ≥ 5 solid or outside
    /// neighbours (asked only where Ladd's term is not zero).
    fn exchange(
        &self,
        l: &Link,
        from_fluid: f64,
        from_shell: f64,
        rho_shell: impl Fn() -> f64,
        crowded: impl Fn() -> bool,
    ) -> Exchange {
        let s = l.sigma as usize;
        let e = [C[s][0] as f64, C[s][1] as f64];
        let eu = e[0] * l.velocity[0] + e[1] * l.velocity[1];
        // Where the wall does not move along e_σ, c_t = 0 whatever ρ_s (asked only else).
        let mut ct = if eu == 0.0 {
            0.0
        } else {
            let rho_b = if self.shell_density { rho_shell() } else { 1.0 };
            3.0 * W[s] * rho_b * eu
        };
        let rest = if self.absolute_pressure { 0.0 } else { W[s] };
        let q = from_fluid - rest - ct;
        // The switch-off comes after the force was summed, as in the engine.
        if self.crowded_switch_off && ct != 0.0 && crowded() {
            ct = 0.0;
        }
        Exchange {
            force: [e[0] * q, e[1] * q],
            to_fluid: from_fluid - 2.0 * ct,
            to_shell: from_shell + 2.0 * ct,
        }
    }
}

/// The engine's lattice: `nx × ny` nodes, node (i, j) at (i, j).
pub struct ShellLattice {
    pub nx: usize,
    pub ny: usize,
    /// BGK relaxation rate 1/τ.
    omega: f64,
    rules: ShellRules,
    /// Rows of the solid walls: j ≤ `wall_rows[0]` and j ≥ `wall_rows[1]` (the engine's
    /// thresholds in lattice units).
    wall_rows: [f64; 2],
    /// Which kernel [`Self::step`] runs.
    kernel: ShellKernel,
    /// Length of one direction's array: the nodes and one padding value at each end (the
    /// fast kernel's shifted row writes at the lattice's two ends land there).
    stride: usize,
    /// Populations, direction-major: f[d·stride + 1 + node].
    f: Vec<f64>,
    /// The second lattice: post-collision populations (reference kernel) or the streamed
    /// populations of the step (fast kernel, swapped with `f` at its end).
    post: Vec<f64>,
    rho: Vec<f64>,
    ux: Vec<f64>,
    uy: Vec<f64>,
    solid: Vec<bool>,
    owner: Vec<Owner>,
    fluid_boundary: Vec<bool>,
    /// Where each disc was last stamped (fast kernel).
    stamps: Vec<map::Stamp>,
    /// Per node: the generation of the last map edit whose rectangle, and whose rim, it lay
    /// in (fast kernel).
    region: Vec<u32>,
    rim: Vec<u32>,
    generation: u32,
    /// Per disc node: the first disc (in id order) covering it (fast kernel).
    first_disc: Vec<u32>,
    /// A disc's node list, checked against its stamp (fast kernel).
    scratch: Vec<u32>,
    /// Per node: ≥ 5 solid or outside neighbours in the present map (fast kernel).
    crowded: Vec<bool>,
    /// Per node: closer than r − √2 to the centre of a disc covering it (fast kernel).
    deep: Vec<bool>,
    /// The discs of the present map (fast kernel).
    mapped: Option<Vec<ShellDisc>>,
    links: Vec<Link>,
    /// The fast kernel's links, by the row of their fluid node.
    row_links: Vec<Vec<Link>>,
    /// Momentum exchanged in the last step per disc (engine's sum, before ×2) and torque.
    forces: Vec<[f64; 2]>,
    torques: Vec<f64>,
    /// The same on the walls (bottom and top together).
    wall_force: [f64; 2],
    inlet_density: f64,
    steps: u64,
}

impl ShellLattice {
    /// A lattice at rest (ρ = 1, u = 0 everywhere) with walls on the rows j ≤ `wall_rows[0]`
    /// and j ≥ `wall_rows[1]` (lattice units; the engine's `j ≤ (y_wall + t/2)/h`).
    pub fn new(nx: usize, ny: usize, tau: f64, wall_rows: [f64; 2], rules: ShellRules) -> Self {
        let n = nx * ny;
        let stride = n + 2;
        let mut f = vec![0.0; 9 * stride];
        for d in 0..9 {
            f[d * stride..(d + 1) * stride].fill(W[d]);
        }
        let mut s = ShellLattice {
            nx,
            ny,
            omega: 1.0 / tau,
            rules,
            wall_rows,
            kernel: ShellKernel::Fast,
            stride,
            post: f.clone(),
            f,
            rho: vec![1.0; n],
            ux: vec![0.0; n],
            uy: vec![0.0; n],
            solid: vec![false; n],
            owner: vec![Owner::None; n],
            fluid_boundary: vec![false; n],
            stamps: Vec::new(),
            region: Vec::new(),
            rim: Vec::new(),
            generation: 0,
            first_disc: Vec::new(),
            scratch: Vec::new(),
            crowded: Vec::new(),
            deep: Vec::new(),
            mapped: None,
            links: Vec::new(),
            row_links: Vec::new(),
            forces: Vec::new(),
            torques: Vec::new(),
            wall_force: [0.0; 2],
            inlet_density: 1.0,
            steps: 0,
        };
        for k in 0..n {
            s.solid[k] = s.is_wall_row(k / nx);
            s.owner[k] = if s.solid[k] { Owner::Wall } else { Owner::None };
        }
        s
    }

    /// Chooses the kernel (default [`ShellKernel::Fast`]); both give the same step.
    pub fn set_kernel(&mut self, kernel: ShellKernel) {
        self.kernel = kernel;
    }

    /// Adds a link's momentum exchange to its owner's force and torque.
    fn book(&mut self, l: &Link, force: [f64; 2]) {
        match l.owner {
            Owner::Disc(id) => {
                let id = id as usize;
                self.forces[id][0] += force[0];
                self.forces[id][1] += force[1];
                self.torques[id] += l.arm[0] * force[1] - l.arm[1] * force[0];
            }
            Owner::Wall => {
                self.wall_force[0] += force[0];
                self.wall_force[1] += force[1];
            }
            Owner::None => {}
        }
    }

    /// Whether row j is a wall row (the engine's `j ≤ (y_Ym + t/2)/h`, `j ≥ (y_Yp − t/2)/h`).
    fn is_wall_row(&self, j: usize) -> bool {
        (j as f64) >= self.wall_rows[1] || (j as f64) <= self.wall_rows[0]
    }

    /// One step of the engine with the discs where they are now (their nodes remapped
    /// first, as the engine does at every LB step).
    pub fn step(&mut self, discs: &[ShellDisc]) {
        match self.kernel {
            ShellKernel::Fast => {
                // The map is a function of the discs alone: unchanged discs, unchanged map.
                if self.mapped.as_deref() != Some(discs) {
                    self.map(discs);
                    let kept = self.mapped.get_or_insert_with(Vec::new);
                    kept.clear();
                    kept.extend_from_slice(discs);
                }
                self.step_fast(discs.len());
            }
            ShellKernel::Reference => {
                self.map_reference(discs);
                self.step_reference(discs.len());
            }
        }
        self.steps += 1;
    }

    pub fn rules(&self) -> ShellRules {
        self.rules
    }

    /// Density of the inlet column for the coming steps (1 + ΔP/(ρ c_s²)).
    pub fn set_inlet_density(&mut self, rho: f64) {
        self.inlet_density = rho;
    }

    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Momentum exchanged with disc k in the last step (the engine's sum; SI force =
    /// [`SI_FORCE_FACTOR`] · ρ c² h · this).
    pub fn disc_force(&self, k: usize) -> [f64; 2] {
        self.forces[k]
    }

    /// Torque of the last step on disc k about its centre (the engine's sum).
    pub fn disc_torque(&self, k: usize) -> f64 {
        self.torques[k]
    }

    /// Momentum exchanged with the walls in the last step (the engine's sum).
    pub fn wall_force(&self) -> [f64; 2] {
        self.wall_force
    }

    /// Density and velocity of node (i, j) as the last step's collision saw them.
    pub fn node(&self, i: usize, j: usize) -> (f64, [f64; 2]) {
        let (rho, ux, uy) = self.macroscopic(j * self.nx + i);
        (rho, [ux, uy])
    }

    /// Population d of node (i, j) now (after the last step).
    pub fn population(&self, i: usize, j: usize, d: usize) -> f64 {
        self.f[d * self.stride + 1 + j * self.nx + i]
    }

    /// Sets population d of node (i, j) (initial states, tests).
    pub fn set_population(&mut self, i: usize, j: usize, d: usize, value: f64) {
        self.f[d * self.stride + 1 + j * self.nx + i] = value;
    }

    /// Whether node (i, j) was solid (wall or shell) in the last step.
    pub fn is_solid(&self, i: usize, j: usize) -> bool {
        self.solid[j * self.nx + i]
    }

    /// The disc (its index in the last step's list) whose shell node (i, j) was in the last
    /// step; None for fluid and wall nodes.
    pub fn shell_owner(&self, i: usize, j: usize) -> Option<u32> {
        match self.owner[j * self.nx + i] {
            Owner::Disc(k) if self.solid[j * self.nx + i] => Some(k),
            _ => None,
        }
    }

    /// What a checkpoint keeps: the populations, the steps taken and the inlet density (the
    /// map is rebuilt from the discs at the next step, as a full map gives the same map).
    pub fn snapshot(&self) -> ShellSnapshot {
        ShellSnapshot {
            f: self.f.clone(),
            steps: self.steps,
            inlet_density: self.inlet_density,
        }
    }

    /// Restores a [`Self::snapshot`] into a lattice built with the same size.
    pub fn restore(&mut self, s: ShellSnapshot) -> anyhow::Result<()> {
        if s.f.len() != self.f.len() {
            anyhow::bail!(
                "the checkpoint's engine lattice has {} populations, this one {}",
                s.f.len(),
                self.f.len()
            );
        }
        self.f = s.f;
        self.steps = s.steps;
        self.inlet_density = s.inlet_density;
        self.mapped = None;
        self.stamps.clear();
        self.row_links.clear();
        Ok(())
    }

    /// Flow rate through column i, Σ_j u_x (lattice units, h²/Δt per unit depth), from the
    /// velocities of the last step's collision (the engine's saved `Vx` field), solid nodes
    /// included as the engine saves them.
    pub fn column_flow_rate(&self, i: usize) -> f64 {
        (0..self.ny)
            .map(|j| self.macroscopic(j * self.nx + i).1)
            .sum()
    }

    /// Largest |u| over the fluid nodes outside the discs in the last step (lattice units).
    pub fn max_fluid_speed(&self) -> f64 {
        (0..self.nx * self.ny)
            .filter(|&k| self.owner[k] == Owner::None)
            .map(|k| {
                let (_, ux, uy) = self.macroscopic(k);
                ux * ux + uy * uy
            })
            .fold(0.0, f64::max)
            .sqrt()
    }

    /// Total mass Σρ of the last step's collision (the engine's `RhoTot`).
    pub fn total_mass(&self) -> f64 {
        (0..self.nx * self.ny).map(|k| self.macroscopic(k).0).sum()
    }

    /// ρ, u_x, u_y of node k as the last step's collision saw them: stored by the reference
    /// kernel and on the wall rows, computed from the lattice the fast kernel collided
    /// (kept, as the second lattice, until the next step) elsewhere, with the same
    /// arithmetic.
    fn macroscopic(&self, k: usize) -> (f64, f64, f64) {
        let j = k / self.nx;
        if self.kernel == ShellKernel::Reference || self.steps == 0 || j == 0 || j == self.ny - 1 {
            return (self.rho[k], self.ux[k], self.uy[k]);
        }
        let st = self.stride;
        let p: [f64; 9] = std::array::from_fn(|d| self.post[d * st + 1 + k]);
        let rho = p[0] + p[1] + p[2] + p[3] + p[4] + p[5] + p[6] + p[7] + p[8];
        let mx = p[1] - p[3] + p[5] - p[6] - p[7] + p[8];
        let my = p[2] - p[4] + p[5] + p[6] - p[7] - p[8];
        (rho, mx / rho, my / rho)
    }

    /// The engine's `MixteBC` on an edge node: Zou–He pressure at the inlet (i = 0) and
    /// outlet (i = nx − 1) columns, zero velocity on the bottom and top rows (wall nodes),
    /// the corners at the density of their row neighbour.
    fn open_boundary(&mut self, k: usize, i: usize, j: usize) {
        let st = self.stride;
        let mut f = [0.0; 9];
        for (d, v) in f.iter_mut().enumerate() {
            *v = self.f[d * st + 1 + k];
        }
        let (nx, ny) = (self.nx, self.ny);
        let corner = (i == 0 || i == nx - 1) && (j == 0 || j == ny - 1);
        if corner {
            let rho = if i == 0 {
                self.rho[k + 1]
            } else {
                self.rho[k - 1]
            };
            let (ux, uy) = (0.0, 0.0);
            match (i == 0, j == 0) {
                (true, true) => {
                    f[1] = f[3];
                    f[2] = f[4];
                    f[5] = f[7] + rho * (ux + uy) / 6.0;
                    f[6] = 0.5
                        * (rho * (1.0 - ux - 2.0 / 3.0 * uy) - f[0] - 2.0 * (f[3] + f[4] + f[7]));
                    f[8] = 0.5
                        * (rho * (1.0 - 2.0 / 3.0 * ux - uy) - f[0] - 2.0 * (f[3] + f[4] + f[7]));
                }
                (true, false) => {
                    f[1] = f[3];
                    f[4] = f[2];
                    f[5] = 0.5
                        * (rho * (1.0 - 2.0 / 3.0 * ux + uy) - f[0] - 2.0 * (f[2] + f[3] + f[6]));
                    f[7] = 0.5
                        * (rho * (1.0 - ux + 2.0 / 3.0 * uy) - f[0] - 2.0 * (f[2] + f[3] + f[6]));
                    f[8] = f[6] + rho * (ux - uy) / 6.0;
                }
                (false, true) => {
                    f[2] = f[4];
                    f[3] = f[1];
                    f[5] = 0.5
                        * (rho * (1.0 + ux - 2.0 / 3.0 * uy) - f[0] - 2.0 * (f[1] + f[4] + f[8]));
                    f[6] = f[8] - rho * (ux - uy) / 6.0;
                    f[7] = 0.5
                        * (rho * (1.0 + 2.0 / 3.0 * ux - uy) - f[0] - 2.0 * (f[1] + f[4] + f[8]));
                }
                (false, false) => {
                    f[3] = f[1];
                    f[4] = f[2];
                    f[6] = 0.5
                        * (rho * (1.0 + 2.0 / 3.0 * ux + uy) - f[0] - 2.0 * (f[1] + f[2] + f[5]));
                    f[7] = f[5] - rho * (ux + uy) / 6.0;
                    f[8] = 0.5
                        * (rho * (1.0 + ux + 2.0 / 3.0 * uy) - f[0] - 2.0 * (f[1] + f[2] + f[5]));
                }
            }
        } else if i == 0 {
            let rho = self.inlet_density;
            let ux = 1.0 - (f[0] + f[2] + f[4] + 2.0 * (f[3] + f[6] + f[7])) / rho;
            let ru = rho * ux;
            f[1] = f[3] + 2.0 / 3.0 * ru;
            f[5] = f[7] - 0.5 * (f[2] - f[4]) + ru / 6.0;
            f[8] = f[6] + 0.5 * (f[2] - f[4]) + ru / 6.0;
        } else if i == nx - 1 {
            let rho = 1.0;
            let ux = -1.0 + (f[0] + f[2] + f[4] + 2.0 * (f[1] + f[5] + f[8])) / rho;
            let ru = rho * ux;
            f[3] = f[1] - 2.0 / 3.0 * ru;
            f[7] = f[5] + 0.5 * (f[2] - f[4]) - ru / 6.0;
            f[6] = f[8] - 0.5 * (f[2] - f[4]) - ru / 6.0;
        } else if j == 0 {
            f[2] = f[4];
            f[5] = f[7] - 0.5 * (f[1] - f[3]);
            f[6] = f[8] + 0.5 * (f[1] - f[3]);
        } else {
            f[4] = f[2];
            f[7] = f[5] + 0.5 * (f[1] - f[3]);
            f[8] = f[6] - 0.5 * (f[1] - f[3]);
        }
        for (d, v) in f.iter().enumerate() {
            self.f[d * st + 1 + k] = *v;
        }
    }
}
