//! `pevsize plot trace TRACE.csv`: a trace written by `simulate --trace` as
//! stacked panels sharing the time axis — speed, gear and engine speed, and
//! for hybrids and BEVs the SOC and the hybrid's mode — each panel drawn
//! when the trace has its column.

use std::path::PathBuf;

use anyhow::{bail, Context};
use plotters::prelude::*;

use super::{axis_label, caption_style, padded, render, Marker};

/// Arguments of `pevsize plot trace`.
#[derive(Debug, clap::Args)]
pub struct TraceArgs {
    /// Trace CSV written by `pevsize simulate --trace`.
    trace: PathBuf,
    /// SVG file to write [default: the trace's name with .svg].
    #[arg(short = 'o', long = "out", value_name = "trace.svg")]
    out: Option<PathBuf>,
}

/// How a panel draws its column.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Shape {
    /// A line through the samples.
    Line,
    /// A staircase (a value held over the step).
    Steps,
    /// A staircase over named levels ([`MODES`]).
    Modes,
}

/// The panels, top to bottom: column and shape.
const PANELS: [(&str, Shape); 5] = [
    ("speed_kph", Shape::Line),
    ("gear", Shape::Steps),
    ("engine_speed_rpm", Shape::Line),
    ("soc", Shape::Line),
    ("mode", Shape::Modes),
];
/// Hybrid modes, bottom level first.
const MODES: [&str; 5] = ["standstill", "regen", "electric", "hybrid", "engine"];
/// Most trace rows read.
const MAX_ROWS: usize = 2_000_000;
/// Most samples drawn per panel; above it every k-th row is.
const MAX_DRAWN: usize = 20_000;
/// Height of one panel, px.
const PANEL_PX: u32 = 170;
/// Height of the title band, px.
const TITLE_PX: u32 = 40;

/// Writes the trace plot.
pub fn run(args: &TraceArgs) -> anyhow::Result<String> {
    let trace = Trace::read(&args.trace).with_context(|| args.trace.display().to_string())?;
    let title = format!(
        "trace {}",
        args.trace.file_name().unwrap_or_default().to_string_lossy()
    );
    let panels = trace.panels();
    let height = TITLE_PX + PANEL_PX * panels.len() as u32;
    let svg = render((super::WIDTH_PX, height), |root| {
        let root = root.titled(&title, caption_style())?;
        let areas = root.split_evenly((panels.len(), 1));
        for (k, (area, panel)) in areas.iter().zip(&panels).enumerate() {
            draw_panel(area, &trace, panel, k + 1 == panels.len())?;
        }
        Ok(Vec::<Marker>::new())
    })?;
    let out = super::out_path(&args.out, || args.trace.with_extension("svg"));
    super::write_svg(&out, &svg, &format!("{} panels", panels.len()))
}

/// The columns of a trace file that a panel can show.
struct Trace {
    header: Vec<String>,
    time_s: Vec<f64>,
    /// Per column of `header`: its text per row.
    cells: Vec<Vec<String>>,
}

impl Trace {
    fn read(path: &std::path::Path) -> anyhow::Result<Self> {
        let mut reader = csv::Reader::from_path(path)?;
        let header: Vec<String> = reader.headers()?.iter().map(String::from).collect();
        let time = header
            .iter()
            .position(|h| h == "time_s")
            .context("no time_s column: not a trace written by `pevsize simulate --trace`")?;
        let wanted: Vec<usize> = (0..header.len())
            .filter(|&i| PANELS.iter().any(|(c, _)| *c == header[i]))
            .collect();
        let mut trace = Trace {
            time_s: Vec::new(),
            cells: vec![Vec::new(); header.len()],
            header,
        };
        for (n, record) in reader.records().enumerate() {
            if n == MAX_ROWS {
                bail!("more than {MAX_ROWS} rows");
            }
            let record = record?;
            let field = |i: usize| record.get(i).unwrap_or("");
            let t: f64 = field(time)
                .parse()
                .with_context(|| format!("line {}: time_s `{}`", n + 2, field(time)))?;
            trace.time_s.push(t);
            for &i in &wanted {
                trace.cells[i].push(field(i).to_string());
            }
        }
        if trace.time_s.is_empty() {
            bail!("the trace has no rows");
        }
        Ok(trace)
    }

    /// The panels this trace has columns for.
    fn panels(&self) -> Vec<(usize, &'static str, Shape)> {
        PANELS
            .iter()
            .filter_map(|&(name, shape)| {
                let i = self.header.iter().position(|h| h == name)?;
                Some((i, name, shape))
            })
            .collect()
    }

    /// (time, value) of column `i`, every k-th row past [`MAX_DRAWN`];
    /// modes as their level in [`MODES`].
    fn series(&self, i: usize, shape: Shape) -> Vec<(f64, f64)> {
        let stride = self.time_s.len().div_ceil(MAX_DRAWN).max(1);
        self.time_s
            .iter()
            .zip(&self.cells[i])
            .step_by(stride)
            .filter_map(|(&t, text)| {
                let value = match shape {
                    Shape::Modes => MODES.iter().position(|m| m == text)? as f64,
                    _ => text.parse::<f64>().ok().filter(|v| v.is_finite())?,
                };
                Some((t, value))
            })
            .collect()
    }
}

/// A staircase through `points`: each value held until the next sample.
fn staircase(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(2 * points.len());
    for pair in points.windows(2) {
        out.push(pair[0]);
        out.push((pair[1].0, pair[0].1));
    }
    out.extend(points.last());
    out
}

fn draw_panel(
    area: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
    trace: &Trace,
    &(column, name, shape): &(usize, &'static str, Shape),
    bottom: bool,
) -> anyhow::Result<()> {
    let points = trace.series(column, shape);
    let time = padded(trace.time_s.iter().copied());
    let time = time.start.max(0.0)..time.end;
    let values = match shape {
        Shape::Modes => -0.5..MODES.len() as f64 - 0.5,
        _ => padded(points.iter().map(|p| p.1)),
    };
    let mut chart = ChartBuilder::on(area)
        .margin_left(12)
        .margin_right(24)
        .margin_top(6)
        .x_label_area_size(if bottom { 44 } else { 20 })
        .y_label_area_size(90)
        .build_cartesian_2d(time, values)?;
    let x_desc = if bottom {
        axis_label("time_s")
    } else {
        String::new()
    };
    let mode_name = |v: &f64| {
        let level = v.round();
        MODES
            .get(level as usize)
            .filter(|_| (v - level).abs() < 1e-6 && level >= 0.0)
            .map_or(String::new(), |m| m.to_string())
    };
    let ticks: Option<&dyn Fn(&f64) -> String> = match shape {
        Shape::Modes => Some(&mode_name),
        _ => None,
    };
    super::draw_axes(&mut chart, &x_desc, &axis_label(name), ticks)?;
    let drawn = match shape {
        Shape::Line => points,
        Shape::Steps | Shape::Modes => staircase(&points),
    };
    chart.draw_series(LineSeries::new(
        drawn,
        RGBColor(31, 95, 191).stroke_width(1),
    ))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_staircase_holds_each_value_to_the_next_sample() {
        let points = [(0.0, 1.0), (1.0, 2.0), (2.0, 2.0)];
        assert_eq!(
            staircase(&points),
            [(0.0, 1.0), (1.0, 1.0), (1.0, 2.0), (2.0, 2.0), (2.0, 2.0)]
        );
    }
}
