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

use crate::lbm::lattice::{C, OPP, W};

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
    /// Populations, direction-major: f[d·n + node].
    f: Vec<f64>,
    /// Post-collision populations of the step.
    post: Vec<f64>,
    rho: Vec<f64>,
    vel: Vec<[f64; 2]>,
    solid: Vec<bool>,
    owner: Vec<Owner>,
    fluid_boundary: Vec<bool>,
    links: Vec<Link>,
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
        let mut f = vec![0.0; 9 * n];
        for d in 0..9 {
            f[d * n..(d + 1) * n].fill(W[d]);
        }
        ShellLattice {
            nx,
            ny,
            omega: 1.0 / tau,
            rules,
            wall_rows,
            f,
            post: vec![0.0; 9 * n],
            rho: vec![1.0; n],
            vel: vec![[0.0; 2]; n],
            solid: vec![false; n],
            owner: vec![Owner::None; n],
            fluid_boundary: vec![false; n],
            links: Vec::new(),
            forces: Vec::new(),
            torques: Vec::new(),
            wall_force: [0.0; 2],
            inlet_density: 1.0,
            steps: 0,
        }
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
        let k = j * self.nx + i;
        (self.rho[k], self.vel[k])
    }

    /// Whether node (i, j) was solid (wall or shell) in the last step.
    pub fn is_solid(&self, i: usize, j: usize) -> bool {
        self.solid[j * self.nx + i]
    }

    /// Flow rate through column i, Σ_j u_x (lattice units, h²/Δt per unit depth), from the
    /// velocities of the last step's collision (the engine's saved `Vx` field), solid nodes
    /// included as the engine saves them.
    pub fn column_flow_rate(&self, i: usize) -> f64 {
        (0..self.ny).map(|j| self.vel[j * self.nx + i][0]).sum()
    }

    /// Largest |u| over the fluid nodes outside the discs in the last step (lattice units).
    pub fn max_fluid_speed(&self) -> f64 {
        (0..self.nx * self.ny)
            .filter(|&k| self.owner[k] == Owner::None)
            .map(|k| self.vel[k][0].hypot(self.vel[k][1]))
            .fold(0.0, f64::max)
    }

    /// Total mass Σρ of the last step's collision (the engine's `RhoTot`).
    pub fn total_mass(&self) -> f64 {
        self.rho.iter().sum()
    }

    /// The solid map of the present step: walls, then each disc's nodes within its radius,
    /// then the shells (a disc's interior returns to the fluid).
    fn map(&mut self, discs: &[ShellDisc]) {
        let (nx, ny) = (self.nx, self.ny);
        for j in 0..ny {
            let wall = (j as f64) >= self.wall_rows[1] || (j as f64) <= self.wall_rows[0];
            for i in 0..nx {
                let k = j * nx + i;
                self.solid[k] = wall;
                self.owner[k] = if wall { Owner::Wall } else { Owner::None };
                self.fluid_boundary[k] = false;
            }
        }
        // The engine marks wall nodes as boundary nodes from the start: they stay solid.
        let mut shell: Vec<bool> = self.solid.clone();
        for (id, d) in discs.iter().enumerate() {
            let r = d.radius;
            // The engine's box: from (int)(x − r − 1) to (int)(x + r + 1), truncated.
            let (i0, i1) = (
                (d.centre[0] - r - 1.0) as i64,
                (d.centre[0] + r + 1.0) as i64,
            );
            let (j0, j1) = (
                (d.centre[1] - r - 1.0) as i64,
                (d.centre[1] + r + 1.0) as i64,
            );
            for jj in j0.max(0)..=j1.min(ny as i64 - 1) {
                for ii in i0.max(0)..=i1.min(nx as i64 - 1) {
                    let (dx, dy) = (ii as f64 - d.centre[0], jj as f64 - d.centre[1]);
                    if (dx * dx + dy * dy).sqrt() < r {
                        let k = jj as usize * nx + ii as usize;
                        self.solid[k] = true;
                        self.owner[k] = Owner::Disc(id as u32);
                    }
                }
            }
        }
        self.links.clear();
        for j in 0..ny {
            for i in 0..nx {
                let k = j * nx + i;
                if !self.solid[k] {
                    continue;
                }
                for n in 1..9 {
                    let (ii, jj) = (i as i64 + C[n][0] as i64, j as i64 + C[n][1] as i64);
                    if ii < 0 || jj < 0 || ii >= nx as i64 || jj >= ny as i64 {
                        continue;
                    }
                    let k2 = jj as usize * nx + ii as usize;
                    if self.solid[k2] {
                        continue;
                    }
                    shell[k] = true;
                    self.fluid_boundary[k2] = true;
                    let sigma = OPP[n];
                    let (arm, velocity) = match self.owner[k] {
                        Owner::Disc(id) => {
                            let d = &discs[id as usize];
                            // Midpoint: the solid node less half of e_σ, from the centre.
                            let arm = [
                                i as f64 - 0.5 * C[sigma][0] as f64 - d.centre[0],
                                j as f64 - 0.5 * C[sigma][1] as f64 - d.centre[1],
                            ];
                            let v = [
                                d.velocity[0] - d.omega * arm[1],
                                d.velocity[1] + d.omega * arm[0],
                            ];
                            (arm, v)
                        }
                        _ => ([0.0; 2], [0.0; 2]),
                    };
                    self.links.push(Link {
                        fluid: k2 as u32,
                        solid: k as u32,
                        sigma: sigma as u8,
                        owner: self.owner[k],
                        arm,
                        velocity,
                    });
                }
            }
        }
        for (s, sh) in self.solid.iter_mut().zip(&shell) {
            *s &= *sh;
        }
    }

    /// One step of the engine with the discs where they are now (their nodes remapped
    /// first, as the engine does at every LB step).
    pub fn step(&mut self, discs: &[ShellDisc]) {
        self.map(discs);
        let (nx, ny) = (self.nx, self.ny);
        let n = nx * ny;
        self.forces.clear();
        self.forces.resize(discs.len(), [0.0; 2]);
        self.torques.clear();
        self.torques.resize(discs.len(), 0.0);
        self.wall_force = [0.0; 2];
        // Node pass: the open columns' unknowns (Zou–He), ρ and u, the collision. Serial
        // in node order, as the engine runs on one thread: a left corner reads the density
        // of its right neighbour from the last step, a right corner that of its left
        // neighbour from this one.
        let mut crowded = vec![0u8; n];
        for k in 0..n {
            let (i, j) = (k % nx, k / nx);
            if i == 0 || i == nx - 1 || j == 0 || j == ny - 1 {
                self.open_boundary(k, i, j);
            }
            let mut fk = [0.0; 9];
            for (d, v) in fk.iter_mut().enumerate() {
                *v = self.f[d * n + k];
            }
            let rho: f64 = fk.iter().sum();
            let mut u = [0.0; 2];
            for d in 0..9 {
                u[0] += C[d][0] as f64 * fk[d];
                u[1] += C[d][1] as f64 * fk[d];
            }
            u = [u[0] / rho, u[1] / rho];
            self.rho[k] = rho;
            self.vel[k] = u;
            let usq = 1.5 * (u[0] * u[0] + u[1] * u[1]);
            for d in 0..9 {
                let cu = 3.0 * (C[d][0] as f64 * u[0] + C[d][1] as f64 * u[1]);
                let feq = rho * W[d] * (1.0 + cu + 0.5 * cu * cu - usq);
                self.post[d * n + k] = fk[d] - self.omega * (fk[d] - feq);
            }
            if self.fluid_boundary[k] {
                let open = (1..9)
                    .filter(|&d| {
                        let (ii, jj) = (i as i64 + C[d][0] as i64, j as i64 + C[d][1] as i64);
                        ii >= 0
                            && jj >= 0
                            && ii < nx as i64
                            && jj < ny as i64
                            && !self.solid[jj as usize * nx + ii as usize]
                    })
                    .count();
                crowded[k] = (8 - open) as u8;
            }
        }
        // Streaming along every link (push): a population whose source lies outside keeps
        // its last value (the engine's), the open columns overwrite their unknowns next step.
        self.f[..n].copy_from_slice(&self.post[..n]);
        for d in 1..9 {
            let (cx, cy) = (C[d][0] as i64, C[d][1] as i64);
            for j in 0..ny {
                let jj = j as i64 + cy;
                if jj < 0 || jj >= ny as i64 {
                    continue;
                }
                for i in 0..nx {
                    let ii = i as i64 + cx;
                    if ii < 0 || ii >= nx as i64 {
                        continue;
                    }
                    let (src, dst) = (j * nx + i, jj as usize * nx + ii as usize);
                    self.f[d * n + dst] = self.post[d * n + src];
                }
            }
        }
        // Boundary links: momentum exchange, then the bounce-back with Ladd's term.
        for l in &self.links {
            let (kf, ks, s) = (l.fluid as usize, l.solid as usize, l.sigma as usize);
            let rho_b = if self.rules.shell_density {
                self.rho[ks]
            } else {
                1.0
            };
            let e = [C[s][0] as f64, C[s][1] as f64];
            let mut ct = 3.0 * W[s] * rho_b * (e[0] * l.velocity[0] + e[1] * l.velocity[1]);
            let rest = if self.rules.absolute_pressure {
                0.0
            } else {
                W[s]
            };
            let q = self.post[s * n + kf] - rest - ct;
            let force = [e[0] * q, e[1] * q];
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
            if self.rules.crowded_switch_off && crowded[kf] >= 5 {
                ct = 0.0;
            }
            self.f[OPP[s] * n + kf] = self.post[s * n + kf] - 2.0 * ct;
            self.f[s * n + ks] = self.post[OPP[s] * n + ks] + 2.0 * ct;
        }
        self.steps += 1;
    }

    /// The engine's `MixteBC` on an edge node: Zou–He pressure at the inlet (i = 0) and
    /// outlet (i = nx − 1) columns, zero velocity on the bottom and top rows (wall nodes),
    /// the corners at the density of their row neighbour.
    fn open_boundary(&mut self, k: usize, i: usize, j: usize) {
        let n = self.nx * self.ny;
        let mut f = [0.0; 9];
        for (d, v) in f.iter_mut().enumerate() {
            *v = self.f[d * n + k];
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
            self.f[d * n + k] = *v;
        }
    }
}
