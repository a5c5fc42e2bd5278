//! `pevsize map`: the engine's (or motor's) efficiency map and full-load
//! curve as CSV; with `--grid`, the rectangular map a `model = "map"`
//! engine or motor reads, and its full-load curve.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context};

use super::output::{csv_text, exact, write_atomically};
use pevsize::components::Mappable;
use pevsize::config;
use pevsize::powertrain::{Machine, Powertrain};
use pevsize::sim::map::{efficiency_map, full_load_curve, power_grid, speed_axis_rpm, MapPoint};
use pevsize::units::RADPS_PER_RPM;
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
    /// Write the rectangular grid a map model reads (`speed_rpm,torque_nm,`
    /// `fuel_g_per_s` for an engine, `electrical_power_w` for a motor).
    #[arg(long)]
    grid: bool,
    /// Grid: speed step, rpm.
    #[arg(long, default_value_t = 100.0, requires = "grid")]
    speed_step_rpm: f64,
    /// Grid: torque step, N·m.
    #[arg(long, default_value_t = 10.0, requires = "grid")]
    torque_step_nm: f64,
    /// Grid: lowest speed, rpm (default: an engine's idle, a motor's 0). An
    /// engine is evaluated as if it idled there, so that its full load
    /// extends below idle (for displacement sweeps of smaller engines).
    #[arg(long, requires = "grid")]
    from_rpm: Option<f64>,
    /// Grid: also write the full-load curve (a motor's torque envelope),
    /// `speed_rpm,max_torque_nm`, at the grid's speeds to this file.
    #[arg(long, value_name = "full_load.csv", requires = "grid")]
    full_load: Option<PathBuf>,
}

/// Most speeds of a grid.
const MAX_GRID_SPEEDS: usize = 10_000;
/// Most torques of a grid.
const MAX_GRID_TORQUES: usize = 10_000;

const HEADER: [&str; 7] = [
    "speed_rpm",
    "torque_nm",
    "shaft_power_kw",
    "input_power_kw",
    "efficiency",
    "bsfc_g_per_kwh",
    "full_load",
];

fn rows(points: &[MapPoint]) -> Vec<Vec<String>> {
    points
        .iter()
        .map(|p| {
            vec![
                exact(p.speed_rpm),
                exact(p.torque_nm),
                exact(p.shaft_power_kw),
                exact(p.input_power_kw),
                exact(p.efficiency),
                p.bsfc_g_per_kwh.map_or_else(String::new, exact),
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

/// The vehicle to map: with `--grid --from-rpm` below an engine's idle, the
/// engine idles there.
fn load(args: &MapArgs) -> anyhow::Result<Vehicle> {
    let path = &args.vehicle;
    let mut table = config::load_table(path)?;
    if let (Some(from_rpm), false) = (args.from_rpm, args.motor) {
        if let Some(toml::Value::Table(engine)) = table.get_mut("engine") {
            let idle = engine.get("idle_rpm").and_then(toml::Value::as_float);
            if idle.is_some_and(|idle| from_rpm < idle) {
                engine.insert("idle_rpm".into(), toml::Value::Float(from_rpm));
            }
        }
    }
    let vehicle = config::vehicle_from_table(&config::file_stem(path), table)
        .map_err(|e| e.in_file(path.display().to_string()))?;
    super::warn(path, &vehicle.notes);
    Ok(vehicle)
}

/// Builds the map and prints it or writes it to `--out`.
pub fn run(args: &MapArgs) -> anyhow::Result<String> {
    check_size(args.speeds, args.torques)?;
    let vehicle = load(args)?;
    let machine = select_machine(&vehicle, args.motor, &args.vehicle)?;
    let is_engine = machine.role == "engine";
    let lhv_j_per_kg = vehicle.fuel.lhv_mj_per_kg * 1e6;
    let text = if args.grid {
        grid_text(
            args,
            machine.map.as_ref(),
            is_engine.then_some(lhv_j_per_kg),
        )?
    } else {
        let points = efficiency_map(
            machine.map.as_ref(),
            args.speeds,
            args.torques,
            is_engine.then_some(lhv_j_per_kg),
        );
        csv_text(&HEADER, &rows(&points))?
    };
    match &args.out {
        None => Ok(text),
        Some(path) => {
            write(path, &text)?;
            Ok(String::new())
        }
    }
}

fn write(path: &Path, text: &str) -> anyhow::Result<()> {
    write_atomically(path, text.as_bytes())
        .with_context(|| format!("cannot write {}", path.display()))
}

/// The rectangular grid (and, with `--full-load`, the curve written to its
/// file); `lhv_j_per_kg` for an engine, whose values are fuel flow in g/s.
fn grid_text(
    args: &MapArgs,
    machine: &dyn Mappable,
    lhv_j_per_kg: Option<f64>,
) -> anyhow::Result<String> {
    if !(args.speed_step_rpm > 0.0 && args.torque_step_nm > 0.0) {
        bail!("--speed-step-rpm and --torque-step-nm must be positive");
    }
    let (lo, hi) = machine.map_speed_range_radps();
    let default_from_rpm = if lhv_j_per_kg.is_some() {
        lo / RADPS_PER_RPM
    } else {
        0.0
    };
    let from_rpm = args.from_rpm.unwrap_or(default_from_rpm);
    let speeds = speed_axis_rpm(
        from_rpm,
        hi / RADPS_PER_RPM,
        args.speed_step_rpm,
        MAX_GRID_SPEEDS,
    );
    let full = full_load_curve(machine, &speeds);
    let top_nm = full.iter().copied().fold(0.0, f64::max);
    let levels = ((top_nm / args.torque_step_nm).ceil() as usize).min(MAX_GRID_TORQUES);
    let step = args.torque_step_nm;
    let torques: Vec<f64> = match lhv_j_per_kg {
        Some(_) => (0..=levels).map(|j| step * j as f64).collect(),
        None => (0..=2 * levels)
            .map(|j| step * (j as f64 - levels as f64))
            .collect(),
    };
    if let Some(path) = &args.full_load {
        let rows: Vec<Vec<String>> = speeds
            .iter()
            .zip(&full)
            .map(|(s, t)| vec![exact(*s), exact(*t)])
            .collect();
        write(path, &csv_text(&["speed_rpm", "max_torque_nm"], &rows)?)?;
    }
    let column = if lhv_j_per_kg.is_some() {
        "fuel_g_per_s"
    } else {
        "electrical_power_w"
    };
    let to_value = |power_w: f64| lhv_j_per_kg.map_or(power_w, |lhv| power_w / lhv * 1000.0);
    if speeds.len().saturating_mul(torques.len()) > MAX_POINTS {
        bail!(
            "--speed-step-rpm {} and --torque-step-nm {}: {} × {} grid points, more than \
             {MAX_POINTS}; take larger steps",
            args.speed_step_rpm,
            args.torque_step_nm,
            speeds.len(),
            torques.len()
        );
    }
    let grid = power_grid(machine, &speeds, &torques);
    let rows: Vec<Vec<String>> = speeds
        .iter()
        .zip(&grid)
        .flat_map(|(speed, row)| {
            torques
                .iter()
                .zip(row)
                .map(move |(t, p)| vec![exact(*speed), exact(*t), exact(to_value(*p))])
        })
        .collect();
    csv_text(&["speed_rpm", "torque_nm", column], &rows)
}
