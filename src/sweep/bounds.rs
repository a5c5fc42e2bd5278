//! Edge warnings: how many designs of a front sit at the lowest and at the
//! highest value of each axis. A front that reaches a grid bound usually
//! goes on outside the grid — the axis wants widening — unless the bound is
//! a limit of the design space itself (an engine family's smallest size, a
//! pack of at least one string), which an axis declares with
//! `limit = "lower" | "upper" | "both"`: the front touching a declared
//! limit is counted but not warned about.

use serde::{Deserialize, Serialize};

use super::grid::Axis;
use super::output::DesignRow;

/// Which bounds of an axis are limits of the design space, not grid choices.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Limit {
    /// The lowest value.
    Lower,
    /// The highest value.
    Upper,
    /// Both.
    Both,
}

impl Limit {
    /// Its name in files: `lower`, `upper` or `both`.
    pub fn name(self) -> &'static str {
        match self {
            Limit::Lower => "lower",
            Limit::Upper => "upper",
            Limit::Both => "both",
        }
    }

    fn covers_lower(limit: Option<Limit>) -> bool {
        matches!(limit, Some(Limit::Lower | Limit::Both))
    }

    fn covers_upper(limit: Option<Limit>) -> bool {
        matches!(limit, Some(Limit::Upper | Limit::Both))
    }
}

/// One axis of a grid and the front designs at its bounds
/// (`summary.json` → `front_at_bounds`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct AxisBounds {
    /// Dotted path of the axis.
    pub axis: String,
    /// Number of values on the axis.
    pub values: u64,
    /// Its lowest value.
    pub lowest: f64,
    /// Its highest value.
    pub highest: f64,
    /// Front designs at the lowest value.
    pub at_lowest: u64,
    /// Front designs at the highest value.
    pub at_highest: u64,
    /// Designs on the front.
    pub front_designs: u64,
    /// Bounds the axis declares limits of the design space.
    pub limit: Option<Limit>,
}

impl AxisBounds {
    /// The bounds of `axis`, with no design counted yet.
    pub fn of(axis: &Axis) -> Self {
        let (lowest, highest) = axis
            .float_values()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            });
        AxisBounds {
            axis: axis.path.clone(),
            values: axis.len() as u64,
            lowest,
            highest,
            at_lowest: 0,
            at_highest: 0,
            front_designs: 0,
            limit: axis.limit,
        }
    }

    /// The same bounds counted over `front`, whose rows hold this axis's
    /// value at position `index`.
    fn counted(&self, index: usize, front: &[DesignRow]) -> Self {
        let at = |bound: f64| front.iter().filter(|r| r.values[index] == bound).count() as u64;
        AxisBounds {
            at_lowest: at(self.lowest),
            at_highest: at(self.highest),
            front_designs: front.len() as u64,
            ..self.clone()
        }
    }

    /// Whether the front sits at a bound that is not a declared limit (an
    /// axis of one value has no bound to move).
    pub fn touches_movable_bound(&self) -> bool {
        self.movable_sides().iter().any(|(_, n)| *n > 0)
    }

    fn movable_sides(&self) -> Vec<(&'static str, u64)> {
        if self.values < 2 {
            return Vec::new();
        }
        let mut sides = Vec::with_capacity(2);
        if !Limit::covers_lower(self.limit) && self.at_lowest > 0 {
            sides.push(("lower", self.at_lowest));
        }
        if !Limit::covers_upper(self.limit) && self.at_highest > 0 {
            sides.push(("upper", self.at_highest));
        }
        sides
    }

    /// The one-line warning when the front touches a movable bound: "front
    /// touches the lower bound of engine.displacement_l (11 of 11 designs):
    /// widen the axis".
    pub fn warning(&self) -> Option<String> {
        let sides = self.movable_sides();
        let (names, counts): (Vec<_>, Vec<_>) =
            sides.iter().map(|(side, n)| (*side, n.to_string())).unzip();
        let bounds = if sides.len() > 1 { "bounds" } else { "bound" };
        (!sides.is_empty()).then(|| {
            format!(
                "front touches the {} {bounds} of {} ({} of {} designs): widen the axis",
                names.join(" and "),
                self.axis,
                counts.join(" and "),
                self.front_designs
            )
        })
    }
}

/// Every axis's bounds counted over `front`; `bounds` gives the axes in
/// the order of the rows' values (counts in it are ignored).
pub fn front_at_bounds(bounds: &[AxisBounds], front: &[DesignRow]) -> Vec<AxisBounds> {
    bounds
        .iter()
        .enumerate()
        .map(|(index, b)| b.counted(index, front))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::grid::AxisValues;
    use crate::sweep::problem::Evaluation;

    fn axis(values: Vec<f64>, limit: Option<Limit>) -> AxisBounds {
        AxisBounds::of(&Axis {
            path: "engine.displacement_l".into(),
            values: AxisValues::Float(values),
            limit,
        })
    }

    fn row(value: f64) -> DesignRow {
        let evaluation = Evaluation {
            metrics: vec![],
            requirements: vec![],
            violation: Some(0.0),
            feasible: true,
            failure: None,
        };
        DesignRow::new(0, vec![value], evaluation, &[])
    }

    #[test]
    fn bounds_are_the_extreme_values_whatever_the_order() {
        let b = axis(vec![1.6, 1.0, 2.4, 1.2], None);
        assert_eq!((b.lowest, b.highest, b.values), (1.0, 2.4, 4));
    }

    #[test]
    fn a_front_at_one_bound_warns_once_with_its_count() {
        let b = axis(vec![1.0, 1.2, 1.4], None);
        let front: Vec<DesignRow> = [1.0, 1.0, 1.2].map(row).into();
        let [counted] = front_at_bounds(&[b], &front).try_into().unwrap();
        assert_eq!((counted.at_lowest, counted.at_highest), (2, 0));
        assert_eq!(
            counted.warning().unwrap(),
            "front touches the lower bound of engine.displacement_l (2 of 3 designs): widen the axis"
        );
    }

    #[test]
    fn both_bounds_make_one_line() {
        let b = axis(vec![1.0, 1.2, 1.4], None);
        let front: Vec<DesignRow> = [1.0, 1.4, 1.4].map(row).into();
        let counted = &front_at_bounds(&[b], &front)[0];
        assert_eq!(
            counted.warning().unwrap(),
            "front touches the lower and upper bounds of engine.displacement_l (1 and 2 of 3 designs): widen the axis"
        );
    }

    #[test]
    fn a_declared_limit_is_counted_not_warned() {
        let front: Vec<DesignRow> = [1.0, 1.4].map(row).into();
        let lower = &front_at_bounds(&[axis(vec![1.0, 1.4], Some(Limit::Lower))], &front)[0];
        assert_eq!(lower.at_lowest, 1);
        assert!(lower.touches_movable_bound());
        assert!(lower.warning().unwrap().contains("the upper bound"));
        let both = &front_at_bounds(&[axis(vec![1.0, 1.4], Some(Limit::Both))], &front)[0];
        assert!(!both.touches_movable_bound());
        assert_eq!(both.warning(), None);
    }

    #[test]
    fn an_interior_front_or_a_single_value_axis_is_quiet() {
        let front: Vec<DesignRow> = [1.2].map(row).into();
        let interior = &front_at_bounds(&[axis(vec![1.0, 1.2, 1.4], None)], &front)[0];
        assert_eq!(interior.warning(), None);
        let single = &front_at_bounds(&[axis(vec![1.2], None)], &front)[0];
        assert_eq!((single.at_lowest, single.at_highest), (1, 1));
        assert_eq!(single.warning(), None);
    }
}
