//! Run a small design sweep and read its Pareto front.
//!
//! The HR-V file's `[sweep]` table (objectives: weighted fuel energy and
//! 0–60 mph time; constraints: the performance requirements) is kept, and
//! its axes are replaced by a 4 × 5 grid of engine sizes and final drives.
//! The grid solver evaluates every design ([`Sweep::run`]); the front is the
//! non-dominated set of the feasible ones, in design_id order. A single
//! design can be evaluated through the design problem as well.
//!
//!     cargo run --release --example small_sweep

use std::path::Path;

use pevsize::config;
use pevsize::sweep::{Shard, Sweep};
use pevsize::Error;

const HRV: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/vehicles/hrv.toml");

const GRID: &str = r#"
[sweep]
axes = [
  { path = "engine.displacement_l", values = [1.4, 1.6, 1.8, 2.0] },
  { path = "transmission.final_drive", from = 4.0, to = 6.0, step = 0.5 },
]
"#;

fn main() -> Result<(), Error> {
    let mut table = config::load_table(Path::new(HRV))?;
    config::merge_into(&mut table, config::parse_table(GRID)?);
    let sweep = Sweep::from_table("hrv", table)?;

    // No progress observer (`&()`), no sink for every design's row.
    let outcome = sweep.run(Shard::WHOLE, &(), None)?;
    let summary = &outcome.summary;
    println!(
        "{} designs, {} feasible, {} on the front",
        summary.grid_designs, summary.designs_feasible, summary.designs_on_front
    );

    let problem = &sweep.problem;
    let mut header = vec!["design_id".to_string()];
    header.extend(sweep.grid.axes.iter().map(|a| a.path.clone()));
    header.extend(problem.objective_names());
    println!("{}", header.join("  "));
    for row in &outcome.front {
        let objectives = problem
            .objectives
            .iter()
            .map(|&i| row.evaluation.metrics[i]);
        let cells: Vec<String> = std::iter::once(row.design_id.to_string())
            .chain(row.values.iter().map(|v| v.to_string()))
            .chain(objectives.map(|v| v.map_or("-".into(), |v| format!("{v:.2}"))))
            .zip(&header)
            .map(|(cell, name)| format!("{cell:>width$}", width = name.len()))
            .collect();
        println!("{}", cells.join("  "));
    }

    // One design by its parameter values, without the grid.
    let point = problem.evaluate(&[1.6, 4.705]);
    let failed: Vec<&str> = problem
        .requirements
        .iter()
        .zip(&point.requirements)
        .filter(|(name, pass)| **pass == Some(false) && problem.constraints.contains(name))
        .map(|(name, _)| name.as_str())
        .collect();
    println!(
        "1.6 L with the HR-V's 4.705 final drive: {:.1} Wh/km, feasible: {} (fails {failed:?})",
        point.metrics[problem.objectives[0]].unwrap_or(f64::NAN),
        point.feasible,
    );

    // The front is what it claims: feasible, and no design on it beaten in
    // both objectives by another design of the grid.
    assert_eq!(summary.grid_designs, 20);
    assert!(!outcome.front.is_empty() && outcome.front.iter().all(|r| r.feasible()));
    for id in 0..sweep.grid.size() {
        let (other, _) = sweep.evaluate_design(id);
        let beats = |r: &pevsize::sweep::DesignRow| {
            other
                .objectives
                .iter()
                .zip(&r.objectives)
                .all(|(o, f)| o <= f)
                && other.objectives != r.objectives
        };
        assert!(!other.feasible() || !outcome.front.iter().any(beats));
    }
    Ok(())
}

#[test]
fn runs() -> Result<(), Error> {
    main()
}
