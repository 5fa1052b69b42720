//! Figures (issue 21): field pictures and plots in PNG and SVG, panels without data left
//! out, a campaign's view of each running run's progress.

use std::path::Path;

use erosim::io::figure::{write_panels, FigureFormat, Panel};

mod common;

/// Width and height of a PNG, from its IHDR chunk.
fn png_size(path: &Path) -> (u32, u32) {
    let b = std::fs::read(path).unwrap();
    assert_eq!(&b[..8], b"\x89PNG\r\n\x1a\n", "{} is a PNG", path.display());
    let be = |k: usize| u32::from_be_bytes([b[k], b[k + 1], b[k + 2], b[k + 3]]);
    (be(16), be(20))
}

fn panel(title: &str, points: Vec<(f64, f64)>, log: bool) -> Panel {
    Panel {
        title: title.into(),
        x_label: "x (m)".into(),
        y_label: "y (m)".into(),
        points: vec![("data".into(), points)],
        log,
        ..Default::default()
    }
}

/// A panel with nothing to draw (a log panel of zeros) is left out: two panels of which
/// one is empty give the one-column figure; a panel whose values are all equal (an axis
/// of zero span) is drawn, not refused.
#[test]
fn empty_panels_are_left_out() {
    let dir = tempfile::tempdir().unwrap();
    let flat = panel("flat", vec![(1.0, 0.0), (2.0, 0.0)], false);
    let zeros_on_log = panel("log", vec![(1.0, 0.0), (2.0, 0.0)], true);
    let one = write_panels(
        &dir.path().join("two.png"),
        FigureFormat::Png,
        "two panels, one empty",
        &[flat.clone(), zeros_on_log.clone()],
    )
    .unwrap();
    let both = write_panels(
        &dir.path().join("both.png"),
        FigureFormat::Png,
        "two panels",
        &[flat.clone(), flat],
    )
    .unwrap();
    let (w1, h1) = png_size(&one);
    let (w2, h2) = png_size(&both);
    assert_eq!(h1, h2);
    assert_eq!(2 * w1, w2, "the empty panel takes no column");
    // Nothing at all to draw: the figure is still written (a campaign lists it) and says so.
    let none = write_panels(
        &dir.path().join("none.png"),
        FigureFormat::Png,
        "nothing",
        &[zeros_on_log],
    )
    .unwrap();
    png_size(&none);
}

/// `FigureFormat::Svg` writes an SVG document with the extension changed.
#[test]
fn panels_as_svg() {
    let dir = tempfile::tempdir().unwrap();
    let path = write_panels(
        &dir.path().join("law.png"),
        FigureFormat::Svg,
        "a law",
        &[panel("p", vec![(1.0, 2.0), (2.0, 3.0), (3.0, 5.0)], false)],
    )
    .unwrap();
    assert_eq!(path, dir.path().join("law.svg"));
    assert!(!dir.path().join("law.png").exists());
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.starts_with("<svg") && text.trim_end().ends_with("</svg>"));
    assert!(
        text.contains(">\nx (m)\n<") || text.contains("x (m)"),
        "axis label"
    );
}

/// A short run of the small hole erosion test with `output.figure_format = "svg"`: every
/// figure is an SVG, the field pictures embed their colour maps as PNG images with the
/// MIME type browsers accept, and no picture is drawn at step 0 (the fluid is at rest and
/// the grains enter the lattice at the first step).
#[test]
fn a_run_writes_svg_figures() {
    let dir = tempfile::tempdir().unwrap();
    let text = erosim::scenario::DEFAULT_SCENARIO
        .replace("duration_s = 5.0", "duration_s = 0.04")
        .replace(
            "png = { every_s = 1.0 }",
            "png = { every_s = 0.02 }\nfigure_format = \"svg\"",
        )
        .replace("vtk = { every_s = 1.0 }", "vtk = { enabled = false }");
    let scenario = dir.path().join("svg.toml");
    std::fs::write(&scenario, text).unwrap();
    let out = dir.path().join("run");
    common::run_quiet(&scenario, &out, &[]).success();
    let names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(
        !names.iter().any(|n| n.ends_with(".png")),
        "no PNG: {names:?}"
    );
    let speed: Vec<&String> = names.iter().filter(|n| n.starts_with("speed_")).collect();
    assert!(speed.len() >= 2, "{names:?}");
    assert!(!names.iter().any(|n| n.starts_with("speed_000000000")));
    for n in names
        .iter()
        .filter(|n| n.starts_with("speed_") || n.starts_with("dissipation_"))
    {
        let svg = std::fs::read_to_string(out.join(n)).unwrap();
        assert!(svg.starts_with("<svg"), "{n}");
        assert!(svg.contains("href=\"data:image/png;base64,"), "{n}");
        assert!(!svg.contains("href=\"data:png"), "{n}");
        assert!(
            svg.contains("x (mm)") && svg.contains(" mm\n"),
            "{n}: axes and scale bar"
        );
    }
    for f in ["energy.svg", "erosion.svg"] {
        assert!(out.join(f).exists(), "missing {f}");
    }
}

/// `ProgressMode::Shared`: a run keeps its progress line (percent, time, erosion state,
/// time left) where a campaign reads it.
#[test]
fn a_run_shares_its_progress_line() {
    let dir = tempfile::tempdir().unwrap();
    let text = erosim::scenario::DEFAULT_SCENARIO.replace("duration_s = 5.0", "duration_s = 0.02");
    let scenario = erosim::scenario::Scenario::from_toml_str(&text, "test").unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let resolved = erosim::scenario::resolve(&scenario, root, Some(1)).unwrap();
    let slot = erosim::run::ProgressSlot::default();
    let opts = erosim::run::RunOptions {
        out_dir: dir.path().join("run"),
        overwrite: false,
        progress: erosim::run::ProgressMode::Shared(slot.clone()),
        stop_at_step: None,
    };
    erosim::run::run(resolved, &opts).unwrap();
    let line = slot.lock().unwrap().clone();
    assert!(line.starts_with("100 %, t = 0.02"), "{line}");
    assert!(
        line.contains("M_e/M_0 = ") && line.contains("s left"),
        "{line}"
    );
}

/// Confidence intervals were drawn as markers at every sample, hiding the mean lines, and
/// coinciding curves hid each other (issue 30): a band is one shaded polygon under its line
/// (translucent, in the line's colour), and where a panel has bands its second line is
/// dashed, so that two coinciding means both show.
#[test]
fn intervals_are_shaded_bands_under_dashed_lines() {
    let dir = tempfile::tempdir().unwrap();
    let t: Vec<f64> = (0..50).map(|k| k as f64 * 0.02).collect();
    let mean: Vec<(f64, f64)> = t.iter().map(|&x| (x, x * x)).collect();
    let band: Vec<(f64, f64, f64)> = t.iter().map(|&x| (x, x * x - 0.1, x * x + 0.1)).collect();
    let p = Panel {
        title: "two equal means".into(),
        x_label: "t (s)".into(),
        y_label: "y".into(),
        series: vec![("a".into(), mean.clone()), ("b".into(), mean)],
        bands: vec![band.clone(), band],
        ..Default::default()
    };
    let path = write_panels(&dir.path().join("b.svg"), FigureFormat::Svg, "bands", &[p]).unwrap();
    let svg = std::fs::read_to_string(path).unwrap();
    // One polygon per band (plus none elsewhere: the chart's frame is a rect).
    assert_eq!(svg.matches("<polygon").count(), 2, "{svg}");
    assert!(svg.contains("opacity=\"0.18\""), "translucent bands");
    // The solid line is one polyline of 50 points; the dashed one many short pieces.
    let lines = svg.matches("<polyline").count();
    assert!(lines > 10, "the second line is dashed: {lines} polylines");
    // No markers: the interval is not drawn point by point.
    assert_eq!(svg.matches("<circle").count(), 0);
}
