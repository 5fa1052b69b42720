//! Boundary conditions, all expressed as "fill the incoming population f_i at fluid node x
//! that no fluid neighbour streamed there":
//!
//! * **Halfway bounce-back** (no-slip wall midway between x and the solid node x − c_i),
//!   with Ladd's (1994) moving-wall term: f_i(x) = f*_ī(x) + 2 w_i ρ₀ (c_i·u_w)/c_s².
//!   The momentum exchanged on the link, (f*_ī + f_i) c_ī, is the force on the solid,
//!   computed with the populations relative to rest (f − w), i.e. with the gauge pressure.
//! * **Periodic**: f_i(x) = f*_i(image of x − c_i).
//! * **Zou–He** (Zou & He 1997) pressure or velocity on a straight open side: the three
//!   unknown populations (c_i·n = +1, n the inward normal) are rebuilt from the known ones
//!   by bouncing back their non-equilibrium parts, with the density or velocity imposed.
//!   With Guo forcing the raw momentum Σ f c equals ρu − F/2, which is used here.
//!   At a node where an open side meets a wall, the wall's bounce-back is applied first and
//!   Zou–He then overwrites the three populations coming from the open side (the node sits
//!   half a cell from the wall, so its velocity is not zero and u_t = 0 is imposed there).

/// One side of the rectangular domain.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Side {
    Left,
    Right,
    Bottom,
    Top,
}

impl Side {
    pub const ALL: [Side; 4] = [Side::Left, Side::Right, Side::Bottom, Side::Top];

    /// Inward unit normal.
    pub fn inward_normal(self) -> [i32; 2] {
        match self {
            Side::Left => [1, 0],
            Side::Right => [-1, 0],
            Side::Bottom => [0, 1],
            Side::Top => [0, -1],
        }
    }

    /// Unit tangent (+y for left/right, +x for bottom/top).
    pub fn tangent(self) -> [i32; 2] {
        match self {
            Side::Left | Side::Right => [0, 1],
            Side::Bottom | Side::Top => [1, 0],
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Side::Left => "left",
            Side::Right => "right",
            Side::Bottom => "bottom",
            Side::Top => "top",
        }
    }

    pub fn index(self) -> usize {
        self as usize
    }

    /// The opposite side.
    pub fn opposite(self) -> Side {
        match self {
            Side::Left => Side::Right,
            Side::Right => Side::Left,
            Side::Bottom => Side::Top,
            Side::Top => Side::Bottom,
        }
    }

    /// Whether the side is normal to x (left/right).
    pub fn is_x(self) -> bool {
        matches!(self, Side::Left | Side::Right)
    }
}

/// What a side of the domain is, in lattice units.
#[derive(Clone, Debug, PartialEq)]
pub enum SideCondition {
    /// No-slip wall (halfway bounce-back) moving tangentially at `velocity`.
    Wall { velocity: [f64; 2] },
    /// Periodic with the opposite side (which must be periodic too).
    Periodic,
    /// Zou–He pressure: imposed density ρ (p = c_s² ρ).
    Pressure { density: f64 },
    /// Zou–He velocity: one velocity per boundary node, in order of increasing tangential
    /// coordinate.
    Velocity { profile: Vec<[f64; 2]> },
}

impl SideCondition {
    pub fn is_open(&self) -> bool {
        matches!(
            self,
            SideCondition::Pressure { .. } | SideCondition::Velocity { .. }
        )
    }
}

/// The four side conditions, indexed by [`Side::index`].
#[derive(Clone, Debug, PartialEq)]
pub struct Sides(pub [SideCondition; 4]);

impl Sides {
    pub fn get(&self, s: Side) -> &SideCondition {
        &self.0[s.index()]
    }
    pub fn get_mut(&mut self, s: Side) -> &mut SideCondition {
        &mut self.0[s.index()]
    }
    /// All periodic (for benchmarks and periodic tests).
    pub fn periodic() -> Self {
        Sides(std::array::from_fn(|_| SideCondition::Periodic))
    }
}

/// A broken rule of the sides' structure (see [`check_side_rules`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SideRuleError {
    /// This side is periodic and its opposite is not, or the other way round.
    UnpairedPeriodic(Side),
    /// These two adjacent sides (an x side, then a y side) are both open.
    AdjacentOpen(Side, Side),
}

/// The structural rules every set of sides obeys, for sides described by whether each is
/// periodic and whether it is open (pressure or velocity): periodic sides come in opposite
/// pairs, and two open sides do not meet at a corner (the corner node would need two
/// Zou–He closures). The solver and the scenario check these same rules.
pub fn check_side_rules(
    periodic: impl Fn(Side) -> bool,
    open: impl Fn(Side) -> bool,
) -> Result<(), SideRuleError> {
    if let Some(s) = Side::ALL
        .into_iter()
        .find(|&s| periodic(s) != periodic(s.opposite()))
    {
        return Err(SideRuleError::UnpairedPeriodic(s));
    }
    for (a, b) in [
        (Side::Left, Side::Bottom),
        (Side::Left, Side::Top),
        (Side::Right, Side::Bottom),
        (Side::Right, Side::Top),
    ] {
        if open(a) && open(b) {
            return Err(SideRuleError::AdjacentOpen(a, b));
        }
    }
    Ok(())
}

/// Where the bounce-back places the surface of a disk obstacle on its links.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BoundaryScheme {
    /// Halfway between the fluid node and the solid node (Ladd 1994; the paper's engine):
    /// the surface is the staircase of the solid nodes, first order on curved walls.
    #[default]
    Halfway,
    /// Linear interpolation at the true distance q of the disk's surface along the link
    /// (Bouzidi, Firdaouss & Lallemand 2001, Phys. Fluids 13, 3452), second order: for
    /// q < ½ from the populations at the fluid node and the next one into the fluid; for
    /// q ≥ ½ from the fluid node's two opposite populations. Where the next node is not an
    /// interior fluid node, and on straight walls (which lie halfway), halfway is used.
    Bouzidi,
    /// Central linear interpolation (Ginzburg & d'Humières 2003, Phys. Rev. E 68, 066614),
    /// second order, one rule for every q: f_i = f*_ī + κ (f*_ī(x + c_i) − f*_i) + (1 + κ) M
    /// with κ = (1 − 2q)/(1 + 2q), M Ladd's moving term. Where the next node into the fluid
    /// is not an interior fluid node: Bouzidi's rule for q ≥ ½, halfway for q < ½.
    Cli,
    /// Quadratic interpolation (Bouzidi, Firdaouss & Lallemand 2001, their quadratic
    /// rules), from the populations at the fluid node and the next two into the fluid:
    /// for q < ½, f_i = q(1 + 2q) f*_ī + (1 − 4q²) f*_ī(x + c_i) − q(1 − 2q) f*_ī(x + 2c_i) + M;
    /// for q ≥ ½, f_i = (f*_ī + M)/(q(2q + 1)) + (2q − 1)/q f*_i − (2q − 1)/(2q + 1) f*_i(x + c_i).
    /// Where the second node into the fluid is not an interior fluid node, Bouzidi's
    /// linear rules (and their fall-backs). The kernel then streams every row before the
    /// links run (the row wavefront reaches only one row ahead).
    Quadratic,
}

impl BoundaryScheme {
    /// Whether the links interpolate (the surface at its true distance along each link).
    pub fn interpolates(self) -> bool {
        self != BoundaryScheme::Halfway
    }
}

/// How a link's momentum exchange with its owner is counted.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MomentumExchange {
    /// (f*_ī + f_i) c_ī per link (Ladd 1994; the paper's engine).
    #[default]
    Ladd,
    /// (c_ī − u_w) f*_ī − (c_i − u_w) f_i per link, u_w the surface velocity there
    /// (Wen, Zhang, Tang, Wang & Fang 2014, J. Comput. Phys. 266, 161): Ladd's plus
    /// −u_w (f*_ī − f_i), which makes the force on a moving surface Galilean invariant.
    GalileanInvariant,
}

/// A halfway bounce-back link: incoming direction `dir` at fluid node `cell` comes from a
/// solid node owned by `owner`. The wall's velocity, for Ladd's moving term, is that of its
/// owner's [`RigidMotion`] (obstacles) or of its side (walls), looked up at each step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BounceLink {
    pub cell: u32,
    pub owner: u32,
    pub dir: u8,
}

/// Rigid motion of an obstacle, lattice units: its centre (node (x, y) at (x, y)), the
/// velocity of the centre and the angular velocity. The torques of the momentum exchange
/// are taken about the centre.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RigidMotion {
    pub center: [f64; 2],
    pub velocity: [f64; 2],
    pub omega: f64,
    /// The motion is prescribed (a fixed obstacle or grain), not a response to the fluid:
    /// nobody needs its link damping, which is then not summed (left 0).
    #[serde(default)]
    pub prescribed: bool,
}

impl RigidMotion {
    /// At rest, centred at `center`.
    pub fn at_rest(center: [f64; 2]) -> Self {
        RigidMotion {
            center,
            ..Default::default()
        }
    }

    /// Velocity of the body at point `p`: V + ω × (p − c).
    #[inline]
    pub fn velocity_at(&self, p: [f64; 2]) -> [f64; 2] {
        let (c, v, w) = (self.center, self.velocity, self.omega);
        [v[0] - w * (p[1] - c[1]), v[1] + w * (p[0] - c[0])]
    }
}

/// A periodic link: incoming direction `dir` at `cell` is the outgoing population of the
/// fluid node `source` (the periodic image of cell − c_dir).
#[derive(Clone, Copy, Debug)]
pub struct PeriodicLink {
    pub cell: u32,
    pub dir: u8,
    pub source: u32,
}

/// What a Zou–He node imposes.
#[derive(Clone, Copy, Debug)]
pub enum OpenTarget {
    Density(f64),
    Velocity([f64; 2]),
}

/// A node of an open side.
#[derive(Clone, Copy, Debug)]
pub struct ZouHeNode {
    pub cell: u32,
    pub side: Side,
    pub target: OpenTarget,
}

/// Zou–He reconstruction at one node. `f` holds the full populations, of which the three
/// with c_i·n = +1 are unknown on entry and set on exit. `force` is the Guo body force.
pub fn zou_he(f: &mut [f64; 9], side: Side, target: OpenTarget, force: [f64; 2]) {
    use super::lattice::{C, OPP};
    let n = side.inward_normal();
    let t = side.tangent();
    let dot = |a: [i32; 2], b: [i32; 2]| a[0] * b[0] + a[1] * b[1];
    let (mut s0, mut s_out) = (0.0, 0.0);
    let (mut ft, mut fmt) = (0.0, 0.0);
    for i in 0..9 {
        match dot(C[i], n) {
            0 => s0 += f[i],
            -1 => s_out += f[i],
            _ => {}
        }
        if C[i] == t {
            ft = f[i];
        }
        if C[i] == [-t[0], -t[1]] {
            fmt = f[i];
        }
    }
    let normal_force = force[0] * n[0] as f64 + force[1] * n[1] as f64;
    let ft_ = force[0] * t[0] as f64 + force[1] * t[1] as f64;
    let (jn, jt) = match target {
        OpenTarget::Density(rho) => (rho - s0 - 2.0 * s_out, -0.5 * ft_),
        OpenTarget::Velocity(u) => {
            let un = u[0] * n[0] as f64 + u[1] * n[1] as f64;
            let ut = u[0] * t[0] as f64 + u[1] * t[1] as f64;
            let rho = (s0 + 2.0 * s_out - 0.5 * normal_force) / (1.0 - un);
            (rho * un - 0.5 * normal_force, rho * ut - 0.5 * ft_)
        }
    };
    for i in 0..9 {
        if dot(C[i], n) != 1 {
            continue;
        }
        let ct = dot(C[i], t) as f64;
        f[i] = if ct == 0.0 {
            f[OPP[i]] + (2.0 / 3.0) * jn
        } else {
            f[OPP[i]] + jn / 6.0 + 0.5 * ct * (jt - (ft - fmt))
        };
    }
}
