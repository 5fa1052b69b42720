//! What a run writes and when: the output schedule, the series files (time series, hole
//! profiles, near-grain dissipation curves), the fields and pictures at their intervals,
//! and the end-of-run files (summary, near-grain mean, plots). File names: [`super::files`].

use std::path::PathBuf;

use super::files::{self, RunDir};
use super::plots::{energy_panels, erosion_panels};
use super::series;
use crate::diagnostics::breakage::LocatedBreak;
use crate::diagnostics::energy::{near_grain_fraction_at, near_grain_levels};
use crate::diagnostics::summary::Summary;
use crate::io::figure::{
    write_field_picture, write_panels, FieldFrame, GrainOverlay, PictureField,
};
use crate::io::time_series::CsvSeries;
use crate::io::vtk::{collection_xml, write_fields_vti, write_grains_vtp};
use crate::lbm::macroscopic::Fields;
use crate::lbm::Real;
use crate::scenario::config::Output;
use crate::scenario::Derived;
use crate::simulation::Simulation;

/// When the outputs fall due, in steps.
#[derive(Clone, Copy, Debug)]
pub struct Schedule {
    steps: u64,
    time_series_every: u64,
    vtk_every: Option<u64>,
    png_every: Option<u64>,
    checkpoint_every: Option<u64>,
    /// `grains.csv` (None: off).
    grains_every: Option<u64>,
    time_series_on: bool,
    vtk_on: bool,
    png_on: bool,
    /// Progress is reported at least this often.
    report_every: u64,
}

/// What is written at a step.
#[derive(Clone, Copy, Debug, Default)]
pub struct Due {
    pub time_series: bool,
    pub vtk: bool,
    pub png: bool,
    pub grains: bool,
}

impl Due {
    pub fn any(&self) -> bool {
        self.time_series || self.vtk || self.png || self.grains
    }
}

fn due(step: u64, every: Option<u64>) -> bool {
    every.is_some_and(|e| step.is_multiple_of(e))
}

impl Schedule {
    pub fn new(d: &Derived, out: &Output) -> Self {
        Schedule {
            steps: d.steps,
            time_series_every: d.time_series_every_steps,
            vtk_every: d.vtk_every_steps,
            png_every: d.png_every_steps,
            checkpoint_every: d.checkpoint_every_steps,
            grains_every: d.grains_every_steps,
            time_series_on: out.time_series.enabled,
            vtk_on: out.vtk.enabled,
            png_on: out.png.enabled,
            report_every: d.steps.div_ceil(1000).max(64),
        }
    }

    /// The first step after `step` at which something is written or reported: the next
    /// multiple of an output interval, of the report interval, or the end of the run.
    pub fn next_event(&self, step: u64) -> u64 {
        let next_multiple = |every: u64| (step / every + 1) * every;
        [
            Some(self.time_series_every),
            self.vtk_every,
            self.png_every,
            self.checkpoint_every,
            self.grains_every,
            Some(self.report_every),
        ]
        .into_iter()
        .flatten()
        .map(next_multiple)
        .fold(self.steps, u64::min)
    }

    /// What is written at the start of a run.
    pub fn at_start(&self) -> Due {
        Due {
            time_series: self.time_series_on,
            vtk: self.vtk_on && self.vtk_every.is_some(),
            png: self.png_on && self.png_every.is_some(),
            grains: self.grains_every.is_some(),
        }
    }

    /// What is written at `step` (everything that is on at the last step).
    pub fn at(&self, step: u64) -> Due {
        let last = step == self.steps;
        Due {
            time_series: self.time_series_on
                && (step.is_multiple_of(self.time_series_every) || last),
            vtk: self.vtk_on && (due(step, self.vtk_every) || last),
            png: self.png_on && (due(step, self.png_every) || last),
            grains: self.grains_every.is_some() && (due(step, self.grains_every) || last),
        }
    }

    /// Whether a checkpoint falls due at `step` (none at the last step: the run is done).
    pub fn checkpoint_at(&self, step: u64) -> bool {
        due(step, self.checkpoint_every) && step != self.steps
    }
}

/// The columns of `bond_breaks.csv` (docs/outputs.md): the sample time at which the bond
/// was located (s; a resume keeps the rows up to its checkpoint's time), the time it broke
/// (s), its contact point (m), 1 for a grain–wall bond, 1 when near the hole, the ids of
/// the two grains (twice the grain's for a wall bond).
const BOND_BREAK_COLUMNS: [&str; 8] = [
    "located_s",
    "time_s",
    "x_m",
    "y_m",
    "wall_bond",
    "near_hole",
    "grain_a",
    "grain_b",
];

/// The columns of `grains.csv` (docs/outputs.md): sample time (s), grain id, centre (m),
/// velocity (m/s), rotation (rad) and angular velocity (rad/s, counter-clockwise), radius
/// (m), 1 for a fixed grain, the hydrodynamic force (N/m) and torque (N) the fluid exerts
/// on it (as the DEM applies them over the next substeps, at the motion the fluid saw),
/// and the total force and torque of the last DEM evaluation (contacts, gravity and the
/// hydrodynamic ones).
const GRAIN_COLUMNS: [&str; 16] = [
    "time_s",
    "id",
    "x_m",
    "y_m",
    "vx_m_s",
    "vy_m_s",
    "theta_rad",
    "omega_rad_s",
    "radius_m",
    "fixed",
    "fx_hydro_n_m",
    "fy_hydro_n_m",
    "torque_hydro_n",
    "fx_n_m",
    "fy_n_m",
    "torque_n",
];

/// The outputs of a run being written.
pub struct Outputs {
    pub dir: RunDir,
    pub header: Vec<String>,
    series: CsvSeries,
    profiles: Option<CsvSeries>,
    /// The near-grain dissipation curves (coupled grains).
    near_grain: Option<CsvSeries>,
    /// Every broken bond, located against the hole (grains and `[erosion]`).
    bond_breaks: Option<CsvSeries>,
    /// Every grain at each `output.grains` sample.
    grains: Option<CsvSeries>,
    /// Their contact points (m) and regions, for the pictures.
    break_points: Vec<([f64; 2], bool)>,
    pub vtk_entries: Vec<(f64, String)>,
    pub grain_entries: Vec<(f64, String)>,
    /// Every file written so far, in order.
    pub files: Vec<PathBuf>,
    title: String,
    /// The time-series rows written so far (for the summary and the plots).
    pub rows: Vec<Vec<f64>>,
}

impl Outputs {
    /// Opens the series files of a run of `sim` in `dir`: created with their headers, or
    /// (`resuming`) opened to append after the rows a resume kept.
    pub fn open<T: Real>(dir: RunDir, sim: &Simulation<T>, resuming: bool) -> anyhow::Result<Self> {
        let open = |name: &str, head: &[String]| {
            let path = dir.file(name);
            if resuming {
                CsvSeries::append(&path)
            } else {
                CsvSeries::create(&path, head)
            }
        };
        let header = series::header(
            sim.resolved.disks.len(),
            sim.resolved.scenario.output.probes.len(),
            sim.grains.is_some(),
            sim.erosion.is_some(),
        );
        let series = open(files::TIME_SERIES, &header)?;
        let mut files = vec![dir.file(files::TIME_SERIES)];
        let profiles = match &sim.resolved.erosion {
            Some(e) if e.save_profiles => Some(open(
                files::PROFILES,
                &["time_s".into(), "y_m".into(), "ux_m_s".into()],
            )?),
            _ => None,
        };
        if profiles.is_some() {
            files.push(dir.file(files::PROFILES));
        }
        let near_grain = match sim.hydrodynamic_disks() {
            Some(_) => Some(open(
                files::NEAR_GRAIN,
                &[
                    "time_s".into(),
                    "d_limit_over_d_mean".into(),
                    "d_limit_m".into(),
                    "dissipation_fraction".into(),
                ],
            )?),
            None => None,
        };
        if near_grain.is_some() {
            files.push(dir.file(files::NEAR_GRAIN));
        }
        let mut break_points = Vec::new();
        let bond_breaks = match (&sim.grains, &sim.erosion) {
            (Some(_), Some(_)) => {
                if resuming {
                    // The rows the resume kept (x, y, near_hole in columns 2, 3, 5).
                    for r in dir.read_rows(files::BOND_BREAKS)? {
                        if let [_, _, x, y, _, near, ..] = r[..] {
                            break_points.push(([x, y], near != 0.0));
                        }
                    }
                }
                let head: Vec<String> = BOND_BREAK_COLUMNS.iter().map(|c| c.to_string()).collect();
                files.push(dir.file(files::BOND_BREAKS));
                Some(open(files::BOND_BREAKS, &head)?)
            }
            _ => None,
        };
        let grains = match (&sim.grains, sim.resolved.derived.grains_every_steps) {
            (Some(_), Some(_)) => {
                let head: Vec<String> = GRAIN_COLUMNS.iter().map(|c| c.to_string()).collect();
                files.push(dir.file(files::GRAINS_CSV));
                Some(open(files::GRAINS_CSV, &head)?)
            }
            _ => None,
        };
        Ok(Outputs {
            header,
            series,
            profiles,
            near_grain,
            bond_breaks,
            grains,
            break_points,
            vtk_entries: Vec::new(),
            grain_entries: Vec::new(),
            files,
            title: sim.resolved.scenario.name.clone(),
            rows: Vec::new(),
            dir,
        })
    }

    /// Writes what is due at the present step of `sim`, and the bonds `breaks` located at
    /// this step.
    pub fn write<T: Real>(
        &mut self,
        sim: &Simulation<T>,
        due: Due,
        fields: &Fields,
        breaks: &[LocatedBreak],
    ) -> anyhow::Result<()> {
        if let Some(w) = &mut self.bond_breaks {
            for b in breaks {
                let (p, ids) = (b.bond.point, b.bond.ids);
                w.push(&[
                    sim.time_s(),
                    b.bond.time_s,
                    p[0],
                    p[1],
                    f64::from(u8::from(b.bond.wall)),
                    f64::from(u8::from(b.near_hole)),
                    f64::from(ids[0]),
                    f64::from(ids[1]),
                ])?;
                self.break_points.push((p, b.near_hole));
            }
        }
        if due.time_series {
            self.sample(sim, fields)?;
        }
        if let (true, Some(csv), Some(dem)) = (due.grains, &mut self.grains, &sim.grains) {
            let hydro =
                crate::diagnostics::energy::grain_hydrodynamics(dem, sim.fluid_model.coupling());
            let g = &dem.grains;
            for (k, h) in hydro.iter().enumerate() {
                csv.push(&[
                    sim.time_s(),
                    f64::from(g.id[k]),
                    g.pos[k][0],
                    g.pos[k][1],
                    g.vel[k][0],
                    g.vel[k][1],
                    g.theta[k],
                    g.omega[k],
                    g.radius[k],
                    f64::from(u8::from(g.fixed[k])),
                    h.force[0],
                    h.force[1],
                    h.torque,
                    g.force[k][0],
                    g.force[k][1],
                    g.torque[k],
                ])?;
            }
        }
        self.fields(sim, due.vtk, due.png, fields)
    }

    /// Writes a time-series row (and the hole profile) and keeps it.
    fn sample<T: Real>(&mut self, sim: &Simulation<T>, fields: &Fields) -> anyhow::Result<()> {
        let row = series::sample(sim, fields);
        self.series.push(&row)?;
        self.rows.push(row);
        if let Some(p) = &mut self.profiles {
            let profile = sim.hole_profile(fields);
            for (y, u) in profile.y_m.iter().zip(&profile.ux_m_s) {
                p.push(&[sim.time_s(), *y, *u])?;
            }
        }
        Ok(())
    }

    fn fields<T: Real>(
        &mut self,
        sim: &Simulation<T>,
        vtk: bool,
        png: bool,
        fields: &Fields,
    ) -> anyhow::Result<()> {
        if vtk {
            self.vtk(sim, fields)?;
        }
        if png {
            self.pictures(sim, fields)?;
        }
        if let (true, Some(series)) = (vtk || png, &mut self.near_grain) {
            if let Some(curve) = sim.near_grain_curve(fields) {
                let (t, d) = (sim.time_s(), sim.initial_mean_diameter_m);
                for (level, frac) in near_grain_levels().iter().zip(curve) {
                    series.push(&[t, *level, level * d, frac])?;
                }
            }
        }
        Ok(())
    }

    /// The fields (and the grains) as VTK files, with their ParaView collections.
    fn vtk<T: Real>(&mut self, sim: &Simulation<T>, fields: &Fields) -> anyhow::Result<()> {
        let (step, t, r) = (sim.steps(), sim.time_s(), &sim.resolved);
        let name = files::fields_vti(step);
        let path = self.dir.file(&name);
        write_fields_vti(
            &path,
            fields,
            &r.units,
            r.derived.first_node_m,
            t,
            &self.title,
        )?;
        self.vtk_entries.push((t, name));
        self.files.push(path);
        crate::io::atomic::write_string_atomic(
            &self.dir.file(files::FIELDS_PVD),
            &collection_xml(&self.vtk_entries),
        )?;
        if let Some(dem) = &sim.grains {
            let name = files::grains_vtp(step);
            let path = self.dir.file(&name);
            let hydro =
                crate::diagnostics::energy::grain_hydrodynamics(dem, sim.fluid_model.coupling());
            write_grains_vtp(&path, dem, &hydro, t, &self.title)?;
            self.grain_entries.push((t, name));
            self.files.push(path);
            crate::io::atomic::write_string_atomic(
                &self.dir.file(files::GRAINS_PVD),
                &collection_xml(&self.grain_entries),
            )?;
        }
        Ok(())
    }

    /// The speed and dissipation pictures; none at step 0 (the fluid starts at rest and the
    /// grains enter the lattice at the first step, so there is nothing to see).
    fn pictures<T: Real>(&mut self, sim: &Simulation<T>, fields: &Fields) -> anyhow::Result<()> {
        let (step, t, r) = (sim.steps(), sim.time_s(), &sim.resolved);
        if step == 0 {
            return Ok(());
        }
        let overlay = || {
            sim.grains.as_ref().map(|dem| GrainOverlay {
                grains: &dem.grains,
                hydrodynamic_radius_ratio: sim.hydrodynamic_radius_ratio(),
                bond_breaks: &self.break_points,
            })
        };
        for (field, name, title) in [
            (
                PictureField::Speed,
                files::speed_png(step),
                format!("{} — t = {t:.3} s", self.title),
            ),
            (
                PictureField::Dissipation,
                files::dissipation_png(step),
                format!("{} — viscous dissipation, t = {t:.3} s", self.title),
            ),
        ] {
            let frame = FieldFrame {
                units: &r.units,
                first_node_m: r.derived.first_node_m,
                title: &title,
                format: r.scenario.output.figure_format,
            };
            let written =
                write_field_picture(&self.dir.file(&name), field, fields, &frame, overlay())?;
            self.files.push(written);
        }
        Ok(())
    }

    /// The end-of-run files after `summary` was computed from the rows: the near-grain
    /// mean (its figures go into the summary), `summary.json`, and the plots.
    pub fn finish<T: Real>(
        &mut self,
        sim: &Simulation<T>,
        summary: &mut Summary,
    ) -> anyhow::Result<()> {
        if self.near_grain.take().is_some() {
            if let Some(mean) = self.write_near_grain_mean(sim.initial_mean_diameter_m)? {
                summary.energy.near_grain_fraction_third_d =
                    near_grain_fraction_at(&mean, 1.0 / 3.0);
                summary.energy.near_grain_fraction_d = near_grain_fraction_at(&mean, 1.0);
                self.files.push(self.dir.file(files::NEAR_GRAIN_MEAN));
            }
        }
        self.dir.write_json(files::SUMMARY, summary)?;
        self.files.push(self.dir.file(files::SUMMARY));
        let format = sim.resolved.scenario.output.figure_format;
        if self.rows.len() > 1 {
            let path = self.dir.file(files::ENERGY_PNG);
            let title = format!("{} — energy", self.title);
            let panels = energy_panels(&self.header, &self.rows);
            self.files
                .push(write_panels(&path, format, &title, &panels)?);
        }
        if sim.erosion.is_some() && self.rows.len() > 1 {
            let path = self.dir.file(files::EROSION_PNG);
            let title = format!("{} — erosion", self.title);
            let panels = erosion_panels(&self.header, &self.rows);
            self.files
                .push(write_panels(&path, format, &title, &panels)?);
        }
        Ok(())
    }

    /// Averages the near-grain curves of `near_grain_dissipation.csv` over the saved times
    /// into `near_grain_dissipation_mean.csv`; returns (d_limit/d_mean, mean fraction)
    /// pairs, None when no curve was saved.
    fn write_near_grain_mean(&self, d_mean: f64) -> anyhow::Result<Option<Vec<(f64, f64)>>> {
        let mut sums: Vec<(f64, f64, usize)> = Vec::new();
        for v in self.dir.read_rows(files::NEAR_GRAIN)? {
            if v.len() != 4 {
                continue;
            }
            match sums.iter_mut().find(|(l, _, _)| (*l - v[1]).abs() < 1e-9) {
                Some(s) => {
                    s.1 += v[3];
                    s.2 += 1;
                }
                None => sums.push((v[1], v[3], 1)),
            }
        }
        if sums.is_empty() {
            return Ok(None);
        }
        let mean: Vec<(f64, f64)> = sums.iter().map(|(l, s, n)| (*l, s / *n as f64)).collect();
        self.dir.write_csv(
            files::NEAR_GRAIN_MEAN,
            &[
                "d_limit_over_d_mean",
                "d_limit_m",
                "mean_dissipation_fraction",
                "times",
            ],
            mean.iter().zip(&sums).map(|((l, f), (_, _, n))| {
                vec![
                    l.to_string(),
                    (l * d_mean).to_string(),
                    f.to_string(),
                    n.to_string(),
                ]
            }),
        )?;
        Ok(Some(mean))
    }
}
