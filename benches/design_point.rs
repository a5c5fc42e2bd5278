//! Cost of one design point: the cycle loop per step (4-cycle) and a whole
//! evaluation (4-cycle energy + wide-open-throttle performance), with the
//! glider-only wheel analysis as the baseline of the same run.

use std::hint::black_box;
use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use pevsize::components::CycleForces;
use pevsize::powertrain::control::Minimiser;
use pevsize::powertrain::parallel::CycleRun;
use pevsize::powertrain::Powertrain;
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

fn prepared(vehicle: &Vehicle) -> Vec<CycleForces> {
    vehicle
        .four_cycle()
        .unwrap()
        .into_iter()
        .map(|c| CycleForces::new(c.kinematics, &vehicle.glider))
        .collect()
}

fn design_point(c: &mut Criterion) {
    let hrv = load("hrv.toml");
    let forces = prepared(&hrv);
    let steps: usize = forces.iter().map(|f| f.terms().len()).sum();
    let mass = hrv.test_mass_kg();
    let r_w = hrv.glider.wheel_radius_m;
    let Powertrain::Conventional(conventional) = &hrv.powertrain else {
        unreachable!()
    };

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
                        .run_cycle(f, black_box(mass), r_w, |_, _, _, _| {})
                        .fuel_j
                })
                .sum::<f64>()
        })
    });
    let bev = load("bev_6to1.toml");
    let bev_forces = prepared(&bev);
    let Powertrain::Electric(electric) = &bev.powertrain else {
        unreachable!()
    };
    let (bev_mass, soc) = (bev.test_mass_kg(), electric.window.max);
    per_step.bench_function("electric_bev", |b| {
        b.iter(|| {
            bev_forces
                .iter()
                .map(|f| {
                    electric
                        .run_cycle(f, black_box(bev_mass), r_w, soc, |_, _, _, _| {})
                        .chemical_j
                })
                .sum::<f64>()
        })
    });
    let phev = load("phev.toml");
    let phev_forces = prepared(&phev);
    let Powertrain::Parallel(hybrid) = &phev.powertrain else {
        unreachable!()
    };
    let run = CycleRun {
        mass_kg: phev.test_mass_kg(),
        wheel_radius_m: r_w,
        soc_start: hybrid.hybrid.cs_soc_target,
        stop_soc: None,
        engine_on: false,
    };
    per_step.bench_function("hybrid_phev_ecms_cs", |b| {
        b.iter(|| {
            phev_forces
                .iter()
                .map(|f| {
                    let mut ecms = hybrid.cs_controller(2.5, Minimiser::FewCandidates);
                    hybrid
                        .run_cycle(f, black_box(&run), &mut ecms, |_, _, _, _| {})
                        .fuel_j
                })
                .sum::<f64>()
        })
    });
    per_step.finish();

    let cycles = hrv.four_cycle().unwrap();
    let mut whole = c.benchmark_group("design_point");
    whole.bench_function("conventional_hrv_performance", |b| {
        b.iter(|| black_box(&hrv).performance())
    });
    whole.bench_function("conventional_hrv_evaluate", |b| {
        b.iter(|| black_box(&hrv).evaluate_on(&cycles).unwrap())
    });
    whole.bench_function("electric_bev_evaluate", |b| {
        b.iter(|| black_box(&bev).evaluate_on(&cycles).unwrap())
    });
    whole.bench_function("hybrid_phev_evaluate", |b| {
        b.iter(|| black_box(&phev).evaluate_on(&cycles).unwrap())
    });
    whole.finish();
}

criterion_group!(benches, design_point);
criterion_main!(benches);
