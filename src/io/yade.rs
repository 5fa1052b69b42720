//! The export of the YADE-LBM harness (`../shared/yade/hole_erosion.py`): `setup.json`
//! (parameters, geometry, predicted lattice), `LBM.log` (the engine's own lattice, which
//! wins), `assembly.csv` (`id,x_m,y_m,r_m`, relative to `assembly_corner_m`), `bonds.csv`
//! (`id1,id2,cohesion_n`; −1 the bottom wall, −2 the top wall) and, after a held ramp,
//! `held_forces.csv` (`id,fx_n_m,fy_n_m,torque_n`, per metre of depth). Every length is in
//! m, forces per metre of depth (the engine is 2D, its discs cylinders 1 m long).

use std::path::{Path, PathBuf};

use anyhow::{bail, Context};

use crate::io::table::Table;

/// One disc of the export, SI (absolute position in the harness's frame, m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExportDisc {
    pub id: u32,
    pub pos: [f64; 2],
    pub radius: f64,
}

/// A bonded pair at the start; `None` on a side is a wall (`Some(false)` bottom).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExportBond {
    pub a: u32,
    pub b: BondEnd,
    pub cohesion_n: f64,
}

/// The second end of a bond: a disc or one of the two walls.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BondEnd {
    Disc(u32),
    BottomWall,
    TopWall,
}

/// A disc's hydrodynamic force and torque as the harness wrote them (per m of depth).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HeldForce {
    pub id: u32,
    pub force: [f64; 2],
    pub torque: f64,
}

/// The case the harness exported, with the engine's lattice.
#[derive(Clone, Debug)]
pub struct YadeExport {
    pub dir: PathBuf,
    /// The harness's parameters (`setup.json: params`), by key.
    pub params: serde_json::Map<String, serde_json::Value>,
    pub nx: usize,
    pub ny: usize,
    /// Nx the harness predicted (its ramp of −1 counts crossings of that lattice).
    pub nx_predicted: usize,
    /// Lattice spacing, m (the engine's arithmetic, checked against `LBM.log`).
    pub dx: f64,
    /// LB time step, s.
    pub dt_lb: f64,
    /// DEM substeps per LB step (`DemIterLbmIterRatio`).
    pub ratio: u64,
    pub dem_dt: f64,
    /// Wall thickness t (the boxes y < t and y > t + H), m.
    pub t_wall: f64,
    pub height: f64,
    pub assembly_length: f64,
    pub fluid_length: f64,
    pub assembly_corner: [f64; 2],
    pub removal_x: f64,
    /// The clear hole's lower and upper edges (y, m).
    pub hole_y: [f64; 2],
    pub mass0_kg_per_m: f64,
    pub discs: Vec<ExportDisc>,
    pub bonds: Vec<ExportBond>,
}

/// The harness's DEM rules beyond the paper's law, in erosim's keys.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct YadeDemRules {
    /// `DAMP`, YADE's Newton (Cundall) damping of the coupled phase: `grains.local_damping`.
    pub local_damping: f64,
    /// With `MOMENT` = 1, `ALPHAKR` (YADE's k_r = α k_s r₁r₂; erosim's k_r = α k_s (d_ij/2)²,
    /// the same for equal radii): `grains.contact.bond_rolling_ratio`; 0 without a moment.
    pub bond_rolling_ratio: f64,
    /// With `MOMENT` = 1 and `ETAROLL` ≥ 0: `grains.contact.bond_rolling_eta`.
    pub bond_rolling_eta: Option<f64>,
}

impl YadeExport {
    /// A parameter of the harness (`setup.json: params.KEY`) as a number.
    pub fn param(&self, key: &str) -> anyhow::Result<f64> {
        self.params
            .get(key)
            .and_then(|v| v.as_f64())
            .with_context(|| {
                format!(
                    "{}: setup.json has no number `params.{key}`",
                    self.dir.display()
                )
            })
    }

    /// The harness's DEM rules that erosim carries over, from `DAMP`, `MOMENT`, `ALPHAKR`
    /// and `ETAROLL` (absent in older exports: no damping, no moment, YADE's defaults).
    pub fn dem_rules(&self) -> anyhow::Result<YadeDemRules> {
        let or = |k: &str, default: f64| {
            if self.params.contains_key(k) {
                self.param(k)
            } else {
                Ok(default)
            }
        };
        let moment = or("MOMENT", 0.0)? != 0.0;
        let eta = or("ETAROLL", -1.0)?;
        Ok(YadeDemRules {
            local_damping: or("DAMP", 0.0)?,
            bond_rolling_ratio: if moment { or("ALPHAKR", 2.0)? } else { 0.0 },
            bond_rolling_eta: (moment && eta >= 0.0).then_some(eta),
        })
    }

    /// RadFactor: the radius the fluid sees over the DEM radius.
    pub fn rad_factor(&self) -> anyhow::Result<f64> {
        self.param("RADFACTOR")
    }

    /// LB steps of the harness's ramp (`RAMP`; −1: four acoustic crossings of the predicted
    /// lattice, as the harness computes it).
    pub fn ramp_lb_steps(&self) -> anyhow::Result<u64> {
        let ramp = self.param("RAMP")?;
        if ramp >= 0.0 {
            return Ok(ramp as u64);
        }
        Ok((4.0 * self.nx_predicted as f64 * 3f64.sqrt()).round() as u64)
    }

    /// Reads an export folder; errors name the file and what is wrong.
    pub fn read(dir: &Path) -> anyhow::Result<Self> {
        let setup_path = dir.join("setup.json");
        let text = std::fs::read_to_string(&setup_path).with_context(|| {
            format!(
                "cannot read {} (is {} a harness export?)",
                setup_path.display(),
                dir.display()
            )
        })?;
        let setup: serde_json::Value = serde_json::from_str(&text)
            .with_context(|| format!("{} is not JSON", setup_path.display()))?;
        let num = |key: &str| -> anyhow::Result<f64> {
            let mut v = &setup;
            for part in key.split('.') {
                v = v
                    .get(part)
                    .with_context(|| format!("{}: no `{key}`", setup_path.display()))?;
            }
            v.as_f64()
                .with_context(|| format!("{}: `{key}` is not a number", setup_path.display()))
        };
        let pair = |key: &str| -> anyhow::Result<[f64; 2]> {
            let a = setup
                .get(key)
                .and_then(|v| v.as_array())
                .filter(|a| a.len() == 2)
                .with_context(|| {
                    format!("{}: `{key}` is not a pair of numbers", setup_path.display())
                })?;
            let g = |k: usize| {
                a[k].as_f64().with_context(|| {
                    format!("{}: `{key}` is not a pair of numbers", setup_path.display())
                })
            };
            Ok([g(0)?, g(1)?])
        };
        let params = setup
            .get("params")
            .and_then(|p| p.as_object())
            .cloned()
            .with_context(|| format!("{}: no `params` object", setup_path.display()))?;
        let predicted = EngineLattice {
            nx: num("lattice_predicted.Nx")? as usize,
            ny: num("lattice_predicted.Ny")? as usize,
            dx: num("lattice_predicted.dx_m")?,
            dt_lb: num("lattice_predicted.dt_s")?,
            ratio: num("dem_substeps_per_lb_step")? as u64,
        };
        let nx_predicted = predicted.nx;
        let EngineLattice {
            nx,
            ny,
            dx,
            dt_lb,
            ratio,
        } = match std::fs::read_to_string(dir.join("LBM.log")) {
            Ok(log) => predicted.as_logged(&log),
            Err(_) => predicted,
        };
        let positive = |v: f64| v.is_finite() && v > 0.0;
        if nx < 3 || ny < 3 || !positive(dx) || !positive(dt_lb) || ratio == 0 {
            bail!("{}: the lattice ({nx} × {ny}, dx = {dx} m, Δt = {dt_lb} s, ratio {ratio}) is not usable", dir.display());
        }
        let corner = pair("assembly_corner_m")?;
        let discs = read_discs(&dir.join("assembly.csv"), corner)?;
        let bonds = read_bonds(&dir.join("bonds.csv"), &discs)?;
        Ok(YadeExport {
            dir: dir.to_path_buf(),
            params,
            nx,
            ny,
            nx_predicted,
            dx,
            dt_lb,
            ratio,
            dem_dt: dt_lb / ratio as f64,
            t_wall: num("t_wall")?,
            height: num("height_m")?,
            assembly_length: num("assembly_length_m")?,
            fluid_length: num("fluid_length_m")?,
            assembly_corner: corner,
            removal_x: num("removal_x_m")?,
            hole_y: pair("hole_y_m")?,
            mass0_kg_per_m: num("mass0_kg_per_m")?,
            discs,
            bonds,
        })
    }
}

/// The engine's lattice and DEM substeps, as the harness predicts them (`setup.json`) or as
/// the engine logged them (`LBM.log`).
#[derive(Clone, Copy)]
struct EngineLattice {
    nx: usize,
    ny: usize,
    dx: f64,
    dt_lb: f64,
    ratio: u64,
}

impl EngineLattice {
    /// The predicted lattice with what `log` (the text of `LBM.log`) states instead.
    fn as_logged(self, log: &str) -> Self {
        let grab = |key: &str| -> Option<f64> {
            log.lines().find_map(|l| {
                let l = l.trim();
                let rest = l.strip_prefix(key)?.trim_start().strip_prefix('=')?;
                rest.split_whitespace().next()?.parse().ok()
            })
        };
        let mut out = self;
        if let (Some(a), Some(b)) = (grab("Nx"), grab("Ny")) {
            (out.nx, out.ny) = (a as usize, b as usize);
        }
        if let Some(d) = grab("dx") {
            // LBM.log prints six digits: the prediction (same arithmetic) keeps all.
            if ((d - self.dx) / self.dx).abs() > 1e-5 {
                out.dx = d;
            }
        }
        if let Some(t) = grab("LBM dt") {
            if ((t - self.dt_lb) / self.dt_lb).abs() > 1e-5 {
                out.dt_lb = t;
            }
        }
        if let Some(r) = grab("DemIterLbmIterRatio") {
            out.ratio = r as u64;
        }
        out
    }
}

fn read_discs(path: &Path, corner: [f64; 2]) -> anyhow::Result<Vec<ExportDisc>> {
    let t = Table::read(path, &["id", "x_m", "y_m", "r_m"])?;
    let mut out = Vec::with_capacity(t.rows.len());
    for k in 0..t.rows.len() {
        let id = t.required(
            k,
            "id",
            |v| v >= 0.0 && v.fract() == 0.0,
            "must be a whole number ≥ 0",
        )?;
        let x = t.required(k, "x_m", |_| true, "")?;
        let y = t.required(k, "y_m", |_| true, "")?;
        let r = t.required(k, "r_m", |v| v > 0.0, "must be > 0")?;
        out.push(ExportDisc {
            id: id as u32,
            pos: [x + corner[0], y + corner[1]],
            radius: r,
        });
    }
    Ok(out)
}

fn read_bonds(path: &Path, discs: &[ExportDisc]) -> anyhow::Result<Vec<ExportBond>> {
    let t = Table::read(path, &["id1", "id2", "cohesion_n"])?;
    let known = |v: f64| {
        v.fract() == 0.0 && (v == -1.0 || v == -2.0 || discs.iter().any(|d| d.id as f64 == v))
    };
    let mut out = Vec::with_capacity(t.rows.len());
    for k in 0..t.rows.len() {
        let allowed = "must be the id of a disc of assembly.csv, −1 (bottom wall) or −2 (top wall)";
        let a = t.required(k, "id1", known, allowed)?;
        let b = t.required(k, "id2", known, allowed)?;
        let c = t.required(k, "cohesion_n", |v| v > 0.0, "must be > 0")?;
        let end = |v: f64| match v as i64 {
            -1 => BondEnd::BottomWall,
            -2 => BondEnd::TopWall,
            id => BondEnd::Disc(id as u32),
        };
        // A wall end always second.
        let (a, b) = if a < 0.0 { (b, a) } else { (a, b) };
        if a < 0.0 {
            return Err(t.error(k, "id2", "a bond between two walls").into());
        }
        out.push(ExportBond {
            a: a as u32,
            b: end(b),
            cohesion_n: c,
        });
    }
    Ok(out)
}

/// Reads `held_forces.csv` (`id,fx_n_m,fy_n_m,torque_n`).
pub fn read_held_forces(path: &Path) -> anyhow::Result<Vec<HeldForce>> {
    let t = Table::read(path, &["id", "fx_n_m", "fy_n_m", "torque_n"])?;
    let mut out = Vec::with_capacity(t.rows.len());
    for k in 0..t.rows.len() {
        out.push(HeldForce {
            id: t.required(
                k,
                "id",
                |v| v >= 0.0 && v.fract() == 0.0,
                "must be a whole number ≥ 0",
            )? as u32,
            force: [
                t.required(k, "fx_n_m", |_| true, "")?,
                t.required(k, "fy_n_m", |_| true, "")?,
            ],
            torque: t.required(k, "torque_n", |_| true, "")?,
        });
    }
    Ok(out)
}

/// Writes `held_forces.csv` in the harness's format (atomically).
pub fn write_held_forces(path: &Path, forces: &[HeldForce]) -> anyhow::Result<()> {
    crate::io::atomic::write_atomic(path, |w| {
        let mut wr = csv::Writer::from_writer(w);
        wr.write_record(["id", "fx_n_m", "fy_n_m", "torque_n"])?;
        for f in forces {
            wr.write_record([
                f.id.to_string(),
                format!("{:e}", f.force[0]),
                format!("{:e}", f.force[1]),
                format!("{:e}", f.torque),
            ])?;
        }
        wr.flush()?;
        Ok(())
    })
}

/// The engine's saved x-velocity field (`lbm-nodes/Vx_NNNNNNNNNN`: `ny` lines of `nx`
/// values, m/s), as rows.
pub fn read_velocity_field(path: &Path) -> anyhow::Result<Vec<Vec<f64>>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    text.lines()
        .filter(|l| !l.trim().is_empty())
        .enumerate()
        .map(|(j, l)| {
            l.split_whitespace()
                .map(|v| {
                    v.parse::<f64>().with_context(|| {
                        format!("{}: line {}: `{v}` is not a number", path.display(), j + 1)
                    })
                })
                .collect()
        })
        .collect()
}

impl YadeExport {
    /// Rows of the engine's walls: the bottom wall's top row and the top wall's bottom row
    /// (the engine: solid where j ≤ t/h and j ≥ (t + H)/h).
    pub fn wall_rows(&self) -> (usize, usize) {
        (
            (self.t_wall / self.dx).floor() as usize,
            ((self.t_wall + self.height) / self.dx).ceil() as usize,
        )
    }

    /// y of erosim's frame less y of the harness's: erosim's walls (halfway between the
    /// engine's wall rows and the first fluid rows) at y = 0 and the domain height.
    pub fn erosim_y_offset(&self) -> f64 {
        (self.wall_rows().0 as f64 + 0.5) * self.dx
    }

    /// A scenario that runs this export's case with erosim's own coupling: the same
    /// lattice (h, τ, the engine's fluid rows between its walls, the inlet and outlet
    /// columns on the open sides), the same discs (`assembly`, the file name of a copy of
    /// `assembly.csv` beside the scenario) and exactly the bonds of `bonds` (a copy of
    /// `bonds.csv`), the DEM Δt of the engine, RadFactor as `hydrodynamic_radius_ratio`, the
    /// ramp (`RAMP` LB steps, discs held with `HOLD`), then `LBSTEPS` LB steps, removal at the
    /// harness's line. What erosim does not have stays erosim's (stated in the file).
    pub fn erosim_scenario(&self, assembly: &str, bonds: &str) -> anyhow::Result<String> {
        let p = |k: &str| self.param(k);
        let (jb, jt) = self.wall_rows();
        let ny = jt - jb - 1;
        let dy = self.erosim_y_offset();
        let ramp = self.ramp_lb_steps()?;
        let lb = p("LBSTEPS")? as u64;
        let samples = (p("SAMPLES")? as u64).max(1);
        let radii = || self.discs.iter().map(|d| d.radius);
        let r_max = radii().fold(0.0, f64::max);
        let d_mean = 2.0 * radii().sum::<f64>() / self.discs.len() as f64;
        let (rho_s, knd) = (p("RHOS")?, p("KND")?);
        let dt_fraction = self.dt_fraction(rho_s, knd, radii().fold(f64::INFINITY, f64::min));
        let hold = p("HOLD")? != 0.0 && ramp > 0;
        let (dem_keys, rolling) = self.dem_rule_keys()?;
        Ok(format!(
            r#"# Imported by `erosim import yade {dir}` from the YADE-LBM harness's export
# (../shared/yade/hole_erosion.py): the same case with erosim's own coupling model.
#
# Kept from the engine's case: the lattice (h = {dx:e} m, tau, the {nx} x {ny} fluid nodes
# between the engine's wall rows, the inlet and outlet columns on the open sides), the discs
# and exactly their bonds (with their strengths), the DEM time step ({dem_dt:e} s, {ratio}
# substeps per LB step), RadFactor as `hydrodynamic_radius_ratio`, the two-step mean of the
# force, the pressure drop ({ramp} LB steps of ramp{held}, then {lb} LB steps), removal at
# the harness's line (x = {removal:e} m).
# erosim's frame: y = the harness's y - {dy:e} m (erosim's walls lie halfway between the
# engine's wall rows and its first fluid rows); x is the harness's.
# Not the engine's (erosim's model, docs/reproduction.md, "erosim against the paper's
# engine"): solid disc interiors, the refill of uncovered nodes, no >= 5-neighbour
# switch-off, Ladd's term with rho_0, the momentum exchange from f - w, no lag of the LB clock,
# erosim's ramp ((step + 1)/ramp instead of the harness's runner), no DEM wall at the inlet.
name = "yade export {name}"

[domain]
length_m = {length:e}
height_m = {height:e}

[resolution]
h_m = {dx:e}

[fluid]
density_kg_m3 = {rhof}
kinematic_viscosity_m2_s = {nu:e}

[numerics]
collision = "bgk"
tau = {tau}
precision = "f64"

[boundaries]
left = {{ type = "pressure", pressure_pa = {dp} }}
right = {{ type = "pressure", pressure_pa = 0.0 }}
bottom = {{ type = "wall" }}
top = {{ type = "wall" }}
ramp_s = {ramp_s:e}

[grains]
density_kg_m3 = {rho_s}
dt_fraction = {dt_fraction:e}
bond_at_start = true
remove_rattlers = false
bond_gap_over_d = {gap:e}
bonds_csv = "{bonds}"
hydrodynamic_radius_ratio = {rf}
hydrodynamic_force = "two_step_mean"
hold_during_ramp = {hold}
{dem_keys}contact = {{ kn_over_d_n_m2 = {knd:e}, ks_over_kn = {kskn}, friction_angle_deg = {fric}, cohesion_n_over_d_n_m = {cd}, cohesion_s_over_d_n_m = {cd}{rolling} }}
assembly = {{ x_m = {ax:e}, y_m = {ay:e}, width_m = {aw:e}, height_m = {ah:e}, csv = "{assembly}" }}

[erosion]
removal_plane_x_m = {removal:e}

[run]
duration_s = {duration:e}

[output]
time_series = {{ every_steps = {every} }}
vtk = {{ enabled = false }}
png = {{ enabled = false }}
"#,
            dir = self.dir.display(),
            name = self
                .dir
                .file_name()
                .map(|n| n.to_string_lossy().to_string())
                .unwrap_or_default(),
            dx = self.dx,
            nx = self.nx,
            ny = ny,
            dem_dt = self.dem_dt,
            ratio = self.ratio,
            ramp = ramp,
            held = if hold { ", discs held" } else { "" },
            lb = lb,
            removal = self.removal_x,
            dy = dy,
            length = (self.nx - 1) as f64 * self.dx,
            height = ny as f64 * self.dx,
            rhof = p("RHOF")?,
            nu = p("NU")?,
            tau = p("TAU")?,
            dp = p("DP")?,
            ramp_s = ramp as f64 * self.dt_lb,
            rho_s = rho_s,
            dt_fraction = dt_fraction,
            gap = 2e-3 * r_max / d_mean * 1.01,
            bonds = bonds,
            rf = self.rad_factor()?,
            hold = hold,
            knd = knd,
            kskn = p("KSKN")?,
            fric = p("FRIC")?,
            cd = p("CD")?,
            ax = self.assembly_corner[0],
            ay = self.assembly_corner[1] - dy,
            aw = self.assembly_length,
            ah = self.height,
            assembly = assembly,
            duration = (ramp + lb) as f64 * self.dt_lb,
            every = (lb / samples).max(1),
        ))
    }

    /// erosim's DEM step is the fluid step over ceil(Δt/(dt_fraction·√(m_min/k_n)))
    /// substeps; this fraction gives the engine's `ratio` substeps, i.e. its DEM Δt.
    fn dt_fraction(&self, rho_s: f64, knd: f64, r_min: f64) -> f64 {
        let critical = crate::dem::disc_critical_time_step(rho_s, knd, 2.0 * r_min);
        self.dt_lb / (self.ratio as f64 * critical) * (1.0 + 1e-9)
    }

    /// The scenario's keys for the engine's DEM rules that erosim's defaults do not give:
    /// the `[grains]` lines (local damping) and the extra `contact` entries (the bond moment).
    fn dem_rule_keys(&self) -> anyhow::Result<(String, String)> {
        let rules = self.dem_rules()?;
        let mut dem_keys = String::new();
        if rules.local_damping > 0.0 {
            dem_keys += &format!("local_damping = {}\n", rules.local_damping);
        }
        let mut rolling = String::new();
        if rules.bond_rolling_ratio > 0.0 {
            rolling += &format!(", bond_rolling_ratio = {}", rules.bond_rolling_ratio);
        }
        if let Some(eta) = rules.bond_rolling_eta {
            rolling += &format!(", bond_rolling_eta = {eta}");
        }
        Ok((dem_keys, rolling))
    }

    /// Writes [`Self::erosim_scenario`] to `path`, with copies of `assembly.csv` and
    /// `bonds.csv` beside it (`<stem>.assembly.csv`, `<stem>.bonds.csv`).
    pub fn write_erosim_scenario(&self, path: &Path) -> anyhow::Result<()> {
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_else(|| "imported".into());
        let dir = path
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        std::fs::create_dir_all(dir)?;
        let (a, b) = (format!("{stem}.assembly.csv"), format!("{stem}.bonds.csv"));
        std::fs::copy(self.dir.join("assembly.csv"), dir.join(&a))
            .with_context(|| format!("copying {}", self.dir.join("assembly.csv").display()))?;
        std::fs::copy(self.dir.join("bonds.csv"), dir.join(&b))
            .with_context(|| format!("copying {}", self.dir.join("bonds.csv").display()))?;
        let text = self.erosim_scenario(&a, &b)?;
        crate::io::atomic::write_atomic(path, |w| {
            use std::io::Write;
            w.write_all(text.as_bytes())?;
            Ok(())
        })
    }
}
