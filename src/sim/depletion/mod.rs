//! Depletion runs — the BEV range test (docs/model.md §13) and a plug-in
//! hybrid's charge-depleting run (§14) — repeat a cycle until the SOC
//! reaches a stop value: tens of passes that differ only in the SOC they
//! start from. With [`Depletion::Skip`] most of them follow from the battery
//! alone.
//!
//! A pass's battery demand, the terminal power P_k of every step, and its
//! fuel do not depend on the SOC while no battery limit is reached: the
//! motor ignores the bus voltage, and charge-depleting control takes the
//! electric point drawing the least power whatever the SOC, or where the
//! motor and pack cannot meet the demand the engine-assist point burning the
//! least fuel. Such a pass — starting and ending with the engine off, so
//! that the next starts as it did — is recorded once ([`PassRecorder`]); a
//! later pass from another SOC is then followed in [`BINS`] bins of about
//! equal SOC drop:
//!
//! * a step draws the chemical energy V_oc·I·Δt = P·c(κP)·Δt, κ = R/V_oc²,
//!   c(x) = 2/(1 + √(1 − 4x)) = 1 + Σ C_j·x^j (the Catalan numbers 1, 2, 5,
//!   14, 42, …); a bin's chemical energy is its terminal energy plus the
//!   first eight terms Σ_j C_j·κ^j·Σ Δt·P^(j+1) over its discharge and its
//!   charge steps (moments recorded once), κ at the bin's middle, plus a
//!   first-order term for where in the bin the loss falls; the terms left
//!   out are bounded from the next moment and the pass's peak powers;
//! * the SOC follows the open-circuit energy Q·∫V_oc dSOC, which the steps
//!   lower by their chemical energy less ½·(dV_oc/dSOC)·Q·Σ ΔSOC² (a step's
//!   voltage is the one at its start), inverted exactly on the pieces of SOC
//!   where the battery's state is linear ([`Battery::soc_breakpoints`]); a
//!   bin that may cross a breakpoint is followed in its recorded bins.
//!
//! A pass is skipped only when it stays clear of the stop SOC (by
//! [`CLEARANCE`] of a pass's drop beyond its bins' excursions), within the
//! window, every bin's peak powers stay [`HEADROOM`] inside the battery's
//! electrical limits and the terms the series leaves out are bounded by
//! [`SERIES_TAIL`] of its chemical energy. The first pass that does not is
//! followed as far as its bins do, and simulated on from the start of the
//! recorded bin where the model stops (with the pass's recorded sums and
//! engine state there); every pass after it is simulated, and they decide
//! the end. A model must reproduce the pass it was recorded from within
//! [`SELF_CHECK`] of its SOC drop.
//!
//! [`Battery::soc_breakpoints`]: crate::components::battery::Battery::soc_breakpoints

mod model;
mod record;

use std::ops::ControlFlow;

pub use model::{CLEARANCE, HEADROOM, SELF_CHECK, SERIES_TAIL};
pub use record::{PassRecorder, BINS, RECORDED_BINS};

use crate::components::CycleForces;
use crate::error::Result;
use crate::powertrain::{CycleTotals, Pass, PassRunner, PassesVisitor, Powertrain};
use crate::sim::range::pass_bound;
use crate::vehicle::Depletion;
use model::{PassModel, Prediction};

/// A pass already run with a recorder, to be taken as a depletion's first.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordedPass {
    /// Its totals.
    pub totals: CycleTotals,
    /// Its recording.
    pub recorder: PassRecorder,
}

/// How a depletion run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ending {
    /// The stop rule ended a pass, or the caller did.
    Stopped,
    /// A pass did not lower the SOC: it would repeat without end.
    NotDepleting,
    /// The pass bound was reached.
    Bounded,
}

/// What a depletion run did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Run {
    /// How it ended.
    pub ending: Ending,
    /// Passes taken.
    pub passes: usize,
    /// Of them, passes simulated, whole or from where the model stopped
    /// following them (a given first pass included).
    pub simulated: usize,
}

/// A depletion run of a powertrain over one cycle.
#[derive(Debug, Clone, Copy)]
pub struct Depleting<'a, P> {
    /// The powertrain.
    pub pt: &'a P,
    /// The cycle's forces.
    pub forces: &'a CycleForces,
    /// The first pass; its stop rule ends the run.
    pub pass: Pass,
    /// Where the stop rule ends the run, SOC.
    pub stop_soc: f64,
    /// Whether alike passes are skipped.
    pub method: Depletion,
}

impl<P: Powertrain> Depleting<'_, P> {
    /// Runs the passes, handing each pass's totals to `take` in order until
    /// it breaks, a pass stops or does not lower the SOC, or the passes reach
    /// [`pass_bound`] of the first. Passes are simulated, or with
    /// [`Depletion::Skip`] predicted where a recorded pass is alike: the
    /// engine off at its start and end, no battery-limited step, and `alike`
    /// of its totals. `first`, when given, is the first pass already run.
    /// The passes share what the powertrain computes once per cycle
    /// ([`Powertrain::visit_passes`]).
    pub fn run(
        self,
        first: Option<RecordedPass>,
        alike: impl Fn(&CycleTotals) -> bool,
        take: impl FnMut(&CycleTotals) -> ControlFlow<()>,
    ) -> Result<Run> {
        let (pt, forces) = (self.pt, self.forces);
        pt.visit_passes(
            forces,
            Passes {
                depleting: self,
                first,
                alike,
                take,
            },
        )
    }

    /// [`Depleting::run`] with `runner` for the passes (one over this
    /// run's cycle).
    pub fn run_with(
        self,
        runner: &mut impl PassRunner,
        mut first: Option<RecordedPass>,
        alike: impl Fn(&CycleTotals) -> bool,
        mut take: impl FnMut(&CycleTotals) -> ControlFlow<()>,
    ) -> Result<Run> {
        let Depleting {
            pt,
            forces,
            mut pass,
            stop_soc,
            method,
        } = self;
        let pack = match (method, pt.battery(), pt.storage()) {
            (Depletion::Skip, Some(battery), Some(storage)) => Some((battery, storage.window)),
            _ => None,
        };
        // Whether a model is still sought: once skipping ends, the passes to
        // the end are simulated.
        let mut seeking = pack.is_some();
        let mut model: Option<PassModel<'_>> = None;
        let mut bound = usize::MAX;
        let (mut done, mut simulated) = (0, 0);
        let ending = loop {
            if done >= bound {
                break Ending::Bounded;
            }
            let prediction = model
                .as_ref()
                .map_or(Prediction::Nothing, |m| m.predict(pass.soc_start));
            let t = match prediction {
                Prediction::Whole(t) => t,
                // The model followed the pass part-way: simulate the rest,
                // and every pass after it.
                Prediction::Until { first_step, totals } => {
                    simulated += 1;
                    (model, seeking) = (None, false);
                    let rest = Pass {
                        soc_start: totals.soc_end,
                        engine_on: totals.engine_on_at_end,
                        first_step,
                        ..pass
                    };
                    totals.then(&runner.run(&rest, |_| {}))
                }
                Prediction::Nothing => {
                    simulated += 1;
                    seeking &= model.take().is_none();
                    let (t, recorder) = match first.take() {
                        Some(given) => (given.totals, Some(given.recorder)),
                        None => simulate(runner, forces, &pass, seeking),
                    };
                    let usable = !t.stopped
                        && !pass.engine_on
                        && !t.engine_on_at_end
                        && t.battery_limited_steps == 0
                        && t.soc_end < pass.soc_start
                        && alike(&t);
                    if let (true, true, Some((battery, window)), Some(recorder)) =
                        (seeking, usable, pack, recorder)
                    {
                        let start = pass.soc_start;
                        model = PassModel::new(battery, window, stop_soc, recorder, start, t);
                    }
                    t
                }
            };
            done += 1;
            if take(&t).is_break() || t.stopped {
                break Ending::Stopped;
            }
            if t.soc_end >= pass.soc_start {
                break Ending::NotDepleting;
            }
            if done == 1 {
                let drop = pass.soc_start - t.soc_end;
                bound = pass_bound(pass.soc_start, stop_soc, drop, forces)?;
            }
            pass.soc_start = t.soc_end;
            pass.engine_on = t.engine_on_at_end;
        };
        Ok(Run {
            ending,
            passes: done,
            simulated,
        })
    }
}

/// The arguments of [`Depleting::run`], to run with the powertrain's
/// [`PassRunner`].
struct Passes<'a, P, A, K> {
    depleting: Depleting<'a, P>,
    first: Option<RecordedPass>,
    alike: A,
    take: K,
}

impl<P: Powertrain, A: Fn(&CycleTotals) -> bool, K: FnMut(&CycleTotals) -> ControlFlow<()>>
    PassesVisitor for Passes<'_, P, A, K>
{
    type Output = Result<Run>;

    fn visit<R: PassRunner>(self, runner: &mut R) -> Result<Run> {
        self.depleting
            .run_with(runner, self.first, self.alike, self.take)
    }
}

/// Simulates `pass` over `forces` with `runner`, recording it when `record`.
fn simulate(
    runner: &mut impl PassRunner,
    forces: &CycleForces,
    pass: &Pass,
    record: bool,
) -> (CycleTotals, Option<PassRecorder>) {
    if record {
        let mut recorder = PassRecorder::new(forces, pass.soc_start);
        let totals = runner.run(pass, |r| recorder.observe(r));
        (totals, Some(recorder))
    } else {
        (runner.run(pass, |_| {}), None)
    }
}
