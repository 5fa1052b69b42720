//! Invalid scenarios: one test per rule, each checking that the error names the offending
//! key (and, for parse errors, the unknown field). Valid variants check the rule is not
//! over-eager.

use std::path::Path;

use erosim::scenario::{resolve, Resolved, Scenario, ScenarioError, CHANNEL_SCENARIO};

fn edited(edit: impl FnOnce(&mut toml::Table)) -> Result<Resolved, ScenarioError> {
    let mut t: toml::Table = toml::from_str(CHANNEL_SCENARIO).unwrap();
    edit(&mut t);
    let text = toml::to_string(&t).unwrap();
    let sc = Scenario::from_toml_str(&text, "test")?;
    resolve(&sc, Path::new("."), Some(1))
}

fn table<'a>(t: &'a mut toml::Table, path: &[&str]) -> &'a mut toml::Table {
    let mut cur = t;
    for p in path {
        cur = cur
            .entry(p.to_string())
            .or_insert_with(|| toml::Value::Table(Default::default()))
            .as_table_mut()
            .unwrap();
    }
    cur
}

fn set(t: &mut toml::Table, path: &[&str], key: &str, v: impl Into<toml::Value>) {
    table(t, path).insert(key.into(), v.into());
}

fn side(t: &mut toml::Table, s: &str, text: &str) {
    let v: toml::Value =
        toml::from_str::<toml::Table>(&format!("x = {text}")).unwrap()["x"].clone();
    table(t, &["boundaries"]).insert(s.into(), v);
}

/// Resolves the default scenario, edited, in a folder holding `files` (name, content).
fn with_files(
    files: &[(&str, &str)],
    edit: impl FnOnce(&mut toml::Table),
) -> Result<Resolved, ScenarioError> {
    let dir = tempfile::tempdir().unwrap();
    for (name, text) in files {
        std::fs::write(dir.path().join(name), text).unwrap();
    }
    let mut t: toml::Table = toml::from_str(CHANNEL_SCENARIO).unwrap();
    edit(&mut t);
    let sc = Scenario::from_toml_str(&toml::to_string(&t).unwrap(), "test")?;
    resolve(&sc, dir.path(), Some(1))
}

#[track_caller]
fn expect_key(r: Result<Resolved, ScenarioError>, key: &str) -> String {
    match r {
        Ok(_) => panic!("expected an error naming `{key}`, the scenario was accepted"),
        Err(e) => {
            let msg = e.to_string();
            assert_eq!(e.key(), Some(key), "error names the wrong key: {msg}");
            assert!(msg.contains(key), "message does not name `{key}`: {msg}");
            msg
        }
    }
}

#[track_caller]
fn expect_parse_error(r: Result<Resolved, ScenarioError>, word: &str) {
    match r {
        Err(e @ ScenarioError::Parse { .. }) => assert!(
            e.to_string().contains(word),
            "parse error does not mention `{word}`: {e}"
        ),
        Err(e) => panic!("expected a parse error, got {e}"),
        Ok(_) => panic!("expected a parse error mentioning `{word}`"),
    }
}

#[test]
fn builtin_default_is_valid() {
    let r = edited(|_| {}).unwrap();
    assert_eq!((r.derived.nx, r.derived.ny), (251, 100));
    assert_eq!(r.disks.len(), 3);
}

#[test]
fn unknown_top_level_key() {
    expect_parse_error(edited(|t| set(t, &[], "viscosity", 1.0)), "viscosity");
}

#[test]
fn unknown_key_in_a_section() {
    expect_parse_error(edited(|t| set(t, &["domain"], "lenght_m", 1.0)), "lenght_m");
}

#[test]
fn unknown_side_type() {
    expect_parse_error(edited(|t| side(t, "top", "{ type = \"slip\" }")), "slip");
}

#[test]
fn unknown_key_in_a_side() {
    expect_parse_error(
        edited(|t| side(t, "top", "{ type = \"wall\", speed = 1.0 }")),
        "speed",
    );
}

#[test]
fn tau_must_exceed_one_half() {
    let msg = expect_key(
        edited(|t| set(t, &["numerics"], "tau", 0.5)),
        "numerics.tau",
    );
    assert!(msg.contains("> 0.5"), "{msg}");
}

#[test]
fn time_step_must_be_positive() {
    expect_key(
        edited(|t| {
            table(t, &["numerics"]).remove("tau");
            set(t, &["numerics"], "time_step_s", -1e-4);
        }),
        "numerics.time_step_s",
    );
}

#[test]
fn tau_and_time_step_are_exclusive() {
    expect_key(
        edited(|t| set(t, &["numerics"], "time_step_s", 1e-4)),
        "numerics.time_step_s",
    );
}

#[test]
fn time_step_sets_tau() {
    let r = edited(|t| {
        table(t, &["numerics"]).remove("tau");
        set(t, &["numerics"], "time_step_s", 8e-4 / 3.0);
    })
    .unwrap();
    assert!((r.derived.tau - 1.0).abs() < 1e-12);
}

#[test]
fn viscosity_must_be_positive() {
    expect_key(
        edited(|t| set(t, &["fluid"], "kinematic_viscosity_m2_s", -1e-6)),
        "fluid.kinematic_viscosity_m2_s",
    );
}

#[test]
fn density_must_be_positive() {
    expect_key(
        edited(|t| set(t, &["fluid"], "density_kg_m3", 0.0)),
        "fluid.density_kg_m3",
    );
}

#[test]
fn domain_length_must_be_positive() {
    expect_key(
        edited(|t| set(t, &["domain"], "length_m", -0.01)),
        "domain.length_m",
    );
}

#[test]
fn resolution_too_coarse() {
    expect_key(
        edited(|t| {
            set(t, &["resolution"], "h_m", 0.003);
            t.remove("obstacles");
        }),
        "domain.height_m",
    );
}

#[test]
fn h_and_cells_per_length_are_exclusive() {
    expect_key(
        edited(|t| set(t, &["resolution"], "cells_per_length", 17.0)),
        "resolution.cells_per_length",
    );
}

#[test]
fn cells_per_length_needs_reference_length() {
    expect_key(
        edited(|t| {
            table(t, &["resolution"]).remove("h_m");
            set(t, &["resolution"], "cells_per_length", 20.0);
        }),
        "resolution.reference_length_m",
    );
}

#[test]
fn cells_per_length_sets_h() {
    let r = edited(|t| {
        table(t, &["resolution"]).remove("h_m");
        set(t, &["resolution"], "cells_per_length", 20.0);
        set(t, &["resolution"], "reference_length_m", 8e-4);
    })
    .unwrap();
    assert!((r.units.h - 4e-5).abs() < 1e-18);
    assert!((r.derived.reynolds_length_m - 8e-4).abs() < 1e-18);
}

#[test]
fn magic_parameter_must_be_positive() {
    expect_key(
        edited(|t| set(t, &["numerics"], "magic_parameter", 0.0)),
        "numerics.magic_parameter",
    );
}

/// Λ = 1e300 was accepted (τ⁻ ≈ 2.5e299): Λ lies in (0, 1].
#[test]
fn magic_parameter_keeps_tau_minus_finite() {
    for v in [1e300, 1.5, f64::INFINITY] {
        let msg = expect_key(
            edited(|t| {
                set(t, &["numerics"], "collision", "trt");
                set(t, &["numerics"], "magic_parameter", v)
            }),
            "numerics.magic_parameter",
        );
        assert!(msg.contains("(0, 1]"), "{msg}");
    }
    assert!(edited(|t| set(t, &["numerics"], "magic_parameter", 1.0)).is_ok());
}

/// The lattice energy balance measures pairs of steps: an interval below 2 is refused.
#[test]
fn lattice_energy_interval_holds_a_pair_of_steps() {
    for v in [0i64, 1] {
        let msg = expect_key(
            edited(|t| set(t, &["output"], "lattice_energy_every_steps", v)),
            "output.lattice_energy_every_steps",
        );
        assert!(msg.contains("≥ 2"), "{msg}");
    }
    assert!(edited(|t| set(t, &["output"], "lattice_energy_every_steps", 2)).is_ok());
}

#[test]
fn max_mach_must_be_below_one() {
    expect_key(
        edited(|t| set(t, &["numerics"], "max_mach", 1.5)),
        "numerics.max_mach",
    );
}

#[test]
fn mach_estimate_above_limit_is_refused() {
    let msg = expect_key(
        edited(|t| side(t, "left", "{ type = \"pressure\", pressure_pa = 1.0 }")),
        "numerics.max_mach",
    );
    assert!(msg.contains("Mach"), "{msg}");
}

#[test]
fn mach_limit_can_be_raised_explicitly() {
    let r = edited(|t| {
        side(t, "left", "{ type = \"pressure\", pressure_pa = 1.0 }");
        set(t, &["numerics"], "max_mach", 0.9);
    });
    assert!(r.is_ok());
}

#[test]
fn periodic_sides_come_in_pairs() {
    expect_key(
        edited(|t| side(t, "left", "{ type = \"periodic\" }")),
        "boundaries.left.type",
    );
}

#[test]
fn adjacent_open_sides_are_refused() {
    expect_key(
        edited(|t| side(t, "bottom", "{ type = \"pressure\", pressure_pa = 0.0 }")),
        "boundaries.bottom.type",
    );
}

#[test]
fn wall_may_only_slide_along_itself() {
    expect_key(
        edited(|t| side(t, "top", "{ type = \"wall\", velocity_m_s = [0.0, 0.001] }")),
        "boundaries.top.velocity_m_s[1]",
    );
}

#[test]
fn velocity_side_needs_mean_or_max() {
    expect_key(
        edited(|t| side(t, "left", "{ type = \"velocity\" }")),
        "boundaries.left.mean_m_s",
    );
}

#[test]
fn velocity_side_mean_and_max_are_exclusive() {
    expect_key(
        edited(|t| {
            side(
                t,
                "left",
                "{ type = \"velocity\", mean_m_s = 1e-3, max_m_s = 2e-3 }",
            )
        }),
        "boundaries.left.max_m_s",
    );
}

#[test]
fn parabolic_profile_needs_walls() {
    expect_key(
        edited(|t| {
            side(
                t,
                "left",
                "{ type = \"velocity\", profile = \"parabolic\", mean_m_s = 1e-3 }",
            );
            side(t, "top", "{ type = \"periodic\" }");
            side(t, "bottom", "{ type = \"periodic\" }");
        }),
        "boundaries.left.profile",
    );
}

#[test]
fn parabolic_profile_between_walls_is_valid() {
    let r = edited(|t| {
        side(
            t,
            "left",
            "{ type = \"velocity\", profile = \"parabolic\", mean_m_s = 1e-3 }",
        )
    })
    .unwrap();
    assert!((r.derived.max_velocity_estimate_m_s - 1.5e-3).abs() < 1e-15);
}

#[test]
fn obstacle_outside_domain() {
    expect_key(
        edited(|t| {
            let d = &mut table(t, &["obstacles"])["disks"].as_array_mut().unwrap()[0];
            d.as_table_mut()
                .unwrap()
                .insert("x_m".into(), 0.0099.into());
        }),
        "obstacles.disks[0]",
    );
}

#[test]
fn obstacle_too_small_to_be_resolved() {
    expect_key(
        edited(|t| {
            let d = &mut table(t, &["obstacles"])["disks"].as_array_mut().unwrap()[0];
            d.as_table_mut()
                .unwrap()
                .insert("radius_m".into(), 1e-6.into());
        }),
        "obstacles.disks[0].radius_m",
    );
}

#[test]
fn obstacle_on_open_boundary() {
    expect_key(
        edited(|t| {
            let d = &mut table(t, &["obstacles"])["disks"].as_array_mut().unwrap()[0];
            d.as_table_mut()
                .unwrap()
                .insert("x_m".into(), 0.00042.into());
        }),
        "obstacles.disks[0]",
    );
}

#[test]
fn obstacle_csv_missing_column() {
    let files = [("d.csv", "x_m,y_m,r\n0.003,0.002,0.0004\n")];
    let e = with_files(&files, |t| set(t, &["obstacles"], "csv", "d.csv")).unwrap_err();
    assert_eq!(e.key(), Some("obstacles.csv"));
    assert!(e.to_string().contains("radius_m"), "{e}");
}

#[test]
fn obstacle_csv_is_read() {
    let files = [(
        "d.csv",
        "x_m,y_m,radius_m\n0.008,0.002,0.0003\n0.009,0.001,0.0002\n",
    )];
    let r = with_files(&files, |t| set(t, &["obstacles"], "csv", "d.csv")).unwrap();
    assert_eq!(r.disks.len(), 5);
    assert!(r.solid.contains(&4));
}

#[test]
fn run_length_is_required() {
    expect_key(
        edited(|t| {
            t.insert("run".into(), toml::Value::Table(Default::default()));
        }),
        "run",
    );
}

#[test]
fn duration_and_steps_are_exclusive() {
    expect_key(edited(|t| set(t, &["run"], "steps", 10)), "run.steps");
}

#[test]
fn output_interval_in_seconds_or_steps_not_both() {
    expect_key(
        edited(|t| set(t, &["output", "vtk"], "every_steps", 10)),
        "output.vtk.every_steps",
    );
}

#[test]
fn output_interval_must_be_positive() {
    expect_key(
        edited(|t| set(t, &["output", "png"], "every_s", -1.0)),
        "output.png.every_s",
    );
}

// ----- [grains] -----

const GRAINS: &str = r#"
[grains]
assembly = { x_m = 0.001, y_m = 0.0, width_m = 0.002, height_m = 0.001, d_mean_m = 4.72e-4 }
"#;

fn with_grains(edit: impl FnOnce(&mut toml::Table)) -> Result<Resolved, ScenarioError> {
    edited(|t| {
        let g: toml::Table = toml::from_str(GRAINS).unwrap();
        t.insert("grains".into(), g["grains"].clone());
        t.remove("obstacles");
        edit(t);
    })
}

#[test]
fn grains_section_resolves_with_substeps() {
    let r = with_grains(|_| {}).unwrap();
    let g = r.derived.grains.unwrap();
    assert!(g.substeps >= 1 && g.time_step_s * g.substeps as f64 - r.units.dt < 1e-15);
    assert!(g.time_step_s <= 0.1 * g.critical_time_step_s * (1.0 + 1e-12));
}

#[test]
fn grain_density_must_be_positive() {
    expect_key(
        with_grains(|t| set(t, &["grains"], "density_kg_m3", -1.0)),
        "grains.density_kg_m3",
    );
}

#[test]
fn size_ratio_must_be_at_least_one() {
    expect_key(
        with_grains(|t| set(t, &["grains", "assembly"], "size_ratio", 0.9)),
        "grains.assembly.size_ratio",
    );
}

#[test]
fn friction_angle_must_lie_below_ninety() {
    expect_key(
        with_grains(|t| set(t, &["grains", "contact"], "friction_angle_deg", 90.0)),
        "grains.contact.friction_angle_deg",
    );
    expect_key(
        with_grains(|t| set(t, &["grains", "contact"], "friction_angle_deg", -1.0)),
        "grains.contact.friction_angle_deg",
    );
}

#[test]
fn cohesion_must_not_be_negative() {
    expect_key(
        with_grains(|t| set(t, &["grains", "contact"], "cohesion_n_over_d_n_m", -0.1)),
        "grains.contact.cohesion_n_over_d_n_m",
    );
    expect_key(
        with_grains(|t| set(t, &["grains", "contact"], "cohesion_s_over_d_n_m", -0.1)),
        "grains.contact.cohesion_s_over_d_n_m",
    );
}

#[test]
fn dt_fraction_must_lie_in_unit_interval() {
    expect_key(
        with_grains(|t| set(t, &["grains"], "dt_fraction", 1.5)),
        "grains.dt_fraction",
    );
}

#[test]
fn fluid_velocity_must_be_a_known_scheme() {
    let r = with_grains(|t| set(t, &["grains"], "fluid_velocity", "two_steps"));
    expect_parse_error(r, "fluid_velocity");
    let r = with_grains(|t| set(t, &["grains"], "fluid_velocity", "two_steps"));
    expect_parse_error(r, "odd_even_filtered");
    for ok in ["step_mean", "odd_even_filtered"] {
        assert!(with_grains(|t| set(t, &["grains"], "fluid_velocity", ok)).is_ok());
    }
}

#[test]
fn restitution_must_lie_in_unit_interval() {
    expect_key(
        with_grains(|t| set(t, &["grains"], "restitution", 0.0)),
        "grains.restitution",
    );
}

#[test]
fn assembly_must_lie_inside_the_domain() {
    expect_key(
        with_grains(|t| set(t, &["grains", "assembly"], "x_m", 0.009)),
        "grains.assembly",
    );
    expect_key(
        with_grains(|t| set(t, &["grains", "assembly"], "y_m", -0.001)),
        "grains.assembly.y_m",
    );
}

#[test]
fn assembly_needs_a_source() {
    expect_key(
        with_grains(|t| {
            table(t, &["grains", "assembly"]).remove("d_mean_m");
        }),
        "grains.assembly.d_mean_m",
    );
    expect_key(
        with_grains(|t| set(t, &["grains", "assembly"], "csv", "a.csv")),
        "grains.assembly.csv",
    );
}

/// `[grains]` with the assembly read from `a.csv`.
fn grains_from_csv(t: &mut toml::Table) {
    let g: toml::Table = toml::from_str(GRAINS).unwrap();
    t.insert("grains".into(), g["grains"].clone());
    table(t, &["grains", "assembly"]).remove("d_mean_m");
    set(t, &["grains", "assembly"], "csv", "a.csv");
}

#[test]
fn negative_radius_in_assembly_file_is_refused() {
    let files = [("a.csv", "id,x_m,y_m,r_m\n0,0.0005,0.0005,-2e-4\n")];
    let e = with_files(&files, grains_from_csv).unwrap_err();
    assert_eq!(e.key(), Some("grains.assembly.csv"));
    assert!(e.to_string().contains("r_m"), "{e}");
}

#[test]
fn grains_overlapping_fixed_disks_are_refused() {
    // One grain at (0.003, 0.0018) m in domain coordinates, on top of the first disk.
    let files = [("a.csv", "id,x_m,y_m,r_m\n0,0.001,0.0008,2e-4\n")];
    let e = with_files(&files, |t| {
        grains_from_csv(t);
        set(t, &["grains", "assembly"], "y_m", 0.001);
        set(t, &["grains", "assembly"], "x_m", 0.002);
    })
    .unwrap_err();
    assert_eq!(e.key(), Some("grains.assembly"), "{e}");
    assert!(e.to_string().contains("obstacles.disks[0]"), "{e}");
}

#[test]
fn unknown_grain_key_is_refused() {
    expect_parse_error(
        with_grains(|t| set(t, &["grains", "contact"], "stiffness", 1.0)),
        "stiffness",
    );
}

#[test]
fn ramp_time_must_not_be_negative() {
    expect_key(
        edited(|t| set(t, &["boundaries"], "ramp_s", -1.0)),
        "boundaries.ramp_s",
    );
}

/// Grain–wall cohesions: unset, the law has none of its own (the grain–grain values
/// serve); one set, the other takes the grain–grain value; a negative one is refused with
/// its key.
#[test]
fn wall_cohesion_keys() {
    let law = |r: Resolved| r.grains.unwrap().law.wall_cohesion_per_d;
    assert_eq!(law(with_grains(|_| {}).unwrap()), None);
    let r = with_grains(|t| {
        set(t, &["grains", "contact"], "cohesion_s_over_d_n_m", 0.3);
        set(t, &["grains", "contact"], "wall_cohesion_n_over_d_n_m", 2.0);
    })
    .unwrap();
    assert_eq!(law(r), Some([2.0, 0.3]));
    expect_key(
        with_grains(|t| {
            set(
                t,
                &["grains", "contact"],
                "wall_cohesion_s_over_d_n_m",
                -1.0,
            )
        }),
        "grains.contact.wall_cohesion_s_over_d_n_m",
    );
}

// Issue 18: values once accepted silently. Each test fails on the code before it.

/// `body_force_n_m3 = [1, 0, 0]` lost its third value; every (x, y) key takes exactly two.
#[test]
fn vectors_take_exactly_two_values() {
    for (path, key) in [
        (&["fluid"][..], "body_force_n_m3"),
        (&["initial"][..], "velocity_m_s"),
    ] {
        let r = edited(|t| {
            set(
                t,
                path,
                key,
                toml::Value::Array(vec![1.0.into(), 0.0.into(), 0.0.into()]),
            )
        });
        expect_parse_error(r, key);
        let r = edited(|t| set(t, path, key, toml::Value::Array(vec![1.0.into()])));
        expect_parse_error(r, "two numbers");
    }
    let r = with_grains(|t| {
        set(
            t,
            &["grains"],
            "gravity_m_s2",
            toml::Value::Array(vec![0.0.into(), (-9.81).into(), 0.0.into()]),
        )
    });
    expect_parse_error(r, "gravity_m_s2");
}

/// ρ₀ = 1e300 ran with a balance error of 137; densities lie in physical ranges.
#[test]
fn densities_lie_in_physical_ranges() {
    for v in [1e300, 1e-6] {
        let msg = expect_key(
            edited(|t| set(t, &["fluid"], "density_kg_m3", v)),
            "fluid.density_kg_m3",
        );
        assert!(msg.contains("25000"), "{msg}");
        expect_key(
            with_grains(|t| set(t, &["grains"], "density_kg_m3", v)),
            "grains.density_kg_m3",
        );
    }
    assert!(edited(|t| set(t, &["fluid"], "density_kg_m3", 13_546.0)).is_ok());
}

/// `duration_s = 1e300` was capped at u64::MAX steps without a word.
#[test]
fn durations_that_overflow_the_step_count_are_refused() {
    let msg = expect_key(
        edited(|t| set(t, &["run"], "duration_s", 1e300)),
        "run.duration_s",
    );
    assert!(msg.contains("2⁵³"), "{msg}");
    expect_key(
        edited(|t| set(t, &["output", "vtk"], "every_s", 1e300)),
        "output.vtk.every_s",
    );
}

/// Control characters in `name` went into files and plots.
#[test]
fn names_without_control_characters() {
    for bad in ["a\nb", "tab\there", "esc\u{1b}[31m"] {
        expect_key(
            edited(|t| {
                t.insert("name".into(), bad.into());
            }),
            "name",
        );
    }
    assert!(edited(|t| {
        t.insert("name".into(), "Hole — C/d = 0.5 N/m".into());
    })
    .is_ok());
}

/// A band wider than the assembly: check said ≈ 46 grains, the run had none.
#[test]
fn a_removal_band_must_leave_grains() {
    let band = |t: &mut toml::Table, y: f64, w: f64| {
        let b = table(t, &["grains", "assembly", "remove_band"]);
        b.insert("y_m".into(), y.into());
        b.insert("width_m".into(), w.into());
    };
    let r = with_grains(|t| band(t, 0.0005, 0.01));
    let msg = expect_key(r, "grains.assembly.remove_band.width_m");
    assert!(msg.contains("no grain would remain"), "{msg}");
    // A band over a third of the height leaves about two thirds of the estimate.
    let all = with_grains(|_| {}).unwrap().derived.grains.unwrap().grains as f64;
    let r = with_grains(|t| band(t, 0.0005, 0.0004)).unwrap();
    let h = r.scenario.grains.as_ref().unwrap().assembly.height_m;
    let left = r.derived.grains.unwrap().grains as f64;
    assert!(
        (left - (all * (1.0 - 0.0004 / h)).round()).abs() <= 1.0,
        "{left} of {all}"
    );
}

/// `grains.min_bonds` prunes the bonds made at the start: without them it has nothing to
/// prune, and a disc has at most about six neighbours.
#[test]
fn min_bonds_needs_bonds_made_at_the_start() {
    let msg = expect_key(
        with_grains(|t| set(t, &["grains"], "min_bonds", 2)),
        "grains.min_bonds",
    );
    assert!(msg.contains("bond_at_start"), "{msg}");
    let msg = expect_key(
        with_grains(|t| {
            set(t, &["grains"], "bond_at_start", true);
            set(t, &["grains"], "min_bonds", 7);
        }),
        "grains.min_bonds",
    );
    assert!(msg.contains("[0, 6]"), "{msg}");
    assert!(with_grains(|t| {
        set(t, &["grains"], "bond_at_start", true);
        set(t, &["grains"], "min_bonds", 3);
    })
    .is_ok());
}

/// `size_ratio = 1000` made grains of 0.01 h that the fluid cannot see.
#[test]
fn coupled_grains_must_be_resolved_by_the_lattice() {
    let msg = expect_key(
        with_grains(|t| {
            set(t, &["grains"], "coupled", true);
            set(t, &["grains", "assembly"], "size_ratio", 1000.0);
        }),
        "grains.assembly.size_ratio",
    );
    assert!(msg.contains("half a lattice spacing"), "{msg}");
}

/// Duplicate ids, and coincident or overlapping grains, in an assembly file: the fluid
/// "diverged" later, or nothing was said.
#[test]
fn assembly_files_with_duplicate_ids_or_overlaps_are_refused() {
    for (rows, words) in [
        (
            "0,0.0005,0.0005,2e-4\n0,0.0012,0.0005,2e-4\n",
            &["row 2, column `id`", "row 1"][..],
        ),
        (
            "0,0.0005,0.0005,2e-4\n1,0.0005,0.0005,2e-4\n",
            &["row 2", "same position", "row 1"][..],
        ),
        (
            "0,0.0005,0.0005,2e-4\n1,0.0008,0.0005,2e-4\n",
            &["row 2", "overlaps by 50.0 %"][..],
        ),
        (
            "0,0.0005,0.0005,2e-4\n1,0.0009,abc,2e-4\n",
            &["row 2, column `y_m`: `abc` is not a number"][..],
        ),
        ("", &["empty"][..]),
    ] {
        let text = if rows.is_empty() {
            String::new()
        } else {
            format!("id,x_m,y_m,r_m\n{rows}")
        };
        let files = [("a.csv", text.as_str())];
        let e = with_files(&files, grains_from_csv).unwrap_err();
        assert_eq!(e.key(), Some("grains.assembly.csv"), "{e}");
        for w in words {
            assert!(e.to_string().contains(w), "{w}: {e}");
        }
    }
    // Touching grains (as generated ones press by ~1e-3 d) pass.
    let files = [(
        "a.csv",
        "id,x_m,y_m,r_m\n0,0.0005,0.0005,2e-4\n1,0.0009,0.0005,2e-4\n",
    )];
    assert!(with_files(&files, grains_from_csv).is_ok());
}

/// The CSV error named neither the column nor the value ("field 1: invalid float literal").
#[test]
fn obstacle_csv_errors_name_the_row_column_and_value() {
    let files = [(
        "d.csv",
        "x_m,y_m,radius_m\n0.002,0.001,2e-4\n0.003,oops,2e-4\n",
    )];
    let e = with_files(&files, |t| set(t, &["obstacles"], "csv", "d.csv")).unwrap_err();
    assert!(
        e.to_string()
            .contains("row 2, column `y_m`: `oops` is not a number"),
        "{e}"
    );
}

/// The removal-plane message had a run of 18 spaces in it.
#[test]
fn the_removal_plane_error_reads_as_one_sentence() {
    let sc = Scenario::from_toml_str(erosim::scenario::DEFAULT_SCENARIO, "default").unwrap();
    let mut t: toml::Table = toml::from_str(erosim::scenario::DEFAULT_SCENARIO).unwrap();
    set(&mut t, &["erosion"], "removal_plane_x_m", 0.0119);
    let sc2 = Scenario::from_toml_str(&toml::to_string(&t).unwrap(), "test").unwrap();
    assert!(resolve(&sc, Path::new("scenarios"), Some(1)).is_ok());
    let msg = expect_key(
        resolve(&sc2, Path::new("scenarios"), Some(1)),
        "erosion.removal_plane_x_m",
    );
    assert!(!msg.contains("  "), "{msg}");
}
