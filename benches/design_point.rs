//! Cost of one design point: the cycle loop per step (4-cycle) and a whole
//! evaluation (4-cycle energy + wide-open-throttle performance), with the
//! glider-only wheel analysis as the baseline of the same run.

use std::hint::black_box;
use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use pevsize::components::CycleForces;
use pevsize::powertrain::control::Minimiser;
use pevsize::powertrain::{AnyPowertrain, Control, Powertrain};
use pevsize::procedure::PreparedCycle;
use pevsize::sim::wheels::WheelSums;
use pevsize::Vehicle;

fn load(name: &str) -> Vehicle {
    Vehicle::from_file(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("vehicles")
            .join(name),
    )
    .unwrap()
}

fn cycles(vehicle: &Vehicle) -> Vec<PreparedCycle> {
    let sim = &vehicle.simulation;
    vehicle.procedure.prepare(sim.scheme, sim.dt_s).unwrap()
}

fn prepared(vehicle: &Vehicle) -> Vec<CycleForces> {
    cycles(vehicle)
        .into_iter()
        .map(|c| CycleForces::new(c.kinematics, &vehicle.glider))
        .collect()
}

fn design_point(c: &mut Criterion) {
    let hrv = load("hrv.toml");
    let forces = prepared(&hrv);
    let steps: usize = forces.iter().map(|f| f.terms().len()).sum();
    let mass = hrv.test_mass_kg();
    let Some(AnyPowertrain::Conventional(conventional)) = &hrv.powertrain else {
        unreachable!()
    };
    let hrv_pass = hrv.pass(0.0, Control::Default);

    let mut per_step = c.benchmark_group("per_step");
    per_step.throughput(Throughput::Elements(steps as u64));
    per_step.bench_function("glider_wheels", |b| {
        b.iter(|| {
            forces
                .iter()
                .map(|f| WheelSums::of_cycle(f, black_box(mass)).propulsion_j)
                .sum::<f64>()
        })
    });
    per_step.bench_function("conventional_hrv", |b| {
        b.iter(|| {
            forces
                .iter()
                .map(|f| {
                    conventional
                        .run_pass(f, black_box(&hrv_pass), |_| {})
                        .fuel_j
                })
                .sum::<f64>()
        })
    });
    let hrv_map = load("hrv_map.toml");
    let Some(AnyPowertrain::Conventional(map_engine)) = &hrv_map.powertrain else {
        unreachable!()
    };
    per_step.bench_function("conventional_hrv_map_engine", |b| {
        b.iter(|| {
            forces
                .iter()
                .map(|f| map_engine.run_pass(f, black_box(&hrv_pass), |_| {}).fuel_j)
                .sum::<f64>()
        })
    });
    let bev = load("bev_6to1.toml");
    let bev_forces = prepared(&bev);
    let Some(AnyPowertrain::Electric(electric)) = &bev.powertrain else {
        unreachable!()
    };
    let bev_pass = bev.pass(electric.window.max, Control::Default);
    per_step.bench_function("electric_bev", |b| {
        b.iter(|| {
            bev_forces
                .iter()
                .map(|f| {
                    electric
                        .run_pass(f, black_box(&bev_pass), |_| {})
                        .chemical_j
                })
                .sum::<f64>()
        })
    });
    let phev = load("phev.toml");
    let phev_forces = prepared(&phev);
    let Some(AnyPowertrain::Parallel(hybrid)) = &phev.powertrain else {
        unreachable!()
    };
    let control = Control::ChargeSustaining {
        factor: 2.5,
        minimiser: Minimiser::FewCandidates,
    };
    let phev_pass = phev.pass(hybrid.hybrid.cs_soc_target, control);
    per_step.bench_function("hybrid_phev_ecms_cs", |b| {
        b.iter(|| {
            phev_forces
                .iter()
                .map(|f| hybrid.run_pass(f, black_box(&phev_pass), |_| {}).fuel_j)
                .sum::<f64>()
        })
    });
    per_step.finish();

    let cycles = cycles(&hrv);
    let mut whole = c.benchmark_group("design_point");
    whole.bench_function("conventional_hrv_performance", |b| {
        b.iter(|| {
            let car = black_box(&hrv);
            pevsize::sim::evaluate::performance(car, car.powertrain.as_ref().unwrap())
        })
    });
    whole.bench_function("conventional_hrv_evaluate", |b| {
        b.iter(|| pevsize::evaluate_on(black_box(&hrv), &cycles).unwrap())
    });
    whole.bench_function("electric_bev_evaluate", |b| {
        b.iter(|| pevsize::evaluate_on(black_box(&bev), &cycles).unwrap())
    });
    whole.bench_function("hybrid_phev_evaluate", |b| {
        b.iter(|| pevsize::evaluate_on(black_box(&phev), &cycles).unwrap())
    });
    whole.finish();
}

criterion_group!(benches, design_point);
criterion_main!(benches);
