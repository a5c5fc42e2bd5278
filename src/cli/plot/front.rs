//! `pevsize plot front DIR`: a sweep's front from its output folder — a line
//! through the front designs sorted by x, each design a marker whose hover
//! text gives its design_id, swept values and the plotted metrics; with
//! `all.csv` the other evaluated designs in grey, infeasible ones hollow red.

use std::collections::HashSet;
use std::fs::File;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context};
use plotters::prelude::*;

use super::{axis_label, padded, render, short_number, Marker};
use pevsize::sweep::output::{DesignRow, Layout};
use pevsize::sweep::{FrontKind, Summary};

/// Arguments of `pevsize plot front`.
#[derive(Debug, clap::Args)]
pub struct FrontArgs {
    /// Output folder of `pevsize sweep` (front.csv, summary.json, all.csv if written).
    dir: PathBuf,
    /// Column of front.csv on the x axis: a metric (energy_wh_per_km,
    /// accel_0_60_mph_s, test_mass_kg, …) or a swept field
    /// (engine.displacement_l, …) [default: the first objective].
    #[arg(long, value_name = "METRIC")]
    x: Option<String>,
    /// Column of front.csv on the y axis, as for --x [default: the second objective].
    #[arg(long, value_name = "METRIC")]
    y: Option<String>,
    /// SVG file to write [default: DIR/front.svg].
    #[arg(short = 'o', long = "out", value_name = "front.svg")]
    out: Option<PathBuf>,
}

/// Most designs of `all.csv` drawn; above it every k-th design is.
const MAX_OTHER_DESIGNS: u64 = 20_000;
/// Figure height, px.
const HEIGHT_PX: u32 = 600;

/// Writes the front plot.
pub fn run(args: &FrontArgs) -> anyhow::Result<String> {
    let (svg, shown) = front_svg(&args.dir, args.x.as_deref(), args.y.as_deref())?;
    let out = super::out_path(&args.out, || args.dir.join("front.svg"));
    super::write_svg(&out, &svg, &format!("front of {shown} designs"))
}

/// Where a plotted value comes from in a row.
#[derive(Debug, Clone, Copy)]
enum Column {
    Parameter(usize),
    Metric(usize),
}

impl Column {
    fn find(layout: &Layout, name: &str) -> anyhow::Result<Self> {
        if let Some(i) = layout.parameters.iter().position(|p| p == name) {
            return Ok(Column::Parameter(i));
        }
        if let Some(i) = layout.metrics.iter().position(|m| m == name) {
            return Ok(Column::Metric(i));
        }
        bail!(
            "`{name}` is not a column of this sweep; choose one of {}",
            layout
                .parameters
                .iter()
                .chain(&layout.metrics)
                .cloned()
                .collect::<Vec<_>>()
                .join(", ")
        )
    }

    fn value(self, row: &DesignRow) -> Option<f64> {
        match self {
            Column::Parameter(i) => row.values.get(i).copied(),
            Column::Metric(i) => row.evaluation.metrics.get(i).copied().flatten(),
        }
        .filter(|v| v.is_finite())
    }
}

/// The plotted columns: the names given, else the first two objectives
/// (with one objective: the first swept field against it).
fn columns(summary: &Summary, x: Option<&str>, y: Option<&str>) -> anyhow::Result<[String; 2]> {
    let layout = &summary.layout;
    let objective = |k: usize| layout.objectives.get(k).map(|&i| layout.metrics[i].clone());
    let (default_x, default_y) = match (objective(0), objective(1)) {
        (Some(a), Some(b)) => (Some(a), Some(b)),
        (a, None) => (layout.parameters.first().cloned(), a),
        (None, b) => (None, b),
    };
    let pick = |given: Option<&str>, default: Option<String>, axis: &str| {
        given
            .map(String::from)
            .or(default)
            .with_context(|| format!("name the metric of the {axis} axis (--{axis})"))
    };
    Ok([pick(x, default_x, "x")?, pick(y, default_y, "y")?])
}

/// An evaluated design of `all.csv` off the front: where it plots, and
/// whether it is feasible.
type Other = (f64, f64, bool);

/// The SVG of the front in sweep output folder `dir`, with the number of
/// front designs drawn.
pub fn front_svg(dir: &Path, x: Option<&str>, y: Option<&str>) -> anyhow::Result<(String, usize)> {
    let (_, shard) =
        crate::cli::sweep::read_shard(dir).with_context(|| dir.display().to_string())?;
    let summary = &shard.summary;
    let [x_name, y_name] = columns(summary, x, y)?;
    let (cx, cy) = (
        Column::find(&summary.layout, &x_name)?,
        Column::find(&summary.layout, &y_name)?,
    );
    let mut front: Vec<(f64, f64, &DesignRow)> = shard
        .rows
        .iter()
        .filter_map(|r| Some((cx.value(r)?, cy.value(r)?, r)))
        .collect();
    front.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    let front_ids: HashSet<u64> = shard.rows.iter().map(|r| r.design_id).collect();
    let others = read_others(dir, summary, &front_ids, (cx, cy))?;
    let title = format!(
        "{} — {} front designs{}",
        summary.vehicle,
        front.len(),
        match summary.front {
            FrontKind::Feasible => "",
            _ => " (none feasible: least violation)",
        }
    );
    let chart = FrontChart {
        title: &title,
        names: [&x_name, &y_name],
        layout: &summary.layout,
        front: &front,
        others: &others,
        feasible: summary.front == FrontKind::Feasible,
    };
    let svg = render((super::WIDTH_PX, HEIGHT_PX), |root| chart.draw(root))?;
    Ok((svg, front.len()))
}

/// The designs of `all.csv` (when written) that are not on the front and
/// have both values; every k-th one when there are more than
/// [`MAX_OTHER_DESIGNS`].
fn read_others(
    dir: &Path,
    summary: &Summary,
    front_ids: &HashSet<u64>,
    (cx, cy): (Column, Column),
) -> anyhow::Result<Vec<Other>> {
    let path = dir.join("all.csv");
    let Ok(file) = File::open(&path) else {
        return Ok(Vec::new());
    };
    let stride = summary.designs_evaluated.div_ceil(MAX_OTHER_DESIGNS).max(1);
    let mut reader = csv::Reader::from_reader(file);
    let mut others = Vec::new();
    for (i, record) in reader.records().enumerate() {
        if !(i as u64).is_multiple_of(stride) {
            continue;
        }
        let record = record.with_context(|| format!("{}", path.display()))?;
        let row = summary
            .layout
            .row(&record)
            .with_context(|| format!("{}", path.display()))?;
        if front_ids.contains(&row.design_id) || row.evaluation.failure.is_some() {
            continue;
        }
        if let (Some(x), Some(y)) = (cx.value(&row), cy.value(&row)) {
            others.push((x, y, row.feasible()));
        }
    }
    Ok(others)
}

/// What the front chart shows.
struct FrontChart<'a> {
    title: &'a str,
    names: [&'a str; 2],
    layout: &'a Layout,
    front: &'a [(f64, f64, &'a DesignRow)],
    others: &'a [Other],
    feasible: bool,
}

impl FrontChart<'_> {
    /// The plotted window: the front's range widened by at most one front
    /// span each way to show the other designs around it.
    fn window(&self) -> (std::ops::Range<f64>, std::ops::Range<f64>) {
        let axis = |pick: fn(&(f64, f64)) -> f64| {
            let front = padded(self.front.iter().map(|p| pick(&(p.0, p.1))));
            let span = front.end - front.start;
            let all = padded(
                self.front
                    .iter()
                    .map(|p| pick(&(p.0, p.1)))
                    .chain(self.others.iter().map(|o| pick(&(o.0, o.1)))),
            );
            all.start.max(front.start - span)..all.end.min(front.end + span)
        };
        (axis(|p| p.0), axis(|p| p.1))
    }

    fn draw(
        &self,
        root: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
    ) -> anyhow::Result<Vec<Marker>> {
        let (xr, yr) = self.window();
        let (x_desc, y_desc) = (axis_label(self.names[0]), axis_label(self.names[1]));
        let mut chart = super::titled_chart(
            root,
            self.title,
            (xr.clone(), &x_desc),
            (yr.clone(), &y_desc),
        )?;
        let inside = |x: f64, y: f64| xr.contains(&x) && yr.contains(&y);
        let grey = RGBColor(170, 170, 170);
        let red = RGBColor(214, 96, 77);
        let feasible = self.others.iter().filter(|o| o.2 && inside(o.0, o.1));
        chart
            .draw_series(feasible.map(|o| Circle::new((o.0, o.1), 2, grey.mix(0.6).filled())))?
            .label("other feasible designs")
            .legend(move |(x, y)| Circle::new((x, y), 3, grey.filled()));
        let infeasible = self.others.iter().filter(|o| !o.2 && inside(o.0, o.1));
        chart
            .draw_series(infeasible.map(|o| Circle::new((o.0, o.1), 2, red.mix(0.5))))?
            .label("infeasible designs")
            .legend(move |(x, y)| Circle::new((x, y), 3, red));
        let line = self.front.iter().map(|p| (p.0, p.1));
        chart
            .draw_series(LineSeries::new(line, BLUE.stroke_width(2)))?
            .label("Pareto front")
            .legend(|(x, y)| {
                PathElement::new(vec![(x - 10, y), (x + 10, y)], BLUE.stroke_width(2))
            });
        super::draw_legend(&mut chart)?;
        Ok(self
            .front
            .iter()
            .map(|(x, y, row)| {
                let (x_px, y_px) = chart.backend_coord(&(*x, *y));
                Marker {
                    x_px,
                    y_px,
                    radius_px: 4.5,
                    class: "front-point",
                    fill: if self.feasible { "#1f5fbf" } else { "#d6604d" },
                    stroke: "#ffffff",
                    title: self.hover(row, *x, *y),
                }
            })
            .collect())
    }

    /// "design 15: engine.displacement_l = 1, …; energy_wh_per_km = 358.59, …".
    fn hover(&self, row: &DesignRow, x: f64, y: f64) -> String {
        let swept: Vec<String> = self
            .layout
            .parameters
            .iter()
            .zip(&row.values)
            .map(|(p, v)| format!("{p} = {}", short_number(*v)))
            .collect();
        let feasible = if row.feasible() { "" } else { " (infeasible)" };
        format!(
            "design {}{feasible}: {}; {} = {}, {} = {}",
            row.design_id,
            swept.join(", "),
            self.names[0],
            short_number(x),
            self.names[1],
            short_number(y)
        )
    }
}
