//! `pevsize plot front|map|wot|trace`: figures as SVG files (plotters' SVG
//! backend: text stays SVG text, so no font file is read). Every axis label
//! names its unit; markers that carry data (front designs, operating points)
//! are SVG circles with a class and a `<title>` (hover text).

mod front;
mod map;
mod trace;
mod wot;

use std::fmt::Write as _;
use std::ops::Range;
use std::path::{Path, PathBuf};

use anyhow::Context;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

pub use front::front_svg;

/// Arguments of `pevsize plot`.
#[derive(Debug, clap::Args)]
pub struct PlotArgs {
    #[command(subcommand)]
    figure: Figure,
}

#[derive(Debug, clap::Subcommand)]
enum Figure {
    /// A sweep's Pareto front (from its output folder), other designs greyed.
    Front(front::FrontArgs),
    /// A machine's efficiency map with the full-load curve and a cycle's operating points.
    Map(map::MapPlotArgs),
    /// Tractive force per gear against road load on grades, and the 0-100 km/h run.
    Wot(wot::WotArgs),
    /// A trace CSV (`simulate --trace`) as stacked panels over time.
    Trace(trace::TraceArgs),
}

/// Draws the figure and writes it.
pub fn run(args: &PlotArgs) -> anyhow::Result<String> {
    match &args.figure {
        Figure::Front(a) => front::run(a),
        Figure::Map(a) => map::run(a),
        Figure::Wot(a) => wot::run(a),
        Figure::Trace(a) => trace::run(a),
    }
}

/// Writes `svg` to `path` (atomically) and returns the line saying so.
fn write_svg(path: &Path, svg: &str, what: &str) -> anyhow::Result<String> {
    super::output::write_atomically(path, svg.as_bytes())
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(format!("{what} -> {}\n", path.display()))
}

/// `path`, or `default` when not given.
fn out_path(path: &Option<PathBuf>, default: impl FnOnce() -> PathBuf) -> PathBuf {
    path.clone().unwrap_or_else(default)
}

/// Font family of every text (resolved by the viewer; no font file needed).
const FONT: &str = "sans-serif";
/// Figure width, px.
const WIDTH_PX: u32 = 900;

/// Caption style.
fn caption_style() -> TextStyle<'static> {
    (FONT, 20).into_font().into()
}

/// Axis-label style.
fn label_style() -> TextStyle<'static> {
    (FONT, 15).into_font().into()
}

/// A chart with real axes on an SVG drawing area.
type Chart<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// A captioned chart on `area` over `x` × `y`, its axes drawn and labelled
/// `x_desc` and `y_desc`.
fn titled_chart<'a, 'b>(
    area: &'a DrawingArea<SVGBackend<'b>, plotters::coord::Shift>,
    title: &str,
    (x, x_desc): (Range<f64>, &str),
    (y, y_desc): (Range<f64>, &str),
) -> anyhow::Result<Chart<'a, 'b>> {
    let mut chart = ChartBuilder::on(area)
        .caption(title, caption_style())
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(72)
        .build_cartesian_2d(x, y)?;
    draw_axes(&mut chart, x_desc, y_desc, None)?;
    Ok(chart)
}

/// Draws the axes of `chart`: labels `x_desc` and `y_desc` (with their
/// units), short tick numbers (or `y_ticks` names), no minor grid.
fn draw_axes(
    chart: &mut Chart<'_, '_>,
    x_desc: &str,
    y_desc: &str,
    y_ticks: Option<&dyn Fn(&f64) -> String>,
) -> anyhow::Result<()> {
    let short = |v: &f64| short_number(*v);
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(x_desc)
        .y_desc(y_desc)
        .axis_desc_style(label_style())
        .label_style((FONT, 12))
        .light_line_style(WHITE.mix(0.0))
        .x_label_formatter(&short)
        .y_label_formatter(y_ticks.unwrap_or(&short));
    mesh.draw()?;
    Ok(())
}

/// Draws the series labels of `chart` in a box at its upper right.
fn draw_legend<'a, 'b: 'a>(chart: &mut Chart<'a, 'b>) -> anyhow::Result<()> {
    chart
        .configure_series_labels()
        .label_font(label_style())
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperRight)
        .draw()?;
    Ok(())
}

/// A data marker drawn after the chart: an SVG circle with a class and
/// hover text.
struct Marker {
    x_px: i32,
    y_px: i32,
    radius_px: f64,
    class: &'static str,
    fill: &'static str,
    stroke: &'static str,
    title: String,
}

/// Draws with plotters into an SVG of `size` px, then appends `markers`
/// (returned by `draw`) as a group of circles on top.
fn render(
    size: (u32, u32),
    draw: impl FnOnce(
        &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
    ) -> anyhow::Result<Vec<Marker>>,
) -> anyhow::Result<String> {
    let mut svg = String::new();
    let markers = {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE)?;
        let markers = draw(&root)?;
        root.present()?;
        markers
    };
    let end = svg
        .rfind("</svg>")
        .context("the SVG backend wrote no closing tag")?;
    svg.insert_str(end, &markers_svg(&markers));
    Ok(svg)
}

fn markers_svg(markers: &[Marker]) -> String {
    let mut group = String::from("<g class=\"markers\">\n");
    for m in markers {
        let _ = writeln!(
            group,
            "<circle class=\"{}\" cx=\"{}\" cy=\"{}\" r=\"{:.2}\" fill=\"{}\" stroke=\"{}\" fill-opacity=\"0.8\"><title>{}</title></circle>",
            m.class,
            m.x_px,
            m.y_px,
            m.radius_px,
            m.fill,
            m.stroke,
            xml_escape(&m.title)
        );
    }
    group.push_str("</g>\n");
    group
}

/// `text` with the XML special characters escaped.
pub fn xml_escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// The range of the finite `values`, padded by 5 % on each side (±1 when
/// they are all equal; 0..1 when there are none).
fn padded(values: impl IntoIterator<Item = f64>) -> Range<f64> {
    let (lo, hi) = values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if lo > hi {
        return 0.0..1.0;
    }
    let pad = if hi > lo { 0.05 * (hi - lo) } else { 1.0 };
    lo - pad..hi + pad
}

/// Unit suffixes of metric and column names, longest first, and how they
/// print.
const UNITS: [(&str, &str); 25] = [
    ("_l_per_100km", "L/100 km"),
    ("_wh_per_km", "Wh/km"),
    ("_g_per_km", "g/km"),
    ("_g_per_s", "g/s"),
    ("_per_kwh", "/kWh"),
    ("_mps2", "m/s²"),
    ("_steps", "steps"),
    ("_rpm", "rpm"),
    ("_kph", "km/h"),
    ("_mps", "m/s"),
    ("_pct", "%"),
    ("_mpg", "mpg"),
    ("_km", "km"),
    ("_kg", "kg"),
    ("_kw", "kW"),
    ("_kn", "kN"),
    ("_wh", "Wh"),
    ("_nm", "N·m"),
    ("_m2", "m²"),
    ("_s", "s"),
    ("_l", "L"),
    ("_w", "W"),
    ("_a", "A"),
    ("_v", "V"),
    ("_n", "N"),
];

/// An axis label for a metric or column name: the quantity and its unit
/// from the name's suffix (`energy_wh_per_km` → "energy (Wh/km)";
/// `accel_0_60_mph_s` → "accel 0–60 mph (s)"); "–" for a dimensionless one.
pub fn axis_label(name: &str) -> String {
    let leaf = name.rsplit('.').next().unwrap_or(name);
    let (stem, unit) = UNITS
        .iter()
        .find_map(|(suffix, unit)| {
            name.strip_suffix(suffix)
                .filter(|s| !s.is_empty())
                .map(|s| (s, *unit))
        })
        .unwrap_or(match leaf {
            "mpg" => (name, "mpg"),
            "series" | "parallel" => (name, "cells"),
            _ => (name, "–"),
        });
    format!("{} ({unit})", readable(stem))
}

/// Underscores as spaces, and `0_60` as `0–60`.
fn readable(stem: &str) -> String {
    let words: Vec<&str> = stem.split('_').collect();
    let mut text = String::new();
    for (i, word) in words.iter().enumerate() {
        if i > 0 {
            let numbers = |w: &str| !w.is_empty() && w.chars().all(|c| c.is_ascii_digit());
            text.push(if numbers(words[i - 1]) && numbers(word) {
                '–'
            } else {
                ' '
            });
        }
        text.push_str(word);
    }
    text
}

/// A number for hover text and tables: up to 6 significant digits.
pub fn short_number(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let digits = (5 - x.abs().log10().floor() as i32).clamp(0, 9) as usize;
    let text = format!("{x:.digits$}");
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_carry_the_unit_of_the_name() {
        assert_eq!(axis_label("energy_wh_per_km"), "energy (Wh/km)");
        assert_eq!(axis_label("accel_0_60_mph_s"), "accel 0–60 mph (s)");
        assert_eq!(
            axis_label("engine.displacement_l"),
            "engine.displacement (L)"
        );
        assert_eq!(
            axis_label("transmission.final_drive"),
            "transmission.final drive (–)"
        );
        assert_eq!(axis_label("battery.parallel"), "battery.parallel (cells)");
        assert_eq!(axis_label("mpg"), "mpg (mpg)");
        assert_eq!(
            axis_label("sustained_grade_gvwr_pct"),
            "sustained grade gvwr (%)"
        );
    }

    #[test]
    fn ranges_are_padded_and_never_empty() {
        assert_eq!(padded([1.0, 3.0]), 0.9..3.1);
        assert_eq!(padded([2.0, 2.0]), 1.0..3.0);
        assert_eq!(padded([f64::NAN]), 0.0..1.0);
    }

    #[test]
    fn numbers_are_short() {
        assert_eq!(short_number(872.5771004168836), "872.577");
        assert_eq!(short_number(1.6), "1.6");
        assert_eq!(short_number(105.0), "105");
    }
}
