//! The battery-electric range test (MODEL.md §13): from the top of the
//! usable window, repeat the cycle until the SOC reaches the bottom of the
//! window (interpolated within the last step) or the battery can no longer
//! deliver the demanded power (counted by its delivered share; motor-limit
//! trace misses do not end it).

use crate::components::CycleForces;
use crate::powertrain::{Pass, Powertrain, Stop};

/// Most passes a range test runs: beyond it, the range is reported as the
/// distance driven so far (a pack of over 10⁴ cycles' energy).
pub const MAX_RANGE_PASSES: usize = 100_000;

/// Range from `pass`'s start repeating the cycle until the SOC falls to
/// `soc_min` or the battery is exhausted, m; infinite when a pass does not
/// lower the SOC. The number of passes is bounded by twice the window over
/// the first pass's SOC drop (the drop per pass varies with SOC by far less)
/// and by [`MAX_RANGE_PASSES`].
pub fn range_m(pt: &impl Powertrain, forces: &CycleForces, pass: &Pass, soc_min: f64) -> f64 {
    let mut pass = Pass {
        stop: Stop::Range { soc_min },
        ..*pass
    };
    let mut distance_m = 0.0;
    let mut bound = MAX_RANGE_PASSES;
    let mut done = 0;
    while done < bound {
        let t = pt.run_pass(forces, &pass, |_| {});
        distance_m += t.distance_m;
        done += 1;
        if t.stopped {
            return distance_m;
        }
        let drop = pass.soc_start - t.soc_end;
        if drop <= 0.0 {
            // A pass that does not deplete the pack (downhill, or regen
            // exceeding use) can be repeated without end.
            return f64::INFINITY;
        }
        if done == 1 {
            let passes = 2.0 * (pass.soc_start - soc_min) / drop + 2.0;
            bound = bound.min(passes.ceil() as usize);
        }
        pass.soc_start = t.soc_end;
    }
    distance_m
}
