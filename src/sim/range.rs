//! The battery-electric range test (MODEL.md §13): from the top of the
//! usable window, repeat the cycle until the battery can no longer deliver
//! the demand, counting the last step by its delivered share.

use crate::components::CycleForces;
use crate::powertrain::{Pass, Powertrain, Stop};

/// Range from `pass`'s start repeating the cycle until the battery is
/// exhausted, m; infinite when a pass does not lower the SOC. Gives up
/// after `max_passes`.
pub fn range_m(pt: &impl Powertrain, forces: &CycleForces, pass: &Pass, max_passes: usize) -> f64 {
    let mut pass = Pass {
        stop: Stop::BatteryExhausted,
        ..*pass
    };
    let mut distance_m = 0.0;
    for _ in 0..max_passes {
        let t = pt.run_pass(forces, &pass, |_| {});
        distance_m += t.distance_m;
        if t.stopped {
            return distance_m;
        }
        if t.soc_end >= pass.soc_start {
            // A pass that does not deplete the pack (downhill, or regen
            // exceeding use) can be repeated without end.
            return f64::INFINITY;
        }
        pass.soc_start = t.soc_end;
    }
    distance_m
}
