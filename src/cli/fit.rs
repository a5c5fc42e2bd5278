//! `pevsize fit engine|motor|coastdown`: model coefficients from measured
//! data, printed as a ready vehicle-file block with the fit's quality.

use std::path::{Path, PathBuf};

use anyhow::bail;
use serde_json::json;

use super::output::{csv_text, exact, fixed, json_text, text_table, Format};
use pevsize::config::measured::{
    read_coastdown_log, read_curve, read_map_points, MapPoints, ENGINE_QUANTITIES, MOTOR_QUANTITIES,
};
use pevsize::fit::coastdown::{fit_coastdown, CoastdownFit};
use pevsize::fit::willans::{
    fit_engine, fit_motor, top_of_each_line, Degrees, EngineFit, EngineGeometry, MotorFit,
    RotorGeometry,
};
use pevsize::fit::{FitQuality, MapSample};
use pevsize::units::{M3_PER_L, MPS_PER_KPH, MPS_PER_MPH, N_PER_LBF, RADPS_PER_RPM};

/// Arguments of `pevsize fit`.
#[derive(Debug, clap::Args)]
pub struct FitArgs {
    #[command(subcommand)]
    what: FitCommand,
}

#[derive(Debug, clap::Subcommand)]
enum FitCommand {
    /// Willans engine coefficients from a fuel map (`speed_rpm,torque_nm,`
    /// `fuel_g_per_s` or `bsfc_g_per_kwh`; a `pevsize map` export reads as is).
    Engine(EngineArgs),
    /// Willans machine coefficients from a motor map (`speed_rpm,torque_nm,`
    /// `efficiency` or `electrical_power_w`).
    Motor(MotorArgs),
    /// Road-load coefficients A, B, C from a coast-down log (`time_s`, a
    /// speed column, optionally `run`).
    Coastdown(CoastdownArgs),
}

/// Arguments of `pevsize fit engine`.
#[derive(Debug, clap::Args)]
struct EngineArgs {
    /// The map (CSV).
    map: PathBuf,
    /// Displacement of the engine the map was measured on, L.
    #[arg(long)]
    reference_displacement_l: f64,
    /// Stroke of that engine, mm.
    #[arg(long)]
    reference_stroke_mm: f64,
    /// Its mass, kg (default: 56 142.3 kg/m³ of displacement, the R18A's).
    #[arg(long)]
    reference_mass_kg: Option<f64>,
    /// Degrees of e(c_m) and p_loss(c_m).
    #[arg(long, value_name = "E,P_LOSS", default_value = "2,2", value_parser = parse_degrees)]
    degrees: Degrees,
    /// Lower heating value the fuel flow refers to, MJ/kg.
    #[arg(long, default_value_t = 41.184)]
    lhv_mj_per_kg: f64,
    /// Full-load curve (`speed_rpm,max_torque_nm`) to fit p_ma,max to
    /// (default: the highest torque of each speed of the map).
    #[arg(long, value_name = "CURVE.csv")]
    full_load: Option<PathBuf>,
    /// Output format.
    #[arg(long, value_enum, default_value_t)]
    format: Format,
}

/// Arguments of `pevsize fit motor`.
#[derive(Debug, clap::Args)]
struct MotorArgs {
    /// The map (CSV).
    map: PathBuf,
    /// Rotor volume of the machine the map was measured on, m³.
    #[arg(long)]
    rotor_volume_m3: f64,
    /// Its rotor radius, m.
    #[arg(long)]
    rotor_radius_m: f64,
    /// Degrees of e(c_m) and p_loss(c_m).
    #[arg(long, value_name = "E,P_LOSS", default_value = "4,4", value_parser = parse_degrees)]
    degrees: Degrees,
    /// Output format.
    #[arg(long, value_enum, default_value_t)]
    format: Format,
}

/// Arguments of `pevsize fit coastdown`.
#[derive(Debug, clap::Args)]
struct CoastdownArgs {
    /// The log (CSV).
    log: PathBuf,
    /// Test mass of the coast-down, kg.
    #[arg(long)]
    mass_kg: f64,
    /// Rotating-mass factor δ: the inertial mass is mass_kg·(1 + δ).
    #[arg(long, default_value_t = 0.0)]
    rotating_mass_factor: f64,
    /// Output format.
    #[arg(long, value_enum, default_value_t)]
    format: Format,
}

fn parse_degrees(text: &str) -> Result<Degrees, String> {
    let parsed: Option<Vec<usize>> = text.split(',').map(|p| p.trim().parse().ok()).collect();
    match parsed.as_deref() {
        Some(&[e, p_loss]) => Ok(Degrees { e, p_loss }),
        _ => Err(format!("expected two degrees `E,P_LOSS`, got `{text}`")),
    }
}

/// Runs the fit and renders it.
pub fn run(args: &FitArgs) -> anyhow::Result<String> {
    match &args.what {
        FitCommand::Engine(a) => engine(a),
        FitCommand::Motor(a) => motor(a),
        FitCommand::Coastdown(a) => coastdown(a),
    }
}

/// Library errors of a fit, named in `file`.
fn in_file<T>(result: pevsize::Result<T>, file: &Path) -> pevsize::Result<T> {
    result.map_err(|e| e.in_file(file.display().to_string()))
}

/// Density of the R18A, kg per m³ of displacement (docs/model.md §5).
const DEFAULT_MASS_KG_PER_M3: f64 = 56_142.3;

fn engine(args: &EngineArgs) -> anyhow::Result<String> {
    if !(args.reference_displacement_l > 0.0 && args.reference_stroke_mm > 0.0) {
        bail!("--reference-displacement-l and --reference-stroke-mm must be positive");
    }
    let points = read_map_points(&args.map, &ENGINE_QUANTITIES)?;
    let samples = in_file(points.samples(args.lhv_mj_per_kg * 1e6), &args.map)?;
    let full_load = match &args.full_load {
        Some(path) => {
            let curve = read_curve(path)?;
            curve
                .speed_rpm
                .iter()
                .zip(&curve.max_torque_nm)
                .map(|(s, t)| (s * RADPS_PER_RPM, *t))
                .collect()
        }
        None => top_of_each_line(&samples),
    };
    let geometry = EngineGeometry {
        displacement_m3: args.reference_displacement_l * M3_PER_L,
        stroke_m: args.reference_stroke_mm / 1000.0,
    };
    let fit = in_file(
        fit_engine(&samples, &full_load, geometry, args.degrees),
        &args.map,
    )?;
    let (idle_rpm, redline_rpm) = speed_range_rpm(&points);
    let mass_kg = args.reference_mass_kg.unwrap_or_else(|| {
        (geometry.displacement_m3 * DEFAULT_MASS_KG_PER_M3 * 10.0).round() / 10.0
    });
    let engine_json = json!({
        "e": fit.e,
        "p_loss_bar": fit.p_loss_bar,
        "pma_max_bar": fit.pma_max_bar,
        "idle_rpm": idle_rpm,
        "reference": {
            "displacement_l": args.reference_displacement_l,
            "stroke_mm": args.reference_stroke_mm,
            "redline_rpm": redline_rpm,
            "mass_kg": mass_kg,
        },
    });
    match args.format {
        Format::Json => json_text(&json!({
            "engine": engine_json,
            "degrees": args.degrees,
            "quality": fit.quality,
        })),
        Format::Csv => quality_csv(&fit.quality),
        Format::Table => Ok(format!(
            "{}\n{}",
            engine_block(args, &fit, (idle_rpm, redline_rpm), mass_kg),
            quality_table("fuel power", &fit.quality)
        )),
    }
}

/// The lowest and highest speed of a map, rpm.
fn speed_range_rpm(points: &MapPoints) -> (f64, f64) {
    let speeds = points.speed_rpm.iter().copied();
    speeds.fold((f64::INFINITY, 0.0), |(lo, hi), s| (lo.min(s), hi.max(s)))
}

/// A TOML array of `values` in shortest round-trip form.
fn toml_array(values: &[f64]) -> String {
    let items: Vec<String> = values.iter().map(|v| toml_number(*v)).collect();
    format!("[{}]", items.join(", "))
}

/// A TOML float (always with a point or exponent).
fn toml_number(value: f64) -> String {
    format!("{value:?}")
}

fn engine_block(
    args: &EngineArgs,
    fit: &EngineFit,
    (idle, redline): (f64, f64),
    mass_kg: f64,
) -> String {
    let mass_note = if args.reference_mass_kg.is_none() {
        "  # default: 56 142.3 kg/m³ of displacement; give the real mass"
    } else {
        ""
    };
    format!(
        "# pevsize fit engine {map}: {n} points, degrees {de},{dl}, R² {r2:.9}\n\
         [engine]\n\
         e = {e}\n\
         p_loss_bar = {l}\n\
         pma_max_bar = {pma}\n\
         idle_rpm = {idle}  # the map's lowest speed\n\n\
         [engine.reference]\n\
         displacement_l = {vd}\n\
         stroke_mm = {stroke}\n\
         redline_rpm = {redline}  # the map's highest speed\n\
         mass_kg = {mass}{mass_note}\n",
        map = args.map.display(),
        n = fit.quality.points,
        de = args.degrees.e,
        dl = args.degrees.p_loss,
        r2 = fit.quality.r_squared,
        e = toml_array(&fit.e),
        l = toml_array(&fit.p_loss_bar),
        pma = toml_number(fit.pma_max_bar),
        idle = toml_number(idle),
        vd = toml_number(args.reference_displacement_l),
        stroke = toml_number(args.reference_stroke_mm),
        redline = toml_number(redline),
        mass = toml_number(mass_kg),
    )
}

fn motor(args: &MotorArgs) -> anyhow::Result<String> {
    if !(args.rotor_volume_m3 > 0.0 && args.rotor_radius_m > 0.0) {
        bail!("--rotor-volume-m3 and --rotor-radius-m must be positive");
    }
    let points = read_map_points(&args.map, &MOTOR_QUANTITIES)?;
    let samples = in_file(points.samples(0.0), &args.map)?;
    let geometry = RotorGeometry {
        rotor_volume_m3: args.rotor_volume_m3,
        rotor_radius_m: args.rotor_radius_m,
    };
    let fit = in_file(fit_motor(&samples, geometry, args.degrees), &args.map)?;
    let (peak_torque_nm, peak_power_w, max_rpm) = motor_envelope(&samples);
    match args.format {
        Format::Json => json_text(&json!({
            "motor": {
                "peak_torque_nm": peak_torque_nm,
                "peak_power_w": peak_power_w,
                "max_rpm": max_rpm,
                "rotor_volume_m3": args.rotor_volume_m3,
                "rotor_radius_m": args.rotor_radius_m,
                "e": fit.e,
                "p_loss_pa": fit.p_loss_pa,
            },
            "degrees": args.degrees,
            "quality": fit.quality,
        })),
        Format::Csv => quality_csv(&fit.quality),
        Format::Table => Ok(format!(
            "{}\n{}",
            motor_block(args, &fit, (peak_torque_nm, peak_power_w, max_rpm)),
            quality_table("electrical power", &fit.quality)
        )),
    }
}

/// Largest |torque|, largest |shaft power| and highest speed of a map.
fn motor_envelope(samples: &[MapSample]) -> (f64, f64, f64) {
    samples.iter().fold((0.0, 0.0, 0.0), |(t, p, w), s| {
        (
            f64::max(t, s.torque_nm.abs()),
            f64::max(p, (s.torque_nm * s.speed_radps).abs()),
            f64::max(w, s.speed_radps / RADPS_PER_RPM),
        )
    })
}

fn motor_block(
    args: &MotorArgs,
    fit: &MotorFit,
    (torque, power, max_rpm): (f64, f64, f64),
) -> String {
    format!(
        "# pevsize fit motor {map}: {n} points, degrees {de},{dl}, R² {r2:.9}\n\
         [motor]\n\
         peak_torque_nm = {torque}  # the map's largest torque\n\
         peak_power_w = {power}  # the map's largest shaft power\n\
         max_rpm = {max_rpm}  # the map's highest speed\n\
         rotor_volume_m3 = {vr}\n\
         rotor_radius_m = {rm}\n\
         e = {e}\n\
         p_loss_pa = {l}\n",
        map = args.map.display(),
        n = fit.quality.points,
        de = args.degrees.e,
        dl = args.degrees.p_loss,
        r2 = fit.quality.r_squared,
        torque = toml_number(torque),
        power = toml_number(power),
        max_rpm = toml_number(max_rpm),
        vr = toml_number(args.rotor_volume_m3),
        rm = toml_number(args.rotor_radius_m),
        e = toml_array(&fit.e),
        l = toml_array(&fit.p_loss_pa),
    )
}

/// One row per speed line: speed, points, RMS and max error as `power` prints W.
fn quality_rows(q: &FitQuality, power: impl Fn(f64) -> String) -> Vec<Vec<String>> {
    q.lines
        .iter()
        .map(|l| {
            vec![
                exact(l.speed_rpm),
                l.points.to_string(),
                power(l.rms_error_w),
                power(l.max_error_w),
            ]
        })
        .collect()
}

fn quality_table(what: &str, q: &FitQuality) -> String {
    format!(
        "fit quality ({what}): RMS error {:.6} kW, max error {:.6} kW, R² {:.9} over {} points\n{}",
        q.rms_error_w / 1000.0,
        q.max_error_w / 1000.0,
        q.r_squared,
        q.points,
        text_table(
            &["speed_rpm", "points", "rms_error_kw", "max_error_kw"],
            &quality_rows(q, |w| fixed(w / 1000.0, 6))
        )
    )
}

fn quality_csv(q: &FitQuality) -> anyhow::Result<String> {
    csv_text(
        &["speed_rpm", "points", "rms_error_w", "max_error_w"],
        &quality_rows(q, exact),
    )
}

fn coastdown(args: &CoastdownArgs) -> anyhow::Result<String> {
    if !(args.mass_kg > 0.0 && args.rotating_mass_factor >= 0.0) {
        bail!("--mass-kg must be positive and --rotating-mass-factor not negative");
    }
    let runs = read_coastdown_log(&args.log)?;
    let inertial_kg = args.mass_kg * (1.0 + args.rotating_mass_factor);
    let fit = in_file(fit_coastdown(&runs, inertial_kg), &args.log)?;
    let epa = [
        fit.a_n / N_PER_LBF,
        fit.b_n_per_mps * MPS_PER_MPH / N_PER_LBF,
        fit.c_n_per_mps2 * MPS_PER_MPH * MPS_PER_MPH / N_PER_LBF,
    ];
    match args.format {
        Format::Json => json_text(&json!({
            "road_load": {
                "a_n": fit.a_n,
                "b_n_per_mps": fit.b_n_per_mps,
                "c_n_per_mps2": fit.c_n_per_mps2,
                "test_mass_kg": args.mass_kg,
            },
            "epa": { "a_lbf": epa[0], "b_lbf_per_mph": epa[1], "c_lbf_per_mph2": epa[2] },
            "fit": fit,
        })),
        Format::Csv => csv_text(
            &[
                "run",
                "samples",
                "initial_speed_mps",
                "rms_residual_mps",
                "max_residual_mps",
            ],
            &run_rows(&fit, exact),
        ),
        Format::Table => Ok(coastdown_text(args, &fit, epa)),
    }
}

fn run_rows(fit: &CoastdownFit, number: impl Fn(f64) -> String) -> Vec<Vec<String>> {
    fit.runs
        .iter()
        .enumerate()
        .map(|(i, r)| {
            vec![
                (i + 1).to_string(),
                r.samples.to_string(),
                number(r.initial_speed_mps),
                number(r.rms_residual_mps),
                number(r.max_residual_mps),
            ]
        })
        .collect()
}

fn coastdown_text(args: &CoastdownArgs, fit: &CoastdownFit, epa: [f64; 3]) -> String {
    let rows: Vec<Vec<String>> = fit
        .runs
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let kph = |mps: f64| mps / MPS_PER_KPH;
            vec![
                (i + 1).to_string(),
                r.samples.to_string(),
                format!(
                    "{:.1}..{:.1}",
                    kph(r.speed_range_mps.0),
                    kph(r.speed_range_mps.1)
                ),
                fixed(kph(r.rms_residual_mps), 4),
                fixed(kph(r.max_residual_mps), 4),
            ]
        })
        .collect();
    format!(
        "# pevsize fit coastdown {log}: {runs} runs, {n} samples, {steps} Gauss-Newton steps\n\
         [glider]\n\
         road_load = {{ a_n = {a}, b_n_per_mps = {b}, c_n_per_mps2 = {c}, test_mass_kg = {m} }}\n\
         # EPA units: A = {ea:.4} lbf, B = {eb:.6} lbf/mph, C = {ec:.7} lbf/mph²\n\n\
         speed residual (fitted minus measured): RMS {rms:.4} km/h, max {max:.4} km/h\n{table}",
        log = args.log.display(),
        runs = fit.runs.len(),
        n = fit.samples,
        steps = fit.iterations,
        a = toml_number(fit.a_n),
        b = toml_number(fit.b_n_per_mps),
        c = toml_number(fit.c_n_per_mps2),
        m = toml_number(args.mass_kg),
        ea = epa[0],
        eb = epa[1],
        ec = epa[2],
        rms = fit.rms_residual_mps / MPS_PER_KPH,
        max = fit.max_residual_mps / MPS_PER_KPH,
        table = text_table(
            &[
                "run",
                "samples",
                "speed_kph",
                "rms_residual_kph",
                "max_residual_kph"
            ],
            &rows
        ),
    )
}
