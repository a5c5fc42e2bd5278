//! `pevsize map`: the engine's (or motor's) efficiency map and full-load
//! curve as CSV.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context};

use super::output::csv_text;
use pevsize::powertrain::{Machine, Powertrain};
use pevsize::sim::map::{efficiency_map, MapPoint};
use pevsize::Vehicle;

/// Arguments of `pevsize map`.
#[derive(Debug, clap::Args)]
pub struct MapArgs {
    /// Vehicle file (TOML).
    vehicle: PathBuf,
    /// Write the CSV here instead of standard output.
    #[arg(long, value_name = "map.csv")]
    out: Option<PathBuf>,
    /// Number of speeds in the grid (plus the peak speeds).
    #[arg(long, default_value_t = 60)]
    speeds: usize,
    /// Map the motor (of a hybrid: instead of its engine); an error for a
    /// car without a motor.
    #[arg(long)]
    motor: bool,
    /// Number of torque levels per speed, the last at full load.
    #[arg(long, default_value_t = 40)]
    torques: usize,
}

const HEADER: [&str; 6] = [
    "speed_rpm",
    "torque_nm",
    "shaft_power_kw",
    "input_power_kw",
    "efficiency",
    "full_load",
];

fn rows(points: &[MapPoint]) -> Vec<Vec<String>> {
    points
        .iter()
        .map(|p| {
            vec![
                p.speed_rpm.to_string(),
                p.torque_nm.to_string(),
                p.shaft_power_kw.to_string(),
                p.input_power_kw.to_string(),
                p.efficiency.to_string(),
                p.full_load.to_string(),
            ]
        })
        .collect()
}

/// Most points a map may have (about 60 MB of CSV).
const MAX_POINTS: usize = 1_000_000;

/// Refuses a grid of more than [`MAX_POINTS`] points (the map takes at
/// least 2 speeds and 1 torque).
fn check_size(speeds: usize, torques: usize) -> anyhow::Result<()> {
    match speeds.max(2).checked_mul(torques.max(1)) {
        Some(points) if points <= MAX_POINTS => Ok(()),
        _ => bail!(
            "--speeds {speeds} and --torques {torques}: more than {MAX_POINTS} map points; \
             ask for fewer"
        ),
    }
}

/// The machine to map: the motor with `motor`, else the engine (or the
/// only machine); `file` names the vehicle file in errors.
pub(super) fn select_machine<'a>(
    vehicle: &'a Vehicle,
    motor: bool,
    file: &Path,
) -> anyhow::Result<Machine<'a>> {
    let Some(powertrain) = &vehicle.powertrain else {
        bail!("{}: has no engine or motor to map", file.display());
    };
    let mut machines = powertrain.machines();
    let role = if motor { "motor" } else { "engine" };
    let index = machines
        .iter()
        .position(|m| m.role == role)
        .or((!motor && !machines.is_empty()).then_some(0))
        .ok_or_else(|| {
            anyhow::anyhow!("{}: --{role}: the vehicle has no {role}", file.display())
        })?;
    Ok(machines.swap_remove(index))
}

/// Builds the map and prints it or writes it to `--out`.
pub fn run(args: &MapArgs) -> anyhow::Result<String> {
    check_size(args.speeds, args.torques)?;
    let vehicle = Vehicle::from_file(&args.vehicle)?;
    let machine = select_machine(&vehicle, args.motor, &args.vehicle)?;
    let points = efficiency_map(machine.map.as_ref(), args.speeds, args.torques);
    let text = csv_text(&HEADER, &rows(&points))?;
    match &args.out {
        None => Ok(text),
        Some(path) => {
            super::output::write_atomically(path, text.as_bytes())
                .with_context(|| format!("cannot write {}", path.display()))?;
            Ok(String::new())
        }
    }
}
