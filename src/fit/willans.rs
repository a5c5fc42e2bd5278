//! Willans coefficients from a map (docs/model.md §5, §12).
//!
//! Engine, with c_m = S·ω/π, p_me = 4π·T/V_d and p_ma = 4π·P_f/(V_d·ω):
//! p_me = Σ eᵢ·c_mⁱ·p_ma − Σ lⱼ·c_mʲ, linear in every eᵢ and lⱼ, so one
//! least-squares solve over all points with ω > 0, T ≥ 0 and P_f > 0 gives
//! both polynomials (bar). p_ma,max then minimises the squared error of the
//! full-load brake pressure p_me,max = e·p_ma,max − p_loss over the given
//! full-load points: p_ma,max = Σ e·(p_me,max + p_loss) / Σ e².
//!
//! Electric machine, with c_m = ω·r_m, p_me = T/(2V_r), p_ma = P_el/(2V_r·ω):
//! motoring points (T ≥ 0) give p_me = e·p_ma − p_loss, generating points
//! (T < 0) give p_ma = e·p_me + p_loss — both linear in the coefficients,
//! solved together (p_loss in Pa).

use std::f64::consts::PI;

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use super::{least_squares, quality, FitQuality, MapSample};
use crate::components::polynomial::Polynomial;
use crate::error::{Error, Result};
use crate::units::PA_PER_BAR;

/// Polynomial degrees of e(c_m) and p_loss(c_m).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Degrees {
    /// Degree of e(c_m).
    pub e: usize,
    /// Degree of p_loss(c_m).
    pub p_loss: usize,
}

impl Degrees {
    /// The reference engine's (docs/model.md §5): quadratic e and p_loss.
    pub const ENGINE: Degrees = Degrees { e: 2, p_loss: 2 };
    /// The reference machine's (docs/model.md §12): quartic e and p_loss.
    pub const MOTOR: Degrees = Degrees { e: 4, p_loss: 4 };

    /// Largest degree a fit accepts.
    pub const MAX: usize = 8;

    fn check(self) -> Result<()> {
        if self.e > Self::MAX || self.p_loss > Self::MAX {
            return Err(Error::invalid(
                "fit",
                format!("degrees above {} are not supported", Self::MAX),
            ));
        }
        Ok(())
    }

    fn unknowns(self) -> usize {
        self.e + self.p_loss + 2
    }
}

/// Geometry of the engine a map was measured on.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EngineGeometry {
    /// Displacement V_d, m³.
    pub displacement_m3: f64,
    /// Stroke S, m.
    pub stroke_m: f64,
}

/// Rotor geometry of the machine a map was measured on.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RotorGeometry {
    /// Rotor volume V_r, m³.
    pub rotor_volume_m3: f64,
    /// Rotor radius r_m, m.
    pub rotor_radius_m: f64,
}

/// Fitted Willans engine coefficients.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[non_exhaustive]
pub struct EngineFit {
    /// e(c_m), constant term first (c_m in m/s).
    pub e: Vec<f64>,
    /// p_loss(c_m) in bar, constant term first.
    pub p_loss_bar: Vec<f64>,
    /// Maximum fuel mean effective pressure, bar.
    pub pma_max_bar: f64,
    /// Fuel-power error of the fitted model at the map's points.
    pub quality: FitQuality,
}

/// Fitted Willans machine coefficients.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[non_exhaustive]
pub struct MotorFit {
    /// e(c_m), constant term first (c_m in m/s).
    pub e: Vec<f64>,
    /// p_loss(c_m) in Pa, constant term first.
    pub p_loss_pa: Vec<f64>,
    /// Electrical-power error of the fitted model at the map's points.
    pub quality: FitQuality,
}

/// Solves for (e, p_loss) from rows (c, regressor of e, sign of p_loss, target):
/// target = Σ eᵢ·cⁱ·regressor + sign·Σ lⱼ·cʲ.
fn solve(rows: &[[f64; 4]], degrees: Degrees, what: &str) -> Result<(Vec<f64>, Vec<f64>)> {
    degrees.check()?;
    let n = degrees.unknowns();
    let a = DMatrix::from_fn(rows.len(), n, |i, j| {
        let [c, regressor, sign, _] = rows[i];
        if j <= degrees.e {
            c.powi(j as i32) * regressor
        } else {
            sign * c.powi((j - degrees.e - 1) as i32)
        }
    });
    let b = DVector::from_iterator(rows.len(), rows.iter().map(|r| r[3]));
    let x = least_squares(a, &b, what)?;
    let (e, p_loss) = x.as_slice().split_at(degrees.e + 1);
    Ok((e.to_vec(), p_loss.to_vec()))
}

fn polynomial(name: &str, coefficients: &[f64]) -> Result<Polynomial> {
    Polynomial::new(name, coefficients.to_vec())
}

/// Fits an engine's Willans coefficients to `samples` (fuel power), and
/// p_ma,max to `full_load` (speed rad/s, torque N·m).
pub fn fit_engine(
    samples: &[MapSample],
    full_load: &[(f64, f64)],
    geometry: EngineGeometry,
    degrees: Degrees,
) -> Result<EngineFit> {
    let EngineGeometry {
        displacement_m3: v_d,
        stroke_m,
    } = geometry;
    let used: Vec<MapSample> = samples
        .iter()
        .copied()
        .filter(|s| s.speed_radps > 0.0 && s.torque_nm >= 0.0 && s.power_w > 0.0)
        .collect();
    let c = |w: f64| stroke_m * w / PI;
    let bar = |pa: f64| pa / PA_PER_BAR;
    let rows: Vec<[f64; 4]> = used
        .iter()
        .map(|s| {
            let p_me = bar(4.0 * PI * s.torque_nm / v_d);
            let p_ma = bar(4.0 * PI * s.power_w / (v_d * s.speed_radps));
            [c(s.speed_radps), p_ma, -1.0, p_me]
        })
        .collect();
    let (e, p_loss_bar) = solve(&rows, degrees, "e(c_m) and p_loss(c_m)")?;
    let (e_poly, loss_poly) = (polynomial("e", &e)?, polynomial("p_loss", &p_loss_bar)?);
    let fitted_w: Vec<f64> = used
        .iter()
        .map(|s| {
            let x = c(s.speed_radps);
            let p_me = bar(4.0 * PI * s.torque_nm / v_d);
            let p_ma = (p_me + loss_poly.eval(x)) / e_poly.eval(x);
            p_ma * PA_PER_BAR * v_d * s.speed_radps / (4.0 * PI)
        })
        .collect();
    let (mut numerator, mut denominator) = (0.0, 0.0);
    for &(w, t) in full_load {
        let (e_k, l_k) = (e_poly.eval(c(w)), loss_poly.eval(c(w)));
        numerator += e_k * (bar(4.0 * PI * t / v_d) + l_k);
        denominator += e_k * e_k;
    }
    if denominator <= 0.0 || denominator.is_nan() {
        return Err(Error::invalid(
            "fit",
            "no full-load points to fit p_ma,max to",
        ));
    }
    Ok(EngineFit {
        e,
        p_loss_bar,
        pma_max_bar: numerator / denominator,
        quality: quality(&used, &fitted_w),
    })
}

/// The highest-torque sample of each speed line, as (rad/s, N·m): a map's
/// full-load points when it gives no curve.
pub fn top_of_each_line(samples: &[MapSample]) -> Vec<(f64, f64)> {
    let mut top: Vec<(f64, f64)> = Vec::new();
    let mut sorted: Vec<&MapSample> = samples.iter().collect();
    sorted.sort_by(|a, b| a.speed_radps.total_cmp(&b.speed_radps));
    for s in sorted {
        match top.last_mut() {
            Some(last) if last.0 == s.speed_radps => last.1 = last.1.max(s.torque_nm),
            _ => top.push((s.speed_radps, s.torque_nm)),
        }
    }
    top
}

/// Fits a machine's Willans coefficients to `samples` (electrical power).
pub fn fit_motor(
    samples: &[MapSample],
    geometry: RotorGeometry,
    degrees: Degrees,
) -> Result<MotorFit> {
    let two_v_r = 2.0 * geometry.rotor_volume_m3;
    let used: Vec<MapSample> = samples
        .iter()
        .copied()
        .filter(|s| s.speed_radps > 0.0)
        .collect();
    let c = |w: f64| w * geometry.rotor_radius_m;
    let rows: Vec<[f64; 4]> = used
        .iter()
        .map(|s| {
            let p_me = s.torque_nm / two_v_r;
            let p_ma = s.power_w / (two_v_r * s.speed_radps);
            if s.torque_nm >= 0.0 {
                [c(s.speed_radps), p_ma, -1.0, p_me]
            } else {
                [c(s.speed_radps), p_me, 1.0, p_ma]
            }
        })
        .collect();
    let (e, p_loss_pa) = solve(&rows, degrees, "e(c_m) and p_loss(c_m)")?;
    let (e_poly, loss_poly) = (polynomial("e", &e)?, polynomial("p_loss", &p_loss_pa)?);
    let fitted_w: Vec<f64> = used
        .iter()
        .map(|s| {
            let x = c(s.speed_radps);
            let (e, l) = (e_poly.eval(x), loss_poly.eval(x));
            let p_me = s.torque_nm / two_v_r;
            let p_ma = if s.torque_nm >= 0.0 {
                (p_me + l) / e
            } else {
                e * p_me + l
            };
            p_ma * two_v_r * s.speed_radps
        })
        .collect();
    Ok(MotorFit {
        e,
        p_loss_pa,
        quality: quality(&used, &fitted_w),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::components::engine::{Engine, WillansEngine};
    use crate::components::motor::Motor;
    use crate::units::RADPS_PER_RPM;

    fn r18a() -> WillansEngine {
        crate::config::engine::tests::r18a_spec().willans().unwrap()
    }

    fn engine_samples(engine: &WillansEngine) -> Vec<MapSample> {
        let mut samples = Vec::new();
        for i in 0..30 {
            let w = (800.0 + 200.0 * i as f64) * RADPS_PER_RPM;
            let full = engine.max_torque_nm(w);
            for j in 0..=10 {
                let t = full * j as f64 / 10.0;
                samples.push(MapSample {
                    speed_radps: w,
                    torque_nm: t,
                    power_w: engine.fuel_power_w(w, t),
                });
            }
        }
        samples
    }

    const R18A: EngineGeometry = EngineGeometry {
        displacement_m3: 1.799e-3,
        stroke_m: 0.0873,
    };

    #[test]
    fn an_exact_willans_map_gives_back_its_coefficients() {
        let samples = engine_samples(&r18a());
        let fit = fit_engine(&samples, &top_of_each_line(&samples), R18A, Degrees::ENGINE).unwrap();
        let expected = [0.361, 0.00999, -0.00019, 1.0409, 0.0926, 0.0049];
        let got: Vec<f64> = fit.e.iter().chain(&fit.p_loss_bar).copied().collect();
        for (g, x) in got.iter().zip(expected) {
            assert!(((g - x) / x).abs() < 1e-9, "{got:?}");
        }
        assert!((fit.pma_max_bar - 32.8).abs() < 1e-9, "{}", fit.pma_max_bar);
        assert!(fit.quality.r_squared > 1.0 - 1e-15);
        assert_eq!(fit.quality.lines.len(), 30);
        assert!(fit.quality.max_error_w < 1e-6);
    }

    #[test]
    fn one_speed_cannot_give_speed_polynomials() {
        let samples: Vec<MapSample> = engine_samples(&r18a())
            .into_iter()
            .filter(|s| s.speed_radps == 800.0 * RADPS_PER_RPM)
            .collect();
        let err = fit_engine(&samples, &[], R18A, Degrees::ENGINE)
            .unwrap_err()
            .to_string();
        assert!(err.contains("rank-deficient"), "{err}");
    }

    #[test]
    fn an_exact_machine_map_gives_back_its_coefficients() {
        let img = crate::config::motor::tests::bosch_img_spec()
            .willans()
            .unwrap();
        let mut samples = Vec::new();
        for i in 1..=35 {
            let w = 200.0 * i as f64 * RADPS_PER_RPM;
            let full = img.max_torque_nm(w);
            for j in -10..=10 {
                let t = full * j as f64 / 10.0;
                let power_w = img.electrical_power_w(w, t);
                samples.push(MapSample {
                    speed_radps: w,
                    torque_nm: t,
                    power_w,
                });
            }
        }
        let geometry = RotorGeometry {
            rotor_volume_m3: 0.005665,
            rotor_radius_m: 0.135,
        };
        let fit = fit_motor(&samples, geometry, Degrees::MOTOR).unwrap();
        let expected = [0.749, 0.0036, 1.6711e-6, -4.7293e-7, 2.6756e-9];
        for (g, x) in fit.e.iter().zip(expected) {
            assert!(((g - x) / x).abs() < 1e-6, "{:?}", fit.e);
        }
        assert!(
            fit.quality.max_error_w < 1e-6,
            "{}",
            fit.quality.max_error_w
        );
    }
}
