//! Kinematics (docs/model.md §2): a cycle turned once into per-step evaluation
//! speed v̄_k, acceleration a_k, grade angle θ_k and step length Δt_k.
//!
//! * `midpoint`: v̄_k = (v_{k−1}+v_k)/2, ḡ_k = (g_{k−1}+g_k)/2. Inertial work
//!   equals the kinetic-energy change exactly; propulsion or braking is decided
//!   by the sign of the wheel power.
//! * `backward` (EcoCAR report): v̄_k = v_k, ḡ_k = g_k; a_k < 0 is a braking
//!   step, a_k ≥ 0 with v_k > 0 a propulsion step. It overstates traction
//!   energy on stop-and-go cycles by ½·m·Σ(Δv)².
//!
//! A step with v̄_k = 0 is a standstill step in both schemes. Everything
//! downstream consumes only these arrays; build them once per cycle and share
//! them through [`std::sync::Arc`].

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::cycle::DriveCycle;
use crate::error::Error;

/// Discretisation scheme of a cycle (docs/model.md §2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Scheme {
    /// Midpoint speed and trapezoidal grade (physical default).
    #[default]
    Midpoint,
    /// End-of-step speed (the EcoCAR report's convention).
    Backward,
}

impl Scheme {
    /// The scheme's name in files and reports.
    pub fn name(self) -> &'static str {
        match self {
            Scheme::Midpoint => "midpoint",
            Scheme::Backward => "backward",
        }
    }

    /// Classifies a step from its kinematics and its wheel power `wheel_power_w`.
    ///
    /// `backward` follows the report on the flat: a < 0 is braking (its |P|
    /// is braking energy). On grades it follows the power instead where the
    /// report's rule would be unphysical: a downhill step with a ≥ 0 that
    /// needs no traction (P < 0) is braking, and an uphill step that slows
    /// down but still needs traction (P > 0) is propulsion.
    pub fn classify(self, step: &Step, wheel_power_w: f64) -> StepKind {
        if step.speed_mps == 0.0 {
            return StepKind::Standstill;
        }
        let propulsion = match self {
            Scheme::Midpoint => wheel_power_w > 0.0,
            Scheme::Backward if step.sin_grade > 0.0 => wheel_power_w > 0.0,
            Scheme::Backward => step.accel_mps2 >= 0.0 && wheel_power_w >= 0.0,
        };
        if propulsion {
            StepKind::Propulsion
        } else {
            StepKind::Braking
        }
    }
}

impl fmt::Display for Scheme {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Scheme {
    type Err = Error;

    fn from_str(text: &str) -> Result<Self, Error> {
        match text {
            "midpoint" => Ok(Scheme::Midpoint),
            "backward" => Ok(Scheme::Backward),
            other => Err(Error::invalid(
                "simulation.scheme",
                format!("unknown scheme `{other}` (expected midpoint or backward)"),
            )),
        }
    }
}

/// What a step asks of the powertrain.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepKind {
    /// v̄ = 0: the vehicle stands.
    Standstill,
    /// The wheels need tractive power.
    Propulsion,
    /// The wheels deliver power (brakes or regeneration).
    Braking,
}

/// One step k covering [t_{k−1}, t_k].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// Step length Δt_k, s.
    pub dt_s: f64,
    /// Evaluation speed v̄_k, m/s.
    pub speed_mps: f64,
    /// Acceleration a_k = (v_k − v_{k−1})/Δt_k, m/s².
    pub accel_mps2: f64,
    /// sin θ_k of the grade angle θ_k = atan(ḡ_k).
    pub sin_grade: f64,
    /// cos θ_k of the grade angle.
    pub cos_grade: f64,
}

/// The per-step arrays of one cycle under one scheme, with its properties.
#[derive(Debug, Clone, PartialEq)]
pub struct Kinematics {
    name: String,
    scheme: Scheme,
    steps: Vec<Step>,
    first_at_speed: Vec<u32>,
    samples: usize,
    idle_samples: usize,
    duration_s: f64,
    distance_m: f64,
    max_speed_mps: f64,
}

impl Kinematics {
    /// Derives the steps of `cycle` under `scheme`.
    pub fn new(cycle: &DriveCycle, scheme: Scheme) -> Self {
        let (t, v, g) = (cycle.time_s(), cycle.speed_mps(), cycle.grade());
        let steps: Vec<Step> = (1..cycle.len())
            .map(|k| {
                let dt_s = t[k] - t[k - 1];
                let (speed_mps, grade) = match scheme {
                    Scheme::Midpoint => (0.5 * (v[k - 1] + v[k]), 0.5 * (g[k - 1] + g[k])),
                    Scheme::Backward => (v[k], g[k]),
                };
                let angle = grade.atan();
                Step {
                    dt_s,
                    speed_mps,
                    accel_mps2: (v[k] - v[k - 1]) / dt_s,
                    sin_grade: angle.sin(),
                    cos_grade: angle.cos(),
                }
            })
            .collect();
        let distance_m = steps.iter().map(|s| s.speed_mps * s.dt_s).sum();
        let mut first_by_speed = std::collections::HashMap::with_capacity(steps.len());
        let first_at_speed = (0u32..)
            .zip(&steps)
            .map(|(k, s)| *first_by_speed.entry(s.speed_mps.to_bits()).or_insert(k))
            .collect();
        Kinematics {
            name: cycle.name().to_string(),
            scheme,
            steps,
            first_at_speed,
            samples: cycle.len(),
            idle_samples: cycle.idle_samples(),
            duration_s: cycle.duration_s(),
            distance_m,
            max_speed_mps: cycle.max_speed_mps(),
        }
    }

    /// The cycle's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The scheme the steps were derived with.
    pub fn scheme(&self) -> Scheme {
        self.scheme
    }

    /// The steps k = 1..N−1.
    pub fn steps(&self) -> &[Step] {
        &self.steps
    }

    /// Per step, the index of the first step with the same evaluation speed
    /// (to the bit; its own index for the first): what depends on the
    /// speed alone, computed there, holds here.
    pub fn first_at_speed(&self) -> &[u32] {
        &self.first_at_speed
    }

    /// Number of samples N of the cycle.
    pub fn samples(&self) -> usize {
        self.samples
    }

    /// Duration t_{N−1} − t_0, s.
    pub fn duration_s(&self) -> f64 {
        self.duration_s
    }

    /// Distance Σ v̄_k·Δt_k, m.
    pub fn distance_m(&self) -> f64 {
        self.distance_m
    }

    /// Highest sample speed, m/s.
    pub fn max_speed_mps(&self) -> f64 {
        self.max_speed_mps
    }

    /// Mean speed = distance / duration, m/s.
    pub fn mean_speed_mps(&self) -> f64 {
        self.distance_m / self.duration_s
    }

    /// Idle share, % of samples with v = 0.
    pub fn idle_pct(&self) -> f64 {
        100.0 * self.idle_samples as f64 / self.samples as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp() -> DriveCycle {
        DriveCycle::new(
            "ramp",
            vec![0.0, 1.0, 2.0],
            vec![0.0, 2.0, 0.0],
            Some(vec![0.0, 0.1, 0.0]),
        )
        .unwrap()
    }

    #[test]
    fn midpoint_averages_speed_and_grade() {
        let k = Kinematics::new(&ramp(), Scheme::Midpoint);
        assert_eq!(k.steps().len(), 2);
        let s = k.steps()[0];
        assert_eq!((s.speed_mps, s.accel_mps2), (1.0, 2.0));
        assert!((s.sin_grade - 0.05f64.atan().sin()).abs() < 1e-15);
        assert_eq!(k.distance_m(), 2.0);
    }

    #[test]
    fn each_step_knows_the_first_step_at_its_speed() {
        let cycle = DriveCycle::new(
            "repeats",
            vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0],
            vec![0.0, 2.0, 0.0, 2.0, 2.0, 0.0],
            None,
        )
        .unwrap();
        // Midpoint speeds 1, 1, 1, 2, 1; backward 2, 0, 2, 2, 0.
        let midpoint = Kinematics::new(&cycle, Scheme::Midpoint);
        assert_eq!(midpoint.first_at_speed(), [0, 0, 0, 3, 0]);
        let backward = Kinematics::new(&cycle, Scheme::Backward);
        assert_eq!(backward.first_at_speed(), [0, 1, 0, 0, 1]);
    }

    #[test]
    fn backward_uses_end_of_step_values() {
        let k = Kinematics::new(&ramp(), Scheme::Backward);
        let steps = k.steps();
        assert_eq!((steps[0].speed_mps, steps[1].speed_mps), (2.0, 0.0));
        assert_eq!(
            Scheme::Backward.classify(&steps[1], 0.0),
            StepKind::Standstill
        );
        assert_eq!(
            Scheme::Backward.classify(&steps[0], 10.0),
            StepKind::Propulsion
        );
    }

    #[test]
    fn backward_uphill_deceleration_that_needs_traction_is_propulsion() {
        let uphill = Step {
            dt_s: 1.0,
            speed_mps: 20.0,
            accel_mps2: -0.1,
            sin_grade: 0.06,
            cos_grade: 0.998,
        };
        assert_eq!(
            Scheme::Backward.classify(&uphill, 20_000.0),
            StepKind::Propulsion
        );
        let flat = Step {
            sin_grade: 0.0,
            cos_grade: 1.0,
            ..uphill
        };
        assert_eq!(Scheme::Backward.classify(&flat, 2_000.0), StepKind::Braking);
    }

    #[test]
    fn midpoint_classifies_by_power_sign() {
        let k = Kinematics::new(&ramp(), Scheme::Midpoint);
        let s = k.steps()[1];
        assert_eq!(Scheme::Midpoint.classify(&s, 5.0), StepKind::Propulsion);
        assert_eq!(Scheme::Midpoint.classify(&s, -5.0), StepKind::Braking);
    }
}
