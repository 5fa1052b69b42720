//! The fast kernel: the same step as the reference kernel (tested equal), organised for
//! speed.
//!
//! * The map is edited where it changes (`map.rs`): only around the discs whose set of
//!   nodes changed.
//! * Row by row, the populations are collided into a row buffer (the edge nodes' Zou–He
//!   first), and the buffer is streamed into the second lattice by shifted row copies (the
//!   push streaming of the engine's link loop). A population whose source lies outside
//!   keeps its value, as in the engine.
//! * The boundary links then read the streamed values: the fluid node's f*(σ) arrived at
//!   the shell node, the shell node's f*(σ̄) at the fluid node; they are exchanged with
//!   Ladd's term, which is the engine's bounce-back.

use super::{Link, ShellLattice};
use crate::lbm::lattice::{C, OPP, W};

/// BGK collision of one node's populations (the engine's formula term by term): returns
/// ρ, u_x, u_y and writes the post-collision populations into `out`.
#[inline(always)]
fn collide(f: &[f64; 9], omega: f64, out: &mut [f64; 9]) -> (f64, f64, f64) {
    let rho = f[0] + f[1] + f[2] + f[3] + f[4] + f[5] + f[6] + f[7] + f[8];
    let mx = f[1] - f[3] + f[5] - f[6] - f[7] + f[8];
    let my = f[2] - f[4] + f[5] + f[6] - f[7] - f[8];
    let (ux, uy) = (mx / rho, my / rho);
    let usq = 1.5 * (ux * ux + uy * uy);
    for d in 0..9 {
        let cu = 3.0 * (C[d][0] as f64 * ux + C[d][1] as f64 * uy);
        let feq = rho * W[d] * (1.0 + cu + 0.5 * cu * cu - usq);
        out[d] = f[d] - omega * (f[d] - feq);
    }
    (rho, ux, uy)
}

/// `collide` over a row of nodes: the same arithmetic term by term, written out per
/// direction so that the loop vectorises (c·u of each direction is exact either way).
fn collide_slices(f: [&[f64]; 9], o: [&mut [f64]; 9], omega: f64) {
    let n = f[0].len();
    let [f0, f1, f2, f3, f4, f5, f6, f7, f8] = f.map(|s| &s[..n]);
    let [o0, o1, o2, o3, o4, o5, o6, o7, o8] = o;
    let (o0, o1, o2, o3, o4) = (
        &mut o0[..n],
        &mut o1[..n],
        &mut o2[..n],
        &mut o3[..n],
        &mut o4[..n],
    );
    let (o5, o6, o7, o8) = (&mut o5[..n], &mut o6[..n], &mut o7[..n], &mut o8[..n]);
    let w = W;
    for i in 0..n {
        let p = [
            f0[i], f1[i], f2[i], f3[i], f4[i], f5[i], f6[i], f7[i], f8[i],
        ];
        let r = p[0] + p[1] + p[2] + p[3] + p[4] + p[5] + p[6] + p[7] + p[8];
        let mx = p[1] - p[3] + p[5] - p[6] - p[7] + p[8];
        let my = p[2] - p[4] + p[5] + p[6] - p[7] - p[8];
        let (vx, vy) = (mx / r, my / r);
        let usq = 1.5 * (vx * vx + vy * vy);
        let relax = |fd: f64, wd: f64, cu: f64| {
            let feq = r * wd * (1.0 + cu + 0.5 * cu * cu - usq);
            fd - omega * (fd - feq)
        };
        o0[i] = relax(p[0], w[0], 0.0);
        o1[i] = relax(p[1], w[1], 3.0 * vx);
        o2[i] = relax(p[2], w[2], 3.0 * vy);
        o3[i] = relax(p[3], w[3], 3.0 * -vx);
        o4[i] = relax(p[4], w[4], 3.0 * -vy);
        o5[i] = relax(p[5], w[5], 3.0 * (vx + vy));
        o6[i] = relax(p[6], w[6], 3.0 * (-vx + vy));
        o7[i] = relax(p[7], w[7], 3.0 * (-vx - vy));
        o8[i] = relax(p[8], w[8], 3.0 * (vx - vy));
    }
}

impl ShellLattice {
    /// ρ of node k from the populations the present step collides (`f` before the swap).
    fn density_now(&self, k: usize) -> f64 {
        let st = self.stride;
        let p: [f64; 9] = std::array::from_fn(|d| self.f[d * st + 1 + k]);
        p[0] + p[1] + p[2] + p[3] + p[4] + p[5] + p[6] + p[7] + p[8]
    }

    /// Collides row j and streams it into the second lattice (the edge nodes' Zou–He
    /// first, in node order).
    #[inline(never)]
    fn collide_stream_row(&mut self, j: usize) {
        let (nx, ny) = (self.nx, self.ny);
        let st = self.stride;
        let base = j * nx;
        let omega = self.omega;
        if j == 0 || j == ny - 1 {
            // Wall rows: the corners read their row neighbour's density, so node by node,
            // and the rows beyond the lattice are skipped.
            for i in 0..nx {
                let k = base + i;
                self.open_boundary(k, i, j);
                let f: [f64; 9] = std::array::from_fn(|d| self.f[d * st + 1 + k]);
                let mut out = [0.0; 9];
                let (rho, ux, uy) = collide(&f, omega, &mut out);
                (self.rho[k], self.ux[k], self.uy[k]) = (rho, ux, uy);
                for (d, v) in out.iter().enumerate() {
                    let (ii, jj) = (i as i64 + C[d][0] as i64, j as i64 + C[d][1] as i64);
                    if ii >= 0 && jj >= 0 && ii < nx as i64 && jj < ny as i64 {
                        self.post[d * st + 1 + jj as usize * nx + ii as usize] = *v;
                    }
                }
            }
            return;
        }
        self.open_boundary(base, 0, j);
        self.open_boundary(base + nx - 1, nx - 1, j);
        let f: [&[f64]; 9] =
            std::array::from_fn(|d| &self.f[d * st + 1 + base..d * st + 1 + base + nx]);
        // Direction d of node i goes to node i + c_x of row j + c_y: a row slice shifted by
        // c_x. The values that leave the row through its ends land on the neighbouring row's
        // end node in a direction coming from outside (overwritten by `keep` afterwards), or
        // on the padding at the ends of the array.
        let mut blocks = self.post.chunks_exact_mut(st);
        let out: [&mut [f64]; 9] = std::array::from_fn(|d| {
            let block = blocks.next().expect("nine directions");
            let start =
                (1 + (base as i64) + (C[d][1] as i64) * nx as i64 + C[d][0] as i64) as usize;
            &mut block[start..start + nx]
        });
        // ρ and u of these rows are not stored: `macroscopic` computes them from the
        // lattice when asked (the links need ρ at the shell nodes only).
        collide_slices(f, out, omega);
    }

    /// The fast step on the map of [`Self::map`].
    pub(super) fn step_fast(&mut self, n_discs: usize) {
        let (nx, ny) = (self.nx, self.ny);
        self.forces.clear();
        self.forces.resize(n_discs, [0.0; 2]);
        self.torques.clear();
        self.torques.resize(n_discs, 0.0);
        self.wall_force = [0.0; 2];
        // The links of fluid row j − 1 once row j is streamed: the populations they exchange
        // (from rows j − 2 … j) have all arrived, and are still in cache.
        let rows = std::mem::take(&mut self.row_links);
        for j in 0..ny {
            self.collide_stream_row(j);
            if j > 0 {
                self.bounce(&rows[j - 1]);
            }
        }
        self.bounce(&rows[ny - 1]);
        self.row_links = rows;
        // Populations from outside keep their values (after this step's Zou–He; no link
        // reads or writes them: their sources lie outside).
        let st = self.stride;
        let keep = |post: &mut [f64], f: &[f64], d: usize, k: usize| {
            post[d * st + 1 + k] = f[d * st + 1 + k]
        };
        for j in 0..ny {
            for d in [1, 5, 8] {
                keep(&mut self.post, &self.f, d, j * nx);
            }
            for d in [3, 6, 7] {
                keep(&mut self.post, &self.f, d, j * nx + nx - 1);
            }
        }
        for i in 0..nx {
            for d in [2, 5, 6] {
                keep(&mut self.post, &self.f, d, i);
            }
            for d in [4, 7, 8] {
                keep(&mut self.post, &self.f, d, (ny - 1) * nx + i);
            }
        }
        std::mem::swap(&mut self.f, &mut self.post);
    }

    /// Momentum exchange and bounce-back of `links` on the streamed populations.
    fn bounce(&mut self, links: &[Link]) {
        let st = self.stride;
        for l in links {
            let (kf, ks, s) = (l.fluid as usize, l.solid as usize, l.sigma as usize);
            let x = self.rules.exchange(
                l,
                self.post[s * st + 1 + ks],
                self.post[OPP[s] * st + 1 + kf],
                || self.density_now(ks),
                || self.crowded[kf],
            );
            self.book(l, x.force);
            self.post[OPP[s] * st + 1 + kf] = x.to_fluid;
            self.post[s * st + 1 + ks] = x.to_shell;
        }
    }
}
