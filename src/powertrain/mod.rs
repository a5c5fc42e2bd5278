//! Powertrains: how a vehicle turns fuel and electricity into wheel work.
//!
//! Every architecture implements [`Powertrain`]: it serves the steps of a
//! cycle pass through one runner ([`run_steps`]) into one outcome type
//! ([`StepOutcome`]) and one totals type ([`CycleTotals`]); it gives its
//! full-load [`Traction`] for the performance tests, its mass contributions,
//! its machines for maps and, when it has a pack, its storage and (for a
//! hybrid) the data of the charge-depleting/charge-sustaining procedure. The
//! test procedures in `sim` are generic over this trait, so a new
//! architecture is one file here.
//!
//! Shipped architectures: [`Conventional`] (engine, clutch, stepped gearbox),
//! [`Electric`] (motor, single reduction, pack) and [`Parallel`] (P2 hybrid),
//! generic over their component models; [`AnyPowertrain`] is the closed set a
//! vehicle file can name, dispatched statically once per pass.

pub mod control;
pub mod conventional;
pub mod electric;
mod envelope;
pub mod parallel;
mod runner;

pub use conventional::{Conventional, ConventionalControl};
pub use electric::{Electric, ElectricalSettings};
pub use envelope::{EnvelopeParts, FullLoadEnvelope};
pub use parallel::Parallel;
pub use runner::{run_steps, EachPass, PassRunner, PassesVisitor, StepRecord};

use serde::{Deserialize, Serialize};

use crate::components::battery::{Battery, BatteryStep, SocWindow};
use crate::components::motor::{covers_envelope, Motor};
use crate::components::transmission::MAX_GEARS;
use crate::components::{CycleForces, Mappable};
use crate::kinematics::{Step, StepKind};
use control::{Minimiser, Strategy};

/// What a powertrain can put to the road at full load.
pub trait Traction {
    /// Best full-load tractive force at road speed `speed_mps` on wheels of
    /// radius `wheel_radius_m`, N (accessory load already subtracted).
    fn max_tractive_force_n(&self, speed_mps: f64, wheel_radius_m: f64) -> f64;

    /// Tractive force the powertrain can hold for `duration_s` at
    /// `speed_mps`, N (default: the full-load force).
    fn sustained_tractive_force_n(
        &self,
        speed_mps: f64,
        wheel_radius_m: f64,
        duration_s: f64,
    ) -> f64 {
        let _ = duration_s;
        self.max_tractive_force_n(speed_mps, wheel_radius_m)
    }

    /// Highest road speed any machine speed limit allows, m/s.
    fn speed_limit_mps(&self, wheel_radius_m: f64) -> f64;

    /// Full-load tractive force in gear `gear` (0 = first) at `speed_mps`,
    /// N; `None` when there is no such gear (default: one gear with the
    /// best force). For tractive-force diagrams.
    fn max_tractive_force_in_gear_n(
        &self,
        gear: usize,
        speed_mps: f64,
        wheel_radius_m: f64,
    ) -> Option<f64> {
        (gear == 0).then(|| self.max_tractive_force_n(speed_mps, wheel_radius_m))
    }

    /// The best gear's full-load force as polynomials in road speed, every
    /// force times `scale`, where the powertrain has them (an engine whose
    /// full load is a polynomial, through a stepped gearbox, choosing the
    /// strongest gear): [`Traction::max_tractive_force_n`] to rounding, for
    /// the wide-open-throttle runs. The default has none.
    fn full_load_envelope(&self, wheel_radius_m: f64, scale: f64) -> Option<FullLoadEnvelope> {
        let _ = (wheel_radius_m, scale);
        None
    }

    /// Hands `visitor` this powertrain as a wide-open-throttle test sees it:
    /// what does not change with road speed over the test (a pack's
    /// discharge limit at the top of its window) computed once, the same
    /// forces to the last bit (default: the powertrain itself).
    fn visit_full_load<V: TractionVisitor>(&self, visitor: V) -> V::Output
    where
        Self: Sized,
    {
        visitor.visit(self)
    }
}

/// Receives a powertrain as a wide-open-throttle test sees it
/// ([`Traction::visit_full_load`]).
pub trait TractionVisitor {
    /// What the visit returns.
    type Output;

    /// Called with the full-load view.
    fn visit<T: Traction>(self, traction: &T) -> Self::Output;
}

/// A powertrain with a pack at full load: the battery power its motor gets
/// over a whole test, W (the pack's discharge limit at the top of the window
/// after the accessory load), computed once, and whether it covers the
/// motor's whole envelope ([`covers_envelope`]).
///
/// [`covers_envelope`]: crate::components::motor::covers_envelope
#[derive(Debug, Clone, Copy)]
pub struct AtFullLoad<'a, P> {
    /// The powertrain.
    pub powertrain: &'a P,
    /// Battery power for the motor, W.
    pub battery_w: f64,
    /// Whether that power covers the motor's envelope at every speed.
    pub covered: bool,
}

impl<'a, P> AtFullLoad<'a, P> {
    /// `powertrain` at full load, its `motor` on `battery` within `window`
    /// after an electrical accessory load of `accessory_w` (W).
    pub fn new(
        powertrain: &'a P,
        motor: &impl Motor,
        battery: &impl Battery,
        window: SocWindow,
        accessory_w: f64,
    ) -> Self {
        let battery_w = wot_battery_w(battery, window, accessory_w);
        AtFullLoad {
            powertrain,
            battery_w,
            covered: covers_envelope(motor, battery_w),
        }
    }
}

/// A powertrain with a pack whose full-load forces take the battery power
/// its motor gets as an argument, so that [`AtFullLoad`] computes it once.
pub trait WithinPower: Traction {
    /// Best full-load tractive force at `speed_mps` on wheels of radius
    /// `wheel_radius_m` with `battery_w` (W) for the motor (`covered`:
    /// which covers its whole envelope), N.
    fn force_within_n(
        &self,
        speed_mps: f64,
        wheel_radius_m: f64,
        battery_w: f64,
        covered: bool,
    ) -> f64;

    /// The same in gear `gear`, N; `None` when there is no such gear
    /// (default: one gear with the best force).
    fn force_in_gear_within_n(
        &self,
        gear: usize,
        speed_mps: f64,
        wheel_radius_m: f64,
        battery_w: f64,
        covered: bool,
    ) -> Option<f64> {
        (gear == 0).then(|| self.force_within_n(speed_mps, wheel_radius_m, battery_w, covered))
    }
}

/// The powertrain's forces with the battery power computed once; what does
/// not depend on it, its own.
impl<P: WithinPower> Traction for AtFullLoad<'_, P> {
    fn max_tractive_force_n(&self, speed_mps: f64, wheel_radius_m: f64) -> f64 {
        self.powertrain
            .force_within_n(speed_mps, wheel_radius_m, self.battery_w, self.covered)
    }

    fn sustained_tractive_force_n(
        &self,
        speed_mps: f64,
        wheel_radius_m: f64,
        duration_s: f64,
    ) -> f64 {
        self.powertrain
            .sustained_tractive_force_n(speed_mps, wheel_radius_m, duration_s)
    }

    fn speed_limit_mps(&self, wheel_radius_m: f64) -> f64 {
        self.powertrain.speed_limit_mps(wheel_radius_m)
    }

    fn max_tractive_force_in_gear_n(
        &self,
        gear: usize,
        speed_mps: f64,
        wheel_radius_m: f64,
    ) -> Option<f64> {
        let (battery_w, covered) = (self.battery_w, self.covered);
        self.powertrain
            .force_in_gear_within_n(gear, speed_mps, wheel_radius_m, battery_w, covered)
    }
}

/// What `battery` gives its motor at full load: its discharge limit at the
/// top of `window` after the accessory load `accessory_w`, W.
pub fn wot_battery_w(battery: &impl Battery, window: SocWindow, accessory_w: f64) -> f64 {
    battery.max_discharge_power_w(window.max) - accessory_w
}

/// A step's demand at the wheels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelDemand {
    /// Wheel force, N (> 0 driving).
    pub force_n: f64,
    /// Evaluation speed v̄, m/s.
    pub speed_mps: f64,
    /// Wheel radius, m.
    pub wheel_radius_m: f64,
}

impl WheelDemand {
    /// Wheel power F·v̄, W.
    #[inline]
    pub fn power_w(&self) -> f64 {
        self.force_n * self.speed_mps
    }
}

/// Serves the steps of one pass in order, carrying whatever state the
/// powertrain needs between steps (controller memory; the SOC is the
/// runner's and comes in with every step).
pub trait StepServer {
    /// Serves one step of kind `kind` with demand `demand`, the battery at
    /// `soc` at its start (ignored without a pack).
    fn serve(&mut self, step: &Step, kind: StepKind, demand: &WheelDemand, soc: f64)
        -> StepOutcome;
}

/// How a step is served.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// The engine alone drives (a conventional car).
    Engine,
    /// Motor only, engine off.
    Electric,
    /// Engine and motor share the torque.
    Hybrid,
    /// Braking: regeneration and friction.
    Regen,
    /// At rest, or braking on friction alone.
    #[default]
    Standstill,
}

impl Mode {
    /// The mode's name in traces.
    pub fn name(self) -> &'static str {
        match self {
            Mode::Engine => "engine",
            Mode::Electric => "electric",
            Mode::Hybrid => "hybrid",
            Mode::Regen => "regen",
            Mode::Standstill => "standstill",
        }
    }
}

/// Losses of one step, W.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepLosses {
    /// Driveline (gearbox, final drive), W.
    pub driveline_w: f64,
    /// Clutch slip, W.
    pub slip_w: f64,
    /// Friction brakes, W.
    pub friction_w: f64,
    /// Electric machine (electrical minus mechanical), W.
    pub motor_w: f64,
    /// Accessories supplied (mechanical by a fuelled engine, or electrical), W.
    pub accessory_w: f64,
}

/// The outcome of one step, common to every powertrain: power flows,
/// losses by kind, the trace-miss deficit and the operating point.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepOutcome {
    /// How the step was served.
    pub mode: Mode,
    /// Gear index (0 = first) when a machine drives through the gearbox.
    pub gear: Option<usize>,
    /// Engine speed, rad/s (0 when off).
    pub engine_speed_radps: f64,
    /// Engine brake torque (incl. mechanical accessories), N·m.
    pub engine_torque_nm: f64,
    /// Fuel power, W.
    pub fuel_w: f64,
    /// Fuelled engine shaft power incl. accessories and slip, W.
    pub engine_shaft_w: f64,
    /// Whether the engine runs and is fuelled in this step (for starts).
    pub engine_on: bool,
    /// Motor speed, rad/s.
    pub motor_speed_radps: f64,
    /// Motor shaft torque, N·m (< 0 generating).
    pub motor_torque_nm: f64,
    /// Motor electrical power, W (< 0 charging).
    pub motor_electrical_w: f64,
    /// The battery's step (zero without a pack).
    pub battery: BatteryStep,
    /// The battery (power or SOC window) limited the step.
    pub battery_limited: bool,
    /// Delivered share of the battery power asked for (1 unless limited).
    pub battery_share: f64,
    /// Wheel power the powertrain delivered (> 0) or absorbed (< 0), W.
    pub wheel_w: f64,
    /// Wheel power demanded but not delivered (trace miss), W.
    pub deficit_w: f64,
    /// The step needed a machine above its speed limit (trace miss; the
    /// cycle is not drivable).
    pub over_speed: bool,
    /// Served by the full-load fallback: no gear (or mode) could deliver
    /// the demand.
    pub full_load: bool,
    /// Losses by kind.
    pub losses: StepLosses,
    /// The energy management's equivalence factor (0 when not applicable).
    pub equivalence_factor: f64,
}

impl StepOutcome {
    /// Whether this step is a trace miss.
    #[inline]
    pub fn is_miss(&self) -> bool {
        self.over_speed || self.deficit_w > 0.0
    }
}

/// How a pass is controlled (hybrids; other powertrains ignore it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Control {
    /// The powertrain's own default (a hybrid: charge sustaining at its
    /// configured equivalence factor).
    Default,
    /// Charge depleting: electric whenever possible.
    ChargeDepleting,
    /// Charge sustaining with base equivalence factor `factor`.
    ChargeSustaining {
        /// Base equivalence factor s₀ (fuel W per chemical W).
        factor: f64,
        /// How ECMS searches the split.
        minimiser: Minimiser,
    },
}

/// When a pass ends before the cycle does.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Stop {
    /// Run the whole cycle.
    Never,
    /// Stop where the SOC falls to this value, interpolated within the step
    /// (a charge-depleting run).
    AtSoc(f64),
    /// A range test: the bottom of the SOC window is no power limit but the
    /// end of the pass, where the SOC falls to `soc_min` (interpolated within
    /// the step); a step the battery cannot deliver (its electrical limits)
    /// ends it too, counted by its delivered share.
    Range {
        /// Bottom of the usable window, fraction.
        soc_min: f64,
    },
}

/// How one pass of a cycle is run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pass {
    /// Test mass, kg.
    pub mass_kg: f64,
    /// Wheel radius, m.
    pub wheel_radius_m: f64,
    /// SOC at the start (ignored without a pack).
    pub soc_start: f64,
    /// Whether the engine was running before the first step.
    pub engine_on: bool,
    /// When to stop early.
    pub stop: Stop,
    /// The energy management.
    pub control: Control,
    /// Index of the cycle step the pass starts at (0: the whole cycle; a
    /// later one finishes a pass followed that far by other means).
    pub first_step: usize,
}

impl Pass {
    /// A pass over the whole cycle at test mass `mass_kg` on wheels of
    /// radius `wheel_radius_m` (m) from `soc_start` under `control`: the
    /// engine off before it, no stop.
    pub fn new(mass_kg: f64, wheel_radius_m: f64, soc_start: f64, control: Control) -> Self {
        Pass {
            mass_kg,
            wheel_radius_m,
            soc_start,
            engine_on: false,
            stop: Stop::Never,
            control,
            first_step: 0,
        }
    }
}

/// Steps at which the powertrain could not follow the trace.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[non_exhaustive]
pub struct TraceMisses {
    /// Number of steps.
    pub steps: usize,
    /// Energy not delivered at the wheels, J.
    pub energy_j: f64,
    /// Largest power deficit at the wheels, W.
    pub max_deficit_w: f64,
}

impl TraceMisses {
    /// Adds the misses of another run.
    pub fn merge(&mut self, other: &TraceMisses) {
        self.steps += other.steps;
        self.energy_j += other.energy_j;
        self.max_deficit_w = self.max_deficit_w.max(other.max_deficit_w);
    }

    /// Records a step short of `deficit_w` for `dt_s`.
    #[inline]
    pub fn record(&mut self, deficit_w: f64, dt_s: f64) {
        self.steps += 1;
        self.energy_j += deficit_w * dt_s;
        self.max_deficit_w = self.max_deficit_w.max(deficit_w);
    }
}

/// Sums of one pass (SI), for every powertrain.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[non_exhaustive]
pub struct CycleTotals {
    /// Distance driven, m.
    pub distance_m: f64,
    /// Fuel energy incl. start penalties, J.
    pub fuel_j: f64,
    /// Fuelled engine shaft work incl. accessories and slip, J.
    pub shaft_j: f64,
    /// Net chemical energy drawn from the cells, J.
    pub chemical_j: f64,
    /// Net battery terminal energy, J.
    pub terminal_j: f64,
    /// Net wheel work by the powertrain (propulsion delivered, regeneration
    /// < 0), J.
    pub wheel_j: f64,
    /// Wheel work the propulsion steps demanded (delivered or not), J.
    pub demand_j: f64,
    /// Friction-brake energy, J.
    pub friction_j: f64,
    /// Driveline loss, J.
    pub driveline_loss_j: f64,
    /// Clutch slip loss, J.
    pub slip_j: f64,
    /// Electric-machine loss, J.
    pub motor_loss_j: f64,
    /// Motor electrical energy (net), J.
    pub motor_electrical_j: f64,
    /// Battery resistive loss, J.
    pub battery_loss_j: f64,
    /// Accessory energy supplied, J.
    pub accessory_j: f64,
    /// SOC at the end.
    pub soc_end: f64,
    /// Engine starts.
    pub engine_starts: usize,
    /// Distance driven electrically before the first engine start or
    /// propulsion deficit, m (`None`: never).
    pub electric_until_m: Option<f64>,
    /// Trace misses.
    pub misses: TraceMisses,
    /// Steps needing a machine above its speed limit.
    pub over_speed_steps: usize,
    /// Steps the battery limited.
    pub battery_limited_steps: usize,
    /// Time in each gear over propulsion steps, s.
    pub gear_time_s: [f64; MAX_GEARS],
    /// The energy management's equivalence factor integrated over the
    /// propulsion steps that have one (> 0), s.
    pub equivalence_factor_s: f64,
    /// Time of those steps, s.
    pub equivalence_time_s: f64,
    /// Whether a [`Stop`] ended the pass early.
    pub stopped: bool,
    /// Whether the engine was on after the last step.
    pub engine_on_at_end: bool,
}

impl CycleTotals {
    /// Fuel energy in the engine's losses: fuel − shaft work, J.
    pub fn engine_loss_j(&self) -> f64 {
        self.fuel_j - self.shaft_j
    }

    /// The energy management's mean equivalence factor over the propulsion
    /// steps that have one (`None`: no such step).
    pub fn mean_equivalence_factor(&self) -> Option<f64> {
        (self.equivalence_time_s > 0.0).then(|| self.equivalence_factor_s / self.equivalence_time_s)
    }

    /// The sums of this part of a pass followed by `later`, the rest of it:
    /// sums added, the state at the end (SOC, stop, engine) `later`'s.
    pub fn then(&self, later: &CycleTotals) -> CycleTotals {
        let CycleTotals {
            distance_m,
            fuel_j,
            shaft_j,
            chemical_j,
            terminal_j,
            wheel_j,
            demand_j,
            friction_j,
            driveline_loss_j,
            slip_j,
            motor_loss_j,
            motor_electrical_j,
            battery_loss_j,
            accessory_j,
            soc_end,
            engine_starts,
            electric_until_m,
            misses,
            over_speed_steps,
            battery_limited_steps,
            gear_time_s,
            equivalence_factor_s,
            equivalence_time_s,
            stopped,
            engine_on_at_end,
        } = *later;
        let mut sum = *self;
        sum.electric_until_m = self
            .electric_until_m
            .or(electric_until_m.map(|d| self.distance_m + d));
        sum.distance_m += distance_m;
        sum.fuel_j += fuel_j;
        sum.shaft_j += shaft_j;
        sum.chemical_j += chemical_j;
        sum.terminal_j += terminal_j;
        sum.wheel_j += wheel_j;
        sum.demand_j += demand_j;
        sum.friction_j += friction_j;
        sum.driveline_loss_j += driveline_loss_j;
        sum.slip_j += slip_j;
        sum.motor_loss_j += motor_loss_j;
        sum.motor_electrical_j += motor_electrical_j;
        sum.battery_loss_j += battery_loss_j;
        sum.accessory_j += accessory_j;
        sum.engine_starts += engine_starts;
        sum.misses.merge(&misses);
        sum.over_speed_steps += over_speed_steps;
        sum.battery_limited_steps += battery_limited_steps;
        for (time, later) in sum.gear_time_s.iter_mut().zip(gear_time_s) {
            *time += later;
        }
        sum.equivalence_factor_s += equivalence_factor_s;
        sum.equivalence_time_s += equivalence_time_s;
        sum.soc_end = soc_end;
        sum.stopped = stopped;
        sum.engine_on_at_end = engine_on_at_end;
        sum
    }
}

/// Masses a powertrain adds to the glider, kg (`None`: no such component).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PowertrainMasses {
    /// Engine.
    pub engine_kg: Option<f64>,
    /// Transmission.
    pub transmission_kg: Option<f64>,
    /// Traction motor(s) with inverter.
    pub motor_kg: Option<f64>,
    /// Battery pack.
    pub battery_kg: Option<f64>,
    /// Whether the powertrain carries a fuel tank.
    pub fuel_tank: bool,
}

/// A pack's place in the test procedures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Storage {
    /// Usable SOC window.
    pub window: SocWindow,
    /// Wall-to-battery charger efficiency.
    pub charger_efficiency: f64,
    /// Nominal energy, J.
    pub nominal_energy_j: f64,
}

/// How the charge-sustaining result is balanced: the knob that retains more
/// charge as it grows (docs/model.md §14).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CsKnob {
    /// ECMS: the base equivalence factor itself, from the SOC target.
    EquivalenceFactor,
    /// A rule-based strategy: how far below the target the run starts
    /// (less charge left to deplete), at the base factor.
    StartBelowTarget,
}

/// What the charge-depleting/charge-sustaining procedure needs of a hybrid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HybridSetup {
    /// Charged from the grid: run the charge-depleting test.
    pub plug_in: bool,
    /// Charge-sustaining SOC target, fraction.
    pub cs_soc_target: f64,
    /// The balancing knob.
    pub knob: CsKnob,
    /// Base equivalence factor s₀.
    pub base_factor: f64,
    /// Knob step of the balancing search (its scale: first steps are
    /// bounded by multiples of it).
    pub knob_step: f64,
    /// Net chemical energy one unit more of the knob retains in a run,
    /// roughly, J (the first balancing step divides the first run's net
    /// chemical energy by it).
    pub knob_chemical_j: f64,
}

impl HybridSetup {
    /// The knob's starting value.
    pub fn knob_start(&self) -> f64 {
        match self.knob {
            CsKnob::EquivalenceFactor => self.base_factor,
            CsKnob::StartBelowTarget => 0.0,
        }
    }

    /// The SOC start and control of a charge-sustaining pass at knob `x`,
    /// within `window`.
    pub fn cs_start(&self, x: f64, window: SocWindow, minimiser: Minimiser) -> (f64, Control) {
        let (factor, soc) = match self.knob {
            CsKnob::EquivalenceFactor => (x, self.cs_soc_target),
            CsKnob::StartBelowTarget => (
                self.base_factor,
                (self.cs_soc_target - x).clamp(window.min, window.max),
            ),
        };
        (soc, Control::ChargeSustaining { factor, minimiser })
    }
}

/// Which trace columns a powertrain fills.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct TraceColumns {
    /// Gear and engine columns.
    pub engine: bool,
    /// Clutch slip.
    pub slip: bool,
    /// Motor columns and friction brakes.
    pub motor: bool,
    /// Battery columns.
    pub battery: bool,
    /// Hybrid mode and equivalence factor.
    pub hybrid: bool,
}

/// One machine of a powertrain, for maps.
pub struct Machine<'a> {
    /// `engine` or `motor`.
    pub role: &'static str,
    /// The machine.
    pub map: Box<dyn Mappable + 'a>,
}

/// A powertrain: the interface the test procedures, performance tests,
/// traces and maps use for every architecture.
pub trait Powertrain: Traction {
    /// Runs one pass of a cycle (`forces` at `pass.mass_kg`) through
    /// [`run_steps`] with this powertrain's step server, calling `observe`
    /// on every step.
    fn run_pass<O: FnMut(&StepRecord<'_>)>(
        &self,
        forces: &CycleForces,
        pass: &Pass,
        observe: O,
    ) -> CycleTotals;

    /// Runs `visitor` with a [`PassRunner`] over `forces`, whose passes
    /// share what does not depend on the battery's state (a parallel
    /// hybrid: every gear's speed and the machines at it, for one wheel
    /// radius at a time); each gives what [`Powertrain::run_pass`] would, to
    /// the bit. By default each pass runs on its own ([`EachPass`]).
    fn visit_passes<V: PassesVisitor>(&self, forces: &CycleForces, visitor: V) -> V::Output {
        visitor.visit(&mut EachPass { pt: self, forces })
    }

    /// Masses added to the glider.
    fn masses(&self) -> PowertrainMasses;

    /// Gears of its gearbox (1 for a single reduction).
    fn gear_count(&self) -> usize;

    /// Whether it burns fuel.
    fn has_engine(&self) -> bool;

    /// Its pack, if it has one.
    fn storage(&self) -> Option<Storage>;

    /// Its battery, for a procedure that follows the pack alone over
    /// passes whose demand it knows (`None`: no pack).
    fn battery(&self) -> Option<&dyn Battery> {
        None
    }

    /// The charge-depleting/sustaining procedure data, for a hybrid.
    fn hybrid(&self) -> Option<HybridSetup> {
        None
    }

    /// Its machines, for efficiency maps.
    fn machines(&self) -> Vec<Machine<'_>>;

    /// The trace columns it fills.
    fn trace_columns(&self) -> TraceColumns;
}

/// The powertrain kinds a vehicle file can name (`[powertrain] kind`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PowertrainKind {
    /// Engine, clutch, stepped gearbox.
    Conventional,
    /// Motor, single reduction, battery.
    Electric,
    /// Parallel P2 hybrid.
    Parallel,
}

impl PowertrainKind {
    /// The kind's name in files.
    pub fn name(self) -> &'static str {
        match self {
            PowertrainKind::Conventional => "conventional",
            PowertrainKind::Electric => "electric",
            PowertrainKind::Parallel => "parallel",
        }
    }
}

/// The powertrains a vehicle file can describe, with their component
/// models; dispatched once per pass or query.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum AnyPowertrain {
    /// Engine, clutch and stepped gearbox.
    Conventional(Box<Conventional>),
    /// Motor, single reduction and battery.
    Electric(Box<Electric>),
    /// Engine, clutch, motor, stepped gearbox and battery (P2).
    Parallel(Box<Parallel>),
}

/// Calls `$body` with `$pt` bound to the concrete powertrain.
macro_rules! dispatch {
    ($self:expr, $pt:ident => $body:expr) => {
        match $self {
            AnyPowertrain::Conventional($pt) => $body,
            AnyPowertrain::Electric($pt) => $body,
            AnyPowertrain::Parallel($pt) => $body,
        }
    };
}

impl AnyPowertrain {
    /// The kind.
    pub fn kind(&self) -> PowertrainKind {
        match self {
            AnyPowertrain::Conventional(_) => PowertrainKind::Conventional,
            AnyPowertrain::Electric(_) => PowertrainKind::Electric,
            AnyPowertrain::Parallel(_) => PowertrainKind::Parallel,
        }
    }

    /// Overrides a hybrid's charge-sustaining strategy; `false` when the
    /// powertrain has none.
    pub fn set_strategy(&mut self, strategy: Strategy) -> bool {
        match self {
            AnyPowertrain::Parallel(p) => {
                p.control.strategy = strategy;
                true
            }
            _ => false,
        }
    }
}

impl Traction for AnyPowertrain {
    fn max_tractive_force_n(&self, speed_mps: f64, wheel_radius_m: f64) -> f64 {
        dispatch!(self, pt => pt.max_tractive_force_n(speed_mps, wheel_radius_m))
    }

    fn sustained_tractive_force_n(
        &self,
        speed_mps: f64,
        wheel_radius_m: f64,
        duration_s: f64,
    ) -> f64 {
        dispatch!(self, pt => pt.sustained_tractive_force_n(speed_mps, wheel_radius_m, duration_s))
    }

    fn speed_limit_mps(&self, wheel_radius_m: f64) -> f64 {
        dispatch!(self, pt => pt.speed_limit_mps(wheel_radius_m))
    }

    fn max_tractive_force_in_gear_n(
        &self,
        gear: usize,
        speed_mps: f64,
        wheel_radius_m: f64,
    ) -> Option<f64> {
        dispatch!(self, pt => pt.max_tractive_force_in_gear_n(gear, speed_mps, wheel_radius_m))
    }

    fn full_load_envelope(&self, wheel_radius_m: f64, scale: f64) -> Option<FullLoadEnvelope> {
        dispatch!(self, pt => pt.full_load_envelope(wheel_radius_m, scale))
    }

    fn visit_full_load<V: TractionVisitor>(&self, visitor: V) -> V::Output {
        dispatch!(self, pt => pt.visit_full_load(visitor))
    }
}

impl Powertrain for AnyPowertrain {
    fn run_pass<O: FnMut(&StepRecord<'_>)>(
        &self,
        forces: &CycleForces,
        pass: &Pass,
        observe: O,
    ) -> CycleTotals {
        dispatch!(self, pt => pt.run_pass(forces, pass, observe))
    }

    fn visit_passes<V: PassesVisitor>(&self, forces: &CycleForces, visitor: V) -> V::Output {
        dispatch!(self, pt => pt.visit_passes(forces, visitor))
    }

    fn masses(&self) -> PowertrainMasses {
        dispatch!(self, pt => pt.masses())
    }

    fn gear_count(&self) -> usize {
        dispatch!(self, pt => pt.gear_count())
    }

    fn has_engine(&self) -> bool {
        dispatch!(self, pt => pt.has_engine())
    }

    fn storage(&self) -> Option<Storage> {
        dispatch!(self, pt => pt.storage())
    }

    fn battery(&self) -> Option<&dyn Battery> {
        dispatch!(self, pt => pt.battery())
    }

    fn hybrid(&self) -> Option<HybridSetup> {
        dispatch!(self, pt => pt.hybrid())
    }

    fn machines(&self) -> Vec<Machine<'_>> {
        dispatch!(self, pt => pt.machines())
    }

    fn trace_columns(&self) -> TraceColumns {
        dispatch!(self, pt => pt.trace_columns())
    }
}
