//! The hole erosion test's measurements (docs/science.md §3–4): eroded mass and its rate, and
//! the hydraulic shear stress on the hole walls read from the hole-averaged velocity
//! profile (the paper's Eq 2 and Fig 5).

use crate::lbm::macroscopic::Fields;
use crate::units::Units;

/// Eroded mass bookkeeping: every grain removed at the removal plane, once.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct ErosionTracker {
    /// M_0: mass of the assembly at the start, kg per metre of depth.
    pub initial_mass_kg_m: f64,
    /// M_e: mass removed so far, kg/m.
    pub eroded_mass_kg_m: f64,
    pub eroded_grains: u64,
    /// (time s, M_e after the removal) for every removal, in time order.
    events: Vec<(f64, f64)>,
    /// Bonds broken near the hole and in the bulk.
    pub breakage: super::breakage::BreakageTracker,
}

impl ErosionTracker {
    pub fn new(initial_mass_kg_m: f64) -> Self {
        ErosionTracker {
            initial_mass_kg_m,
            ..Default::default()
        }
    }

    /// A grain of `mass` (kg/m) removed at time `t`.
    pub fn record(&mut self, t: f64, mass: f64) {
        self.eroded_mass_kg_m += mass;
        self.eroded_grains += 1;
        self.events.push((t, self.eroded_mass_kg_m));
    }

    /// M_e(t), kg/m (a step function of the removals).
    pub fn eroded_at(&self, t: f64) -> f64 {
        let k = self.events.partition_point(|e| e.0 <= t);
        if k == 0 {
            0.0
        } else {
            self.events[k - 1].1
        }
    }

    /// ṁ at time `t` over the sliding window `window` (s): (M_e(t) − M_e(t − W))/W, kg/(m·s),
    /// the window shortened to t at the start of a run.
    pub fn rate(&self, t: f64, window: f64) -> f64 {
        let w = window.min(t);
        if w <= 0.0 {
            return 0.0;
        }
        (self.eroded_at(t) - self.eroded_at(t - w)) / w
    }

    /// The removals so far: (time s, M_e kg/m after it).
    pub fn events(&self) -> &[(f64, f64)] {
        &self.events
    }
}

/// The cross profile v_x(y) averaged over the hole length, with the no-slip walls of the
/// domain as zero-velocity points where the bottom and top sides are walls.
#[derive(Clone, Debug, PartialEq)]
pub struct Profile {
    /// Heights, m (nodes at (j + ½) h, walls at 0 and H).
    pub y_m: Vec<f64>,
    /// Mean v_x, m/s; nodes inside grains count as zero velocity (they move with the
    /// grains, which are at rest or nearly so in the hole walls).
    pub ux_m_s: Vec<f64>,
}

/// Averages v_x over the node columns whose centres lie in `x_range` (m).
pub fn hole_profile(
    fields: &Fields,
    units: &Units,
    first_node_m: [f64; 2],
    x_range: [f64; 2],
    walls: (bool, bool),
) -> Profile {
    let h = units.h;
    let x_of = |i: usize| first_node_m[0] + i as f64 * h;
    let columns: Vec<usize> = (0..fields.nx)
        .filter(|&i| x_of(i) >= x_range[0] && x_of(i) <= x_range[1])
        .collect();
    let mut y_m = Vec::with_capacity(fields.ny + 2);
    let mut ux = Vec::with_capacity(fields.ny + 2);
    if walls.0 {
        y_m.push(first_node_m[1] - 0.5 * h);
        ux.push(0.0);
    }
    for j in 0..fields.ny {
        let sum: f64 = columns
            .iter()
            .map(|&i| {
                let k = fields.at(i, j);
                if fields.fluid[k] {
                    units.velocity_to_si(fields.ux[k])
                } else {
                    0.0
                }
            })
            .sum();
        y_m.push(first_node_m[1] + j as f64 * h);
        ux.push(if columns.is_empty() {
            0.0
        } else {
            sum / columns.len() as f64
        });
    }
    if walls.1 {
        y_m.push(first_node_m[1] + (fields.ny as f64 - 0.5) * h);
        ux.push(0.0);
    }
    Profile { y_m, ux_m_s: ux }
}

/// τ_s read off a profile: the largest |∂v_x/∂y| below and above the profile's peak
/// (the mean hole boundaries), τ = ρ₀ ν |∂v_x/∂y|.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallShear {
    pub lower_pa: f64,
    pub upper_pa: f64,
    /// Heights of the two points, m.
    pub lower_y_m: f64,
    pub upper_y_m: f64,
    /// Whether a point sits on the first or last interval of the profile, next to the
    /// channel wall (or the domain's edge): the hole's boundary has reached the wall, or
    /// the profile has no hole; τ_s then measures the channel wall, not the hole.
    pub at_channel_wall: bool,
}

impl WallShear {
    /// Distance between the two points, m (the hole width as the flow sees it).
    pub fn width_m(&self) -> f64 {
        self.upper_y_m - self.lower_y_m
    }
}

/// The gradient is taken between consecutive profile points (second-order accurate at their
/// midpoint), so for a plane Poiseuille flow with walls at the profile's end points the
/// wall value is read at a quarter spacing from the wall: relative error h/(2H) for a
/// channel of H.
pub fn wall_shear(profile: &Profile, rho0: f64, nu: f64) -> WallShear {
    let (y, u) = (&profile.y_m, &profile.ux_m_s);
    let n = u.len();
    if n < 3 {
        return WallShear {
            lower_pa: 0.0,
            upper_pa: 0.0,
            lower_y_m: f64::NAN,
            upper_y_m: f64::NAN,
            at_channel_wall: true,
        };
    }
    let peak = (0..n)
        .max_by(|&a, &b| u[a].total_cmp(&u[b]))
        .expect("non-empty");
    let gradient = |k: usize| {
        (
            (u[k + 1] - u[k]) / (y[k + 1] - y[k]),
            0.5 * (y[k] + y[k + 1]),
            k,
        )
    };
    let best = |range: std::ops::Range<usize>| {
        range
            .map(gradient)
            .max_by(|a, b| a.0.abs().total_cmp(&b.0.abs()))
            .unwrap_or((0.0, f64::NAN, usize::MAX))
    };
    let lower = best(0..peak);
    let upper = best(peak..n - 1);
    WallShear {
        lower_pa: rho0 * nu * lower.0.abs(),
        upper_pa: rho0 * nu * upper.0.abs(),
        lower_y_m: lower.1,
        upper_y_m: upper.1,
        // A side without an interval (a profile without a peak inside) counts as none.
        at_channel_wall: lower.2 == 0
            || upper.2 == n - 2
            || lower.2 == usize::MAX
            || upper.2 == usize::MAX,
    }
}
