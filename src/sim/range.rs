//! The battery-electric range test (docs/model.md §13): from the top of the
//! usable window, repeat the cycle until the SOC reaches the bottom of the
//! window (interpolated within the last step) or the battery can no longer
//! deliver the demanded power (counted by its delivered share; motor-limit
//! trace misses do not end it).

use crate::components::CycleForces;
use crate::error::{Error, Result};
use crate::powertrain::{Pass, Powertrain, Stop};

/// Most cycle steps a depletion (range or charge-depleting) run may take,
/// over all its passes: 2·10⁷ steps (some 1.5 million km of 1 Hz driving).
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
/// lower the SOC. The number of passes is bounded by [`pass_bound`].
pub fn range_m(
    pt: &impl Powertrain,
    forces: &CycleForces,
    pass: &Pass,
    soc_min: f64,
) -> Result<f64> {
    let mut pass = Pass {
        stop: Stop::Range { soc_min },
        ..*pass
    };
    let mut distance_m = 0.0;
    let mut bound = usize::MAX;
    let mut done = 0;
    while done < bound {
        let t = pt.run_pass(forces, &pass, |_| {});
        distance_m += t.distance_m;
        done += 1;
        if t.stopped {
            return Ok(distance_m);
        }
        let drop = pass.soc_start - t.soc_end;
        if drop <= 0.0 {
            // A pass that does not deplete the pack (downhill, or regen
            // exceeding use) can be repeated without end.
            return Ok(f64::INFINITY);
        }
        if done == 1 {
            bound = pass_bound(pass.soc_start, soc_min, drop, forces)?;
        }
        pass.soc_start = t.soc_end;
    }
    Ok(distance_m)
}
