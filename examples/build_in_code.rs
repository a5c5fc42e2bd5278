//! Build a car in code — no vehicle file — and check it against the same
//! car loaded from `vehicles/hrv.toml`.
//!
//! The components are values: a Willans engine, a stepped gearbox and the
//! conventional powertrain around them. [`Conventional::new`] derives the
//! clutch launch speed (the engine's peak-torque speed) and
//! [`Vehicle::builder`] the mass breakdown (glider + engine + gearbox +
//! full tank), exactly as the file loader does.
//!
//!     cargo run --release --example build_in_code

use std::path::Path;

use pevsize::components::engine::{Engine, WillansEngine, WillansParams};
use pevsize::components::polynomial::Polynomial;
use pevsize::components::transmission::Gearbox;
use pevsize::powertrain::{AnyPowertrain, Conventional};
use pevsize::units::{M3_PER_L, PA_PER_BAR, RADPS_PER_RPM};
use pevsize::vehicle::Simulation;
use pevsize::{Error, Vehicle};

const HRV: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/vehicles/hrv.toml");

/// The Honda R18A with the "generic 100 kW SI engine" Willans coefficients.
fn r18a() -> Result<WillansEngine, Error> {
    let p_loss_bar = [1.0409, 0.0926, 0.0049];
    WillansEngine::new(WillansParams {
        displacement_m3: 1.799 * M3_PER_L,
        stroke_m: 87.3 / 1000.0,
        idle_speed_radps: 750.0 * RADPS_PER_RPM,
        max_speed_radps: 6700.0 * RADPS_PER_RPM,
        pma_max_pa: 32.8 * PA_PER_BAR,
        torque_cap_nm: f64::INFINITY,
        e: Polynomial::new("e", vec![0.361, 0.00999, -0.00019])?,
        p_loss_pa: Polynomial::new("p_loss", p_loss_bar.map(|c| c * PA_PER_BAR).to_vec())?,
        mass_kg: 101.0,
    })
}

fn main() -> Result<(), Error> {
    let gearbox = Gearbox::stepped(
        &[3.642, 1.885, 1.361, 1.024, 0.830, 0.686],
        4.705,
        1.0,
        0.95,
        66.3,
    )?;
    let simulation = Simulation::default(); // midpoint, economy shift, idle fuel, cut-off
    let accessory_w = 8000.0; // the study's mechanical accessory load
    let powertrain = Conventional::new(
        r18a()?,
        gearbox,
        accessory_w,
        simulation.conventional_control(),
    );
    let car = Vehicle::builder("HR-V built in code", Vehicle::ecocar_glider().glider)
        .simulation(simulation)
        .powertrain(powertrain)
        .build();

    let pt = car.powertrain.as_ref().expect("a powertrain was given");
    let peaks = pt.engine.peaks();
    println!("{}: test mass {:.1} kg", car.name, car.test_mass_kg());
    println!(
        "  peak torque {:.1} N·m at {:.0} rpm: the clutch launches at {:.0} rpm",
        peaks.torque_nm,
        peaks.torque_speed_radps / RADPS_PER_RPM,
        pt.launch_speed_radps / RADPS_PER_RPM
    );
    let report = pevsize::evaluate(&car)?;
    let weighted = report.weighted.as_ref().expect("the 4-cycle is weighted");
    println!(
        "  {:.1} Wh/km weighted, 0-60 mph in {:.2} s",
        weighted.energy_wh_per_km,
        report.performance.accel_0_60_mph_s.unwrap_or(f64::NAN)
    );

    // The same car from its file: the same masses, launch speed and figures.
    let file = Vehicle::from_file(Path::new(HRV))?;
    let Some(AnyPowertrain::Conventional(file_pt)) = &file.powertrain else {
        panic!("hrv.toml is a conventional car");
    };
    assert_eq!(car.mass, file.mass);
    assert_eq!(pt.launch_speed_radps, file_pt.launch_speed_radps);
    let from_file = pevsize::evaluate(&file)?;
    let file_weighted = from_file
        .weighted
        .as_ref()
        .expect("the 4-cycle is weighted");
    let relative = weighted.energy_wh_per_km / file_weighted.energy_wh_per_km - 1.0;
    assert!(relative.abs() < 1e-12, "{relative}");
    println!("  the same as {} from its file", file.name);
    Ok(())
}

#[test]
fn runs() -> Result<(), Error> {
    main()
}
