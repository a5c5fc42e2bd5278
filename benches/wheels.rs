//! Cost of the glider "at the wheels" analysis over the 4-cycle: per step on
//! prepared cycles (the sweep's inner cost), and the whole report including
//! cycle preparation.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use pevsize::components::CycleForces;
use pevsize::sim::wheels::WheelSums;
use pevsize::{Scheme, Vehicle};

fn wheels(c: &mut Criterion) {
    let vehicle = Vehicle::ecocar_glider();
    let forces: Vec<CycleForces> = vehicle
        .procedure
        .prepare(vehicle.simulation.scheme, vehicle.simulation.dt_s)
        .unwrap()
        .into_iter()
        .map(|p| CycleForces::new(p.kinematics, &vehicle.glider))
        .collect();
    let steps: usize = forces.iter().map(|f| f.terms().len()).sum();
    let mut group = c.benchmark_group("wheels");
    group.throughput(Throughput::Elements(steps as u64));
    group.bench_function("four_cycle_sums_per_step", |b| {
        b.iter(|| {
            forces
                .iter()
                .map(|f| WheelSums::of_cycle(f, black_box(vehicle.test_mass_kg())).propulsion_j)
                .sum::<f64>()
        })
    });
    for scheme in [Scheme::Midpoint, Scheme::Backward] {
        let v = vehicle.clone().with_scheme(scheme);
        group.bench_function(format!("report_{scheme}"), |b| {
            b.iter(|| pevsize::sim::wheels::wheels_report(black_box(&v)).unwrap())
        });
    }
    group.finish();
}

criterion_group!(benches, wheels);
criterion_main!(benches);
