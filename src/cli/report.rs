//! `pevsize report DIR`: one self-contained HTML page of a sweep's output
//! folder — the vehicle, the command that reproduces the run, the grid, the
//! counts and failures, edge warnings, the front plot (inline SVG) and the
//! front's designs sorted by the first objective. Inline CSS only: no
//! script, no fetch.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::Context;

use super::plot::{front_svg, short_number, xml_escape as html};
use pevsize::sweep::output::DesignRow;
use pevsize::sweep::{FrontKind, Summary};

/// Arguments of `pevsize report`.
#[derive(Debug, clap::Args)]
pub struct ReportArgs {
    /// Output folder of `pevsize sweep` (or `merge`).
    dir: PathBuf,
    /// HTML file to write [default: DIR/report.html].
    #[arg(short = 'o', long = "out", value_name = "report.html")]
    out: Option<PathBuf>,
}

const STYLE: &str = "body{font-family:sans-serif;margin:2em auto;max-width:1100px;color:#222}\
h1{font-size:1.6em}h2{font-size:1.2em;margin-top:1.6em;border-bottom:1px solid #ccc}\
table{border-collapse:collapse;font-size:0.9em}th,td{padding:2px 8px;border-bottom:1px solid #e4e4e4}\
th{text-align:left;background:#f2f2f2}td.n{text-align:right;font-variant-numeric:tabular-nums}\
code{background:#f4f4f4;padding:2px 4px}.warning{color:#a33}.ok{color:#276}\
.plot svg{max-width:100%;height:auto}";

/// Writes the report.
pub fn run(args: &ReportArgs) -> anyhow::Result<String> {
    let (_, shard) =
        super::sweep::read_shard(&args.dir).with_context(|| args.dir.display().to_string())?;
    let (svg, _) = front_svg(&args.dir, None, None)?;
    let page = page(&shard.summary, &shard.rows, &svg);
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| args.dir.join("report.html"));
    super::output::write_atomically(&out, page.as_bytes())
        .with_context(|| format!("cannot write {}", out.display()))?;
    Ok(format!("report -> {}\n", out.display()))
}

/// The HTML page.
fn page(summary: &Summary, front: &[DesignRow], svg: &str) -> String {
    let mut p = String::new();
    let name = html(&summary.vehicle);
    let _ = write!(
        p,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <title>pevsize sweep: {name}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n\
         <h1>Sweep of {name}</h1>\n"
    );
    let command = summary.command.as_deref().map_or_else(
        || "not recorded".to_string(),
        |c| format!("<code>{}</code>", html(c)),
    );
    let _ = writeln!(p, "<p class=\"command\">Reproduce with {command}</p>");
    p.push_str(&counts(summary));
    p.push_str(&grid(summary));
    p.push_str(&edges(summary));
    p.push_str(&failures(summary));
    let _ = writeln!(
        p,
        "<section id=\"front-plot\">\n<h2>Front</h2>\n<div class=\"plot\">\n{}</div>\n</section>",
        svg.trim_start_matches(|c| c != '<')
    );
    p.push_str(&front_table(summary, front));
    p.push_str("</body>\n</html>\n");
    p
}

/// A table of (name, value) rows.
fn pairs(rows: &[(&str, String)]) -> String {
    let mut t = String::from("<table class=\"counts\">\n");
    for (name, value) in rows {
        let _ = writeln!(t, "<tr><th>{name}</th><td class=\"n\">{value}</td></tr>");
    }
    t.push_str("</table>\n");
    t
}

fn counts(s: &Summary) -> String {
    let front = match s.front {
        FrontKind::Feasible => "feasible designs".to_string(),
        FrontKind::LeastViolation => format!(
            "no design is feasible: least total violation ({})",
            s.least_violation.map_or("–".into(), short_number)
        ),
        FrontKind::Empty => "empty: no design could be evaluated".to_string(),
    };
    let rows = [
        ("grid designs", s.grid_designs.to_string()),
        ("evaluated", s.designs_evaluated.to_string()),
        ("feasible", s.designs_feasible.to_string()),
        ("failed", s.designs_failed.to_string()),
        ("on the front", s.designs_on_front.to_string()),
        ("front of", html(&front)),
        ("objectives (minimised)", html(&s.objectives.join(", "))),
        ("constraints", html(&s.constraints.join(", "))),
        (
            "wall time (s)",
            s.wall_time_s
                .map_or_else(|| "— (merged shards)".into(), |t| format!("{t:.2}")),
        ),
        (
            "designs per second",
            s.designs_per_s
                .map_or_else(|| "—".into(), |d| format!("{d:.0}")),
        ),
        ("CPU time (s)", format!("{:.2}", s.cpu_time_s)),
        ("shard", s.shard.to_string()),
        ("grid hash", format!("<code>{}</code>", s.grid_hash)),
    ];
    format!(
        "<section id=\"counts\">\n<h2>Designs</h2>\n{}</section>\n",
        pairs(&rows)
    )
}

fn grid(s: &Summary) -> String {
    let mut t = String::from(
        "<section id=\"grid\">\n<h2>Grid</h2>\n<table class=\"grid\">\n<tr><th>axis</th>\
         <th>values</th><th>lowest</th><th>highest</th><th>front at lowest</th>\
         <th>front at highest</th><th>declared limit</th></tr>\n",
    );
    for b in &s.front_at_bounds {
        let limit = b.limit.map_or("", |l| l.name());
        let _ = writeln!(
            t,
            "<tr><td>{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td>\
             <td class=\"n\">{}</td><td class=\"n\">{}</td><td>{limit}</td></tr>",
            html(&b.axis),
            b.values,
            short_number(b.lowest),
            short_number(b.highest),
            b.at_lowest,
            b.at_highest
        );
    }
    t.push_str("</table>\n</section>\n");
    t
}

fn edges(s: &Summary) -> String {
    let warnings: Vec<String> = s
        .front_at_bounds
        .iter()
        .filter_map(|b| b.warning())
        .collect();
    let mut t = String::from("<section id=\"edges\">\n<h2>Edge warnings</h2>\n");
    if warnings.is_empty() {
        t.push_str(
            "<p class=\"ok\">The front reaches no bound of an axis that could be moved.</p>\n",
        );
    } else {
        t.push_str("<ul class=\"warnings\">\n");
        for w in &warnings {
            let _ = writeln!(t, "<li class=\"warning\">{}</li>", html(w));
        }
        t.push_str("</ul>\n");
    }
    for b in &s.front_at_bounds {
        let Some(limit) = b.limit else { continue };
        let _ = writeln!(
            t,
            "<p>{}: declared limit <code>{}</code> (a bound of the design space, not of the grid); \
             {} and {} of {} front designs at the lowest and highest value.</p>",
            html(&b.axis),
            limit.name(),
            b.at_lowest,
            b.at_highest,
            b.front_designs
        );
    }
    t.push_str("</section>\n");
    t
}

fn failures(s: &Summary) -> String {
    let mut t = String::from("<section id=\"failures\">\n<h2>Failures</h2>\n");
    if s.failures.is_empty() {
        t.push_str("<p>No design failed.</p>\n</section>\n");
        return t;
    }
    t.push_str(
        "<table class=\"failures\">\n<tr><th>reason</th><th>designs</th><th>first design</th>\
         <th>its message</th></tr>\n",
    );
    for (reason, f) in &s.failures {
        let _ = writeln!(
            t,
            "<tr><td>{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td>{}</td></tr>",
            html(reason),
            f.designs,
            f.first_design_id,
            html(&f.first_message)
        );
    }
    t.push_str("</table>\n</section>\n");
    t
}

/// The front's designs, sorted by the first objective (then design_id):
/// design_id, swept values, objectives, feasibility.
fn front_table(s: &Summary, front: &[DesignRow]) -> String {
    let layout = &s.layout;
    let mut rows: Vec<&DesignRow> = front.iter().collect();
    rows.sort_by(|a, b| {
        let key = |r: &DesignRow| r.objectives.first().copied().unwrap_or(f64::INFINITY);
        key(a)
            .total_cmp(&key(b))
            .then(a.design_id.cmp(&b.design_id))
    });
    let mut t = format!(
        "<section id=\"front-table\">\n<h2>Front designs ({}, sorted by {})</h2>\n\
         <table class=\"front\">\n<tr><th>design_id</th>",
        front.len(),
        html(&s.objectives.first().cloned().unwrap_or_default())
    );
    for name in layout
        .parameters
        .iter()
        .chain(layout.objectives.iter().map(|&i| &layout.metrics[i]))
    {
        let _ = write!(t, "<th>{}</th>", html(name));
    }
    t.push_str("<th>feasible</th></tr>\n");
    for r in rows {
        let _ = write!(t, "<tr><td class=\"n\">{}</td>", r.design_id);
        let objectives = layout.objectives.iter().map(|&i| r.evaluation.metrics[i]);
        for v in r.values.iter().map(|v| Some(*v)).chain(objectives) {
            let _ = write!(
                t,
                "<td class=\"n\">{}</td>",
                v.map_or(String::new(), short_number)
            );
        }
        let _ = writeln!(t, "<td>{}</td></tr>", r.feasible());
    }
    t.push_str("</table>\n</section>\n");
    t
}
