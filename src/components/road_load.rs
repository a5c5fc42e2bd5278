//! Road load of a glider (docs/model.md §3).
//!
//! F = m·(1+δ)·a + m·g·(C_rr·cos θ + sin θ) + B·v̄ + C·v̄², P = F·v̄, with
//! rolling resistance only while v̄ > 0; C = ½·ρ·C_dA and B = 0 for a glider
//! given by its physical parameters, A = C_rr·m_cd·g, B and C from a
//! coast-down (the loader, `config`, turns either form into a [`Glider`]). F is affine in the mass, so a cycle's
//! per-step terms are precomputed once ([`CycleForces`]) and a design with
//! another mass costs one multiply-add per step.

use std::sync::Arc;

use crate::kinematics::{Kinematics, Step, StepKind};

/// Force of a step as an affine function of the vehicle mass:
/// F = mass_kg·per_kg_n + fixed_n.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ForceTerms {
    /// Force per kilogram of test mass (inertia, rolling, grade), N/kg.
    pub per_kg_n: f64,
    /// Mass-independent force (aerodynamic drag), N.
    pub fixed_n: f64,
}

impl ForceTerms {
    /// The force at test mass `mass_kg`, N.
    #[inline]
    pub fn force_n(&self, mass_kg: f64) -> f64 {
        mass_kg * self.per_kg_n + self.fixed_n
    }
}

/// A model of the forces resisting a vehicle's motion.
pub trait RoadLoad {
    /// Effective inertial mass per unit of test mass, 1 + δ.
    fn inertia_factor(&self) -> f64;

    /// Resistance at steady speed `speed_mps` on a grade (sin θ, cos θ),
    /// excluding inertia, at test mass `mass_kg`, N.
    fn resistance_n(&self, mass_kg: f64, speed_mps: f64, sin_grade: f64, cos_grade: f64) -> f64 {
        let terms = self.steady_terms(speed_mps, sin_grade, cos_grade);
        terms.force_n(mass_kg)
    }

    /// Steady-state (non-inertial) force terms at a speed and grade, rolling
    /// resistance only while `speed_mps` > 0.
    fn steady_terms(&self, speed_mps: f64, sin_grade: f64, cos_grade: f64) -> ForceTerms;

    /// Steady-state force terms of a rolling vehicle (rolling resistance even
    /// at `speed_mps` = 0, as in a launch from rest).
    fn moving_terms(&self, speed_mps: f64, sin_grade: f64, cos_grade: f64) -> ForceTerms;

    /// The largest grade (rise/run) that `tractive_force_n` holds at steady
    /// `speed_mps` and test mass `mass_kg`; negative when it cannot hold the
    /// flat.
    fn gradeability(&self, mass_kg: f64, speed_mps: f64, tractive_force_n: f64) -> f64;

    /// The affine force terms of a cycle step, inertia included.
    fn step_terms(&self, step: &Step) -> ForceTerms {
        let mut terms = self.steady_terms(step.speed_mps, step.sin_grade, step.cos_grade);
        terms.per_kg_n += self.inertia_factor() * step.accel_mps2;
        terms
    }

    /// Gross vehicle weight rating, kg.
    fn gvwr_kg(&self) -> f64;

    /// Wheel (rolling) radius, m.
    fn wheel_radius_m(&self) -> f64;
}

/// The glider: body, chassis and occupants, without powertrain, with its
/// resistance to motion F = m·g·(C_rr·cos θ + sin θ) + B·v̄ + C·v̄² (+ inertia).
///
/// Built by the vehicle-file loader from either form of `[glider]`: the
/// physical one (C_rr, and C = ½·ρ·C_dA, B = 0) or a coast-down's A, B, C
/// (C_rr = A/(m_cd·g) at the coast-down's test mass m_cd, so that A carries
/// over to other test masses and to grades as a rolling force; B and C do
/// not depend on the mass).
#[derive(Debug, Clone, PartialEq)]
pub struct Glider {
    /// Glider mass incl. two occupants, kg.
    pub mass_kg: f64,
    /// Gross vehicle weight rating, kg.
    pub gvwr_kg: f64,
    /// Rolling-resistance coefficient C_rr.
    pub crr: f64,
    /// Speed-proportional resistance B, N per m/s.
    pub linear_n_per_mps: f64,
    /// Resistance per speed squared C (aerodynamic, ½·ρ·C_dA), N per (m/s)².
    pub quadratic_n_per_mps2: f64,
    /// Wheel radius r_w, m.
    pub wheel_radius_m: f64,
    /// Gravitational acceleration g, m/s².
    pub gravity_mps2: f64,
    /// Rotating-mass factor δ (inertia of wheels and driveline over m).
    pub rotating_mass_factor: f64,
}

impl Glider {
    /// Default gravitational acceleration, m/s².
    pub const DEFAULT_GRAVITY_MPS2: f64 = 9.81;
    /// Default air density, kg/m³.
    pub const DEFAULT_AIR_DENSITY_KG_PER_M3: f64 = 1.2;

    /// Whether `other` gives every step the same force terms
    /// ([`RoadLoad::step_terms`]): every field equal but the glider's own
    /// masses (the test mass is applied per pass).
    pub fn same_step_terms(&self, other: &Glider) -> bool {
        *self
            == Glider {
                mass_kg: self.mass_kg,
                gvwr_kg: self.gvwr_kg,
                ..other.clone()
            }
    }

    /// Force terms with a gravity factor `slope` = C_rr·cos θ + sin θ.
    #[inline]
    fn terms(&self, speed_mps: f64, slope: f64) -> ForceTerms {
        ForceTerms {
            per_kg_n: self.gravity_mps2 * slope,
            fixed_n: self.quadratic_n_per_mps2 * speed_mps * speed_mps
                + self.linear_n_per_mps * speed_mps,
        }
    }
}

impl RoadLoad for Glider {
    fn inertia_factor(&self) -> f64 {
        1.0 + self.rotating_mass_factor
    }

    fn steady_terms(&self, speed_mps: f64, sin_grade: f64, cos_grade: f64) -> ForceTerms {
        let rolling = if speed_mps > 0.0 {
            self.crr * cos_grade
        } else {
            0.0
        };
        self.terms(speed_mps, rolling + sin_grade)
    }

    fn moving_terms(&self, speed_mps: f64, sin_grade: f64, cos_grade: f64) -> ForceTerms {
        self.terms(speed_mps, self.crr * cos_grade + sin_grade)
    }

    /// Closed form: C_rr·cos θ + sin θ = A with A = (F − B·V − C·V²)/(m·g)
    /// gives θ = asin(A/√(1+C_rr²)) − atan(C_rr).
    fn gradeability(&self, mass_kg: f64, speed_mps: f64, tractive_force_n: f64) -> f64 {
        let aero_n = self.terms(speed_mps, 0.0).fixed_n;
        let a = (tractive_force_n - aero_n) / (mass_kg * self.gravity_mps2);
        let norm = (1.0 + self.crr * self.crr).sqrt();
        let angle = (a / norm).clamp(-1.0, 1.0).asin() - self.crr.atan();
        angle.tan()
    }

    fn gvwr_kg(&self) -> f64 {
        self.gvwr_kg
    }

    fn wheel_radius_m(&self) -> f64 {
        self.wheel_radius_m
    }
}

/// A cycle's kinematics with the road-load terms of every step, computed once
/// per (cycle, road load) and shared by every design with that road load.
#[derive(Debug, Clone)]
pub struct CycleForces {
    kinematics: Arc<Kinematics>,
    terms: Arc<[ForceTerms]>,
}

impl CycleForces {
    /// Precomputes the force terms of every step of `kinematics`.
    pub fn new(kinematics: Arc<Kinematics>, road_load: &impl RoadLoad) -> Self {
        let terms = kinematics
            .steps()
            .iter()
            .map(|s| road_load.step_terms(s))
            .collect();
        CycleForces { kinematics, terms }
    }

    /// The shared kinematics.
    pub fn kinematics(&self) -> &Arc<Kinematics> {
        &self.kinematics
    }

    /// Every step with its kind and wheel force at test mass `mass_kg`, N:
    /// the start of every powertrain's cycle loop.
    #[inline]
    pub fn steps_at(&self, mass_kg: f64) -> impl Iterator<Item = (&Step, StepKind, f64)> + '_ {
        self.steps_from(mass_kg, 0)
    }

    /// [`CycleForces::steps_at`] from step index `first` on (none past the
    /// end).
    #[inline]
    pub fn steps_from(
        &self,
        mass_kg: f64,
        first: usize,
    ) -> impl Iterator<Item = (&Step, StepKind, f64)> + '_ {
        let scheme = self.kinematics.scheme();
        let steps = self.kinematics.steps();
        let first = first.min(steps.len()).min(self.terms.len());
        steps[first..]
            .iter()
            .zip(self.terms[first..].iter())
            .map(move |(step, terms)| {
                let force_n = terms.force_n(mass_kg);
                (
                    step,
                    scheme.classify(step, force_n * step.speed_mps),
                    force_n,
                )
            })
    }

    /// The per-step force terms, aligned with `kinematics().steps()`.
    pub fn terms(&self) -> &[ForceTerms] {
        &self.terms
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    pub(crate) fn ecocar() -> Glider {
        Glider {
            mass_kg: 1500.0,
            gvwr_kg: 2000.0,
            crr: 0.009,
            linear_n_per_mps: 0.0,
            quadratic_n_per_mps2: 0.5 * 1.26 * 0.75,
            wheel_radius_m: 0.348,
            gravity_mps2: 9.81,
            rotating_mass_factor: 0.0,
        }
    }

    #[test]
    fn force_is_the_sum_of_inertia_rolling_grade_and_drag() {
        let g = Glider {
            rotating_mass_factor: 0.1,
            ..ecocar()
        };
        let angle = 0.02f64.atan();
        let step = Step {
            dt_s: 1.0,
            speed_mps: 20.0,
            accel_mps2: 0.5,
            sin_grade: angle.sin(),
            cos_grade: angle.cos(),
        };
        let expected = 1500.0 * 1.1 * 0.5
            + 1500.0 * 9.81 * (0.009 * angle.cos() + angle.sin())
            + 0.5 * 1.26 * 0.75 * 400.0;
        assert!((g.step_terms(&step).force_n(1500.0) - expected).abs() < 1e-9);
    }

    #[test]
    fn gradeability_inverts_the_grade_force() {
        let g = ecocar();
        let grade: f64 = 0.12;
        let angle = grade.atan();
        let force = g
            .moving_terms(20.0, angle.sin(), angle.cos())
            .force_n(1700.0);
        assert!((g.gradeability(1700.0, 20.0, force) - grade).abs() < 1e-12);
    }

    #[test]
    fn no_rolling_resistance_at_rest() {
        let terms = ecocar().steady_terms(0.0, 0.0, 1.0);
        assert_eq!(terms.force_n(1500.0), 0.0);
    }

    #[test]
    fn the_linear_term_adds_to_the_drag() {
        let g = Glider {
            linear_n_per_mps: 3.0,
            ..ecocar()
        };
        let terms = g.steady_terms(10.0, 0.0, 1.0);
        assert!((terms.fixed_n - (0.4725 * 100.0 + 30.0)).abs() < 1e-9);
        let angle = 0.1f64.atan();
        let force = g
            .moving_terms(10.0, angle.sin(), angle.cos())
            .force_n(1600.0);
        assert!((g.gradeability(1600.0, 10.0, force) - 0.1).abs() < 1e-12);
    }
}
