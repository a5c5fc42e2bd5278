//! Battery cells (docs/model.md §11): capacity Q (Ah), nominal voltage, mass,
//! terminal-voltage limits [V_min, V_max], current limit I_max, and tables
//! over SOC of the open-circuit voltage OCV and the charge and discharge
//! resistances R_chg, R_dis (linear between points, held at the ends; Ω).
//! Reading cell files is the loader's job (`config`).

use crate::error::{require_positive, Error, Result};
use crate::table::{SegmentCursor, Table1D};

/// The values a cell is built from (SI: Ah, V, kg, A, Ω).
#[derive(Debug, Clone, PartialEq)]
pub struct CellParams {
    /// Capacity Q, Ah.
    pub capacity_ah: f64,
    /// Nominal voltage, V.
    pub nominal_voltage_v: f64,
    /// Cell mass, kg.
    pub mass_kg: f64,
    /// Lowest terminal voltage, V.
    pub min_voltage_v: f64,
    /// Highest terminal voltage, V.
    pub max_voltage_v: f64,
    /// Largest current magnitude, A.
    pub max_current_a: f64,
    /// SOC axis of the tables, fractions strictly increasing in [0, 1].
    pub soc: Vec<f64>,
    /// Open-circuit voltage at each SOC, V.
    pub ocv_v: Vec<f64>,
    /// Charge resistance at each SOC, Ω.
    pub r_charge_ohm: Vec<f64>,
    /// Discharge resistance at each SOC, Ω.
    pub r_discharge_ohm: Vec<f64>,
}

impl CellParams {
    fn check_voltages(&self) -> Result<()> {
        if self.min_voltage_v >= self.max_voltage_v {
            return Err(Error::invalid(
                "battery.cell.min_voltage_v",
                format!(
                    "must be below max_voltage_v ({} V), got {} V",
                    self.max_voltage_v, self.min_voltage_v
                ),
            ));
        }
        let nominal = self.nominal_voltage_v;
        if nominal < self.min_voltage_v || nominal > self.max_voltage_v {
            return Err(Error::invalid(
                "battery.cell.nominal_voltage_v",
                format!(
                    "must lie within min_voltage_v and max_voltage_v ({} to {} V), got {nominal} V",
                    self.min_voltage_v, self.max_voltage_v
                ),
            ));
        }
        Ok(())
    }

    fn check_soc_axis(&self) -> Result<()> {
        // Table1D checks the count and the strict increase.
        Table1D::new("battery.cell.soc", self.soc.clone(), self.soc.clone())?;
        if let Some(bad) = self.soc.iter().find(|s| !(0.0..=1.0).contains(*s)) {
            return Err(Error::invalid(
                "battery.cell.soc",
                format!("values must lie within 0 and 1, got {bad}"),
            ));
        }
        Ok(())
    }

    /// A table over SOC of `values` (positive, one per SOC); `field` names them.
    fn table(&self, field: &str, values: &[f64]) -> Result<Table1D> {
        if values.len() != self.soc.len() {
            return Err(Error::invalid(
                field,
                format!("has {} values but soc has {}", values.len(), self.soc.len()),
            ));
        }
        if let Some(bad) = values.iter().find(|v| !(v.is_finite() && **v > 0.0)) {
            return Err(Error::invalid(
                field,
                format!("values must be positive numbers, got {bad}"),
            ));
        }
        Table1D::new("battery.cell.soc", self.soc.clone(), values.to_vec())
    }
}

/// A validated cell (SI inside: V, A, Ah, Ω, kg).
#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    capacity_ah: f64,
    nominal_voltage_v: f64,
    mass_kg: f64,
    min_voltage_v: f64,
    max_voltage_v: f64,
    max_current_a: f64,
    ocv_v: Table1D,
    r_charge_ohm: Table1D,
    r_discharge_ohm: Table1D,
}

impl Cell {
    /// Validates the values and builds the cell; errors name
    /// `battery.cell.<key>` (resistance keys as written in files, in mΩ).
    pub fn new(params: CellParams) -> Result<Self> {
        require_positive("battery.cell.capacity_ah", params.capacity_ah)?;
        require_positive("battery.cell.nominal_voltage_v", params.nominal_voltage_v)?;
        require_positive("battery.cell.mass_kg", params.mass_kg)?;
        require_positive("battery.cell.min_voltage_v", params.min_voltage_v)?;
        require_positive("battery.cell.max_voltage_v", params.max_voltage_v)?;
        require_positive("battery.cell.max_current_a", params.max_current_a)?;
        params.check_voltages()?;
        params.check_soc_axis()?;
        Ok(Cell {
            capacity_ah: params.capacity_ah,
            nominal_voltage_v: params.nominal_voltage_v,
            mass_kg: params.mass_kg,
            min_voltage_v: params.min_voltage_v,
            max_voltage_v: params.max_voltage_v,
            max_current_a: params.max_current_a,
            ocv_v: params.table("battery.cell.ocv_v", &params.ocv_v)?,
            r_charge_ohm: params.table("battery.cell.r_charge_mohm", &params.r_charge_ohm)?,
            r_discharge_ohm: params
                .table("battery.cell.r_discharge_mohm", &params.r_discharge_ohm)?,
        })
    }

    /// Capacity Q, Ah.
    pub fn capacity_ah(&self) -> f64 {
        self.capacity_ah
    }

    /// Nominal voltage, V.
    pub fn nominal_voltage_v(&self) -> f64 {
        self.nominal_voltage_v
    }

    /// Cell mass, kg.
    pub fn mass_kg(&self) -> f64 {
        self.mass_kg
    }

    /// Lowest and highest terminal voltage, V.
    pub fn voltage_limits_v(&self) -> (f64, f64) {
        (self.min_voltage_v, self.max_voltage_v)
    }

    /// Largest current magnitude, A.
    pub fn max_current_a(&self) -> f64 {
        self.max_current_a
    }

    /// OCV and both resistances at `soc` with one table search (the three
    /// tables share the SOC axis).
    #[inline]
    pub fn state(&self, soc: f64) -> CellState {
        self.state_from(soc, &mut SegmentCursor::default())
    }

    /// [`Cell::state`], the table search started from `cursor` (which
    /// then holds the SOC's cell).
    #[inline]
    pub fn state_from(&self, soc: f64, cursor: &mut SegmentCursor) -> CellState {
        let at = self.ocv_v.segment_from(soc, cursor);
        CellState {
            ocv_v: self.ocv_v.value_at(at),
            r_charge_ohm: self.r_charge_ohm.value_at(at),
            r_discharge_ohm: self.r_discharge_ohm.value_at(at),
        }
    }

    /// The SOC axis of the tables, increasing.
    pub fn soc_points(&self) -> &[f64] {
        self.ocv_v.x()
    }

    /// Open-circuit voltage at `soc`, V.
    #[inline]
    pub fn ocv_v(&self, soc: f64) -> f64 {
        self.ocv_v.eval(soc)
    }

    /// Charge resistance at `soc`, Ω.
    #[inline]
    pub fn charge_resistance_ohm(&self, soc: f64) -> f64 {
        self.r_charge_ohm.eval(soc)
    }

    /// Discharge resistance at `soc`, Ω.
    #[inline]
    pub fn discharge_resistance_ohm(&self, soc: f64) -> f64 {
        self.r_discharge_ohm.eval(soc)
    }
}

/// A cell's electrical state at one SOC.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CellState {
    /// Open-circuit voltage, V.
    pub ocv_v: f64,
    /// Charge resistance, Ω.
    pub r_charge_ohm: f64,
    /// Discharge resistance, Ω.
    pub r_discharge_ohm: f64,
}
