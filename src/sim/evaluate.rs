//! Whole-vehicle evaluation: performance (§9), cycle energy (§7) with the
//! 4-cycle weighting (§10) and the requirement checks (§15), as one report.

use serde::Serialize;

use crate::components::transmission::Transmission;
use crate::components::CycleForces;
use crate::error::Result;
use crate::kinematics::Kinematics;
use crate::kinematics::Scheme;
use crate::metrics::{
    mpg_from_l_per_100km, weighted_range, weighted_sum, RequirementCheck, RequirementValues,
};
use crate::powertrain::{Conventional, ConventionalTotals, Powertrain};
use crate::sim::performance::{self, Performance};
use crate::sim::PreparedCycle;
use crate::vehicle::{MassBreakdown, Vehicle};

/// Results of one cycle, in report units.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CycleReport {
    /// Distance, km.
    pub distance_km: f64,
    /// Fuel figures (vehicles with an engine).
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub fuel: Option<FuelCycleReport>,
    /// Steps the powertrain could not follow.
    pub trace_miss_steps: usize,
    /// Energy not delivered at the wheels on those steps, Wh.
    pub trace_miss_energy_wh: f64,
    /// Largest power deficit at the wheels, kW.
    pub trace_miss_max_deficit_kw: f64,
}

/// Fuel results of one cycle.
#[derive(Debug, Clone, PartialEq, Serialize)]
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
    /// WTW GHG, g CO2e/km.
    pub ghg_g_per_km: f64,
    /// Fuelled shaft work (accessories and slip included) over fuel energy.
    pub engine_mean_efficiency: f64,
    /// Range on a full tank, km.
    pub range_km: f64,
    /// Share of propulsion time in each gear, %.
    pub gear_share_pct: Vec<f64>,
}

/// The 4-cycle weighted figures.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WeightedReport {
    /// Total energy (fuel + AC electricity), Wh/km.
    pub energy_wh_per_km: f64,
    /// Fuel energy, Wh/km.
    pub fuel_wh_per_km: f64,
    /// L/100 km.
    pub fuel_l_per_100km: f64,
    /// US mpg from the weighted consumption.
    pub mpg: f64,
    /// WTW GHG, g CO2e/km.
    pub ghg_g_per_km: f64,
    /// Ratio of weighted shaft and fuel energies.
    pub engine_mean_efficiency: f64,
    /// 1/Σ(w/range), km.
    pub range_km: f64,
}

/// Everything `pevsize simulate` reports about a vehicle.
#[derive(Debug, Clone, PartialEq, Serialize)]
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
    /// Requirement checks (only with the 4-cycle).
    #[serde(serialize_with = "crate::report::named_map_opt")]
    pub requirements: Option<Vec<(String, RequirementCheck)>>,
    /// Warnings (test mass above GVWR, …).
    pub warnings: Vec<String>,
}

/// One cycle's raw totals with its preparation.
struct CycleRun<'a> {
    cycle: &'a PreparedCycle,
    totals: ConventionalTotals,
}

impl Vehicle {
    /// Evaluates the vehicle over the 4-cycle prepared for its settings.
    pub fn evaluate(&self) -> Result<VehicleReport> {
        self.evaluate_on(&self.four_cycle()?)
    }

    /// Evaluates performance and `cycles` (weighted and checked against the
    /// requirements when every cycle carries a 4-cycle weight).
    pub fn evaluate_on(&self, cycles: &[PreparedCycle]) -> Result<VehicleReport> {
        let mut report = VehicleReport {
            vehicle: self.name.clone(),
            scheme: self.simulation.scheme,
            mass_kg: self.mass,
            performance: self.performance(),
            cycles: Vec::new(),
            weighted: None,
            requirements: None,
            warnings: self.warnings(),
        };
        if let Powertrain::Conventional(conventional) = &self.powertrain {
            let runs: Vec<CycleRun> = cycles
                .iter()
                .map(|cycle| CycleRun {
                    cycle,
                    totals: self.run_conventional(conventional, &cycle.kinematics),
                })
                .collect();
            report.cycles = runs
                .iter()
                .map(|r| {
                    (
                        r.cycle.name.clone(),
                        self.conventional_cycle_report(conventional, r),
                    )
                })
                .collect();
            if cycles.iter().all(|c| c.weight > 0.0) {
                let weighted = self.weighted_report(&runs, &report.cycles);
                report.requirements = Some(self.check_requirements(&weighted, &report.performance));
                report.weighted = Some(weighted);
            }
        }
        Ok(report)
    }

    /// Wide-open-throttle performance of the powertrain (zeros for a glider).
    pub fn performance(&self) -> Performance {
        let test = self.performance_test();
        match &self.powertrain {
            Powertrain::Conventional(c) => {
                performance::evaluate(c.as_ref(), &self.glider, self.test_mass_kg(), &test)
            }
            Powertrain::Glider => Performance {
                accel_0_60_mph_s: None,
                accel_0_100_kph_s: None,
                passing_50_70_mph_s: None,
                top_speed_kph: 0.0,
                gradeability_60mph_pct: 0.0,
                sustained_grade_gvwr_pct: 0.0,
            },
        }
    }

    fn run_conventional(
        &self,
        conventional: &Conventional,
        kinematics: &std::sync::Arc<Kinematics>,
    ) -> ConventionalTotals {
        let forces = CycleForces::new(kinematics.clone(), &self.glider);
        conventional.run_cycle(
            &forces,
            self.test_mass_kg(),
            self.glider.wheel_radius_m,
            |_, _, _| {},
        )
    }

    fn conventional_cycle_report(
        &self,
        conventional: &Conventional,
        run: &CycleRun,
    ) -> CycleReport {
        let t = &run.totals;
        let distance_m = run.cycle.kinematics.distance_m();
        let fuel = self.fuel.use_over(t.fuel_j, distance_m);
        let propulsion_s: f64 = t.gear_time_s.iter().sum();
        let gears = conventional.gearbox.gear_count();
        CycleReport {
            distance_km: distance_m / 1000.0,
            fuel: Some(FuelCycleReport {
                fuel_kg: fuel.fuel_kg,
                fuel_l: fuel.fuel_l,
                fuel_wh_per_km: fuel.fuel_wh_per_km,
                fuel_l_per_100km: fuel.fuel_l_per_100km,
                mpg: fuel.mpg,
                ghg_g_per_km: fuel.ghg_g_per_km,
                engine_mean_efficiency: t.shaft_j / t.fuel_j,
                range_km: fuel.range_km,
                gear_share_pct: t.gear_time_s[..gears]
                    .iter()
                    .map(|s| 100.0 * s / propulsion_s)
                    .collect(),
            }),
            trace_miss_steps: t.misses.steps,
            trace_miss_energy_wh: t.misses.energy_j / 3600.0,
            trace_miss_max_deficit_kw: t.misses.max_deficit_w / 1000.0,
        }
    }

    fn weighted_report(
        &self,
        runs: &[CycleRun],
        reports: &[(String, CycleReport)],
    ) -> WeightedReport {
        let fuel_of = |r: &CycleReport| {
            r.fuel
                .clone()
                .expect("conventional cycles carry fuel figures")
        };
        let per = |get: fn(&FuelCycleReport) -> f64| {
            weighted_sum(
                runs.iter()
                    .zip(reports)
                    .map(|(run, (_, r))| (run.cycle.weight, get(&fuel_of(r)))),
            )
        };
        let shaft_wh_per_km = weighted_sum(runs.iter().map(|run| {
            let km = run.cycle.kinematics.distance_m() / 1000.0;
            (run.cycle.weight, run.totals.shaft_j / 3600.0 / km)
        }));
        let fuel_wh_per_km = per(|f| f.fuel_wh_per_km);
        let fuel_l_per_100km = per(|f| f.fuel_l_per_100km);
        WeightedReport {
            energy_wh_per_km: fuel_wh_per_km,
            fuel_wh_per_km,
            fuel_l_per_100km,
            mpg: mpg_from_l_per_100km(fuel_l_per_100km),
            ghg_g_per_km: per(|f| f.ghg_g_per_km),
            engine_mean_efficiency: shaft_wh_per_km / fuel_wh_per_km,
            range_km: weighted_range(
                runs.iter()
                    .zip(reports)
                    .map(|(run, (_, r))| (run.cycle.weight, fuel_of(r).range_km)),
            ),
        }
    }

    fn check_requirements(
        &self,
        weighted: &WeightedReport,
        perf: &Performance,
    ) -> Vec<(String, RequirementCheck)> {
        let values = RequirementValues {
            energy_wh_per_km: weighted.energy_wh_per_km,
            ghg_g_per_km: weighted.ghg_g_per_km,
            range_km: weighted.range_km,
            top_speed_kph: perf.top_speed_kph,
            accel_0_60_mph_s: perf.accel_0_60_mph_s,
            sustained_grade_pct: perf.sustained_grade_gvwr_pct,
        };
        self.requirements
            .check(&values)
            .iter()
            .map(|(name, check)| (name.to_string(), *check))
            .collect()
    }
}
