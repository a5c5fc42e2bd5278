//! `pevsize plot map VEHICLE.toml`: a machine's efficiency contours up to
//! its full-load curve, with a cycle's operating points — binned on the
//! map, marker area ∝ the bin's share of the cycle time — like the engine
//! maps of the EcoCAR study.
//!
//! The contours are marching squares (the `contour` crate) on the map's
//! (speed, fraction of full load) grid, mapped back to torque: each line
//! ends on the full-load curve.

use std::path::PathBuf;

use anyhow::Context;
use plotters::prelude::*;

use super::{axis_label, render, short_number, Marker, FONT};
use pevsize::sim::map::efficiency_map;
use pevsize::sim::trace::{trace, TraceRow};

/// Arguments of `pevsize plot map`.
#[derive(Debug, clap::Args)]
pub struct MapPlotArgs {
    /// Vehicle file (TOML).
    vehicle: PathBuf,
    #[arg(long, value_name = "NAME|FILE.csv", help = crate::cli::cycle_help(
        "Cycle whose operating points are drawn", " [default: the procedure's first, udds505]"
    ))]
    cycle: Option<String>,
    /// Map a hybrid's motor instead of its engine.
    #[arg(long)]
    motor: bool,
    /// SVG file to write.
    #[arg(
        short = 'o',
        long = "out",
        value_name = "map.svg",
        default_value = "map.svg"
    )]
    out: PathBuf,
}

/// Speeds of the map grid (plus the peak speeds).
const SPEEDS: usize = 80;
/// Torque levels per speed.
const TORQUES: usize = 50;
/// Contour spacing in efficiency.
const CONTOUR_STEP: f64 = 0.02;
/// Most contour lines drawn (the highest efficiencies).
const MAX_CONTOURS: usize = 10;
/// Operating-point bins along speed and torque.
const BINS: (usize, usize) = (36, 24);
/// Radius of the marker of the busiest bin, px.
const MAX_RADIUS_PX: f64 = 14.0;
/// Torque axis over the peak torque (room for the legend).
const HEADROOM: f64 = 1.3;
/// Figure height, px.
const HEIGHT_PX: u32 = 620;
/// Contour colours, lowest efficiency first.
const PALETTE: [RGBColor; MAX_CONTOURS] = [
    RGBColor(68, 1, 84),
    RGBColor(72, 40, 120),
    RGBColor(62, 74, 137),
    RGBColor(49, 104, 142),
    RGBColor(38, 130, 142),
    RGBColor(31, 158, 137),
    RGBColor(53, 183, 121),
    RGBColor(109, 205, 89),
    RGBColor(180, 222, 44),
    RGBColor(220, 200, 30),
];

/// Writes the map plot.
pub fn run(args: &MapPlotArgs) -> anyhow::Result<String> {
    let vehicle = crate::cli::load_vehicle(&args.vehicle)?;
    let machine = crate::cli::map::select_machine(&vehicle, args.motor, &args.vehicle)?;
    let cycle = crate::cli::simulate::prepared_cycle(&vehicle, args.cycle.as_deref())?;
    let grid = MapGrid::new(machine.map.as_ref());
    let mut rows = Vec::new();
    trace(&vehicle, &cycle, |row| rows.push(row))
        .with_context(|| args.vehicle.display().to_string())?;
    let points = OperatingPoints::of(&rows, machine.role, &grid);
    let title = format!(
        "{}: {} map, {} operating points",
        vehicle.name, machine.role, cycle.name
    );
    let svg = render((super::WIDTH_PX, HEIGHT_PX), |root| {
        draw(root, &title, &grid, &points)
    })?;
    super::write_svg(&args.out, &svg, &format!("{} map", machine.role))
}

/// A contour line: (rpm, N·m) points.
type Polyline = Vec<(f64, f64)>;

/// The efficiency map on a (speed, fraction of full load) grid.
struct MapGrid {
    /// Speeds, rpm, ascending.
    speeds_rpm: Vec<f64>,
    /// Full-load torque at each speed, N·m.
    full_load_nm: Vec<f64>,
    /// Efficiency at speed i and level j (j = 0: no torque), row-major by level.
    efficiency: Vec<f64>,
}

impl MapGrid {
    fn new(machine: &dyn pevsize::components::Mappable) -> Self {
        let points = efficiency_map(machine, SPEEDS, TORQUES, None);
        let columns: Vec<_> = points.chunks(TORQUES).collect();
        let n = columns.len();
        let mut efficiency = vec![0.0; n * (TORQUES + 1)];
        for (i, column) in columns.iter().enumerate() {
            for (j, p) in column.iter().enumerate() {
                efficiency[(j + 1) * n + i] = if p.efficiency.is_finite() {
                    p.efficiency
                } else {
                    0.0
                };
            }
        }
        MapGrid {
            speeds_rpm: columns.iter().map(|c| c[0].speed_rpm).collect(),
            full_load_nm: columns.iter().map(|c| c[TORQUES - 1].torque_nm).collect(),
            efficiency,
        }
    }

    fn peak_efficiency(&self) -> f64 {
        self.efficiency.iter().copied().fold(0.0, f64::max)
    }

    fn peak_torque_nm(&self) -> f64 {
        self.full_load_nm.iter().copied().fold(0.0, f64::max)
    }

    fn speed_range_rpm(&self) -> (f64, f64) {
        (
            self.speeds_rpm[0],
            self.speeds_rpm[self.speeds_rpm.len() - 1],
        )
    }

    /// (speed, torque) of grid coordinate (i, j), fractional indices.
    fn at(&self, i: f64, j: f64) -> (f64, f64) {
        let last = self.speeds_rpm.len() - 1;
        let i = i.clamp(0.0, last as f64);
        let k = (i.floor() as usize).min(last.saturating_sub(1));
        let f = i - k as f64;
        let lerp = |v: &[f64]| v[k] + f * (v[(k + 1).min(last)] - v[k]);
        let level = j.clamp(0.0, TORQUES as f64) / TORQUES as f64;
        (lerp(&self.speeds_rpm), level * lerp(&self.full_load_nm))
    }

    /// The efficiency contours: (level, polylines in (rpm, N·m)).
    fn contours(&self) -> anyhow::Result<Vec<(f64, Vec<Polyline>)>> {
        let peak = self.peak_efficiency();
        let top = (peak / CONTOUR_STEP).ceil() as usize;
        let levels: Vec<f64> = (1..top)
            .rev()
            .take(MAX_CONTOURS)
            .map(|k| k as f64 * CONTOUR_STEP)
            .filter(|&l| l < peak)
            .collect();
        let (dx, dy) = (self.speeds_rpm.len(), TORQUES + 1);
        let lines = contour::ContourBuilder::new(dx, dy, true)
            .lines(&self.efficiency, &levels)
            .context("cannot trace the efficiency contours")?;
        Ok(lines
            .iter()
            .map(|line| {
                let polylines = line
                    .geometry()
                    .0
                    .iter()
                    .flat_map(|ring| self.interior_runs(&ring.0, dx, dy))
                    .collect();
                (line.threshold(), polylines)
            })
            .collect())
    }

    /// A contour ring split where it runs along the grid's border (the
    /// builder closes rings outside the grid), mapped to (rpm, N·m).
    fn interior_runs(&self, ring: &[contour::Pt], dx: usize, dy: usize) -> Vec<Polyline> {
        let on_border =
            |c: &contour::Pt| c.x <= 0.0 || c.y <= 0.0 || c.x >= dx as f64 || c.y >= dy as f64;
        let mut runs = vec![Vec::new()];
        for c in ring {
            if on_border(c) {
                runs.push(Vec::new());
            } else if let Some(run) = runs.last_mut() {
                // Grid value k sits at coordinate k + 0.5.
                run.push(self.at(c.x - 0.5, c.y - 0.5));
            }
        }
        runs.retain(|r| r.len() > 1);
        runs
    }
}

/// A cycle's operating points binned on the map: (rpm, N·m, share of the
/// cycle time), and the share of the time at positive torque.
struct OperatingPoints {
    bins: Vec<(f64, f64, f64)>,
    driving_share: f64,
}

impl OperatingPoints {
    fn of(rows: &[TraceRow], role: &str, grid: &MapGrid) -> Self {
        let (lo, hi) = grid.speed_range_rpm();
        let top_nm = grid.peak_torque_nm().max(1e-9);
        let (nx, ny) = BINS;
        let mut sums = vec![(0.0, 0.0, 0.0); nx * ny];
        let (mut previous_s, mut total_s) = (0.0, 0.0);
        for row in rows {
            let dt_s = row.time_s - previous_s;
            previous_s = row.time_s;
            total_s += dt_s;
            let (speed, torque) = match role {
                "motor" => (row.motor_speed_rpm, row.motor_torque_nm),
                _ => (row.engine_speed_rpm, row.engine_torque_nm),
            };
            let (Some(rpm), Some(nm)) = (speed, torque) else {
                continue;
            };
            if rpm <= 0.0 || nm <= 0.0 {
                continue;
            }
            let bx = (((rpm - lo) / (hi - lo).max(1e-9)) * nx as f64).clamp(0.0, nx as f64 - 1.0);
            let by = ((nm / top_nm) * ny as f64).clamp(0.0, ny as f64 - 1.0);
            let bin = &mut sums[by as usize * nx + bx as usize];
            *bin = (bin.0 + dt_s, bin.1 + dt_s * rpm, bin.2 + dt_s * nm);
        }
        let total_s = total_s.max(1e-9);
        let bins: Vec<_> = sums
            .into_iter()
            .filter(|b| b.0 > 0.0)
            .map(|(t, rpm_t, nm_t)| (rpm_t / t, nm_t / t, t / total_s))
            .collect();
        let driving_share = bins.iter().map(|b| b.2).sum();
        OperatingPoints {
            bins,
            driving_share,
        }
    }
}

fn draw(
    root: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
    title: &str,
    grid: &MapGrid,
    points: &OperatingPoints,
) -> anyhow::Result<Vec<Marker>> {
    let (lo, hi) = grid.speed_range_rpm();
    let top_nm = grid.peak_torque_nm() * HEADROOM;
    let mut chart = super::titled_chart(
        root,
        title,
        (0.0..hi * 1.02, &axis_label("speed_rpm")),
        (0.0..top_nm, &axis_label("torque_nm")),
    )?;
    for (k, (level, polylines)) in grid.contours()?.iter().enumerate().rev() {
        let color = PALETTE[(PALETTE.len() - 1).saturating_sub(k)];
        for line in polylines {
            chart.draw_series(LineSeries::new(line.iter().copied(), color.stroke_width(1)))?;
        }
        if let Some(longest) = polylines.iter().max_by_key(|l| l.len()) {
            let at = longest[longest.len() / 2];
            let text = format!("{:.0} %", level * 100.0);
            chart.draw_series([Text::new(text, at, (FONT, 12).into_font().color(&color))])?;
        }
    }
    let full_load = grid
        .speeds_rpm
        .iter()
        .copied()
        .zip(grid.full_load_nm.iter().copied())
        .filter(|(rpm, _)| *rpm >= lo);
    chart
        .draw_series(LineSeries::new(full_load, BLACK.stroke_width(3)))?
        .label("full load")
        .legend(|(x, y)| PathElement::new(vec![(x - 10, y), (x + 10, y)], BLACK.stroke_width(3)));
    let orange = RGBColor(230, 120, 20);
    chart
        .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
        .label(format!(
            "operating points, area ∝ time share ({:.0} % of the cycle time at torque > 0)",
            points.driving_share * 100.0
        ))
        .legend(move |(x, y)| Circle::new((x, y), 5, orange.filled()));
    super::draw_legend(&mut chart)?;
    let busiest = points.bins.iter().map(|b| b.2).fold(1e-12, f64::max);
    Ok(points
        .bins
        .iter()
        .map(|&(rpm, nm, share)| {
            let (x_px, y_px) = chart.backend_coord(&(rpm, nm));
            Marker {
                x_px,
                y_px,
                radius_px: (MAX_RADIUS_PX * (share / busiest).sqrt()).max(1.5),
                class: "operating-point",
                fill: "#e67814",
                stroke: "#7a3a00",
                title: format!(
                    "{} rpm, {} N·m: {:.2} % of the cycle time",
                    short_number(rpm),
                    short_number(nm),
                    share * 100.0
                ),
            }
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_coordinates_map_to_speed_and_a_share_of_full_load() {
        let grid = MapGrid {
            speeds_rpm: vec![1000.0, 2000.0, 3000.0],
            full_load_nm: vec![100.0, 120.0, 110.0],
            efficiency: vec![0.0; 3 * (TORQUES + 1)],
        };
        assert_eq!(grid.at(0.0, TORQUES as f64), (1000.0, 100.0));
        assert_eq!(grid.at(1.5, TORQUES as f64 / 2.0), (2500.0, 57.5));
        assert_eq!(grid.at(9.0, 99.0), (3000.0, 110.0));
    }
}
