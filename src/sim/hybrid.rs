//! The plug-in hybrid test procedure (docs/model.md §10, §14): per cycle, the
//! charge-depleting (CD) run from the top of the SOC window until the
//! charge-sustaining (CS) SOC is reached, the SOC-balanced CS run, and the
//! SAE J2841 utility-factor weighting cycle by cycle (SAE J1711):
//! X_UF = Σ_j (UF(D_j) − UF(D_{j−1}))·X_CD,j + (1 − UF(R_cd))·X_CS.
//!
//! Generic over any [`Powertrain`] with a pack and an engine: the procedure
//! needs only its [`HybridSetup`] and [`Storage`] and the passes it runs, all
//! of one cycle's with one [`PassRunner`].
//!
//! [`Storage`]: crate::powertrain::Storage

use std::ops::ControlFlow;

use serde::Serialize;

use crate::components::battery::SocWindow;
use crate::components::CycleForces;
use crate::error::Result;
use crate::powertrain::control::Minimiser;
use crate::powertrain::{
    Control, CycleTotals, HybridSetup, Pass, PassRunner, PassesVisitor, Powertrain, Stop,
    TraceMisses,
};
use crate::sim::depletion::Depleting;
use crate::units::{mpg_from_l_per_100km, wh_per_km, M_PER_MILE};
use crate::vehicle::Depletion;

/// One CD pass (the last may end where the CS SOC is reached).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct CdPass {
    /// Distance, m.
    pub distance_m: f64,
    /// Fuel energy, J.
    pub fuel_j: f64,
    /// Net chemical energy, J.
    pub chemical_j: f64,
}

/// The charge-depleting run of one cycle.
#[derive(Debug, Clone, PartialEq, Default)]
#[non_exhaustive]
pub struct CdRun {
    /// The passes, in order.
    pub passes: Vec<CdPass>,
    /// CD range: distance until the CS SOC is reached, m.
    pub range_m: f64,
    /// Distance driven electrically until the first engine start (or the
    /// first step the motor and pack alone could not serve), m.
    pub electric_range_m: f64,
    /// Engine starts over the CD run.
    pub engine_starts: usize,
    /// Trace misses over the CD run.
    pub misses: TraceMisses,
    /// Wheel work the propulsion steps of the CD run demanded, J.
    pub demand_j: f64,
}

/// How the CS result was balanced ([`super::balance`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Balance {
    /// The first run ended balanced within 10⁻⁴ of its fuel energy and is
    /// taken as it is.
    Within,
    /// Fuel interpolated to zero net chemical energy between two runs (or
    /// extrapolated a little beyond the nearer of two).
    Interpolated,
    /// No pair of runs pinned zero; the closest run is reported.
    Unbalanced,
}

/// The SOC-balanced charge-sustaining result of one cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct CsRun {
    /// Balanced fuel energy, J.
    pub fuel_j: f64,
    /// Distance, m.
    pub distance_m: f64,
    /// How it was balanced.
    pub balance: Balance,
    /// Net chemical energy left in the result (0 when interpolated), J.
    pub residual_chemical_j: f64,
    /// Runs taken.
    pub runs: usize,
    /// The first run's totals (starts, misses, SOC).
    pub first: CycleTotals,
}

/// The CD run: passes of the cycle from the top of the window until the CS
/// SOC is reached (empty for a powertrain that is no hybrid), passes
/// skipped as `method` says (only passes without trace misses, the engine
/// off at their start and end, are alike).
pub fn cd_run(
    pt: &impl Powertrain,
    forces: &CycleForces,
    mass_kg: f64,
    r_w: f64,
    method: Depletion,
) -> Result<CdRun> {
    let runs = CycleRuns::new(pt, forces, mass_kg, r_w, Some(method), None);
    let cd = runs.and_then(|runs| pt.visit_passes(forces, runs).0);
    cd.unwrap_or_else(|| Ok(CdRun::default()))
}

/// The SOC-balanced CS run with the configured strategy (`None` for a
/// powertrain that is no hybrid).
pub fn cs_run(
    pt: &impl Powertrain,
    forces: &CycleForces,
    mass_kg: f64,
    r_w: f64,
    minimiser: Minimiser,
) -> Option<CsRun> {
    let runs = CycleRuns::new(pt, forces, mass_kg, r_w, None, Some(minimiser))?;
    pt.visit_passes(forces, runs).1
}

/// The CD run (a plug-in's, with `method`; else empty) and the balanced CS
/// run of one cycle, as [`cd_run`] and [`cs_run`] give them, their passes
/// sharing what the powertrain computes once per cycle (`None` for a
/// powertrain that is no hybrid).
pub fn cycle_runs(
    pt: &impl Powertrain,
    forces: &CycleForces,
    mass_kg: f64,
    r_w: f64,
    method: Depletion,
    minimiser: Minimiser,
) -> Result<Option<(CdRun, CsRun)>> {
    let Some(mut runs) = CycleRuns::new(pt, forces, mass_kg, r_w, None, Some(minimiser)) else {
        return Ok(None);
    };
    runs.depletion = runs.setup.plug_in.then_some(method);
    let (cd, cs) = pt.visit_passes(forces, runs);
    let cd = cd.transpose()?.unwrap_or_default();
    Ok(cs.map(|cs| (cd, cs)))
}

/// The runs of one cycle a hybrid procedure asks for, with one
/// [`PassRunner`]: the CD run with a depletion method, the balanced CS run
/// with a minimiser.
struct CycleRuns<'a, P> {
    pt: &'a P,
    forces: &'a CycleForces,
    setup: HybridSetup,
    window: SocWindow,
    mass_kg: f64,
    r_w: f64,
    depletion: Option<Depletion>,
    minimiser: Option<Minimiser>,
}

impl<'a, P: Powertrain> CycleRuns<'a, P> {
    /// The runs of `pt` over `forces` at `mass_kg` on wheels of radius
    /// `r_w` (m); `None` when `pt` is no hybrid.
    fn new(
        pt: &'a P,
        forces: &'a CycleForces,
        mass_kg: f64,
        r_w: f64,
        depletion: Option<Depletion>,
        minimiser: Option<Minimiser>,
    ) -> Option<Self> {
        Some(CycleRuns {
            pt,
            forces,
            setup: pt.hybrid()?,
            window: pt.storage()?.window,
            mass_kg,
            r_w,
            depletion,
            minimiser,
        })
    }

    /// The CD run with `runner`.
    fn cd(&self, runner: &mut impl PassRunner, method: Depletion) -> Result<CdRun> {
        let mut cd = CdRun::default();
        let pass = Pass {
            stop: Stop::AtSoc(self.setup.cs_soc_target),
            ..Pass::new(
                self.mass_kg,
                self.r_w,
                self.window.max,
                Control::ChargeDepleting,
            )
        };
        let mut first_start = None;
        let take = |t: &CycleTotals| {
            if first_start.is_none() {
                first_start = t.electric_until_m.map(|d| cd.range_m + d);
            }
            cd.range_m += t.distance_m;
            cd.engine_starts += t.engine_starts;
            cd.misses.merge(&t.misses);
            cd.demand_j += t.demand_j;
            cd.passes.push(CdPass {
                distance_m: t.distance_m,
                fuel_j: t.fuel_j,
                chemical_j: t.chemical_j,
            });
            // A pass that drives nowhere ends the CD run (as one that does
            // not deplete the pack does).
            if t.distance_m <= 0.0 {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        };
        let run = Depleting {
            pt: self.pt,
            forces: self.forces,
            pass,
            stop_soc: self.setup.cs_soc_target,
            method,
        };
        run.run_with(runner, None, |t| t.misses.steps == 0, take)?;
        cd.electric_range_m = first_start.unwrap_or(cd.range_m);
        Ok(cd)
    }

    /// The balanced CS run with `runner`.
    fn cs(&self, runner: &mut impl PassRunner, minimiser: Minimiser) -> CsRun {
        let setup = self.setup;
        let run_at = |x: f64| {
            let (soc_start, control) = setup.cs_start(x, self.window, minimiser);
            let pass = Pass::new(self.mass_kg, self.r_w, soc_start, control);
            runner.run(&pass, |_| {})
        };
        super::balance::balance(run_at, &setup, setup.base_factor)
    }
}

impl<P: Powertrain> PassesVisitor for CycleRuns<'_, P> {
    type Output = (Option<Result<CdRun>>, Option<CsRun>);

    fn visit<R: PassRunner>(self, runner: &mut R) -> Self::Output {
        let cd = self.depletion.map(|method| self.cd(runner, method));
        let cs = self.minimiser.map(|minimiser| self.cs(runner, minimiser));
        (cd, cs)
    }
}

/// The hybrid figures of one cycle, in report units.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[non_exhaustive]
pub struct HybridCycleReport {
    /// Charge-depleting range, km.
    pub cd_range_km: f64,
    /// Distance until the first engine start in the CD run, km.
    pub electric_range_km: f64,
    /// Fuel over the CD run, Wh/km.
    pub cd_fuel_wh_per_km: f64,
    /// Chemical electricity over the CD run, Wh/km.
    pub cd_electricity_dc_wh_per_km: f64,
    /// SOC-balanced CS fuel, Wh/km.
    pub cs_fuel_wh_per_km: f64,
    /// SOC-balanced CS fuel, L/100 km.
    pub cs_fuel_l_per_100km: f64,
    /// CS fuel economy, US mpg.
    pub cs_mpg: f64,
    /// How the CS result was balanced.
    pub cs_balance: Balance,
    /// CS runs taken.
    pub cs_runs: usize,
    /// Utility factor UF(R_cd).
    pub uf: f64,
    /// UF-weighted fuel, Wh/km.
    pub uf_fuel_wh_per_km: f64,
    /// UF-weighted DC electricity, Wh/km.
    pub uf_electricity_dc_wh_per_km: f64,
    /// UF-weighted AC electricity, Wh/km.
    pub uf_electricity_ac_wh_per_km: f64,
    /// UF-weighted fuel + AC electricity, Wh/km.
    pub uf_total_wh_per_km: f64,
    /// UF-weighted WTW GHG, g CO2e/km.
    pub uf_ghg_g_per_km: f64,
    /// Engine starts in the (first) CS run.
    pub engine_starts: usize,
    /// CD range plus the CS range on the fuel left in a full tank, km.
    pub total_range_km: f64,
}

/// What the weighting needs besides the two runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UfInputs {
    /// Charger efficiency.
    pub charger_efficiency: f64,
    /// Fuel GHG, g per kWh of fuel energy.
    pub fuel_ghg_g_per_kwh: f64,
    /// Grid GHG, g per kWh at the wall.
    pub grid_ghg_g_per_kwh: f64,
    /// Fuel energy per litre, J/L.
    pub fuel_j_per_l: f64,
    /// Tank, L.
    pub tank_l: f64,
}

impl HybridCycleReport {
    /// Weights the CD passes and the balanced CS result (docs/model.md §10).
    pub fn new(cd: &CdRun, cs: &CsRun, k: &UfInputs) -> Self {
        let cs_fuel_wh_per_km = wh_per_km(cs.fuel_j, cs.distance_m);
        let (mut fuel, mut dc, mut travelled_m) = (0.0, 0.0, 0.0);
        for pass in cd.passes.iter().filter(|p| p.distance_m > 0.0) {
            let weight = utility_factor((travelled_m + pass.distance_m) / 1000.0)
                - utility_factor(travelled_m / 1000.0);
            fuel += weight * wh_per_km(pass.fuel_j, pass.distance_m);
            dc += weight * wh_per_km(pass.chemical_j, pass.distance_m);
            travelled_m += pass.distance_m;
        }
        let uf = utility_factor(cd.range_m / 1000.0);
        fuel += (1.0 - uf) * cs_fuel_wh_per_km;
        let ac = dc / k.charger_efficiency;
        let cd_fuel_j: f64 = cd.passes.iter().map(|p| p.fuel_j).sum();
        let cd_chem_j: f64 = cd.passes.iter().map(|p| p.chemical_j).sum();
        let cs_l_per_km = cs.fuel_j / k.fuel_j_per_l / (cs.distance_m / 1000.0);
        let fuel_left_l = (k.tank_l - cd_fuel_j / k.fuel_j_per_l).max(0.0);
        let per_km = |j: f64| {
            if cd.range_m > 0.0 {
                wh_per_km(j, cd.range_m)
            } else {
                0.0
            }
        };
        HybridCycleReport {
            cd_range_km: cd.range_m / 1000.0,
            electric_range_km: cd.electric_range_m / 1000.0,
            cd_fuel_wh_per_km: per_km(cd_fuel_j),
            cd_electricity_dc_wh_per_km: per_km(cd_chem_j),
            cs_fuel_wh_per_km,
            cs_fuel_l_per_100km: 100.0 * cs_l_per_km,
            cs_mpg: mpg_from_l_per_100km(100.0 * cs_l_per_km),
            cs_balance: cs.balance,
            cs_runs: cs.runs,
            uf,
            uf_fuel_wh_per_km: fuel,
            uf_electricity_dc_wh_per_km: dc,
            uf_electricity_ac_wh_per_km: ac,
            uf_total_wh_per_km: fuel + ac,
            uf_ghg_g_per_km: (fuel * k.fuel_ghg_g_per_kwh + ac * k.grid_ghg_g_per_kwh) / 1000.0,
            engine_starts: cs.first.engine_starts,
            total_range_km: cd.range_m / 1000.0 + fuel_left_l / cs_l_per_km,
        }
    }
}

/// SAE J2841 fleet utility factor of a charge-depleting distance (docs/model.md §10).
pub fn utility_factor(distance_km: f64) -> f64 {
    const C: [f64; 6] = [10.52, -7.282, -26.37, 79.08, -77.36, 26.07];
    const NORM_MI: f64 = 399.9;
    let x = distance_km * 1000.0 / M_PER_MILE / NORM_MI;
    let (sum, _) = C.iter().fold((0.0, 1.0), |(sum, power), c| {
        (sum + c * power * x, power * x)
    });
    1.0 - (-sum).exp()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn utility_factors_match_model_md_10() {
        let km = |mi: f64| mi * M_PER_MILE / 1000.0;
        assert!((utility_factor(km(10.0)) - 0.228).abs() < 5e-4);
        assert!((utility_factor(km(40.0)) - 0.617).abs() < 5e-4);
        assert!((utility_factor(km(100.0)) - 0.865).abs() < 5e-4);
        assert!((utility_factor(52.604) - 0.5507).abs() < 5e-5);
        assert_eq!(utility_factor(0.0), 0.0);
    }
}
