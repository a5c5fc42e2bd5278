//! The vehicle file's tables as written ([`VehicleSpec`]) and how they build
//! a runtime [`Vehicle`]: the powertrain kind (`[powertrain] kind`, inferred
//! from the component tables with a note when absent), which tables each
//! kind needs and which it does not use (an error), the test procedure, the
//! requirements, and the masses through [`crate::vehicle::VehicleBuilder`].

use std::path::Path;

use serde::Deserialize;

use super::components::{BatterySpec, EngineSpec, MotorSpec, TransmissionSpec};
use super::glider::GliderSpec;
use crate::components::battery::{BatteryModel, SocWindow};
use crate::components::engine::EngineModel;
use crate::components::fuel::Fuel;
use crate::components::transmission::Transmission;
use crate::cycle::load_cycle;
use crate::error::{require_at_least, require_non_negative, require_positive, Error, Result};
use crate::metrics::{self, Capabilities};
use crate::powertrain::control::{ControlSettings, Strategy};
use crate::powertrain::parallel::HybridSettings;
use crate::powertrain::{
    AnyPowertrain, Conventional, Electric, ElectricalSettings, Parallel, PowertrainKind,
};
use crate::procedure::{Procedure, ProcedureCycle};
use crate::requirement::{ecocar_requirements, Bound, EcocarTargets, Requirement};
use crate::units::MPS_PER_MPH;
use crate::vehicle::{Simulation, Vehicle};

/// The vehicle file's tables, as written.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleSpec {
    /// Display name (default: the file stem).
    pub name: Option<String>,
    /// Free-text description.
    pub description: Option<String>,
    /// `[powertrain]`: the kind.
    pub powertrain: Option<PowertrainSpec>,
    /// `[glider]`.
    pub glider: GliderSpec,
    /// `[simulation]`.
    #[serde(default)]
    pub simulation: Simulation,
    /// `[engine]`.
    pub engine: Option<EngineSpec>,
    /// `[transmission]`.
    pub transmission: Option<TransmissionSpec>,
    /// `[fuel]`.
    pub fuel: Option<Fuel>,
    /// `[motor]`.
    pub motor: Option<MotorSpec>,
    /// `[battery]`.
    pub battery: Option<BatterySpec>,
    /// `[electrical]`.
    pub electrical: Option<ElectricalSpec>,
    /// `[hybrid]`.
    pub hybrid: Option<HybridSpec>,
    /// `[procedure]`.
    pub procedure: Option<ProcedureSpec>,
    /// `[requirements]`.
    #[serde(default)]
    pub requirements: RequirementsSpec,
    /// Declared extra mass, kg.
    #[serde(default)]
    pub extra_mass_kg: f64,
    /// `[sweep]`: read by the sweep, not by the vehicle.
    #[serde(rename = "sweep", default, skip_serializing)]
    pub sweep: Option<toml::Value>,
}

/// `[powertrain]`: which architecture the component tables form.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PowertrainSpec {
    /// `conventional`, `electric` or `parallel`.
    pub kind: PowertrainKind,
}

/// `[electrical]`: the electrical side of an electrified vehicle.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ElectricalSpec {
    /// Electrical accessory load on the battery, W.
    pub accessory_w: f64,
    /// Wall-to-battery charger efficiency.
    pub charger_efficiency: f64,
    /// Share of the braking force offered to regeneration.
    pub regen_share: f64,
    /// WTW GHG of grid electricity at the wall, g CO2e/kWh.
    pub grid_ghg_g_per_kwh: f64,
}

impl Default for ElectricalSpec {
    fn default() -> Self {
        ElectricalSpec {
            accessory_w: 0.0,
            charger_efficiency: 0.90,
            regen_share: 1.0,
            grid_ghg_g_per_kwh: 489.0,
        }
    }
}

impl ElectricalSpec {
    fn settings(&self) -> Result<ElectricalSettings> {
        require_non_negative("electrical.accessory_w", self.accessory_w)?;
        require_non_negative("electrical.grid_ghg_g_per_kwh", self.grid_ghg_g_per_kwh)?;
        if !(self.charger_efficiency > 0.0 && self.charger_efficiency <= 1.0) {
            return Err(Error::invalid(
                "electrical.charger_efficiency",
                format!("must be in (0, 1], got {}", self.charger_efficiency),
            ));
        }
        if !(0.0..=1.0).contains(&self.regen_share) {
            return Err(Error::invalid(
                "electrical.regen_share",
                format!("must be in [0, 1], got {}", self.regen_share),
            ));
        }
        Ok(ElectricalSettings {
            accessory_w: self.accessory_w,
            regen_share: self.regen_share,
            charger_efficiency: self.charger_efficiency,
        })
    }
}

/// `[hybrid]`: test procedure and energy management of a parallel hybrid.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HybridSpec {
    /// Charged from the grid: run the charge-depleting test.
    pub plug_in: bool,
    /// Charge-sustaining SOC target, fraction.
    pub cs_soc_target: f64,
    /// Charge-sustaining strategy.
    pub strategy: Strategy,
    /// ECMS base equivalence factor s₀ (fuel W per chemical W).
    pub equivalence_factor: f64,
    /// ECMS SOC feedback gain: s = s₀ + gain·(target − SOC).
    pub soc_gain: f64,
    /// Fuel energy charged per engine start, J.
    pub start_fuel_j: f64,
    /// Thermostat half band, fraction of SOC.
    pub thermostat_band: f64,
    /// Thermostat charging power while on, W.
    pub thermostat_charge_w: f64,
}

impl Default for HybridSpec {
    fn default() -> Self {
        HybridSpec {
            plug_in: true,
            cs_soc_target: 0.30,
            strategy: Strategy::Ecms,
            equivalence_factor: 2.5,
            soc_gain: 5.0,
            start_fuel_j: 0.0,
            thermostat_band: 0.03,
            thermostat_charge_w: 10_000.0,
        }
    }
}

impl HybridSpec {
    fn settings(&self, window: SocWindow) -> Result<(HybridSettings, ControlSettings)> {
        if !(self.cs_soc_target > window.min && self.cs_soc_target < window.max) {
            return Err(Error::invalid(
                "hybrid.cs_soc_target",
                format!(
                    "must lie inside the SOC window ({}, {}), got {}",
                    window.min, window.max, self.cs_soc_target
                ),
            ));
        }
        require_positive("hybrid.equivalence_factor", self.equivalence_factor)?;
        require_non_negative("hybrid.soc_gain", self.soc_gain)?;
        require_non_negative("hybrid.start_fuel_j", self.start_fuel_j)?;
        require_positive("hybrid.thermostat_band", self.thermostat_band)?;
        require_non_negative("hybrid.thermostat_charge_w", self.thermostat_charge_w)?;
        let hybrid = HybridSettings {
            plug_in: self.plug_in,
            cs_soc_target: self.cs_soc_target,
            start_fuel_j: self.start_fuel_j,
        };
        let control = ControlSettings {
            strategy: self.strategy,
            equivalence_factor: self.equivalence_factor,
            soc_gain: self.soc_gain,
            thermostat_band: self.thermostat_band,
            thermostat_charge_w: self.thermostat_charge_w,
        };
        Ok((hybrid, control))
    }
}

/// `[procedure]`: a preset, or cycles with weights.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProcedureSpec {
    /// A named procedure (`ecocar`, `epa_combined`, `wltp`, `nedc`).
    pub preset: Option<String>,
    /// Cycles (standard names or CSV files relative to the vehicle file)
    /// with weights on per-distance results.
    pub cycles: Option<Vec<ProcedureCycleSpec>>,
    /// The cycle a sweep reports per-cycle ranges for (default: the first).
    pub range_cycle: Option<String>,
}

/// One `procedure.cycles` entry.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProcedureCycleSpec {
    /// A standard cycle name or a cycle CSV file.
    pub cycle: String,
    /// Weight on per-distance quantities.
    pub weight: f64,
}

impl ProcedureSpec {
    fn build(&self) -> Result<Procedure> {
        match (&self.preset, &self.cycles) {
            (Some(_), Some(_)) => Err(Error::invalid(
                "procedure",
                "give either `preset` or `cycles`, not both",
            )),
            (Some(preset), None) => {
                Procedure::preset(preset)?.with_range_cycle(self.range_cycle.clone())
            }
            (None, Some(cycles)) => {
                let cycles = cycles
                    .iter()
                    .enumerate()
                    .map(|(i, c)| {
                        let cycle = load_cycle(&c.cycle).map_err(|e| {
                            Error::invalid(format!("procedure.cycles[{i}].cycle"), e.to_string())
                        })?;
                        Ok(ProcedureCycle::new(cycle, c.weight))
                    })
                    .collect::<Result<_>>()?;
                Procedure::custom(cycles, self.range_cycle.clone())
            }
            (None, None) => Err(Error::invalid(
                "procedure",
                "give `preset = \"ecocar\"` or `cycles = [{ cycle = \"udds\", weight = 0.55 }, …]`",
            )),
        }
    }
}

/// `[requirements]`: the EcoCAR targets (each optional, docs/model.md §15), the
/// sustained-grade test, and bounds on any other metric.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RequirementsSpec {
    /// Weighted energy, below, Wh/km.
    pub energy_wh_per_km: f64,
    /// Weighted WTW GHG, below, g CO2e/km.
    pub ghg_g_per_km: f64,
    /// Range, above, km.
    pub range_km: f64,
    /// Top speed, above, km/h.
    pub top_speed_kph: f64,
    /// 0–60 mph, below, s.
    pub accel_0_60_mph_s: f64,
    /// Sustained grade at GVWR, at least, %.
    pub sustained_grade_pct: f64,
    /// Speed of the sustained-grade test, mph.
    pub sustained_grade_speed_mph: f64,
    /// Duration of the sustained-grade test, min.
    pub sustained_grade_duration_min: f64,
    /// Bounds on further metrics.
    pub checks: Vec<CheckSpec>,
}

impl Default for RequirementsSpec {
    fn default() -> Self {
        let t = EcocarTargets::default();
        RequirementsSpec {
            energy_wh_per_km: t.energy_wh_per_km,
            ghg_g_per_km: t.ghg_g_per_km,
            range_km: t.range_km,
            top_speed_kph: t.top_speed_kph,
            accel_0_60_mph_s: t.accel_0_60_mph_s,
            sustained_grade_pct: t.sustained_grade_pct,
            sustained_grade_speed_mph: 60.0,
            sustained_grade_duration_min: 20.0,
            checks: Vec::new(),
        }
    }
}

/// One `requirements.checks` entry: a bound on a metric.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CheckSpec {
    /// The requirement's name (default: the metric's).
    pub name: Option<String>,
    /// The metric (a name `pevsize` reports, e.g. `mpg`).
    pub metric: String,
    /// At most this value.
    pub max: Option<f64>,
    /// At least this value.
    pub min: Option<f64>,
    /// Strictly below this value.
    pub below: Option<f64>,
    /// Strictly above this value.
    pub above: Option<f64>,
}

impl CheckSpec {
    /// A bound on a metric, from its one bound key; `field` names it.
    pub fn requirement(&self, field: &str) -> Result<Requirement> {
        let bounds = [
            (Bound::AtMost, self.max),
            (Bound::AtLeast, self.min),
            (Bound::Below, self.below),
            (Bound::Above, self.above),
        ];
        let mut given = bounds.iter().filter_map(|(b, v)| v.map(|v| (*b, v)));
        let (Some((bound, target)), None) = (given.next(), given.next()) else {
            return Err(Error::invalid(
                field,
                "give exactly one of `max`, `min`, `below`, `above`",
            ));
        };
        if !target.is_finite() {
            return Err(Error::invalid(
                field,
                format!("the bound must be a finite number, got {target}"),
            ));
        }
        Ok(Requirement {
            name: self.name.clone().unwrap_or_else(|| self.metric.clone()),
            metric: self.metric.clone(),
            bound,
            target,
        })
    }
}

impl RequirementsSpec {
    fn targets(&self) -> Result<EcocarTargets> {
        let targets = [
            ("energy_wh_per_km", self.energy_wh_per_km),
            ("ghg_g_per_km", self.ghg_g_per_km),
            ("range_km", self.range_km),
            ("top_speed_kph", self.top_speed_kph),
            ("accel_0_60_mph_s", self.accel_0_60_mph_s),
            ("sustained_grade_pct", self.sustained_grade_pct),
        ];
        if let Some((name, value)) = targets.iter().find(|(_, v)| !v.is_finite()) {
            return Err(Error::invalid(
                format!("requirements.{name}"),
                format!("must be a finite number, got {value}"),
            ));
        }
        Ok(EcocarTargets {
            energy_wh_per_km: self.energy_wh_per_km,
            ghg_g_per_km: self.ghg_g_per_km,
            range_km: self.range_km,
            top_speed_kph: self.top_speed_kph,
            accel_0_60_mph_s: self.accel_0_60_mph_s,
            sustained_grade_pct: self.sustained_grade_pct,
        })
    }

    /// The EcoCAR six and the checks, in that order.
    fn requirements(&self) -> Result<Vec<Requirement>> {
        require_positive(
            "requirements.sustained_grade_speed_mph",
            self.sustained_grade_speed_mph,
        )?;
        require_positive(
            "requirements.sustained_grade_duration_min",
            self.sustained_grade_duration_min,
        )?;
        let mut list = ecocar_requirements(&self.targets()?);
        for (i, check) in self.checks.iter().enumerate() {
            let requirement = check.requirement(&format!("requirements.checks[{i}]"))?;
            if list.iter().any(|r| r.name == requirement.name) {
                return Err(Error::invalid(
                    format!("requirements.checks[{i}].name"),
                    format!("a requirement `{}` exists already", requirement.name),
                ));
            }
            list.push(requirement);
        }
        Ok(list)
    }
}

impl Simulation {
    fn validate(&self) -> Result<()> {
        if let Some(dt_s) = self.dt_s {
            require_positive("simulation.dt_s", dt_s)?;
        }
        // At most 1.2·10⁶ Euler steps per run.
        require_at_least("simulation.wot_dt_s", self.wot_dt_s, 1e-4)?;
        require_non_negative("simulation.min_rpm_in_gear_rpm", self.min_rpm_in_gear_rpm)
    }
}

/// The component tables a file gives, by name.
fn tables_present(spec: &VehicleSpec) -> [(&'static str, bool); 7] {
    [
        ("engine", spec.engine.is_some()),
        ("transmission", spec.transmission.is_some()),
        ("fuel", spec.fuel.is_some()),
        ("motor", spec.motor.is_some()),
        ("battery", spec.battery.is_some()),
        ("electrical", spec.electrical.is_some()),
        ("hybrid", spec.hybrid.is_some()),
    ]
}

/// Tables a kind needs, and tables it may have.
fn tables_of(kind: Option<PowertrainKind>) -> (&'static [&'static str], &'static [&'static str]) {
    match kind {
        None => (&[], &[]),
        Some(PowertrainKind::Conventional) => (&["engine", "transmission"], &["fuel"]),
        Some(PowertrainKind::Electric) => (&["motor", "transmission", "battery"], &["electrical"]),
        Some(PowertrainKind::Parallel) => (
            &["engine", "motor", "transmission", "battery"],
            &["fuel", "electrical", "hybrid"],
        ),
    }
}

impl VehicleSpec {
    /// The powertrain kind: `[powertrain] kind`, else inferred from the
    /// component tables (with a note that the file should say it).
    fn kind(&self) -> Result<(Option<PowertrainKind>, Option<String>)> {
        if let Some(p) = &self.powertrain {
            return Ok((Some(p.kind), None));
        }
        let kind = match (&self.engine, &self.motor, &self.transmission) {
            (None, None, None) => return Ok((None, None)),
            (Some(_), None, Some(_)) => PowertrainKind::Conventional,
            (None, Some(_), Some(_)) => PowertrainKind::Electric,
            (Some(_), Some(_), Some(_)) => PowertrainKind::Parallel,
            (_, _, None) => {
                return Err(Error::invalid(
                    "transmission",
                    "an engine or motor needs a [transmission] table",
                ))
            }
            (None, None, Some(_)) => {
                return Err(Error::invalid(
                    "transmission",
                    "a [transmission] needs an [engine] or a [motor]",
                ))
            }
        };
        let note = format!(
            "the file has no [powertrain] table: read as `kind = \"{}\"` from its tables; \
             add `[powertrain]` with `kind = \"{}\"` to say so",
            kind.name(),
            kind.name()
        );
        Ok((Some(kind), Some(note)))
    }

    /// Rejects a missing table the kind needs and a table it does not use.
    fn check_tables(&self, kind: Option<PowertrainKind>) -> Result<()> {
        let (needed, optional) = tables_of(kind);
        let what = kind.map_or("a glider (no [powertrain])".to_string(), |k| {
            format!("a {} powertrain", k.name())
        });
        for (table, present) in tables_present(self) {
            if needed.contains(&table) && !present {
                return Err(Error::invalid(
                    table,
                    format!("{what} needs a [{table}] table"),
                ));
            }
            if present && !needed.contains(&table) && !optional.contains(&table) {
                return Err(Error::invalid(
                    table,
                    format!("{what} does not use a [{table}] table: remove it"),
                ));
            }
        }
        Ok(())
    }

    /// Validates the tables and builds the vehicle; `default_name` when the
    /// file has no `name`; cell files are read relative to `base_dir`
    /// (`None`: only absolute paths are allowed).
    pub fn build(&self, default_name: &str, base_dir: Option<&Path>) -> Result<Vehicle> {
        let glider = self.glider.build()?;
        self.simulation.validate()?;
        require_non_negative("extra_mass_kg", self.extra_mass_kg)?;
        let fuel = self.fuel.clone().unwrap_or_default();
        fuel.validate()?;
        let (kind, note) = self.kind()?;
        self.check_tables(kind)?;
        let requirements = self.requirements.requirements()?;
        let procedure = match &self.procedure {
            Some(p) => p.build()?,
            None => Procedure::ecocar(),
        };
        let electrical = self.electrical.clone().unwrap_or_default();
        let name = self
            .name
            .clone()
            .unwrap_or_else(|| default_name.to_string());
        let r = &self.requirements;
        let mut builder = Vehicle::builder(name, glider)
            .simulation(self.simulation.clone())
            .fuel(fuel)
            .procedure(procedure)
            .requirements(requirements)
            .sustained_grade_test(
                r.sustained_grade_speed_mph * MPS_PER_MPH,
                r.sustained_grade_duration_min * 60.0,
            )
            .extra_mass_kg(self.extra_mass_kg)
            .grid_ghg_g_per_kwh(electrical.grid_ghg_g_per_kwh);
        if let Some(description) = &self.description {
            builder = builder.description(description.clone());
        }
        if let Some(note) = note {
            builder = builder.note(note);
        }
        if let Some(kind) = kind {
            builder = builder.powertrain(self.build_powertrain(kind, &electrical, base_dir)?);
        }
        let vehicle = builder.build();
        self.check_requirement_metrics(&vehicle)?;
        Ok(vehicle)
    }

    /// Every requirement must bound a metric the vehicle reports.
    fn check_requirement_metrics(&self, vehicle: &Vehicle) -> Result<()> {
        let Some(pt) = &vehicle.powertrain else {
            return Ok(());
        };
        let caps = Capabilities::of(pt);
        let first_check = vehicle.requirements.len() - self.requirements.checks.len();
        for (i, r) in vehicle.requirements.iter().enumerate().skip(first_check) {
            if metrics::resolve(&r.metric, caps, &vehicle.procedure).is_none() {
                let names: Vec<String> = metrics::available(caps, &vehicle.procedure)
                    .into_iter()
                    .map(|m| m.name)
                    .collect();
                return Err(Error::invalid(
                    format!("requirements.checks[{}].metric", i - first_check),
                    format!(
                        "unknown metric `{}` (this vehicle has: {})",
                        r.metric,
                        names.join(", ")
                    ),
                ));
            }
        }
        Ok(())
    }

    fn build_powertrain(
        &self,
        kind: PowertrainKind,
        electrical: &ElectricalSpec,
        base_dir: Option<&Path>,
    ) -> Result<AnyPowertrain> {
        let (Some(transmission), engine, motor) = (&self.transmission, &self.engine, &self.motor)
        else {
            return Err(Error::invalid("transmission", "is missing"));
        };
        Ok(match kind {
            PowertrainKind::Conventional => {
                let engine = engine
                    .as_ref()
                    .ok_or_else(|| Error::invalid("engine", "is missing"))?;
                AnyPowertrain::Conventional(Box::new(self.conventional(
                    engine,
                    transmission,
                    base_dir,
                )?))
            }
            PowertrainKind::Electric => {
                let motor = motor
                    .as_ref()
                    .ok_or_else(|| Error::invalid("motor", "is missing"))?;
                AnyPowertrain::Electric(Box::new(self.electric(
                    motor,
                    transmission,
                    electrical,
                    base_dir,
                )?))
            }
            PowertrainKind::Parallel => {
                let (Some(engine), Some(motor)) = (engine, motor) else {
                    return Err(Error::invalid(
                        "engine",
                        "a parallel hybrid needs [engine] and [motor]",
                    ));
                };
                AnyPowertrain::Parallel(Box::new(self.parallel(
                    engine,
                    motor,
                    transmission,
                    electrical,
                    base_dir,
                )?))
            }
        })
    }

    fn conventional(
        &self,
        engine_spec: &EngineSpec,
        transmission: &TransmissionSpec,
        base_dir: Option<&Path>,
    ) -> Result<Conventional> {
        let engine = self.engine_model(engine_spec, base_dir)?;
        let launch_radps = engine_spec.given_launch_speed_radps(&engine)?;
        let gearbox = transmission.build()?;
        require_non_negative("engine.accessory_w", engine_spec.accessory_w)?;
        let control = self.simulation.conventional_control();
        let conventional = Conventional::new(engine, gearbox, engine_spec.accessory_w, control);
        Ok(match launch_radps {
            Some(w) => conventional.with_launch_speed_radps(w),
            None => conventional,
        })
    }

    /// The engine, a map engine's fuel flow at the `[fuel]` table's
    /// heating value unless the engine gives its own.
    fn engine_model(&self, spec: &EngineSpec, base_dir: Option<&Path>) -> Result<EngineModel> {
        let lhv_mj_per_kg = self.fuel.as_ref().map_or_else(
            || crate::components::fuel::Fuel::default().lhv_mj_per_kg,
            |f| f.lhv_mj_per_kg,
        );
        spec.build(lhv_mj_per_kg, base_dir)
    }

    fn battery(&self, base_dir: Option<&Path>) -> Result<(BatteryModel, SocWindow)> {
        let battery = self.battery.as_ref().ok_or_else(|| {
            Error::invalid("battery", "a vehicle with a motor needs a [battery] table")
        })?;
        let window = SocWindow {
            min: battery.soc_min,
            max: battery.soc_max,
        };
        Ok((BatteryModel::Cells(battery.build(base_dir)?), window))
    }

    fn electric(
        &self,
        motor: &MotorSpec,
        transmission: &TransmissionSpec,
        electrical: &ElectricalSpec,
        base_dir: Option<&Path>,
    ) -> Result<Electric> {
        let reduction = transmission.build()?;
        if reduction.gear_count() != 1 {
            return Err(Error::invalid(
                "transmission",
                "an electric vehicle needs a single reduction (`ratio`), not `gears`",
            ));
        }
        let (battery, window) = self.battery(base_dir)?;
        Ok(Electric::new(
            motor.build(base_dir)?,
            reduction,
            battery,
            window,
            electrical.settings()?,
        ))
    }

    fn parallel(
        &self,
        engine_spec: &EngineSpec,
        motor: &MotorSpec,
        transmission: &TransmissionSpec,
        electrical: &ElectricalSpec,
        base_dir: Option<&Path>,
    ) -> Result<Parallel> {
        let engine = self.engine_model(engine_spec, base_dir)?;
        let launch_radps = engine_spec.given_launch_speed_radps(&engine)?;
        if engine_spec.accessory_w != 0.0 {
            return Err(Error::invalid(
                "engine.accessory_w",
                "a hybrid's accessories are electrical: use [electrical] accessory_w",
            ));
        }
        let (battery, window) = self.battery(base_dir)?;
        let (hybrid, control) = self.hybrid.clone().unwrap_or_default().settings(window)?;
        let parallel = Parallel::new(
            engine,
            motor.build(base_dir)?,
            transmission.build()?,
            battery,
            window,
            electrical.settings()?,
            hybrid,
            control,
        );
        Ok(match launch_radps {
            Some(w) => parallel.with_launch_speed_radps(w),
            None => parallel,
        })
    }
}
