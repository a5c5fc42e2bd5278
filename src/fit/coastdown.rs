//! Road-load coefficients A, B, C from a coast-down log (SAE J2263 style).
//!
//! A vehicle coasting in neutral on the flat decelerates as
//! M·dv/dt = −(A + B·v + C·v²) with its inertial mass M. Between two samples
//! of a run the model takes the time Δt = M·∫ dv/Q(v) over [v_k, v_{k−1}]
//! (Q = A + B·v + C·v²), so the fit minimises Σ (Δt_k − M·∫ dv/Q)² over
//! every interval of every run: exact for any sampling step, where finite
//! differences of speed would be biased by the curvature of v(t). The
//! integrals are 8-point Gauss–Legendre (exact to rounding over a step of a
//! coast-down); the minimisation is Gauss–Newton from the linear least-squares
//! fit of the finite-difference forces M·Δv/Δt ≈ Q(v̄), with step halving
//! and at most [`MAX_ITERATIONS`] steps.
//!
//! Residuals are reported as forces: the measured mean force of an interval
//! M·(v_{k−1} − v_k)/Δt_k minus the model's over the same speeds,
//! (v_{k−1} − v_k)/∫ dv/Q.

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use super::{least_squares, max_abs, rms};
use crate::error::{Error, Result};

/// One coast-down run: strictly increasing times, speeds.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CoastdownRun {
    /// Sample times, s.
    pub time_s: Vec<f64>,
    /// Speeds, m/s.
    pub speed_mps: Vec<f64>,
}

/// Fitted road-load coefficients and residuals.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CoastdownFit {
    /// A, N.
    pub a_n: f64,
    /// B, N per m/s.
    pub b_n_per_mps: f64,
    /// C, N per (m/s)².
    pub c_n_per_mps2: f64,
    /// Gauss–Newton steps taken.
    pub iterations: usize,
    /// Intervals fitted.
    pub intervals: usize,
    /// RMS force residual over every interval, N.
    pub rms_residual_n: f64,
    /// Largest force residual, N.
    pub max_residual_n: f64,
    /// Residuals per run, in the log's order.
    pub runs: Vec<RunResiduals>,
}

/// Force residuals of one run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunResiduals {
    /// Intervals in the run.
    pub intervals: usize,
    /// Speed range, m/s.
    pub speed_range_mps: (f64, f64),
    /// RMS force residual, N.
    pub rms_residual_n: f64,
    /// Largest force residual, N.
    pub max_residual_n: f64,
}

/// Most Gauss–Newton steps.
pub const MAX_ITERATIONS: usize = 50;
/// Most halvings of one Gauss–Newton step.
const MAX_HALVINGS: usize = 40;

/// Gauss–Legendre nodes and weights on [−1, 1], 8 points.
const GAUSS: [(f64, f64); 8] = [
    (-0.960_289_856_497_536_3, 0.101_228_536_290_376_3),
    (-0.796_666_477_413_626_7, 0.222_381_034_453_374_5),
    (-0.525_532_409_916_329_0, 0.313_706_645_877_887_3),
    (-0.183_434_642_495_649_8, 0.362_683_783_378_362_0),
    (0.183_434_642_495_649_8, 0.362_683_783_378_362_0),
    (0.525_532_409_916_329_0, 0.313_706_645_877_887_3),
    (0.796_666_477_413_626_7, 0.222_381_034_453_374_5),
    (0.960_289_856_497_536_3, 0.101_228_536_290_376_3),
];

/// One interval of a run.
#[derive(Debug, Clone, Copy)]
struct Interval {
    dt_s: f64,
    from_mps: f64,
    to_mps: f64,
}

impl Interval {
    /// ∫ f(v) dv from `to_mps` up to `from_mps` (positive when decelerating).
    fn integral(&self, mut f: impl FnMut(f64) -> f64) -> f64 {
        let (mid, half) = (
            0.5 * (self.from_mps + self.to_mps),
            0.5 * (self.from_mps - self.to_mps),
        );
        half * GAUSS
            .iter()
            .map(|(x, w)| w * f(mid + half * x))
            .sum::<f64>()
    }
}

/// The road load A + B·v + C·v² of `theta`.
fn road_load(theta: &[f64; 3], v: f64) -> f64 {
    theta[0] + theta[1] * v + theta[2] * v * v
}

fn intervals_of(runs: &[CoastdownRun]) -> Vec<Vec<Interval>> {
    runs.iter()
        .map(|run| {
            run.time_s
                .windows(2)
                .zip(run.speed_mps.windows(2))
                .map(|(t, v)| Interval {
                    dt_s: t[1] - t[0],
                    from_mps: v[0],
                    to_mps: v[1],
                })
                .collect()
        })
        .collect()
}

/// Σ (Δt − M·∫dv/Q)², or `None` where Q is not positive at a node.
fn cost(intervals: &[Interval], mass_kg: f64, theta: &[f64; 3]) -> Option<f64> {
    let mut sum = 0.0;
    for interval in intervals {
        let mut positive = true;
        let time = interval.integral(|v| {
            let q = road_load(theta, v);
            positive &= q > 0.0;
            1.0 / q
        });
        if !positive {
            return None;
        }
        sum += (interval.dt_s - mass_kg * time).powi(2);
    }
    Some(sum)
}

/// The linear fit of M·Δv/Δt ≈ A + B·v̄ + C·v̄².
fn initial_guess(intervals: &[Interval], mass_kg: f64) -> Result<[f64; 3]> {
    let a = DMatrix::from_fn(intervals.len(), 3, |i, j| {
        let v = 0.5 * (intervals[i].from_mps + intervals[i].to_mps);
        v.powi(j as i32)
    });
    let b = DVector::from_iterator(
        intervals.len(),
        intervals
            .iter()
            .map(|i| mass_kg * (i.from_mps - i.to_mps) / i.dt_s),
    );
    let x = least_squares(a, &b, "A, B and C")?;
    Ok([x[0], x[1], x[2]])
}

/// One Gauss–Newton step δ from `theta`.
fn newton_step(intervals: &[Interval], mass_kg: f64, theta: &[f64; 3]) -> Result<[f64; 3]> {
    let jacobian = DMatrix::from_fn(intervals.len(), 3, |i, j| {
        mass_kg * intervals[i].integral(|v| v.powi(j as i32) / road_load(theta, v).powi(2))
    });
    let residual = DVector::from_iterator(
        intervals.len(),
        intervals
            .iter()
            .map(|i| mass_kg * i.integral(|v| 1.0 / road_load(theta, v)) - i.dt_s),
    );
    let x = least_squares(jacobian, &residual, "A, B and C")?;
    Ok([x[0], x[1], x[2]])
}

/// Fits A, B, C to `runs` of a vehicle of inertial mass `mass_kg`
/// (test mass × (1 + rotating-mass factor)).
pub fn fit_coastdown(runs: &[CoastdownRun], mass_kg: f64) -> Result<CoastdownFit> {
    crate::error::require_positive("mass_kg", mass_kg)?;
    let per_run = intervals_of(runs);
    let all: Vec<Interval> = per_run.iter().flatten().copied().collect();
    if all.len() < 4 {
        return Err(Error::invalid(
            "fit",
            format!(
                "{} intervals cannot determine A, B and C (at least 4)",
                all.len()
            ),
        ));
    }
    let mut theta = initial_guess(&all, mass_kg)?;
    let mut current = cost(&all, mass_kg, &theta).ok_or_else(|| {
        Error::invalid(
            "fit",
            "the log does not decelerate like A + B·v + C·v² > 0 (check the speed unit and that \
             the vehicle coasts)",
        )
    })?;
    let mut iterations = 0;
    while iterations < MAX_ITERATIONS && current > 0.0 {
        let delta = newton_step(&all, mass_kg, &theta)?;
        let accepted = (0..MAX_HALVINGS).find_map(|k| {
            let step = 0.5f64.powi(k as i32);
            let candidate = [0, 1, 2].map(|i| theta[i] + step * delta[i]);
            cost(&all, mass_kg, &candidate)
                .filter(|c| *c <= current)
                .map(|c| (candidate, c))
        });
        let Some((candidate, new_cost)) = accepted else {
            break;
        };
        iterations += 1;
        let converged = new_cost >= current * (1.0 - 1e-12);
        (theta, current) = (candidate, new_cost);
        if converged {
            break;
        }
    }
    Ok(result(&per_run, mass_kg, theta, iterations))
}

/// The measured minus the model's mean force of an interval, N.
fn force_residual_n(interval: &Interval, mass_kg: f64, theta: &[f64; 3]) -> f64 {
    let dv = interval.from_mps - interval.to_mps;
    let measured = mass_kg * dv / interval.dt_s;
    let model = if dv.abs() > 1e-9 {
        dv / interval.integral(|v| 1.0 / road_load(theta, v))
    } else {
        road_load(theta, 0.5 * (interval.from_mps + interval.to_mps))
    };
    measured - model
}

fn result(
    per_run: &[Vec<Interval>],
    mass_kg: f64,
    theta: [f64; 3],
    iterations: usize,
) -> CoastdownFit {
    let residuals: Vec<Vec<f64>> = per_run
        .iter()
        .map(|run| {
            run.iter()
                .map(|i| force_residual_n(i, mass_kg, &theta))
                .collect()
        })
        .collect();
    let all: Vec<f64> = residuals.iter().flatten().copied().collect();
    let runs = per_run
        .iter()
        .zip(&residuals)
        .map(|(run, r)| {
            let speeds = run.iter().flat_map(|i| [i.from_mps, i.to_mps]);
            let range = speeds.fold((f64::INFINITY, 0.0f64), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            });
            RunResiduals {
                intervals: run.len(),
                speed_range_mps: if run.is_empty() { (0.0, 0.0) } else { range },
                rms_residual_n: rms(r),
                max_residual_n: max_abs(r),
            }
        })
        .collect();
    CoastdownFit {
        a_n: theta[0],
        b_n_per_mps: theta[1],
        c_n_per_mps2: theta[2],
        iterations,
        intervals: all.len(),
        rms_residual_n: rms(&all),
        max_residual_n: max_abs(&all),
        runs,
    }
}

/// A coast-down of a vehicle of inertial mass `mass_kg` with road load
/// (A, B, C) from `from_mps` down to `to_mps`, sampled every `dt_s`
/// (classical Runge–Kutta with 1000 substeps per sample): test data.
pub fn simulate_coastdown(
    [a, b, c]: [f64; 3],
    mass_kg: f64,
    from_mps: f64,
    to_mps: f64,
    dt_s: f64,
) -> CoastdownRun {
    const SUBSTEPS: usize = 1000;
    /// Bound on the samples of one run.
    const MAX_SAMPLES: usize = 100_000;
    let accel = |v: f64| -(a + b * v + c * v * v) / mass_kg;
    let h = dt_s / SUBSTEPS as f64;
    let mut run = CoastdownRun::default();
    let mut v = from_mps;
    for k in 0..MAX_SAMPLES {
        if v < to_mps {
            break;
        }
        run.time_s.push(k as f64 * dt_s);
        run.speed_mps.push(v);
        for _ in 0..SUBSTEPS {
            let k1 = accel(v);
            let k2 = accel(v + 0.5 * h * k1);
            let k3 = accel(v + 0.5 * h * k2);
            let k4 = accel(v + h * k3);
            v += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        }
    }
    run
}

#[cfg(test)]
mod tests {
    use super::*;

    const TRUE: [f64; 3] = [140.0, 2.5, 0.42];

    #[test]
    fn a_simulated_coastdown_gives_back_its_coefficients() {
        let runs = [
            simulate_coastdown(TRUE, 1650.0, 36.0, 4.0, 1.0),
            simulate_coastdown(TRUE, 1650.0, 25.0, 2.0, 0.5),
        ];
        let fit = fit_coastdown(&runs, 1650.0).unwrap();
        let got = [fit.a_n, fit.b_n_per_mps, fit.c_n_per_mps2];
        for (g, x) in got.iter().zip(TRUE) {
            assert!(((g - x) / x).abs() < 1e-8, "{got:?}");
        }
        assert!(fit.max_residual_n < 1e-6, "{}", fit.max_residual_n);
        assert_eq!(fit.runs.len(), 2);
        assert!(fit.iterations >= 1);
    }

    #[test]
    fn too_few_samples_are_an_error() {
        let run = CoastdownRun {
            time_s: vec![0.0, 1.0, 2.0],
            speed_mps: vec![30.0, 29.7, 29.4],
        };
        let err = fit_coastdown(&[run], 1500.0).unwrap_err().to_string();
        assert!(err.contains("2 intervals cannot determine"), "{err}");
    }
}
