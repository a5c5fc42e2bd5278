//! Depletion runs with skipped passes (`[simulation] depletion = "skip"`,
//! docs/model.md §13) equal the all-passes runs (`"exact"`) within 1e-4
//! relative: on every shipped file with a pack and on random packs, and
//! they do skip passes.

use std::ops::ControlFlow;

use proptest::prelude::*;

use pevsize::components::CycleForces;
use pevsize::powertrain::{Control, Pass, Powertrain, Stop};
use pevsize::sim::depletion::{Depleting, Run};
use pevsize::vehicle::Depletion;
use pevsize::Vehicle;

use crate::common::{variant, vehicle};

/// Largest relative difference allowed between the two methods.
const TOLERANCE: f64 = 1e-4;

/// The numbers of `value` by their JSON path.
fn numbers(value: &serde_json::Value, path: String, out: &mut Vec<(String, f64)>) {
    match value {
        serde_json::Value::Number(n) => out.push((path, n.as_f64().unwrap())),
        serde_json::Value::Array(items) => {
            for (i, item) in items.iter().enumerate() {
                numbers(item, format!("{path}[{i}]"), out);
            }
        }
        serde_json::Value::Object(fields) => {
            for (key, item) in fields {
                numbers(item, format!("{path}.{key}"), out);
            }
        }
        _ => {}
    }
}

/// The per-cycle and weighted figures of `car` evaluated with `method`.
fn figures(car: &Vehicle, method: Depletion) -> Vec<(String, f64)> {
    let mut car = car.clone();
    car.simulation.depletion = method;
    let report = serde_json::to_value(pevsize::evaluate(&car).unwrap()).unwrap();
    let mut out = Vec::new();
    for part in ["cycles", "weighted"] {
        numbers(&report[part], part.to_string(), &mut out);
    }
    out
}

/// `None` when every figure of `car` with skipped passes is within
/// [`TOLERANCE`] of the all-passes one, else the first that is not.
fn first_difference(car: &Vehicle) -> Option<String> {
    let exact = figures(car, Depletion::Exact);
    let skip = figures(car, Depletion::Skip);
    assert_eq!(exact.len(), skip.len());
    exact.iter().zip(&skip).find_map(|((path, a), (other, b))| {
        assert_eq!(path, other);
        let off = (a - b).abs() > TOLERANCE * a.abs().max(b.abs()) + 1e-12;
        let off = off || a.is_finite() != b.is_finite();
        off.then(|| format!("{path}: exact {a}, skip {b}"))
    })
}

#[test]
fn skipped_passes_equal_all_passes_on_the_shipped_files() {
    for file in ["bev.toml", "bev_6to1.toml", "phev.toml", "hev.toml"] {
        let car = Vehicle::from_file(&vehicle(file)).unwrap();
        assert_eq!(first_difference(&car), None, "{file}");
    }
}

/// A pack whose last whole pass dips 1.7·10⁻⁵ below the window bottom
/// before regeneration lifts it again (its US06 city range): the model's
/// SOC there is off by about that much, so the pass must be simulated (it
/// was predicted whole, the range 0.21 % long).
#[test]
fn a_pass_that_only_just_dips_to_the_window_bottom_is_simulated() {
    let pack = Pack {
        series: 75,
        parallel: 7,
        soc_min: 0.07140294407890375,
        soc_max: 0.9497026723853215,
        accessory_w: 866.2651919962173,
    };
    assert_eq!(first_difference(&pack.on("bev_6to1.toml", 0.0)), None);
}

/// The range runs (BEV) or charge-depleting runs (PHEV) of `file` over
/// each of its cycles with `method`.
fn depletion_runs(file: &str, method: Depletion) -> Vec<Run> {
    let car = Vehicle::from_file(&vehicle(file)).unwrap();
    let pt = car.powertrain.as_ref().unwrap();
    let storage = pt.storage().unwrap();
    let (stop, stop_soc, control) = match pt.hybrid() {
        Some(h) => (
            Stop::AtSoc(h.cs_soc_target),
            h.cs_soc_target,
            Control::ChargeDepleting,
        ),
        None => {
            let soc_min = storage.window.min;
            (Stop::Range { soc_min }, soc_min, Control::Default)
        }
    };
    let pass = Pass {
        stop,
        ..car.pass(storage.window.max, control)
    };
    let sim = &car.simulation;
    let cycles = car.procedure.prepare(sim.scheme, sim.dt_s).unwrap();
    cycles
        .iter()
        .map(|c| {
            let forces = CycleForces::new(c.kinematics.clone(), &car.glider);
            let run = Depleting {
                pt,
                forces: &forces,
                pass,
                stop_soc,
                method,
            };
            run.run(None, |_| true, |_| ControlFlow::Continue(()))
                .unwrap()
        })
        .collect()
}

/// The shipped BEV's range runs simulate only their first and last passes,
/// and so do the PHEV's charge-depleting runs, the US06 ones (which blend
/// in the engine, starting it twice a pass) included.
#[test]
fn the_shipped_depletion_runs_simulate_only_their_first_and_last_passes() {
    for file in ["bev_6to1.toml", "phev.toml"] {
        let skip = depletion_runs(file, Depletion::Skip);
        let exact = depletion_runs(file, Depletion::Exact);
        for (s, e) in skip.iter().zip(&exact) {
            assert_eq!((s.ending, s.passes), (e.ending, e.passes), "{file}");
            assert_eq!(e.simulated, e.passes, "{file}: exact simulates every pass");
            assert!(s.passes >= 4 && s.simulated == 2, "{file}: {skip:?}");
        }
    }
}

/// A random pack: series and parallel cell counts, SOC window and
/// accessory load (W).
#[derive(Debug, Clone, Copy)]
struct Pack {
    series: u32,
    parallel: u32,
    soc_min: f64,
    soc_max: f64,
    accessory_w: f64,
}

impl Pack {
    /// The overrides of `base` with this pack, its window top lowered by
    /// `lower` (SOC).
    fn on(&self, base: &str, lower: f64) -> Vehicle {
        let Pack {
            series,
            parallel,
            soc_min,
            soc_max,
            accessory_w,
        } = *self;
        let top = soc_max - lower;
        variant(
            base,
            &format!(
                "[battery]\nseries = {series}\nparallel = {parallel}\nmodules = 1\n\
                 soc_min = {soc_min}\nsoc_max = {top}\n\
                 [electrical]\naccessory_w = {accessory_w}\n"
            ),
        )
    }
}

/// Random packs: the window bottom in `soc_min`, its top in 0.8..0.98, the
/// accessory load below `accessory_max_w` (W).
fn random_pack(
    series: std::ops::Range<u32>,
    parallel: std::ops::Range<u32>,
    soc_min: std::ops::Range<f64>,
    accessory_max_w: f64,
) -> impl Strategy<Value = Pack> {
    (
        series,
        parallel,
        soc_min,
        0.8f64..0.98,
        0.0..accessory_max_w,
    )
        .prop_map(|(series, parallel, soc_min, soc_max, accessory_w)| Pack {
            series,
            parallel,
            soc_min,
            soc_max,
            accessory_w,
        })
}

/// A change of the starting SOC above the skipped passes' SOC error (which
/// reaches about 10⁻⁶ after a few passes near a LiFePO4 pack's knee).
const NUDGE_SOC: f64 = 1e-5;

/// Whether the all-passes figures of `pack` on `base` stay within
/// [`TOLERANCE`] when its window top is lowered or raised by [`NUDGE_SOC`].
/// They do not where the last pass's SOC only just reaches the window
/// bottom at a dip that regeneration lifts again: the range then moves by
/// part of a pass when the SOC there moves by less than the skipped passes'
/// error, and no method but the all-passes run itself agrees with it.
fn conditioned(base: &str, pack: &Pack) -> bool {
    let a = figures(&pack.on(base, 0.0), Depletion::Exact);
    [NUDGE_SOC, -NUDGE_SOC].iter().all(|&nudge| {
        let b = figures(&pack.on(base, nudge), Depletion::Exact);
        a.iter()
            .zip(&b)
            .all(|((_, x), (_, y))| (x - y).abs() <= TOLERANCE * x.abs().max(y.abs()) + 1e-12)
    })
}

/// Checks `pack` on `base` with [`first_difference`], setting aside a pack
/// whose all-passes result is not [`conditioned`].
fn check_pack(base: &str, pack: &Pack) -> Result<(), TestCaseError> {
    let Some(difference) = first_difference(&pack.on(base, 0.0)) else {
        return Ok(());
    };
    prop_assume!(conditioned(base, pack), "ill-conditioned: {}", difference);
    Err(TestCaseError::fail(difference))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn skipped_passes_equal_all_passes_on_random_bev_packs(
        pack in random_pack(60..140, 1..9, 0.05..0.3, 4000.0),
    ) {
        check_pack("bev_6to1.toml", &pack)?;
    }

    #[test]
    fn skipped_passes_equal_all_passes_on_random_phev_packs(
        pack in random_pack(80..130, 1..5, 0.05..0.25, 3000.0),
    ) {
        check_pack("phev.toml", &pack)?;
    }
}

/// A BEV range run ends at the step where the SOC reaches the window
/// bottom (interpolated within that step), not later with cut torque: its
/// last pass ends at the bottom, part-way through the cycle, at most its
/// stopping step limited by the battery, with both methods.
#[test]
fn a_range_run_ends_where_the_soc_reaches_the_window_bottom() {
    for file in ["bev.toml", "bev_6to1.toml"] {
        let car = Vehicle::from_file(&vehicle(file)).unwrap();
        let pt = car.powertrain.as_ref().unwrap();
        let soc_min = pt.storage().unwrap().window.min;
        let pass = Pass {
            stop: Stop::Range { soc_min },
            ..car.pass(pt.storage().unwrap().window.max, Control::Default)
        };
        let sim = &car.simulation;
        for cycle in car.procedure.prepare(sim.scheme, sim.dt_s).unwrap() {
            let forces = CycleForces::new(cycle.kinematics.clone(), &car.glider);
            let whole_m = forces.kinematics().distance_m();
            for method in [Depletion::Exact, Depletion::Skip] {
                let mut last = None;
                let run = Depleting {
                    pt,
                    forces: &forces,
                    pass,
                    stop_soc: soc_min,
                    method,
                };
                let ending = run
                    .run(
                        None,
                        |_| true,
                        |t| {
                            last = Some(*t);
                            ControlFlow::Continue(())
                        },
                    )
                    .unwrap()
                    .ending;
                let last = last.unwrap();
                let what = format!("{file} {} {method:?}", forces.kinematics().name());
                assert_eq!(ending, pevsize::sim::depletion::Ending::Stopped, "{what}");
                assert!(
                    (last.soc_end - soc_min).abs() < 1e-9,
                    "{what}: {}",
                    last.soc_end
                );
                assert!(last.distance_m < whole_m, "{what}: a whole last pass");
                // The old defect cut the motor torque at the window bottom and
                // counted the steps' full distance: limited steps, misses.
                assert!(last.battery_limited_steps <= 1, "{what}: {last:?}");
            }
        }
    }
}

/// A small BEV pack under a heavy accessory load whose last UDDS pass dips
/// to the window bottom 69 m before it crosses it: the SOC the skipped
/// passes leave it at, 1.4·10⁻⁶ low, moves the range by those 69 m
/// (0.19 %), and the random-pack tests would set it aside; the shipped
/// pack is conditioned.
#[test]
fn a_range_ending_at_a_dip_to_the_window_bottom_is_ill_conditioned() {
    let pack = Pack {
        series: 74,
        parallel: 2,
        soc_min: 0.05,
        soc_max: 0.8,
        accessory_w: 2853.3839,
    };
    assert!(first_difference(&pack.on("bev_6to1.toml", 0.0)).is_some());
    assert!(!conditioned("bev_6to1.toml", &pack));
    let shipped = Pack {
        series: 105,
        parallel: 7,
        soc_min: 0.1,
        soc_max: 0.95,
        accessory_w: 1200.0,
    };
    assert!(conditioned("bev_6to1.toml", &shipped));
}

/// A pass split at any step — its sums up to there, then the rest run from
/// that step with the SOC and engine state there — sums as the whole pass
/// (what a pass the model follows part-way relies on).
#[test]
fn a_pass_split_at_a_step_sums_as_the_whole_pass() {
    for file in ["bev_6to1.toml", "phev.toml"] {
        let car = Vehicle::from_file(&vehicle(file)).unwrap();
        let pt = car.powertrain.as_ref().unwrap();
        let control = match pt.hybrid() {
            Some(_) => Control::ChargeDepleting,
            None => Control::Default,
        };
        let sim = &car.simulation;
        for cycle in car.procedure.prepare(sim.scheme, sim.dt_s).unwrap() {
            let forces = CycleForces::new(cycle.kinematics.clone(), &car.glider);
            let pass = car.pass(0.8, control);
            let steps = forces.kinematics().steps().len();
            for split in [1, steps / 3, steps / 2, steps - 1] {
                let mut before = None;
                let mut seen = 0;
                let whole = pt.run_pass(&forces, &pass, |r| {
                    seen += 1;
                    if seen == split {
                        let mut t = *r.totals;
                        t.engine_on_at_end = r.outcome.engine_on;
                        before = Some(t);
                    }
                });
                let before = before.unwrap();
                let rest = Pass {
                    soc_start: before.soc_end,
                    engine_on: before.engine_on_at_end,
                    first_step: split,
                    ..pass
                };
                let joined = before.then(&pt.run_pass(&forces, &rest, |_| {}));
                let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(b.abs()) + 1e-9;
                let what = format!("{file} {} split at {split}", cycle.kinematics.name());
                for (a, b) in [
                    (whole.distance_m, joined.distance_m),
                    (whole.fuel_j, joined.fuel_j),
                    (whole.chemical_j, joined.chemical_j),
                    (whole.terminal_j, joined.terminal_j),
                    (whole.wheel_j, joined.wheel_j),
                    (whole.demand_j, joined.demand_j),
                    (whole.friction_j, joined.friction_j),
                    (whole.motor_loss_j, joined.motor_loss_j),
                    (whole.battery_loss_j, joined.battery_loss_j),
                    (whole.soc_end, joined.soc_end),
                ] {
                    assert!(close(a, b), "{what}: {a} vs {b}");
                }
                assert_eq!(
                    (
                        whole.engine_starts,
                        whole.misses.steps,
                        whole.engine_on_at_end
                    ),
                    (
                        joined.engine_starts,
                        joined.misses.steps,
                        joined.engine_on_at_end
                    ),
                    "{what}"
                );
                assert_eq!(
                    whole.electric_until_m.is_some(),
                    joined.electric_until_m.is_some(),
                    "{what}"
                );
                if let (Some(a), Some(b)) = (whole.electric_until_m, joined.electric_until_m) {
                    assert!(close(a, b), "{what}: electric until {a} vs {b}");
                }
            }
        }
    }
}
