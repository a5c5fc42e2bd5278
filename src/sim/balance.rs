//! SOC balancing of the charge-sustaining run (docs/model.md §14).
//!
//! A CS run with the knob at x (ECMS: the base equivalence factor; a
//! rule-based strategy: how far below the target the run starts) ends with
//! net chemical energy c(x), which falls as x grows: about affinely, but
//! step-wise at fine scale (each engine start or gear choice that flips
//! moves it). The fuel energy against c is smooth — each run lies on the
//! strategy's fuel–charge curve, whose slope is −s for ECMS — so the
//! balanced fuel is interpolated in c between runs near c = 0, and the runs
//! only need to come near:
//!
//! 1. a run at the knob's start value, taken as it is when its net chemical
//!    energy is within [`EXACT_BALANCE`] of its fuel energy;
//! 2. a step of c/k, k the chemical energy a unit of the knob retains
//!    ([`HybridSetup::knob_chemical_j`]), within [`FIRST_STEP`] knob steps;
//! 3. until two runs bracket c = 0, secant steps through the two runs
//!    nearest to it, on from the run farthest along, at most
//!    [`STEP_GROWTH`] times the last step (that much when the secant points
//!    back);
//! 4. within the bracket, Anderson–Björck regula falsi (its first step the
//!    secant of the two nearest runs when that falls inside).
//!
//! It stops when the fuel interpolated between the nearest runs on either
//! side of c = 0 — or extrapolated from the two nearest by at most
//! [`MAX_EXTRAPOLATION`] of their spacing — has an estimated error within
//! [`FUEL_TOLERANCE`] of the fuel. A straight line through two runs misses
//! the curve at c = 0 by ½·κ·ρ₁·ρ₂ of the fuel, ρ = c/fuel of the two runs
//! and κ the curvature of fuel over c in units of fuel. For ECMS, whose
//! fuel slope over c is −s̄ (s̄ a run's mean equivalence factor), the line
//! is corrected by that term with κ = |Δs̄/Δρ| between the two, and its
//! error is estimated as [`CURVATURE_UNCERTAINTY`] of the term with
//! κ = |Δx/Δρ| (s̄ moves less than s₀: that κ is the larger). For other
//! knobs κ is taken as 1, not corrected for, and the whole term is the
//! error. After [`MAX_CS_RUNS`] runs the bracket is interpolated, or without
//! one the closest run's leftover chemical energy is charged to fuel at the
//! base factor (flagged [`Balance::Unbalanced`]).

use super::hybrid::{Balance, CsRun};
use crate::powertrain::{CsKnob, CycleTotals, HybridSetup};

/// Runs the balancing may take.
pub const MAX_CS_RUNS: usize = 10;
/// A first run whose net chemical energy is below this share of its fuel
/// energy is taken as it is.
pub const EXACT_BALANCE: f64 = 1e-4;
/// Estimated error of the balanced fuel accepted, share of the fuel (the
/// method it replaced interpolated between runs within 1 % each, i.e. to
/// about ½·κ·10⁻⁴; at 10⁻⁴ the two agree within 0.035 % on random designs,
/// at 3·10⁻⁴ within 0.045 %, for a tenth fewer runs).
pub const FUEL_TOLERANCE: f64 = 1e-4;
/// Share of the ECMS curvature term (κ from the knob) taken as the error
/// of the corrected fuel: on random designs the correction then leaves
/// the balanced fuel a third closer to a dense scan's than the line did,
/// in a twentieth fewer runs.
pub const CURVATURE_UNCERTAINTY: f64 = 0.5;
/// Most the balanced fuel is extrapolated beyond the nearer of two runs on
/// the same side, as a share of their spacing in net chemical energy.
pub const MAX_EXTRAPOLATION: f64 = 0.25;
/// Smallest and largest first step, knob steps ([`HybridSetup::knob_step`]).
pub const FIRST_STEP: (f64, f64) = (1.0 / 16.0, 16.0);
/// Most a step beyond the runs grows over the last step.
pub const STEP_GROWTH: f64 = 2.0;

/// One CS run at knob value `knob`.
#[derive(Debug, Clone, Copy)]
struct Run {
    knob: f64,
    totals: CycleTotals,
}

impl Run {
    fn chemical_j(&self) -> f64 {
        self.totals.chemical_j
    }

    /// Net chemical energy over fuel energy (0 when balanced exactly, ±∞
    /// without fuel).
    fn share(&self) -> f64 {
        let c = self.totals.chemical_j;
        if c == 0.0 {
            0.0
        } else {
            c / self.totals.fuel_j
        }
    }
}

/// The knob interval known to hold c = 0: its positive and negative ends
/// (knob, c scaled by Anderson–Björck) and which end the last run replaced.
#[derive(Debug, Clone, Copy)]
struct Bracket {
    positive: (f64, f64),
    negative: (f64, f64),
    last_positive: Option<bool>,
}

impl Bracket {
    /// Regula falsi on the (scaled) ends.
    fn false_position(&self) -> f64 {
        let ((xp, cp), (xn, cn)) = (self.positive, self.negative);
        xp - cp * (xn - xp) / (cn - cp)
    }

    /// Whether `knob` lies strictly inside.
    fn holds(&self, knob: f64) -> bool {
        let (a, b) = (self.positive.0, self.negative.0);
        (knob - a) * (knob - b) < 0.0
    }

    /// Takes in `run` (inside): it replaces the end of its sign; when that
    /// end was replaced last time too, the other end's c is scaled down.
    fn update(&mut self, run: &Run) {
        if !self.holds(run.knob) {
            return;
        }
        let c = run.chemical_j();
        let positive = c > 0.0;
        let (replaced, kept) = if positive {
            (&mut self.positive, &mut self.negative)
        } else {
            (&mut self.negative, &mut self.positive)
        };
        if self.last_positive == Some(positive) {
            let m = 1.0 - c / replaced.1;
            kept.1 *= if m > 0.0 { m } else { 0.5 };
        }
        *replaced = (run.knob, c);
        self.last_positive = Some(positive);
    }
}

/// The runs of one balancing.
struct Balancing<'a> {
    setup: &'a HybridSetup,
    runs: Vec<Run>,
    bracket: Option<Bracket>,
}

impl Balancing<'_> {
    /// The run with the smallest positive share and the one with the
    /// smallest non-positive share in magnitude.
    fn sides(&self) -> (Option<Run>, Option<Run>) {
        let closest = |keep: fn(&Run) -> bool| {
            self.runs
                .iter()
                .filter(|r| keep(r))
                .min_by(|a, b| a.share().abs().total_cmp(&b.share().abs()))
                .copied()
        };
        (
            closest(|r| r.chemical_j() > 0.0),
            closest(|r| r.chemical_j() <= 0.0),
        )
    }

    /// The run nearest to c = 0 and the nearest with another c.
    fn nearest(&self) -> (Run, Option<Run>) {
        let by_share = |a: &&Run, b: &&Run| a.share().abs().total_cmp(&b.share().abs());
        let a = *self.runs.iter().min_by(by_share).expect("a first run");
        let b = self
            .runs
            .iter()
            .filter(|r| r.chemical_j() != a.chemical_j())
            .min_by(by_share)
            .copied();
        (a, b)
    }

    /// The fuel at c = 0 from `u` and `v`, as a share of the line through
    /// them, and the estimated error of that fuel, share of the fuel.
    fn curvature(&self, u: &Run, v: &Run) -> (f64, f64) {
        let (su, sv) = (u.share(), v.share());
        let term = |factor_change: f64| 0.5 * (factor_change / (su - sv)).abs() * su * sv;
        match self.setup.knob {
            CsKnob::EquivalenceFactor => {
                let knob_term = term(u.knob - v.knob);
                let mean_factors = u
                    .totals
                    .mean_equivalence_factor()
                    .zip(v.totals.mean_equivalence_factor());
                let correction = mean_factors.map_or(knob_term, |(a, b)| term(a - b));
                (1.0 + correction, CURVATURE_UNCERTAINTY * knob_term.abs())
            }
            CsKnob::StartBelowTarget => (1.0, 0.5 * (su * sv).abs()),
        }
    }

    /// Estimated error of the fuel interpolated between `u` and `v`,
    /// share of the fuel.
    fn error(&self, u: &Run, v: &Run) -> f64 {
        self.curvature(u, v).1
    }

    /// The fuel interpolated to c = 0 between `u` and `v`.
    fn interpolated(&self, u: &Run, v: &Run) -> CsRun {
        let w = u.chemical_j() / (u.chemical_j() - v.chemical_j());
        let line_j = u.totals.fuel_j + w * (v.totals.fuel_j - u.totals.fuel_j);
        CsRun {
            fuel_j: line_j * self.curvature(u, v).0,
            distance_m: u.totals.distance_m,
            balance: Balance::Interpolated,
            residual_chemical_j: 0.0,
            runs: self.runs.len(),
            first: self.runs[0].totals,
        }
    }

    /// The balanced result, once the runs pin it.
    fn result(&self) -> Option<CsRun> {
        if let (Some(p), Some(n)) = self.sides() {
            if self.error(&p, &n) <= FUEL_TOLERANCE {
                return Some(self.interpolated(&p, &n));
            }
        }
        let (a, b) = self.nearest();
        let b = b?;
        let w = a.chemical_j() / (a.chemical_j() - b.chemical_j());
        (w.abs() <= MAX_EXTRAPOLATION && self.error(&a, &b) <= FUEL_TOLERANCE)
            .then(|| self.interpolated(&a, &b))
    }

    /// The result when the runs are used up.
    fn exhausted(&self, fuel_per_chemical: f64) -> CsRun {
        if let (Some(p), Some(n)) = self.sides() {
            return self.interpolated(&p, &n);
        }
        let (a, _) = self.nearest();
        CsRun {
            fuel_j: a.totals.fuel_j + fuel_per_chemical * a.chemical_j(),
            distance_m: a.totals.distance_m,
            balance: Balance::Unbalanced,
            residual_chemical_j: a.chemical_j(),
            runs: self.runs.len(),
            first: self.runs[0].totals,
        }
    }

    /// The knob of the second run.
    fn first_step(&self) -> f64 {
        let first = &self.runs[0];
        let step = self.setup.knob_step;
        let size = (first.chemical_j() / self.setup.knob_chemical_j).abs();
        let size = if size.is_nan() {
            FIRST_STEP.0 * step
        } else {
            size.clamp(FIRST_STEP.0 * step, FIRST_STEP.1 * step)
        };
        first.knob + first.chemical_j().signum() * size
    }

    /// The knob of the next run.
    fn next_knob(&mut self) -> f64 {
        let (a, b) = self.nearest();
        let secant = b.map_or(f64::NAN, |b| {
            a.knob - a.chemical_j() * (b.knob - a.knob) / (b.chemical_j() - a.chemical_j())
        });
        let last = self.runs[self.runs.len() - 1];
        match (self.sides(), &mut self.bracket) {
            ((Some(p), Some(n)), None) => {
                let bracket = Bracket {
                    positive: (p.knob, p.chemical_j()),
                    negative: (n.knob, n.chemical_j()),
                    last_positive: None,
                };
                self.bracket = Some(bracket);
                let guess = if bracket.holds(secant) {
                    secant
                } else {
                    bracket.false_position()
                };
                self.inside(&bracket, guess)
            }
            (_, Some(bracket)) => {
                bracket.update(&last);
                let bracket = *bracket;
                self.inside(&bracket, bracket.false_position())
            }
            _ => self.beyond(&a, secant),
        }
    }

    /// `guess` when strictly inside `bracket` and not run yet, else its middle.
    fn inside(&self, bracket: &Bracket, guess: f64) -> f64 {
        if bracket.holds(guess) && self.runs.iter().all(|r| r.knob != guess) {
            guess
        } else {
            0.5 * (bracket.positive.0 + bracket.negative.0)
        }
    }

    /// Before a bracket: on from the run farthest along the way c falls
    /// towards 0 (the knob grows where c > 0), by the secant step through
    /// the two nearest runs or else by [`STEP_GROWTH`] times the last step.
    fn beyond(&self, nearest: &Run, secant: f64) -> f64 {
        let way = nearest.chemical_j().signum();
        let n = self.runs.len();
        let last_step = (self.runs[n - 1].knob - self.runs[n - 2].knob)
            .abs()
            .max(FIRST_STEP.0 * self.setup.knob_step);
        let farthest = self
            .runs
            .iter()
            .map(|r| r.knob * way)
            .fold(f64::NEG_INFINITY, f64::max)
            * way;
        let ahead = (secant - farthest) * way;
        let step = if ahead > 0.0 && ahead.is_finite() {
            ahead.min(STEP_GROWTH * last_step)
        } else {
            STEP_GROWTH * last_step
        };
        farthest + way * step
    }
}

/// Balances the CS result over the knob of `setup` (see the module doc):
/// `run_at` runs the cycle at a knob value; leftover chemical energy of an
/// unbalanced result is charged to fuel at `fuel_per_chemical`.
pub fn balance(
    mut run_at: impl FnMut(f64) -> CycleTotals,
    setup: &HybridSetup,
    fuel_per_chemical: f64,
) -> CsRun {
    let x0 = setup.knob_start();
    let first = run_at(x0);
    if first.chemical_j.abs() <= EXACT_BALANCE * first.fuel_j {
        return CsRun {
            fuel_j: first.fuel_j,
            distance_m: first.distance_m,
            balance: Balance::Within,
            residual_chemical_j: first.chemical_j,
            runs: 1,
            first,
        };
    }
    let mut balancing = Balancing {
        setup,
        runs: Vec::with_capacity(MAX_CS_RUNS),
        bracket: None,
    };
    balancing.runs.push(Run {
        knob: x0,
        totals: first,
    });
    let mut knob = balancing.first_step();
    while balancing.runs.len() < MAX_CS_RUNS {
        balancing.runs.push(Run {
            knob,
            totals: run_at(knob),
        });
        if let Some(result) = balancing.result() {
            return result;
        }
        knob = balancing.next_knob();
    }
    balancing.exhausted(fuel_per_chemical)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An ECMS-like setup: knob s₀ from 2.5, step 0.625.
    fn setup(knob_chemical_j: f64) -> HybridSetup {
        HybridSetup {
            plug_in: true,
            cs_soc_target: 0.3,
            knob: CsKnob::EquivalenceFactor,
            base_factor: 2.5,
            knob_step: 0.625,
            knob_chemical_j,
        }
    }

    /// F₀ of [`on_curve`], J.
    const F0_J: f64 = 1e7;

    /// A run on the smooth fuel–charge curve F(c) = F₀ − s*·c + q·c²/F₀
    /// at net chemical energy `chemical_j`.
    fn on_curve(chemical_j: f64) -> CycleTotals {
        CycleTotals {
            chemical_j,
            fuel_j: F0_J - 2.8 * chemical_j + 1.5 * chemical_j * chemical_j / F0_J,
            distance_m: 10_000.0,
            ..CycleTotals::default()
        }
    }

    #[test]
    fn an_affine_knob_with_the_right_slope_balances_in_two_runs() {
        let run_at = |x: f64| on_curve(4e6 * (2.85 - x));
        let cs = balance(run_at, &setup(4e6), 2.5);
        assert_eq!((cs.balance, cs.runs), (Balance::Interpolated, 2));
        assert!((cs.fuel_j / 1e7 - 1.0).abs() < 1e-12, "{cs:?}");
    }

    #[test]
    fn the_line_between_two_runs_is_corrected_by_their_mean_factors() {
        // On the curve, −dF/dc = 2.8 − 3·c/F₀: a run's mean factor there.
        let run = |knob: f64, chemical_j: f64| Run {
            knob,
            totals: CycleTotals {
                equivalence_factor_s: 600.0 * (2.8 - 3.0 * chemical_j / F0_J),
                equivalence_time_s: 600.0,
                ..on_curve(chemical_j)
            },
        };
        let setup = setup(4e6);
        let balancing = Balancing {
            setup: &setup,
            runs: vec![run(2.7, 2e5), run(2.9, -1e5)],
            bracket: None,
        };
        let (u, v) = (&balancing.runs[0], &balancing.runs[1]);
        let w = u.chemical_j() / (u.chemical_j() - v.chemical_j());
        let line_j = u.totals.fuel_j + w * (v.totals.fuel_j - u.totals.fuel_j);
        let corrected_j = balancing.interpolated(u, v).fuel_j;
        // The line misses by ½·3·0.02·0.01 of F₀; the correction by far less.
        assert!((line_j / F0_J - 1.0 - 3e-4).abs() < 2e-5, "{line_j}");
        assert!((corrected_j / F0_J - 1.0).abs() < 2e-5, "{corrected_j}");
        // The error estimate: half the term with κ from the knob (0.2/0.03).
        let knob_term = 0.5 * (0.2 / (u.share() - v.share())).abs() * (u.share() * v.share()).abs();
        let error = balancing.error(u, v);
        assert!((error / (CURVATURE_UNCERTAINTY * knob_term) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn a_balanced_first_run_is_taken_as_it_is() {
        let cs = balance(
            |x: f64| on_curve(100.0 * (2.5 - x) + 50.0),
            &setup(4e6),
            2.5,
        );
        assert_eq!(
            (cs.balance, cs.runs, cs.residual_chemical_j),
            (Balance::Within, 1, 50.0)
        );
    }

    #[test]
    fn a_step_wise_knob_with_a_wrong_slope_hint_balances_within_the_tolerance() {
        // Plateaus 0.01 wide and a response 3 times weaker than the hint.
        for root in [2.2, 2.61, 2.853, 3.4] {
            let chemical_j = |x: f64| 1.5e6 * ((root - x) / 0.01).floor() * 0.01 + 2e4;
            let mut runs = 0;
            let cs = balance(
                |x: f64| {
                    runs += 1;
                    on_curve(chemical_j(x))
                },
                &setup(4.5e6),
                2.5,
            );
            assert_eq!(cs.runs, runs);
            assert_eq!(cs.balance, Balance::Interpolated, "root {root}: {cs:?}");
            assert!(cs.runs <= 6, "root {root}: {} runs", cs.runs);
            // κ estimated from the knob (|Δx/Δρ| ≈ 6.7) exceeds the curve's (3).
            let error = (cs.fuel_j / 1e7 - 1.0).abs();
            assert!(
                error > 0.0 && error <= FUEL_TOLERANCE,
                "root {root}: {cs:?}"
            );
        }
    }

    #[test]
    fn a_knob_that_cannot_balance_charges_the_closest_run_and_stops() {
        // The charge never falls below 1 % of the fuel, whatever the knob.
        let run_at = |x: f64| on_curve(1e5 + 1e6 * (-x).exp());
        let cs = balance(run_at, &setup(4e6), 2.5);
        assert_eq!((cs.balance, cs.runs), (Balance::Unbalanced, MAX_CS_RUNS));
        let closest = on_curve(cs.residual_chemical_j);
        assert_eq!(cs.fuel_j, closest.fuel_j + 2.5 * cs.residual_chemical_j);
    }
}
