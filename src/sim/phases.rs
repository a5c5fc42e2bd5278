//! Phase results (docs/model.md §1, §10): the parts of one cycle run that a
//! procedure reports separately — the WLTC's low … extra-high phases, the
//! NEDC's ECE and EUDC parts. A phase is not run on its own: its sums are
//! those of its steps of the one pass over the whole cycle, added up as the
//! runner adds up the pass, so the phases' results weighted by their
//! distances add up to the whole cycle's (the junction steps, at rest,
//! included). For passes without engine-start fuel (the one-pass
//! powertrains: conventional, electric).

use serde::Serialize;

use crate::components::fuel::Fuel;
use crate::powertrain::{CycleTotals, StepRecord};
use crate::procedure::PreparedPhase;
use crate::units::{mpg_from_l_per_100km, wh_per_km};

/// The results of one phase, per distance.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[non_exhaustive]
pub struct PhaseReport {
    /// Distance, km.
    pub distance_km: f64,
    /// Total energy: fuel + AC electricity, Wh/km.
    pub energy_wh_per_km: f64,
    /// WTW GHG, g CO2e/km.
    pub ghg_g_per_km: f64,
    /// Fuel energy, Wh/km (vehicles with an engine).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fuel_wh_per_km: Option<f64>,
    /// Fuel, L/100 km.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fuel_l_per_100km: Option<f64>,
    /// Fuel economy, US mpg.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mpg: Option<f64>,
    /// Net chemical energy from the cells, Wh/km (vehicles with a pack).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub electricity_dc_wh_per_km: Option<f64>,
    /// The same at the wall, Wh/km.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub electricity_ac_wh_per_km: Option<f64>,
}

/// How a phase's sums become figures.
#[derive(Debug, Clone, Copy)]
pub enum PhaseEnergy<'a> {
    /// Fuel burnt in an engine.
    Fuel(&'a Fuel),
    /// Electricity from a pack charged from the grid.
    Electric {
        /// Wall-to-battery charger efficiency.
        charger_efficiency: f64,
        /// WTW GHG of grid electricity at the wall, g CO2e/kWh.
        grid_ghg_g_per_kwh: f64,
    },
}

/// Sums the steps of a pass phase by phase (an observer of
/// [`crate::powertrain::Powertrain::run_pass`]).
#[derive(Debug, Clone)]
pub struct PhaseSplit<'a> {
    phases: &'a [PreparedPhase],
    steps: usize,
    current: CycleTotals,
    done: Vec<CycleTotals>,
}

impl<'a> PhaseSplit<'a> {
    /// A split into `phases` (none: it records nothing).
    pub fn new(phases: &'a [PreparedPhase]) -> Self {
        PhaseSplit {
            phases,
            steps: 0,
            current: CycleTotals::default(),
            done: Vec::with_capacity(phases.len()),
        }
    }

    /// Whether the cycle has no phases to split (observing is then a no-op).
    pub fn is_empty(&self) -> bool {
        self.phases.is_empty()
    }

    /// Takes the next step of the pass (all of it: a pass that runs the
    /// whole cycle).
    #[inline]
    pub fn observe(&mut self, record: &StepRecord<'_>) {
        let Some(phase) = self.phases.get(self.done.len()) else {
            return;
        };
        self.steps += 1;
        self.current.add(
            record.step,
            record.kind,
            record.force_n,
            record.outcome,
            1.0,
            None,
        );
        if self.steps == phase.end_step {
            self.done.push(std::mem::take(&mut self.current));
        }
    }

    /// The phases' reports, by label (empty unless the pass reached the end
    /// of every phase).
    pub fn reports(&self, energy: PhaseEnergy<'_>) -> Vec<(String, PhaseReport)> {
        if self.done.len() < self.phases.len() {
            return Vec::new();
        }
        self.phases
            .iter()
            .zip(&self.done)
            .map(|(phase, sums)| (phase.label.clone(), phase_report(sums, energy)))
            .collect()
    }
}

/// The report of a phase's sums.
fn phase_report(sums: &CycleTotals, energy: PhaseEnergy<'_>) -> PhaseReport {
    let distance_m = sums.distance_m;
    let empty = PhaseReport {
        distance_km: distance_m / 1000.0,
        energy_wh_per_km: 0.0,
        ghg_g_per_km: 0.0,
        fuel_wh_per_km: None,
        fuel_l_per_100km: None,
        mpg: None,
        electricity_dc_wh_per_km: None,
        electricity_ac_wh_per_km: None,
    };
    match energy {
        PhaseEnergy::Fuel(fuel) => {
            let used = fuel.use_over(sums.fuel_j, distance_m);
            PhaseReport {
                energy_wh_per_km: used.fuel_wh_per_km,
                ghg_g_per_km: used.ghg_g_per_km,
                fuel_wh_per_km: Some(used.fuel_wh_per_km),
                fuel_l_per_100km: Some(used.fuel_l_per_100km),
                mpg: Some(mpg_from_l_per_100km(used.fuel_l_per_100km)),
                ..empty
            }
        }
        PhaseEnergy::Electric {
            charger_efficiency,
            grid_ghg_g_per_kwh,
        } => {
            let dc = wh_per_km(sums.chemical_j, distance_m);
            let ac = dc / charger_efficiency;
            PhaseReport {
                energy_wh_per_km: ac,
                ghg_g_per_km: ac * grid_ghg_g_per_kwh / 1000.0,
                electricity_dc_wh_per_km: Some(dc),
                electricity_ac_wh_per_km: Some(ac),
                ..empty
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::{Step, StepKind};
    use crate::powertrain::StepOutcome;

    /// Feeds `split` steps of 1 s at 10 m/s burning 1 kW.
    fn feed(split: &mut PhaseSplit<'_>, steps: usize) {
        let step = Step {
            dt_s: 1.0,
            speed_mps: 10.0,
            accel_mps2: 0.0,
            sin_grade: 0.0,
            cos_grade: 1.0,
        };
        let outcome = StepOutcome {
            fuel_w: 1000.0,
            ..StepOutcome::default()
        };
        for _ in 0..steps {
            split.observe(&StepRecord {
                step: &step,
                kind: StepKind::Propulsion,
                force_n: 0.0,
                outcome: &outcome,
                totals: &CycleTotals::default(),
            });
        }
    }

    #[test]
    fn phases_sum_their_own_steps() {
        let phases = [
            PreparedPhase {
                label: "a".into(),
                end_step: 3,
            },
            PreparedPhase {
                label: "b".into(),
                end_step: 5,
            },
        ];
        let mut split = PhaseSplit::new(&phases);
        feed(&mut split, 5);
        let fuel = Fuel::default();
        let reports = split.reports(PhaseEnergy::Fuel(&fuel));
        let labels: Vec<&str> = reports.iter().map(|(l, _)| l.as_str()).collect();
        assert_eq!(labels, ["a", "b"]);
        assert!((reports[0].1.distance_km - 0.03).abs() < 1e-15);
        assert!((reports[1].1.distance_km - 0.02).abs() < 1e-15);
        // 1 kJ per 10 m is 27.78 Wh/km in both phases.
        for (_, r) in &reports {
            assert!((r.fuel_wh_per_km.unwrap() - 1000.0 / 3.6 / 10.0).abs() < 1e-9);
        }
    }

    #[test]
    fn a_pass_that_stops_short_reports_no_phases() {
        let phases = [PreparedPhase {
            label: "a".into(),
            end_step: 3,
        }];
        let mut split = PhaseSplit::new(&phases);
        feed(&mut split, 2);
        let energy = PhaseEnergy::Electric {
            charger_efficiency: 0.9,
            grid_ghg_g_per_kwh: 489.0,
        };
        assert!(split.reports(energy).is_empty());
    }
}
