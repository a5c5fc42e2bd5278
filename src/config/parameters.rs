//! The numeric fields of a vehicle file that a design problem can vary, by
//! dotted path (`engine.displacement_l`, `battery.series`, …): each resolves
//! once to a typed setter on [`VehicleSpec`], so a design is the base spec
//! with its values set — no TOML per design.
//!
//! Integer fields (cell counts, modules) take whole numbers only. A field
//! left at its default in the file can be set; a field of a table the file
//! does not have cannot (except the optional `[electrical]` and `[hybrid]`
//! tables, created with their defaults).

use super::components::CellSource;
use super::vehicle::VehicleSpec;
use crate::error::{Error, Result};

/// The kind of values a field takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ValueKind {
    /// Real numbers.
    Real,
    /// Whole numbers from 0 to 2³² − 1.
    Integer,
}

/// Sets one field of a spec; `None` when its table is absent.
type Setter = fn(&mut VehicleSpec, f64) -> Option<()>;

/// A resolved, settable numeric field.
#[derive(Debug, Clone, Copy)]
pub struct Parameter {
    /// The dotted path, as written.
    pub path: &'static str,
    /// Real or integer.
    pub kind: ValueKind,
    set: Setter,
}

macro_rules! real {
    ($path:literal, |$s:ident, $v:ident| $body:expr) => {
        Parameter {
            path: $path,
            kind: ValueKind::Real,
            set: |$s, $v| {
                $body;
                Some(())
            },
        }
    };
}

macro_rules! integer {
    ($path:literal, |$s:ident, $v:ident| $body:expr) => {
        Parameter {
            path: $path,
            kind: ValueKind::Integer,
            set: |$s, $v| {
                let $v = $v as u32;
                $body;
                Some(())
            },
        }
    };
}

fn inline_cell(spec: &mut VehicleSpec) -> Option<&mut super::components::CellSpec> {
    match &mut spec.battery.as_mut()?.cell {
        CellSource::Inline(cell) => Some(cell),
        CellSource::File(_) => None,
    }
}

fn road_load(spec: &mut VehicleSpec) -> Option<&mut super::glider::RoadLoadSpec> {
    spec.glider.road_load.as_mut()
}

/// Every settable field.
pub const PARAMETERS: &[Parameter] = &[
    real!("glider.mass_kg", |s, v| s.glider.mass_kg = v),
    real!("glider.gvwr_kg", |s, v| s.glider.gvwr_kg = v),
    real!("glider.cda_m2", |s, v| s.glider.cda_m2 = Some(v)),
    real!("glider.crr", |s, v| s.glider.crr = Some(v)),
    real!("glider.air_density_kg_per_m3", |s, v| s
        .glider
        .air_density_kg_per_m3 =
        Some(v)),
    real!("glider.road_load.a_n", |s, v| road_load(s)?.a_n = Some(v)),
    real!("glider.road_load.b_n_per_mps", |s, v| road_load(s)?
        .b_n_per_mps =
        Some(v)),
    real!("glider.road_load.c_n_per_mps2", |s, v| road_load(s)?
        .c_n_per_mps2 =
        Some(v)),
    real!("glider.road_load.a_lbf", |s, v| road_load(s)?.a_lbf =
        Some(v)),
    real!("glider.road_load.b_lbf_per_mph", |s, v| road_load(s)?
        .b_lbf_per_mph =
        Some(v)),
    real!("glider.road_load.c_lbf_per_mph2", |s, v| road_load(s)?
        .c_lbf_per_mph2 =
        Some(v)),
    real!("glider.road_load.test_mass_kg", |s, v| road_load(s)?
        .test_mass_kg =
        Some(v)),
    real!("glider.wheel_radius_m", |s, v| s.glider.wheel_radius_m = v),
    real!("glider.gravity_mps2", |s, v| s.glider.gravity_mps2 = v),
    real!("glider.rotating_mass_factor", |s, v| s
        .glider
        .rotating_mass_factor =
        v),
    real!("simulation.dt_s", |s, v| s.simulation.dt_s = Some(v)),
    real!("simulation.min_rpm_in_gear_rpm", |s, v| s
        .simulation
        .min_rpm_in_gear_rpm =
        v),
    real!("simulation.wot_dt_s", |s, v| s.simulation.wot_dt_s = v),
    real!("engine.displacement_l", |s, v| s
        .engine
        .as_mut()?
        .displacement_l =
        Some(v)),
    real!("engine.stroke_mm", |s, v| s.engine.as_mut()?.stroke_mm =
        Some(v)),
    real!("engine.redline_rpm", |s, v| s
        .engine
        .as_mut()?
        .redline_rpm = Some(v)),
    real!("engine.mass_kg", |s, v| s.engine.as_mut()?.mass_kg =
        Some(v)),
    real!("engine.idle_rpm", |s, v| s.engine.as_mut()?.idle_rpm = v),
    real!("engine.pma_max_bar", |s, v| s
        .engine
        .as_mut()?
        .pma_max_bar = Some(v)),
    real!("engine.peak_torque_nm", |s, v| s
        .engine
        .as_mut()?
        .peak_torque_nm =
        Some(v)),
    real!("engine.launch_rpm", |s, v| s.engine.as_mut()?.launch_rpm =
        Some(v)),
    real!("engine.accessory_w", |s, v| s
        .engine
        .as_mut()?
        .accessory_w = v),
    real!("engine.lhv_mj_per_kg", |s, v| s
        .engine
        .as_mut()?
        .lhv_mj_per_kg = Some(v)),
    real!("engine.reference.displacement_l", |s, v| s
        .engine
        .as_mut()?
        .reference
        .displacement_l =
        v),
    real!("engine.reference.stroke_mm", |s, v| s
        .engine
        .as_mut()?
        .reference
        .stroke_mm = v),
    real!("engine.reference.redline_rpm", |s, v| s
        .engine
        .as_mut()?
        .reference
        .redline_rpm = v),
    real!("engine.reference.mass_kg", |s, v| s
        .engine
        .as_mut()?
        .reference
        .mass_kg = v),
    real!("transmission.final_drive", |s, v| s
        .transmission
        .as_mut()?
        .final_drive =
        Some(v)),
    real!("transmission.ratio_scale", |s, v| s
        .transmission
        .as_mut()?
        .ratio_scale = v),
    real!("transmission.ratio", |s, v| s
        .transmission
        .as_mut()?
        .ratio = Some(v)),
    real!("transmission.efficiency", |s, v| s
        .transmission
        .as_mut()?
        .efficiency = v),
    real!("transmission.mass_kg", |s, v| s
        .transmission
        .as_mut()?
        .mass_kg = v),
    real!("fuel.lhv_mj_per_kg", |s, v| s
        .fuel
        .as_mut()?
        .lhv_mj_per_kg = v),
    real!("fuel.density_kg_per_l", |s, v| s
        .fuel
        .as_mut()?
        .density_kg_per_l = v),
    real!("fuel.tank_l", |s, v| s.fuel.as_mut()?.tank_l = v),
    real!("fuel.wtw_ghg_g_per_kwh", |s, v| s
        .fuel
        .as_mut()?
        .wtw_ghg_g_per_kwh = v),
    real!("motor.peak_torque_nm", |s, v| s
        .motor
        .as_mut()?
        .peak_torque_nm = Some(v)),
    real!("motor.peak_power_w", |s, v| s
        .motor
        .as_mut()?
        .peak_power_w = Some(v)),
    real!("motor.max_rpm", |s, v| s.motor.as_mut()?.max_rpm = Some(v)),
    real!("motor.rotor_volume_m3", |s, v| s
        .motor
        .as_mut()?
        .rotor_volume_m3 =
        Some(v)),
    real!("motor.rotor_radius_m", |s, v| s
        .motor
        .as_mut()?
        .rotor_radius_m = Some(v)),
    real!("motor.power_scale", |s, v| s.motor.as_mut()?.power_scale =
        v),
    real!("motor.mass_kg", |s, v| s.motor.as_mut()?.mass_kg = Some(v)),
    real!("motor.specific_power_w_per_kg", |s, v| s
        .motor
        .as_mut()?
        .specific_power_w_per_kg =
        Some(v)),
    integer!("battery.series", |s, v| s.battery.as_mut()?.series = v),
    integer!("battery.parallel", |s, v| s.battery.as_mut()?.parallel = v),
    integer!("battery.modules", |s, v| s.battery.as_mut()?.modules = v),
    real!("battery.soc_min", |s, v| s.battery.as_mut()?.soc_min = v),
    real!("battery.soc_max", |s, v| s.battery.as_mut()?.soc_max = v),
    real!("battery.module_mass_per_cell_kg", |s, v| s
        .battery
        .as_mut()?
        .module_mass_per_cell_kg =
        Some(v)),
    real!("battery.pack_overhead", |s, v| s
        .battery
        .as_mut()?
        .pack_overhead = Some(v)),
    real!("battery.cell.capacity_ah", |s, v| inline_cell(s)?
        .capacity_ah = v),
    real!("battery.cell.nominal_voltage_v", |s, v| inline_cell(s)?
        .nominal_voltage_v =
        v),
    real!("battery.cell.mass_kg", |s, v| inline_cell(s)?.mass_kg = v),
    real!("battery.cell.min_voltage_v", |s, v| inline_cell(s)?
        .min_voltage_v = v),
    real!("battery.cell.max_voltage_v", |s, v| inline_cell(s)?
        .max_voltage_v = v),
    real!("battery.cell.max_current_a", |s, v| inline_cell(s)?
        .max_current_a = v),
    real!("electrical.accessory_w", |s, v| s
        .electrical
        .get_or_insert_with(Default::default)
        .accessory_w = v),
    real!("electrical.charger_efficiency", |s, v| s
        .electrical
        .get_or_insert_with(Default::default)
        .charger_efficiency =
        v),
    real!("electrical.regen_share", |s, v| s
        .electrical
        .get_or_insert_with(Default::default)
        .regen_share = v),
    real!("electrical.grid_ghg_g_per_kwh", |s, v| s
        .electrical
        .get_or_insert_with(Default::default)
        .grid_ghg_g_per_kwh =
        v),
    real!("hybrid.cs_soc_target", |s, v| s
        .hybrid
        .get_or_insert_with(Default::default)
        .cs_soc_target = v),
    real!("hybrid.equivalence_factor", |s, v| s
        .hybrid
        .get_or_insert_with(Default::default)
        .equivalence_factor =
        v),
    real!("hybrid.soc_gain", |s, v| s
        .hybrid
        .get_or_insert_with(Default::default)
        .soc_gain = v),
    real!("hybrid.start_fuel_j", |s, v| s
        .hybrid
        .get_or_insert_with(Default::default)
        .start_fuel_j = v),
    real!("hybrid.thermostat_band", |s, v| s
        .hybrid
        .get_or_insert_with(Default::default)
        .thermostat_band = v),
    real!("hybrid.thermostat_charge_w", |s, v| s
        .hybrid
        .get_or_insert_with(Default::default)
        .thermostat_charge_w =
        v),
    real!("requirements.energy_wh_per_km", |s, v| s
        .requirements
        .energy_wh_per_km =
        v),
    real!("requirements.ghg_g_per_km", |s, v| s
        .requirements
        .ghg_g_per_km = v),
    real!("requirements.range_km", |s, v| s.requirements.range_km = v),
    real!("requirements.top_speed_kph", |s, v| s
        .requirements
        .top_speed_kph = v),
    real!("requirements.accel_0_60_mph_s", |s, v| s
        .requirements
        .accel_0_60_mph_s =
        v),
    real!("requirements.sustained_grade_pct", |s, v| s
        .requirements
        .sustained_grade_pct =
        v),
    real!("requirements.sustained_grade_speed_mph", |s, v| s
        .requirements
        .sustained_grade_speed_mph =
        v),
    real!("requirements.sustained_grade_duration_min", |s, v| s
        .requirements
        .sustained_grade_duration_min =
        v),
    real!("extra_mass_kg", |s, v| s.extra_mass_kg = v),
];

impl Parameter {
    /// The field at dotted `path` of `spec`; an error (naming `field`) for
    /// a path that is no numeric field, or whose table `spec` lacks.
    pub fn resolve(field: &str, path: &str, spec: &VehicleSpec) -> Result<Self> {
        let parameter = PARAMETERS
            .iter()
            .find(|p| p.path == path)
            .copied()
            .ok_or_else(|| {
                Error::invalid(
                    field,
                    format!("unknown field: `{path}` is not a numeric field of a vehicle file"),
                )
            })?;
        let mut probe = spec.clone();
        if (parameter.set)(&mut probe, 0.0).is_none() {
            let table = path.rsplit_once('.').map_or(path, |(table, _)| table);
            return Err(Error::invalid(
                field,
                format!("unknown path: the vehicle has no [{table}] table"),
            ));
        }
        Ok(parameter)
    }

    /// Whether `value` is one this field takes.
    pub fn accepts(&self, value: f64) -> bool {
        match self.kind {
            ValueKind::Real => value.is_finite(),
            ValueKind::Integer => {
                value.fract() == 0.0 && (0.0..=f64::from(u32::MAX)).contains(&value)
            }
        }
    }

    /// Sets the field of `spec` to `value` (checked by [`Parameter::accepts`]).
    pub fn set(&self, spec: &mut VehicleSpec, value: f64) -> Result<()> {
        if !self.accepts(value) {
            return Err(Error::invalid(
                self.path,
                format!("cannot take the value {value}"),
            ));
        }
        (self.set)(spec, value).ok_or_else(|| Error::invalid(self.path, "its table is missing"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_are_unique_and_dotted() {
        for (i, p) in PARAMETERS.iter().enumerate() {
            assert!(
                PARAMETERS[..i].iter().all(|o| o.path != p.path),
                "{}",
                p.path
            );
            assert!(!p.path.starts_with('.') && !p.path.ends_with('.'));
        }
    }
}
