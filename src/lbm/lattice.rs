//! Velocity sets. D2Q9 (Qian, d'Humières & Lallemand 1992): nine discrete velocities
//! c_i, weights w_i, lattice sound speed c_s² = 1/3 (lattice units, h = Δt = 1).
//!
//! The kernels of this crate are written for D2Q9; a D3Q19 set would be a second set of
//! these tables and kernels.

/// Discrete velocities of D2Q9. Order: rest, E, N, W, S, NE, NW, SW, SE.
pub const C: [[i32; 2]; 9] = [
    [0, 0],
    [1, 0],
    [0, 1],
    [-1, 0],
    [0, -1],
    [1, 1],
    [-1, 1],
    [-1, -1],
    [1, -1],
];

/// Weights of D2Q9: 4/9 (rest), 1/9 (axes), 1/36 (diagonals).
pub const W: [f64; 9] = [
    4.0 / 9.0,
    1.0 / 9.0,
    1.0 / 9.0,
    1.0 / 9.0,
    1.0 / 9.0,
    1.0 / 36.0,
    1.0 / 36.0,
    1.0 / 36.0,
    1.0 / 36.0,
];

/// Opposite directions of D2Q9.
pub const OPP: [usize; 9] = [0, 3, 4, 1, 2, 7, 8, 5, 6];

/// Lattice sound speed squared.
pub const CS2: f64 = 1.0 / 3.0;

/// 1/c_s = √3 in lattice units.
pub fn inverse_sound_speed() -> f64 {
    (1.0 / CS2).sqrt()
}

/// The Mach number |u|/c_s of a lattice speed.
pub fn mach(speed: f64) -> f64 {
    speed * inverse_sound_speed()
}

#[cfg(test)]
mod tests {
    //! Lattice invariants (isotropy conditions of the velocity set, e.g. Krüger et al.,
    //! *The Lattice Boltzmann Method*, 2017, §3.4.7): Σw = 1, Σw c = 0, Σw c c = c_s² I,
    //! Σ w c c c = 0, Σ w cα cβ cγ cδ = c_s⁴ (δαβ δγδ + δαγ δβδ + δαδ δβγ).
    use super::*;
    use approx::assert_abs_diff_eq;

    #[test]
    fn weights_sum_to_one() {
        let s: f64 = W.iter().sum();
        assert_abs_diff_eq!(s, 1.0, epsilon = 1e-15);
    }

    #[test]
    fn first_and_third_moments_vanish() {
        for a in 0..2 {
            let m1: f64 = (0..9).map(|i| W[i] * C[i][a] as f64).sum();
            assert_abs_diff_eq!(m1, 0.0, epsilon = 1e-15);
            for b in 0..2 {
                for g in 0..2 {
                    let m3: f64 = (0..9)
                        .map(|i| W[i] * (C[i][a] * C[i][b] * C[i][g]) as f64)
                        .sum();
                    assert_abs_diff_eq!(m3, 0.0, epsilon = 1e-15);
                }
            }
        }
    }

    #[test]
    fn second_moment_is_cs2_identity() {
        for a in 0..2 {
            for b in 0..2 {
                let m2: f64 = (0..9).map(|i| W[i] * (C[i][a] * C[i][b]) as f64).sum();
                let expected = if a == b { CS2 } else { 0.0 };
                assert_abs_diff_eq!(m2, expected, epsilon = 1e-15);
            }
        }
    }

    #[test]
    fn fourth_moment_is_isotropic() {
        let d = |a: usize, b: usize| if a == b { 1.0 } else { 0.0 };
        for a in 0..2 {
            for b in 0..2 {
                for g in 0..2 {
                    for e in 0..2 {
                        let m4: f64 = (0..9)
                            .map(|i| W[i] * (C[i][a] * C[i][b] * C[i][g] * C[i][e]) as f64)
                            .sum();
                        let iso =
                            CS2 * CS2 * (d(a, b) * d(g, e) + d(a, g) * d(b, e) + d(a, e) * d(b, g));
                        assert_abs_diff_eq!(m4, iso, epsilon = 1e-15);
                    }
                }
            }
        }
    }

    #[test]
    fn opposite_is_an_involution_and_negates_velocity() {
        for i in 0..9 {
            assert_eq!(OPP[OPP[i]], i);
            assert_eq!(C[OPP[i]][0], -C[i][0]);
            assert_eq!(C[OPP[i]][1], -C[i][1]);
            assert_eq!(W[OPP[i]], W[i]);
        }
    }
}
