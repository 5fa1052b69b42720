//! Dense-assembly generator: a jammed, isotropic packing of disks in a rectangle, with
//! diameters uniformly distributed between d_min and d_max = ratio·d_min around a given
//! mean, seeded and reproducible.
//!
//! Method (radius growth under pressure control, in the spirit of Lubachevsky–Stillinger
//! with soft contacts): grains are placed at random at a low solid fraction in a box with
//! four walls, then all radii grow together while frictionless DEM with Cundall local
//! damping relaxes the overlaps; the growth rate is slaved to the mean overlap, so the
//! packing settles where the mean overlap equals a small target (jamming). The number of
//! grains is chosen from a guess of the jamming solid fraction and corrected once if the
//! radius scale at jamming is off by more than 2 %. Frictionless growth gives the densest
//! random packings (2D: φ ≈ 0.82–0.84, mean coordination ≈ 4 without rattlers).
//!
//! The result is saved to and loaded from CSV (`id,x_m,y_m,r_m`) by `io::assembly`.

use rand::{Rng, SeedableRng};

use super::contact::ContactLaw;
use super::grains::Grains;
use super::system::Dem;
use super::walls::Wall;

/// What to generate (SI units).
#[derive(Clone, Debug, PartialEq)]
pub struct PackingSpec {
    /// Box width (x) and height (y), m.
    pub width: f64,
    pub height: f64,
    /// Mean diameter, m.
    pub d_mean: f64,
    /// d_max / d_min (≥ 1).
    pub size_ratio: f64,
    pub seed: u64,
}

/// Statistics of a packing.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct PackingStats {
    pub grains: usize,
    pub solid_fraction: f64,
    /// Mean number of grain–grain contacts per grain, 2 N_c / N (contacts: overlap or gap
    /// below 1e-3 d_mean).
    pub coordination: f64,
    /// The same without rattlers (grains with fewer than 2 contacts, walls included).
    pub coordination_without_rattlers: f64,
    pub rattlers: usize,
    /// Mean and largest overlap over contacts, in units of d_mean.
    pub mean_overlap: f64,
    pub max_overlap: f64,
    pub mean_diameter_m: f64,
    pub seconds: f64,
}

/// A packing: grain centres and radii in the box [0, width] × [0, height].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Packing {
    pub width: f64,
    pub height: f64,
    pub pos: Vec<[f64; 2]>,
    pub radius: Vec<f64>,
}

const OVERLAP_TARGET: f64 = 1e-4;
const CONTACT_GAP: f64 = 1e-3;

/// Generates a dense packing.
pub fn generate(spec: &PackingSpec) -> anyhow::Result<(Packing, PackingStats)> {
    let start = std::time::Instant::now();
    anyhow::ensure!(
        spec.size_ratio >= 1.0,
        "size ratio d_max/d_min = {} must be ≥ 1",
        spec.size_ratio
    );
    anyhow::ensure!(
        spec.width > 2.0 * spec.d_mean && spec.height > 2.0 * spec.d_mean,
        "the box must be at least two mean diameters across"
    );
    let mut phi_guess = 0.835;
    let mut last = None;
    for _ in 0..3 {
        let (packing, scale) = grow(spec, phi_guess)?;
        let done = (scale - 1.0).abs() < 0.02;
        // The jammed solid fraction is φ_guess · scale²: aim there next time.
        phi_guess *= scale * scale;
        last = Some(packing);
        if done {
            break;
        }
    }
    let packing = last.expect("at least one pass");
    let mut stats = packing.stats(spec.d_mean);
    stats.seconds = start.elapsed().as_secs_f64();
    Ok((packing, stats))
}

/// One growth run; returns the packing and the radius scale at which it jammed. A signal
/// (SIGINT, SIGTERM) abandons it.
fn grow(spec: &PackingSpec, phi_guess: f64) -> anyhow::Result<(Packing, f64)> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(spec.seed);
    // Work in units of d_mean: ρ = 1, k_n/d = 1.
    let (w, h) = (spec.width / spec.d_mean, spec.height / spec.d_mean);
    let d_min = 2.0 / (1.0 + spec.size_ratio);
    let d_max = spec.size_ratio * d_min;
    let mut diam = Vec::new();
    let mut area = 0.0;
    while area < phi_guess * w * h {
        let d = if d_max > d_min {
            rng.random_range(d_min..d_max)
        } else {
            1.0
        };
        area += std::f64::consts::PI * d * d / 4.0;
        diam.push(d);
    }
    let mut grains = Grains::new();
    let s0 = 0.4;
    for &d in &diam {
        let r = 0.5 * d;
        let p = [rng.random_range(r..w - r), rng.random_range(r..h - r)];
        let id = grains.push(p, r, 1.0, false);
        grains.radius[id as usize] = s0 * r;
    }
    let walls = vec![
        Wall::new([0.0, 0.0], [1.0, 0.0]),
        Wall::new([w, 0.0], [-1.0, 0.0]),
        Wall::new([0.0, 0.0], [0.0, 1.0]),
        Wall::new([0.0, h], [0.0, -1.0]),
    ];
    let law = ContactLaw {
        kn_per_d: 1.0,
        ks_over_kn: 0.0,
        tan_friction: 0.0,
        cohesion_n_per_d: 0.0,
        cohesion_s_per_d: 0.0,
        damping_ratio: ContactLaw::damping_ratio_for_restitution(0.3),
        bond_rolling_ratio: 0.0,
        bond_rolling_strength: None,
        bond_rolling_eta: None,
        wall_cohesion_per_d: None,
    };
    let mut dem = Dem::new(grains, walls, law);
    dem.local_damping = 0.7;
    // Stiffness grows with the radii; the step is set for the final sizes.
    let dt_final = (0..diam.len())
        .map(|i| (dem.grains.mass[i] / diam[i]).sqrt())
        .fold(f64::INFINITY, f64::min);
    dem.dt = 0.3 * dt_final;
    dem.skin = 0.05;
    let radii0: Vec<f64> = diam.iter().map(|d| 0.5 * d).collect();
    let mut scale = s0;
    let g0 = 5e-3;
    let n = diam.len() as f64;
    // Pressure proxy: Σ relative overlaps per grain; at jamming with z ≈ 4 contacts per
    // grain it is 2 × the mean overlap.
    let target = 2.0 * OVERLAP_TARGET;
    let mut settled = 0;
    for _cycle in 0..40_000 {
        crate::signals::check(|| "while generating the assembly (nothing to resume)".into())?;
        dem.run(10);
        let (mean_ov, contacts) = mean_overlap(&dem);
        let pressure = mean_ov * contacts as f64 / n;
        let ke = dem.grains.kinetic_energy() / n;
        // Fast growth while the grains hardly touch; near jamming the radius change per
        // cycle (which adds as much relative overlap) is half the pressure error.
        let rate = if pressure < 0.02 * target {
            g0
        } else {
            (0.5 * (target - pressure)).clamp(-g0, g0)
        };
        scale *= 1.0 + rate;
        for (r, r0) in dem.grains.radius.iter_mut().zip(&radii0) {
            *r = scale * r0;
        }
        // Settled: pressure on target and kinetic energy below a tenth of the elastic
        // energy per grain at that pressure (~½ k δ² z/2 ≈ 1e-8 in these units).
        if (pressure / target - 1.0).abs() < 0.05 && ke < 1e-9 {
            settled += 1;
            if settled >= 50 {
                break;
            }
        } else {
            settled = 0;
        }
    }
    let g = &dem.grains;
    let packing = Packing {
        width: spec.width,
        height: spec.height,
        pos: g
            .pos
            .iter()
            .map(|p| [p[0] * spec.d_mean, p[1] * spec.d_mean])
            .collect(),
        radius: g.radius.iter().map(|r| r * spec.d_mean).collect(),
    };
    Ok((packing, scale))
}

/// Mean overlap (relative to the pair diameter) over active contacts, and their number.
fn mean_overlap(dem: &Dem) -> (f64, usize) {
    let g = &dem.grains;
    let (mut sum, mut n) = (0.0, 0);
    for p in dem.pairs().iter() {
        if !p.state.active {
            continue;
        }
        let a = p.a as usize;
        let ov = if p.wall {
            (g.radius[a] - dem.walls[p.b as usize].distance(g.pos[a])) / (2.0 * g.radius[a])
        } else {
            let b = p.b as usize;
            let d =
                ((g.pos[b][0] - g.pos[a][0]).powi(2) + (g.pos[b][1] - g.pos[a][1]).powi(2)).sqrt();
            (g.radius[a] + g.radius[b] - d) / (g.radius[a] + g.radius[b])
        };
        sum += ov;
        n += 1;
    }
    (if n > 0 { sum / n as f64 } else { 0.0 }, n)
}

impl Packing {
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// Removes the grains whose centres lie in the horizontal band |y − y_centre| < width/2
    /// (the initial hole of the hole erosion test); returns how many.
    pub fn remove_band(&mut self, y_centre: f64, width: f64) -> usize {
        let before = self.len();
        let keep: Vec<bool> = self
            .pos
            .iter()
            .map(|p| !in_band(p[1], y_centre, width))
            .collect();
        let mut k = keep.iter();
        self.pos.retain(|_| *k.next().unwrap());
        let mut k = keep.iter();
        self.radius.retain(|_| *k.next().unwrap());
        before - self.len()
    }

    /// Packing statistics; lengths relative to `d_mean`.
    pub fn stats(&self, d_mean: f64) -> PackingStats {
        let n = self.len();
        let area: f64 = self
            .radius
            .iter()
            .map(|r| std::f64::consts::PI * r * r)
            .sum();
        let mut contacts = vec![0usize; n];
        let mut wall_contacts = vec![0usize; n];
        let (mut ov_sum, mut ov_max, mut n_ov) = (0.0, 0.0f64, 0usize);
        let mut gg = 0usize;
        // Cell list for the pair search.
        let mut grains = Grains::new();
        for (p, r) in self.pos.iter().zip(&self.radius) {
            grains.push(*p, *r, 1.0, false);
        }
        let walls = [
            Wall::new([0.0, 0.0], [1.0, 0.0]),
            Wall::new([self.width, 0.0], [-1.0, 0.0]),
            Wall::new([0.0, 0.0], [0.0, 1.0]),
            Wall::new([0.0, self.height], [0.0, -1.0]),
        ];
        let gap = CONTACT_GAP * d_mean;
        for c in super::neighbors::candidates(&grains, &walls, gap) {
            let a = c.a as usize;
            let sep = if c.wall {
                walls[c.b as usize].distance(self.pos[a]) - self.radius[a]
            } else {
                let b = c.b as usize;
                ((self.pos[b][0] - self.pos[a][0]).powi(2)
                    + (self.pos[b][1] - self.pos[a][1]).powi(2))
                .sqrt()
                    - self.radius[a]
                    - self.radius[b]
            };
            if sep >= gap {
                continue;
            }
            if sep < 0.0 {
                ov_sum += -sep / d_mean;
                ov_max = ov_max.max(-sep / d_mean);
                n_ov += 1;
            }
            if c.wall {
                wall_contacts[a] += 1;
            } else {
                gg += 1;
                contacts[a] += 1;
                contacts[c.b as usize] += 1;
            }
        }
        let rattler: Vec<bool> = (0..n).map(|i| contacts[i] + wall_contacts[i] < 2).collect();
        let rattlers = rattler.iter().filter(|&&r| r).count();
        let z_nr: usize = (0..n).filter(|&i| !rattler[i]).map(|i| contacts[i]).sum();
        PackingStats {
            grains: n,
            solid_fraction: area / (self.width * self.height),
            coordination: if n > 0 {
                2.0 * gg as f64 / n as f64
            } else {
                0.0
            },
            coordination_without_rattlers: if n > rattlers {
                z_nr as f64 / (n - rattlers) as f64
            } else {
                0.0
            },
            rattlers,
            mean_overlap: if n_ov > 0 { ov_sum / n_ov as f64 } else { 0.0 },
            max_overlap: ov_max,
            mean_diameter_m: if n > 0 {
                2.0 * self.radius.iter().sum::<f64>() / n as f64
            } else {
                0.0
            },
            seconds: 0.0,
        }
    }
}

/// Whether a centre at height `y` lies in the horizontal band |y − y_centre| < width/2 (the
/// initial hole of the hole erosion test).
pub fn in_band(y: f64, y_centre: f64, width: f64) -> bool {
    (y - y_centre).abs() < 0.5 * width
}
