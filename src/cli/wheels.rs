//! `pevsize wheels`: the glider's "at the wheels" table (docs/model.md §4).

use std::path::PathBuf;

use anyhow::Context;

use super::output::{csv_text, exact, fixed, json_text, text_table, Format};
use pevsize::sim::wheels::{WheelEnergy, WheelsReport};
use pevsize::{Scheme, Vehicle};

/// Arguments of `pevsize wheels`.
#[derive(Debug, clap::Args)]
pub struct WheelsArgs {
    /// Vehicle file; the built-in EcoCAR glider when omitted.
    vehicle: Option<PathBuf>,
    /// Discretisation scheme; overrides the file's `[simulation] scheme`.
    #[arg(long, value_enum)]
    scheme: Option<Scheme>,
    /// Output format.
    #[arg(long, value_enum, default_value_t)]
    format: Format,
}

/// (label, CSV name, decimals, getter) of each §4 row.
type Row = (&'static str, &'static str, usize, fn(&WheelEnergy) -> f64);

const ROWS: [Row; 8] = [
    ("propulsion Wh/km", "propulsion_wh_per_km", 3, |e| {
        e.propulsion_wh_per_km
    }),
    ("braking Wh/km", "braking_wh_per_km", 3, |e| {
        e.braking_wh_per_km
    }),
    ("net Wh/km", "net_wh_per_km", 3, |e| e.net_wh_per_km),
    ("avg positive power kW", "avg_positive_power_kw", 3, |e| {
        e.avg_positive_power_kw
    }),
    ("peak power kW", "peak_power_kw", 3, |e| e.peak_power_kw),
    ("peak tractive force kN", "peak_tractive_force_kn", 4, |e| {
        e.peak_tractive_force_kn
    }),
    ("idle %", "idle_pct", 2, |e| e.idle_pct),
    ("distance km", "distance_km", 4, |e| e.distance_km),
];

/// Runs the analysis and renders it.
pub fn run(args: &WheelsArgs) -> anyhow::Result<String> {
    let mut vehicle = match &args.vehicle {
        Some(path) => super::load_vehicle(path)?,
        None => Vehicle::ecocar_glider(),
    };
    if let Some(scheme) = args.scheme {
        vehicle = vehicle.with_scheme(scheme);
    }
    let report = pevsize::sim::wheels::wheels_report(&vehicle).context("at-the-wheels analysis")?;
    match args.format {
        Format::Json => json_text(&report),
        Format::Csv => csv_text(&["cycle", "quantity", "value"], &long_rows(&report)),
        Format::Table => Ok(table(&vehicle, &report)),
    }
}

fn columns(report: &WheelsReport) -> Vec<(&str, &WheelEnergy)> {
    let mut columns: Vec<(&str, &WheelEnergy)> =
        report.cycles.iter().map(|(n, e)| (n.as_str(), e)).collect();
    columns.push(("weighted", &report.weighted));
    columns.push(("max", &report.max));
    columns
}

fn requirement_rows(report: &WheelsReport) -> [(&'static str, &'static str, f64); 4] {
    let p = &report.requirement_power_kw;
    [
        (
            "smooth 0-60 mph in 11 s",
            "accel_0_60_mph_11s_kw",
            p.accel_0_60_mph_11s,
        ),
        (
            "3.5 % grade at 60 mph, GVWR",
            "grade_3_5pct_60mph_gvwr_kw",
            p.grade_3_5pct_60mph_gvwr,
        ),
        (
            "smooth 0-100 km/h in 11 s",
            "accel_0_100_kph_11s_kw",
            p.accel_0_100_kph_11s,
        ),
        (
            "3.5 % grade at 100 km/h, GVWR",
            "grade_3_5pct_100kph_gvwr_kw",
            p.grade_3_5pct_100kph_gvwr,
        ),
    ]
}

/// Tidy CSV: one (cycle, quantity, value) per line; requirement powers under
/// the cycle name `requirement`.
fn long_rows(report: &WheelsReport) -> Vec<Vec<String>> {
    let mut rows = Vec::new();
    for (cycle, energy) in columns(report) {
        for (_, name, _, get) in ROWS {
            rows.push(vec![
                cycle.to_string(),
                name.to_string(),
                exact(get(energy)),
            ]);
        }
    }
    for (_, name, value) in requirement_rows(report) {
        rows.push(vec!["requirement".into(), name.into(), exact(value)]);
    }
    rows
}

fn table(vehicle: &Vehicle, report: &WheelsReport) -> String {
    let columns = columns(report);
    let mut header = vec!["at the wheels"];
    header.extend(columns.iter().map(|(n, _)| *n));
    let rows: Vec<Vec<String>> = ROWS
        .iter()
        .map(|(label, _, decimals, get)| {
            let mut row = vec![label.to_string()];
            row.extend(columns.iter().map(|(_, e)| fixed(get(e), *decimals)));
            row
        })
        .collect();
    let mut text = format!(
        "{} — test mass {:.1} kg, scheme {}\n\n",
        vehicle.name,
        vehicle.test_mass_kg(),
        report.scheme
    );
    text.push_str(&text_table(&header, &rows));
    text.push_str("\nrequirement power at the wheels\n");
    let req: Vec<Vec<String>> = requirement_rows(report)
        .iter()
        .map(|(label, _, kw)| vec![label.to_string(), format!("{kw:.3} kW")])
        .collect();
    text.push_str(&text_table(&["requirement", "power"], &req));
    text
}
