//! Shards past one machine: finding a job-array task's own shard from the
//! Slurm environment, checking which of the N shards of one grid a set of
//! shard outputs holds (what is missing, what is given twice), and reading
//! a shard's numbers back strictly (a NaN or garbage cell is an error).
//!
//! A Slurm job array `--array=A-B` gives each task `SLURM_ARRAY_TASK_ID`
//! (A..=B), `SLURM_ARRAY_TASK_COUNT`, `SLURM_ARRAY_TASK_MIN` = A and
//! `SLURM_ARRAY_TASK_MAX` = B. The task's shard is K = ID − MIN of
//! N = COUNT (or MAX − MIN + 1 when COUNT is not set). An array that is not
//! one contiguous range (`--array=3,5`, `--array=0-14:2`) has COUNT ≠
//! MAX − MIN + 1 and gives no shard: such a task must say `--shard K/N`.

use std::fmt;
use std::ops::RangeInclusive;

use super::output::ShardFront;
use super::Shard;
use crate::error::{Error, Result};

/// The task's ID in its job array.
pub const TASK_ID: &str = "SLURM_ARRAY_TASK_ID";
/// The number of tasks in the job array.
pub const TASK_COUNT: &str = "SLURM_ARRAY_TASK_COUNT";
/// The smallest task ID of the job array.
pub const TASK_MIN: &str = "SLURM_ARRAY_TASK_MIN";
/// The largest task ID of the job array.
pub const TASK_MAX: &str = "SLURM_ARRAY_TASK_MAX";

/// Longest piece of a value (a variable's, a cell's) quoted in an error.
const MAX_QUOTED_CHARS: usize = 40;

impl Shard {
    /// The shard of a Slurm job-array task, from the task's environment
    /// (`lookup` gives a variable's value, `std::env::var` in a program).
    /// Fails, naming the variable, when the ID or the array's size is not
    /// set, not a whole number, or inconsistent.
    pub fn from_slurm(lookup: impl Fn(&str) -> Option<String>) -> Result<Shard> {
        let var = |name: &str| whole_number(name, lookup(name));
        let id = var(TASK_ID)?.ok_or_else(|| {
            Error::invalid(
                TASK_ID,
                "is not set: `--shard auto` runs in a task of a Slurm job array (sbatch --array)",
            )
        })?;
        let (count, min, max) = (var(TASK_COUNT)?, var(TASK_MIN)?, var(TASK_MAX)?);
        let count = array_size(count, min, max)?;
        let min = min.unwrap_or(0);
        let index = id.checked_sub(min).filter(|&k| k < count).ok_or_else(|| {
            Error::invalid(
                TASK_ID,
                format!(
                    "is {id}, outside the array {min}-{}",
                    min.saturating_add(count - 1)
                ),
            )
        })?;
        Ok(Shard { index, count })
    }
}

/// A variable's value as a whole number (`None` when not set).
fn whole_number(name: &str, value: Option<String>) -> Result<Option<u64>> {
    let Some(text) = value else {
        return Ok(None);
    };
    text.trim()
        .parse()
        .map(Some)
        .map_err(|_| Error::invalid(name, format!("is not a whole number: {}", quoted(&text))))
}

/// N from COUNT or MIN..=MAX, which must agree when both are set.
fn array_size(count: Option<u64>, min: Option<u64>, max: Option<u64>) -> Result<u64> {
    let span = match (min, max) {
        (Some(min), Some(max)) if max < min => {
            return Err(Error::invalid(
                TASK_MAX,
                format!("is {max}, below {TASK_MIN} = {min}"),
            ))
        }
        (Some(min), Some(max)) => Some((max - min).checked_add(1).ok_or_else(|| {
            Error::invalid(
                TASK_MAX,
                format!("is {max}: the array has more than 2^64 IDs"),
            )
        })?),
        _ => None,
    };
    let size = match (count, span) {
        (Some(count), Some(span)) if count != span => {
            return Err(Error::invalid(
                TASK_COUNT,
                format!(
                    "is {count}, but the array's IDs run from {} to {} ({span} IDs): \
                     `--shard auto` needs one contiguous range (--array=0-{}); give --shard K/N",
                    min.unwrap_or(0),
                    max.unwrap_or(0),
                    count.saturating_sub(1)
                ),
            ))
        }
        (Some(count), _) => count,
        (None, Some(span)) => span,
        (None, None) => {
            return Err(Error::invalid(
                TASK_COUNT,
                format!(
                    "is not set, nor are {TASK_MIN} and {TASK_MAX}: the array's size is unknown"
                ),
            ))
        }
    };
    if size == 0 {
        return Err(Error::invalid(TASK_COUNT, "is 0: the array has no task"));
    }
    Ok(size)
}

/// A cell as a number: empty is missing; otherwise finite (or, when
/// `infinite_ok`, also `inf`) and not negative-infinite or NaN.
pub(super) fn cell_number(
    text: &str,
    infinite_ok: bool,
) -> std::result::Result<Option<f64>, String> {
    if text.is_empty() {
        return Ok(None);
    }
    match text.parse::<f64>() {
        Ok(v) if v.is_finite() || (infinite_ok && v == f64::INFINITY) => Ok(Some(v)),
        Ok(_) => Err(format!("{} is not a finite number", quoted(text))),
        Err(_) => Err(format!("{} is not a number", quoted(text))),
    }
}

/// `text` as a quoted, escaped string of at most [`MAX_QUOTED_CHARS`].
pub(super) fn quoted(text: &str) -> String {
    let short: String = text.chars().take(MAX_QUOTED_CHARS).collect();
    format!("{short:?}")
}

/// Which of the N shards of one grid a set of shard outputs holds.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Coverage {
    /// The number of shards N.
    pub count: u64,
    /// Shard indices that no output holds, as ascending inclusive ranges.
    pub missing: Vec<RangeInclusive<u64>>,
    /// Shard indices held by more than one output, ascending, with those
    /// outputs' sources.
    pub duplicated: Vec<(u64, Vec<String>)>,
}

impl Coverage {
    /// The coverage of `parts`; fails when there is no part, or a part is of
    /// another grid (grid hash) or another number of shards than the first.
    /// Memory is bounded by the number of parts, not by N.
    pub fn of(parts: &[ShardFront]) -> Result<Coverage> {
        let first = parts
            .first()
            .ok_or_else(|| Error::invalid("shards", "no shard outputs given"))?;
        let count = first.summary.shard.count;
        for part in parts {
            check_same_grid(part, first)?;
        }
        let mut held: Vec<(u64, &str)> = parts
            .iter()
            .map(|p| (p.summary.shard.index, p.source.as_str()))
            .collect();
        held.sort_unstable();
        let mut coverage = Coverage {
            count,
            missing: Vec::new(),
            duplicated: Vec::new(),
        };
        let mut next = 0;
        for group in held.chunk_by(|a, b| a.0 == b.0) {
            let index = group[0].0;
            if index > next {
                coverage.missing.push(next..=index - 1);
            }
            if group.len() > 1 {
                let sources = group.iter().map(|(_, s)| s.to_string()).collect();
                coverage.duplicated.push((index, sources));
            }
            next = index + 1;
        }
        if next < count {
            coverage.missing.push(next..=count - 1);
        }
        Ok(coverage)
    }

    /// Whether every shard is held exactly once.
    pub fn is_complete(&self) -> bool {
        self.missing.is_empty() && self.duplicated.is_empty()
    }

    /// The missing indices in Slurm's `--array` notation (`3,5-7`).
    pub fn missing_list(&self) -> String {
        let text: Vec<String> = self
            .missing
            .iter()
            .map(|r| match r.start() == r.end() {
                true => r.start().to_string(),
                false => format!("{}-{}", r.start(), r.end()),
            })
            .collect();
        text.join(",")
    }

    fn missing_count(&self) -> u64 {
        self.missing.iter().map(|r| r.end() - r.start() + 1).sum()
    }
}

/// `shard 1/3 is missing` / `shards 1,4-6 of 8 are missing`, and
/// `shard 2/8 is given twice: a and b`, joined by `; `.
impl fmt::Display for Coverage {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut parts = Vec::new();
        match self.missing_count() {
            0 => {}
            1 => parts.push(format!(
                "shard {}/{} is missing",
                self.missing_list(),
                self.count
            )),
            _ => parts.push(format!(
                "shards {} of {} are missing",
                self.missing_list(),
                self.count
            )),
        }
        for (index, sources) in &self.duplicated {
            let times = match sources.len() {
                2 => "twice".to_string(),
                n => format!("{n} times"),
            };
            parts.push(format!(
                "shard {index}/{} is given {times}: {}",
                self.count,
                sources.join(" and ")
            ));
        }
        f.write_str(&parts.join("; "))
    }
}

/// A shard's front rows must be as many as its summary says, in ascending
/// design_id order, each from the shard's own design range.
pub fn check_rows(part: &ShardFront) -> Result<()> {
    let s = &part.summary;
    let file = std::path::Path::new(&part.source).join("front.csv");
    let bad = |message: String| Error::invalid(file.display().to_string(), message);
    if part.rows.len() as u64 != s.designs_on_front {
        return Err(bad(format!(
            "has {} designs, its summary.json says {}",
            part.rows.len(),
            s.designs_on_front
        )));
    }
    let range = s.shard.range(s.grid_designs);
    let mut previous = None;
    for id in part.rows.iter().map(|r| r.design_id) {
        if !range.contains(&id) {
            return Err(bad(format!(
                "design {id} is not in shard {} (designs {}..{})",
                s.shard, range.start, range.end
            )));
        }
        if previous.is_some_and(|p| p >= id) {
            return Err(bad(format!("design {id} is out of design_id order")));
        }
        previous = Some(id);
    }
    Ok(())
}

fn check_same_grid(part: &ShardFront, first: &ShardFront) -> Result<()> {
    let (s, f) = (&part.summary, &first.summary);
    if s.grid_hash != f.grid_hash {
        return Err(Error::invalid(
            "grid_hash",
            format!(
                "{} is a shard of another grid ({}) than {} ({})",
                part.source, s.grid_hash, first.source, f.grid_hash
            ),
        ));
    }
    if s.shard.count != f.shard.count || s.shard.index >= f.shard.count {
        return Err(Error::invalid(
            "shard",
            format!(
                "{} is shard {}, not one of {} like {}",
                part.source, s.shard, f.shard.count, first.source
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    fn slurm(vars: &[(&str, &str)]) -> Result<Shard> {
        let vars: HashMap<String, String> = vars
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        Shard::from_slurm(|name| vars.get(name).cloned())
    }

    fn shard(index: u64, count: u64) -> Shard {
        Shard { index, count }
    }

    #[track_caller]
    fn fails(vars: &[(&str, &str)], variable: &str, expected: &str) {
        let text = slurm(vars).unwrap_err().to_string();
        assert!(text.starts_with(&format!("{variable}: ")), "{text}");
        assert!(text.contains(expected), "{text}");
        assert_eq!(text.lines().count(), 1, "{text}");
    }

    #[test]
    fn the_shard_comes_from_the_count_or_the_id_range() {
        let cases: [(&[(&str, &str)], Shard); 7] = [
            (&[(TASK_ID, "3"), (TASK_COUNT, "8")], shard(3, 8)),
            (
                &[
                    (TASK_ID, "3"),
                    (TASK_COUNT, "8"),
                    (TASK_MIN, "0"),
                    (TASK_MAX, "7"),
                ],
                shard(3, 8),
            ),
            // --array=1-8: the ID is offset by the minimum.
            (
                &[
                    (TASK_ID, "1"),
                    (TASK_COUNT, "8"),
                    (TASK_MIN, "1"),
                    (TASK_MAX, "8"),
                ],
                shard(0, 8),
            ),
            (
                &[(TASK_ID, "8"), (TASK_MIN, "1"), (TASK_MAX, "8")],
                shard(7, 8),
            ),
            (
                &[(TASK_ID, "5"), (TASK_COUNT, "4"), (TASK_MIN, "2")],
                shard(3, 4),
            ),
            (&[(TASK_ID, "0"), (TASK_COUNT, "1")], shard(0, 1)),
            (&[(TASK_ID, " 2 "), (TASK_COUNT, "3 ")], shard(2, 3)),
        ];
        for (vars, expected) in cases {
            assert_eq!(slurm(vars).unwrap(), expected, "{vars:?}");
        }
    }

    #[test]
    fn a_missing_id_or_size_is_named() {
        fails(&[], TASK_ID, "is not set");
        fails(&[(TASK_COUNT, "8")], TASK_ID, "is not set");
        fails(&[(TASK_ID, "3")], TASK_COUNT, "size is unknown");
        fails(
            &[(TASK_ID, "3"), (TASK_MIN, "0")],
            TASK_COUNT,
            "size is unknown",
        );
        fails(
            &[(TASK_ID, "3"), (TASK_MAX, "7")],
            TASK_COUNT,
            "size is unknown",
        );
    }

    #[test]
    fn values_that_are_not_whole_numbers_are_named() {
        fails(&[(TASK_ID, "x"), (TASK_COUNT, "8")], TASK_ID, "\"x\"");
        fails(
            &[(TASK_ID, "-1"), (TASK_COUNT, "8")],
            TASK_ID,
            "whole number",
        );
        fails(
            &[(TASK_ID, "1"), (TASK_COUNT, "8.0")],
            TASK_COUNT,
            "whole number",
        );
        fails(
            &[(TASK_ID, "1"), (TASK_COUNT, "8"), (TASK_MIN, "")],
            TASK_MIN,
            "whole number",
        );
        fails(
            &[(TASK_ID, "1"), (TASK_MIN, "0"), (TASK_MAX, "1\n2")],
            TASK_MAX,
            "\"1\\n2\"",
        );
        let long = "9".repeat(500);
        let text = slurm(&[(TASK_ID, &long), (TASK_COUNT, "8")])
            .unwrap_err()
            .to_string();
        assert!(text.len() < 150, "{text}");
    }

    #[test]
    fn inconsistent_arrays_are_refused() {
        // --array=3,5: two tasks whose IDs span 3..5.
        fails(
            &[
                (TASK_ID, "3"),
                (TASK_COUNT, "2"),
                (TASK_MIN, "3"),
                (TASK_MAX, "5"),
            ],
            TASK_COUNT,
            "one contiguous range",
        );
        // --array=0-14:2
        fails(
            &[
                (TASK_ID, "4"),
                (TASK_COUNT, "8"),
                (TASK_MIN, "0"),
                (TASK_MAX, "14"),
            ],
            TASK_COUNT,
            "give --shard K/N",
        );
        fails(
            &[(TASK_ID, "4"), (TASK_MIN, "5"), (TASK_MAX, "2")],
            TASK_MAX,
            "below",
        );
        fails(
            &[(TASK_ID, "8"), (TASK_COUNT, "8")],
            TASK_ID,
            "outside the array 0-7",
        );
        fails(
            &[(TASK_ID, "0"), (TASK_COUNT, "4"), (TASK_MIN, "1")],
            TASK_ID,
            "outside",
        );
        fails(&[(TASK_ID, "0"), (TASK_COUNT, "0")], TASK_COUNT, "no task");
        fails(
            &[
                (TASK_ID, "0"),
                (TASK_MIN, "0"),
                (TASK_MAX, &u64::MAX.to_string()),
            ],
            TASK_MAX,
            "more than 2^64",
        );
    }

    fn part(index: u64, count: u64, source: &str) -> ShardFront {
        let summary = crate::sweep::Summary {
            vehicle: "v".into(),
            procedure: "ecocar".into(),
            grid_hash: "h".into(),
            shard: shard(index, count),
            merged_shards: 0,
            grid_designs: 10,
            designs_evaluated: 0,
            designs_feasible: 0,
            designs_failed: 0,
            designs_on_front: 0,
            front: crate::sweep::FrontKind::Empty,
            least_violation: None,
            failures: Default::default(),
            objectives: Vec::new(),
            layout: crate::sweep::output::Layout {
                parameters: Vec::new(),
                metrics: Vec::new(),
                requirements: Vec::new(),
                objectives: Vec::new(),
            },
            constraints: Vec::new(),
            wall_time_s: None,
            designs_per_s: None,
            cpu_time_s: 0.0,
            front_at_bounds: Vec::new(),
            command: None,
        };
        ShardFront {
            source: source.into(),
            summary,
            rows: Vec::new(),
        }
    }

    #[test]
    fn coverage_names_every_missing_and_duplicated_shard() {
        let parts = [
            part(2, 8, "c"),
            part(0, 8, "a"),
            part(2, 8, "b"),
            part(6, 8, "g"),
        ];
        let c = Coverage::of(&parts).unwrap();
        assert_eq!(c.missing, vec![1..=1, 3..=5, 7..=7]);
        assert_eq!(c.missing_list(), "1,3-5,7");
        assert_eq!(c.duplicated, vec![(2, vec!["b".into(), "c".into()])]);
        assert_eq!(
            c.to_string(),
            "shards 1,3-5,7 of 8 are missing; shard 2/8 is given twice: b and c"
        );
        assert!(!c.is_complete());
        let c = Coverage::of(&[part(1, 3, "b"), part(0, 3, "a")]).unwrap();
        assert_eq!(c.to_string(), "shard 2/3 is missing");
        let all: Vec<ShardFront> = (0..3).map(|k| part(k, 3, "x")).collect();
        assert!(Coverage::of(&all).unwrap().is_complete());
    }

    #[test]
    fn cells_are_empty_or_finite_numbers() {
        assert_eq!(cell_number("", false), Ok(None));
        assert_eq!(cell_number("1.5e3", false), Ok(Some(1500.0)));
        assert_eq!(cell_number("inf", true), Ok(Some(f64::INFINITY)));
        for bad in ["NaN", "inf", "-inf", "infinity"] {
            let err = cell_number(bad, false).unwrap_err();
            assert!(err.ends_with("is not a finite number"), "{err}");
        }
        assert!(cell_number("-inf", true).is_err());
        assert!(cell_number("NaN", true).is_err());
        let err = cell_number("12 kg\x1b[31m", false).unwrap_err();
        assert_eq!(err, "\"12 kg\\u{1b}[31m\" is not a number");
    }

    #[test]
    fn coverage_of_a_huge_count_stays_small() {
        let c = Coverage::of(&[part(5, u64::MAX, "a")]).unwrap();
        assert_eq!(c.missing, vec![0..=4, 6..=u64::MAX - 1]);
    }

    #[test]
    fn shards_of_other_grids_or_counts_are_refused() {
        let mut other = part(1, 3, "o");
        other.summary.grid_hash = "other".into();
        let err = Coverage::of(&[part(0, 3, "a"), other]).unwrap_err();
        assert!(
            err.to_string().contains("o is a shard of another grid"),
            "{err}"
        );
        let err = Coverage::of(&[part(0, 3, "a"), part(1, 4, "b")]).unwrap_err();
        assert!(
            err.to_string().contains("b is shard 1/4, not one of 3"),
            "{err}"
        );
        assert!(Coverage::of(&[]).is_err());
    }
}
