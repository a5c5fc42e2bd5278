//! Lookup tables: linear (1-D) and bilinear (2-D) interpolation, ends held.
//!
//! For x₀ < x₁ < … < x_{n−1} and values y_i, a [`Table1D`]'s value at x is
//! y_i + (y_{i+1} − y_i)·(x − x_i)/(x_{i+1} − x_i) on [x_i, x_{i+1}], y₀ below
//! x₀ and y_{n−1} above x_{n−1} (held, not extrapolated). Used for the battery
//! cell tables over state of charge (docs/model.md §11). A [`Table2D`] z(x, y) on
//! a rectangular grid interpolates bilinearly in the cell around (x, y),
//! each coordinate clamped to its axis (measured engine and motor maps).
//! Axes are validated once at construction; evaluation neither allocates
//! nor fails.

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

/// The cell of an axis a lookup last fell in, for a caller whose positions
/// move little from one lookup to the next (a SOC from step to step): the
/// next lookup tries that cell before it searches, with the same result
/// (as GSL's interpolation accelerator). Any value is valid; start from
/// `SegmentCursor::default()`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SegmentCursor {
    lower: usize,
}

/// A validated 1-D table y(x): strictly increasing finite x, finite y of the
/// same length, at least two points. Units are those of the caller's axes.
#[derive(Debug, Clone, PartialEq)]
pub struct Table1D {
    x: Axis,
    y: Vec<f64>,
}

impl Table1D {
    /// Builds a table, naming `field` (the x axis' dotted key) in any error.
    pub fn new(field: &str, x: Vec<f64>, y: Vec<f64>) -> Result<Self> {
        if x.len() >= 2 && y.len() != x.len() {
            return Err(Error::invalid(
                field,
                format!("has {} axis values but {} table values", x.len(), y.len()),
            ));
        }
        let x = Axis::new(field, x)?;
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
        self.x.segment(x)
    }

    /// [`Table1D::segment`] from the cell `cursor` holds, which it then
    /// holds: the same segment, without a search while `x` stays in it.
    #[inline]
    pub fn segment_from(&self, x: f64, cursor: &mut SegmentCursor) -> Segment {
        let (axis, lower) = (&self.x.values, cursor.lower);
        // The cell with x₀ ≤ x < x₁ is the one the search finds (x is then
        // below the last point; at the first point the weight is 0 either way).
        if lower + 1 < axis.len() && axis[lower] <= x && x < axis[lower + 1] {
            return self.x.in_cell(lower, x);
        }
        let segment = self.x.segment(x);
        cursor.lower = segment.lower;
        segment
    }

    /// The value at a [`Segment`] of this table's axis (or of an identical one).
    #[inline]
    pub fn value_at(&self, segment: Segment) -> f64 {
        let (y0, y1) = (self.y[segment.lower], self.y[segment.lower + 1]);
        y0 + (y1 - y0) * segment.weight
    }

    /// The axis values, strictly increasing.
    pub fn x(&self) -> &[f64] {
        &self.x.values
    }

    /// The table values, aligned with [`Table1D::x`].
    pub fn y(&self) -> &[f64] {
        &self.y
    }
}

/// Checks a table axis: at least two finite, strictly increasing values.
fn check_axis(field: &str, axis: &[f64]) -> Result<()> {
    if axis.len() < 2 {
        return Err(Error::invalid(
            field,
            format!("needs at least 2 points, got {}", axis.len()),
        ));
    }
    if let Some(bad) = axis.iter().find(|v| !v.is_finite()) {
        return Err(Error::invalid(
            field,
            format!("values must be finite, got {bad}"),
        ));
    }
    if let Some(w) = axis.windows(2).find(|w| w[1] <= w[0]) {
        return Err(Error::invalid(
            field,
            format!("values must increase strictly: {} follows {}", w[1], w[0]),
        ));
    }
    Ok(())
}

/// A validated axis (at least two finite, strictly increasing values) and,
/// where its points are spread evenly enough, an index that finds a
/// point's cell without a search.
#[derive(Debug, Clone, PartialEq)]
struct Axis {
    values: Vec<f64>,
    index: Option<BucketIndex>,
    /// 1/(x₁ − x₀) per cell: a position's weight in its cell is a
    /// product, off the division's latency (within two ulps of the quotient).
    inverse_widths: Vec<f64>,
}

/// Equal buckets over an axis, each knowing the first point above its
/// start: a position's bucket is found by division, and its cell a step or
/// two from that point.
#[derive(Debug, Clone, PartialEq)]
struct BucketIndex {
    first: f64,
    buckets_per_unit: f64,
    /// Per bucket, the first index whose value exceeds the bucket's start
    /// (in 1..n−1).
    upper: Vec<u32>,
}

/// Most axis points a bucket may hold for the index to be used (else the
/// axis is searched by bisection).
const MOST_POINTS_PER_BUCKET: usize = 2;
/// Buckets tried per axis step: 2, 4 and 8 per step, the first that spreads
/// the points thinly enough.
const BUCKETS_PER_STEP: [usize; 3] = [2, 4, 8];
/// Most buckets an index may have.
const MAX_BUCKETS: usize = 1 << 20;

impl BucketIndex {
    /// The first index of [`BUCKETS_PER_STEP`] whose buckets hold at most
    /// [`MOST_POINTS_PER_BUCKET`] points each, if any.
    fn of(values: &[f64]) -> Option<Self> {
        let n = values.len();
        let (first, span) = (values[0], values[n - 1] - values[0]);
        BUCKETS_PER_STEP.iter().find_map(|per_step| {
            let buckets = (per_step * (n - 1)).min(MAX_BUCKETS);
            let buckets_per_unit = buckets as f64 / span;
            let upper: Vec<u32> = (0..buckets)
                .map(|b| {
                    let start = first + b as f64 / buckets_per_unit;
                    values.partition_point(|&v| v <= start).clamp(1, n - 1) as u32
                })
                .collect();
            let thin = upper
                .windows(2)
                .all(|w| (w[1] - w[0]) as usize <= MOST_POINTS_PER_BUCKET);
            thin.then_some(BucketIndex {
                first,
                buckets_per_unit,
                upper,
            })
        })
    }
}

impl Axis {
    fn new(field: &str, values: Vec<f64>) -> Result<Self> {
        check_axis(field, &values)?;
        let index = BucketIndex::of(&values);
        let inverse_widths = values.windows(2).map(|w| 1.0 / (w[1] - w[0])).collect();
        Ok(Axis {
            values,
            index,
            inverse_widths,
        })
    }

    /// Where `x` falls on the axis.
    #[inline]
    fn segment(&self, x: f64) -> Segment {
        let axis = &self.values;
        let n = axis.len();
        if x <= axis[0] {
            return Segment {
                lower: 0,
                weight: 0.0,
            };
        }
        if x >= axis[n - 1] {
            return Segment {
                lower: n - 2,
                weight: 1.0,
            };
        }
        self.in_cell(self.upper(x) - 1, x)
    }

    /// `x` in cell `lower` (x₀ ≤ x < x₁). Its weight is at most 1: x − x₀
    /// rounds to at most w = x₁ − x₀, and w·fl(1/w) is within 2⁻⁵³ of 1,
    /// which rounds to at most 1.
    #[inline]
    fn in_cell(&self, lower: usize, x: f64) -> Segment {
        Segment {
            lower,
            weight: (x - self.values[lower]) * self.inverse_widths[lower],
        }
    }

    /// The first index whose value exceeds `x`, for `x` strictly inside
    /// the axis: from its bucket with a step or two of correction where the
    /// axis has an index, by bisection otherwise (the same index either way).
    #[inline]
    fn upper(&self, x: f64) -> usize {
        let axis = &self.values;
        let n = axis.len();
        let Some(index) = &self.index else {
            return axis.partition_point(|&xi| xi <= x).clamp(1, n - 1);
        };
        let bucket = ((x - index.first) * index.buckets_per_unit) as usize;
        let mut i = index.upper[bucket.min(index.upper.len() - 1)] as usize;
        while i > 1 && axis[i - 1] > x {
            i -= 1;
        }
        while i < n - 1 && axis[i] <= x {
            i += 1;
        }
        i
    }
}

/// A validated 2-D table z(x, y) on a rectangular grid: strictly increasing
/// finite axes of at least two points each, finite values stored row by row
/// (`z[i·ny + j]` at (x_i, y_j)). Units are those of the caller's axes.
#[derive(Debug, Clone, PartialEq)]
pub struct Table2D {
    x: Axis,
    y: Axis,
    z: Vec<f64>,
}

impl Table2D {
    /// Builds a table; `x_field`, `y_field` and `z_field` name the axes and
    /// the values in errors.
    pub fn new(
        [x_field, y_field, z_field]: [&str; 3],
        x: Vec<f64>,
        y: Vec<f64>,
        z: Vec<f64>,
    ) -> Result<Self> {
        let (x, y) = (Axis::new(x_field, x)?, Axis::new(y_field, y)?);
        let (nx, ny) = (x.values.len(), y.values.len());
        if z.len() != nx * ny {
            return Err(Error::invalid(
                z_field,
                format!(
                    "has {} values, the {} × {} grid needs {}",
                    z.len(),
                    nx,
                    ny,
                    nx * ny
                ),
            ));
        }
        if let Some(bad) = z.iter().find(|v| !v.is_finite()) {
            return Err(Error::invalid(
                z_field,
                format!("table values must be finite, got {bad}"),
            ));
        }
        Ok(Table2D { x, y, z })
    }

    /// The value at (`x`, `y`): bilinear in its grid cell, each coordinate
    /// held at its axis' ends. A NaN coordinate gives NaN.
    #[inline]
    pub fn eval(&self, x: f64, y: f64) -> f64 {
        self.value_at(self.x.segment(x), self.y.segment(y))
    }

    /// The value at segments of the two axes (to share an axis search).
    #[inline]
    pub fn value_at(&self, sx: Segment, sy: Segment) -> f64 {
        let ny = self.y.values.len();
        let at = |i: usize, j: usize| self.z[i * ny + j];
        let (i, j) = (sx.lower, sy.lower);
        let low = at(i, j) + (at(i, j + 1) - at(i, j)) * sy.weight;
        let high = at(i + 1, j) + (at(i + 1, j + 1) - at(i + 1, j)) * sy.weight;
        low + (high - low) * sx.weight
    }

    /// Where `x` falls on the first axis.
    #[inline]
    pub fn x_segment(&self, x: f64) -> Segment {
        self.x.segment(x)
    }

    /// Where `y` falls on the second axis.
    #[inline]
    pub fn y_segment(&self, y: f64) -> Segment {
        self.y.segment(y)
    }

    /// The first axis.
    pub fn x(&self) -> &[f64] {
        &self.x.values
    }

    /// The second axis.
    pub fn y(&self) -> &[f64] {
        &self.y.values
    }

    /// The values, row by row (x outer, y inner).
    pub fn z(&self) -> &[f64] {
        &self.z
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

    #[test]
    fn bilinear_interpolation_is_exact_on_bilinear_functions_and_clamped() {
        let f = |x: f64, y: f64| 2.0 + 3.0 * x - y + 0.5 * x * y;
        let (xs, ys) = (vec![0.0, 1.0, 3.0], vec![-1.0, 2.0]);
        let z = xs
            .iter()
            .flat_map(|&x| ys.iter().map(move |&y| f(x, y)))
            .collect();
        let t = Table2D::new(["x", "y", "z"], xs, ys, z).unwrap();
        for (x, y) in [(0.5, 0.0), (2.0, 1.5), (3.0, -1.0), (0.0, 2.0)] {
            assert!((t.eval(x, y) - f(x, y)).abs() < 1e-12, "({x}, {y})");
        }
        assert_eq!(t.eval(-5.0, -9.0), f(0.0, -1.0));
        assert_eq!(t.eval(9.0, 9.0), f(3.0, 2.0));
        assert!(t.eval(f64::NAN, 0.0).is_nan());
    }

    #[test]
    fn a_2d_table_checks_its_axes_and_shape() {
        let err = |x: Vec<f64>, y: Vec<f64>, z: Vec<f64>| {
            Table2D::new(["m.speed", "m.torque", "m.fuel"], x, y, z)
                .unwrap_err()
                .to_string()
        };
        assert!(err(vec![0.0, 0.0], vec![0.0, 1.0], vec![0.0; 4])
            .starts_with("m.speed: values must increase"));
        assert!(
            err(vec![0.0, 1.0], vec![1.0], vec![0.0; 2]).starts_with("m.torque: needs at least 2")
        );
        assert!(
            err(vec![0.0, 1.0], vec![0.0, 1.0], vec![0.0; 3]).starts_with("m.fuel: has 3 values")
        );
        assert!(err(
            vec![0.0, 1.0],
            vec![0.0, 1.0],
            vec![0.0, 1.0, f64::NAN, 0.0]
        )
        .contains("finite"));
    }

    /// The cell by bisection, as the axis search was before it learnt
    /// division.
    fn bisected(axis: &[f64], x: f64) -> usize {
        axis.partition_point(|&xi| xi <= x).clamp(1, axis.len() - 1)
    }

    proptest::proptest! {
        /// On even, nearly even, uneven and growing axes, every position
        /// inside finds the cell bisection finds.
        #[test]
        fn division_finds_the_cell_bisection_finds(
            start in -1e3_f64..1e3,
            step in 1e-3_f64..1e2,
            jitter in proptest::collection::vec(-0.5_f64..0.5, 1..80),
            jitter_share in proptest::sample::select(vec![0.0, 1e-12, 0.05, 0.2, 1.0]),
            growth in proptest::sample::select(vec![1.0_f64, 1.1, 2.0]),
            at in proptest::collection::vec(0.0_f64..1.0, 1..40),
        ) {
            let mut values = vec![start];
            for (k, j) in jitter.iter().enumerate() {
                let last = values[values.len() - 1];
                let grown = step * growth.powi(k as i32 % 24);
                values.push(last + grown * (1.0 + jitter_share * j));
            }
            let axis = Axis::new("a", values.clone()).unwrap();
            let (low, high) = (values[0], values[values.len() - 1]);
            let mut positions: Vec<f64> = at.iter().map(|a| low + a * (high - low)).collect();
            positions.extend(values[1..values.len() - 1].iter().copied());
            for x in positions.into_iter().filter(|x| *x > low && *x < high) {
                proptest::prop_assert_eq!(axis.upper(x), bisected(&values, x), "x = {}", x);
            }
        }

        /// From any cursor, a lookup finds the segment the search finds,
        /// and leaves the cursor on its cell: along a path that moves by
        /// small and large steps, off the ends and through NaN.
        #[test]
        fn a_lookup_from_a_cursor_finds_what_the_search_finds(
            steps in proptest::collection::vec(1e-3_f64..1e2, 1..20),
            path in proptest::collection::vec(-0.2_f64..1.2, 1..60),
            start in 0usize..30,
        ) {
            let mut values = vec![0.0];
            for step in &steps {
                values.push(values[values.len() - 1] + step);
            }
            let table = Table1D::new("a", values.clone(), values.clone()).unwrap();
            let span = values[values.len() - 1];
            let mut cursor = SegmentCursor { lower: start };
            let positions = path.iter().map(|a| a * span).chain(values.iter().copied());
            for x in positions.chain([f64::NAN, values[1]]) {
                let got = table.segment_from(x, &mut cursor);
                let expected = table.segment(x);
                proptest::prop_assert_eq!(got.lower, expected.lower, "x = {}", x);
                proptest::prop_assert!(
                    got.weight.to_bits() == expected.weight.to_bits(),
                    "x = {}: {} against {}", x, got.weight, expected.weight
                );
                proptest::prop_assert_eq!(cursor.lower, expected.lower);
            }
        }

        /// A position's weight in its cell is the quotient
        /// (x − x₀)/(x₁ − x₀) within two ulps, and at most 1 just below
        /// the cell's upper point.
        #[test]
        fn the_weight_is_the_quotient_within_two_ulps_and_at_most_one(
            start in -1e3_f64..1e3,
            steps in proptest::collection::vec(1e-3_f64..1e2, 1..40),
            at in proptest::collection::vec(0.0_f64..1.0, 1..40),
        ) {
            let mut values = vec![start];
            for step in &steps {
                values.push(values[values.len() - 1] + step);
            }
            let axis = Axis::new("a", values.clone()).unwrap();
            for (cell, pair) in values.windows(2).enumerate() {
                let (x0, x1) = (pair[0], pair[1]);
                let inside = at.iter().map(|a| x0 + a * (x1 - x0));
                for x in inside.chain([x1.next_down()]).filter(|x| *x >= x0 && *x < x1) {
                    let segment = axis.segment(x);
                    let quotient = (x - x0) / (x1 - x0);
                    proptest::prop_assert!(segment.lower == cell || x <= x0);
                    proptest::prop_assert!(segment.weight <= 1.0, "x = {}", x);
                    proptest::prop_assert!(
                        (segment.weight - quotient).abs() <= 2.0 * f64::EPSILON * quotient,
                        "x = {}: {} against {}", x, segment.weight, quotient
                    );
                }
            }
        }
    }

    #[test]
    fn a_spread_axis_gets_an_index_and_a_clustered_one_bisection() {
        let even = Axis::new("a", vec![500.0, 600.0, 700.0, 800.0]).unwrap();
        assert_eq!(even.index.map(|i| i.upper), Some(vec![1, 1, 2, 2, 3, 3]));
        let soc = [
            0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95, 1.0,
        ];
        assert!(Axis::new("soc", soc.to_vec()).unwrap().index.is_some());
        let clustered = Axis::new("a", vec![0.0, 1.0, 2.0, 3.0, 1e6]).unwrap();
        assert_eq!(clustered.index, None);
    }
}
