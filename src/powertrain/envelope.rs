//! The full-load tractive force as polynomials in road speed, one per gear
//! (docs/model.md §9), for the wide-open-throttle runs. Where an engine's
//! full load is a polynomial in crank speed
//! ([`Engine::full_load_polynomial`]), a gear's is one in road speed with
//! its ratio, the driveline efficiency, the wheel radius and a caller's
//! scale folded into the coefficients (an Euler run folds its
//! Δt/(m·(1 + δ)) in): one Horner chain per gear gives the scaled force,
//! which shortens the step-to-step dependency an Euler run waits on.
//!
//! [`Engine::full_load_polynomial`]: crate::components::engine::Engine::full_load_polynomial

use crate::components::engine::FullLoadPolynomial;
use crate::components::polynomial::Polynomial;

/// One gear while its lock-up speed lies within idle..redline.
#[derive(Debug, Clone, PartialEq)]
struct GearCurve {
    /// Scaled force from the full-load torque before its cap, in powers of
    /// road speed.
    force: Polynomial,
    /// Scaled force at the torque cap.
    cap: f64,
    /// Road speeds at idle and at redline, m/s.
    speeds_mps: (f64, f64),
    /// Scaled force at the engine's peak torque (a little above): no speed
    /// gives more in this gear.
    bound: f64,
}

/// The best gear's full-load force (T_max(ω) − P_acc/ω)·G·η/r_w times a
/// scale, first gear slipping at the launch speed below its lock-up
/// ([`FullLoadEnvelope::force`]).
#[derive(Debug, Clone, PartialEq)]
pub struct FullLoadEnvelope {
    /// The gears, first gear first (ratios falling).
    gears: Vec<GearCurve>,
    /// Road speed below which first gear slips, m/s.
    slip_below_mps: f64,
    /// First gear's scaled force while it slips (`None`: no full-load
    /// torque at the launch speed).
    slip_force: Option<f64>,
    /// Scaled accessory power through the driveline, P_acc·η.
    accessory: f64,
}

/// What a stepped gearbox behind an engine with a polynomial full load
/// gives [`FullLoadEnvelope::new`].
#[derive(Debug, Clone, Copy)]
pub struct EnvelopeParts<'a> {
    /// The engine's full load.
    pub full_load: FullLoadPolynomial<'a>,
    /// Idle and redline, rad/s.
    pub speeds_radps: (f64, f64),
    /// The engine's peak torque, N·m.
    pub peak_torque_nm: f64,
    /// Clutch launch speed, rad/s.
    pub launch_speed_radps: f64,
    /// The full-load torque at the launch speed, N·m.
    pub launch_torque_nm: f64,
    /// Accessory load on the engine, W.
    pub accessory_w: f64,
    /// Driveline efficiency.
    pub efficiency: f64,
    /// Wheel radius, m.
    pub wheel_radius_m: f64,
}

impl FullLoadEnvelope {
    /// The envelope of `parts` through the overall `ratios` (first gear
    /// first), every force times `scale`; `None` when a folded
    /// coefficient is not finite.
    pub fn new(
        parts: &EnvelopeParts<'_>,
        ratios: impl Iterator<Item = f64>,
        scale: f64,
    ) -> Option<Self> {
        let torque = parts.full_load.torque_nm.coefficients();
        let (idle, redline) = parts.speeds_radps;
        let r_w = parts.wheel_radius_m;
        let peak_nm = parts.peak_torque_nm * (1.0 + 1e-9);
        let mut gears = Vec::new();
        let (mut slip_below_mps, mut slip_force) = (0.0, None);
        for (gear, ratio) in ratios.enumerate() {
            let force_per_nm = ratio * parts.efficiency / r_w * scale;
            let radps_per_mps = ratio / r_w;
            if gear == 0 {
                let (speed, torque_nm) = (parts.launch_speed_radps, parts.launch_torque_nm);
                let force = (torque_nm - parts.accessory_w / speed) * force_per_nm;
                slip_below_mps = speed / radps_per_mps;
                slip_force = (torque_nm > 0.0).then_some(force);
            }
            let mut per_power = force_per_nm;
            let folded = torque
                .iter()
                .map(|c| {
                    let folded = c * per_power;
                    per_power *= radps_per_mps;
                    folded
                })
                .collect();
            gears.push(GearCurve {
                force: Polynomial::new("engine.e", folded).ok()?,
                cap: parts.full_load.cap_nm * force_per_nm,
                speeds_mps: (idle / radps_per_mps, redline / radps_per_mps),
                bound: peak_nm * force_per_nm,
            });
        }
        Some(FullLoadEnvelope {
            gears,
            slip_below_mps,
            slip_force,
            accessory: parts.accessory_w * parts.efficiency * scale,
        })
    }

    /// The best gear's scaled full-load force at road speed `speed_mps`
    /// (0 where no gear has full-load torque). The gears are scanned from
    /// first and the scan ends at the first whose bound cannot beat the
    /// best so far (the ratios, and the bounds with them, fall).
    #[inline(always)]
    pub fn force(&self, speed_mps: f64) -> f64 {
        let per_speed = 1.0 / speed_mps;
        let mut best: f64 = 0.0;
        for (gear, curve) in self.gears.iter().enumerate() {
            if curve.bound <= best {
                break;
            }
            let force = if gear == 0 && speed_mps < self.slip_below_mps {
                match self.slip_force {
                    Some(force) => force,
                    None => continue,
                }
            } else {
                let (lo, hi) = curve.speeds_mps;
                if !(speed_mps >= lo && speed_mps <= hi) {
                    continue;
                }
                let torque = curve.force.eval(speed_mps).min(curve.cap).max(0.0);
                if torque <= 0.0 {
                    continue;
                }
                torque - self.accessory * per_speed
            };
            // A plain comparison: `best` is never NaN.
            if force > best {
                best = force;
            }
        }
        best
    }
}
