//! Spark-ignition engine: Willans model (MODEL.md §5; Guzzella & Onder,
//! *Introduction to Modeling and Control of Internal Combustion Engine
//! Systems*, §2.3; Guzzella & Sciarretta, *Vehicle Propulsion Systems*, §3.2).
//!
//! With mean piston speed c_m = S·ω/π, brake mean effective pressure
//! p_me = 4π·T/V_d and the polynomials e(c_m), p_loss(c_m):
//!
//! * fuel mean effective pressure p_ma = (p_me + p_loss)/e, fuel power
//!   P_f = p_ma·V_d·ω/(4π) = (T + T_loss)·ω/e with T_loss = p_loss·V_d/(4π);
//! * full load T_max(ω) = (e·p_ma,max − p_loss)·V_d/(4π), optionally capped,
//!   on [ω_idle, ω_max] and zero outside;
//! * motoring drag T_drag = −T_loss.
//!
//! At a fixed speed the fuel power is affine in torque ([`SpeedPoint`]), which
//! the cycle solvers and the hybrid's energy management exploit.
//!
//! Scaling: a family shares e, p_loss and p_ma,max; a new displacement scales
//! the stroke by (V_d/V_d,ref)^(1/3), keeps the maximum mean piston speed
//! and scales mass with displacement, unless stroke, redline or mass are given.

use std::f64::consts::PI;

use serde::Deserialize;

use crate::components::polynomial::Polynomial;
use crate::error::{require_positive, Error, Result};
use crate::units::{M3_PER_L, PA_PER_BAR, RADPS_PER_RPM};

/// An engine as the cycle and performance solvers see it.
pub trait Engine {
    /// The engine's state at crank speed `speed_radps`: full-load torque and
    /// the affine fuel-power line.
    fn speed_point(&self, speed_radps: f64) -> SpeedPoint;

    /// Idle speed ω_idle, rad/s.
    fn idle_speed_radps(&self) -> f64;

    /// Maximum speed ω_max (redline, inclusive), rad/s.
    fn max_speed_radps(&self) -> f64;

    /// Speed of peak full-load torque, rad/s (default launch speed).
    fn peak_torque_speed_radps(&self) -> f64;

    /// Engine mass, kg.
    fn mass_kg(&self) -> f64;

    /// Full-load torque at `speed_radps`, N·m (0 outside [ω_idle, ω_max]).
    fn max_torque_nm(&self, speed_radps: f64) -> f64 {
        self.speed_point(speed_radps).max_torque_nm
    }

    /// Fuel power at (`speed_radps`, `torque_nm`), W.
    fn fuel_power_w(&self, speed_radps: f64, torque_nm: f64) -> f64 {
        self.speed_point(speed_radps).fuel_power_w(torque_nm)
    }
}

/// An engine's state at one crank speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedPoint {
    /// Crank speed, rad/s.
    pub speed_radps: f64,
    /// Full-load brake torque, N·m (0 outside [ω_idle, ω_max]).
    pub max_torque_nm: f64,
    /// Friction and pumping torque T_loss = p_loss·V_d/(4π), N·m; the
    /// motoring drag is −T_loss.
    pub loss_torque_nm: f64,
    /// Fuel power per N·m of brake torque, ω/e, W/(N·m).
    pub fuel_w_per_nm: f64,
}

impl SpeedPoint {
    /// Fuel power to deliver `torque_nm` at this speed, W.
    #[inline]
    pub fn fuel_power_w(&self, torque_nm: f64) -> f64 {
        (torque_nm + self.loss_torque_nm) * self.fuel_w_per_nm
    }

    /// Brake efficiency at `torque_nm` (> 0), brake power over fuel power.
    pub fn efficiency(&self, torque_nm: f64) -> f64 {
        torque_nm * self.speed_radps / self.fuel_power_w(torque_nm)
    }
}

/// Willans-model engine (MODEL.md §5).
#[derive(Debug, Clone, PartialEq)]
pub struct WillansEngine {
    displacement_m3: f64,
    stroke_m: f64,
    idle_speed_radps: f64,
    max_speed_radps: f64,
    pma_max_pa: f64,
    torque_cap_nm: f64,
    e: Polynomial,
    p_loss_pa: Polynomial,
    mass_kg: f64,
    /// S/π: mean piston speed per rad/s, m.
    piston_m_per_rad: f64,
    /// V_d/(4π): torque per mean effective pressure, N·m/Pa.
    torque_nm_per_pa: f64,
    peaks: EnginePeaks,
}

/// Characteristic points of an engine's full-load curve.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EnginePeaks {
    /// Peak power, W.
    pub power_w: f64,
    /// Speed of peak power, rad/s.
    pub power_speed_radps: f64,
    /// Peak torque, N·m.
    pub torque_nm: f64,
    /// Speed of peak torque, rad/s.
    pub torque_speed_radps: f64,
    /// Peak brake efficiency.
    pub efficiency: f64,
    /// Speed of peak efficiency, rad/s.
    pub efficiency_speed_radps: f64,
    /// Torque of peak efficiency, N·m.
    pub efficiency_torque_nm: f64,
}

/// Geometry and physical parameters of a Willans engine (SI).
#[derive(Debug, Clone, PartialEq)]
pub struct WillansParams {
    /// Displacement V_d, m³.
    pub displacement_m3: f64,
    /// Stroke S, m.
    pub stroke_m: f64,
    /// Idle speed, rad/s.
    pub idle_speed_radps: f64,
    /// Redline, rad/s.
    pub max_speed_radps: f64,
    /// Maximum fuel mean effective pressure p_ma,max, Pa.
    pub pma_max_pa: f64,
    /// Declared peak-torque cap, N·m (`f64::INFINITY` for none).
    pub torque_cap_nm: f64,
    /// e(c_m), dimensionless, c_m in m/s.
    pub e: Polynomial,
    /// p_loss(c_m), Pa, c_m in m/s.
    pub p_loss_pa: Polynomial,
    /// Mass, kg.
    pub mass_kg: f64,
}

impl WillansEngine {
    /// Builds and validates an engine; errors name the `[engine]` keys.
    pub fn new(params: WillansParams) -> Result<Self> {
        require_positive("engine.displacement_l", params.displacement_m3)?;
        require_positive("engine.stroke_mm", params.stroke_m)?;
        require_positive("engine.idle_rpm", params.idle_speed_radps)?;
        require_positive("engine.pma_max_bar", params.pma_max_pa)?;
        require_positive("engine.mass_kg", params.mass_kg)?;
        if params.torque_cap_nm.is_finite() {
            require_positive("engine.peak_torque_nm", params.torque_cap_nm)?;
        }
        if params.max_speed_radps <= params.idle_speed_radps || params.max_speed_radps.is_nan() {
            return Err(Error::invalid(
                "engine.redline_rpm",
                format!(
                    "redline {:.0} rpm must be above idle {:.0} rpm",
                    params.max_speed_radps / RADPS_PER_RPM,
                    params.idle_speed_radps / RADPS_PER_RPM
                ),
            ));
        }
        let mut engine = WillansEngine {
            displacement_m3: params.displacement_m3,
            stroke_m: params.stroke_m,
            idle_speed_radps: params.idle_speed_radps,
            max_speed_radps: params.max_speed_radps,
            pma_max_pa: params.pma_max_pa,
            torque_cap_nm: params.torque_cap_nm,
            e: params.e,
            p_loss_pa: params.p_loss_pa,
            mass_kg: params.mass_kg,
            piston_m_per_rad: params.stroke_m / PI,
            torque_nm_per_pa: params.displacement_m3 / (4.0 * PI),
            peaks: EnginePeaks::default(),
        };
        engine.check_efficiency_polynomial()?;
        engine.peaks = engine.find_peaks();
        if engine.peaks.torque_nm.is_nan() || engine.peaks.torque_nm <= 0.0 {
            return Err(Error::invalid(
                "engine.pma_max_bar",
                "the full-load torque is not positive anywhere between idle and redline",
            ));
        }
        Ok(engine)
    }

    fn mean_piston_speed_mps(&self, speed_radps: f64) -> f64 {
        self.piston_m_per_rad * speed_radps
    }

    fn check_efficiency_polynomial(&self) -> Result<()> {
        const SAMPLES: usize = 200;
        let c_max = self.mean_piston_speed_mps(self.max_speed_radps);
        for i in 0..=SAMPLES {
            let c = c_max * i as f64 / SAMPLES as f64;
            let e = self.e.eval(c);
            if !(e > 0.0 && e < 1.0) {
                return Err(Error::invalid(
                    "engine.e",
                    format!(
                        "e(c_m) must lie in (0, 1) up to redline; it is {e:.4} at c_m = {c:.2} m/s"
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Scans the full-load curve for peak power, torque and efficiency.
    fn find_peaks(&self) -> EnginePeaks {
        let torque = |w: f64| self.max_torque_nm(w);
        let power = |w: f64| w * self.max_torque_nm(w);
        let efficiency = |w: f64| {
            let p = self.speed_point(w);
            p.efficiency(p.max_torque_nm)
        };
        let (lo, hi) = (self.idle_speed_radps, self.max_speed_radps);
        let torque_speed_radps = argmax(torque, lo, hi);
        let power_speed_radps = argmax(power, lo, hi);
        let efficiency_speed_radps = argmax(efficiency, lo, hi);
        EnginePeaks {
            power_w: power(power_speed_radps),
            power_speed_radps,
            torque_nm: torque(torque_speed_radps),
            torque_speed_radps,
            efficiency: efficiency(efficiency_speed_radps),
            efficiency_speed_radps,
            efficiency_torque_nm: torque(efficiency_speed_radps),
        }
    }

    /// Peak power, torque and efficiency with their operating points.
    pub fn peaks(&self) -> &EnginePeaks {
        &self.peaks
    }

    /// Displacement V_d, m³.
    pub fn displacement_m3(&self) -> f64 {
        self.displacement_m3
    }

    /// Stroke, m.
    pub fn stroke_m(&self) -> f64 {
        self.stroke_m
    }

    /// Brake efficiency at (ω, T), or `None` outside the full-load envelope
    /// or for T ≤ 0.
    pub fn efficiency(&self, speed_radps: f64, torque_nm: f64) -> Option<f64> {
        let point = self.speed_point(speed_radps);
        (torque_nm > 0.0 && torque_nm <= point.max_torque_nm).then(|| point.efficiency(torque_nm))
    }
}

impl Engine for WillansEngine {
    #[inline(always)]
    fn speed_point(&self, speed_radps: f64) -> SpeedPoint {
        let c = self.mean_piston_speed_mps(speed_radps);
        let e = self.e.eval(c);
        let torque_per_pa = self.torque_nm_per_pa;
        let p_loss = self.p_loss_pa.eval(c);
        let in_range = speed_radps >= self.idle_speed_radps && speed_radps <= self.max_speed_radps;
        let max_torque_nm = if in_range {
            ((e * self.pma_max_pa - p_loss) * torque_per_pa)
                .min(self.torque_cap_nm)
                .max(0.0)
        } else {
            0.0
        };
        SpeedPoint {
            speed_radps,
            max_torque_nm,
            loss_torque_nm: p_loss * torque_per_pa,
            fuel_w_per_nm: speed_radps / e,
        }
    }

    fn idle_speed_radps(&self) -> f64 {
        self.idle_speed_radps
    }

    fn max_speed_radps(&self) -> f64 {
        self.max_speed_radps
    }

    fn peak_torque_speed_radps(&self) -> f64 {
        self.peaks.torque_speed_radps
    }

    fn mass_kg(&self) -> f64 {
        self.mass_kg
    }
}

/// The maximiser of `f` on [lo, hi]: a grid scan, then golden-section search
/// in the grid cell pair around the best sample (exact at the interval ends).
pub fn argmax(f: impl Fn(f64) -> f64, lo: f64, hi: f64) -> f64 {
    const GRID: usize = 400;
    let at = |i: usize| lo + (hi - lo) * i as f64 / GRID as f64;
    let best = (0..=GRID)
        .map(|i| (i, f(at(i))))
        .fold(
            (0, f64::NEG_INFINITY),
            |b, (i, v)| if v > b.1 { (i, v) } else { b },
        );
    let (mut a, mut b) = (at(best.0.saturating_sub(1)), at((best.0 + 1).min(GRID)));
    let ratio = (5f64.sqrt() - 1.0) / 2.0;
    while b - a > 1e-10 * hi.abs().max(1.0) {
        let (x1, x2) = (b - ratio * (b - a), a + ratio * (b - a));
        if f(x1) >= f(x2) {
            b = x2;
        } else {
            a = x1;
        }
    }
    let candidate = 0.5 * (a + b);
    [candidate, at(best.0)]
        .into_iter()
        .fold(candidate, |x, y| if f(y) > f(x) { y } else { x })
}

/// The engine the coefficients belong to (`[engine.reference]`).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReferenceEngineSpec {
    /// Reference displacement, L.
    pub displacement_l: f64,
    /// Reference stroke, mm.
    pub stroke_mm: f64,
    /// Reference redline, rpm.
    pub redline_rpm: f64,
    /// Reference mass, kg.
    pub mass_kg: f64,
}

/// The `[engine]` table of a vehicle file.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EngineSpec {
    /// The geometry the coefficients belong to.
    pub reference: ReferenceEngineSpec,
    /// Displacement of this engine, L (default: the reference's).
    pub displacement_l: Option<f64>,
    /// Stroke, mm (default: scaled from the reference by the cube root).
    pub stroke_mm: Option<f64>,
    /// Redline, rpm (default: the reference's maximum mean piston speed).
    pub redline_rpm: Option<f64>,
    /// Mass, kg (default: the reference's mass per displacement).
    pub mass_kg: Option<f64>,
    /// Idle speed, rpm.
    pub idle_rpm: f64,
    /// Maximum fuel mean effective pressure p_ma,max, bar.
    pub pma_max_bar: f64,
    /// Declared peak-torque cap, N·m.
    pub peak_torque_nm: Option<f64>,
    /// Clutch launch speed, rpm (default: the speed of peak torque).
    pub launch_rpm: Option<f64>,
    /// e(c_m) coefficients, constant term first (c_m in m/s).
    pub e: Vec<f64>,
    /// p_loss(c_m) coefficients in bar, constant term first (c_m in m/s).
    pub p_loss_bar: Vec<f64>,
    /// Mechanical accessory load on the engine, W.
    #[serde(default)]
    pub accessory_w: f64,
}

impl EngineSpec {
    /// Builds the (possibly scaled) engine of this table (MODEL.md §5).
    pub fn build(&self) -> Result<WillansEngine> {
        let r = &self.reference;
        require_positive("engine.reference.displacement_l", r.displacement_l)?;
        require_positive("engine.reference.stroke_mm", r.stroke_mm)?;
        require_positive("engine.reference.redline_rpm", r.redline_rpm)?;
        require_positive("engine.reference.mass_kg", r.mass_kg)?;
        let displacement_l = self.displacement_l.unwrap_or(r.displacement_l);
        require_positive("engine.displacement_l", displacement_l)?;
        let stroke_mm = self
            .stroke_mm
            .unwrap_or_else(|| r.stroke_mm * (displacement_l / r.displacement_l).cbrt());
        let redline_rpm = self
            .redline_rpm
            .unwrap_or_else(|| r.redline_rpm * r.stroke_mm / stroke_mm);
        let mass_kg = self
            .mass_kg
            .unwrap_or_else(|| displacement_l * r.mass_kg / r.displacement_l);
        let bar_to_pa: Vec<f64> = self.p_loss_bar.iter().map(|c| c * PA_PER_BAR).collect();
        WillansEngine::new(WillansParams {
            displacement_m3: displacement_l * M3_PER_L,
            stroke_m: stroke_mm / 1000.0,
            idle_speed_radps: self.idle_rpm * RADPS_PER_RPM,
            max_speed_radps: redline_rpm * RADPS_PER_RPM,
            pma_max_pa: self.pma_max_bar * PA_PER_BAR,
            torque_cap_nm: self.peak_torque_nm.unwrap_or(f64::INFINITY),
            e: Polynomial::new("engine.e", self.e.clone())?,
            p_loss_pa: Polynomial::new("engine.p_loss_bar", bar_to_pa)?,
            mass_kg,
        })
    }

    /// Launch speed ω_launch for `engine`, rad/s (given, else peak-torque speed).
    pub fn launch_speed_radps(&self, engine: &WillansEngine) -> Result<f64> {
        match self.launch_rpm {
            None => Ok(engine.peak_torque_speed_radps()),
            Some(rpm) => {
                let w = rpm * RADPS_PER_RPM;
                if w >= engine.idle_speed_radps() && w <= engine.max_speed_radps() {
                    Ok(w)
                } else {
                    Err(Error::invalid(
                        "engine.launch_rpm",
                        format!("{rpm} rpm is outside idle..redline"),
                    ))
                }
            }
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// The Honda R18A on the §5 reference coefficients.
    pub(crate) fn r18a_spec() -> EngineSpec {
        EngineSpec {
            reference: ReferenceEngineSpec {
                displacement_l: 1.799,
                stroke_mm: 87.3,
                redline_rpm: 6700.0,
                mass_kg: 101.0,
            },
            displacement_l: None,
            stroke_mm: None,
            redline_rpm: None,
            mass_kg: None,
            idle_rpm: 750.0,
            pma_max_bar: 32.8,
            peak_torque_nm: None,
            launch_rpm: None,
            e: vec![0.361, 0.00999, -0.00019],
            p_loss_bar: vec![1.0409, 0.0926, 0.0049],
            accessory_w: 8000.0,
        }
    }

    fn rel(a: f64, b: f64) -> f64 {
        ((a - b) / b).abs()
    }

    #[test]
    fn r18a_peaks_match_model_md() {
        let engine = r18a_spec().build().unwrap();
        let p = engine.peaks();
        assert!(rel(p.power_w, 112_010.0) < 1e-4, "{}", p.power_w);
        assert!(rel(p.power_speed_radps / RADPS_PER_RPM, 6700.0) < 1e-9);
        assert!(rel(p.torque_nm, 172.377) < 1e-5, "{}", p.torque_nm);
        assert!(rel(p.torque_speed_radps / RADPS_PER_RPM, 3628.31) < 1e-5);
        assert!(rel(p.efficiency, 0.367100) < 1e-5, "{}", p.efficiency);
        assert!(rel(p.efficiency_speed_radps / RADPS_PER_RPM, 3628.31) < 1e-4);
    }

    #[test]
    fn fuel_power_is_the_willans_formula() {
        let engine = r18a_spec().build().unwrap();
        let (w, t) = (300.0, 100.0);
        let c = 0.0873 * w / PI;
        let e = 0.361 + 0.00999 * c - 0.00019 * c * c;
        let p_loss = (1.0409 + 0.0926 * c + 0.0049 * c * c) * 1e5;
        let p_me = 4.0 * PI * t / 1.799e-3;
        let expected = (p_me + p_loss) / e * 1.799e-3 * w / (4.0 * PI);
        assert!(rel(engine.fuel_power_w(w, t), expected) < 1e-12);
        assert!(
            rel(
                engine.efficiency(w, t).unwrap(),
                p_me / ((p_me + p_loss) / e)
            ) < 1e-12
        );
    }

    #[test]
    fn full_load_is_zero_outside_idle_to_redline() {
        let engine = r18a_spec().build().unwrap();
        assert_eq!(engine.max_torque_nm(700.0 * RADPS_PER_RPM), 0.0);
        assert!(engine.max_torque_nm(6700.0 * RADPS_PER_RPM) > 0.0);
        assert_eq!(engine.max_torque_nm(6700.1 * RADPS_PER_RPM), 0.0);
    }

    #[test]
    fn scaling_follows_the_family_rules() {
        let spec = EngineSpec {
            displacement_l: Some(1.595),
            ..r18a_spec()
        };
        let engine = spec.build().unwrap();
        assert!(
            rel(engine.stroke_m() * 1000.0, 83.867) < 1e-4,
            "{}",
            engine.stroke_m()
        );
        assert!(rel(engine.max_speed_radps() / RADPS_PER_RPM, 6974.3) < 1e-5);
        assert!(rel(engine.mass_kg(), 89.547) < 1e-5);
    }

    #[test]
    fn bad_inputs_name_the_key() {
        let redline = EngineSpec {
            redline_rpm: Some(700.0),
            ..r18a_spec()
        };
        let err = redline.build().unwrap_err().to_string();
        assert!(
            err.starts_with("engine.redline_rpm: redline 700 rpm must be above idle 750 rpm"),
            "{err}"
        );
        let e = EngineSpec {
            e: vec![0.0],
            ..r18a_spec()
        };
        assert!(e
            .build()
            .unwrap_err()
            .to_string()
            .starts_with("engine.e: e(c_m) must lie in (0, 1)"));
        let empty = EngineSpec {
            e: vec![],
            ..r18a_spec()
        };
        assert!(empty
            .build()
            .unwrap_err()
            .to_string()
            .starts_with("engine.e:"));
    }
}
