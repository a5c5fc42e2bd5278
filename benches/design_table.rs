//! The design-point table: the cost of one design point of each shipped
//! kind as a ratio to the glider's 4-cycle wheel analysis measured in the
//! same run (the machine's speed drifts; ratios do not), beside its goal,
//! and the cost per cycle step of the conventional (Willans and map
//! engine), BEV and ECMS passes (an ECMS pass on its own, and the runs of a
//! SOC balancing, which share what a cycle's passes compute once).
//!
//! `cargo bench --bench design_table` prints the table. Each time is the
//! best of several rounds on one thread (the least disturbed by other load).

use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

use pevsize::components::CycleForces;
use pevsize::powertrain::control::Minimiser;
use pevsize::powertrain::{Control, Powertrain};
use pevsize::procedure::PreparedCycle;
use pevsize::sim::wheels::WheelSums;
use pevsize::vehicle::Depletion;
use pevsize::Vehicle;

/// Rounds per measurement; the best is kept.
const ROUNDS: usize = 7;
/// Least time a round runs, s.
const ROUND_S: f64 = 0.2;

/// Best time of one call of `f` over [`ROUNDS`] rounds of at least
/// [`ROUND_S`] each, s.
fn best_time_s(mut f: impl FnMut() -> f64) -> f64 {
    let mut calls = 1_usize;
    loop {
        let start = Instant::now();
        for _ in 0..calls {
            black_box(f());
        }
        if start.elapsed().as_secs_f64() >= ROUND_S / 4.0 {
            break;
        }
        calls *= 2;
    }
    (0..ROUNDS)
        .map(|_| {
            let start = Instant::now();
            let mut done = 0;
            while done < calls || start.elapsed().as_secs_f64() < ROUND_S {
                black_box(f());
                done += 1;
            }
            start.elapsed().as_secs_f64() / done as f64
        })
        .fold(f64::INFINITY, f64::min)
}

fn load(name: &str) -> Vehicle {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("vehicles")
        .join(name);
    Vehicle::from_file(&path).unwrap()
}

fn cycles(vehicle: &Vehicle) -> Vec<PreparedCycle> {
    let sim = &vehicle.simulation;
    vehicle.procedure.prepare(sim.scheme, sim.dt_s).unwrap()
}

fn forces(vehicle: &Vehicle) -> Vec<CycleForces> {
    cycles(vehicle)
        .into_iter()
        .map(|c| CycleForces::new(c.kinematics, &vehicle.glider))
        .collect()
}

/// Time of one pass over every cycle of `vehicle` from `soc_start` under
/// `control`, per step, ns.
fn per_step_ns(vehicle: &Vehicle, soc_start: f64, control: Control) -> f64 {
    let powertrain = vehicle.powertrain.as_ref().unwrap();
    let forces = forces(vehicle);
    let steps: usize = forces.iter().map(|f| f.terms().len()).sum();
    let pass = vehicle.pass(soc_start, control);
    let t = best_time_s(|| {
        forces
            .iter()
            .map(|f| powertrain.run_pass(f, black_box(&pass), |_| {}).fuel_j)
            .sum()
    });
    t * 1e9 / steps as f64
}

/// Time of the SOC-balanced CS runs of every cycle of the hybrid
/// `vehicle` (its gears computed once per cycle and shared by the runs),
/// per step run, ns.
fn balanced_cs_step_ns(vehicle: &Vehicle) -> f64 {
    let powertrain = vehicle.powertrain.as_ref().unwrap();
    let forces = forces(vehicle);
    let (mass_kg, r_w) = (vehicle.test_mass_kg(), vehicle.glider.wheel_radius_m);
    let cs_run = |f: &CycleForces| {
        pevsize::sim::hybrid::cs_run(powertrain, f, mass_kg, r_w, Minimiser::FewCandidates).unwrap()
    };
    let steps: usize = forces
        .iter()
        .map(|f| cs_run(f).runs * f.terms().len())
        .sum();
    let t = best_time_s(|| forces.iter().map(|f| cs_run(black_box(f)).fuel_j).sum());
    t * 1e9 / steps as f64
}

fn main() {
    // `cargo bench` passes `--bench`; `cargo test` runs bench targets with
    // no such flag only when asked, so there is nothing to do then.
    if !std::env::args().any(|a| a == "--bench") {
        return;
    }
    let glider = Vehicle::ecocar_glider();
    let glider_forces = forces(&glider);
    let glider_s = best_time_s(|| {
        glider_forces
            .iter()
            .map(|f| WheelSums::of_cycle(f, black_box(1500.0)).propulsion_j)
            .sum()
    });
    println!("design point (EcoCAR 4-cycle + WOT + top speed + grade), one thread");
    println!(
        "{:<28} {:>12} {:>10} {:>8}",
        "", "time_us", "x_glider", "goal_x"
    );
    println!(
        "{:<28} {:>12.2} {:>10} {:>8}",
        "glider 4-cycle wheels",
        glider_s * 1e6,
        "1",
        ""
    );
    // Each depletion run both ways: its passes skipped (the default) and
    // every pass simulated (the reference the skip is tested against).
    for (label, file, goal, depletion) in [
        ("HR-V (hrv.toml)", "hrv.toml", 16.0, Depletion::Skip),
        (
            "  map engine (hrv_map.toml)",
            "hrv_map.toml",
            16.0,
            Depletion::Skip,
        ),
        (
            "BEV 6:1 with range",
            "bev_6to1.toml",
            105.0,
            Depletion::Skip,
        ),
        (
            "  all passes (exact)",
            "bev_6to1.toml",
            105.0,
            Depletion::Exact,
        ),
        ("PHEV CD + CS + UF", "phev.toml", 320.0, Depletion::Skip),
        ("  all passes (exact)", "phev.toml", 320.0, Depletion::Exact),
    ] {
        let mut vehicle = load(file);
        vehicle.simulation.depletion = depletion;
        let cycles = cycles(&vehicle);
        let t = best_time_s(|| {
            let report = pevsize::evaluate_on(black_box(&vehicle), &cycles).unwrap();
            report.cycles.len() as f64
        });
        println!(
            "{label:<28} {:>12.2} {:>10.1} {goal:>8.0}",
            t * 1e6,
            t / glider_s
        );
    }
    println!();
    println!("{:<28} {:>12}", "per cycle step", "ns");
    let hrv = load("hrv.toml");
    println!(
        "{:<28} {:>12.1}",
        "conventional (HR-V)",
        per_step_ns(&hrv, 0.0, Control::Default)
    );
    println!(
        "{:<28} {:>12.1}",
        "  map engine",
        per_step_ns(&load("hrv_map.toml"), 0.0, Control::Default)
    );
    let bev = load("bev_6to1.toml");
    let soc_max = bev
        .powertrain
        .as_ref()
        .unwrap()
        .storage()
        .unwrap()
        .window
        .max;
    println!(
        "{:<28} {:>12.1}",
        "BEV 6:1",
        per_step_ns(&bev, soc_max, Control::Default)
    );
    let phev = load("phev.toml");
    let hybrid = phev.powertrain.as_ref().unwrap().hybrid().unwrap();
    println!(
        "{:<28} {:>12.1}",
        "PHEV ECMS charge-sustaining",
        per_step_ns(&phev, hybrid.cs_soc_target, Control::Default)
    );
    println!(
        "{:<28} {:>12.1}",
        "  balanced CS runs",
        balanced_cs_step_ns(&phev)
    );
    println!(
        "{:<28} {:>12.1}",
        "glider wheels",
        glider_s * 1e9 / glider_forces.iter().map(|f| f.terms().len()).sum::<usize>() as f64
    );
}
