//! `pevsize simulate`: mass breakdown, performance, per-cycle and weighted
//! energy, the procedure's label figures and requirements of one vehicle;
//! optionally a per-step trace.

use std::path::{Path, PathBuf};

use anyhow::Context;

use super::output::{csv_text, fixed, json_text, text_table, Format};
use pevsize::cycle::load_cycle;
use pevsize::powertrain::control::Strategy;
use pevsize::procedure::{PreparedCycle, Procedure, PRESETS};
use pevsize::sim::evaluate::VehicleReport;
use pevsize::sim::label::LabelReport;
use pevsize::Vehicle;

/// Arguments of `pevsize simulate`.
#[derive(Debug, clap::Args)]
pub struct SimulateArgs {
    /// Vehicle file (TOML).
    vehicle: PathBuf,
    #[arg(long, value_name = "NAME|FILE.csv", help = super::cycle_help(
        "Simulate this cycle instead of the vehicle's test procedure", ""
    ))]
    cycle: Option<String>,
    /// Run this test procedure (ecocar, epa_combined, wltp, nedc) instead of
    /// the vehicle file's `[procedure]`.
    #[arg(long, value_name = "NAME", conflicts_with = "cycle")]
    procedure: Option<String>,
    /// Write the per-step trace of the cycle (--cycle, default the
    /// procedure's first) here.
    #[arg(long, value_name = "OUT.csv")]
    trace: Option<PathBuf>,
    /// Charge-sustaining strategy of a hybrid; overrides `[hybrid] strategy`.
    #[arg(long, value_enum)]
    strategy: Option<Strategy>,
    /// Output format.
    #[arg(long, value_enum, default_value_t)]
    format: Format,
}

/// The preset `name` of a `--procedure` option.
pub(super) fn preset(name: &str) -> anyhow::Result<Procedure> {
    Procedure::preset(name).map_err(|_| {
        anyhow::anyhow!(
            "--procedure: unknown preset `{name}` (presets: {})",
            PRESETS.join(", ")
        )
    })
}

/// Runs the simulation and renders it.
pub fn run(args: &SimulateArgs) -> anyhow::Result<String> {
    let mut vehicle = Vehicle::from_file(&args.vehicle)?;
    if let Some(strategy) = args.strategy {
        let hybrid = vehicle
            .powertrain
            .as_mut()
            .is_some_and(|p| p.set_strategy(strategy));
        if !hybrid {
            anyhow::bail!(
                "--strategy: only a hybrid (engine + motor) has an energy-management strategy"
            );
        }
    }
    if let Some(name) = &args.procedure {
        vehicle.procedure = preset(name)?;
    }
    let single = match &args.cycle {
        Some(name) => Some(prepared_cycle(&vehicle, Some(name))?),
        None => None,
    };
    let report = match &single {
        Some(cycle) => pevsize::evaluate_on(&vehicle, std::slice::from_ref(cycle)),
        None => pevsize::evaluate(&vehicle),
    }
    .with_context(|| args.vehicle.display().to_string())?;
    if let Some(path) = &args.trace {
        let cycle = match single {
            Some(cycle) => cycle,
            None => prepared_cycle(&vehicle, None)?,
        };
        write_trace(&vehicle, &cycle, path)?;
    }
    super::warn(&args.vehicle, &report.warnings);
    match args.format {
        Format::Json => json_text(&report),
        Format::Csv => csv_text(
            &["quantity", "value"],
            &flat_rows(&serde_json::to_value(&report)?),
        ),
        Format::Table => table(&report),
    }
}

/// Cycle `name` (standard name or CSV file; default the first of the
/// vehicle's procedure, udds505 under EcoCAR) prepared for the vehicle's
/// scheme and step.
pub(super) fn prepared_cycle(
    vehicle: &Vehicle,
    name: Option<&str>,
) -> anyhow::Result<PreparedCycle> {
    let (scheme, dt_s) = (vehicle.simulation.scheme, vehicle.simulation.dt_s);
    Ok(match name {
        Some(name) => PreparedCycle::new(&load_cycle(name)?, 0.0, scheme, dt_s)?,
        None => {
            let first = vehicle.procedure.cycles.first().context("no cycle")?;
            PreparedCycle::new(&first.cycle, first.weight, scheme, dt_s)?
        }
    })
}

fn write_trace(vehicle: &Vehicle, cycle: &PreparedCycle, path: &Path) -> anyhow::Result<()> {
    let mut rows = Vec::new();
    pevsize::sim::trace::trace(vehicle, cycle, |row| rows.push(row))?;
    let mut writer = csv::Writer::from_writer(Vec::new());
    for row in &rows {
        writer.serialize(row)?;
    }
    let bytes = writer.into_inner().context("trace CSV")?;
    super::output::write_atomically(path, &bytes)
        .with_context(|| format!("cannot write trace {}", path.display()))
}

/// Flattens a JSON value into (dotted path, value) rows.
fn flat_rows(value: &serde_json::Value) -> Vec<Vec<String>> {
    fn walk(prefix: &str, value: &serde_json::Value, rows: &mut Vec<Vec<String>>) {
        let join = |key: &str| {
            if prefix.is_empty() {
                key.to_string()
            } else {
                format!("{prefix}.{key}")
            }
        };
        match value {
            serde_json::Value::Object(map) => map.iter().for_each(|(k, v)| walk(&join(k), v, rows)),
            serde_json::Value::Array(items) => items
                .iter()
                .enumerate()
                .for_each(|(i, v)| walk(&join(&i.to_string()), v, rows)),
            serde_json::Value::Null => rows.push(vec![prefix.to_string(), String::new()]),
            serde_json::Value::String(s) => rows.push(vec![prefix.to_string(), s.clone()]),
            other => rows.push(vec![prefix.to_string(), other.to_string()]),
        }
    }
    let mut rows = Vec::new();
    walk("", value, &mut rows);
    rows
}

fn opt(value: Option<f64>, decimals: usize) -> String {
    value.map_or_else(|| "not reached".into(), |v| fixed(v, decimals))
}

fn table(report: &VehicleReport) -> anyhow::Result<String> {
    let mut text = format!("{} — scheme {}\n\n", report.vehicle, report.scheme);
    let mass = serde_json::to_value(report.mass_kg)?;
    let mass_rows: Vec<Vec<String>> = mass
        .as_object()
        .into_iter()
        .flatten()
        .map(|(k, v)| {
            vec![
                k.clone(),
                v.as_f64().map_or_else(String::new, |x| fixed(x, 1)),
            ]
        })
        .collect();
    text.push_str(&text_table(&["mass", "kg"], &mass_rows));
    let p = &report.performance;
    let perf_rows = vec![
        vec!["0-60 mph s".into(), opt(p.accel_0_60_mph_s, 2)],
        vec!["0-100 km/h s".into(), opt(p.accel_0_100_kph_s, 2)],
        vec!["50-70 mph s".into(), opt(p.passing_50_70_mph_s, 2)],
        vec!["top speed km/h".into(), fixed(p.top_speed_kph, 1)],
        vec![
            "gradeability at 60 mph %".into(),
            opt(p.gradeability_60mph_pct, 2),
        ],
        vec![
            "sustained grade at GVWR %".into(),
            opt(p.sustained_grade_gvwr_pct, 2),
        ],
    ];
    text.push('\n');
    text.push_str(&text_table(&["performance", ""], &perf_rows));
    text.push('\n');
    text.push_str(&cycle_table(report)?);
    if let Some(label) = &report.label {
        text.push('\n');
        text.push_str(&label_table(label)?);
    }
    if let Some(requirements) = &report.requirements {
        let rows: Vec<Vec<String>> = requirements
            .iter()
            .map(|(name, c)| {
                vec![
                    name.clone(),
                    opt(c.value, 2),
                    fixed(c.target, 2),
                    opt(c.margin, 2),
                    match (c.pass, c.not_followed.is_empty()) {
                        (true, _) => "pass".into(),
                        (false, true) => "FAIL".into(),
                        (false, false) => {
                            format!("FAIL (cycles not followed: {})", c.not_followed.join(", "))
                        }
                    },
                ]
            })
            .collect();
        text.push('\n');
        text.push_str(&text_table(
            &["requirement", "value", "target", "margin", ""],
            &rows,
        ));
    }
    Ok(text)
}

/// Per-cycle rows (plus weighted), from the JSON form so every powertrain's
/// fields show without a table per kind.
fn cycle_table(report: &VehicleReport) -> anyhow::Result<String> {
    let json = serde_json::to_value(report)?;
    let mut columns: Vec<(&str, &serde_json::Value)> = report
        .cycles
        .iter()
        .map(|(name, _)| (name.as_str(), &json["cycles"][name]))
        .collect();
    if report.weighted.is_some() {
        columns.push(("weighted", &json["weighted"]));
    }
    let mut rows = number_rows(&columns);
    rows.push(drivable_row(&columns));
    Ok(columns_table("cycle", &columns, &rows))
}

/// The row saying which of the JSON `columns` were driven as the cycle asks.
fn drivable_row(columns: &[(&str, &serde_json::Value)]) -> Vec<String> {
    let mut row = vec!["drivable".to_string()];
    row.extend(columns.iter().map(|(_, c)| match c["drivable"].as_bool() {
        Some(true) => "yes".into(),
        Some(false) => "NO".into(),
        None => String::new(),
    }));
    row
}

/// The label figures, one column per label column.
fn label_table(label: &LabelReport) -> anyhow::Result<String> {
    let json = serde_json::to_value(label)?;
    let columns: Vec<(&str, &serde_json::Value)> = label
        .columns
        .iter()
        .map(|(name, _)| (name.as_str(), &json["columns"][name]))
        .filter(|(_, figures)| !figures.is_null())
        .collect();
    let title = format!("{} label", label.procedure);
    let mut rows = number_rows(&columns);
    rows.push(drivable_row(&columns));
    Ok(columns_table(&title, &columns, &rows))
}

/// One row per numeric field found in any of the JSON `columns`.
fn number_rows(columns: &[(&str, &serde_json::Value)]) -> Vec<Vec<String>> {
    let mut quantities: Vec<&str> = Vec::new();
    for (_, column) in columns {
        for (key, value) in column.as_object().into_iter().flatten() {
            if value.is_number() && !quantities.contains(&key.as_str()) {
                quantities.push(key);
            }
        }
    }
    quantities
        .iter()
        .map(|q| {
            let mut row = vec![q.to_string()];
            row.extend(
                columns
                    .iter()
                    .map(|(_, c)| c[*q].as_f64().map_or_else(String::new, significant)),
            );
            row
        })
        .collect()
}

/// `rows` under a header of `title` and the columns' names.
fn columns_table(
    title: &str,
    columns: &[(&str, &serde_json::Value)],
    rows: &[Vec<String>],
) -> String {
    let mut header = vec![title];
    header.extend(columns.iter().map(|(n, _)| *n));
    text_table(&header, rows)
}

/// Six significant digits, without exponent for everyday magnitudes.
fn significant(x: f64) -> String {
    if x == 0.0 || x.fract() == 0.0 && x.abs() < 1e9 {
        return format!("{x}");
    }
    let digits = (5 - x.abs().log10().floor() as i32).clamp(0, 9) as usize;
    fixed(x, digits)
}
