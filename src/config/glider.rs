//! The `[glider]` table as written, and the runtime [`Glider`] it builds.
//!
//! The glider's resistance comes in one of two forms, never both:
//!
//! * physical: `cda_m2`, `crr` and `air_density_kg_per_m3` (default 1.2):
//!   F = m·g·C_rr + ½·ρ·C_dA·v² (docs/model.md §3);
//! * coast-down: `road_load = { a_n, b_n_per_mps, c_n_per_mps2 }` or in the
//!   EPA's units `{ a_lbf, b_lbf_per_mph, c_lbf_per_mph2 }`, with the
//!   coast-down's test mass `test_mass_kg` (default: the glider's mass):
//!   F = A + B·v + C·v² at that mass on the flat.
//!
//! How a coast-down carries over: A is taken as rolling resistance, a force
//! per kilogram (C_rr = A/(m_cd·g)), so at another test mass m it is A·m/m_cd
//! and on a grade θ it is A·(m/m_cd)·cos θ, with m·g·sin θ added as for any
//! glider; B and C (tyre and driveline speed losses, aerodynamics) do not
//! depend on the mass. The coast-down's deceleration includes the rotating
//! inertia it was run with; `rotating_mass_factor` is the simulation's own.

use serde::Deserialize;

use crate::components::Glider;
use crate::error::{require_in_range, require_non_negative, require_plausible, Error, Result};
use crate::units::{MPS_PER_MPH, N_PER_LBF};

/// The `[glider]` table of a vehicle file.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GliderSpec {
    /// Glider mass incl. two occupants, kg.
    pub mass_kg: f64,
    /// Gross vehicle weight rating, kg.
    pub gvwr_kg: f64,
    /// Drag area C_d·A, m² (physical form).
    pub cda_m2: Option<f64>,
    /// Rolling-resistance coefficient C_rr (physical form).
    pub crr: Option<f64>,
    /// Air density ρ, kg/m³ (physical form; default 1.2).
    pub air_density_kg_per_m3: Option<f64>,
    /// Coast-down coefficients (the other form).
    pub road_load: Option<RoadLoadSpec>,
    /// Wheel radius r_w, m.
    pub wheel_radius_m: f64,
    /// Gravitational acceleration g, m/s².
    #[serde(default = "default_gravity_mps2")]
    pub gravity_mps2: f64,
    /// Rotating-mass factor δ (inertia of wheels and driveline over m).
    #[serde(default)]
    pub rotating_mass_factor: f64,
}

/// `glider.road_load`: coast-down coefficients F = A + B·v + C·v², in SI
/// units or in the EPA's (lbf, mph).
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RoadLoadSpec {
    /// A, N.
    pub a_n: Option<f64>,
    /// B, N per m/s.
    pub b_n_per_mps: Option<f64>,
    /// C, N per (m/s)².
    pub c_n_per_mps2: Option<f64>,
    /// A, lbf.
    pub a_lbf: Option<f64>,
    /// B, lbf per mph.
    pub b_lbf_per_mph: Option<f64>,
    /// C, lbf per mph².
    pub c_lbf_per_mph2: Option<f64>,
    /// Test mass of the coast-down, kg (default: the glider's mass).
    pub test_mass_kg: Option<f64>,
}

/// Coast-down coefficients in SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoastDown {
    /// A, N.
    pub a_n: f64,
    /// B, N per m/s.
    pub b_n_per_mps: f64,
    /// C, N per (m/s)².
    pub c_n_per_mps2: f64,
}

fn default_gravity_mps2() -> f64 {
    Glider::DEFAULT_GRAVITY_MPS2
}

/// Speeds up to which a coast-down's force must not be negative, m/s.
const MAX_CHECKED_SPEED_MPS: f64 = 100.0;

impl RoadLoadSpec {
    /// The coefficients in SI units; exactly one complete set of units.
    pub fn coefficients(&self) -> Result<CoastDown> {
        let si = [self.a_n, self.b_n_per_mps, self.c_n_per_mps2];
        let epa = [self.a_lbf, self.b_lbf_per_mph, self.c_lbf_per_mph2];
        let coefficients = match (si, epa) {
            ([Some(a), Some(b), Some(c)], [None, None, None]) => CoastDown {
                a_n: a,
                b_n_per_mps: b,
                c_n_per_mps2: c,
            },
            ([None, None, None], [Some(a), Some(b), Some(c)]) => CoastDown {
                a_n: a * N_PER_LBF,
                b_n_per_mps: b * N_PER_LBF / MPS_PER_MPH,
                c_n_per_mps2: c * N_PER_LBF / (MPS_PER_MPH * MPS_PER_MPH),
            },
            _ => {
                return Err(Error::invalid(
                    "glider.road_load",
                    "give `a_n`, `b_n_per_mps`, `c_n_per_mps2` (SI) or `a_lbf`, \
                     `b_lbf_per_mph`, `c_lbf_per_mph2` (EPA), all three of one set",
                ))
            }
        };
        coefficients.validate()?;
        Ok(coefficients)
    }
}

impl CoastDown {
    /// A ≥ 0, C ≥ 0, finite B, and a force that is not negative at any
    /// speed up to [`MAX_CHECKED_SPEED_MPS`].
    fn validate(&self) -> Result<()> {
        require_non_negative("glider.road_load.a", self.a_n)?;
        require_non_negative("glider.road_load.c", self.c_n_per_mps2)?;
        if !self.b_n_per_mps.is_finite() {
            return Err(Error::invalid(
                "glider.road_load.b",
                format!("must be a finite number, got {}", self.b_n_per_mps),
            ));
        }
        let lowest_at_mps = if self.c_n_per_mps2 > 0.0 {
            (-self.b_n_per_mps / (2.0 * self.c_n_per_mps2)).clamp(0.0, MAX_CHECKED_SPEED_MPS)
        } else if self.b_n_per_mps < 0.0 {
            MAX_CHECKED_SPEED_MPS
        } else {
            0.0
        };
        let force_n = self.force_n(lowest_at_mps);
        if force_n < 0.0 {
            return Err(Error::invalid(
                "glider.road_load",
                format!("A + B·v + C·v² is negative ({force_n:.1} N) at {lowest_at_mps:.1} m/s"),
            ));
        }
        Ok(())
    }

    /// A + B·v + C·v² at `speed_mps`, N.
    pub fn force_n(&self, speed_mps: f64) -> f64 {
        self.a_n + self.b_n_per_mps * speed_mps + self.c_n_per_mps2 * speed_mps * speed_mps
    }
}

impl GliderSpec {
    /// Validates the table and builds the glider; errors name `glider.<key>`.
    pub fn build(&self) -> Result<Glider> {
        require_plausible("glider.mass_kg", self.mass_kg, 100_000.0)?;
        require_plausible("glider.gvwr_kg", self.gvwr_kg, 100_000.0)?;
        require_plausible("glider.wheel_radius_m", self.wheel_radius_m, 2.0)?;
        if self.wheel_radius_m < 0.05 {
            return Err(Error::invalid(
                "glider.wheel_radius_m",
                format!(
                    "{} m is below the plausible minimum of 0.05 m",
                    self.wheel_radius_m
                ),
            ));
        }
        require_plausible("glider.gravity_mps2", self.gravity_mps2, 100.0)?;
        require_non_negative("glider.rotating_mass_factor", self.rotating_mass_factor)?;
        let (crr, linear_n_per_mps, quadratic_n_per_mps2) = match &self.road_load {
            None => self.physical_resistance()?,
            Some(road_load) => self.coast_down_resistance(road_load)?,
        };
        Ok(Glider {
            mass_kg: self.mass_kg,
            gvwr_kg: self.gvwr_kg,
            crr,
            linear_n_per_mps,
            quadratic_n_per_mps2,
            wheel_radius_m: self.wheel_radius_m,
            gravity_mps2: self.gravity_mps2,
            rotating_mass_factor: self.rotating_mass_factor,
        })
    }

    /// (C_rr, B, C) of the physical form.
    fn physical_resistance(&self) -> Result<(f64, f64, f64)> {
        let missing = |key: &str| Error::invalid("glider", format!("missing field `{key}`"));
        let cda_m2 = self.cda_m2.ok_or_else(|| missing("cda_m2"))?;
        let crr = self.crr.ok_or_else(|| missing("crr"))?;
        let air_density = self
            .air_density_kg_per_m3
            .unwrap_or(Glider::DEFAULT_AIR_DENSITY_KG_PER_M3);
        require_plausible("glider.cda_m2", cda_m2, 100.0)?;
        require_in_range("glider.crr", crr, 0.0, 1.0)?;
        require_plausible("glider.air_density_kg_per_m3", air_density, 10.0)?;
        Ok((crr, 0.0, 0.5 * air_density * cda_m2))
    }

    /// (C_rr, B, C) of a coast-down at its test mass.
    fn coast_down_resistance(&self, road_load: &RoadLoadSpec) -> Result<(f64, f64, f64)> {
        let given = [
            ("cda_m2", self.cda_m2.is_some()),
            ("crr", self.crr.is_some()),
            (
                "air_density_kg_per_m3",
                self.air_density_kg_per_m3.is_some(),
            ),
        ];
        if let Some((key, _)) = given.iter().find(|(_, present)| *present) {
            return Err(Error::invalid(
                format!("glider.{key}"),
                "give either `road_load` (coast-down A, B, C) or `cda_m2` and `crr` \
                 (with `air_density_kg_per_m3`), not both",
            ));
        }
        let coefficients = road_load.coefficients()?;
        let test_mass_kg = road_load.test_mass_kg.unwrap_or(self.mass_kg);
        require_plausible("glider.road_load.test_mass_kg", test_mass_kg, 100_000.0)?;
        let crr = coefficients.a_n / (test_mass_kg * self.gravity_mps2);
        require_in_range("glider.road_load.a", crr, 0.0, 1.0)?;
        Ok((crr, coefficients.b_n_per_mps, coefficients.c_n_per_mps2))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::components::RoadLoad;

    fn physical() -> GliderSpec {
        GliderSpec {
            mass_kg: 1500.0,
            gvwr_kg: 2000.0,
            cda_m2: Some(0.75),
            crr: Some(0.009),
            air_density_kg_per_m3: Some(1.26),
            road_load: None,
            wheel_radius_m: 0.348,
            gravity_mps2: 9.81,
            rotating_mass_factor: 0.0,
        }
    }

    fn coast_down(road_load: RoadLoadSpec) -> GliderSpec {
        GliderSpec {
            cda_m2: None,
            crr: None,
            air_density_kg_per_m3: None,
            road_load: Some(road_load),
            ..physical()
        }
    }

    #[test]
    fn a_coast_down_equal_to_the_physical_form_gives_the_same_forces() {
        let a = physical().build().unwrap();
        let b = coast_down(RoadLoadSpec {
            a_n: Some(0.009 * 1500.0 * 9.81),
            b_n_per_mps: Some(0.0),
            c_n_per_mps2: Some(0.5 * 1.26 * 0.75),
            ..RoadLoadSpec::default()
        })
        .build()
        .unwrap();
        for (v, sin, cos) in [(0.0, 0.0, 1.0), (20.0, 0.0, 1.0), (30.0, 0.05, 0.99875)] {
            let (ta, tb) = (a.steady_terms(v, sin, cos), b.steady_terms(v, sin, cos));
            assert!((ta.force_n(1700.0) - tb.force_n(1700.0)).abs() < 1e-9);
        }
    }

    #[test]
    fn a_carries_over_to_other_masses_per_kilogram_and_epa_units_convert() {
        let epa = coast_down(RoadLoadSpec {
            a_lbf: Some(30.0),
            b_lbf_per_mph: Some(0.2),
            c_lbf_per_mph2: Some(0.02),
            test_mass_kg: Some(1600.0),
            ..RoadLoadSpec::default()
        })
        .build()
        .unwrap();
        let v = 60.0 * MPS_PER_MPH;
        let at_cd = epa.steady_terms(v, 0.0, 1.0).force_n(1600.0);
        let expected_lbf = 30.0 + 0.2 * 60.0 + 0.02 * 3600.0;
        assert!((at_cd - expected_lbf * N_PER_LBF).abs() < 1e-9, "{at_cd}");
        let heavier = epa.steady_terms(v, 0.0, 1.0).force_n(2000.0);
        assert!((heavier - at_cd - 30.0 * N_PER_LBF * 400.0 / 1600.0).abs() < 1e-9);
    }

    fn error(spec: GliderSpec) -> String {
        spec.build().unwrap_err().to_string()
    }

    #[test]
    fn one_form_only_complete_sets_and_a_force_that_stays_positive() {
        let mut both = coast_down(RoadLoadSpec {
            a_n: Some(100.0),
            b_n_per_mps: Some(0.0),
            c_n_per_mps2: Some(0.4),
            ..RoadLoadSpec::default()
        });
        both.crr = Some(0.01);
        assert!(error(both).starts_with("glider.crr: give either `road_load`"));
        let mixed = coast_down(RoadLoadSpec {
            a_n: Some(100.0),
            b_lbf_per_mph: Some(0.0),
            c_n_per_mps2: Some(0.4),
            ..RoadLoadSpec::default()
        });
        assert!(error(mixed).starts_with("glider.road_load: give `a_n`"));
        let negative = coast_down(RoadLoadSpec {
            a_n: Some(100.0),
            b_n_per_mps: Some(-20.0),
            c_n_per_mps2: Some(0.4),
            ..RoadLoadSpec::default()
        });
        let err = error(negative);
        assert!(
            err.starts_with("glider.road_load: A + B·v + C·v² is negative"),
            "{err}"
        );
        assert!(err.contains("at 25.0 m/s"), "{err}");
        let neither = GliderSpec {
            cda_m2: None,
            ..physical()
        };
        assert_eq!(error(neither), "glider: missing field `cda_m2`");
    }
}
