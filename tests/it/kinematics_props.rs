//! Property tests of the two schemes on random rest-to-rest cycles (docs/model.md §2).

use std::sync::Arc;

use pevsize::components::{CycleForces, Glider, RoadLoad};
use pevsize::{DriveCycle, Kinematics, Scheme};
use proptest::prelude::*;

fn glider() -> Glider {
    pevsize::Vehicle::ecocar_glider().glider
}

/// Random cycles from rest to rest with 1 s or finer irregular steps.
fn rest_to_rest_cycle() -> impl Strategy<Value = DriveCycle> {
    (
        prop::collection::vec((0.0f64..40.0, 0.2f64..2.0, -0.06f64..0.06), 1..60),
        any::<bool>(),
    )
        .prop_map(|(inner, graded)| {
            let mut time = vec![0.0];
            let mut speed = vec![0.0];
            let mut grade = vec![0.0];
            for (v, dt, g) in inner {
                time.push(time.last().unwrap() + dt);
                speed.push(v);
                grade.push(if graded { g } else { 0.0 });
            }
            time.push(time.last().unwrap() + 1.0);
            speed.push(0.0);
            grade.push(0.0);
            DriveCycle::new("random", time, speed, Some(grade)).unwrap()
        })
}

/// (Σ P·Δt, Σ inertial force·v̄·Δt, Σ road-load (non-inertial) work) in J.
fn work_sums(cycle: &DriveCycle, scheme: Scheme, mass_kg: f64) -> (f64, f64, f64) {
    let glider = glider();
    let kinematics = Arc::new(Kinematics::new(cycle, scheme));
    let forces = CycleForces::new(kinematics.clone(), &glider);
    let mut sums = (0.0, 0.0, 0.0);
    for (step, terms) in kinematics.steps().iter().zip(forces.terms()) {
        let ds = step.speed_mps * step.dt_s;
        sums.0 += terms.force_n(mass_kg) * ds;
        sums.1 += mass_kg * glider.inertia_factor() * step.accel_mps2 * ds;
        sums.2 += glider.resistance_n(mass_kg, step.speed_mps, step.sin_grade, step.cos_grade) * ds;
    }
    sums
}

proptest! {
    #[test]
    fn midpoint_net_inertial_work_is_zero(cycle in rest_to_rest_cycle(), mass in 500.0f64..3000.0) {
        let (wheel_j, inertial_j, road_j) = work_sums(&cycle, Scheme::Midpoint, mass);
        let scale = 1.0 + road_j.abs() + mass * 1600.0;
        prop_assert!(inertial_j.abs() <= 1e-9 * scale, "inertial work {inertial_j}");
        prop_assert!((wheel_j - road_j).abs() <= 1e-9 * scale, "wheel {wheel_j} vs road {road_j}");
    }

    #[test]
    fn backward_excess_is_half_m_sum_dv_squared(cycle in rest_to_rest_cycle(), mass in 500.0f64..3000.0) {
        let (wheel_j, _, road_j) = work_sums(&cycle, Scheme::Backward, mass);
        let v = cycle.speed_mps();
        let excess_j: f64 = 0.5 * mass * v.windows(2).map(|w| (w[1] - w[0]).powi(2)).sum::<f64>();
        let scale = 1.0 + road_j.abs() + excess_j;
        prop_assert!((wheel_j - road_j - excess_j).abs() <= 1e-9 * scale,
            "wheel {wheel_j} - road {road_j} = {} vs excess {excess_j}", wheel_j - road_j);
    }

    #[test]
    fn midpoint_net_wheel_energy_equals_road_load_work(cycle in rest_to_rest_cycle()) {
        let glider = glider();
        let forces = CycleForces::new(Arc::new(Kinematics::new(&cycle, Scheme::Midpoint)), &glider);
        let sums = pevsize::sim::wheels::WheelSums::of_cycle(&forces, glider.mass_kg);
        let (_, _, road_j) = work_sums(&cycle, Scheme::Midpoint, glider.mass_kg);
        let net_j = sums.propulsion_j - sums.braking_j;
        prop_assert!((net_j - road_j).abs() <= 1e-9 * (1.0 + sums.propulsion_j + sums.braking_j));
    }
}
