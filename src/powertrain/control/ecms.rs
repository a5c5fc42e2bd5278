//! ECMS: each propulsion step minimises H = P_f + s·P_chem over gear and
//! torque split, with s = s₀ + gain·(SOC_target − SOC).
//!
//! At a fixed gear P_f is affine in the engine torque, the motor's electrical
//! power is piecewise affine in its torque (kink at zero) and P_chem is convex
//! in the terminal power, so H is convex in the engine torque and its minimum
//! lies at a bound, at the motor's zero-torque kink, or where dH/dT_e = 0 on
//! a branch — a closed form from the battery's Rint model. Those few
//! candidates replace a fine grid (MODEL.md §14), which stays as the oracle.

use super::{cheapest, Controller};
use crate::components::transmission::Transmission;
use crate::powertrain::parallel::{Demand, GearState, HybridStep, PackState, Parallel};

/// How ECMS searches the torque split in each gear.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Minimiser {
    /// Bounds, kink and stationary points (exact for this model family).
    FewCandidates,
    /// Evenly spaced engine torques between the bounds (test oracle).
    FineGrid {
        /// Number of torques per gear.
        points: usize,
    },
}

/// The ECMS strategy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ecms {
    /// Base equivalence factor s₀.
    pub base_factor: f64,
    /// SOC feedback gain.
    pub soc_gain: f64,
    /// SOC target, fraction.
    pub soc_target: f64,
    /// Torque-split search.
    pub minimiser: Minimiser,
}

impl Ecms {
    /// The equivalence factor at `soc` (never below zero).
    #[inline]
    pub fn factor(&self, soc: f64) -> f64 {
        (self.base_factor + self.soc_gain * (self.soc_target - soc)).max(0.0)
    }

    /// Engine torques worth evaluating in one gear, within [lo, hi].
    #[inline]
    fn candidates(
        &self,
        pt: &Parallel,
        gs: &GearState,
        pack: &PackState,
        s: f64,
        lo: f64,
        hi: f64,
    ) -> [f64; 7] {
        let mut out = [lo, hi, gs.input_torque_nm.clamp(lo, hi), lo, lo, lo, lo];
        let (Some(line), Some(engine)) = (gs.motor, gs.engine) else {
            return out;
        };
        if s <= 0.0 || gs.speed_radps <= 0.0 {
            return out;
        }
        let acc = pt.electrical.accessory_w;
        // dP_b/dT_e is −ω/e (motoring) or −e·ω (generating); dP_f/dT_e = ω/e_engine.
        let slopes = [gs.speed_radps / line.e, gs.speed_radps * line.e];
        for (i, k) in slopes.into_iter().enumerate() {
            let marginal = engine.fuel_w_per_nm / (s * k);
            if marginal <= 0.0 {
                continue;
            }
            for (j, terminal_w) in pack
                .terminal_w_at_marginal(marginal)
                .into_iter()
                .enumerate()
            {
                let motor_nm = line.torque_for_power_nm(terminal_w - acc);
                out[3 + 2 * i + j] = (gs.input_torque_nm - motor_nm).clamp(lo, hi);
            }
        }
        out
    }

    #[inline]
    fn consider(
        best: &mut Option<(f64, HybridStep)>,
        pt: &Parallel,
        gs: &GearState,
        pack: &PackState,
        s: f64,
        engine_nm: f64,
    ) {
        if let Some(step) = pt.hybrid(gs, engine_nm) {
            cheapest(
                best,
                step.fuel_w + s * pack.chemical_w(step.terminal_w),
                step,
            );
        }
    }
}

impl Controller for Ecms {
    fn propulsion(
        &mut self,
        pt: &Parallel,
        demand: &Demand,
        pack: &PackState,
        soc: f64,
    ) -> Option<HybridStep> {
        let s = self.factor(soc);
        let mut best = None;
        for gear in 0..pt.gearbox.gear_count() {
            let gs = pt.gear_state(gear, demand);
            if let Some(step) = pt.electric(&gs, pack) {
                cheapest(&mut best, s * pack.chemical_w(step.terminal_w), step);
            }
            let Some((lo, hi)) = pt.engine_torque_range(&gs, pack) else {
                continue;
            };
            match self.minimiser {
                Minimiser::FewCandidates => {
                    for engine_nm in self.candidates(pt, &gs, pack, s, lo, hi) {
                        Self::consider(&mut best, pt, &gs, pack, s, engine_nm);
                    }
                }
                Minimiser::FineGrid { points } => {
                    let n = points.max(2);
                    for i in 0..n {
                        let engine_nm = lo + (hi - lo) * i as f64 / (n - 1) as f64;
                        Self::consider(&mut best, pt, &gs, pack, s, engine_nm);
                    }
                }
            }
        }
        best.map(|(_, mut step)| {
            step.equivalence_factor = s;
            step
        })
    }
}
