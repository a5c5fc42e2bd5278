//! The parallel plug-in hybrid (docs/model.md §10, §14, §19).

use pevsize::components::battery::Battery;
use pevsize::components::CycleForces;
use pevsize::powertrain::control::Minimiser;
use pevsize::powertrain::{
    AnyPowertrain, Control, CycleTotals, Parallel, Pass, PassRunner, PassesVisitor, Powertrain,
    StepOutcome,
};
use pevsize::sim::hybrid::{self, Balance, CsRun};
use pevsize::Vehicle;
use proptest::prelude::*;

use crate::common::{assert_rel, forces, pass, pevsize_json, variant, vehicle};

const CYCLES: [&str; 4] = ["udds505", "hwfet", "us06_city", "us06_highway"];

/// SOC-balanced minimum CS fuel, Wh/km (docs/model.md §19).
const OPTIMUM_PHEV: [f64; 4] = [428.537, 446.442, 568.838, 558.473];
const OPTIMUM_HEV: [f64; 4] = [425.003, 444.517, 573.260, 559.116];

fn load(name: &str) -> Vehicle {
    Vehicle::from_file(&vehicle(name)).unwrap()
}

fn parallel(car: &Vehicle) -> &Parallel {
    match &car.powertrain {
        Some(AnyPowertrain::Parallel(p)) => p,
        other => panic!("not a hybrid: {other:?}"),
    }
}

fn cs_run(car: &Vehicle, f: &CycleForces, minimiser: Minimiser) -> CsRun {
    let (m, r) = (car.test_mass_kg(), car.glider.wheel_radius_m);
    hybrid::cs_run(parallel(car), f, m, r, minimiser).unwrap()
}

#[test]
fn phev_and_hev_run_with_the_model_md_19_masses_and_never_beat_the_optimum() {
    for (file, mass, optimum) in [
        ("phev.toml", 1877.50, OPTIMUM_PHEV),
        ("hev.toml", 1806.86, OPTIMUM_HEV),
    ] {
        let report = pevsize_json(&[
            "simulate",
            vehicle(file).to_str().unwrap(),
            "--format",
            "json",
        ]);
        assert_rel(
            &format!("{file} test mass"),
            report["mass_kg"]["test"].as_f64().unwrap(),
            mass,
            1e-5,
        );
        for (cycle, best) in CYCLES.iter().zip(optimum) {
            let cs = report["cycles"][cycle]["cs_fuel_wh_per_km"]
                .as_f64()
                .unwrap();
            let gap = cs / best - 1.0;
            assert!(
                gap > -0.0005,
                "{file} {cycle}: CS fuel {cs} is {:.3} % below the optimum {best}",
                -100.0 * gap
            );
            assert!(
                gap < 0.02,
                "{file} {cycle}: CS fuel {cs} is {:.3} % above the optimum {best}",
                100.0 * gap
            );
        }
        assert!(report["weighted"]["uf_total_wh_per_km"].as_f64().unwrap() > 0.0);
        assert!(report["weighted"]["total_range_km"].as_f64().unwrap() > 0.0);
    }
}

#[test]
fn electric_range_matches_model_md_19() {
    let report = pevsize_json(&[
        "simulate",
        vehicle("phev.toml").to_str().unwrap(),
        "--format",
        "json",
    ]);
    let expected = [("udds505", 52.604, 168.447), ("hwfet", 53.942, 164.267)];
    for (cycle, km, dc) in expected {
        let c = &report["cycles"][cycle];
        assert_rel(
            &format!("{cycle} electric range"),
            c["electric_range_km"].as_f64().unwrap(),
            km,
            0.005,
        );
        assert_rel(
            &format!("{cycle} CD range"),
            c["cd_range_km"].as_f64().unwrap(),
            km,
            0.005,
        );
        assert_rel(
            &format!("{cycle} CD DC"),
            c["cd_electricity_dc_wh_per_km"].as_f64().unwrap(),
            dc,
            0.005,
        );
    }
    assert_rel(
        "UF",
        report["cycles"]["udds505"]["uf"].as_f64().unwrap(),
        0.5507,
        1e-3,
    );
    for cycle in ["us06_city", "us06_highway"] {
        let c = &report["cycles"][cycle];
        assert!(
            c["cd_fuel_wh_per_km"].as_f64().unwrap() > 0.0,
            "{cycle}: the engine blends in on US06"
        );
    }
}

#[test]
fn hev_has_no_charge_depleting_part() {
    let report = pevsize_json(&[
        "simulate",
        vehicle("hev.toml").to_str().unwrap(),
        "--format",
        "json",
    ]);
    for cycle in CYCLES {
        let c = &report["cycles"][cycle];
        assert_eq!(c["uf"], 0.0);
        assert_eq!(c["uf_fuel_wh_per_km"], c["cs_fuel_wh_per_km"]);
        assert_eq!(c["uf_electricity_ac_wh_per_km"], 0.0);
    }
}

#[test]
fn charge_sustaining_runs_end_soc_balanced() {
    for file in ["phev.toml", "hev.toml"] {
        let car = load(file);
        for f in forces(&car) {
            let cs = cs_run(&car, &f, Minimiser::FewCandidates);
            assert_ne!(
                cs.balance,
                Balance::Unbalanced,
                "{file} {}",
                f.kinematics().name()
            );
            assert!(
                cs.residual_chemical_j.abs() <= 0.01 * cs.fuel_j,
                "{file} {}: {cs:?}",
                f.kinematics().name()
            );
        }
    }
}

#[test]
fn energy_balances_on_every_cycle() {
    let car = load("phev.toml");
    let p = parallel(&car);
    for f in forces(&car) {
        for soc_start in [0.30, 0.9] {
            let control = Control::ChargeSustaining {
                factor: 2.5,
                minimiser: Minimiser::FewCandidates,
            };
            let t = p.run_pass(&f, &pass(&car, soc_start, control), |_| {});
            let energy_in = t.fuel_j + t.chemical_j;
            let out = t.wheel_j
                + t.friction_j
                + t.driveline_loss_j
                + t.engine_loss_j()
                + t.motor_loss_j
                + t.battery_loss_j
                + t.accessory_j;
            assert_rel(
                &format!("{} balance from {soc_start}", f.kinematics().name()),
                energy_in,
                out,
                1e-9,
            );
            assert!(
                t.engine_loss_j() >= 0.0 && t.motor_loss_j >= 0.0 && t.driveline_loss_j >= -1e-6
            );
        }
    }
}

#[test]
fn few_candidates_ecms_matches_the_fine_grid_oracle() {
    let car = load("phev.toml");
    for f in forces(&car) {
        let few = cs_run(&car, &f, Minimiser::FewCandidates);
        let grid = cs_run(&car, &f, Minimiser::FineGrid { points: 200 });
        let gap = few.fuel_j / grid.fuel_j - 1.0;
        assert!(
            gap.abs() < 0.005,
            "{}: few-candidates vs fine grid {:.3} %",
            f.kinematics().name(),
            100.0 * gap
        );
        assert!(
            gap < 1e-3,
            "{}: the fine grid should not beat the exact candidates by {gap}",
            f.kinematics().name()
        );
    }
}

#[test]
fn with_a_vanishing_motor_and_pack_cs_approaches_the_conventional_car() {
    let hybrid = variant(
        "phev.toml",
        "[motor]\npower_scale = 0.001\n[battery]\nseries = 15\nparallel = 1\nmodules = 1\n[electrical]\naccessory_w = 0.0\n",
    );
    let conventional = variant(
        "hrv.toml",
        &format!(
            "extra_mass_kg = {}\n[engine]\ndisplacement_l = 1.595\naccessory_w = 0.0\n[simulation]\nidle_fuel = false\nmin_rpm_in_gear_rpm = 0.0\n",
            hybrid.test_mass_kg() - 1500.0 - 89.54697053918844 - 66.3 - 37.85 * 0.746
        ),
    );
    assert_rel(
        "same test mass",
        conventional.test_mass_kg(),
        hybrid.test_mass_kg(),
        1e-9,
    );
    let conv = pevsize::evaluate(&conventional).unwrap();
    for (i, f) in forces(&hybrid).iter().enumerate().skip(1) {
        let cs = cs_run(&hybrid, f, Minimiser::FewCandidates);
        let cs_wh_per_km = cs.fuel_j / 3600.0 / (cs.distance_m / 1000.0);
        let conv_wh_per_km = conv.cycles[i].1.fuel.as_ref().unwrap().fuel_wh_per_km;
        assert_rel(f.kinematics().name(), cs_wh_per_km, conv_wh_per_km, 0.02);
    }
}

#[test]
fn with_a_very_large_pack_cd_approaches_the_bev_with_the_same_motor() {
    let ratio = 1.361 * 4.705;
    let hybrid = variant(
        "phev.toml",
        &format!(
            "[transmission]\ngears = [{ratio}]\nfinal_drive = 1.0\n[battery]\nparallel = 20\n"
        ),
    );
    let extra =
        hybrid.test_mass_kg() - 1500.0 - 52.142857142857146 - parallel(&hybrid).battery.mass_kg();
    let bev = variant(
        "bev.toml",
        &format!("extra_mass_kg = {extra}\n[transmission]\nratio = {ratio}\nefficiency = 0.95\n[battery]\nparallel = 20\n"),
    );
    assert_rel(
        "same test mass",
        bev.test_mass_kg(),
        hybrid.test_mass_kg(),
        1e-9,
    );
    let (h, b) = (
        pevsize::evaluate(&hybrid).unwrap(),
        pevsize::evaluate(&bev).unwrap(),
    );
    for i in 0..2 {
        let cd = h.cycles[i]
            .1
            .hybrid
            .as_ref()
            .unwrap()
            .cd_electricity_dc_wh_per_km;
        let dc = b.cycles[i]
            .1
            .electric
            .as_ref()
            .unwrap()
            .electricity_dc_wh_per_km;
        assert_rel(&h.cycles[i].0, cd, dc, 0.005);
    }
}

#[test]
fn a_pack_too_small_to_drive_electrically_gives_zero_electric_range() {
    let car = variant(
        "phev.toml",
        "[battery]\nseries = 1\nparallel = 1\nmodules = 1\n",
    );
    let report = pevsize::evaluate(&car).unwrap();
    for (name, c) in &report.cycles {
        let h = c.hybrid.as_ref().unwrap();
        assert_eq!(h.electric_range_km, 0.0, "{name}");
        assert!(h.uf_total_wh_per_km.is_finite(), "{name}");
    }
}

#[test]
fn the_thermostat_baseline_runs_and_uses_more_fuel_than_ecms() {
    let path = vehicle("phev.toml");
    let ecms = pevsize_json(&["simulate", path.to_str().unwrap(), "--format", "json"]);
    let thermostat = pevsize_json(&[
        "simulate",
        path.to_str().unwrap(),
        "--strategy",
        "thermostat",
        "--format",
        "json",
    ]);
    for cycle in CYCLES {
        let (e, t) = (
            ecms["cycles"][cycle]["cs_fuel_wh_per_km"].as_f64().unwrap(),
            thermostat["cycles"][cycle]["cs_fuel_wh_per_km"]
                .as_f64()
                .unwrap(),
        );
        assert!(t > e, "{cycle}: thermostat {t} vs ECMS {e}");
    }
}

#[test]
fn the_trace_miss_share_of_a_hybrid_is_of_the_demand_of_every_pass_counted() {
    // Issue 9 #3: misses summed over every CD pass and the CS run used to be
    // divided by one pass's demand (a small-motor design read 5.3 % on
    // us06_city while each pass missed about 0.3 %).
    let small = variant(
        "phev.toml",
        "[engine]\ndisplacement_l = 1.0\n[motor]\npower_scale = 0.6\n[battery]\nseries = 84\nparallel = 3\n[transmission]\nfinal_drive = 4.2\n",
    );
    let cs_only = variant(
        "phev.toml",
        "[engine]\ndisplacement_l = 1.0\n[motor]\npower_scale = 0.6\n[battery]\nseries = 84\nparallel = 3\n[transmission]\nfinal_drive = 4.2\n[hybrid]\nplug_in = false\n",
    );
    let share = |car: &Vehicle| {
        let r = pevsize::evaluate(car).unwrap();
        r.cycles[2].1.trace_miss_energy_pct
    };
    let (all_passes, one_run) = (share(&small), share(&cs_only));
    assert!(one_run > 0.0 && one_run < 1.0, "{one_run}");
    assert!(
        all_passes < 2.0 * one_run,
        "the share over CD passes and the CS run ({all_passes} %) is of their whole demand"
    );
}

/// Runs `passes` with the runner and keeps each pass's totals and the
/// outcomes of its steps.
struct Recorded<'a>(&'a [Pass]);

impl PassesVisitor for Recorded<'_> {
    type Output = Vec<(CycleTotals, Vec<StepOutcome>)>;

    fn visit<R: PassRunner>(self, runner: &mut R) -> Self::Output {
        self.0
            .iter()
            .map(|pass| {
                let mut outcomes = Vec::new();
                let totals = runner.run(pass, |r| outcomes.push(*r.outcome));
                (totals, outcomes)
            })
            .collect()
    }
}

/// Every pass of `passes` over each cycle, run one by one and with one
/// runner: the same totals and step outcomes, to the bit.
fn shared_passes_run_as_each_alone(car: &Vehicle, passes: &[Pass]) {
    let pt = car.powertrain.as_ref().unwrap();
    for f in forces(car) {
        let shared = pt.visit_passes(&f, Recorded(passes));
        for (pass, (totals, outcomes)) in passes.iter().zip(shared) {
            let mut alone = Vec::new();
            let expected = pt.run_pass(&f, pass, |r| alone.push(*r.outcome));
            let cycle = f.kinematics().name();
            assert_eq!(totals, expected, "{cycle}: {pass:?}");
            assert_eq!(outcomes, alone, "{cycle}: {pass:?}");
        }
    }
}

/// CD, CS and default passes, one from a later step, one on other wheels
/// (the shared gears recomputed) and one back on the car's.
fn mixed_passes(car: &Vehicle) -> Vec<Pass> {
    let cs = |factor| Control::ChargeSustaining {
        factor,
        minimiser: Minimiser::FewCandidates,
    };
    let later = Pass {
        first_step: 100,
        engine_on: true,
        ..pass(car, 0.31, cs(2.7))
    };
    let other_wheels = Pass {
        wheel_radius_m: 1.1 * car.glider.wheel_radius_m,
        ..pass(car, 0.3, cs(2.5))
    };
    vec![
        pass(car, 0.95, Control::ChargeDepleting),
        pass(car, 0.3, cs(2.5)),
        later,
        other_wheels,
        pass(car, 0.29, Control::Default),
        pass(car, 0.3, cs(3.1)),
    ]
}

#[test]
fn passes_sharing_the_cycles_gears_run_as_each_pass_alone() {
    for file in ["phev.toml", "hev.toml"] {
        let car = variant(file, "");
        shared_passes_run_as_each_alone(&car, &mixed_passes(&car));
    }
    let thermostat = variant("phev.toml", "[hybrid]\nstrategy = \"thermostat\"\n");
    shared_passes_run_as_each_alone(&thermostat, &mixed_passes(&thermostat));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(12))]

    #[test]
    fn random_hybrids_share_the_cycles_gears_to_the_bit(
        parallel in 1u32..=4,
        power_scale in 0.2f64..1.2,
        displacement_l in 1.0f64..1.8,
        final_drive in 3.0f64..5.4,
    ) {
        let car = variant(
            "phev.toml",
            &format!(
                "[battery]\nparallel = {parallel}\n[motor]\npower_scale = {power_scale}\n\
                 [engine]\ndisplacement_l = {displacement_l}\n\
                 [transmission]\nfinal_drive = {final_drive}\n"
            ),
        );
        shared_passes_run_as_each_alone(&car, &mixed_passes(&car));
    }
}
