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
//!
//! Pricing is lazy, the choice unchanged: a torque found twice is priced
//! once; an option is priced only when the lower bound P_f + s·P_term (the
//! chemical power is at least the terminal power) can undercut the best so
//! far, and a gear with lines is passed over when that bound over its whole
//! torque range cannot; the chosen step is built once, at the end. Gears are
//! priced from the top one down — the slowest engine usually burns least,
//! so its price bounds the others early — and ties go to the lowest gear,
//! then to the option found first in it: the choice of an upward search.

use super::{Controller, HybridStep, SplitConfig, SplitOffer};
use crate::components::battery::PackState;
use crate::components::engine::FuelLine;
use crate::components::motor::MotorLines;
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

    /// Engine torques worth evaluating in one configuration with lines
    /// `(engine, motor)`, within [lo, hi].
    #[inline]
    fn candidates<C: SplitConfig>(
        config: &C,
        (engine, motor): (FuelLine, MotorLines),
        accessory_w: f64,
        pack: &PackState,
        s: f64,
        (lo, hi): (f64, f64),
    ) -> Candidates {
        let input_nm = config.input_torque_nm();
        let mut out = Candidates::default();
        for engine_nm in [lo, hi, input_nm.clamp(lo, hi)] {
            out.push(engine_nm);
        }
        let speed = config.speed_radps();
        if s <= 0.0 || speed <= 0.0 {
            return out;
        }
        // dP_b/dT_e is −ω/e (motoring) or −e·ω (generating); dP_f/dT_e = ω/e_engine.
        for k in [speed / motor.e, speed * motor.e] {
            let marginal = engine.fuel_w_per_nm / (s * k);
            if marginal <= 0.0 {
                continue;
            }
            let terminal_w = pack.electrical.terminal_w_at_marginal(marginal);
            let motor_nm = config.motor_torque_for_power_nm(terminal_w - accessory_w);
            out.push((input_nm - motor_nm).clamp(lo, hi));
        }
        out
    }

    /// A lower bound on H over the engine torques [lo, hi] of a
    /// configuration with motor lines `motor`, W. H ≥ P_f + s·P_term (the
    /// chemical power is at least the terminal power); P_f grows with T_e
    /// and P_term falls, dropping where the motor turns generator (its
    /// branch (e·T + T_loss)·ω tends to T_loss·ω at T → 0⁻), so that bound
    /// is lowest at lo, at hi or just past the kink T_e = T_in. Less 10⁻⁹ of
    /// its terms for rounding (which also covers the rounding of the
    /// powers, computed here from the lines rather than as splits).
    #[inline]
    fn floor<C: SplitConfig>(
        config: &C,
        (engine, motor): (FuelLine, MotorLines),
        accessory_w: f64,
        s: f64,
        (lo, hi): (f64, f64),
    ) -> f64 {
        let mut floor = f64::INFINITY;
        let mut scale = 0.0;
        let mut bound = |fuel_w: f64, terminal_w: f64| {
            floor = floor.min(fuel_w + s * terminal_w);
            scale += fuel_w.abs() + s * terminal_w.abs();
        };
        let input_nm = config.input_torque_nm();
        for engine_nm in [lo, hi] {
            let motor_w = config.motor_electrical_w(input_nm - engine_nm);
            bound(engine.fuel_w(engine_nm), motor_w + accessory_w);
        }
        if lo < input_nm && input_nm < hi {
            let generating_w = motor.loss_torque_nm * config.speed_radps();
            bound(engine.fuel_w(input_nm), generating_w + accessory_w);
        }
        floor - 1e-9 * scale
    }

    /// Without affine lines: the best of a grid, refined by golden section
    /// in the cells beside it.
    fn search<'o, O: SplitOffer>(
        choice: &mut Choice<O::Config<'o>>,
        offer: &'o O,
        config: &O::Config<'o>,
        pack: &PackState,
        s: f64,
        (lo, hi): (f64, f64),
    ) {
        let at = |i: usize| lo + (hi - lo) * i as f64 / SEARCH_GRID as f64;
        let h = |t: f64| split_cost(offer, config, pack, s, t).unwrap_or(f64::INFINITY);
        let mut best_i = 0;
        let mut best_h = f64::INFINITY;
        for i in 0..=SEARCH_GRID {
            let value = h(at(i));
            if value < best_h {
                (best_i, best_h) = (i, value);
            }
            choice.consider_split(offer, config, pack, s, at(i));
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
        choice.consider_split(offer, config, pack, s, 0.5 * (a + b));
    }
}

/// H of the split with engine torque `engine_nm`, W.
#[inline]
fn split_cost<'o, O: SplitOffer>(
    offer: &'o O,
    config: &O::Config<'o>,
    pack: &PackState,
    s: f64,
    engine_nm: f64,
) -> Option<f64> {
    offer
        .split(config, engine_nm)
        .map(|step| step.fuel_w + s * pack.chemical_w(step.terminal_w))
}

/// Most candidate torques in one configuration: the two bounds, the kink
/// and a stationary point per motor branch (on the battery branch its
/// marginal chemical power lies on).
const MAX_CANDIDATES: usize = 5;

/// The distinct engine torques to price in one configuration, in the order
/// found (a torque found twice has one price: pricing it again cannot win).
#[derive(Debug, Clone, Copy, Default)]
struct Candidates {
    torques_nm: [f64; MAX_CANDIDATES],
    len: usize,
}

impl Candidates {
    #[inline]
    fn push(&mut self, torque_nm: f64) {
        if !self.as_slice().contains(&torque_nm) {
            self.torques_nm[self.len] = torque_nm;
            self.len += 1;
        }
    }

    #[inline]
    fn as_slice(&self) -> &[f64] {
        &self.torques_nm[..self.len]
    }
}

/// The cheapest option of a step so far: its H (W), configuration and
/// engine torque (N·m; `None`: electric). Its step is built once, at the end.
#[derive(Debug, Clone, Copy)]
struct Best<C> {
    cost: f64,
    config: C,
    engine_nm: Option<f64>,
}

/// The options of one step, the cheapest kept (ties: the lowest gear, then
/// the first found in it, whatever order the gears come in). An option
/// whose lower bound on H is above the best's H cannot be kept and is not
/// priced (which changes nothing but the work).
#[derive(Debug, Clone, Copy)]
struct Choice<C> {
    best: Option<Best<C>>,
}

impl<C: SplitConfig> Choice<C> {
    /// H an option must undercut to be kept, W (+∞ before the first; NaN
    /// when the first was NaN, which nothing undercuts).
    #[inline]
    fn bound(&self) -> f64 {
        self.best.map_or(f64::INFINITY, |b| b.cost)
    }

    #[inline]
    fn keep(&mut self, cost: f64, config: &C, engine_nm: Option<f64>) {
        let wins =
            |b: &Best<C>| cost < b.cost || (cost == b.cost && config.index() < b.config.index());
        if self.best.as_ref().is_none_or(wins) {
            self.best = Some(Best {
                cost,
                config: *config,
                engine_nm,
            });
        }
    }

    /// The electric option of `config` (terminal power `terminal_w`), H = s·P_chem.
    #[inline]
    fn consider_electric(&mut self, config: &C, pack: &PackState, s: f64, terminal_w: f64) {
        if s * pack.electrical.chemical_w_floor(terminal_w) > self.bound() {
            return;
        }
        self.keep(s * pack.chemical_w(terminal_w), config, None);
    }

    /// The split of `config` with engine torque `engine_nm`.
    #[inline]
    fn consider_split<'o, O: SplitOffer<Config<'o> = C>>(
        &mut self,
        offer: &'o O,
        config: &C,
        pack: &PackState,
        s: f64,
        engine_nm: f64,
    ) {
        let Some(step) = offer.split(config, engine_nm) else {
            return;
        };
        if step.fuel_w + s * pack.electrical.chemical_w_floor(step.terminal_w) > self.bound() {
            return;
        }
        let cost = step.fuel_w + s * pack.chemical_w(step.terminal_w);
        self.keep(cost, config, Some(engine_nm));
    }

    /// The step of the kept option, with its equivalence factor `s`.
    #[inline]
    fn step<'o, O: SplitOffer<Config<'o> = C>>(&self, offer: &'o O, s: f64) -> Option<HybridStep> {
        let best = self.best?;
        let mut step = match best.engine_nm {
            None => offer.electric(&best.config),
            Some(engine_nm) => offer.split(&best.config, engine_nm),
        }?;
        step.equivalence_factor = s;
        Some(step)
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
        let mut choice = Choice { best: None };
        for index in (0..offer.config_count()).rev() {
            let Some(config) = offer.config(index, demand, pack) else {
                continue;
            };
            if let Some(step) = offer.electric(&config) {
                choice.consider_electric(&config, pack, s, step.terminal_w);
            }
            let Some(range) = offer.engine_torque_range(&config) else {
                continue;
            };
            match self.minimiser {
                Minimiser::FewCandidates => match config.lines() {
                    Some(lines) => {
                        if Self::floor(&config, lines, accessory_w, s, range) > choice.bound() {
                            continue;
                        }
                        let candidates =
                            Self::candidates(&config, lines, accessory_w, pack, s, range);
                        for &engine_nm in candidates.as_slice() {
                            choice.consider_split(offer, &config, pack, s, engine_nm);
                        }
                    }
                    None => Self::search(&mut choice, offer, &config, pack, s, range),
                },
                Minimiser::FineGrid { points } => {
                    let (lo, hi) = range;
                    let n = points.max(2);
                    for i in 0..n {
                        let engine_nm = lo + (hi - lo) * i as f64 / (n - 1) as f64;
                        choice.consider_split(offer, &config, pack, s, engine_nm);
                    }
                }
            }
        }
        choice.step(offer, s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::components::battery::Battery;
    use crate::powertrain::parallel::StepOffer;
    use crate::powertrain::AnyPowertrain;

    /// Every distinct candidate of every gear priced, the cheapest kept
    /// (ties: the first): the choice without any bound.
    fn unbounded<O: SplitOffer>(
        ecms: &Ecms,
        offer: &O,
        demand: &WheelDemand,
        pack: &PackState,
        soc: f64,
    ) -> Option<HybridStep> {
        let s = ecms.factor(soc);
        let mut best: Option<(f64, HybridStep)> = None;
        let mut keep = |cost: f64, step: HybridStep| {
            if best.is_none_or(|(c, _)| cost < c) {
                best = Some((cost, step));
            }
        };
        for index in 0..offer.config_count() {
            let Some(config) = offer.config(index, demand, pack) else {
                continue;
            };
            if let Some(step) = offer.electric(&config) {
                keep(s * pack.chemical_w(step.terminal_w), step);
            }
            let Some(range) = offer.engine_torque_range(&config) else {
                continue;
            };
            let lines = config.lines().unwrap();
            let candidates = Ecms::candidates(&config, lines, offer.accessory_w(), pack, s, range);
            for &engine_nm in candidates.as_slice() {
                let step = offer.split(&config, engine_nm).unwrap();
                keep(step.fuel_w + s * pack.chemical_w(step.terminal_w), step);
            }
        }
        best.map(|(_, mut step)| {
            step.equivalence_factor = s;
            step
        })
    }

    #[test]
    fn the_bounds_change_no_choice() {
        let car = crate::vehicle::shipped("phev.toml");
        let Some(AnyPowertrain::Parallel(phev)) = &car.powertrain else {
            panic!("phev.toml is a parallel hybrid");
        };
        let mut ecms = Ecms {
            base_factor: 2.5,
            soc_gain: 5.0,
            soc_target: 0.3,
            minimiser: Minimiser::FewCandidates,
        };
        let (mut served, mut hybrid) = (0, 0);
        for i in 0..4000 {
            let (speed_mps, force_n) = (0.25 * (i % 160) as f64, -1500.0 + 4.0 * (i % 1750) as f64);
            let soc = 0.12 + 0.8 * ((i * 37) % 101) as f64 / 100.0;
            ecms.base_factor = 1.5 + 2.0 * ((i * 53) % 89) as f64 / 88.0;
            let demand = WheelDemand {
                force_n,
                speed_mps,
                wheel_radius_m: car.glider.wheel_radius_m,
            };
            let pack = phev.battery.pack_state(soc, phev.window, 1.0);
            let offer = StepOffer::new(phev.as_ref(), None);
            let expected = unbounded(&ecms, &offer, &demand, &pack, soc);
            let got = ecms.propulsion(&offer, &demand, &pack, soc);
            assert_eq!(
                got, expected,
                "speed {speed_mps} m/s, force {force_n} N, SOC {soc}"
            );
            hybrid += usize::from(got.is_some_and(|s| s.engine_on()));
            served += usize::from(got.is_some());
        }
        assert!(
            hybrid > 1000 && served > 3000,
            "{hybrid} hybrid of {served} served"
        );
    }
}
