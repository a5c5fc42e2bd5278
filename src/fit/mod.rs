//! Model coefficients from measured data, by least squares (nalgebra).
//!
//! * [`willans`]: the Willans coefficients of an engine (docs/model.md §5) or an
//!   electric machine (§12) from a map — one linear least-squares solve in
//!   all coefficients, since p_me = Σ eᵢ·c_mⁱ·p_ma − Σ lⱼ·c_mʲ is linear in
//!   them;
//! * [`coastdown`]: the road-load coefficients A, B, C of a coast-down log.
//!
//! Every solve scales the columns of its design matrix to unit length and
//! uses the singular-value decomposition; data that do not determine every
//! coefficient (too few points, too few distinct speeds for the degrees) are
//! an error, never a table of NaN.

pub mod coastdown;
pub mod willans;

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use crate::error::{Error, Result};
use crate::units::rpm_of;

/// One measured point of a map: input (fuel or electrical) power at a
/// speed and torque.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapSample {
    /// Shaft speed, rad/s.
    pub speed_radps: f64,
    /// Shaft torque, N·m.
    pub torque_nm: f64,
    /// Input power (fuel power, or electrical power < 0 generating), W.
    pub power_w: f64,
}

/// Smallest singular value, relative to the largest, of a column-scaled
/// design matrix that still counts as full rank.
pub const RANK_TOLERANCE: f64 = 1e-10;

/// The x minimising ‖A·x − b‖ (columns scaled to unit length, SVD); an
/// error naming `what` when the data cannot determine every unknown.
pub fn least_squares(a: DMatrix<f64>, b: &DVector<f64>, what: &str) -> Result<DVector<f64>> {
    let (rows, unknowns) = a.shape();
    if rows < unknowns {
        return Err(Error::invalid(
            "fit",
            format!("{rows} usable points cannot determine the {unknowns} unknowns of {what}"),
        ));
    }
    let scales: Vec<f64> = a.column_iter().map(|c| c.norm()).collect();
    if let Some(j) = scales.iter().position(|s| !(s.is_finite() && *s > 0.0)) {
        return Err(Error::invalid(
            "fit",
            format!("the data leave unknown {} of {what} undetermined", j + 1),
        ));
    }
    let mut scaled = a;
    for (mut column, scale) in scaled.column_iter_mut().zip(&scales) {
        column /= *scale;
    }
    let svd = scaled.svd(true, true);
    let values = &svd.singular_values;
    let (largest, smallest) = (values.max(), values.min());
    if smallest <= RANK_TOLERANCE * largest || smallest.is_nan() {
        let rank = svd.rank(RANK_TOLERANCE * largest);
        return Err(Error::invalid(
            "fit",
            format!(
                "the data determine only {rank} of the {unknowns} unknowns of {what} \
                 (rank-deficient): give more distinct speeds or lower degrees"
            ),
        ));
    }
    let x = svd
        .solve(b, 0.0)
        .map_err(|e| Error::invalid("fit", format!("least squares for {what}: {e}")))?;
    Ok(DVector::from_iterator(
        unknowns,
        x.iter().zip(&scales).map(|(v, s)| v / s),
    ))
}

/// How well a fit reproduces the measured power.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[non_exhaustive]
pub struct FitQuality {
    /// Points compared.
    pub points: usize,
    /// Root-mean-square error, W.
    pub rms_error_w: f64,
    /// Largest absolute error, W.
    pub max_error_w: f64,
    /// Coefficient of determination R² of the power.
    pub r_squared: f64,
    /// The same per speed line, by increasing speed.
    pub lines: Vec<LineQuality>,
}

/// Fit quality on one speed line of a map.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[non_exhaustive]
pub struct LineQuality {
    /// Speed, rpm.
    pub speed_rpm: f64,
    /// Points on the line.
    pub points: usize,
    /// Root-mean-square error, W.
    pub rms_error_w: f64,
    /// Largest absolute error, W.
    pub max_error_w: f64,
}

/// Compares measured and fitted power of `samples`.
pub fn quality(samples: &[MapSample], fitted_w: &[f64]) -> FitQuality {
    let errors: Vec<f64> = samples
        .iter()
        .zip(fitted_w)
        .map(|(s, f)| f - s.power_w)
        .collect();
    let mean_w = samples.iter().map(|s| s.power_w).sum::<f64>() / samples.len() as f64;
    let total: f64 = samples.iter().map(|s| (s.power_w - mean_w).powi(2)).sum();
    let residual: f64 = errors.iter().map(|e| e * e).sum();
    let mut order: Vec<usize> = (0..samples.len()).collect();
    order.sort_by(|&a, &b| samples[a].speed_radps.total_cmp(&samples[b].speed_radps));
    let lines = order
        .chunk_by(|&a, &b| samples[a].speed_radps == samples[b].speed_radps)
        .map(|line| {
            let e: Vec<f64> = line.iter().map(|&i| errors[i]).collect();
            LineQuality {
                speed_rpm: rpm_of(samples[line[0]].speed_radps),
                points: line.len(),
                rms_error_w: rms(&e),
                max_error_w: max_abs(&e),
            }
        })
        .collect();
    FitQuality {
        points: samples.len(),
        rms_error_w: rms(&errors),
        max_error_w: max_abs(&errors),
        r_squared: 1.0 - residual / total,
        lines,
    }
}

/// Root mean square of `values` (0 for none).
pub fn rms(values: &[f64]) -> f64 {
    if values.is_empty() {
        return 0.0;
    }
    (values.iter().map(|v| v * v).sum::<f64>() / values.len() as f64).sqrt()
}

/// Largest magnitude of `values` (0 for none).
pub fn max_abs(values: &[f64]) -> f64 {
    values.iter().fold(0.0, |m, v| m.max(v.abs()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_exact_line_is_recovered_and_a_dependent_column_is_an_error() {
        let xs = [1.0, 2.0, 3.0, 4.0];
        let a = DMatrix::from_fn(4, 2, |i, j| if j == 0 { 1.0 } else { 1e6 * xs[i] });
        let b = DVector::from_iterator(4, xs.iter().map(|x| 3.0 - 2e6 * x * 0.5));
        let x = least_squares(a, &b, "a line").unwrap();
        assert!(
            (x[0] - 3.0).abs() < 1e-7 && (x[1] + 1.0).abs() < 1e-12,
            "{x}"
        );
        let dependent = DMatrix::from_fn(4, 2, |i, _| xs[i]);
        let err = least_squares(dependent, &b, "a line")
            .unwrap_err()
            .to_string();
        assert!(
            err.starts_with("fit: the data determine only 1 of the 2"),
            "{err}"
        );
        let short = least_squares(DMatrix::zeros(1, 2), &DVector::zeros(1), "a line");
        assert!(short.unwrap_err().to_string().contains("1 usable points"));
    }
}
