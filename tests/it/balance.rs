//! SOC balancing of the CS run (docs/model.md §14) against the method it
//! replaced (issue 11): stepping the knob out until two runs bracket zero
//! net chemical energy, then regula falsi until both ends are within 1 % of
//! their fuel energy, the fuel interpolated between them. That method is
//! kept here as the reference, its cap of 10 runs raised so that it always
//! meets its own rule (at the cap it could stop on a stale bracket up to
//! 0.3 % off on small-motor designs).

use pevsize::components::CycleForces;
use pevsize::powertrain::control::Minimiser;
use pevsize::powertrain::{AnyPowertrain, CycleTotals, Powertrain};
use pevsize::sim::balance::MAX_CS_RUNS;
use pevsize::sim::hybrid::{self, Balance};
use pevsize::Vehicle;
use proptest::prelude::*;

use crate::common::{forces, pass, variant};

/// Runs the reference may take (it needs up to about 30 on the variants).
const REFERENCE_RUNS: usize = 60;

/// The reference balanced CS fuel, J, and the runs it took (capped at the
/// 10 it was allowed).
fn reference(car: &Vehicle, f: &CycleForces) -> (f64, usize) {
    let pt = car.powertrain.as_ref().unwrap();
    let (setup, storage) = (pt.hybrid().unwrap(), pt.storage().unwrap());
    let run_at = |x: f64| -> CycleTotals {
        let (soc_start, control) = setup.cs_start(x, storage.window, Minimiser::FewCandidates);
        pt.run_pass(f, &pass(car, soc_start, control), |_| {})
    };
    let exact = |t: &CycleTotals| t.chemical_j.abs() <= 1e-4 * t.fuel_j;
    let within = |t: &CycleTotals| t.chemical_j.abs() <= 0.01 * t.fuel_j;
    let x0 = setup.knob_start();
    let first = run_at(x0);
    if exact(&first) {
        return (first.fuel_j, 1);
    }
    let (mut a, mut b) = ((x0, first), (x0, first));
    let mut runs = 1;
    while (a.1.chemical_j > 0.0) == (b.1.chemical_j > 0.0) {
        assert!(runs < REFERENCE_RUNS, "the reference brackets no balance");
        let direction = if b.1.chemical_j > 0.0 { 1.0 } else { -1.0 };
        let x = b.0 + direction * setup.knob_step * f64::from(1 << (runs - 1).min(4));
        a = b;
        b = (x, run_at(x));
        runs += 1;
        if exact(&b.1) {
            return (b.1.fuel_j, runs.min(10));
        }
    }
    while !(within(&a.1) && within(&b.1)) && runs < REFERENCE_RUNS {
        let w = a.1.chemical_j / (a.1.chemical_j - b.1.chemical_j);
        let x = a.0 + w * (b.0 - a.0);
        let t = run_at(x);
        runs += 1;
        if exact(&t) {
            return (t.fuel_j, runs.min(10));
        }
        if (t.chemical_j > 0.0) == (a.1.chemical_j > 0.0) {
            a = (x, t);
        } else {
            b = (x, t);
        }
    }
    let w = a.1.chemical_j / (a.1.chemical_j - b.1.chemical_j);
    (a.1.fuel_j + w * (b.1.fuel_j - a.1.fuel_j), runs.min(10))
}

/// Per cycle: (name, relative difference of the balanced fuel to the
/// reference's, runs taken, runs the reference took).
fn compare(car: &Vehicle) -> Vec<(String, f64, usize, usize)> {
    let Some(AnyPowertrain::Parallel(pt)) = &car.powertrain else {
        panic!("not a hybrid")
    };
    forces(car)
        .iter()
        .map(|f| {
            let (m, r) = (car.test_mass_kg(), car.glider.wheel_radius_m);
            let cs = hybrid::cs_run(pt.as_ref(), f, m, r, Minimiser::FewCandidates).unwrap();
            assert!(cs.runs <= MAX_CS_RUNS);
            assert_ne!(cs.balance, Balance::Unbalanced, "{}", f.kinematics().name());
            let (fuel_j, runs) = reference(car, f);
            let name = f.kinematics().name().to_string();
            (name, cs.fuel_j / fuel_j - 1.0, cs.runs, runs)
        })
        .collect()
}

/// Asserts every cycle within `tolerance` of the reference; the runs taken
/// and the reference's, summed.
fn within_reference(what: &str, car: &Vehicle, tolerance: f64) -> (usize, usize) {
    let mut sums = (0, 0);
    for (cycle, difference, runs, reference_runs) in compare(car) {
        assert!(
            difference.abs() <= tolerance,
            "{what} {cycle}: balanced CS fuel {:+.4} % from the reference",
            100.0 * difference
        );
        sums = (sums.0 + runs, sums.1 + reference_runs);
    }
    sums
}

#[test]
fn the_shipped_hybrids_balance_like_the_reference_in_fewer_runs() {
    for (file, most_runs) in [("phev.toml", 15), ("hev.toml", 15)] {
        let car = variant(file, "");
        let (runs, reference_runs) = within_reference(file, &car, 5e-4);
        assert!(
            runs <= most_runs && runs < reference_runs,
            "{file}: {runs} runs (the reference {reference_runs})"
        );
    }
}

#[test]
fn the_thermostat_balances_like_the_reference_to_its_noise() {
    // The thermostat's fuel against net chemical energy jumps with each
    // engine start (about 0.3 % on these cycles): which runs are
    // interpolated decides the result to that level.
    let car = variant("phev.toml", "[hybrid]\nstrategy = \"thermostat\"\n");
    let (runs, reference_runs) = within_reference("thermostat", &car, 0.01);
    assert!(
        runs < reference_runs,
        "{runs} runs (the reference {reference_runs})"
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn random_designs_balance_like_the_reference(
        parallel in 1u32..=6,
        power_scale in 0.2f64..1.2,
        displacement_l in 1.0f64..1.6,
        final_drive in 3.0f64..5.4,
        preset in prop::sample::select(&["ecocar", "epa_combined", "wltp", "nedc"][..]),
    ) {
        let car = variant(
            "phev.toml",
            &format!(
                "[battery]\nparallel = {parallel}\n[motor]\npower_scale = {power_scale}\n\
                 [engine]\ndisplacement_l = {displacement_l}\n\
                 [transmission]\nfinal_drive = {final_drive}\n[procedure]\npreset = \"{preset}\"\n"
            ),
        );
        within_reference("variant", &car, 5e-4);
    }
}
