//! Whole-vehicle evaluation: performance (§9) and the procedure's cycles
//! (§7, §13, §14) with their weighting (§10), as one report, for any
//! [`Powertrain`]: a hybrid (pack and engine) runs the CD/CS procedure, a
//! powertrain with a pack the one-pass consumption and the range test, an
//! engine alone one pass.

use serde::Serialize;

use crate::components::battery::SocWindow;
use crate::components::CycleForces;
use crate::error::{Error, Result};
use crate::kinematics::Scheme;
use crate::powertrain::control::Minimiser;
use crate::powertrain::{Control, Pass, Powertrain, Storage, TraceMisses};
use crate::procedure::{weighted_range, weighted_sum, PreparedCycle};
use crate::requirement::RequirementCheck;
use crate::sim::depletion::{PassRecorder, RecordedPass};
use crate::sim::hybrid::{self, HybridCycleReport, UfInputs};
use crate::sim::label::{self, LabelReport};
use crate::sim::performance::{self, Performance};
use crate::sim::phases::{PhaseEnergy, PhaseReport, PhaseSplit};
use crate::sim::range;
use crate::units::{mpg_from_l_per_100km, wh_per_km};
use crate::vehicle::{MassBreakdown, Vehicle};

/// Share of a cycle's wheel energy a design may miss and still follow it,
/// % (a sweep's default `max_trace_miss_pct`).
pub const DEFAULT_MAX_TRACE_MISS_PCT: f64 = 5.0;

/// Results of one cycle, in report units.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[non_exhaustive]
pub struct CycleReport {
    /// Distance, km.
    pub distance_km: f64,
    /// Total energy: fuel + AC electricity, Wh/km.
    pub energy_wh_per_km: f64,
    /// WTW GHG, g CO2e/km.
    pub ghg_g_per_km: f64,
    /// Range (full tank, or the §13 range test), km.
    pub range_km: f64,
    /// Fuel figures (vehicles with an engine).
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub fuel: Option<FuelCycleReport>,
    /// Electricity figures (vehicles with a battery).
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub electric: Option<ElectricCycleReport>,
    /// Hybrid figures: CD and CS runs and their UF weighting.
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub hybrid: Option<HybridCycleReport>,
    /// Steps the powertrain could not follow.
    pub trace_miss_steps: usize,
    /// Energy not delivered at the wheels on those steps, Wh.
    pub trace_miss_energy_wh: f64,
    /// Largest power deficit at the wheels, kW.
    pub trace_miss_max_deficit_kw: f64,
    /// Wheel energy not delivered, % of the propulsion energy the passes
    /// run demanded at the wheels.
    pub trace_miss_energy_pct: f64,
    /// Whether no step needed a machine beyond its speed limit.
    pub drivable: bool,
    /// The procedure's phases of this cycle, from this run (a hybrid's
    /// balanced CS result has none).
    #[serde(
        skip_serializing_if = "Vec::is_empty",
        serialize_with = "crate::report::named_map"
    )]
    pub phases: Vec<(String, PhaseReport)>,
}

/// Fuel results of one cycle.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[non_exhaustive]
pub struct FuelCycleReport {
    /// Fuel mass, kg.
    pub fuel_kg: f64,
    /// Fuel volume, L.
    pub fuel_l: f64,
    /// Fuel energy, Wh/km.
    pub fuel_wh_per_km: f64,
    /// L/100 km.
    pub fuel_l_per_100km: f64,
    /// US mpg.
    pub mpg: f64,
    /// Fuelled shaft work (accessories and slip included) over fuel energy.
    pub engine_mean_efficiency: f64,
    /// Share of propulsion time in each gear, %.
    pub gear_share_pct: Vec<f64>,
    /// Fuelled shaft work per distance, Wh/km (for weighting the efficiency).
    #[serde(skip)]
    pub shaft_wh_per_km: f64,
}

/// Electricity results of one cycle.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[non_exhaustive]
pub struct ElectricCycleReport {
    /// Net chemical energy drawn from the cells, Wh/km.
    pub electricity_dc_wh_per_km: f64,
    /// The same at the wall (DC / charger efficiency), Wh/km.
    pub electricity_ac_wh_per_km: f64,
    /// SOC at the start of the pass.
    pub soc_start: f64,
    /// SOC at the end of the pass.
    pub soc_end: f64,
    /// Steps that needed the motor above its maximum speed.
    pub over_speed_steps: usize,
    /// Steps limited by the battery.
    pub battery_limited_steps: usize,
}

/// The 4-cycle weighted figures.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[non_exhaustive]
pub struct WeightedReport {
    /// Total energy (fuel + AC electricity), Wh/km.
    pub energy_wh_per_km: f64,
    /// WTW GHG, g CO2e/km.
    pub ghg_g_per_km: f64,
    /// 1/Σ(w/range), km.
    pub range_km: f64,
    /// Fuel figures.
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub fuel: Option<WeightedFuel>,
    /// Electricity figures.
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub electric: Option<WeightedElectric>,
    /// Hybrid figures.
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub hybrid: Option<WeightedHybrid>,
}

/// Weighted hybrid figures (4-cycle weights on the UF-weighted per-km values).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[non_exhaustive]
pub struct WeightedHybrid {
    /// UF-weighted fuel, Wh/km.
    pub uf_fuel_wh_per_km: f64,
    /// UF-weighted DC electricity, Wh/km.
    pub uf_electricity_dc_wh_per_km: f64,
    /// UF-weighted AC electricity, Wh/km.
    pub uf_electricity_ac_wh_per_km: f64,
    /// UF-weighted total energy, Wh/km.
    pub uf_total_wh_per_km: f64,
    /// UF-weighted WTW GHG, g CO2e/km.
    pub uf_ghg_g_per_km: f64,
    /// CS fuel, Wh/km.
    pub cs_fuel_wh_per_km: f64,
    /// CS mpg from the weighted CS consumption.
    pub cs_mpg: f64,
    /// 1/Σ(w/total range), km.
    pub total_range_km: f64,
}

/// Weighted fuel figures.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[non_exhaustive]
pub struct WeightedFuel {
    /// Fuel energy, Wh/km.
    pub fuel_wh_per_km: f64,
    /// L/100 km.
    pub fuel_l_per_100km: f64,
    /// US mpg from the weighted consumption.
    pub mpg: f64,
    /// Ratio of weighted shaft and fuel energies.
    pub engine_mean_efficiency: f64,
}

/// Weighted electricity figures.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[non_exhaustive]
pub struct WeightedElectric {
    /// DC (chemical) electricity, Wh/km.
    pub electricity_dc_wh_per_km: f64,
    /// AC (wall) electricity, Wh/km.
    pub electricity_ac_wh_per_km: f64,
}

/// Everything `pevsize simulate` reports about a vehicle.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[non_exhaustive]
pub struct VehicleReport {
    /// Vehicle name.
    pub vehicle: String,
    /// Discretisation scheme used.
    pub scheme: Scheme,
    /// Mass breakdown, kg.
    pub mass_kg: MassBreakdown,
    /// Wide-open-throttle performance.
    pub performance: Performance,
    /// Per-cycle results, in order.
    #[serde(serialize_with = "crate::report::named_map")]
    pub cycles: Vec<(String, CycleReport)>,
    /// Weighted figures (only when the cycles are the 4-cycle).
    pub weighted: Option<WeightedReport>,
    /// The procedure's label figures (a standard procedure other than
    /// EcoCAR, evaluated over its own cycles).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub label: Option<LabelReport>,
    /// Requirement checks (only with the 4-cycle).
    #[serde(serialize_with = "crate::report::named_map_opt")]
    pub requirements: Option<Vec<(String, RequirementCheck)>>,
    /// Warnings (test mass above GVWR, …).
    pub warnings: Vec<String>,
}

/// Evaluates performance and the vehicle's procedure, prepared for its
/// scheme and step (requirements are checked by `metrics::evaluate`).
pub fn evaluate<P: Powertrain>(vehicle: &Vehicle<P>) -> Result<VehicleReport> {
    let sim = &vehicle.simulation;
    evaluate_on(vehicle, &vehicle.procedure.prepare(sim.scheme, sim.dt_s)?)
}

/// Evaluates performance and `cycles` (weighted when every cycle carries a
/// weight). Requirement checks are left empty.
pub fn evaluate_on<P: Powertrain>(
    vehicle: &Vehicle<P>,
    cycles: &[PreparedCycle],
) -> Result<VehicleReport> {
    let Some(powertrain) = &vehicle.powertrain else {
        return Err(Error::invalid(
            "engine",
            "the vehicle has no [engine] or [motor] to simulate (`pevsize wheels` analyses a glider)",
        ));
    };
    let performance = performance(vehicle, powertrain);
    let reports: Vec<(String, CycleReport)> = cycles
        .iter()
        .map(|cycle| {
            Ok((
                cycle.name.clone(),
                cycle_report(vehicle, powertrain, cycle)?,
            ))
        })
        .collect::<Result<_>>()?;
    let weighted = (!reports.is_empty() && cycles.iter().all(|c| c.weight > 0.0))
        .then(|| weighted_report(cycles, &reports));
    let procedure = &vehicle.procedure;
    let label = procedure
        .label
        .as_ref()
        .filter(|_| procedure.is_prepared_as(cycles))
        .map(|l| {
            let charger_efficiency = powertrain.storage().map_or(1.0, |s| s.charger_efficiency);
            let (fuel, name) = (&vehicle.fuel, procedure.name.as_str());
            label::report(
                l,
                name,
                &reports,
                weighted.as_ref(),
                fuel,
                charger_efficiency,
            )
        });
    Ok(VehicleReport {
        vehicle: vehicle.name.clone(),
        scheme: vehicle.simulation.scheme,
        mass_kg: vehicle.mass,
        performance,
        cycles: reports,
        weighted,
        label,
        requirements: None,
        warnings: vehicle.warnings(),
    })
}

/// Wide-open-throttle performance of `powertrain` in `vehicle`.
pub fn performance<P: Powertrain>(vehicle: &Vehicle<P>, powertrain: &P) -> Performance {
    performance::evaluate(
        powertrain,
        &vehicle.glider,
        vehicle.test_mass_kg(),
        &vehicle.performance_test,
    )
}

fn cycle_report<P: Powertrain>(
    vehicle: &Vehicle<P>,
    pt: &P,
    cycle: &PreparedCycle,
) -> Result<CycleReport> {
    let forces = cycle.forces(&vehicle.glider);
    let mut phases = PhaseSplit::new(&cycle.phases);
    if pt.hybrid().is_some() {
        hybrid_cycle(vehicle, pt, &forces)
    } else if pt.storage().is_some() {
        electric_cycle(vehicle, pt, &forces, &mut phases)
    } else {
        Ok(conventional_cycle(vehicle, pt, &forces, &mut phases))
    }
}

/// The pass a cycle report or trace runs first: from the top of the pack's
/// window (a hybrid: the CS target) with the powertrain's default control.
pub fn default_pass<P: Powertrain>(vehicle: &Vehicle<P>, pt: &P) -> Pass {
    let soc_start = match (pt.hybrid(), pt.storage()) {
        (Some(h), _) => h.cs_soc_target,
        (None, Some(s)) => s.window.max,
        (None, None) => 0.0,
    };
    vehicle.pass(soc_start, Control::Default)
}

fn conventional_cycle<P: Powertrain>(
    vehicle: &Vehicle<P>,
    pt: &P,
    forces: &CycleForces,
    phases: &mut PhaseSplit<'_>,
) -> CycleReport {
    let pass = default_pass(vehicle, pt);
    // Without phases to split, a no-op observer lets the cycle loop skip
    // building each step's record (about 5 ns a step).
    let t = if phases.is_empty() {
        pt.run_pass(forces, &pass, |_| {})
    } else {
        pt.run_pass(forces, &pass, |r| phases.observe(r))
    };
    let distance_m = forces.kinematics().distance_m();
    let fuel = vehicle.fuel.use_over(t.fuel_j, distance_m);
    let propulsion_s: f64 = t.gear_time_s.iter().sum();
    let gears = pt.gear_count();
    CycleReport {
        energy_wh_per_km: fuel.fuel_wh_per_km,
        ghg_g_per_km: fuel.ghg_g_per_km,
        range_km: fuel.range_km,
        fuel: Some(FuelCycleReport {
            fuel_kg: fuel.fuel_kg,
            fuel_l: fuel.fuel_l,
            fuel_wh_per_km: fuel.fuel_wh_per_km,
            fuel_l_per_100km: fuel.fuel_l_per_100km,
            mpg: fuel.mpg,
            engine_mean_efficiency: t.shaft_j / t.fuel_j,
            gear_share_pct: t.gear_time_s[..gears]
                .iter()
                .map(|s| 100.0 * s / propulsion_s)
                .collect(),
            shaft_wh_per_km: wh_per_km(t.shaft_j, distance_m),
        }),
        phases: phases.reports(PhaseEnergy::Fuel(&vehicle.fuel)),
        ..CycleReport::empty(distance_m).with_misses(&t.misses, true, t.demand_j)
    }
}

fn electric_cycle<P: Powertrain>(
    vehicle: &Vehicle<P>,
    pt: &P,
    forces: &CycleForces,
    phases: &mut PhaseSplit<'_>,
) -> Result<CycleReport> {
    let storage = pt.storage().unwrap_or(Storage {
        window: SocWindow { min: 0.0, max: 1.0 },
        charger_efficiency: 1.0,
        nominal_energy_j: 0.0,
    });
    let pass = default_pass(vehicle, pt);
    let mut recorder = PassRecorder::new(forces, pass.soc_start);
    let t = pt.run_pass(forces, &pass, |r| {
        phases.observe(r);
        recorder.observe(r);
    });
    let consumption = RecordedPass {
        totals: t,
        recorder,
    };
    let method = vehicle.simulation.depletion;
    let range_m = range::range_m(
        pt,
        forces,
        &pass,
        storage.window.min,
        method,
        Some(consumption),
    )?;
    let distance_m = forces.kinematics().distance_m();
    let dc = wh_per_km(t.chemical_j, distance_m);
    let ac = dc / storage.charger_efficiency;
    Ok(CycleReport {
        energy_wh_per_km: ac,
        ghg_g_per_km: ac * vehicle.grid_ghg_g_per_kwh / 1000.0,
        range_km: range_m / 1000.0,
        electric: Some(ElectricCycleReport {
            electricity_dc_wh_per_km: dc,
            electricity_ac_wh_per_km: ac,
            soc_start: pass.soc_start,
            soc_end: t.soc_end,
            over_speed_steps: t.over_speed_steps,
            battery_limited_steps: t.battery_limited_steps,
        }),
        phases: phases.reports(PhaseEnergy::Electric {
            charger_efficiency: storage.charger_efficiency,
            grid_ghg_g_per_kwh: vehicle.grid_ghg_g_per_kwh,
        }),
        ..CycleReport::empty(distance_m).with_misses(&t.misses, t.over_speed_steps == 0, t.demand_j)
    })
}

fn hybrid_cycle<P: Powertrain>(
    vehicle: &Vehicle<P>,
    pt: &P,
    forces: &CycleForces,
) -> Result<CycleReport> {
    let (mass, r_w) = (vehicle.test_mass_kg(), vehicle.glider.wheel_radius_m);
    let method = vehicle.simulation.depletion;
    let distance_m = forces.kinematics().distance_m();
    let runs = hybrid::cycle_runs(pt, forces, mass, r_w, method, Minimiser::FewCandidates)?;
    let Some((cd, cs)) = runs else {
        return Ok(CycleReport::empty(distance_m));
    };
    let fuel = &vehicle.fuel;
    let inputs = UfInputs {
        charger_efficiency: pt.storage().map_or(1.0, |s| s.charger_efficiency),
        fuel_ghg_g_per_kwh: fuel.wtw_ghg_g_per_kwh,
        grid_ghg_g_per_kwh: vehicle.grid_ghg_g_per_kwh,
        fuel_j_per_l: fuel.lhv_mj_per_kg * 1e6 * fuel.density_kg_per_l,
        tank_l: fuel.tank_l,
    };
    let report = HybridCycleReport::new(&cd, &cs, &inputs);
    let mut misses = cd.misses;
    misses.merge(&cs.first.misses);
    let demand_j = cd.demand_j + cs.first.demand_j;
    Ok(CycleReport {
        energy_wh_per_km: report.uf_total_wh_per_km,
        ghg_g_per_km: report.uf_ghg_g_per_km,
        range_km: report.total_range_km,
        hybrid: Some(report),
        ..CycleReport::empty(distance_m).with_misses(&misses, true, demand_j)
    })
}

impl CycleReport {
    fn empty(distance_m: f64) -> Self {
        CycleReport {
            distance_km: distance_m / 1000.0,
            energy_wh_per_km: 0.0,
            ghg_g_per_km: 0.0,
            range_km: 0.0,
            fuel: None,
            electric: None,
            hybrid: None,
            trace_miss_steps: 0,
            trace_miss_energy_wh: 0.0,
            trace_miss_max_deficit_kw: 0.0,
            trace_miss_energy_pct: 0.0,
            drivable: true,
            phases: Vec::new(),
        }
    }

    /// Whether the design followed the cycle: no machine above its speed
    /// limit and at most [`DEFAULT_MAX_TRACE_MISS_PCT`] of the wheel energy
    /// missed.
    pub fn followed(&self) -> bool {
        self.drivable && self.trace_miss_energy_pct <= DEFAULT_MAX_TRACE_MISS_PCT
    }

    /// The misses of the passes run, whose propulsion steps demanded
    /// `demand_j` at the wheels (the share is of that demand: a hybrid's
    /// CD passes and CS run together).
    fn with_misses(mut self, misses: &TraceMisses, drivable: bool, demand_j: f64) -> Self {
        self.trace_miss_steps = misses.steps;
        self.trace_miss_energy_wh = misses.energy_j / 3600.0;
        self.trace_miss_max_deficit_kw = misses.max_deficit_w / 1000.0;
        if demand_j > 0.0 {
            self.trace_miss_energy_pct = 100.0 * self.trace_miss_energy_wh * 3600.0 / demand_j;
        }
        self.drivable = drivable;
        self
    }
}

/// The 4-cycle weighting of per-cycle reports (docs/model.md §10).
fn weighted_report(cycles: &[PreparedCycle], reports: &[(String, CycleReport)]) -> WeightedReport {
    let pairs = || {
        cycles
            .iter()
            .map(|c| c.weight)
            .zip(reports.iter().map(|(_, r)| r))
    };
    let sum = |get: &dyn Fn(&CycleReport) -> f64| weighted_sum(pairs().map(|(w, r)| (w, get(r))));
    let fuel_sum = |get: fn(&FuelCycleReport) -> f64| sum(&|r| r.fuel.as_ref().map_or(0.0, get));
    let fuel = reports.iter().all(|(_, r)| r.fuel.is_some()).then(|| {
        let fuel_wh_per_km = fuel_sum(|f| f.fuel_wh_per_km);
        let fuel_l_per_100km = fuel_sum(|f| f.fuel_l_per_100km);
        WeightedFuel {
            fuel_wh_per_km,
            fuel_l_per_100km,
            mpg: mpg_from_l_per_100km(fuel_l_per_100km),
            engine_mean_efficiency: fuel_sum(|f| f.shaft_wh_per_km) / fuel_wh_per_km,
        }
    });
    let electric_sum =
        |get: fn(&ElectricCycleReport) -> f64| sum(&|r| r.electric.as_ref().map_or(0.0, get));
    let electric = reports
        .iter()
        .all(|(_, r)| r.electric.is_some())
        .then(|| WeightedElectric {
            electricity_dc_wh_per_km: electric_sum(|e| e.electricity_dc_wh_per_km),
            electricity_ac_wh_per_km: electric_sum(|e| e.electricity_ac_wh_per_km),
        });
    let hybrid_sum =
        |get: fn(&HybridCycleReport) -> f64| sum(&|r| r.hybrid.as_ref().map_or(0.0, get));
    let hybrid = reports.iter().all(|(_, r)| r.hybrid.is_some()).then(|| {
        let cs_l_per_100km = hybrid_sum(|h| h.cs_fuel_l_per_100km);
        WeightedHybrid {
            uf_fuel_wh_per_km: hybrid_sum(|h| h.uf_fuel_wh_per_km),
            uf_electricity_dc_wh_per_km: hybrid_sum(|h| h.uf_electricity_dc_wh_per_km),
            uf_electricity_ac_wh_per_km: hybrid_sum(|h| h.uf_electricity_ac_wh_per_km),
            uf_total_wh_per_km: hybrid_sum(|h| h.uf_total_wh_per_km),
            uf_ghg_g_per_km: hybrid_sum(|h| h.uf_ghg_g_per_km),
            cs_fuel_wh_per_km: hybrid_sum(|h| h.cs_fuel_wh_per_km),
            cs_mpg: mpg_from_l_per_100km(cs_l_per_100km),
            total_range_km: weighted_range(
                pairs().map(|(w, r)| (w, r.hybrid.as_ref().map_or(0.0, |h| h.total_range_km))),
            ),
        }
    });
    WeightedReport {
        energy_wh_per_km: sum(&|r| r.energy_wh_per_km),
        ghg_g_per_km: sum(&|r| r.ghg_g_per_km),
        range_km: weighted_range(pairs().map(|(w, r)| (w, r.range_km))),
        fuel,
        electric,
        hybrid,
    }
}
