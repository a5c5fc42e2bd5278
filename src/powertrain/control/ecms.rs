//! ECMS: each propulsion step minimises H = P_f + s·P_chem over configuration
//! and torque split, with s = s₀ + gain·(SOC_target − SOC).
//!
//! Where the offer has affine lines (Willans engine and motor), P_f is affine
//! in the engine torque at a fixed gear, the motor's electrical power is
//! piecewise affine in its torque (kink at zero) and P_chem is convex in the
//! terminal power, so H is convex in the engine torque and its minimum lies at
//! a bound, at the motor's zero-torque kink, or where dH/dT_e = 0 on a branch
//! — a closed form from the battery's Rint model. Those few candidates
//! replace a fine grid (docs/model.md §14), which stays as the oracle. Without
//! lines (measured maps), a grid of [`SEARCH_GRID`] torques and a
//! golden-section refinement around the best of them search the split.

use super::{cheapest, Controller, HybridStep, SplitConfig, SplitOffer};
use crate::components::battery::PackState;
use crate::powertrain::WheelDemand;

/// Torques of the coarse grid of the search used without affine lines.
pub(crate) const SEARCH_GRID: usize = 16;
/// Golden-section steps refining that search (0.618^40 ≈ 4e-9 of a cell).
const GOLDEN_STEPS: usize = 40;

/// How ECMS searches the torque split in each configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Minimiser {
    /// Bounds, kink and stationary points (exact for affine models), or the
    /// grid-and-golden search where the offer has no affine lines.
    FewCandidates,
    /// Evenly spaced engine torques between the bounds (test oracle).
    FineGrid {
        /// Number of torques per configuration.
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

    /// Engine torques worth evaluating in one configuration, within [lo, hi],
    /// from the affine lines (`None` without them).
    #[inline]
    fn candidates<C: SplitConfig>(
        config: &C,
        accessory_w: f64,
        pack: &PackState,
        s: f64,
        (lo, hi): (f64, f64),
    ) -> Option<[f64; 7]> {
        let input_nm = config.input_torque_nm();
        let mut out = [lo, hi, input_nm.clamp(lo, hi), lo, lo, lo, lo];
        let (engine, motor) = config.lines()?;
        let speed = config.speed_radps();
        if s <= 0.0 || speed <= 0.0 {
            return Some(out);
        }
        // dP_b/dT_e is −ω/e (motoring) or −e·ω (generating); dP_f/dT_e = ω/e_engine.
        let slopes = [speed / motor.e, speed * motor.e];
        for (i, k) in slopes.into_iter().enumerate() {
            let marginal = engine.fuel_w_per_nm / (s * k);
            if marginal <= 0.0 {
                continue;
            }
            for (j, terminal_w) in pack
                .electrical
                .terminal_w_at_marginal(marginal)
                .into_iter()
                .enumerate()
            {
                let motor_nm = config
                    .motor_torque_for_power_nm(terminal_w - accessory_w)
                    .unwrap_or(0.0);
                out[3 + 2 * i + j] = (input_nm - motor_nm).clamp(lo, hi);
            }
        }
        Some(out)
    }

    /// H at engine torque `engine_nm`, with its step.
    #[inline]
    fn cost<'o, O: SplitOffer>(
        offer: &'o O,
        config: &O::Config<'o>,
        pack: &PackState,
        s: f64,
        engine_nm: f64,
    ) -> Option<(f64, HybridStep)> {
        offer
            .split(config, engine_nm)
            .map(|step| (step.fuel_w + s * pack.chemical_w(step.terminal_w), step))
    }

    #[inline]
    fn consider<'o, O: SplitOffer>(
        best: &mut Option<(f64, HybridStep)>,
        offer: &'o O,
        config: &O::Config<'o>,
        pack: &PackState,
        s: f64,
        engine_nm: f64,
    ) {
        if let Some((cost, step)) = Self::cost(offer, config, pack, s, engine_nm) {
            cheapest(best, cost, step);
        }
    }

    /// Without affine lines: the best of a grid, refined by golden section
    /// in the cells beside it.
    fn search<'o, O: SplitOffer>(
        best: &mut Option<(f64, HybridStep)>,
        offer: &'o O,
        config: &O::Config<'o>,
        pack: &PackState,
        s: f64,
        (lo, hi): (f64, f64),
    ) {
        let at = |i: usize| lo + (hi - lo) * i as f64 / SEARCH_GRID as f64;
        let h = |t: f64| Self::cost(offer, config, pack, s, t).map_or(f64::INFINITY, |c| c.0);
        let mut best_i = 0;
        let mut best_h = f64::INFINITY;
        for i in 0..=SEARCH_GRID {
            let value = h(at(i));
            if value < best_h {
                (best_i, best_h) = (i, value);
            }
            Self::consider(best, offer, config, pack, s, at(i));
        }
        let (mut a, mut b) = (
            at(best_i.saturating_sub(1)),
            at((best_i + 1).min(SEARCH_GRID)),
        );
        let ratio = (5f64.sqrt() - 1.0) / 2.0;
        for _ in 0..GOLDEN_STEPS {
            let (x1, x2) = (b - ratio * (b - a), a + ratio * (b - a));
            if h(x1) <= h(x2) {
                b = x2;
            } else {
                a = x1;
            }
        }
        Self::consider(best, offer, config, pack, s, 0.5 * (a + b));
    }
}

impl Controller for Ecms {
    fn propulsion<O: SplitOffer>(
        &mut self,
        offer: &O,
        demand: &WheelDemand,
        pack: &PackState,
        soc: f64,
    ) -> Option<HybridStep> {
        let s = self.factor(soc);
        let accessory_w = offer.accessory_w();
        let mut best = None;
        for index in 0..offer.config_count() {
            let config = offer.config(index, demand);
            if let Some(step) = offer.electric(&config, pack) {
                cheapest(&mut best, s * pack.chemical_w(step.terminal_w), step);
            }
            let Some(range) = offer.engine_torque_range(&config, pack) else {
                continue;
            };
            match self.minimiser {
                Minimiser::FewCandidates => {
                    match Self::candidates(&config, accessory_w, pack, s, range) {
                        Some(candidates) => {
                            for engine_nm in candidates {
                                Self::consider(&mut best, offer, &config, pack, s, engine_nm);
                            }
                        }
                        None => Self::search(&mut best, offer, &config, pack, s, range),
                    }
                }
                Minimiser::FineGrid { points } => {
                    let (lo, hi) = range;
                    let n = points.max(2);
                    for i in 0..n {
                        let engine_nm = lo + (hi - lo) * i as f64 / (n - 1) as f64;
                        Self::consider(&mut best, offer, &config, pack, s, engine_nm);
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
