//! Road-load coefficients A, B, C from a coast-down log.
//!
//! A vehicle coasting in neutral on the flat decelerates as
//! M·dv/dt = −Q(v), Q = A + B·v + C·v², with its inertial mass M. The fit
//! is a trajectory fit: it minimises Σ (v_model(t_k) − v_k)² over every
//! sample of every run, with A, B, C shared and each run's initial speed
//! free — so noise on the measured speeds is output noise only, not the
//! errors-in-variables bias of fitting finite-difference decelerations. The
//! model and its sensitivities to the unknowns are integrated together
//! (classical Runge–Kutta, substeps of at most [`MAX_SUBSTEP_S`]); the
//! minimisation is Gauss–Newton from the linear least-squares fit of the
//! finite-difference forces M·Δv/Δt ≈ Q(v̄), with step halving and at most
//! [`MAX_ITERATIONS`] steps. Residuals are speeds, m/s.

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
#[non_exhaustive]
pub struct CoastdownFit {
    /// A, N.
    pub a_n: f64,
    /// B, N per m/s.
    pub b_n_per_mps: f64,
    /// C, N per (m/s)².
    pub c_n_per_mps2: f64,
    /// Gauss–Newton steps taken.
    pub iterations: usize,
    /// Samples fitted.
    pub samples: usize,
    /// RMS speed residual over every sample, m/s.
    pub rms_residual_mps: f64,
    /// Largest speed residual, m/s.
    pub max_residual_mps: f64,
    /// Residuals per run, in the log's order.
    pub runs: Vec<RunResiduals>,
}

/// Speed residuals of one run.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[non_exhaustive]
pub struct RunResiduals {
    /// Samples in the run.
    pub samples: usize,
    /// Speed range, m/s.
    pub speed_range_mps: (f64, f64),
    /// Fitted initial speed, m/s.
    pub initial_speed_mps: f64,
    /// RMS speed residual, m/s.
    pub rms_residual_mps: f64,
    /// Largest speed residual, m/s.
    pub max_residual_mps: f64,
}

/// Most Gauss–Newton steps.
pub const MAX_ITERATIONS: usize = 50;
/// Most halvings of one Gauss–Newton step.
const MAX_HALVINGS: usize = 40;
/// Longest integration substep, s.
pub const MAX_SUBSTEP_S: f64 = 0.05;
/// Most substeps between two samples.
const MAX_SUBSTEPS: usize = 100_000;

/// The road load Q(v) of `theta` = (A, B, C), N.
fn road_load(theta: &[f64; 3], v: f64) -> f64 {
    theta[0] + theta[1] * v + theta[2] * v * v
}

/// Speed and its sensitivities to A, B, C and the initial speed.
type State = [f64; 5];

/// d/dt of a [`State`].
fn derivative(theta: &[f64; 3], mass_kg: f64, y: &State) -> State {
    let v = y[0];
    let slope = theta[1] + 2.0 * theta[2] * v;
    let k = -1.0 / mass_kg;
    [
        k * road_load(theta, v),
        k * (1.0 + slope * y[1]),
        k * (v + slope * y[2]),
        k * (v * v + slope * y[3]),
        k * slope * y[4],
    ]
}

/// One classical Runge–Kutta step of `h` seconds.
fn rk4(theta: &[f64; 3], mass_kg: f64, y: State, h: f64) -> State {
    let add = |a: &State, b: &State, f: f64| [0, 1, 2, 3, 4].map(|i| a[i] + f * b[i]);
    let k1 = derivative(theta, mass_kg, &y);
    let k2 = derivative(theta, mass_kg, &add(&y, &k1, 0.5 * h));
    let k3 = derivative(theta, mass_kg, &add(&y, &k2, 0.5 * h));
    let k4 = derivative(theta, mass_kg, &add(&y, &k3, h));
    [0, 1, 2, 3, 4].map(|i| y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
}

/// The model's state at each sample time of `run` from initial speed `v0`.
fn trajectory(theta: &[f64; 3], mass_kg: f64, run: &CoastdownRun, v0: f64) -> Vec<State> {
    let mut y = [v0, 0.0, 0.0, 0.0, 1.0];
    let mut states = Vec::with_capacity(run.time_s.len());
    states.push(y);
    for t in run.time_s.windows(2) {
        let dt = t[1] - t[0];
        let n = ((dt / MAX_SUBSTEP_S).ceil() as usize).clamp(1, MAX_SUBSTEPS);
        for _ in 0..n {
            y = rk4(theta, mass_kg, y, dt / n as f64);
        }
        states.push(y);
    }
    states
}

/// The unknowns: A, B, C, then each run's initial speed.
fn split(p: &[f64]) -> ([f64; 3], &[f64]) {
    ([p[0], p[1], p[2]], &p[3..])
}

/// Speed residuals (model − measured) of every sample, run by run.
fn residuals(runs: &[CoastdownRun], mass_kg: f64, p: &[f64]) -> Vec<Vec<f64>> {
    let (theta, v0) = split(p);
    runs.iter()
        .zip(v0)
        .map(|(run, &v0)| {
            trajectory(&theta, mass_kg, run, v0)
                .iter()
                .zip(&run.speed_mps)
                .map(|(y, v)| y[0] - v)
                .collect()
        })
        .collect()
}

fn cost(runs: &[CoastdownRun], mass_kg: f64, p: &[f64]) -> f64 {
    let r = residuals(runs, mass_kg, p);
    let sum: f64 = r.iter().flatten().map(|e| e * e).sum();
    if sum.is_finite() {
        sum
    } else {
        f64::INFINITY
    }
}

/// The linear fit of M·Δv/Δt ≈ A + B·v̄ + C·v̄² over every interval.
fn initial_guess(runs: &[CoastdownRun], mass_kg: f64) -> Result<[f64; 3]> {
    let intervals: Vec<(f64, f64)> = runs
        .iter()
        .flat_map(|run| {
            run.time_s
                .windows(2)
                .zip(run.speed_mps.windows(2))
                .map(|(t, v)| (0.5 * (v[0] + v[1]), mass_kg * (v[0] - v[1]) / (t[1] - t[0])))
        })
        .collect();
    let a = DMatrix::from_fn(intervals.len(), 3, |i, j| intervals[i].0.powi(j as i32));
    let b = DVector::from_iterator(intervals.len(), intervals.iter().map(|i| i.1));
    let x = least_squares(a, &b, "A, B and C")?;
    Ok([x[0], x[1], x[2]])
}

/// One Gauss–Newton step from `p`.
fn newton_step(runs: &[CoastdownRun], mass_kg: f64, p: &[f64]) -> Result<Vec<f64>> {
    let (theta, v0) = split(p);
    let unknowns = p.len();
    let mut rows: Vec<(Vec<f64>, f64)> = Vec::new();
    for (r, (run, &v0)) in runs.iter().zip(v0).enumerate() {
        for (y, v) in trajectory(&theta, mass_kg, run, v0)
            .iter()
            .zip(&run.speed_mps)
        {
            let mut row = vec![0.0; unknowns];
            row[..3].copy_from_slice(&y[1..4]);
            row[3 + r] = y[4];
            rows.push((row, v - y[0]));
        }
    }
    let a = DMatrix::from_fn(rows.len(), unknowns, |i, j| rows[i].0[j]);
    let b = DVector::from_iterator(rows.len(), rows.iter().map(|r| r.1));
    Ok(least_squares(a, &b, "A, B, C and the initial speeds")?
        .as_slice()
        .to_vec())
}

/// Fits A, B, C to `runs` of a vehicle of inertial mass `mass_kg`
/// (test mass × (1 + rotating-mass factor)).
pub fn fit_coastdown(runs: &[CoastdownRun], mass_kg: f64) -> Result<CoastdownFit> {
    crate::error::require_positive("mass_kg", mass_kg)?;
    let runs: Vec<CoastdownRun> = runs
        .iter()
        .filter(|r| r.time_s.len() >= 2)
        .cloned()
        .collect();
    let samples: usize = runs.iter().map(|r| r.time_s.len()).sum();
    if samples < 4 + runs.len() {
        return Err(Error::invalid(
            "fit",
            format!(
                "{samples} samples in {} runs cannot determine A, B, C and the runs' initial speeds",
                runs.len()
            ),
        ));
    }
    let theta = initial_guess(&runs, mass_kg)?;
    let mut p: Vec<f64> = theta
        .into_iter()
        .chain(runs.iter().map(|r| r.speed_mps[0]))
        .collect();
    let mut current = cost(&runs, mass_kg, &p);
    let mut iterations = 0;
    while iterations < MAX_ITERATIONS && current > 0.0 {
        let delta = newton_step(&runs, mass_kg, &p)?;
        let accepted = (0..MAX_HALVINGS).find_map(|k| {
            let step = 0.5f64.powi(k as i32);
            let candidate: Vec<f64> = p.iter().zip(&delta).map(|(x, d)| x + step * d).collect();
            let c = cost(&runs, mass_kg, &candidate);
            (c <= current).then_some((candidate, c))
        });
        let Some((candidate, new_cost)) = accepted else {
            break;
        };
        iterations += 1;
        let converged = new_cost >= current * (1.0 - 1e-12);
        (p, current) = (candidate, new_cost);
        if converged {
            break;
        }
    }
    Ok(result(&runs, mass_kg, &p, iterations))
}

fn result(runs: &[CoastdownRun], mass_kg: f64, p: &[f64], iterations: usize) -> CoastdownFit {
    let per_run = residuals(runs, mass_kg, p);
    let all: Vec<f64> = per_run.iter().flatten().copied().collect();
    let (theta, v0) = split(p);
    let runs = runs
        .iter()
        .zip(&per_run)
        .zip(v0)
        .map(|((run, r), &v0)| {
            let range = run
                .speed_mps
                .iter()
                .fold((f64::INFINITY, 0.0f64), |(lo, hi), &v| {
                    (lo.min(v), hi.max(v))
                });
            RunResiduals {
                samples: run.time_s.len(),
                speed_range_mps: range,
                initial_speed_mps: v0,
                rms_residual_mps: rms(r),
                max_residual_mps: max_abs(r),
            }
        })
        .collect();
    CoastdownFit {
        a_n: theta[0],
        b_n_per_mps: theta[1],
        c_n_per_mps2: theta[2],
        iterations,
        samples: all.len(),
        rms_residual_mps: rms(&all),
        max_residual_mps: max_abs(&all),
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
        assert!(fit.max_residual_mps < 1e-9, "{}", fit.max_residual_mps);
        assert_eq!(fit.runs.len(), 2);
        assert!(fit.iterations >= 1);
    }

    #[test]
    fn noisy_speeds_do_not_bias_the_fit() {
        let mut runs = [
            simulate_coastdown(TRUE, 1700.0, 33.0, 3.0, 1.0),
            simulate_coastdown(TRUE, 1700.0, 30.0, 3.0, 1.0),
        ];
        // A deterministic ±0.02 m/s pattern, uncorrelated with the speed.
        for (k, v) in runs
            .iter_mut()
            .flat_map(|r| r.speed_mps.iter_mut())
            .enumerate()
        {
            *v += 0.02 * ((k * 7919 % 13) as f64 / 6.0 - 1.0);
        }
        let fit = fit_coastdown(&runs, 1700.0).unwrap();
        assert!((fit.a_n / TRUE[0] - 1.0).abs() < 0.02, "{fit:?}");
        assert!((fit.c_n_per_mps2 / TRUE[2] - 1.0).abs() < 0.02, "{fit:?}");
        assert!(fit.rms_residual_mps < 0.02, "{fit:?}");
    }

    #[test]
    fn too_few_samples_are_an_error() {
        let run = CoastdownRun {
            time_s: vec![0.0, 1.0, 2.0, 3.0],
            speed_mps: vec![30.0, 29.7, 29.4, 29.1],
        };
        let err = fit_coastdown(&[run], 1500.0).unwrap_err().to_string();
        assert!(
            err.contains("4 samples in 1 runs cannot determine"),
            "{err}"
        );
    }
}
