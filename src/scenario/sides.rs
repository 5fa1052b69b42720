//! The `[boundaries]` section and the lattice it implies: the sides' structural rules, the
//! node layout (open sides carry nodes on the boundary, walls and periodic sides half a
//! cell inside), the side conditions in lattice units, and the velocity scales the sides
//! and forcing imply (for the Mach estimate).

use super::config::{Boundaries, Profile, Scenario, SideSpec};
use super::error::{finite, invalid, ScenarioError};
use crate::lbm::boundary::{check_side_rules, Side, SideCondition, SideRuleError, Sides};
use crate::units::Units;

pub(super) fn spec_of(b: &Boundaries, s: Side) -> &SideSpec {
    match s {
        Side::Left => &b.left,
        Side::Right => &b.right,
        Side::Bottom => &b.bottom,
        Side::Top => &b.top,
    }
}

pub(super) fn is_open(spec: &SideSpec) -> bool {
    matches!(spec, SideSpec::Pressure { .. } | SideSpec::Velocity { .. })
}

pub(super) fn side_key(s: Side) -> String {
    format!("boundaries.{}", s.name())
}

/// The lattice of a domain: spacing, node counts, where node (0, 0) sits and the size the
/// nodes represent.
#[derive(Clone, Copy, Debug)]
pub(super) struct Lattice {
    pub h: f64,
    pub nx: usize,
    pub ny: usize,
    /// Position of node (0, 0), m.
    pub first: [f64; 2],
    /// Domain size represented by the lattice, m.
    pub eff: [f64; 2],
}

/// The sides' structural rules ([`check_side_rules`]), with errors naming the side keys.
pub(super) fn check_structure(b: &Boundaries) -> Result<(), ScenarioError> {
    let periodic = |s: Side| matches!(spec_of(b, s), SideSpec::Periodic);
    check_side_rules(periodic, |s| is_open(spec_of(b, s))).map_err(|e| match e {
        SideRuleError::UnpairedPeriodic(s) => invalid(
            format!("{}.type", side_key(s)),
            if periodic(s) {
                "\"periodic\""
            } else {
                "(not periodic)"
            },
            format!(
                "periodic sides come in pairs: `{}` must be periodic too, or neither",
                side_key(s.opposite())
            ),
        ),
        SideRuleError::AdjacentOpen(a, c) => invalid(format!("{}.type", side_key(c)), "(pressure or velocity)", format!("`{}` is open too; two open sides may not meet at a corner: make one of them a wall or periodic", side_key(a))),
    })
}

/// The node layout of a `length` × `height` domain at spacing `h`.
pub(super) fn node_layout(
    b: &Boundaries,
    h: f64,
    length: f64,
    height: f64,
) -> Result<Lattice, ScenarioError> {
    let inset = |s: Side| if is_open(spec_of(b, s)) { 0.0 } else { 0.5 };
    let count = |extent: f64, lo: Side, hi: Side, key: &str| -> Result<usize, ScenarioError> {
        let n = (extent / h + 1.0 - inset(lo) - inset(hi)).round();
        if n < 2.0 {
            return Err(invalid(key, extent, format!("gives {n} lattice nodes at h = {h:e} m; need at least 2: refine the resolution")));
        }
        // Counted in f64 first: beyond this no product of two counts fits the indexing.
        if n > 2e9 {
            return Err(invalid(key, extent, format!("gives {n:.3e} lattice nodes at h = {h:e} m, beyond the 2·10⁹ this solver indexes: coarsen the resolution")));
        }
        Ok(n as usize)
    };
    let nx = count(length, Side::Left, Side::Right, "domain.length_m")?;
    let ny = count(height, Side::Bottom, Side::Top, "domain.height_m")?;
    if ((nx + 2) * (ny + 2)) as u64 >= u32::MAX as u64 / 2 {
        return Err(invalid(
            "resolution.h_m",
            h,
            format!("gives {nx}×{ny} nodes, beyond the 2·10⁹ this solver indexes"),
        ));
    }
    Ok(Lattice {
        h,
        nx,
        ny,
        first: [inset(Side::Left) * h, inset(Side::Bottom) * h],
        eff: [
            (nx as f64 - 1.0 + inset(Side::Left) + inset(Side::Right)) * h,
            (ny as f64 - 1.0 + inset(Side::Bottom) + inset(Side::Top)) * h,
        ],
    })
}

/// A velocity scale of the flow and what it comes from.
pub(super) type VelocityScale = (f64, String);

/// The side conditions in lattice units, and the velocity scales of the moving walls and
/// inflows.
pub(super) fn side_conditions(
    b: &Boundaries,
    lattice: &Lattice,
    units: &Units,
) -> Result<(Sides, Vec<VelocityScale>), ScenarioError> {
    let mut u_candidates: Vec<VelocityScale> = Vec::new();
    let mut conds: Vec<SideCondition> = Vec::new();
    for s in Side::ALL {
        let key = side_key(s);
        let spec = spec_of(b, s);
        let along = if s.is_x() { lattice.ny } else { lattice.nx };
        let cond = match spec {
            SideSpec::Periodic => SideCondition::Periodic,
            SideSpec::Wall { velocity_m_s } => {
                let v = [
                    finite(&format!("{key}.velocity_m_s[0]"), velocity_m_s[0])?,
                    finite(&format!("{key}.velocity_m_s[1]"), velocity_m_s[1])?,
                ];
                let normal = if s.is_x() { v[0] } else { v[1] };
                if normal != 0.0 {
                    let comp = if s.is_x() { 0 } else { 1 };
                    return Err(invalid(
                        format!("{key}.velocity_m_s[{comp}]"),
                        normal,
                        "a wall may only slide along itself: its normal velocity must be 0",
                    ));
                }
                let speed = v[0].hypot(v[1]);
                if speed > 0.0 {
                    u_candidates.push((speed, format!("moving wall `{key}`")));
                }
                SideCondition::Wall {
                    velocity: [
                        units.velocity_to_lattice(v[0]),
                        units.velocity_to_lattice(v[1]),
                    ],
                }
            }
            SideSpec::Pressure { pressure_pa } => {
                let p = finite(&format!("{key}.pressure_pa"), *pressure_pa)?;
                SideCondition::Pressure {
                    density: units.pressure_to_density(p),
                }
            }
            SideSpec::Velocity {
                profile,
                mean_m_s,
                max_m_s,
            } => {
                let (cond, umax) =
                    velocity_side(b, s, *profile, *mean_m_s, *max_m_s, along, units)?;
                u_candidates.push((umax.abs(), format!("inflow `{key}`")));
                cond
            }
        };
        conds.push(cond);
    }
    Ok((Sides(conds.try_into().expect("four sides")), u_candidates))
}

/// A velocity side: its profile over the `along` boundary nodes, and its largest velocity.
fn velocity_side(
    b: &Boundaries,
    s: Side,
    profile: Profile,
    mean_m_s: Option<f64>,
    max_m_s: Option<f64>,
    along: usize,
    units: &Units,
) -> Result<(SideCondition, f64), ScenarioError> {
    let key = side_key(s);
    let umax = match (mean_m_s, max_m_s, profile) {
        (Some(_), Some(m), _) => {
            return Err(invalid(
                format!("{key}.max_m_s"),
                m,
                format!("give either `{key}.mean_m_s` or `{key}.max_m_s`, not both"),
            ))
        }
        (None, None, _) => {
            return Err(invalid(
                format!("{key}.mean_m_s"),
                "(missing)",
                "a velocity side needs `mean_m_s` or `max_m_s` (m/s, positive into the domain)",
            ))
        }
        (Some(m), None, Profile::Parabolic) => 1.5 * finite(&format!("{key}.mean_m_s"), m)?,
        (Some(m), None, Profile::Uniform) => finite(&format!("{key}.mean_m_s"), m)?,
        (None, Some(m), _) => finite(&format!("{key}.max_m_s"), m)?,
    };
    let nrm = s.inward_normal();
    let values: Vec<f64> = match profile {
        Profile::Uniform => vec![umax; along],
        Profile::Parabolic => {
            let (lo, hi) = if s.is_x() {
                (Side::Bottom, Side::Top)
            } else {
                (Side::Left, Side::Right)
            };
            if !matches!(spec_of(b, lo), SideSpec::Wall { .. })
                || !matches!(spec_of(b, hi), SideSpec::Wall { .. })
            {
                return Err(invalid(format!("{key}.profile"), "\"parabolic\"", format!("a parabolic profile spans the channel between two walls: `{}` and `{}` must both be walls", side_key(lo), side_key(hi))));
            }
            (0..along)
                .map(|k| {
                    let s = k as f64 + 0.5;
                    4.0 * umax * s * (along as f64 - s) / (along * along) as f64
                })
                .collect()
        }
    };
    let ul = units.velocity_to_lattice(1.0);
    let cond = SideCondition::Velocity {
        profile: values
            .iter()
            .map(|v| [v * ul * nrm[0] as f64, v * ul * nrm[1] as f64])
            .collect(),
    };
    Ok((cond, umax))
}

/// Velocity scales of a pressure drop or a body force: plane Poiseuille between walls,
/// u_max = G H²/(8 μ), capped by Bernoulli's √(2ΔP/ρ₀) for a pressure drop.
pub(super) fn forcing_velocity_scales(
    sc: &Scenario,
    eff: [f64; 2],
    rho0: f64,
    nu: f64,
) -> Vec<VelocityScale> {
    let b = &sc.boundaries;
    let mut u_candidates = Vec::new();
    let walls_across = |x_axis: bool| {
        let (lo, hi) = if x_axis {
            (Side::Bottom, Side::Top)
        } else {
            (Side::Left, Side::Right)
        };
        matches!(spec_of(b, lo), SideSpec::Wall { .. })
            && matches!(spec_of(b, hi), SideSpec::Wall { .. })
    };
    let mu = rho0 * nu;
    for (lo, hi, len, across, x_axis) in [
        (Side::Left, Side::Right, eff[0], eff[1], true),
        (Side::Bottom, Side::Top, eff[1], eff[0], false),
    ] {
        if let (SideSpec::Pressure { pressure_pa: p0 }, SideSpec::Pressure { pressure_pa: p1 }) =
            (spec_of(b, lo), spec_of(b, hi))
        {
            let dp = (p0 - p1).abs();
            let bernoulli = (2.0 * dp / rho0).sqrt();
            let u = if walls_across(x_axis) {
                (dp / len * across * across / (8.0 * mu)).min(bernoulli)
            } else {
                bernoulli
            };
            if u > 0.0 {
                u_candidates.push((u, format!("pressure drop {}→{}", lo.name(), hi.name())));
            }
        }
    }
    let bf = sc.fluid.body_force_n_m3;
    for (k, (across, x_axis)) in [(eff[1], true), (eff[0], false)].into_iter().enumerate() {
        if bf[k] != 0.0 {
            let u = bf[k].abs() * across * across / (8.0 * mu);
            let what = if walls_across(x_axis) {
                "body force (Poiseuille)"
            } else {
                "body force (Poiseuille across the domain, rough: no walls)"
            };
            u_candidates.push((u, what.to_string()));
        }
    }
    u_candidates
}

/// The DEM walls of the wall sides, at the domain's edges (`eff` its size).
pub(super) fn dem_walls(b: &Boundaries, eff: [f64; 2]) -> Vec<crate::dem::Wall> {
    let mut walls = Vec::new();
    for s in Side::ALL {
        if let SideSpec::Wall { velocity_m_s } = spec_of(b, s) {
            let (point, normal) = match s {
                Side::Left => ([0.0, 0.0], [1.0, 0.0]),
                Side::Right => ([eff[0], 0.0], [-1.0, 0.0]),
                Side::Bottom => ([0.0, 0.0], [0.0, 1.0]),
                Side::Top => ([0.0, eff[1]], [0.0, -1.0]),
            };
            let mut w = crate::dem::Wall::new(point, normal);
            w.velocity = *velocity_m_s;
            walls.push(w);
        }
    }
    walls
}
