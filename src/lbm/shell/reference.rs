//! The plain kernel: the engine's loops as its source has them (every node collided, every
//! link streamed, the whole map rebuilt each step), against which the fast kernel is tested.

use super::{Link, Owner, ShellDisc, ShellLattice};
use crate::lbm::lattice::{C, OPP, W};

impl ShellLattice {
    /// The solid map of the present step: walls, then each disc's nodes within its radius,
    /// then the shells (a disc's interior returns to the fluid).
    pub(super) fn map_reference(&mut self, discs: &[ShellDisc]) {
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
            let (is, js) = d.node_box(nx, ny);
            for jj in js {
                for ii in is.clone() {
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
                    self.links
                        .push(Link::new(k2, k, (i, j), OPP[n], self.owner[k], discs));
                }
            }
        }
        for (s, sh) in self.solid.iter_mut().zip(&shell) {
            *s &= *sh;
        }
    }

    /// The engine's node loop and link loop, plainly, on the map of `map_reference`.
    pub(super) fn step_reference(&mut self, n_discs: usize) {
        let (nx, ny) = (self.nx, self.ny);
        let n = nx * ny;
        let st = self.stride;
        self.forces.clear();
        self.forces.resize(n_discs, [0.0; 2]);
        self.torques.clear();
        self.torques.resize(n_discs, 0.0);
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
                *v = self.f[d * st + 1 + k];
            }
            let rho: f64 = fk.iter().sum();
            let mut u = [0.0; 2];
            for d in 0..9 {
                u[0] += C[d][0] as f64 * fk[d];
                u[1] += C[d][1] as f64 * fk[d];
            }
            u = [u[0] / rho, u[1] / rho];
            self.rho[k] = rho;
            self.ux[k] = u[0];
            self.uy[k] = u[1];
            let usq = 1.5 * (u[0] * u[0] + u[1] * u[1]);
            for d in 0..9 {
                let cu = 3.0 * (C[d][0] as f64 * u[0] + C[d][1] as f64 * u[1]);
                let feq = rho * W[d] * (1.0 + cu + 0.5 * cu * cu - usq);
                self.post[d * st + 1 + k] = fk[d] - self.omega * (fk[d] - feq);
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
        self.f[1..n + 1].copy_from_slice(&self.post[1..n + 1]);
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
                    self.f[d * st + 1 + dst] = self.post[d * st + 1 + src];
                }
            }
        }
        // Boundary links: momentum exchange, then the bounce-back with Ladd's term.
        let links = std::mem::take(&mut self.links);
        for l in &links {
            let (kf, ks, s) = (l.fluid as usize, l.solid as usize, l.sigma as usize);
            let x = self.rules.exchange(
                l,
                self.post[s * st + 1 + kf],
                self.post[OPP[s] * st + 1 + ks],
                || self.rho[ks],
                || crowded[kf] >= 5,
            );
            self.book(l, x.force);
            self.f[OPP[s] * st + 1 + kf] = x.to_fluid;
            self.f[s * st + 1 + ks] = x.to_shell;
        }
        self.links = links;
    }
}
