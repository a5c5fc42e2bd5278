//! `pevsize plot`: each figure parsed as XML and checked for structure —
//! axis labels with units, one marker per front design or operating-point
//! bin, hover titles, no NaN or infinite coordinate.

use std::path::Path;

use crate::common::{pevsize_error, pevsize_json, vehicle};
use crate::common::{read, run_ok, sweep_file};

/// 3 × 4 HR-V designs: a front of a few designs with others around it.
const SMALL_HRV: &str = r#"axes = [
  { path = "engine.displacement_l", values = [1.4, 1.8, 2.2] },
  { path = "transmission.final_drive", values = [3.9, 4.3, 4.7, 5.1] },
]"#;

/// Runs the small HR-V sweep with `--all` into `dir/out`.
pub(crate) fn small_sweep(dir: &Path) -> std::path::PathBuf {
    let file = sweep_file(dir, "small.toml", "hrv.toml", SMALL_HRV);
    run_ok(
        dir,
        &["sweep", file.to_str().unwrap(), "-o", "out", "--all"],
    );
    dir.join("out")
}

/// The SVG at `path`, parsed.
fn parse(text: &str) -> roxmltree::Document<'_> {
    roxmltree::Document::parse(text).unwrap_or_else(|e| panic!("not XML: {e}"))
}

/// Every text element's text.
fn texts(doc: &roxmltree::Document<'_>) -> Vec<String> {
    doc.descendants()
        .filter(|n| n.has_tag_name("text"))
        .map(|n| n.text().unwrap_or("").trim().to_string())
        .collect()
}

/// Elements of class `class`.
fn of_class<'a>(doc: &'a roxmltree::Document<'a>, class: &str) -> Vec<roxmltree::Node<'a, 'a>> {
    doc.descendants()
        .filter(|n| n.attribute("class") == Some(class))
        .collect()
}

/// Asserts that no attribute of any element holds NaN or inf.
#[track_caller]
fn assert_finite(doc: &roxmltree::Document<'_>) {
    for node in doc.descendants().filter(|n| n.is_element()) {
        for a in node.attributes() {
            let v = a.value().to_ascii_lowercase();
            assert!(
                !v.contains("nan") && !v.contains("inf"),
                "<{} {}=\"{}\">",
                node.tag_name().name(),
                a.name(),
                a.value()
            );
        }
    }
}

/// Runs `pevsize args` in `dir` and returns the SVG it wrote to `file`,
/// checked to be XML with finite coordinates.
#[track_caller]
fn figure(dir: &Path, args: &[&str], file: &str) -> String {
    run_ok(dir, args);
    let svg = read(dir.join(file));
    assert_finite(&parse(&svg));
    svg
}

#[track_caller]
fn assert_labels(texts: &[String], labels: &[&str]) {
    for label in labels {
        assert!(
            texts.iter().any(|t| t == label),
            "no axis label `{label}` in {texts:?}"
        );
    }
}

#[test]
fn the_front_plot_has_one_titled_marker_per_front_design() {
    let tmp = tempfile::tempdir().unwrap();
    let out = small_sweep(tmp.path());
    let line = run_ok(tmp.path(), &["plot", "front", "out"]);
    assert!(line.contains("out/front.svg"), "{line}");
    let front = read(out.join("front.csv"));
    let ids: Vec<&str> = front
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap())
        .collect();
    assert!(ids.len() >= 2, "{front}");
    let svg = read(out.join("front.svg"));
    let doc = parse(&svg);
    assert_finite(&doc);
    assert_labels(&texts(&doc), &["energy (Wh/km)", "accel 0–60 mph (s)"]);
    let markers = of_class(&doc, "front-point");
    assert_eq!(markers.len(), ids.len(), "one marker per front.csv row");
    for (marker, id) in markers.iter().zip(&ids) {
        let title = marker
            .children()
            .find(|c| c.has_tag_name("title"))
            .and_then(|t| t.text())
            .unwrap();
        assert!(title.contains("engine.displacement_l = "), "{title}");
        assert!(
            markers.iter().any(|m| m
                .first_element_child()
                .and_then(|t| t.text())
                .is_some_and(|t| t.starts_with(&format!("design {id}:")))),
            "no marker for design {id} ({title})"
        );
    }
    let circles = doc
        .descendants()
        .filter(|n| n.has_tag_name("circle"))
        .count();
    assert!(
        circles > markers.len() + 2,
        "the other designs of all.csv are drawn: {circles}"
    );
    let legend = texts(&doc);
    let counted = |label: &str| {
        legend
            .iter()
            .find_map(|t| t.strip_prefix(label)?.strip_prefix(" (")?.strip_suffix(')'))
            .map(|n| n.parse::<usize>().unwrap())
    };
    let others =
        counted("other feasible designs").unwrap_or(0) + counted("infeasible designs").unwrap_or(0);
    assert!(others > 0, "{legend:?}");
    assert!(others <= circles - markers.len(), "{legend:?}");
}

#[test]
fn without_all_csv_the_legend_names_only_what_is_drawn() {
    let tmp = tempfile::tempdir().unwrap();
    let out = small_sweep(tmp.path());
    std::fs::remove_file(out.join("all.csv")).unwrap();
    run_ok(tmp.path(), &["plot", "front", "out"]);
    let svg = read(out.join("front.svg"));
    let legend = texts(&parse(&svg));
    assert!(legend.iter().any(|t| t == "Pareto front"), "{legend:?}");
    assert!(
        !legend.iter().any(|t| t.contains("feasible designs")),
        "no other designs are drawn: {legend:?}"
    );
}

#[test]
fn the_front_plot_takes_any_column_and_names_the_valid_ones() {
    let tmp = tempfile::tempdir().unwrap();
    small_sweep(tmp.path());
    run_ok(
        tmp.path(),
        &[
            "plot",
            "front",
            "out",
            "--x",
            "engine.displacement_l",
            "--y",
            "top_speed_kph",
            "-o",
            "speed.svg",
        ],
    );
    let svg = read(tmp.path().join("speed.svg"));
    let doc = parse(&svg);
    assert_labels(
        &texts(&doc),
        &["engine.displacement (L)", "top speed (km/h)"],
    );
    let err = pevsize_error(tmp.path(), &["plot", "front", "out", "--x", "nonsense"]);
    assert!(
        err.contains("`nonsense` is not a column") && err.contains("energy_wh_per_km"),
        "{err}"
    );
    let err = pevsize_error(tmp.path(), &["plot", "front", "missing"]);
    assert!(
        err.contains("missing") && err.contains("summary.json"),
        "{err}"
    );
}

#[test]
fn the_engine_map_has_contours_full_load_and_cycle_operating_points() {
    let tmp = tempfile::tempdir().unwrap();
    let car = vehicle("hrv.toml");
    let args = ["plot", "map", car.to_str().unwrap(), "--cycle", "udds"];
    let svg = figure(tmp.path(), &args, "map.svg");
    let doc = parse(&svg);
    let texts = texts(&doc);
    assert_labels(&texts, &["speed (rpm)", "torque (N·m)", "full load"]);
    assert!(
        texts.iter().any(|t| t == "36 %"),
        "contour labels: {texts:?}"
    );
    let lines = doc
        .descendants()
        .filter(|n| n.has_tag_name("polyline"))
        .count();
    assert!(lines > 10, "contours and the full-load curve: {lines}");
    let points = of_class(&doc, "operating-point");
    assert!(points.len() > 20, "{}", points.len());
    let share_pct: f64 = points
        .iter()
        .map(|p| {
            let title = p.first_element_child().unwrap().text().unwrap();
            let pct = title.split(": ").nth(1).unwrap().split(' ').next().unwrap();
            pct.parse::<f64>().unwrap()
        })
        .sum();
    assert!(
        share_pct > 50.0 && share_pct <= 100.0 + 1e-6,
        "the engine delivers torque most of the UDDS (idle included): {share_pct} %"
    );
}

#[test]
fn a_hybrid_motor_map_is_drawn_from_its_charge_sustaining_run() {
    let tmp = tempfile::tempdir().unwrap();
    let car = vehicle("phev.toml");
    let args = [
        "plot",
        "map",
        car.to_str().unwrap(),
        "--motor",
        "-o",
        "m.svg",
    ];
    let svg = figure(tmp.path(), &args, "m.svg");
    let doc = parse(&svg);
    assert!(svg.contains("motor map, udds505 operating points"));
    assert!(!of_class(&doc, "operating-point").is_empty());
}

/// The texts of the tractive-force diagram of shipped vehicle `file`.
fn wot_texts(file: &str) -> Vec<String> {
    let tmp = tempfile::tempdir().unwrap();
    let car = vehicle(file);
    let svg = figure(
        tmp.path(),
        &["plot", "wot", car.to_str().unwrap()],
        "wot.svg",
    );
    texts(&parse(&svg))
}

#[test]
fn the_wot_diagram_shows_every_gear_four_grades_and_the_simulated_run() {
    let texts = wot_texts("hrv.toml");
    assert_labels(
        &texts,
        &[
            "road speed (km/h)",
            "tractive force (kN)",
            "time (s)",
            "speed (km/h)",
            "gear 1",
            "gear 6",
            "road load 0 % grade",
            "road load 3.5 % grade",
            "road load 10 % grade",
            "road load 20 % grade",
        ],
    );
    assert!(!texts.iter().any(|t| t == "gear 7"), "{texts:?}");
    let car = vehicle("hrv.toml");
    let report = pevsize_json(&["simulate", car.to_str().unwrap(), "--format", "json"]);
    let t = report["performance"]["accel_0_100_kph_s"].as_f64().unwrap();
    let caption = format!("full-load run: 0–100 km/h in {t:.2} s");
    assert_labels(&texts, &[&caption]);
}

#[test]
fn an_electric_car_has_one_full_load_curve() {
    let texts = wot_texts("bev.toml");
    assert_labels(&texts, &["full load", "road load 20 % grade"]);
    assert!(!texts.iter().any(|t| t.starts_with("gear ")), "{texts:?}");
}

/// The y-axis labels of a trace plot.
fn trace_panels(dir: &Path, file: &str) -> Vec<String> {
    let car = vehicle(file);
    run_ok(
        dir,
        &["simulate", car.to_str().unwrap(), "--trace", "t.csv"],
    );
    let line = run_ok(dir, &["plot", "trace", "t.csv"]);
    assert!(line.contains("t.svg"), "{line}");
    let svg = read(dir.join("t.svg"));
    let doc = parse(&svg);
    assert_finite(&doc);
    let texts = texts(&doc);
    assert_labels(&texts, &["time (s)"]);
    texts
        .into_iter()
        .filter(|t| t.ends_with(')') && t != "time (s)")
        .collect()
}

#[test]
fn a_trace_plot_stacks_the_panels_its_powertrain_fills() {
    let tmp = tempfile::tempdir().unwrap();
    assert_eq!(
        trace_panels(tmp.path(), "phev.toml"),
        [
            "speed (km/h)",
            "gear (–)",
            "engine speed (rpm)",
            "soc (–)",
            "mode (–)"
        ]
    );
    assert_eq!(
        trace_panels(tmp.path(), "hrv.toml"),
        ["speed (km/h)", "gear (–)", "engine speed (rpm)"]
    );
    let err = pevsize_error(tmp.path(), &["plot", "trace", "missing.csv"]);
    assert!(err.contains("missing.csv"), "{err}");
}
