//! Battery: cell tables over SOC, a series–parallel pack, and its steps
//! (docs/model.md §11).
//!
//! Cell ([`Cell`], in the `cell` submodule; read from files as
//! [`CellSpec`](crate::config::components::CellSpec)): capacity Q (Ah),
//! open-circuit voltage OCV(SOC), charge and discharge resistances R_chg(SOC),
//! R_dis(SOC) (linear in SOC, held at the ends; mΩ in files, Ω inside),
//! voltage limits [V_min, V_max], current limit I_max, mass. Pack
//! ([`CellPack`]) of n_s cells in series and n_p in parallel:
//! V_oc = n_s·OCV(SOC), R = n_s·R_cell/n_p, Q_pack = n_p·Q,
//! nominal energy = Q_pack·V_nom·n_s (J inside),
//! mass = n_s·n_p·(m_cell + m_module_per_cell)·(1 + pack_overhead).
//!
//! A step at terminal power P (> 0 discharge, < 0 charge; R = R_dis or R_chg)
//! draws I = (V_oc − √(V_oc² − 4RP))/(2R), computed as the equal and
//! cancellation-free 2P/(V_oc + √(V_oc² − 4RP)). Chemical power V_oc·I,
//! loss I²R, terminal voltage V_oc − I·R, SOC ← SOC − I·Δt/(3600·Q_pack); the
//! state at the start of the step is used throughout.
//!
//! Limits: the step is feasible while V_oc² ≥ 4RP, n_s·V_min ≤ V_oc − I·R ≤
//! n_s·V_max and |I| ≤ n_p·I_max. Terminal power V_oc·I − I²R rises with I up
//! to the vertex I = V_oc/(2R), so the discharge limit is the power at the
//! smallest of the three currents n_p·I_max, (V_oc − n_s·V_min)/R and
//! V_oc/(2R); the charge limit is the power at the smaller of n_p·I_max and
//! (n_s·V_max − V_oc)/R (no vertex when charging). A request beyond a limit is
//! served at the limit and flagged, never an error and never NaN.
//!
//! [`Battery`] is the interface the powertrains use: one table lookup per step
//! ([`Battery::electrical_state`]), the limits of the step within a SOC window,
//! and the step itself. [`PackState`] carries what an energy management needs
//! to price battery power (chemical power as a convex function of terminal
//! power). [`BatteryModel`] is the closed set a vehicle file can name.
//!
//! `modules` groups the series cells; it does not enter the physics or the
//! mass model (which counts module packaging per cell) but must divide
//! `series` (default 1).

use crate::error::{require_non_negative, Error, Result};
use crate::table::SegmentCursor;
use crate::units::C_PER_AH;

mod cell;

pub use cell::{Cell, CellParams, CellState};

/// An electrochemical energy store seen from its terminals.
pub trait Battery {
    /// Open-circuit voltage and resistances at state of charge `soc`
    /// (fraction): one table lookup for a whole step.
    fn electrical_state(&self, soc: f64) -> PackElectrical;

    /// [`Battery::electrical_state`], the table lookup started from
    /// `cursor` (which then holds the SOC's cell): the same state, cheaper
    /// for a SOC that moves little from one call to the next.
    #[inline]
    fn electrical_state_from(&self, soc: f64, _cursor: &mut SegmentCursor) -> PackElectrical {
        self.electrical_state(soc)
    }

    /// Largest discharge and charge terminal powers (both ≥ 0) over a step
    /// of `dt_s` from `soc` with electrical state `state`, respecting the
    /// electrical limits and keeping the SOC within [`soc_min`, `soc_max`], W.
    fn window_limits_with(
        &self,
        state: &PackElectrical,
        soc: f64,
        soc_min: f64,
        soc_max: f64,
        dt_s: f64,
    ) -> (f64, f64);

    /// One step of `dt_s` seconds from `soc` (electrical state `state`) at
    /// terminal power `terminal_power_w` (W, > 0 discharge). A request beyond
    /// a limit (or a NaN request, served as zero) is flagged in
    /// [`BatteryStep::limited`]. Outside the tables' SOC range their end
    /// values hold; keeping the SOC in its window is the caller's job. Does
    /// not allocate or fail.
    fn step_with(
        &self,
        state: &PackElectrical,
        soc: f64,
        terminal_power_w: f64,
        dt_s: f64,
    ) -> BatteryStep;

    /// The SOCs between which the electrical state is linear in the SOC
    /// (its tables' points), increasing; the state is held below the first
    /// and above the last.
    fn soc_breakpoints(&self) -> &[f64];

    /// Charge capacity, Ah.
    fn capacity_ah(&self) -> f64;

    /// Nominal energy (capacity × nominal voltage), J.
    fn nominal_energy_j(&self) -> f64;

    /// Mass, kg.
    fn mass_kg(&self) -> f64;

    /// Largest terminal power the battery can deliver at `soc`, W (≥ 0).
    fn max_discharge_power_w(&self, soc: f64) -> f64;

    /// Largest terminal power the battery can accept at `soc`, as a positive
    /// magnitude, W (≥ 0; the step's power is then −this).
    fn max_charge_power_w(&self, soc: f64) -> f64;

    /// Open-circuit voltage at `soc`, V.
    fn open_circuit_voltage_v(&self, soc: f64) -> f64 {
        self.electrical_state(soc).v_oc
    }

    /// One step of `dt_s` from `soc` at terminal power `terminal_power_w`.
    fn step(&self, soc: f64, terminal_power_w: f64, dt_s: f64) -> BatteryStep {
        self.step_with(&self.electrical_state(soc), soc, terminal_power_w, dt_s)
    }

    /// [`Battery::window_limits_with`] at `soc`, W.
    fn window_power_limits_w(&self, soc: f64, soc_min: f64, soc_max: f64, dt_s: f64) -> (f64, f64) {
        self.window_limits_with(&self.electrical_state(soc), soc, soc_min, soc_max, dt_s)
    }

    /// The battery at the start of a step of `dt_s` from `soc` within
    /// `window`: its electrical state and power limits.
    #[inline]
    fn pack_state(&self, soc: f64, window: SocWindow, dt_s: f64) -> PackState {
        self.pack_state_from(soc, window, dt_s, &mut SegmentCursor::default())
    }

    /// [`Battery::pack_state`], the table lookup started from `cursor`
    /// ([`Battery::electrical_state_from`]).
    #[inline]
    fn pack_state_from(
        &self,
        soc: f64,
        window: SocWindow,
        dt_s: f64,
        cursor: &mut SegmentCursor,
    ) -> PackState {
        let electrical = self.electrical_state_from(soc, cursor);
        let (max_discharge_w, max_charge_w) =
            self.window_limits_with(&electrical, soc, window.min, window.max, dt_s);
        PackState {
            electrical,
            max_discharge_w,
            max_charge_w,
        }
    }
}

/// A borrowed battery is the battery.
impl<B: Battery> Battery for &B {
    #[inline(always)]
    fn electrical_state(&self, soc: f64) -> PackElectrical {
        (**self).electrical_state(soc)
    }

    #[inline(always)]
    fn electrical_state_from(&self, soc: f64, cursor: &mut SegmentCursor) -> PackElectrical {
        (**self).electrical_state_from(soc, cursor)
    }

    #[inline(always)]
    fn window_limits_with(
        &self,
        state: &PackElectrical,
        soc: f64,
        soc_min: f64,
        soc_max: f64,
        dt_s: f64,
    ) -> (f64, f64) {
        (**self).window_limits_with(state, soc, soc_min, soc_max, dt_s)
    }

    #[inline(always)]
    fn step_with(
        &self,
        state: &PackElectrical,
        soc: f64,
        terminal_power_w: f64,
        dt_s: f64,
    ) -> BatteryStep {
        (**self).step_with(state, soc, terminal_power_w, dt_s)
    }

    fn soc_breakpoints(&self) -> &[f64] {
        (**self).soc_breakpoints()
    }

    fn capacity_ah(&self) -> f64 {
        (**self).capacity_ah()
    }

    fn nominal_energy_j(&self) -> f64 {
        (**self).nominal_energy_j()
    }

    fn mass_kg(&self) -> f64 {
        (**self).mass_kg()
    }

    fn max_discharge_power_w(&self, soc: f64) -> f64 {
        (**self).max_discharge_power_w(soc)
    }

    fn max_charge_power_w(&self, soc: f64) -> f64 {
        (**self).max_charge_power_w(soc)
    }

    fn open_circuit_voltage_v(&self, soc: f64) -> f64 {
        (**self).open_circuit_voltage_v(soc)
    }

    #[inline(always)]
    fn step(&self, soc: f64, terminal_power_w: f64, dt_s: f64) -> BatteryStep {
        (**self).step(soc, terminal_power_w, dt_s)
    }

    fn window_power_limits_w(&self, soc: f64, soc_min: f64, soc_max: f64, dt_s: f64) -> (f64, f64) {
        (**self).window_power_limits_w(soc, soc_min, soc_max, dt_s)
    }

    #[inline(always)]
    fn pack_state(&self, soc: f64, window: SocWindow, dt_s: f64) -> PackState {
        (**self).pack_state(soc, window, dt_s)
    }
}

/// The outcome of a battery step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[non_exhaustive]
pub struct BatteryStep {
    /// Current, A (> 0 discharge).
    pub current_a: f64,
    /// Terminal voltage, V.
    pub terminal_voltage_v: f64,
    /// Terminal power served, W (> 0 discharge); the request unless limited.
    pub terminal_power_w: f64,
    /// Chemical power V_oc·I, W (> 0 discharge).
    pub chemical_power_w: f64,
    /// Resistive loss I²R, W (≥ 0).
    pub loss_w: f64,
    /// State of charge at the end of the step, fraction.
    pub soc_after: f64,
    /// Whether the request exceeded a limit and was served at the limit.
    pub limited: bool,
}

/// A pack's electrical state at one SOC (one table search for all three).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PackElectrical {
    /// Open-circuit voltage, V.
    pub v_oc: f64,
    /// Charge resistance, Ω.
    pub r_charge_ohm: f64,
    /// Discharge resistance, Ω.
    pub r_discharge_ohm: f64,
}

/// Chemical over terminal power of a Rint battery at x = R·P/V_oc² (x < ¼):
/// c(x) = 2/(1 + √(1 − 4x)) = 1 + x + 2x² + 5x³ + … (what
/// [`PackElectrical::chemical_w`] is over its terminal power).
#[inline]
pub fn chemical_per_terminal(x: f64) -> f64 {
    2.0 / (1.0 + (1.0 - 4.0 * x).sqrt())
}

impl PackElectrical {
    /// Chemical power V_oc·I for terminal power `terminal_w` (> 0 discharge)
    /// under the Rint model, W: V_oc·2P/(V_oc + √(V_oc² − 4RP)), R the
    /// discharge or charge resistance; convex in `terminal_w`.
    #[inline]
    pub fn chemical_w(&self, terminal_w: f64) -> f64 {
        let r = if terminal_w >= 0.0 {
            self.r_discharge_ohm
        } else {
            self.r_charge_ohm
        };
        let root = (self.v_oc * self.v_oc - 4.0 * r * terminal_w)
            .max(0.0)
            .sqrt();
        self.v_oc * 2.0 * terminal_w / (self.v_oc + root)
    }

    /// A lower bound on [`PackElectrical::chemical_w`] at `terminal_w`, W:
    /// the terminal power itself (the tangent of the convex chemical power
    /// at zero), less 10⁻¹² of it for rounding. Cheaper than the square root.
    #[inline]
    pub fn chemical_w_floor(&self, terminal_w: f64) -> f64 {
        terminal_w - 1e-12 * terminal_w.abs()
    }

    /// The terminal power at which the marginal chemical power
    /// d(chem)/dP = V_oc/√(V_oc² − 4RP) equals `slope` (> 0), W:
    /// V_oc²·(1 − 1/slope²)/(4R), discharging (R of discharge) for a slope
    /// of at least 1, charging (R of charge) below.
    #[inline]
    pub fn terminal_w_at_marginal(&self, slope: f64) -> f64 {
        let factor = self.v_oc * self.v_oc * (1.0 - 1.0 / (slope * slope)) / 4.0;
        if slope >= 1.0 {
            factor / self.r_discharge_ohm
        } else {
            factor / self.r_charge_ohm
        }
    }
}

/// The battery at the start of a step: what the solvers need to price power.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PackState {
    /// Open-circuit voltage and resistances.
    pub electrical: PackElectrical,
    /// Largest discharge terminal power this step (limits and window), W.
    pub max_discharge_w: f64,
    /// Largest charge terminal power magnitude this step, W.
    pub max_charge_w: f64,
}

impl PackState {
    /// Chemical power for terminal power `terminal_w`, W
    /// ([`PackElectrical::chemical_w`]).
    #[inline]
    pub fn chemical_w(&self, terminal_w: f64) -> f64 {
        self.electrical.chemical_w(terminal_w)
    }
}

/// The usable SOC window of a pack.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SocWindow {
    /// Bottom of the window, fraction.
    pub min: f64,
    /// Top of the window, fraction.
    pub max: f64,
}

impl SocWindow {
    /// Terminal power `battery` can hold for `duration_s` within this window:
    /// its discharge limit at the bottom, or its usable energy over the
    /// duration, whichever is smaller, W.
    pub fn sustained_power_w(&self, battery: &impl Battery, duration_s: f64) -> f64 {
        let usable_j = battery.nominal_energy_j() * (self.max - self.min);
        battery
            .max_discharge_power_w(self.min)
            .min(usable_j / duration_s)
    }
}

/// Pack mass beyond the cells: module packaging per cell and a pack overhead.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PackMassModel {
    /// Module packaging mass per cell, kg (default 5.2/45: one 15s3p block).
    pub module_mass_per_cell_kg: f64,
    /// Pack overhead on cells and modules, fraction (default 0.10).
    pub pack_overhead: f64,
}

impl Default for PackMassModel {
    fn default() -> Self {
        PackMassModel {
            module_mass_per_cell_kg: 5.2 / 45.0,
            pack_overhead: 0.10,
        }
    }
}

/// A pack of identical cells, `series` in series by `parallel` in parallel.
#[derive(Debug, Clone, PartialEq)]
pub struct CellPack {
    cell: Cell,
    series: u32,
    parallel: u32,
    modules: u32,
    mass_kg: f64,
    resistance_factor: f64,
    capacity_ah: f64,
    capacity_c: f64,
    /// 1/capacity, 1/C: a step's SOC change is a product, off the
    /// division's latency on the SOC's step-to-step chain.
    inverse_capacity_c: f64,
    max_current_a: f64,
    min_voltage_v: f64,
    max_voltage_v: f64,
}

impl CellPack {
    /// Builds an n_s × n_p pack; errors name `battery.<key>`.
    pub fn new(
        cell: Cell,
        series: u32,
        parallel: u32,
        modules: u32,
        mass_model: PackMassModel,
    ) -> Result<Self> {
        check_layout(series, parallel, modules)?;
        require_non_negative(
            "battery.module_mass_per_cell_kg",
            mass_model.module_mass_per_cell_kg,
        )?;
        require_non_negative("battery.pack_overhead", mass_model.pack_overhead)?;
        let (n_s, n_p) = (f64::from(series), f64::from(parallel));
        let per_cell_kg = cell.mass_kg() + mass_model.module_mass_per_cell_kg;
        let capacity_ah = n_p * cell.capacity_ah();
        let (cell_min_v, cell_max_v) = cell.voltage_limits_v();
        Ok(CellPack {
            series,
            parallel,
            modules,
            mass_kg: n_s * n_p * per_cell_kg * (1.0 + mass_model.pack_overhead),
            resistance_factor: n_s / n_p,
            capacity_ah,
            capacity_c: capacity_ah * C_PER_AH,
            inverse_capacity_c: 1.0 / (capacity_ah * C_PER_AH),
            max_current_a: n_p * cell.max_current_a(),
            min_voltage_v: n_s * cell_min_v,
            max_voltage_v: n_s * cell_max_v,
            cell,
        })
    }

    /// The cell.
    pub fn cell(&self) -> &Cell {
        &self.cell
    }

    /// Cells in series, n_s.
    pub fn series(&self) -> u32 {
        self.series
    }

    /// Cells in parallel, n_p.
    pub fn parallel(&self) -> u32 {
        self.parallel
    }

    /// Modules the series string is grouped in (informational).
    pub fn modules(&self) -> u32 {
        self.modules
    }

    /// Number of cells, n_s·n_p.
    pub fn cell_count(&self) -> u64 {
        u64::from(self.series) * u64::from(self.parallel)
    }

    /// Pack terminal-voltage limits n_s·[V_min, V_max], V.
    pub fn voltage_limits_v(&self) -> (f64, f64) {
        (self.min_voltage_v, self.max_voltage_v)
    }

    /// Pack current limit n_p·I_max, A.
    pub fn max_current_a(&self) -> f64 {
        self.max_current_a
    }

    /// Pack charge resistance n_s·R_chg/n_p at `soc`, Ω.
    #[inline]
    pub fn charge_resistance_ohm(&self, soc: f64) -> f64 {
        self.resistance_factor * self.cell.charge_resistance_ohm(soc)
    }

    /// Pack discharge resistance n_s·R_dis/n_p at `soc`, Ω.
    #[inline]
    pub fn discharge_resistance_ohm(&self, soc: f64) -> f64 {
        self.resistance_factor * self.cell.discharge_resistance_ohm(soc)
    }

    /// Largest discharge current at open-circuit voltage `v_oc` and
    /// resistance `r_ohm` (> 0): current, voltage and vertex limits, A (≥ 0).
    /// A division by R > 0 keeps the order of what it divides, so the
    /// smaller of the voltage and vertex currents, (V_oc − V_min)/R and
    /// ½·V_oc/R, is the smaller numerator divided once, to the bit.
    #[inline]
    fn discharge_limit_a(&self, v_oc: f64, r_ohm: f64) -> f64 {
        let voltage_or_vertex_a = (v_oc - self.min_voltage_v).min(0.5 * v_oc) / r_ohm;
        self.max_current_a.min(voltage_or_vertex_a).max(0.0)
    }

    /// Largest charge current magnitude: current and voltage limits, A (≥ 0).
    #[inline]
    fn charge_limit_a(&self, v_oc: f64, r_ohm: f64) -> f64 {
        let voltage_a = (self.max_voltage_v - v_oc) / r_ohm;
        self.max_current_a.min(voltage_a).max(0.0)
    }

    /// The step's outputs once its current is known.
    #[inline]
    fn served(&self, soc: f64, v_oc: f64, r_ohm: f64, current_a: f64, dt_s: f64) -> BatteryStep {
        let chemical_power_w = v_oc * current_a;
        let loss_w = current_a * current_a * r_ohm;
        BatteryStep {
            current_a,
            terminal_voltage_v: v_oc - current_a * r_ohm,
            terminal_power_w: chemical_power_w - loss_w,
            chemical_power_w,
            loss_w,
            soc_after: soc - current_a * dt_s * self.inverse_capacity_c,
            limited: false,
        }
    }
}

/// Terminal power V_oc·I − I²R at current `current_a`, W.
#[inline]
fn power_at_current(v_oc: f64, r_ohm: f64, current_a: f64) -> f64 {
    v_oc * current_a - current_a * current_a * r_ohm
}

/// The smaller root of R·I² − V_oc·I + P = 0, A (cancellation-free form).
#[inline]
fn current_for_power(v_oc: f64, r_ohm: f64, power_w: f64) -> f64 {
    let discriminant = (v_oc * v_oc - 4.0 * r_ohm * power_w).max(0.0);
    2.0 * power_w / (v_oc + discriminant.sqrt())
}

/// Most cells in series or in parallel a pack may have.
pub const MAX_CELLS_PER_STRING: u32 = 10_000;

fn check_layout(series: u32, parallel: u32, modules: u32) -> Result<()> {
    for (field, n) in [("battery.series", series), ("battery.parallel", parallel)] {
        if n == 0 {
            return Err(Error::invalid(field, "must be at least 1 cell"));
        }
        if n > MAX_CELLS_PER_STRING {
            return Err(Error::invalid(
                field,
                format!("must be at most {MAX_CELLS_PER_STRING} cells, got {n}"),
            ));
        }
    }
    if modules == 0 || !series.is_multiple_of(modules) {
        return Err(Error::invalid(
            "battery.modules",
            format!("must be at least 1 and divide series ({series}), got {modules}"),
        ));
    }
    Ok(())
}

impl Battery for CellPack {
    #[inline]
    fn open_circuit_voltage_v(&self, soc: f64) -> f64 {
        f64::from(self.series) * self.cell.ocv_v(soc)
    }

    fn soc_breakpoints(&self) -> &[f64] {
        self.cell.soc_points()
    }

    fn capacity_ah(&self) -> f64 {
        self.capacity_ah
    }

    fn nominal_energy_j(&self) -> f64 {
        self.capacity_c * self.cell.nominal_voltage_v() * f64::from(self.series)
    }

    fn mass_kg(&self) -> f64 {
        self.mass_kg
    }

    fn max_discharge_power_w(&self, soc: f64) -> f64 {
        let state = self.electrical_state(soc);
        let (v_oc, r_ohm) = (state.v_oc, state.r_discharge_ohm);
        power_at_current(v_oc, r_ohm, self.discharge_limit_a(v_oc, r_ohm))
    }

    fn max_charge_power_w(&self, soc: f64) -> f64 {
        let state = self.electrical_state(soc);
        let (v_oc, r_ohm) = (state.v_oc, state.r_charge_ohm);
        -power_at_current(v_oc, r_ohm, -self.charge_limit_a(v_oc, r_ohm))
    }

    #[inline]
    fn electrical_state(&self, soc: f64) -> PackElectrical {
        self.electrical_state_from(soc, &mut SegmentCursor::default())
    }

    #[inline]
    fn electrical_state_from(&self, soc: f64, cursor: &mut SegmentCursor) -> PackElectrical {
        let cell = self.cell.state_from(soc, cursor);
        PackElectrical {
            v_oc: f64::from(self.series) * cell.ocv_v,
            r_charge_ohm: self.resistance_factor * cell.r_charge_ohm,
            r_discharge_ohm: self.resistance_factor * cell.r_discharge_ohm,
        }
    }

    #[inline]
    fn window_limits_with(
        &self,
        state: &PackElectrical,
        soc: f64,
        soc_min: f64,
        soc_max: f64,
        dt_s: f64,
    ) -> (f64, f64) {
        let (v_oc, r_dis, r_chg) = (state.v_oc, state.r_discharge_ohm, state.r_charge_ohm);
        let coulombs_per_s = self.capacity_c / dt_s;
        let discharge_a = self
            .discharge_limit_a(v_oc, r_dis)
            .min(((soc - soc_min) * coulombs_per_s).max(0.0));
        let charge_a = self
            .charge_limit_a(v_oc, r_chg)
            .min(((soc_max - soc) * coulombs_per_s).max(0.0));
        (
            power_at_current(v_oc, r_dis, discharge_a),
            -power_at_current(v_oc, r_chg, -charge_a),
        )
    }

    #[inline]
    fn step_with(
        &self,
        state: &PackElectrical,
        soc: f64,
        terminal_power_w: f64,
        dt_s: f64,
    ) -> BatteryStep {
        let v_oc = state.v_oc;
        let (r_ohm, limit_a) = if terminal_power_w >= 0.0 {
            let r_ohm = state.r_discharge_ohm;
            (r_ohm, self.discharge_limit_a(v_oc, r_ohm))
        } else {
            let r_ohm = state.r_charge_ohm;
            (r_ohm, -self.charge_limit_a(v_oc, r_ohm))
        };
        let over = terminal_power_w.abs() > power_at_current(v_oc, r_ohm, limit_a).abs();
        let current_a = if terminal_power_w.is_nan() {
            0.0
        } else if over {
            limit_a
        } else {
            current_for_power(v_oc, r_ohm, terminal_power_w)
        };
        let mut step = self.served(soc, v_oc, r_ohm, current_a, dt_s);
        step.limited = over || terminal_power_w.is_nan();
        if !step.limited {
            step.terminal_power_w = terminal_power_w;
        }
        step
    }
}

/// The battery models a vehicle file can name.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum BatteryModel {
    /// A series–parallel pack of identical cells (docs/model.md §11).
    Cells(CellPack),
}

impl BatteryModel {
    /// The pack of cells, when the model is one.
    pub fn cell_pack(&self) -> Option<&CellPack> {
        match self {
            BatteryModel::Cells(p) => Some(p),
        }
    }
}

impl Battery for BatteryModel {
    #[inline(always)]
    fn electrical_state(&self, soc: f64) -> PackElectrical {
        match self {
            BatteryModel::Cells(p) => p.electrical_state(soc),
        }
    }

    #[inline(always)]
    fn electrical_state_from(&self, soc: f64, cursor: &mut SegmentCursor) -> PackElectrical {
        match self {
            BatteryModel::Cells(p) => p.electrical_state_from(soc, cursor),
        }
    }

    #[inline(always)]
    fn window_limits_with(
        &self,
        state: &PackElectrical,
        soc: f64,
        soc_min: f64,
        soc_max: f64,
        dt_s: f64,
    ) -> (f64, f64) {
        match self {
            BatteryModel::Cells(p) => p.window_limits_with(state, soc, soc_min, soc_max, dt_s),
        }
    }

    #[inline(always)]
    fn step_with(
        &self,
        state: &PackElectrical,
        soc: f64,
        terminal_power_w: f64,
        dt_s: f64,
    ) -> BatteryStep {
        match self {
            BatteryModel::Cells(p) => p.step_with(state, soc, terminal_power_w, dt_s),
        }
    }

    fn soc_breakpoints(&self) -> &[f64] {
        match self {
            BatteryModel::Cells(p) => p.soc_breakpoints(),
        }
    }

    fn capacity_ah(&self) -> f64 {
        match self {
            BatteryModel::Cells(p) => p.capacity_ah(),
        }
    }

    fn nominal_energy_j(&self) -> f64 {
        match self {
            BatteryModel::Cells(p) => p.nominal_energy_j(),
        }
    }

    fn mass_kg(&self) -> f64 {
        match self {
            BatteryModel::Cells(p) => p.mass_kg(),
        }
    }

    fn max_discharge_power_w(&self, soc: f64) -> f64 {
        match self {
            BatteryModel::Cells(p) => p.max_discharge_power_w(soc),
        }
    }

    fn max_charge_power_w(&self, soc: f64) -> f64 {
        match self {
            BatteryModel::Cells(p) => p.max_charge_power_w(soc),
        }
    }
}

#[cfg(test)]
mod tests {
    use std::path::{Path, PathBuf};

    use serde::Deserialize;

    use super::*;
    use crate::config;
    use crate::config::components::{BatterySpec, CellSpec};

    fn a123() -> Cell {
        CellSpec::a123_amp20().unwrap().build().unwrap()
    }

    fn pack(series: u32, parallel: u32) -> CellPack {
        CellPack::new(a123(), series, parallel, 1, PackMassModel::default()).unwrap()
    }

    #[derive(Debug, Deserialize)]
    struct File {
        battery: BatterySpec,
    }

    fn spec(text: &str) -> BatterySpec {
        let table = config::parse_table(text).unwrap();
        config::from_table::<File>(table).unwrap().battery
    }

    fn vehicles_dir() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("vehicles")
    }

    fn field_of(error: Error) -> String {
        match error {
            Error::Invalid { field, .. } => field,
            Error::InFile { source, .. } => field_of(*source),
            other => panic!("not a field error: {other}"),
        }
    }

    #[test]
    fn the_terminal_power_at_a_marginal_chemical_power_has_that_marginal() {
        let pack = PackElectrical {
            v_oc: 350.0,
            r_discharge_ohm: 0.21,
            r_charge_ohm: 0.23,
        };
        for slope in [0.8, 0.95, 1.0, 1.05, 1.3] {
            let p = pack.terminal_w_at_marginal(slope);
            assert_eq!(p >= 0.0, slope >= 1.0, "slope {slope}: {p} W");
            let h = 1e-3;
            let marginal = (pack.chemical_w(p + h) - pack.chemical_w(p - h)) / (2.0 * h);
            assert!((marginal - slope).abs() < 1e-6, "slope {slope}: {marginal}");
        }
    }

    #[test]
    fn study_bev_pack_has_46_08_kwh_and_494_4_kg() {
        let text = "[battery]\ncell = \"cells/a123_amp20.toml\"\nseries = 105\nparallel = 7\nmodules = 7\n";
        let spec = spec(text);
        assert_eq!((spec.soc_min, spec.soc_max), (0.10, 0.95));
        let bev = spec.build(Some(&vehicles_dir())).unwrap();
        assert_eq!((bev.cell_count(), bev.modules()), (735, 7));
        assert!((bev.nominal_energy_j() / 3.6e6 - 46.08).abs() < 0.01);
        assert!((bev.mass_kg() - 494.4).abs() < 0.1, "{}", bev.mass_kg());
        assert!((pack(105, 2).mass_kg() - 141.269).abs() < 1e-3);
        assert!((pack(105, 1).mass_kg() - 70.635).abs() < 1e-3);
    }

    #[test]
    fn pack_scales_with_series_and_parallel() {
        let (single, double) = (pack(105, 7), pack(105, 14));
        let soc = 0.55;
        let r = single.discharge_resistance_ohm(soc);
        assert!((r - 105.0 * 0.5 * (1.89e-3 + 1.81e-3) / 7.0).abs() < 1e-12);
        assert!((double.discharge_resistance_ohm(soc) - 0.5 * r).abs() < 1e-15);
        assert!(
            (double.charge_resistance_ohm(soc) - 0.5 * single.charge_resistance_ohm(soc)).abs()
                < 1e-15
        );
        assert!((double.capacity_ah() - 2.0 * single.capacity_ah()).abs() < 1e-12);
        assert!((double.nominal_energy_j() - 2.0 * single.nominal_energy_j()).abs() < 1e-6);
        assert!((single.open_circuit_voltage_v(soc) - 105.0 * 3.415).abs() < 1e-9);
        assert_eq!(
            double.open_circuit_voltage_v(soc),
            single.open_circuit_voltage_v(soc)
        );
    }

    #[test]
    fn discharge_then_charge_loses_exactly_the_resistive_energy() {
        let bev = pack(105, 7);
        let (power_w, dt_s) = (40_000.0, 1.0);
        let out = bev.step(0.6, power_w, dt_s);
        let back = bev.step(out.soc_after, -power_w, dt_s);
        assert!(!out.limited && !back.limited);
        assert!(out.current_a > 0.0 && back.current_a < 0.0);
        let net_chemical_j = (out.chemical_power_w + back.chemical_power_w) * dt_s;
        let losses_j = (out.loss_w + back.loss_w) * dt_s;
        assert!(
            (net_chemical_j - losses_j).abs() < 1e-6,
            "{net_chemical_j} {losses_j}"
        );
        for s in [out, back] {
            assert!((s.chemical_power_w - s.loss_w - s.terminal_power_w).abs() < 1e-6);
            let r = s.loss_w / (s.current_a * s.current_a);
            assert!((s.terminal_voltage_v * s.current_a - s.terminal_power_w).abs() < 1e-6);
            assert!(
                (s.chemical_power_w / s.current_a - s.terminal_voltage_v - s.current_a * r).abs()
                    < 1e-9
            );
        }
    }

    #[test]
    fn step_updates_soc_by_charge_over_capacity() {
        let bev = pack(105, 7);
        let s = bev.step(0.8, 30_000.0, 2.0);
        let expected = 0.8 - s.current_a * 2.0 / (3600.0 * 7.0 * 19.0);
        assert!((s.soc_after - expected).abs() < 1e-15);
        let v_oc = bev.open_circuit_voltage_v(0.8);
        let r = bev.discharge_resistance_ohm(0.8);
        let textbook = (v_oc - (v_oc * v_oc - 4.0 * r * 30_000.0).sqrt()) / (2.0 * r);
        assert!((s.current_a - textbook).abs() < 1e-9);
        let idle = bev.step(0.8, 0.0, 1.0);
        assert_eq!(
            (idle.current_a, idle.soc_after, idle.limited),
            (0.0, 0.8, false)
        );
    }

    #[test]
    fn a_request_above_the_limit_is_served_at_the_limit_and_flagged() {
        let hev = pack(105, 1);
        for soc in [0.05, 0.3, 0.95] {
            let max_w = hev.max_discharge_power_w(soc);
            let s = hev.step(soc, 10.0 * max_w, 1.0);
            assert!(s.limited);
            assert!((s.terminal_power_w - max_w).abs() < 1e-9 * max_w);
            let charge_w = hev.max_charge_power_w(soc);
            let c = hev.step(soc, -10.0 * charge_w - 1.0, 1.0);
            assert!(c.limited);
            assert!((c.terminal_power_w + charge_w).abs() < 1e-9 * charge_w.max(1.0));
        }
        for request in [f64::INFINITY, f64::NEG_INFINITY, f64::NAN, 1e300] {
            let s = hev.step(0.5, request, 1.0);
            assert!(s.limited, "{request}");
            for v in [
                s.current_a,
                s.terminal_voltage_v,
                s.terminal_power_w,
                s.loss_w,
                s.soc_after,
            ] {
                assert!(v.is_finite(), "{request}: {s:?}");
            }
        }
        assert_eq!(hev.step(0.5, f64::NAN, 1.0).current_a, 0.0);
        // At SOC 1 the open-circuit voltage is V_max: no charging at all.
        assert_eq!(hev.max_charge_power_w(1.0), 0.0);
        assert!(hev.step(1.0, -1000.0, 1.0).limited);
    }

    #[test]
    fn max_powers_agree_with_step_at_the_limit() {
        for bev in [pack(105, 7), pack(105, 1), pack(10, 1)] {
            let (v_min, v_max) = bev.voltage_limits_v();
            for soc in [0.05, 0.2, 0.5, 0.9, 1.0] {
                let max_w = bev.max_discharge_power_w(soc);
                let s = bev.step(soc, max_w, 1.0);
                assert!(!s.limited);
                assert!(s.current_a <= bev.max_current_a() * (1.0 + 1e-9));
                assert!(s.terminal_voltage_v >= v_min * (1.0 - 1e-9));
                assert!(
                    s.terminal_voltage_v >= 0.5 * bev.open_circuit_voltage_v(soc) * (1.0 - 1e-6)
                );
                let binding = (bev.max_current_a() - s.current_a).abs() < 1e-6
                    || (s.terminal_voltage_v - v_min).abs() < 1e-6
                    || (s.terminal_voltage_v - 0.5 * bev.open_circuit_voltage_v(soc)).abs() < 1e-3;
                assert!(binding, "{soc}: {s:?}");
                assert!(bev.step(soc, max_w * 1.001 + 1.0, 1.0).limited);
                let charge_w = bev.max_charge_power_w(soc);
                let c = bev.step(soc, -charge_w, 1.0);
                assert!(!c.limited);
                assert!(-c.current_a <= bev.max_current_a() * (1.0 + 1e-9));
                assert!(c.terminal_voltage_v <= v_max * (1.0 + 1e-9));
            }
        }
        // 105s7p: 1400 A at 3.42 V·105 is far from V_min; the current binds.
        let bev = pack(105, 7);
        assert!(
            (bev.step(0.5, bev.max_discharge_power_w(0.5), 1.0).current_a - 1400.0).abs() < 1e-6
        );
    }

    #[test]
    fn bad_layouts_and_windows_name_the_field() {
        let new = |s, p, m| {
            let mass = PackMassModel::default();
            field_of(CellPack::new(a123(), s, p, m, mass).unwrap_err())
        };
        assert_eq!(new(0, 7, 1), "battery.series");
        assert_eq!(new(105, 0, 1), "battery.parallel");
        assert_eq!(new(105, 7, 4), "battery.modules");
        assert_eq!(new(105, 7, 0), "battery.modules");
        let base = "[battery]\ncell = \"cells/a123_amp20.toml\"\nseries = 105\nparallel = 2\n";
        let build = |extra: &str| spec(&format!("{base}{extra}")).build(Some(&vehicles_dir()));
        assert!(build("").is_ok());
        let field = |extra: &str| field_of(build(extra).unwrap_err());
        assert_eq!(field("soc_min = 0.9\nsoc_max = 0.5\n"), "battery.soc_max");
        assert_eq!(field("soc_max = 1.5\n"), "battery.soc_max");
        assert_eq!(field("soc_min = -0.1\n"), "battery.soc_min");
        assert_eq!(field("pack_overhead = -0.1\n"), "battery.pack_overhead");
        assert_eq!(
            field("module_mass_per_cell_kg = -1.0\n"),
            "battery.module_mass_per_cell_kg"
        );
        let missing = spec(base)
            .build(Some(Path::new("/nonexistent")))
            .unwrap_err();
        assert_eq!(field_of(missing), "battery.cell");
    }

    proptest::proptest! {
        #[test]
        fn the_chemical_power_floor_is_never_above_the_chemical_power(
            v_oc in 1.0f64..1000.0,
            r_discharge_ohm in 1e-4f64..1.0,
            r_charge_ohm in 1e-4f64..1.0,
            share in -2.0f64..1.5,
        ) {
            let pack = PackElectrical { v_oc, r_charge_ohm, r_discharge_ohm };
            // Up to beyond the matched-load power V²/(4R) and into charging.
            let terminal_w = share * v_oc * v_oc / (4.0 * r_discharge_ohm);
            proptest::prop_assert!(pack.chemical_w_floor(terminal_w) <= pack.chemical_w(terminal_w));
        }
    }

    #[test]
    fn unknown_battery_keys_are_rejected() {
        let text = "[battery]\ncell = \"c.toml\"\nseries = 1\nparallel = 1\nchemistry = 1\n";
        let table = config::parse_table(text).unwrap();
        assert!(config::from_table::<File>(table).is_err());
    }
}
