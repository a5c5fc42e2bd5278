//! Polynomials p(x) = Σ a_j·x^j of any order, evaluated by Horner's rule.
//!
//! The Willans models of the engine (docs/model.md §5) and the electric machine
//! (§12) give their internal efficiency e(c_m) and loss pressure p_loss(c_m)
//! as polynomials in the mean piston (or rotor surface) speed c_m, written in
//! files as coefficient lists with the constant term first.

use serde::Deserialize;

use crate::error::{Error, Result};

/// A polynomial with finite coefficients, constant term first
/// (`[a0, a1, a2]` is a0 + a1·x + a2·x²). Units are the caller's.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(try_from = "Vec<f64>")]
pub struct Polynomial {
    coefficients: Vec<f64>,
    /// The coefficients padded with zeros to three, when there are at most
    /// three: evaluated inline, with no length dispatch (the hot path of
    /// every cycle step; every shipped fit is at most a quadratic).
    quadratic: Option<[f64; 3]>,
}

impl Polynomial {
    /// Builds a polynomial, naming `field` in the error when the list is
    /// empty or a coefficient is not finite.
    pub fn new(field: &str, coefficients: Vec<f64>) -> Result<Self> {
        if coefficients.is_empty() {
            return Err(Error::invalid(field, "needs at least one coefficient"));
        }
        if let Some(bad) = coefficients.iter().find(|c| !c.is_finite()) {
            return Err(Error::invalid(
                field,
                format!("coefficients must be finite, got {bad}"),
            ));
        }
        Ok(Polynomial::from_finite(coefficients))
    }

    /// The polynomial of `coefficients` (non-empty, finite).
    fn from_finite(coefficients: Vec<f64>) -> Self {
        let quadratic = match coefficients.as_slice() {
            [a] => Some([*a, 0.0, 0.0]),
            [a, b] => Some([*a, *b, 0.0]),
            [a, b, c] => Some([*a, *b, *c]),
            _ => None,
        };
        Polynomial {
            coefficients,
            quadratic,
        }
    }

    /// The value at `x` (Horner's rule; no allocation).
    #[inline]
    pub fn eval(&self, x: f64) -> f64 {
        // A zero padding coefficient changes no bit: c + x·0 = c.
        if let Some([a, b, c]) = self.quadratic {
            return a + x * (b + x * c);
        }
        match self.coefficients.as_slice() {
            [a, b, c, d] => a + x * (b + x * (c + x * d)),
            [a, b, c, d, e] => a + x * (b + x * (c + x * (d + x * e))),
            all => all.iter().rev().fold(0.0, |acc, &c| acc * x + c),
        }
    }

    /// The coefficients, constant term first.
    pub fn coefficients(&self) -> &[f64] {
        &self.coefficients
    }

    /// The derivative p′(x) (the constant 0 for a constant).
    pub fn derivative(&self) -> Polynomial {
        let coefficients: Vec<f64> = self
            .coefficients
            .iter()
            .enumerate()
            .skip(1)
            .map(|(power, c)| power as f64 * c)
            .collect();
        Polynomial::from_finite(if coefficients.is_empty() {
            vec![0.0]
        } else {
            coefficients
        })
    }

    /// x·p(x).
    pub fn times_x(&self) -> Polynomial {
        Polynomial::from_finite(
            std::iter::once(0.0)
                .chain(self.coefficients.iter().copied())
                .collect(),
        )
    }

    /// Bounds (lowest, highest) that hold the polynomial's values for every
    /// x in [`lo`, `hi`] (0 ≤ lo ≤ hi): interval Horner on 64 equal pieces,
    /// widened for rounding. Rigorous, and close for smooth fits.
    pub fn bounds_on(&self, lo: f64, hi: f64) -> (f64, f64) {
        const PIECES: usize = 64;
        let scale: f64 = self
            .coefficients
            .iter()
            .rev()
            .fold(0.0, |acc, c| acc * hi.abs().max(1.0) + c.abs());
        let margin = 1e-12 * scale;
        let width = (hi - lo) / PIECES as f64;
        (0..PIECES)
            .map(|i| {
                let (a, b) = (lo + width * i as f64, lo + width * (i + 1) as f64);
                let b = if i + 1 == PIECES { hi } else { b };
                self.coefficients
                    .iter()
                    .rev()
                    .fold((0.0, 0.0), |(p, q): (f64, f64), &c| {
                        // [p, q]·[a, b] with 0 ≤ a ≤ b, then + c.
                        let products = [p * a, p * b, q * a, q * b];
                        let low = products.iter().copied().fold(f64::INFINITY, f64::min);
                        let high = products.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                        (low + c, high + c)
                    })
            })
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(low, high), (p, q)| {
                (low.min(p - margin), high.max(q + margin))
            })
    }
}

impl TryFrom<Vec<f64>> for Polynomial {
    type Error = Error;

    fn try_from(coefficients: Vec<f64>) -> Result<Self> {
        Polynomial::new("polynomial", coefficients)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds_hold_every_value_and_are_close() {
        let p = Polynomial::new("p", vec![0.361, 0.00999, -0.00019]).unwrap();
        let (low, high) = p.bounds_on(0.0, 30.0);
        let values: Vec<f64> = (0..=3000).map(|i| p.eval(0.01 * i as f64)).collect();
        let min = values.iter().copied().fold(f64::INFINITY, f64::min);
        let max = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        assert!(
            low <= min && max <= high,
            "[{low}, {high}] misses [{min}, {max}]"
        );
        assert!(
            min - low < 0.01 * min && high - max < 0.01 * max,
            "[{low}, {high}] for [{min}, {max}]"
        );
        let constant = Polynomial::new("c", vec![2.5]).unwrap();
        let (low, high) = constant.bounds_on(0.0, 10.0);
        assert!(low <= 2.5 && 2.5 <= high && high - low < 1e-9);
    }

    #[test]
    fn derivative_and_times_x_are_the_calculus_ones() {
        let p = Polynomial::new("p", vec![1.0, -2.0, 0.5, 4.0]).unwrap();
        assert_eq!(p.derivative().coefficients(), &[-2.0, 1.0, 12.0]);
        assert_eq!(
            p.derivative().derivative().derivative().coefficients(),
            &[24.0]
        );
        assert_eq!(p.times_x().coefficients(), &[0.0, 1.0, -2.0, 0.5, 4.0]);
        let constant = Polynomial::new("c", vec![7.0]).unwrap();
        assert_eq!(constant.derivative().coefficients(), &[0.0]);
        assert_eq!(constant.derivative().derivative().eval(3.0), 0.0);
    }

    #[test]
    fn evaluates_constant_term_first() {
        let p = Polynomial::new("p", vec![1.0, -2.0, 0.5]).unwrap();
        assert_eq!(p.eval(0.0), 1.0);
        assert!((p.eval(2.0) - (1.0 - 4.0 + 2.0)).abs() < 1e-12);
        assert!((p.eval(-3.0) - (1.0 + 6.0 + 4.5)).abs() < 1e-12);
        assert_eq!(p.coefficients(), &[1.0, -2.0, 0.5]);
    }

    #[test]
    fn a_constant_is_a_polynomial() {
        let p = Polynomial::new("p", vec![7.0]).unwrap();
        assert_eq!(p.eval(123.0), 7.0);
    }

    #[test]
    fn empty_or_non_finite_coefficients_are_errors() {
        let empty = Polynomial::new("motor.e", vec![]).unwrap_err().to_string();
        assert!(empty.starts_with("motor.e: "), "{empty}");
        let nan = Polynomial::new("motor.e", vec![1.0, f64::NAN]).unwrap_err();
        assert!(nan.to_string().contains("finite"), "{nan}");
    }

    #[test]
    fn deserialises_from_a_list() {
        #[derive(Deserialize)]
        struct Holder {
            p: Polynomial,
        }
        let h: Holder = toml::from_str("p = [0.5, 0.25]").unwrap();
        assert_eq!(h.p.eval(2.0), 1.0);
        assert!(toml::from_str::<Holder>("p = []").is_err());
    }
}
