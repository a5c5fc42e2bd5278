//! `pevsize cycles`: §1 properties of the standard cycles or of cycle files.
//! Distances use the midpoint (trapezoid) rule.

use serde::Serialize;

use super::output::{csv_text, exact, fixed, json_text, text_table, Format};
use pevsize::cycle::load_cycle;
use pevsize::units::MPS_PER_KPH;
use pevsize::{DriveCycle, Kinematics, Scheme, StandardCycle};

/// Arguments of `pevsize cycles`.
#[derive(Debug, clap::Args)]
pub struct CyclesArgs {
    /// Cycles to show: standard names or cycle CSV files; all standard
    /// cycles when omitted.
    cycles: Vec<String>,
    /// Output format.
    #[arg(long, value_enum, default_value_t)]
    format: Format,
}

/// One cycle's properties in report units.
#[derive(Debug, Serialize)]
struct CycleRow {
    samples: usize,
    duration_s: f64,
    distance_km: f64,
    max_speed_kph: f64,
    mean_speed_kph: f64,
    idle_pct: f64,
}

const HEADER: [&str; 7] = [
    "cycle",
    "samples",
    "duration_s",
    "distance_km",
    "max_speed_kph",
    "mean_speed_kph",
    "idle_pct",
];

fn cycle_row(cycle: &DriveCycle) -> CycleRow {
    let kinematics = Kinematics::new(cycle, Scheme::Midpoint);
    CycleRow {
        samples: kinematics.samples(),
        duration_s: kinematics.duration_s(),
        distance_km: kinematics.distance_m() / 1000.0,
        max_speed_kph: kinematics.max_speed_mps() / MPS_PER_KPH,
        mean_speed_kph: kinematics.mean_speed_mps() / MPS_PER_KPH,
        idle_pct: kinematics.idle_pct(),
    }
}

/// Renders the properties of every standard cycle.
pub fn run(args: &CyclesArgs) -> anyhow::Result<String> {
    let cycles: Vec<DriveCycle> = if args.cycles.is_empty() {
        StandardCycle::ALL.iter().map(|c| c.cycle()).collect()
    } else {
        args.cycles
            .iter()
            .map(|c| load_cycle(c))
            .collect::<Result<_, _>>()?
    };
    let rows: Vec<(&str, CycleRow)> = cycles.iter().map(|c| (c.name(), cycle_row(c))).collect();
    let cells = |number: fn(f64, usize) -> String| -> Vec<Vec<String>> {
        rows.iter()
            .map(|(c, r)| {
                vec![
                    c.to_string(),
                    r.samples.to_string(),
                    number(r.duration_s, 0),
                    number(r.distance_km, 4),
                    number(r.max_speed_kph, 2),
                    number(r.mean_speed_kph, 2),
                    number(r.idle_pct, 2),
                ]
            })
            .collect()
    };
    match args.format {
        Format::Table => Ok(text_table(&HEADER, &cells(fixed))),
        Format::Csv => csv_text(&HEADER, &cells(|x, _| exact(x))),
        Format::Json => {
            let map: serde_json::Map<String, serde_json::Value> = rows
                .iter()
                .map(|(c, r)| Ok((c.to_string(), serde_json::to_value(r)?)))
                .collect::<anyhow::Result<_>>()?;
            json_text(&map)
        }
    }
}
