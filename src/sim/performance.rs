//! Wide-open-throttle performance (docs/model.md §9): acceleration by explicit
//! Euler, top speed, gradeability and the sustained-grade check, on the same
//! component models as the cycle simulation.

use serde::Serialize;

use crate::components::RoadLoad;
use crate::powertrain::{Traction, TractionVisitor};
use crate::units::{MPS_PER_KPH, MPS_PER_MPH};
pub use crate::vehicle::PerformanceTest;

/// Performance results; times are `None` when the speed is never reached.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
#[non_exhaustive]
pub struct Performance {
    /// 0–60 mph, s.
    pub accel_0_60_mph_s: Option<f64>,
    /// 0–100 km/h, s.
    pub accel_0_100_kph_s: Option<f64>,
    /// 50–70 mph in the same run, s.
    pub passing_50_70_mph_s: Option<f64>,
    /// Top speed, km/h.
    pub top_speed_kph: f64,
    /// Largest grade held at the grade speed at test mass, % (`None`: the
    /// car cannot hold that speed even on the flat).
    pub gradeability_60mph_pct: Option<f64>,
    /// Largest grade held for the sustained duration at the grade speed at
    /// GVWR, % (`None`: not even the flat).
    pub sustained_grade_gvwr_pct: Option<f64>,
}

/// Runs every performance test at test mass `mass_kg`, on the powertrain's
/// full-load view ([`Traction::visit_full_load`]).
pub fn evaluate(
    traction: &impl Traction,
    road: &impl RoadLoad,
    mass_kg: f64,
    test: &PerformanceTest,
) -> Performance {
    traction.visit_full_load(Tests {
        road,
        mass_kg,
        test,
    })
}

/// The performance tests of a vehicle on `road` at `mass_kg`.
struct Tests<'a, R> {
    road: &'a R,
    mass_kg: f64,
    test: &'a PerformanceTest,
}

impl<R: RoadLoad> TractionVisitor for Tests<'_, R> {
    type Output = Performance;

    fn visit<T: Traction>(self, traction: &T) -> Performance {
        let Tests {
            road,
            mass_kg,
            test,
        } = self;
        let r_w = road.wheel_radius_m();
        let targets = [
            60.0 * MPS_PER_MPH,
            100.0 * MPS_PER_KPH,
            50.0 * MPS_PER_MPH,
            70.0 * MPS_PER_MPH,
        ];
        let times = acceleration_times(traction, road, mass_kg, test, targets);
        let v = test.gradeability_speed_mps;
        let sustained_v = test.grade_speed_mps;
        let sustained_n =
            traction.sustained_tractive_force_n(sustained_v, r_w, test.sustained_duration_s);
        let grade_n = traction.max_tractive_force_n(v, r_w);
        Performance {
            accel_0_60_mph_s: times[0],
            accel_0_100_kph_s: times[1],
            passing_50_70_mph_s: times[3].zip(times[2]).map(|(t70, t50)| t70 - t50),
            top_speed_kph: top_speed_mps(traction, road, mass_kg) / MPS_PER_KPH,
            gradeability_60mph_pct: grade_pct(road, mass_kg, v, grade_n),
            sustained_grade_gvwr_pct: grade_pct(road, road.gvwr_kg(), sustained_v, sustained_n),
        }
    }
}

/// The largest grade, %, that `force_n` holds at `speed_mps` and `mass_kg`;
/// `None` when it cannot hold that speed even on the flat (a speed the car
/// cannot reach has no gradeability).
fn grade_pct(road: &impl RoadLoad, mass_kg: f64, speed_mps: f64, force_n: f64) -> Option<f64> {
    let flat_n = road.moving_terms(speed_mps, 0.0, 1.0).force_n(mass_kg);
    (force_n >= flat_n).then(|| 100.0 * road.gradeability(mass_kg, speed_mps, force_n))
}

/// Times at which a full-load run from rest on the flat reaches each of
/// `targets_mps` (ascending order not required), interpolated in the step.
pub fn acceleration_times<const N: usize>(
    traction: &impl Traction,
    road: &impl RoadLoad,
    mass_kg: f64,
    test: &PerformanceTest,
    targets_mps: [f64; N],
) -> [Option<f64>; N] {
    let top = targets_mps.iter().copied().fold(0.0, f64::max);
    let mut times = [None; N];
    // The lowest target not yet reached: most steps reach none.
    let mut next = targets_mps.iter().copied().fold(f64::INFINITY, f64::min);
    acceleration_run(traction, road, mass_kg, test, top, |step| {
        if step.v_end_mps < next {
            return;
        }
        next = f64::INFINITY;
        for (slot, &target) in times.iter_mut().zip(&targets_mps) {
            if slot.is_none() && step.v_end_mps >= target {
                *slot = Some(
                    step.t_start_s
                        + step.dt_s * (target - step.v_start_mps)
                            / (step.v_end_mps - step.v_start_mps),
                );
            }
            if slot.is_none() {
                next = next.min(target);
            }
        }
    });
    times
}

/// One Euler step of a full-load run.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct WotStep {
    /// Time at the start of the step, s.
    pub t_start_s: f64,
    /// Step length, s.
    pub dt_s: f64,
    /// Speed at the start of the step, m/s.
    pub v_start_mps: f64,
    /// Speed at the end of the step, m/s.
    pub v_end_mps: f64,
}

/// The full-load run from rest on the flat (explicit Euler, docs/model.md §9)
/// until `until_mps`, the test's time limit or the end of acceleration,
/// handing every step to `observe`.
pub fn acceleration_run(
    traction: &impl Traction,
    road: &impl RoadLoad,
    mass_kg: f64,
    test: &PerformanceTest,
    until_mps: f64,
    mut observe: impl FnMut(WotStep),
) {
    let r_w = road.wheel_radius_m();
    let per_inertia_kg = 1.0 / (mass_kg * road.inertia_factor());
    let resistance_n = |v: f64| road.moving_terms(v, 0.0, 1.0).force_n(mass_kg);
    // The speed gained over a step from `v`: with the powertrain's envelope,
    // its forces come scaled by Δt/(m·(1 + δ)) already.
    let scale = test.dt_s * per_inertia_kg;
    match traction.full_load_envelope(r_w, scale) {
        Some(envelope) => euler_run(test, until_mps, &mut observe, |v| {
            envelope.force(v) - resistance_n(v) * scale
        }),
        None => euler_run(test, until_mps, &mut observe, |v| {
            (traction.max_tractive_force_n(v, r_w) - resistance_n(v)) * per_inertia_kg * test.dt_s
        }),
    }
}

/// Explicit Euler from rest with the speed gained per step `gain(v)`
/// (m/s) until `until_mps`, the test's time limit or a step that gains
/// nothing, handing every step to `observe`.
#[inline(always)]
fn euler_run(
    test: &PerformanceTest,
    until_mps: f64,
    observe: &mut impl FnMut(WotStep),
    gain: impl Fn(f64) -> f64,
) {
    let (mut t, mut v) = (0.0, 0.0);
    while v < until_mps && t < test.max_time_s {
        let gained = gain(v);
        if gained <= 0.0 {
            break;
        }
        let v_next = v + gained;
        observe(WotStep {
            t_start_s: t,
            dt_s: test.dt_s,
            v_start_mps: v,
            v_end_mps: v_next,
        });
        t += test.dt_s;
        v = v_next;
    }
}

/// Highest speed with tractive force ≥ road load on the flat, m/s (to 1e-6 m/s).
pub fn top_speed_mps(traction: &impl Traction, road: &impl RoadLoad, mass_kg: f64) -> f64 {
    /// Scan step below the speed limit, m/s (coarser only for limits beyond
    /// `MAX_SCAN_STEPS` of it, so the scan is bounded); the bracket found is
    /// then bisected. A stretch where the envelope beats the road load
    /// shorter than this below a higher stretch that does not would be
    /// missed: gear and machine-limit steps are wider.
    const SCAN_STEP_MPS: f64 = 0.25;
    const MAX_SCAN_STEPS: f64 = 20_000.0;
    /// Bisection steps: halving any double bracket to 1e-7 m/s takes fewer.
    const MAX_BISECTIONS: usize = 1100;
    let r_w = road.wheel_radius_m();
    let surplus = |v: f64| {
        traction.max_tractive_force_n(v, r_w) - road.moving_terms(v, 0.0, 1.0).force_n(mass_kg)
    };
    let limit = traction.speed_limit_mps(r_w);
    if !limit.is_finite() || surplus(limit) >= 0.0 {
        return limit;
    }
    let step = SCAN_STEP_MPS.max(limit / MAX_SCAN_STEPS);
    let mut high = limit;
    let mut low = limit - step;
    while low > 0.0 && surplus(low) < 0.0 {
        high = low;
        low -= step;
    }
    if low <= 0.0 {
        return 0.0;
    }
    for _ in 0..MAX_BISECTIONS {
        if high - low <= 1e-7 {
            break;
        }
        let mid = 0.5 * (low + high);
        if surplus(mid) >= 0.0 {
            low = mid;
        } else {
            high = mid;
        }
    }
    low
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::components::Glider;

    /// A constant-power machine capped at a constant force.
    struct ConstantPower {
        power_w: f64,
        force_n: f64,
        limit_mps: f64,
    }

    impl Traction for ConstantPower {
        fn max_tractive_force_n(&self, speed_mps: f64, _: f64) -> f64 {
            if speed_mps > self.limit_mps {
                0.0
            } else {
                self.force_n.min(self.power_w / speed_mps.max(1e-9))
            }
        }
        fn speed_limit_mps(&self, _: f64) -> f64 {
            self.limit_mps
        }
    }

    fn glider() -> Glider {
        crate::Vehicle::ecocar_glider().glider
    }

    #[test]
    fn top_speed_balances_power_and_drag() {
        let g = glider();
        let machine = ConstantPower {
            power_w: 50_000.0,
            force_n: 5000.0,
            limit_mps: 100.0,
        };
        let v = top_speed_mps(&machine, &g, 1500.0);
        let road = g.moving_terms(v, 0.0, 1.0).force_n(1500.0);
        assert!((road * v - 50_000.0).abs() < 0.1, "{}", road * v);
    }

    #[test]
    fn a_speed_limit_caps_top_speed() {
        let machine = ConstantPower {
            power_w: 500_000.0,
            force_n: 5000.0,
            limit_mps: 30.0,
        };
        assert_eq!(top_speed_mps(&machine, &glider(), 1500.0), 30.0);
    }

    #[test]
    fn constant_force_acceleration_matches_euler_by_hand() {
        let g = Glider {
            quadratic_n_per_mps2: 0.0,
            crr: 0.0,
            ..glider()
        };
        let machine = ConstantPower {
            power_w: f64::INFINITY,
            force_n: 3000.0,
            limit_mps: 100.0,
        };
        let test = PerformanceTest::default();
        let [t] = acceleration_times(&machine, &g, 1500.0, &test, [20.0]);
        assert!((t.unwrap() - 10.0).abs() < 1e-6, "{t:?}");
    }
}
