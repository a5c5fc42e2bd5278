//! The "at the wheels" analysis of a glider (docs/model.md §4): propulsion and
//! braking energy, average positive power, peak power and tractive force per
//! cycle, the 4-cycle `weighted` and `max` columns, and the two requirement
//! powers of the EcoCAR report (smooth 0→V acceleration, grade at GVWR).

use serde::Serialize;

use crate::components::{CycleForces, RoadLoad};
use crate::cycle::DriveCycle;
use crate::error::Result;
use crate::kinematics::{Kinematics, Scheme, StepKind};
use crate::powertrain::Powertrain;
use crate::units::{wh_per_km, MPS_PER_KPH, MPS_PER_MPH};
use crate::vehicle::Vehicle;

/// One column of the §4 table (one cycle, or the weighted/max aggregate).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
#[non_exhaustive]
pub struct WheelEnergy {
    /// Propulsion energy at the wheels per distance, Wh/km.
    pub propulsion_wh_per_km: f64,
    /// Braking energy at the wheels per distance, Wh/km.
    pub braking_wh_per_km: f64,
    /// Propulsion minus braking, Wh/km.
    pub net_wh_per_km: f64,
    /// Propulsion energy over the cycle duration, kW.
    pub avg_positive_power_kw: f64,
    /// Highest propulsion-step wheel power, kW.
    pub peak_power_kw: f64,
    /// Highest propulsion-step tractive force, kN.
    pub peak_tractive_force_kn: f64,
    /// Share of samples at standstill, %.
    pub idle_pct: f64,
    /// Cycle distance, km.
    pub distance_km: f64,
}

impl WheelEnergy {
    /// Evaluates the wheel-energy rows of one cycle at test mass `mass_kg`.
    pub fn of_cycle(forces: &CycleForces, mass_kg: f64) -> Self {
        let sums = WheelSums::of_cycle(forces, mass_kg);
        let kin = forces.kinematics();
        let distance_m = kin.distance_m();
        let propulsion_wh_per_km = wh_per_km(sums.propulsion_j, distance_m);
        let braking_wh_per_km = wh_per_km(sums.braking_j, distance_m);
        WheelEnergy {
            propulsion_wh_per_km,
            braking_wh_per_km,
            net_wh_per_km: propulsion_wh_per_km - braking_wh_per_km,
            avg_positive_power_kw: sums.propulsion_j / kin.duration_s() / 1000.0,
            peak_power_kw: sums.peak_power_w / 1000.0,
            peak_tractive_force_kn: sums.peak_force_n / 1000.0,
            idle_pct: kin.idle_pct(),
            distance_km: distance_m / 1000.0,
        }
    }

    /// Applies `f` to each row across `columns`, row by row.
    fn combine(columns: &[WheelEnergy], f: impl Fn(&mut dyn Iterator<Item = f64>) -> f64) -> Self {
        let row = |get: fn(&WheelEnergy) -> f64| f(&mut columns.iter().map(get));
        WheelEnergy {
            propulsion_wh_per_km: row(|c| c.propulsion_wh_per_km),
            braking_wh_per_km: row(|c| c.braking_wh_per_km),
            net_wh_per_km: row(|c| c.net_wh_per_km),
            avg_positive_power_kw: row(|c| c.avg_positive_power_kw),
            peak_power_kw: row(|c| c.peak_power_kw),
            peak_tractive_force_kn: row(|c| c.peak_tractive_force_kn),
            idle_pct: row(|c| c.idle_pct),
            distance_km: row(|c| c.distance_km),
        }
    }

    /// Σ w·x over the columns, for every row (as the EcoCAR report does).
    pub fn weighted(columns: &[WheelEnergy], weights: &[f64]) -> Self {
        Self::combine(columns, |values| {
            values.zip(weights).map(|(x, w)| w * x).sum()
        })
    }

    /// Row-wise maximum over the columns (the sizing value for peak rows).
    pub fn max(columns: &[WheelEnergy]) -> Self {
        Self::combine(columns, |values| values.fold(f64::NEG_INFINITY, f64::max))
    }
}

/// Raw sums of a cycle at the wheels (SI).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[non_exhaustive]
pub struct WheelSums {
    /// Σ P·Δt over propulsion steps, J.
    pub propulsion_j: f64,
    /// Σ |P|·Δt over braking steps, J.
    pub braking_j: f64,
    /// Largest propulsion wheel power, W.
    pub peak_power_w: f64,
    /// Largest propulsion tractive force, N.
    pub peak_force_n: f64,
}

impl WheelSums {
    /// Sums one cycle's wheel energy at test mass `mass_kg`.
    pub fn of_cycle(forces: &CycleForces, mass_kg: f64) -> Self {
        let mut sums = WheelSums::default();
        for (step, kind, force_n) in forces.steps_at(mass_kg) {
            let power_w = force_n * step.speed_mps;
            match kind {
                StepKind::Propulsion => {
                    sums.propulsion_j += power_w * step.dt_s;
                    sums.peak_power_w = sums.peak_power_w.max(power_w);
                    sums.peak_force_n = sums.peak_force_n.max(force_n);
                }
                StepKind::Braking => sums.braking_j += power_w.abs() * step.dt_s,
                StepKind::Standstill => {}
            }
        }
        sums
    }
}

/// Average wheel power of a smooth acceleration 0→`speed_mps` in `time_s`
/// along v(t) = V·(t/T)^0.5, sampled every `dt_s` and evaluated through
/// `scheme`: Σ propulsion P·Δt / T, W.
pub fn smooth_acceleration_power_w(
    road_load: &impl RoadLoad,
    mass_kg: f64,
    scheme: Scheme,
    speed_mps: f64,
    time_s: f64,
    dt_s: f64,
) -> Result<f64> {
    const EXPONENT: f64 = 0.5;
    let samples = (time_s / dt_s).round().max(1.0) as usize;
    let time: Vec<f64> = (0..=samples)
        .map(|i| time_s * i as f64 / samples as f64)
        .collect();
    let speed = time
        .iter()
        .map(|t| speed_mps * (t / time_s).powf(EXPONENT))
        .collect();
    let profile = DriveCycle::new("smooth acceleration", time, speed, None)?;
    let forces = CycleForces::new(Kinematics::new(&profile, scheme).into(), road_load);
    Ok(WheelSums::of_cycle(&forces, mass_kg).propulsion_j / time_s)
}

/// Wheel power to hold `grade` (rise/run) at `speed_mps` at the GVWR, W.
pub fn grade_holding_power_w(road_load: &impl RoadLoad, grade: f64, speed_mps: f64) -> f64 {
    let angle = grade.atan();
    road_load.resistance_n(road_load.gvwr_kg(), speed_mps, angle.sin(), angle.cos()) * speed_mps
}

/// The EcoCAR report's requirement powers at the wheels, kW.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[non_exhaustive]
pub struct RequirementPowers {
    /// Smooth 0→60 mph in 11 s, average wheel power, kW.
    pub accel_0_60_mph_11s: f64,
    /// 3.5 % grade at 60 mph at GVWR, kW.
    pub grade_3_5pct_60mph_gvwr: f64,
    /// Smooth 0→100 km/h in 11 s, average wheel power, kW.
    pub accel_0_100_kph_11s: f64,
    /// 3.5 % grade at 100 km/h at GVWR, kW.
    pub grade_3_5pct_100kph_gvwr: f64,
}

impl RequirementPowers {
    /// Evaluates the four requirement powers for a road load at test mass
    /// `mass_kg`, with the vehicle's scheme and step `dt_s` (1 s by default).
    pub fn evaluate(
        road_load: &impl RoadLoad,
        mass_kg: f64,
        scheme: Scheme,
        dt_s: f64,
    ) -> Result<Self> {
        const ACCEL_TIME_S: f64 = 11.0;
        const GRADE: f64 = 0.035;
        let (v60, v100) = (60.0 * MPS_PER_MPH, 100.0 * MPS_PER_KPH);
        let accel_kw = |v| -> Result<f64> {
            Ok(
                smooth_acceleration_power_w(road_load, mass_kg, scheme, v, ACCEL_TIME_S, dt_s)?
                    / 1000.0,
            )
        };
        Ok(RequirementPowers {
            accel_0_60_mph_11s: accel_kw(v60)?,
            grade_3_5pct_60mph_gvwr: grade_holding_power_w(road_load, GRADE, v60) / 1000.0,
            accel_0_100_kph_11s: accel_kw(v100)?,
            grade_3_5pct_100kph_gvwr: grade_holding_power_w(road_load, GRADE, v100) / 1000.0,
        })
    }
}

/// The whole §4 analysis of a glider over the 4-cycle.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[non_exhaustive]
pub struct WheelsReport {
    /// Scheme used.
    pub scheme: Scheme,
    /// One column per sub-cycle, in 4-cycle order, with its name.
    #[serde(serialize_with = "crate::report::named_map")]
    pub cycles: Vec<(String, WheelEnergy)>,
    /// Σ w·x over the sub-cycles.
    pub weighted: WheelEnergy,
    /// Row-wise maximum over the sub-cycles.
    pub max: WheelEnergy,
    /// Requirement powers, kW.
    pub requirement_power_kw: RequirementPowers,
}

/// The §4 "at the wheels" analysis of `vehicle`'s glider at test mass over
/// its procedure's cycles (the 4-cycle by default): one column per cycle,
/// the weighted and max columns, and the requirement powers.
pub fn wheels_report<P: Powertrain>(vehicle: &Vehicle<P>) -> Result<WheelsReport> {
    let mass_kg = vehicle.test_mass_kg();
    let (scheme, dt_s) = (vehicle.simulation.scheme, vehicle.simulation.dt_s);
    let prepared = vehicle.procedure.prepare(scheme, dt_s)?;
    let weights: Vec<f64> = prepared.iter().map(|c| c.weight).collect();
    let cycles: Vec<(String, WheelEnergy)> = prepared
        .into_iter()
        .map(|c| {
            let forces = CycleForces::new(c.kinematics, &vehicle.glider);
            (c.name, WheelEnergy::of_cycle(&forces, mass_kg))
        })
        .collect();
    let columns: Vec<WheelEnergy> = cycles.iter().map(|(_, e)| *e).collect();
    Ok(WheelsReport {
        scheme,
        weighted: WheelEnergy::weighted(&columns, &weights),
        max: WheelEnergy::max(&columns),
        requirement_power_kw: RequirementPowers::evaluate(
            &vehicle.glider,
            mass_kg,
            scheme,
            dt_s.unwrap_or(1.0),
        )?,
        cycles,
    })
}
