//! Energy management of hybrids: how a propulsion step is split between
//! engine and motor. A hybrid powertrain offers, per step, its
//! configurations (gears) and in each the feasible engine torques
//! ([`SplitOffer`]); a [`Controller`] chooses among those candidate
//! operating points without knowing the architecture:
//!
//! * [`ChargeDepleting`]: electric whenever motor and battery can meet the
//!   demand, engine assist otherwise;
//! * [`Ecms`]: equivalent-consumption minimisation H = P_f + s·P_chem over
//!   configuration and torque split, s adapted to the SOC error (Paganelli
//!   et al., 2002; Guzzella & Sciarretta, *Vehicle Propulsion Systems*,
//!   §7.3), with the exact few-candidates minimiser of docs/model.md §14 where the
//!   offer has affine lines, a search otherwise, and a fine grid as the test
//!   oracle;
//! * [`Thermostat`]: engine on/off by an SOC band, the baseline.

mod charge_depleting;
mod ecms;
mod thermostat;

pub use charge_depleting::ChargeDepleting;
pub use ecms::{Ecms, Minimiser};
pub use thermostat::Thermostat;

use serde::Deserialize;

use super::{Mode, WheelDemand};
use crate::components::battery::PackState;
use crate::components::engine::FuelLine;
use crate::components::motor::MotorLines;

/// One candidate operating point of a hybrid at a propulsion step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct HybridStep {
    /// Mode.
    pub mode: Mode,
    /// Configuration (gear) index (0 = first).
    pub gear: usize,
    /// Gearbox input speed, rad/s.
    pub input_speed_radps: f64,
    /// Engine speed (0 when off), rad/s.
    pub engine_speed_radps: f64,
    /// Engine brake torque, N·m.
    pub engine_torque_nm: f64,
    /// Fuel power, W.
    pub fuel_w: f64,
    /// Motor shaft torque, N·m (< 0 generating).
    pub motor_torque_nm: f64,
    /// Motor electrical power, W (< 0 charging).
    pub motor_electrical_w: f64,
    /// Battery terminal power asked for (motor + accessories), W.
    pub terminal_w: f64,
    /// Friction-brake power, W.
    pub friction_w: f64,
    /// Wheel power demanded but not delivered, W.
    pub deficit_w: f64,
    /// The controller's equivalence factor (0 when not applicable).
    pub equivalence_factor: f64,
}

impl HybridStep {
    /// Whether the engine runs (and burns fuel) in this step.
    pub fn engine_on(&self) -> bool {
        self.mode == Mode::Hybrid
    }
}

/// One configuration (gear) of a hybrid at one step.
pub trait SplitConfig: Copy {
    /// Configuration index.
    fn index(&self) -> usize;

    /// Gearbox input (machine) speed, rad/s.
    fn speed_radps(&self) -> f64;

    /// Torque asked at the gearbox input, N·m.
    fn input_torque_nm(&self) -> f64;

    /// The motor torque whose electrical power is `power_w` at this speed, N·m.
    fn motor_torque_for_power_nm(&self, power_w: f64) -> f64;

    /// The motor's electrical power at torque `torque_nm` at this speed, W.
    fn motor_electrical_w(&self, torque_nm: f64) -> f64;

    /// The affine engine fuel line and motor branches at this speed, when
    /// both models have them (the closed-form ECMS candidates need them).
    fn lines(&self) -> Option<(FuelLine, MotorLines)>;
}

/// What a hybrid powertrain offers its energy management at a propulsion
/// step: configurations and, in each, the candidate operating points.
pub trait SplitOffer {
    /// One configuration at one step.
    type Config<'a>: SplitConfig
    where
        Self: 'a;

    /// Number of configurations (gears).
    fn config_count(&self) -> usize;

    /// Configuration `index` for `demand` with the pack in state `pack`,
    /// or `None` when no machine of it can run at the demand's speed (the
    /// configuration then offers nothing).
    fn config(
        &self,
        index: usize,
        demand: &WheelDemand,
        pack: &PackState,
    ) -> Option<Self::Config<'_>>;

    /// The motor alone serving the configuration, or `None` beyond its limits.
    fn electric<'a>(&'a self, config: &Self::Config<'a>) -> Option<HybridStep>;

    /// The engine torques for which a split in this configuration is
    /// feasible, N·m.
    fn engine_torque_range<'a>(&'a self, config: &Self::Config<'a>) -> Option<(f64, f64)>;

    /// The split with engine torque `engine_nm` (within the range).
    fn split<'a>(&'a self, config: &Self::Config<'a>, engine_nm: f64) -> Option<HybridStep>;

    /// Electrical accessory load on the battery, W.
    fn accessory_w(&self) -> f64;
}

/// A propulsion-step policy of a hybrid.
pub trait Controller {
    /// The operating point for a propulsion step from `soc`, or `None` when no
    /// split can meet the demand (the runner then falls back to full load).
    fn propulsion<O: SplitOffer>(
        &mut self,
        offer: &O,
        demand: &WheelDemand,
        pack: &PackState,
        soc: f64,
    ) -> Option<HybridStep>;
}

/// The charge-sustaining strategy named in `[hybrid] strategy`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Strategy {
    /// Equivalent-consumption minimisation.
    #[default]
    Ecms,
    /// Engine on/off by SOC band.
    Thermostat,
}

impl std::str::FromStr for Strategy {
    type Err = crate::Error;

    fn from_str(text: &str) -> crate::Result<Self> {
        match text {
            "ecms" => Ok(Strategy::Ecms),
            "thermostat" => Ok(Strategy::Thermostat),
            other => Err(crate::Error::invalid(
                "hybrid.strategy",
                format!("unknown strategy `{other}` (expected ecms or thermostat)"),
            )),
        }
    }
}

/// Parameters of the charge-sustaining strategies.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlSettings {
    /// The strategy.
    pub strategy: Strategy,
    /// ECMS base equivalence factor s₀ (fuel W per chemical W).
    pub equivalence_factor: f64,
    /// ECMS SOC feedback: s = s₀ + gain·(target − SOC).
    pub soc_gain: f64,
    /// Thermostat half band around the target, fraction of SOC.
    pub thermostat_band: f64,
    /// Thermostat charging power while the engine is on, W.
    pub thermostat_charge_w: f64,
}

/// The charge-sustaining controller of a hybrid, as configured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CsController {
    /// ECMS.
    Ecms(Ecms),
    /// Thermostat.
    Thermostat(Thermostat),
}

impl CsController {
    /// The controller `settings` describe, with SOC target `soc_target`,
    /// base factor `factor` (ECMS's s₀; the thermostat's gear-choice
    /// factor) and ECMS minimiser `minimiser`.
    pub fn new(
        settings: &ControlSettings,
        soc_target: f64,
        factor: f64,
        minimiser: Minimiser,
    ) -> Self {
        match settings.strategy {
            Strategy::Ecms => CsController::Ecms(Ecms {
                base_factor: factor,
                soc_gain: settings.soc_gain,
                soc_target,
                minimiser,
            }),
            Strategy::Thermostat => CsController::Thermostat(Thermostat {
                soc_target,
                band: settings.thermostat_band,
                charge_w: settings.thermostat_charge_w,
                equivalence_factor: factor,
                engine_on: false,
            }),
        }
    }
}

impl Controller for CsController {
    #[inline]
    fn propulsion<O: SplitOffer>(
        &mut self,
        offer: &O,
        demand: &WheelDemand,
        pack: &PackState,
        soc: f64,
    ) -> Option<HybridStep> {
        match self {
            CsController::Ecms(c) => c.propulsion(offer, demand, pack, soc),
            CsController::Thermostat(c) => c.propulsion(offer, demand, pack, soc),
        }
    }
}

/// Keeps `step` in `best` when its `cost` is lower (ties: the first kept).
#[inline]
pub(crate) fn cheapest(best: &mut Option<(f64, HybridStep)>, cost: f64, step: HybridStep) {
    if best.is_none_or(|(c, _)| cost < c) {
        *best = Some((cost, step));
    }
}

/// The cheapest of each configuration's `option` (cost, step) over every
/// configuration (ties: the lower one).
#[inline]
pub(crate) fn best_over_gears<'o, O: SplitOffer>(
    offer: &'o O,
    demand: &WheelDemand,
    pack: &PackState,
    mut option: impl FnMut(&O::Config<'o>) -> Option<(f64, HybridStep)>,
) -> Option<HybridStep> {
    let mut best = None;
    for index in 0..offer.config_count() {
        let Some(config) = offer.config(index, demand, pack) else {
            continue;
        };
        if let Some((cost, step)) = option(&config) {
            cheapest(&mut best, cost, step);
        }
    }
    best.map(|(_, s)| s)
}

/// The electric option with the least battery power.
#[inline]
pub(crate) fn best_electric<O: SplitOffer>(
    offer: &O,
    demand: &WheelDemand,
    pack: &PackState,
) -> Option<HybridStep> {
    best_over_gears(offer, demand, pack, |c| {
        offer.electric(c).map(|s| (s.terminal_w, s))
    })
}

/// Engine assist: in each configuration the motor gives what it can and the
/// engine the rest; the configuration with the least fuel.
#[inline]
pub(crate) fn engine_assist<O: SplitOffer>(
    offer: &O,
    demand: &WheelDemand,
    pack: &PackState,
) -> Option<HybridStep> {
    best_over_gears(offer, demand, pack, |c| {
        let (lo, _) = offer.engine_torque_range(c)?;
        offer.split(c, lo).map(|s| (s.fuel_w, s))
    })
}
