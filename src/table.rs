//! One-dimensional lookup tables: linear interpolation, ends held.
//!
//! For x₀ < x₁ < … < x_{n−1} and values y_i, the table's value at x is
//! y_i + (y_{i+1} − y_i)·(x − x_i)/(x_{i+1} − x_i) on [x_i, x_{i+1}], y₀ below
//! x₀ and y_{n−1} above x_{n−1} (held, not extrapolated). Used for the battery
//! cell tables over state of charge (MODEL.md §11). The axis is validated once
//! at construction; [`Table1D::eval`] neither allocates nor fails.

use crate::error::{Error, Result};

/// A position on a table's axis: the lower point's index and the weight of
/// the upper one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// Index of the point at or below the position.
    pub lower: usize,
    /// Weight of the next point, in [0, 1].
    pub weight: f64,
}

/// A validated 1-D table y(x): strictly increasing finite x, finite y of the
/// same length, at least two points. Units are those of the caller's axes.
#[derive(Debug, Clone, PartialEq)]
pub struct Table1D {
    x: Vec<f64>,
    y: Vec<f64>,
}

impl Table1D {
    /// Builds a table, naming `field` (the x axis' dotted key) in any error.
    pub fn new(field: &str, x: Vec<f64>, y: Vec<f64>) -> Result<Self> {
        if x.len() < 2 {
            return Err(Error::invalid(
                field,
                format!("needs at least 2 points, got {}", x.len()),
            ));
        }
        if y.len() != x.len() {
            return Err(Error::invalid(
                field,
                format!("has {} axis values but {} table values", x.len(), y.len()),
            ));
        }
        if let Some(bad) = x.iter().find(|v| !v.is_finite()) {
            return Err(Error::invalid(
                field,
                format!("values must be finite, got {bad}"),
            ));
        }
        if let Some(w) = x.windows(2).find(|w| w[1] <= w[0]) {
            return Err(Error::invalid(
                field,
                format!("values must increase strictly: {} follows {}", w[1], w[0]),
            ));
        }
        if let Some(bad) = y.iter().find(|v| !v.is_finite()) {
            return Err(Error::invalid(
                field,
                format!("table values must be finite, got {bad}"),
            ));
        }
        Ok(Table1D { x, y })
    }

    /// The value at `x`: linear between points, held at the ends. Does not
    /// allocate; a NaN `x` gives NaN (never a panic).
    #[inline]
    pub fn eval(&self, x: f64) -> f64 {
        self.value_at(self.segment(x))
    }

    /// Where `x` falls on the axis, to evaluate several tables that share it
    /// with one search.
    #[inline]
    pub fn segment(&self, x: f64) -> Segment {
        let n = self.x.len();
        if x <= self.x[0] {
            return Segment {
                lower: 0,
                weight: 0.0,
            };
        }
        if x >= self.x[n - 1] {
            return Segment {
                lower: n - 2,
                weight: 1.0,
            };
        }
        let i = self.x.partition_point(|&xi| xi <= x).clamp(1, n - 1);
        let (x0, x1) = (self.x[i - 1], self.x[i]);
        Segment {
            lower: i - 1,
            weight: (x - x0) / (x1 - x0),
        }
    }

    /// The value at a [`Segment`] of this table's axis (or of an identical one).
    #[inline]
    pub fn value_at(&self, segment: Segment) -> f64 {
        let (y0, y1) = (self.y[segment.lower], self.y[segment.lower + 1]);
        y0 + (y1 - y0) * segment.weight
    }

    /// The axis values, strictly increasing.
    pub fn x(&self) -> &[f64] {
        &self.x
    }

    /// The table values, aligned with [`Table1D::x`].
    pub fn y(&self) -> &[f64] {
        &self.y
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table() -> Table1D {
        Table1D::new("t", vec![0.0, 1.0, 3.0], vec![10.0, 20.0, 0.0]).unwrap()
    }

    #[test]
    fn interpolates_linearly_between_points() {
        let t = table();
        assert_eq!(t.eval(0.0), 10.0);
        assert_eq!(t.eval(1.0), 20.0);
        assert!((t.eval(0.25) - 12.5).abs() < 1e-12);
        assert!((t.eval(2.0) - 10.0).abs() < 1e-12);
        assert!((t.eval(2.5) - 5.0).abs() < 1e-12);
    }

    #[test]
    fn holds_the_end_values() {
        let t = table();
        assert_eq!(t.eval(-5.0), 10.0);
        assert_eq!(t.eval(3.0), 0.0);
        assert_eq!(t.eval(1e9), 0.0);
        assert_eq!(t.eval(f64::NEG_INFINITY), 10.0);
        assert!(t.eval(f64::NAN).is_nan());
    }

    #[test]
    fn two_points_are_enough() {
        let t = Table1D::new("t", vec![1.0, 2.0], vec![1.0, 3.0]).unwrap();
        assert!((t.eval(1.5) - 2.0).abs() < 1e-12);
        assert_eq!(t.x(), &[1.0, 2.0]);
        assert_eq!(t.y(), &[1.0, 3.0]);
    }

    #[test]
    fn a_decreasing_axis_is_named_with_the_offending_values() {
        let err = Table1D::new("battery.cell.soc", vec![0.1, 0.4, 0.3], vec![1.0; 3])
            .unwrap_err()
            .to_string();
        assert_eq!(
            err,
            "battery.cell.soc: values must increase strictly: 0.3 follows 0.4"
        );
        let err = Table1D::new("t", vec![0.1, 0.1], vec![1.0; 2]).unwrap_err();
        assert!(err.to_string().contains("increase strictly"), "{err}");
    }

    #[test]
    fn bad_shapes_and_values_are_errors() {
        let short = Table1D::new("t", vec![0.0], vec![1.0]).unwrap_err();
        assert!(
            short.to_string().starts_with("t: needs at least 2"),
            "{short}"
        );
        let lengths = Table1D::new("t", vec![0.0, 1.0], vec![1.0]).unwrap_err();
        assert!(
            lengths.to_string().contains("2 axis values but 1"),
            "{lengths}"
        );
        let nan_x = Table1D::new("t", vec![0.0, f64::NAN], vec![1.0, 2.0]).unwrap_err();
        assert!(nan_x.to_string().contains("finite"), "{nan_x}");
        let inf_y = Table1D::new("t", vec![0.0, 1.0], vec![1.0, f64::INFINITY]).unwrap_err();
        assert!(inf_y.to_string().contains("finite"), "{inf_y}");
    }
}
