//! Spark-ignition engine: Willans model (docs/model.md §5; Guzzella & Onder,
//! *Introduction to Modeling and Control of Internal Combustion Engine
//! Systems*, §2.3; Guzzella & Sciarretta, *Vehicle Propulsion Systems*, §3.2).
//!
//! With mean piston speed c_m = S·ω/π, brake mean effective pressure
//! p_me = 4π·T/V_d and the polynomials e(c_m), p_loss(c_m):
//!
//! * fuel mean effective pressure p_ma = (p_me + p_loss)/e, fuel power
//!   P_f = p_ma·V_d·ω/(4π) = (T + T_loss)·ω/e with T_loss = p_loss·V_d/(4π);
//! * full load T_max(ω) = (e·p_ma,max − p_loss)·V_d/(4π), optionally capped,
//!   on [ω_idle, ω_max] and zero outside, evaluated as one polynomial in ω
//!   (c_m = S·ω/π folded into its coefficients: the full-load runs' hot
//!   path is one Horner chain);
//! * motoring drag T_drag = −T_loss.
//!
//! At a fixed speed the fuel power is affine in torque ([`SpeedPoint`]), which
//! the cycle solvers and the hybrid's energy management exploit. Scaling a
//! family to another displacement is the vehicle-file loader's job
//! (`config`): this type takes the geometry as values.

use std::f64::consts::PI;

use super::{
    find_peak_torque, Engine, FullLoadPolynomial, PeakTorque, SpeedPoint, FUEL_TEST_MARGIN,
};
use crate::components::polynomial::Polynomial;
use crate::error::{require_positive, Error, Result};
use crate::units::{PA_PER_BAR, RADPS_PER_RPM};

/// Willans-model engine (docs/model.md §5).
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
    /// The uncapped full-load torque (e(c)·p_ma,max − p_loss(c))·V_d/(4π)
    /// as a polynomial in ω (c = S·ω/π folded in), N·m.
    full_load_nm: Polynomial,
    peak_torque: PeakTorque,
    /// See [`WillansEngine::certify_quasiconvex`].
    fuel_quasiconvex: bool,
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

/// The uncapped full-load torque (e(c)·p_ma,max − p_loss(c))·V_d/(4π) of
/// `params` in powers of ω, N·m: the i-th coefficient
/// (e_i·p_ma,max − p_loss,i)·V_d/(4π)·(S/π)^i, with V_d/(4π) =
/// `torque_nm_per_pa` (N·m/Pa) and S/π = `piston_m_per_rad` (m/rad).
fn full_load_polynomial(
    params: &WillansParams,
    torque_nm_per_pa: f64,
    piston_m_per_rad: f64,
) -> Result<Polynomial> {
    let (e, p_loss) = (params.e.coefficients(), params.p_loss_pa.coefficients());
    let mut per_power = 1.0;
    let coefficients = (0..e.len().max(p_loss.len()))
        .map(|i| {
            let at = |c: &[f64]| c.get(i).copied().unwrap_or(0.0);
            let q = (at(e) * params.pma_max_pa - at(p_loss)) * torque_nm_per_pa * per_power;
            per_power *= piston_m_per_rad;
            q
        })
        .collect();
    Polynomial::new("engine.e", coefficients)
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
        let piston_m_per_rad = params.stroke_m / PI;
        let torque_nm_per_pa = params.displacement_m3 / (4.0 * PI);
        let full_load_nm = full_load_polynomial(&params, torque_nm_per_pa, piston_m_per_rad)?;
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
            piston_m_per_rad,
            torque_nm_per_pa,
            full_load_nm,
            peak_torque: PeakTorque::default(),
            fuel_quasiconvex: false,
        };
        engine.check_efficiency_polynomial()?;
        engine.fuel_quasiconvex = engine.certify_quasiconvex();
        engine.peak_torque = find_peak_torque(&engine);
        if engine.peak_torque.torque_nm.is_nan() || engine.peak_torque.torque_nm <= 0.0 {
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

    /// Whether the fuel power (P + P_loss(c))/e(c) at a fixed brake power P
    /// is quasi-convex in speed over idle..redline. It is when, over that
    /// range of c, e > 0 and e is concave and the loss power P_loss ∝
    /// c·p_loss(c) is convex: then t·e − P_loss − P is concave for every
    /// t ≥ 0, so each sublevel set {fuel ≤ t·…} is an interval. Checked
    /// rigorously on the second derivatives ([`Polynomial::bounds_on`]).
    fn certify_quasiconvex(&self) -> bool {
        let (lo, hi) = (
            self.mean_piston_speed_mps(self.idle_speed_radps),
            self.mean_piston_speed_mps(self.max_speed_radps),
        );
        let e_curvature = self.e.derivative().derivative();
        let loss_curvature = self.p_loss_pa.times_x().derivative().derivative();
        self.e.bounds_on(lo, hi).0 > 0.0
            && e_curvature.bounds_on(lo, hi).1 <= 0.0
            && loss_curvature.bounds_on(lo, hi).0 >= 0.0
    }

    /// e in (0, 1) and p_loss ≥ 0 over [0, c_m,max]: then the brake
    /// efficiency e/(1 + p_loss/p_me) lies in (0, 1) wherever the model is
    /// evaluated, and motoring drag is a drag.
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
            let p_loss_bar = self.p_loss_pa.eval(c) / PA_PER_BAR;
            if p_loss_bar.is_nan() || p_loss_bar < 0.0 {
                return Err(Error::invalid(
                    "engine.p_loss_bar",
                    format!(
                        "p_loss(c_m) must not be negative up to redline (losses would create \
                         energy); it is {p_loss_bar:.4} bar at c_m = {c:.2} m/s"
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Displacement V_d, m³.
    pub fn displacement_m3(&self) -> f64 {
        self.displacement_m3
    }

    /// Stroke, m.
    pub fn stroke_m(&self) -> f64 {
        self.stroke_m
    }
}

impl Engine for WillansEngine {
    type AtSpeed<'a> = SpeedPoint;

    #[inline(always)]
    fn at_speed(&self, speed_radps: f64) -> SpeedPoint {
        let c = self.mean_piston_speed_mps(speed_radps);
        let e = self.e.eval(c);
        let torque_per_pa = self.torque_nm_per_pa;
        let p_loss = self.p_loss_pa.eval(c);
        let max_torque_nm = self.max_torque_nm(speed_radps);
        SpeedPoint {
            speed_radps,
            max_torque_nm,
            loss_torque_nm: p_loss * torque_per_pa,
            fuel_w_per_nm: speed_radps / e,
        }
    }

    /// The full-load torque alone (the performance tests' hot path), the
    /// same expression as [`Engine::at_speed`]'s.
    #[inline(always)]
    fn max_torque_nm(&self, speed_radps: f64) -> f64 {
        if !(speed_radps >= self.idle_speed_radps && speed_radps <= self.max_speed_radps) {
            return 0.0;
        }
        self.full_load_nm
            .eval(speed_radps)
            .min(self.torque_cap_nm)
            .max(0.0)
    }

    fn idle_speed_radps(&self) -> f64 {
        self.idle_speed_radps
    }

    /// (P + P_loss)/e > limit, compared as P + P_loss > limit·e (e > 0):
    /// two polynomials and no division.
    #[inline(always)]
    fn fuel_exceeds(&self, speed_radps: f64, brake_w: f64, limit_w: f64) -> bool {
        let c = self.mean_piston_speed_mps(speed_radps);
        let loss_w = self.p_loss_pa.eval(c) * self.torque_nm_per_pa * speed_radps;
        (brake_w + loss_w) * (1.0 - FUEL_TEST_MARGIN) > limit_w * self.e.eval(c)
    }

    fn fuel_quasiconvex_in_speed(&self) -> bool {
        self.fuel_quasiconvex
    }

    fn full_load_polynomial(&self) -> Option<FullLoadPolynomial<'_>> {
        Some(FullLoadPolynomial {
            torque_nm: &self.full_load_nm,
            cap_nm: self.torque_cap_nm,
        })
    }

    fn max_speed_radps(&self) -> f64 {
        self.max_speed_radps
    }

    fn mass_kg(&self) -> f64 {
        self.mass_kg
    }

    fn peak_torque(&self) -> PeakTorque {
        self.peak_torque
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::components::engine::EngineAtSpeed;
    use crate::units::M3_PER_L;

    /// The Honda R18A on the §5 reference coefficients.
    pub(crate) fn r18a() -> WillansEngine {
        WillansEngine::new(r18a_params()).unwrap()
    }

    fn r18a_params() -> WillansParams {
        WillansParams {
            displacement_m3: 1.799 * M3_PER_L,
            stroke_m: 0.0873,
            idle_speed_radps: 750.0 * RADPS_PER_RPM,
            max_speed_radps: 6700.0 * RADPS_PER_RPM,
            pma_max_pa: 32.8 * PA_PER_BAR,
            torque_cap_nm: f64::INFINITY,
            e: Polynomial::new("e", vec![0.361, 0.00999, -0.00019]).unwrap(),
            p_loss_pa: Polynomial::new("p", vec![1.0409e5, 0.0926e5, 0.0049e5]).unwrap(),
            mass_kg: 101.0,
        }
    }

    fn rel(a: f64, b: f64) -> f64 {
        ((a - b) / b).abs()
    }

    proptest::proptest! {
        /// The gear choice's skip test never skips a point that is cheaper
        /// than the limit (and says so for clearly dearer ones).
        #[test]
        fn fuel_test_is_conservative(
            rpm in 750.0..6700.0_f64,
            brake_kw in 0.0..110.0_f64,
            limit_ratio in 0.5..1.5_f64,
        ) {
            let engine = r18a();
            let speed = rpm * RADPS_PER_RPM;
            let brake_w = brake_kw * 1000.0;
            let fuel_w = engine.at_speed(speed).fuel_power_w(brake_w / speed);
            let limit_w = fuel_w * limit_ratio;
            let exceeds = engine.fuel_exceeds(speed, brake_w, limit_w);
            proptest::prop_assert!(!exceeds || fuel_w > limit_w);
            if limit_ratio < 0.999 {
                proptest::prop_assert!(exceeds);
            }
        }
    }

    #[test]
    fn the_r18a_fuel_is_quasi_convex_in_speed_and_a_convex_e_is_not_certified() {
        let engine = r18a();
        assert!(engine.fuel_quasiconvex_in_speed());
        // At each brake power, fuel over an increasing speed triple never
        // peaks in the middle.
        for brake_kw in [1.0, 10.0, 40.0, 90.0] {
            let fuel_w = |rpm: f64| {
                let speed = rpm * RADPS_PER_RPM;
                engine.at_speed(speed).fuel_power_w(brake_kw * 1e3 / speed)
            };
            for rpm in (800..6600).step_by(100).map(f64::from) {
                let (a, b, c) = (fuel_w(rpm), fuel_w(rpm + 50.0), fuel_w(rpm + 100.0));
                assert!(b <= a.max(c), "{brake_kw} kW at {rpm} rpm");
            }
        }
        let convex = WillansEngine::new(WillansParams {
            e: Polynomial::new("e", vec![0.30, -0.004, 0.0002]).unwrap(),
            ..r18a_params()
        })
        .unwrap();
        assert!(!convex.fuel_quasiconvex_in_speed());
    }

    #[test]
    fn r18a_peaks_match_model_md() {
        let p = r18a().peaks();
        assert!(rel(p.power_w, 112_010.0) < 1e-4, "{}", p.power_w);
        assert!(rel(p.power_speed_radps / RADPS_PER_RPM, 6700.0) < 1e-9);
        assert!(rel(p.torque_nm, 172.377) < 1e-5, "{}", p.torque_nm);
        assert!(rel(p.torque_speed_radps / RADPS_PER_RPM, 3628.31) < 1e-5);
        assert!(rel(p.efficiency, 0.367100) < 1e-5, "{}", p.efficiency);
        assert!(rel(p.efficiency_speed_radps / RADPS_PER_RPM, 3628.31) < 1e-4);
    }

    #[test]
    fn fuel_power_is_the_willans_formula() {
        let engine = r18a();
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
        let line = engine.at_speed(w).fuel_line().unwrap();
        assert!(rel((t + line.loss_torque_nm) * line.fuel_w_per_nm, expected) < 1e-12);
    }

    proptest::proptest! {
        /// The full-load torque from the folded polynomial in ω is the
        /// Willans formula (e(c)·p_ma,max − p_loss(c))·V_d/(4π), capped, on
        /// random engines of any degree.
        #[test]
        fn full_load_is_the_willans_formula_in_speed(
            e_degree in 0usize..=3,
            e_slopes in (-0.005..0.012_f64, -3e-4..0.0_f64, -2e-6..2e-6_f64),
            loss_degree in 0usize..=2,
            loss_bar in (0.8..1.3_f64, 0.0..0.1_f64, 0.0..0.006_f64),
            displacement_l in 0.6..3.0_f64,
            pma_max_bar in 20.0..40.0_f64,
            cap_share in 0.5..1.5_f64,
            at in 0.0..=1.0_f64,
        ) {
            let e = [0.36, e_slopes.0, e_slopes.1, e_slopes.2];
            let loss_pa = [loss_bar.0, loss_bar.1, loss_bar.2].map(|p| p * PA_PER_BAR);
            let params = WillansParams {
                displacement_m3: displacement_l * M3_PER_L,
                e: Polynomial::new("e", e[..=e_degree].to_vec()).unwrap(),
                p_loss_pa: Polynomial::new("p", loss_pa[..=loss_degree].to_vec()).unwrap(),
                pma_max_pa: pma_max_bar * PA_PER_BAR,
                ..r18a_params()
            };
            let uncapped = WillansEngine::new(params.clone());
            proptest::prop_assume!(uncapped.is_ok());
            let uncapped = uncapped.unwrap();
            let cap_nm = cap_share * uncapped.peak_torque().torque_nm;
            let engine = WillansEngine::new(WillansParams { torque_cap_nm: cap_nm, ..params })
                .unwrap();
            let speed = engine.idle_speed_radps + at * (engine.max_speed_radps - engine.idle_speed_radps);
            let c = engine.mean_piston_speed_mps(speed);
            let willans_nm = (engine.e.eval(c) * engine.pma_max_pa - engine.p_loss_pa.eval(c))
                * engine.torque_nm_per_pa;
            let expected = willans_nm.min(cap_nm).max(0.0);
            let got = engine.max_torque_nm(speed);
            proptest::prop_assert!((got - expected).abs() <= 1e-12 * engine.peak_torque().torque_nm.max(1.0), "{got} against {expected}");
            proptest::prop_assert_eq!(engine.at_speed(speed).max_torque_nm, got);
        }
    }

    #[test]
    fn full_load_is_zero_outside_idle_to_redline() {
        let engine = r18a();
        assert_eq!(engine.max_torque_nm(700.0 * RADPS_PER_RPM), 0.0);
        assert!(engine.max_torque_nm(6700.0 * RADPS_PER_RPM) > 0.0);
        assert_eq!(engine.max_torque_nm(6700.1 * RADPS_PER_RPM), 0.0);
    }
}
