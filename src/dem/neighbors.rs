//! Neighbour search: a cell list (cells of side 2 r_max + skin, grains sorted into cells by
//! a counting sort) gives every pair closer than the sum of radii plus the skin, in linear
//! time. The list is rebuilt only when some grain has moved more than skin/2 since the last
//! build, so no pair can come into contact unseen in between. Output is sorted by pair key,
//! which makes the contact list (and everything summed over it) independent of the thread
//! count.

use super::grains::Grains;
use super::walls::Wall;

/// Key of a grain–grain pair (ids, smaller first) or of a grain–wall pair.
pub fn pair_key(id_a: u32, id_b: u32) -> u64 {
    let (lo, hi) = if id_a < id_b {
        (id_a, id_b)
    } else {
        (id_b, id_a)
    };
    ((lo as u64) << 32) | hi as u64
}

/// Key of a grain–wall pair: the wall takes an id counted down from u32::MAX.
pub fn wall_key(id: u32, wall: usize) -> u64 {
    ((id as u64) << 32) | (u32::MAX - wall as u32) as u64
}

/// A candidate pair: indices into the grains (b is a wall index when `wall`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Candidate {
    pub key: u64,
    pub a: u32,
    pub b: u32,
    pub wall: bool,
}

/// All pairs within `skin` of touching, sorted by key.
pub fn candidates(grains: &Grains, walls: &[Wall], skin: f64) -> Vec<Candidate> {
    let n = grains.len();
    let mut out = Vec::new();
    if n == 0 {
        return out;
    }
    let mut cell = 2.0 * grains.max_radius() + skin;
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in &grains.pos {
        for a in 0..2 {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
        }
    }
    // Keep the grid to a few cells per grain even for a sparse cloud.
    let span = ((hi[0] - lo[0]) * (hi[1] - lo[1])).max(0.0);
    cell = cell.max((span / (4.0 * n as f64)).sqrt());
    let dims = [
        (((hi[0] - lo[0]) / cell) as usize + 1).min(1 << 15),
        (((hi[1] - lo[1]) / cell) as usize + 1).min(1 << 15),
    ];
    let cell_of = |p: [f64; 2]| {
        let cx = (((p[0] - lo[0]) / cell) as usize).min(dims[0] - 1);
        let cy = (((p[1] - lo[1]) / cell) as usize).min(dims[1] - 1);
        (cx, cy)
    };
    // Counting sort of grain indices by cell.
    let ncell = dims[0] * dims[1];
    let mut start = vec![0u32; ncell + 1];
    let cells: Vec<usize> = grains
        .pos
        .iter()
        .map(|&p| {
            let (cx, cy) = cell_of(p);
            cy * dims[0] + cx
        })
        .collect();
    for &c in &cells {
        start[c + 1] += 1;
    }
    for c in 0..ncell {
        start[c + 1] += start[c];
    }
    let mut fill = start.clone();
    let mut sorted = vec![0u32; n];
    for (i, &c) in cells.iter().enumerate() {
        sorted[fill[c] as usize] = i as u32;
        fill[c] += 1;
    }
    for i in 0..n {
        let (cx, cy) = cell_of(grains.pos[i]);
        let (pi, ri, idi) = (grains.pos[i], grains.radius[i], grains.id[i]);
        for ny in cy.saturating_sub(1)..=(cy + 1).min(dims[1] - 1) {
            for nx in cx.saturating_sub(1)..=(cx + 1).min(dims[0] - 1) {
                let c = ny * dims[0] + nx;
                for &j in &sorted[start[c] as usize..start[c + 1] as usize] {
                    let j = j as usize;
                    if grains.id[j] <= idi {
                        continue;
                    }
                    let (dx, dy) = (grains.pos[j][0] - pi[0], grains.pos[j][1] - pi[1]);
                    let reach = ri + grains.radius[j] + skin;
                    if dx * dx + dy * dy < reach * reach {
                        out.push(Candidate {
                            key: pair_key(idi, grains.id[j]),
                            a: i as u32,
                            b: j as u32,
                            wall: false,
                        });
                    }
                }
            }
        }
        for (w, wall) in walls.iter().enumerate() {
            if wall.distance(pi) < ri + skin {
                out.push(Candidate {
                    key: wall_key(idi, w),
                    a: i as u32,
                    b: w as u32,
                    wall: true,
                });
            }
        }
    }
    out.sort_unstable_by_key(|c| c.key);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The cell list finds exactly the pairs a brute-force search finds.
    #[test]
    fn cell_list_matches_brute_force() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut g = Grains::new();
        for _ in 0..400 {
            let r = rng.random_range(0.5..1.0);
            g.push(
                [rng.random_range(0.0..40.0), rng.random_range(0.0..30.0)],
                r,
                1.0,
                false,
            );
        }
        g.remove(17);
        g.remove(3);
        let walls = [
            Wall::new([0.0, 0.0], [0.0, 1.0]),
            Wall::new([40.0, 0.0], [-1.0, 0.0]),
        ];
        let skin = 0.3;
        let fast = candidates(&g, &walls, skin);
        let mut brute = Vec::new();
        for i in 0..g.len() {
            for j in 0..g.len() {
                if g.id[j] > g.id[i] {
                    let d = ((g.pos[i][0] - g.pos[j][0]).powi(2)
                        + (g.pos[i][1] - g.pos[j][1]).powi(2))
                    .sqrt();
                    if d < g.radius[i] + g.radius[j] + skin {
                        brute.push(pair_key(g.id[i], g.id[j]));
                    }
                }
            }
            for (w, wall) in walls.iter().enumerate() {
                if wall.distance(g.pos[i]) < g.radius[i] + skin {
                    brute.push(wall_key(g.id[i], w));
                }
            }
        }
        brute.sort_unstable();
        assert_eq!(fast.iter().map(|c| c.key).collect::<Vec<_>>(), brute);
        assert!(brute.len() > 100);
    }
}
