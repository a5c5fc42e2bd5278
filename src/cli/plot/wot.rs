//! `pevsize plot wot VEHICLE.toml`: the classic sizing diagram — full-load
//! tractive force in each gear against road speed, with the road load at
//! test mass on 0, 3.5, 10 and 20 % grades — above the 0–100 km/h
//! wide-open-throttle run's speed over time (the run of `simulate`).

use std::path::PathBuf;

use anyhow::bail;
use plotters::prelude::*;

use super::{axis_label, padded, render, Marker};
use pevsize::components::RoadLoad;
use pevsize::powertrain::{AnyPowertrain, Traction};
use pevsize::sim::performance::{acceleration_run, acceleration_times, WotStep};
use pevsize::units::MPS_PER_KPH;
use pevsize::Vehicle;

/// Arguments of `pevsize plot wot`.
#[derive(Debug, clap::Args)]
pub struct WotArgs {
    /// Vehicle file (TOML).
    vehicle: PathBuf,
    /// SVG file to write.
    #[arg(
        short = 'o',
        long = "out",
        value_name = "wot.svg",
        default_value = "wot.svg"
    )]
    out: PathBuf,
}

/// Road grades drawn, %.
const GRADES_PCT: [f64; 4] = [0.0, 3.5, 10.0, 20.0];
/// Darkness of each grade's road-load line.
const GREYS: [f64; 4] = [0.9, 0.7, 0.5, 0.35];
/// Speeds sampled per curve.
const SAMPLES: usize = 400;
/// Most gears drawn (a bound on the trait's gear query).
const MAX_GEARS: usize = 16;
/// Height of the force diagram and of the run, px.
const HEIGHTS_PX: (u32, u32) = (520, 300);
/// Gear colours.
const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 95, 191),
    RGBColor(214, 96, 77),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(230, 120, 20),
    RGBColor(23, 190, 207),
    RGBColor(140, 86, 75),
    RGBColor(127, 127, 127),
];

/// Writes the diagram.
pub fn run(args: &WotArgs) -> anyhow::Result<String> {
    let vehicle = crate::cli::load_vehicle(&args.vehicle)?;
    let Some(pt) = &vehicle.powertrain else {
        bail!("{}: a glider has no tractive force", args.vehicle.display());
    };
    let mass_kg = vehicle.test_mass_kg();
    let v_max_mps = pt.speed_limit_mps(vehicle.glider.wheel_radius_m);
    let gears = gear_curves(pt, vehicle.glider.wheel_radius_m, v_max_mps);
    let run = speed_trace(&vehicle, pt);
    let [t_100_s] = acceleration_times(
        pt,
        &vehicle.glider,
        mass_kg,
        &vehicle.performance_test,
        [100.0 * MPS_PER_KPH],
    );
    let size = (super::WIDTH_PX, HEIGHTS_PX.0 + HEIGHTS_PX.1);
    let svg = render(size, |root| {
        let (top, bottom) = root.split_vertically(HEIGHTS_PX.0);
        let title = format!("{}: tractive force at full load", vehicle.name);
        draw_forces(&top, &title, &gears, &vehicle.glider, mass_kg, v_max_mps)?;
        draw_run(&bottom, &run, t_100_s)?;
        Ok(Vec::<Marker>::new())
    })?;
    super::write_svg(&args.out, &svg, "tractive-force diagram")
}

/// Per gear, its (km/h, kN) points where it delivers force.
fn gear_curves(pt: &AnyPowertrain, r_w: f64, v_max_mps: f64) -> Vec<Vec<(f64, f64)>> {
    (0..MAX_GEARS)
        .map_while(|gear| {
            let points: Option<Vec<(f64, f64)>> = (0..=SAMPLES)
                .map(|i| {
                    let v = v_max_mps * i as f64 / SAMPLES as f64;
                    let force = pt.max_tractive_force_in_gear_n(gear, v, r_w)?;
                    Some((v / MPS_PER_KPH, force / 1000.0))
                })
                .collect();
            points.map(|p| p.into_iter().filter(|(_, kn)| *kn > 0.0).collect())
        })
        .collect()
}

/// The full-load run to 100 km/h: (s, km/h) from rest.
fn speed_trace(vehicle: &Vehicle, pt: &AnyPowertrain) -> Vec<(f64, f64)> {
    let mut points = vec![(0.0, 0.0)];
    let until_mps = 100.0 * MPS_PER_KPH;
    let test = &vehicle.performance_test;
    acceleration_run(
        pt,
        &vehicle.glider,
        vehicle.test_mass_kg(),
        test,
        until_mps,
        |s: WotStep| points.push((s.t_start_s + s.dt_s, s.v_end_mps / MPS_PER_KPH)),
    );
    points
}

fn draw_forces(
    area: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
    title: &str,
    gears: &[Vec<(f64, f64)>],
    road: &impl RoadLoad,
    mass_kg: f64,
    v_max_mps: f64,
) -> anyhow::Result<()> {
    let top_kn = padded(gears.iter().flatten().map(|p| p.1)).end;
    let mut chart = super::titled_chart(
        area,
        title,
        (0.0..v_max_mps / MPS_PER_KPH, &axis_label("road_speed_kph")),
        (0.0..top_kn, &axis_label("tractive_force_kn")),
    )?;
    for (gear, points) in gears.iter().enumerate() {
        let color = PALETTE[gear % PALETTE.len()];
        let name = if gears.len() == 1 {
            "full load".to_string()
        } else {
            format!("gear {}", gear + 1)
        };
        chart
            .draw_series(LineSeries::new(
                points.iter().copied(),
                color.stroke_width(2),
            ))?
            .label(name)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x - 10, y), (x + 10, y)], color.stroke_width(2))
            });
    }
    for (k, grade) in GRADES_PCT.into_iter().enumerate() {
        let theta = (grade / 100.0).atan();
        let load = (0..=SAMPLES).map(|i| {
            let v = v_max_mps * i as f64 / SAMPLES as f64;
            let n = road
                .moving_terms(v, theta.sin(), theta.cos())
                .force_n(mass_kg);
            (v / MPS_PER_KPH, n / 1000.0)
        });
        let style = BLACK.mix(GREYS[k]);
        chart
            .draw_series(DashedLineSeries::new(load, 6, 4, style.stroke_width(1)))?
            .label(format!("road load {grade} % grade"))
            .legend(move |(x, y)| PathElement::new(vec![(x - 10, y), (x + 10, y)], style));
    }
    super::draw_legend(&mut chart)?;
    Ok(())
}

fn draw_run(
    area: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
    run: &[(f64, f64)],
    t_100_s: Option<f64>,
) -> anyhow::Result<()> {
    let end_s = run.last().map_or(1.0, |p| p.0).max(1.0);
    let title = match t_100_s {
        Some(t) => format!("full-load run: 0–100 km/h in {t:.2} s"),
        None => "full-load run: 100 km/h not reached".to_string(),
    };
    let mut chart = super::titled_chart(
        area,
        &title,
        (0.0..end_s * 1.02, &axis_label("time_s")),
        (0.0..105.0, &axis_label("speed_kph")),
    )?;
    chart.draw_series(LineSeries::new(
        run.iter().copied(),
        PALETTE[0].stroke_width(2),
    ))?;
    Ok(())
}
