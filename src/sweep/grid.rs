//! Design grids (docs/model.md §17): the axes of a `[sweep]` table, the
//! enumeration order that gives each design its `design_id`, and shards.
//!
//! An axis names a numeric field of the vehicle file by its dotted path and
//! gives its values as a list (`values = [..]`) or an inclusive range
//! (`from`, `to`, `step`). Range values are value_i = from + i·step, rounded
//! to the decimals written in `from` and `step`, so `from = 1.0, to = 2.4,
//! step = 0.1` has 15 values ending at exactly 2.4. A field whose value in
//! the vehicle file is a TOML integer (`battery.series`) is an integer axis
//! and takes integer values only (`5.0` counts as 5). A range has at most
//! ten million values, and a grid at most 2⁶⁴ − 1 designs, checked before
//! any value is built.
//!
//! The grid is the Cartesian product of the axes in the order they are
//! listed, enumerated with the **last axis fastest**: design d has index
//! ⌊d / s_j⌋ mod n_j on axis j, where s_j is the product of the lengths of
//! the axes after j. Shard K of N is the contiguous range
//! ⌊K·M/N⌋..⌊(K+1)·M/N⌋ of the M designs.
//!
//! `limit = "lower" | "upper" | "both"` declares an axis's bound a limit of
//! the design space rather than a choice of the grid (see [`super::bounds`]);
//! it does not change the designs or the grid hash.

use std::ops::Range;

use serde::Deserialize;

use super::bounds::Limit;
use crate::error::{short, Error, Result};

/// Most values one range axis may have.
const MAX_AXIS_VALUES: u64 = 10_000_000;
/// Most decimals a range value is rounded to.
const MAX_DECIMALS: usize = 15;

/// One `[[sweep.axes]]` entry, as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct AxisSpec {
    /// Dotted path of the field (`engine.displacement_l`).
    pub path: String,
    values: Option<Vec<toml::Value>>,
    from: Option<toml::Value>,
    to: Option<toml::Value>,
    step: Option<toml::Value>,
    /// Bounds that are limits of the design space (no edge warning).
    limit: Option<Limit>,
}

/// The values of one axis.
#[derive(Debug, Clone, PartialEq)]
pub enum AxisValues {
    /// An integer field (cell counts): whole numbers.
    Integer(Vec<i64>),
    /// A real field.
    Float(Vec<f64>),
}

/// One swept field and its values.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// Dotted path into the vehicle file.
    pub path: String,
    /// The values, in the order enumerated.
    pub values: AxisValues,
    /// Bounds declared limits of the design space (`limit = "lower"`).
    pub limit: Option<Limit>,
}

impl Axis {
    /// Number of values.
    pub fn len(&self) -> usize {
        match &self.values {
            AxisValues::Integer(v) => v.len(),
            AxisValues::Float(v) => v.len(),
        }
    }

    /// Whether the axis has no values (never true for a parsed axis).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Value `index` as a number.
    pub fn value(&self, index: usize) -> f64 {
        match &self.values {
            AxisValues::Integer(v) => v[index] as f64,
            AxisValues::Float(v) => v[index],
        }
    }

    /// Every value as a number, in order.
    pub fn float_values(&self) -> impl Iterator<Item = f64> + '_ {
        (0..self.len()).map(|i| self.value(i))
    }

    /// Value `index` as CSV text (shortest round-trip form).
    pub fn text(&self, index: usize) -> String {
        match &self.values {
            AxisValues::Integer(v) => v[index].to_string(),
            AxisValues::Float(v) => v[index].to_string(),
        }
    }
}

/// An axis whose range values are not built yet: a grid's size is known,
/// and checked, before any large allocation.
struct Planned {
    field: String,
    path: String,
    values: Plan,
    limit: Option<Limit>,
}

enum Plan {
    /// A `values` list, parsed.
    List(AxisValues),
    /// from + i·step for i < count.
    IntegerRange { from: i64, step: i64, count: u64 },
    /// from + i·step for i < count, rounded to `decimals`.
    FloatRange {
        from: f64,
        step: f64,
        count: u64,
        decimals: usize,
    },
}

impl Planned {
    fn of(spec: &AxisSpec, integer: bool) -> Result<Self> {
        let field = format!("sweep.axes.{}", spec.path);
        let values = match (&spec.values, &spec.from, &spec.to, &spec.step) {
            (Some(list), None, None, None) => Plan::List(list_values(&field, list, integer)?),
            (None, Some(from), Some(to), Some(step)) => {
                range_plan(&field, [from, to, step], integer)?
            }
            _ => {
                return Err(Error::invalid(
                    field,
                    "give either `values = [..]` or all of `from`, `to`, `step`",
                ))
            }
        };
        let planned = Planned {
            field,
            path: spec.path.clone(),
            values,
            limit: spec.limit,
        };
        if planned.len() == 0 {
            return Err(Error::invalid(planned.field, "the axis has no values"));
        }
        Ok(planned)
    }

    /// Number of values.
    fn len(&self) -> u64 {
        match &self.values {
            Plan::List(AxisValues::Integer(v)) => v.len() as u64,
            Plan::List(AxisValues::Float(v)) => v.len() as u64,
            Plan::IntegerRange { count, .. } | Plan::FloatRange { count, .. } => *count,
        }
    }

    fn build(self) -> Result<Axis> {
        let values = match self.values {
            Plan::List(values) => values,
            // In i128: i·step may pass i64::MAX; the sum is at most `to`.
            Plan::IntegerRange { from, step, count } => AxisValues::Integer(
                (0..i128::from(count))
                    .map(|i| (i128::from(from) + i * i128::from(step)) as i64)
                    .collect(),
            ),
            Plan::FloatRange {
                from,
                step,
                count,
                decimals,
            } => float_range(&self.field, from, step, count, decimals)?,
        };
        Ok(Axis {
            path: self.path,
            values,
            limit: self.limit,
        })
    }
}

/// A number as written: integer or real.
#[derive(Debug, Clone, Copy)]
enum Number {
    Integer(i64),
    Float(f64),
}

fn number(field: &str, value: &toml::Value) -> Result<Number> {
    match value {
        toml::Value::Integer(i) => Ok(Number::Integer(*i)),
        toml::Value::Float(x) if x.is_finite() => Ok(Number::Float(*x)),
        other => Err(Error::invalid(
            field,
            format!("values must be finite numbers, got {other}"),
        )),
    }
}

/// Largest magnitude below which every whole f64 is exact, 2⁵³.
const EXACT_INTEGER_LIMIT: f64 = 9_007_199_254_740_992.0;

/// An integer, also when written as a whole float (`5.0`).
fn as_integer(field: &str, n: Number) -> Result<i64> {
    match n {
        Number::Integer(i) => Ok(i),
        Number::Float(x) if x.fract() == 0.0 && x.abs() <= EXACT_INTEGER_LIMIT => Ok(x as i64),
        Number::Float(x) => Err(Error::invalid(
            field,
            format!(
                "is an integer field, got the non-integer value {}",
                short(x)
            ),
        )),
    }
}

fn as_float(n: Number) -> f64 {
    match n {
        Number::Integer(i) => i as f64,
        Number::Float(x) => x,
    }
}

fn list_values(field: &str, list: &[toml::Value], integer: bool) -> Result<AxisValues> {
    let numbers: Vec<Number> = list
        .iter()
        .map(|v| number(field, v))
        .collect::<Result<_>>()?;
    let values = if integer {
        let v: Vec<i64> = numbers
            .into_iter()
            .map(|n| as_integer(field, n))
            .collect::<Result<_>>()?;
        super::problem::reject_repeats(field, &v)?;
        AxisValues::Integer(v)
    } else {
        let v: Vec<f64> = numbers.into_iter().map(as_float).collect();
        super::problem::reject_repeats(field, &v)?;
        AxisValues::Float(v)
    };
    Ok(values)
}

fn range_plan(field: &str, bounds: [&toml::Value; 3], integer: bool) -> Result<Plan> {
    let [from, to, step] = [0, 1, 2].map(|i| number(field, bounds[i]));
    let (from, to, step) = (from?, to?, step?);
    if as_float(step) <= 0.0 {
        return Err(Error::invalid(
            field,
            format!("step must be positive, got {}", short(as_float(step))),
        ));
    }
    if as_float(to) < as_float(from) {
        return Err(Error::invalid(
            field,
            format!(
                "the range is empty: to ({}) is below from ({})",
                short(as_float(to)),
                short(as_float(from))
            ),
        ));
    }
    let too_many = || {
        Error::invalid(
            field,
            format!("the range has more than {MAX_AXIS_VALUES} values"),
        )
    };
    if integer {
        let [from, to, step] = [from, to, step].map(|n| as_integer(field, n));
        let (from, to, step) = (from?, to?, step?);
        let count = (i128::from(to) - i128::from(from)) / i128::from(step) + 1;
        return match u64::try_from(count) {
            Ok(count) if count <= MAX_AXIS_VALUES => Ok(Plan::IntegerRange { from, step, count }),
            _ => Err(too_many()),
        };
    }
    let (from, to, step) = (as_float(from), as_float(to), as_float(step));
    let steps = (to - from) / step;
    if steps >= MAX_AXIS_VALUES as f64 {
        return Err(too_many());
    }
    Ok(Plan::FloatRange {
        from,
        step,
        count: (steps + 1e-9 * steps.max(1.0)).floor() as u64 + 1,
        decimals: decimals(from).max(decimals(step)).min(MAX_DECIMALS),
    })
}

/// from + i·step for i < count (the count allows a relative tolerance of
/// 1e-9 steps at the end), each rounded to `decimals`; a step too small
/// for that precision is an error.
fn float_range(
    field: &str,
    from: f64,
    step: f64,
    count: u64,
    decimals: usize,
) -> Result<AxisValues> {
    let values: Vec<f64> = (0..count)
        .map(|i| round_to(from + i as f64 * step, decimals))
        .collect();
    if values.windows(2).any(|w| w[1] <= w[0]) {
        return Err(Error::invalid(
            field,
            format!(
                "step {} is too small for values near {}: they round to the same number",
                short(step),
                short(from)
            ),
        ));
    }
    Ok(AxisValues::Float(values))
}

/// Digits after the decimal point in the shortest round-trip form of `x`.
fn decimals(x: f64) -> usize {
    let text = x.to_string();
    text.split_once('.').map_or(0, |(_, frac)| frac.len())
}

/// `x` rounded to `decimals` decimal digits (the nearest double to the
/// decimal number).
fn round_to(x: f64, decimals: usize) -> f64 {
    format!("{x:.decimals$}").parse().unwrap_or(x)
}

/// The Cartesian product of the axes, last axis fastest.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    /// The axes, in the order listed.
    pub axes: Vec<Axis>,
    size: u64,
}

impl Grid {
    /// The grid of `axes`; fails when the product overflows 2⁶⁴.
    pub fn new(axes: Vec<Axis>) -> Result<Self> {
        let size = grid_size(axes.iter().map(|a| a.len() as u64))?;
        Ok(Grid { axes, size })
    }

    /// Parses the axes of a `[sweep]` table; `integer[j]` says whether axis
    /// j's field is an integer one. The grid's size is checked before any
    /// range's values are built.
    pub(super) fn parse(specs: &[AxisSpec], integer: &[bool]) -> Result<Self> {
        let planned = specs
            .iter()
            .zip(integer)
            .map(|(spec, &integer)| Planned::of(spec, integer))
            .collect::<Result<Vec<_>>>()?;
        grid_size(planned.iter().map(Planned::len))?;
        let axes = planned
            .into_iter()
            .map(Planned::build)
            .collect::<Result<Vec<_>>>()?;
        Grid::new(axes)
    }

    /// Number of designs M.
    pub fn size(&self) -> u64 {
        self.size
    }

    /// The value index on every axis of design `design_id` (< M).
    pub fn indices(&self, design_id: u64) -> Vec<usize> {
        let mut rest = design_id;
        let mut indices = vec![0; self.axes.len()];
        for (slot, axis) in indices.iter_mut().zip(&self.axes).rev() {
            let n = axis.len() as u64;
            *slot = (rest % n) as usize;
            rest /= n;
        }
        indices
    }

    /// The parameter values of design `design_id` (< M), one per axis.
    pub fn values(&self, design_id: u64) -> Vec<f64> {
        self.indices(design_id)
            .into_iter()
            .zip(&self.axes)
            .map(|(i, axis)| axis.value(i))
            .collect()
    }

    /// Canonical text of the grid (one `path = kind [values]` line per
    /// axis), for the grid hash.
    pub fn canonical(&self) -> String {
        self.axes
            .iter()
            .map(|a| {
                let kind = match a.values {
                    AxisValues::Integer(_) => "integer",
                    AxisValues::Float(_) => "float",
                };
                let values: Vec<String> = (0..a.len()).map(|i| a.text(i)).collect();
                format!("{} = {kind} [{}]\n", a.path, values.join(", "))
            })
            .collect()
    }
}

/// The product of the axis lengths, or an error past 2⁶⁴ − 1.
fn grid_size(lengths: impl Iterator<Item = u64>) -> Result<u64> {
    let mut lengths = lengths;
    lengths
        .try_fold(1u64, u64::checked_mul)
        .ok_or_else(|| Error::invalid("sweep.axes", "the grid has more than 2^64 designs"))
}

/// Shard K of N (0 ≤ K < N) of a grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, Deserialize)]
pub struct Shard {
    /// This shard's number K, from 0.
    pub index: u64,
    /// The number of shards N.
    pub count: u64,
}

impl Shard {
    /// The whole grid as one shard.
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    /// The design_id range ⌊K·M/N⌋..⌊(K+1)·M/N⌋ of a grid of `size` designs.
    pub fn range(&self, size: u64) -> Range<u64> {
        let at = |k: u64| (u128::from(k) * u128::from(size) / u128::from(self.count)) as u64;
        at(self.index)..at(self.index + 1)
    }
}

impl std::str::FromStr for Shard {
    type Err = Error;

    /// Parses `K/N`.
    fn from_str(text: &str) -> Result<Self> {
        let bad = || {
            Error::invalid(
                "shard",
                format!("expected K/N with 0 <= K < N, got `{text}`"),
            )
        };
        let (k, n) = text.split_once('/').ok_or_else(bad)?;
        let index: u64 = k.trim().parse().map_err(|_| bad())?;
        let count: u64 = n.trim().parse().map_err(|_| bad())?;
        if index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn axis(text: &str, integer: bool) -> Result<Axis> {
        let spec: AxisSpec = toml::from_str(text).unwrap();
        Planned::of(&spec, integer)?.build()
    }

    #[test]
    fn a_range_has_no_drift() {
        let a = axis("path = \"x\"\nfrom = 1.0\nto = 2.4\nstep = 0.1\n", false).unwrap();
        let AxisValues::Float(v) = &a.values else {
            panic!()
        };
        assert_eq!(v.len(), 15);
        assert_eq!(v[14], 2.4);
        assert_eq!(v[3], 1.3);
        assert_eq!(v[7], 1.7);
        let b = axis("path = \"x\"\nfrom = 0.3\nto = 0.9\nstep = 0.15\n", false).unwrap();
        assert_eq!(b.values, AxisValues::Float(vec![0.3, 0.45, 0.6, 0.75, 0.9]));
    }

    #[test]
    fn integer_ranges_and_lists() {
        let a = axis("path = \"s\"\nfrom = 90\nto = 120\nstep = 15\n", true).unwrap();
        assert_eq!(a.values, AxisValues::Integer(vec![90, 105, 120]));
        let err = axis("path = \"s\"\nvalues = [90, 100.5]\n", true).unwrap_err();
        assert!(err.to_string().contains("non-integer value 100.5"), "{err}");
        let f = axis("path = \"x\"\nvalues = [4, 4.5]\n", false).unwrap();
        assert_eq!(f.values, AxisValues::Float(vec![4.0, 4.5]));
    }

    #[test]
    fn bad_axes_are_named() {
        let cases = [
            ("values = []", "no values"),
            ("from = 1.0\nto = 2.0\nstep = 0.0", "step must be positive"),
            ("from = 2.0\nto = 1.0\nstep = 0.5", "range is empty"),
            ("values = [1.0, 1.0]", "listed twice"),
            ("values = [\"a\"]", "finite numbers"),
            ("from = 1.0\nstep = 0.5", "either"),
        ];
        for (body, expected) in cases {
            let err = axis(&format!("path = \"a.b\"\n{body}\n"), false).unwrap_err();
            let text = err.to_string();
            assert!(text.starts_with("sweep.axes.a.b: "), "{text}");
            assert!(text.contains(expected), "{text}");
        }
    }

    #[test]
    fn integer_ranges_are_bounded_and_do_not_overflow() {
        for body in [
            "from = 1\nto = 1000000000000\nstep = 1",
            "from = -9223372036854775808\nto = 9223372036854775807\nstep = 1",
        ] {
            let err = axis(&format!("path = \"s\"\n{body}\n"), true).unwrap_err();
            assert_eq!(
                err.to_string(),
                "sweep.axes.s: the range has more than 10000000 values"
            );
        }
        let wide =
            "from = -9223372036854775808\nto = 9223372036854775807\nstep = 9223372036854775807";
        let a = axis(&format!("path = \"s\"\n{wide}\n"), true).unwrap();
        assert_eq!(
            a.values,
            AxisValues::Integer(vec![i64::MIN, -1, i64::MAX - 1])
        );
    }

    #[test]
    fn whole_floats_are_integers_on_an_integer_axis() {
        let a = axis("path = \"s\"\nfrom = 5.0\nto = 7\nstep = 1.0\n", true).unwrap();
        assert_eq!(a.values, AxisValues::Integer(vec![5, 6, 7]));
        let err = axis("path = \"s\"\nvalues = [1e300]\n", true).unwrap_err();
        assert!(
            err.to_string().ends_with("non-integer value 1e300"),
            "{err}"
        );
    }

    #[test]
    fn a_float_step_below_the_precision_is_an_error() {
        let err = axis(
            "path = \"x\"\nfrom = 1.0\nto = 1.0000000000001\nstep = 1e-16\n",
            false,
        )
        .unwrap_err();
        assert!(err.to_string().contains("too small"), "{err}");
    }

    #[test]
    fn a_grid_too_large_is_rejected_before_its_ranges_are_built() {
        // Three ranges of ten million values each (building them took 31 s)
        // and one whose values would collapse: the size is checked first.
        let specs: Vec<AxisSpec> = [
            "path = \"a\"\nfrom = 1.0\nto = 1.0000000000001\nstep = 1e-16",
            "path = \"b\"\nfrom = 0.0\nto = 999999.8\nstep = 0.1",
            "path = \"c\"\nfrom = 0.0\nto = 999999.8\nstep = 0.1",
            "path = \"d\"\nfrom = 0.0\nto = 999999.8\nstep = 0.1",
        ]
        .iter()
        .map(|t| toml::from_str(t).unwrap())
        .collect();
        let err = Grid::parse(&specs, &[false; 4]).unwrap_err();
        assert_eq!(
            err.to_string(),
            "sweep.axes: the grid has more than 2^64 designs"
        );
    }

    #[test]
    fn last_axis_is_fastest() {
        let a = axis("path = \"a\"\nvalues = [1, 2]\n", true).unwrap();
        let b = axis("path = \"b\"\nvalues = [1, 2, 3]\n", true).unwrap();
        let grid = Grid::new(vec![a, b]).unwrap();
        assert_eq!(grid.size(), 6);
        assert_eq!(grid.indices(0), [0, 0]);
        assert_eq!(grid.indices(1), [0, 1]);
        assert_eq!(grid.indices(3), [1, 0]);
        assert_eq!(grid.indices(5), [1, 2]);
    }

    #[test]
    fn shards_cover_the_grid_exactly_once() {
        for size in [0u64, 1, 7, 10, 3001] {
            let mut next = 0;
            for index in 0..3 {
                let r = Shard { index, count: 3 }.range(size);
                assert_eq!(r.start, next);
                next = r.end;
            }
            assert_eq!(next, size);
        }
        assert_eq!(
            "1/3".parse::<Shard>().unwrap(),
            Shard { index: 1, count: 3 }
        );
        assert!("3/3".parse::<Shard>().is_err());
        assert!("x".parse::<Shard>().is_err());
    }
}
