//! The battery-electric range test (docs/model.md §13): from the top of the
//! usable window, repeat the cycle until the SOC reaches the bottom of the
//! window (interpolated within the last step) or the battery can no longer
//! deliver the demanded power (counted by its delivered share; motor-limit
//! trace misses do not end it).

use std::ops::ControlFlow;

use crate::components::CycleForces;
use crate::error::{Error, Result};
use crate::powertrain::{CycleTotals, Pass, Powertrain, Stop};
use crate::sim::depletion::{Depleting, Ending, RecordedPass};
use crate::vehicle::Depletion;

/// Most cycle steps a depletion (range or charge-depleting) run may take,
/// over all its passes: 2·10⁷ steps (at 1 Hz some 230 days of driving).
pub const MAX_DEPLETION_STEPS: f64 = 2.0e7;

/// The passes a depletion of `forces`' cycle from `soc_start` to
/// `soc_end_target` needs when the first pass lowered the SOC by
/// `first_drop`: twice the estimate (the drop per pass varies with SOC by far
/// less) plus two; an error naming the pack beyond [`MAX_DEPLETION_STEPS`].
pub fn pass_bound(
    soc_start: f64,
    soc_end_target: f64,
    first_drop: f64,
    forces: &CycleForces,
) -> Result<usize> {
    let passes = 2.0 * (soc_start - soc_end_target) / first_drop + 2.0;
    let steps = passes * forces.kinematics().steps().len() as f64;
    if steps > MAX_DEPLETION_STEPS {
        return Err(Error::invalid(
            "battery",
            format!(
                "the pack would take some {} passes of {} to deplete: too large for this vehicle",
                crate::error::short(passes.round()),
                forces.kinematics().name()
            ),
        ));
    }
    Ok(passes.ceil() as usize)
}

/// Range from `pass`'s start repeating the cycle until the SOC falls to
/// `soc_min` or the battery is exhausted, m; infinite when a pass does not
/// lower the SOC. `consumption`, when given, is the cycle's consumption pass
/// from the same start (the whole window, no stop) with its recording: it is
/// the range test's first pass when no step of it was battery-limited (the
/// limits then never bound, and the range pass's wider window changes
/// nothing). Passes are skipped as `method` says; their number is bounded by
/// [`pass_bound`].
pub fn range_m(
    pt: &impl Powertrain,
    forces: &CycleForces,
    pass: &Pass,
    soc_min: f64,
    method: Depletion,
    consumption: Option<RecordedPass>,
) -> Result<f64> {
    let pass = Pass {
        stop: Stop::Range { soc_min },
        ..*pass
    };
    let first = consumption.filter(|c| c.totals.battery_limited_steps == 0);
    let mut distance_m = 0.0;
    let take = |t: &CycleTotals| {
        distance_m += t.distance_m;
        ControlFlow::Continue(())
    };
    let run = Depleting {
        pt,
        forces,
        pass,
        stop_soc: soc_min,
        method,
    };
    let ending = run.run(first, |_| true, take)?.ending;
    // A pass that does not deplete the pack (downhill, or regeneration
    // exceeding use) can be repeated without end.
    Ok(match ending {
        Ending::NotDepleting => f64::INFINITY,
        Ending::Stopped | Ending::Bounded => distance_m,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cycle::StandardCycle;
    use crate::kinematics::{Kinematics, Scheme};
    use crate::vehicle::Vehicle;

    fn udds505() -> CycleForces {
        let cycle = StandardCycle::Udds505.cycle();
        let glider = Vehicle::ecocar_glider().glider;
        CycleForces::new(Kinematics::new(&cycle, Scheme::Midpoint).into(), &glider)
    }

    #[test]
    fn the_pass_bound_is_twice_the_estimate_plus_two() {
        // 0.85 of SOC at 0.05 a pass: 17 passes estimated.
        assert_eq!(pass_bound(0.95, 0.10, 0.05, &udds505()).unwrap(), 36);
    }

    #[test]
    fn a_pack_beyond_the_step_budget_is_an_error_naming_the_battery() {
        let forces = udds505();
        let steps = forces.kinematics().steps().len() as f64;
        // The largest first drop whose bound exceeds the budget, and one
        // just inside it.
        let beyond = 2.0 * 0.85 / (MAX_DEPLETION_STEPS / steps) * 0.99;
        let message = pass_bound(0.95, 0.10, beyond, &forces)
            .unwrap_err()
            .to_string();
        assert!(
            message.starts_with("battery: the pack would take some "),
            "{message}"
        );
        assert!(message.ends_with("passes of udds505 to deplete: too large for this vehicle"));
        assert!(pass_bound(0.95, 0.10, beyond * 1.1, &forces).is_ok());
    }
}
