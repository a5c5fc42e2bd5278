//! Recording a pass's battery demand (see the parent module): per bin of
//! steps, the terminal energy, power moments by side (discharge, charge),
//! where in the bin the loss falls, the squared SOC steps, the SOC
//! excursions and the peak powers.

use crate::components::battery::chemical_per_terminal;
use crate::components::CycleForces;
use crate::powertrain::{CycleTotals, StepRecord};

/// Bins of steps a pass is recorded in, by step index.
pub const RECORDED_BINS: usize = 64;
/// Bins of about equal SOC drop a pass is followed in.
pub const BINS: usize = 8;
/// Terms of the loss series c(x) − 1 = Σ C_j·x^j used (j = 1 … TERMS).
const TERMS: usize = 8;
/// The Catalan numbers C_0 … C_12.
const CATALAN_NUMBERS: [f64; 13] = [
    1.0, 1.0, 2.0, 5.0, 14.0, 42.0, 132.0, 429.0, 1430.0, 4862.0, 16796.0, 58786.0, 208_012.0,
];
/// C_(TERMS+1), the first Catalan number left out.
const NEXT_CATALAN: f64 = CATALAN_NUMBERS[TERMS + 1];
/// Power moments recorded per side: Σ Δt·P^j for j = 2 … TERMS + 2 (the
/// last bounds the terms left out).
const MOMENTS: usize = TERMS + 1;

/// Σ_j m_j·C_(j+1)·k^j over the first [`TERMS`] of `moments` (Horner).
#[inline(always)]
fn series(moments: &[f64; MOMENTS], k: f64) -> f64 {
    let mut sum = 0.0;
    for j in (0..TERMS).rev() {
        sum = sum * k + CATALAN_NUMBERS[j + 1] * moments[j];
    }
    sum
}

/// What the battery saw in one bin of a recorded pass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Bin {
    /// Steps in the bin.
    pub(super) steps: usize,
    /// Terminal energy Σ P·Δt, J.
    pub(super) terminal_j: f64,
    /// Σ Δt·P², …, Σ Δt·P^(MOMENTS+1) over the discharge (0) and the
    /// charge (1) steps, W^j·s.
    pub(super) moments: [[f64; MOMENTS]; 2],
    /// Σ Δt·P²·u and Σ Δt·P³·u, u the SOC drop from the bin's start to the
    /// step's start (from its middle once centred).
    pub(super) offsets: [[f64; 2]; 2],
    /// Σ (P·Δt)², Σ (P·Δt)²·P, Σ (P·Δt)²·P² over the discharge and the
    /// charge steps (for Σ ΔSOC²).
    pub(super) squares: [[f64; 3]; 2],
    /// SOC at the bin's start.
    pub(super) soc_start: f64,
    /// SOC drop over the bin.
    pub(super) drop: f64,
    /// Largest drop below the start at a step's end.
    pub(super) deepest: f64,
    /// Largest rise above the start at a step's end.
    pub(super) highest: f64,
    /// Largest discharge power, W (≥ 0).
    pub(super) peak_discharge_w: f64,
    /// Largest charge power, as a magnitude, W (≥ 0).
    pub(super) peak_charge_w: f64,
}

impl Bin {
    pub(super) const EMPTY: Bin = Bin {
        steps: 0,
        terminal_j: 0.0,
        moments: [[0.0; MOMENTS]; 2],
        offsets: [[0.0; 2]; 2],
        squares: [[0.0; 3]; 2],
        soc_start: 0.0,
        drop: 0.0,
        deepest: f64::NEG_INFINITY,
        highest: f64::NEG_INFINITY,
        peak_discharge_w: 0.0,
        peak_charge_w: 0.0,
    };

    /// Adds a step from `soc` to `after` at terminal power `p` (W) for `dt` (s).
    #[inline]
    fn add(&mut self, soc: f64, after: f64, p: f64, dt: f64) {
        if self.steps == 0 {
            self.soc_start = soc;
        }
        self.steps += 1;
        let u = self.soc_start - soc;
        let side = usize::from(p < 0.0);
        let p2 = p * p * dt;
        let mut power = p2;
        for m in &mut self.moments[side] {
            *m += power;
            power *= p;
        }
        self.offsets[side][0] += p2 * u;
        self.offsets[side][1] += p2 * p * u;
        self.terminal_j += p * dt;
        let e2 = p * p * dt * dt;
        self.squares[side][0] += e2;
        self.squares[side][1] += e2 * p;
        self.squares[side][2] += e2 * p * p;
        self.drop = self.soc_start - after;
        self.deepest = self.deepest.max(self.drop);
        self.highest = self.highest.max(-self.drop);
        self.peak_discharge_w = self.peak_discharge_w.max(p);
        self.peak_charge_w = self.peak_charge_w.max(-p);
    }

    /// Appends the bin that follows this one.
    pub(super) fn append(&mut self, next: &Bin) {
        if next.steps == 0 {
            return;
        }
        if self.steps == 0 {
            *self = *next;
            return;
        }
        // The next bin's drops, counted from this bin's start.
        let shift = self.soc_start - next.soc_start;
        self.steps += next.steps;
        self.terminal_j += next.terminal_j;
        for side in 0..2 {
            for (m, n) in self.moments[side].iter_mut().zip(next.moments[side]) {
                *m += n;
            }
            for (q, n) in self.squares[side].iter_mut().zip(next.squares[side]) {
                *q += n;
            }
            self.offsets[side][0] += next.offsets[side][0] + shift * next.moments[side][0];
            self.offsets[side][1] += next.offsets[side][1] + shift * next.moments[side][1];
        }
        self.drop = shift + next.drop;
        self.deepest = self.deepest.max(shift + next.deepest);
        self.highest = self.highest.max(next.highest - shift);
        self.peak_discharge_w = self.peak_discharge_w.max(next.peak_discharge_w);
        self.peak_charge_w = self.peak_charge_w.max(next.peak_charge_w);
    }

    /// Measures the offsets from the bin's middle instead of its start.
    pub(super) fn centre(&mut self) {
        let half = 0.5 * self.drop;
        for side in 0..2 {
            self.offsets[side][0] -= half * self.moments[side][0];
            self.offsets[side][1] -= half * self.moments[side][1];
        }
    }

    /// The loss Σ Δt·P·(c(κP) − 1), J, at the bin-middle κ of each side
    /// (`kappa`, 1/W), with its slope over the SOC `slope` (1/W per unit
    /// SOC) and the bin's span scaled by `rho` from the recorded one.
    #[inline]
    pub(super) fn loss_j(&self, kappa: [f64; 2], slope: [f64; 2], rho: f64) -> f64 {
        let mut loss_j = 0.0;
        for side in 0..2 {
            let [n2, n3] = self.offsets[side];
            let k = kappa[side];
            loss_j += k * series(&self.moments[side], k);
            // κ at a step is κ_mid − slope·ρ·u; d(loss)/dκ = Δt·(P² + 4κP³ + …).
            loss_j -= slope[side] * rho * (n2 + 4.0 * k * n3);
        }
        loss_j
    }

    /// A bound on the loss the series of [`Bin::loss_j`] leaves out at κ
    /// up to `kappa` (1/W) on each side, J; +∞ where a step may come near
    /// the battery's most power (κP ≥ ¼).
    ///
    /// Discharge (x = κP ≥ 0): the terms left out, (c − S)(x) with S the
    /// series, over x^(n+1) (n = TERMS) grow with x, so at each step they
    /// are at most their value at the peak x̂ scaled by (x/x̂)^(n+1): in all,
    /// (c − S)(x̂)·Σ Δt·P^(n+2)/P̂^(n+1). Charge (x < 0): the series
    /// alternates with falling terms, so the first left out bounds the rest:
    /// C_(n+1)·κ^(n+1)·Σ Δt·|P|^(n+2).
    pub(super) fn tail_bound_j(&self, kappa: [f64; 2]) -> f64 {
        let beyond = self.moments[0][TERMS];
        let x = kappa[0] * self.peak_discharge_w;
        let discharge = if x <= 0.0 || beyond == 0.0 {
            0.0
        } else if x < 0.25 {
            let left_out = chemical_per_terminal(x) - 1.0 - x * series(&[1.0; MOMENTS], x);
            left_out.max(0.0) * beyond / self.peak_discharge_w.powi(TERMS as i32 + 1)
        } else {
            f64::INFINITY
        };
        let y = kappa[1] * self.peak_charge_w;
        let charge = if y < 0.25 {
            NEXT_CATALAN * kappa[1].powi(TERMS as i32 + 1) * self.moments[1][TERMS].abs()
        } else {
            f64::INFINITY
        };
        discharge + charge
    }

    /// Σ (V_oc·ΔSOC)²·Q² = Σ (P·Δt·c(κP))² at the bin-middle κ, J².
    #[inline]
    pub(super) fn squared_j2(&self, kappa: [f64; 2]) -> f64 {
        // c² = 1 + 2x + 5x² + …
        (0..2)
            .map(|side| {
                let [q0, q1, q2] = self.squares[side];
                let k = kappa[side];
                q0 + k * (2.0 * q1 + 5.0 * k * q2)
            })
            .sum()
    }
}

/// The first of `steps` steps in recorded bin `bin` (step i is in bin
/// ⌊i·[`RECORDED_BINS`]/steps⌋).
fn start_of(bin: usize, steps: usize) -> usize {
    (bin * steps).div_ceil(RECORDED_BINS)
}

/// Records a pass's battery demand for the depletion model: give it every
/// step of one whole pass of the cycle it was made for. Its size is fixed
/// (two boxes, allocated when it is made); recording allocates nothing.
#[derive(Debug, Clone, PartialEq)]
pub struct PassRecorder {
    /// The [`RECORDED_BINS`] bins, on the heap: a recorder moves between
    /// passes and models, and these are most of its size.
    pub(super) bins: Box<[Bin]>,
    /// Where each bin starts: the index of its first step and the pass's
    /// sums before it (engine state included), for a pass followed that
    /// far and simulated on (bin 0's are not kept).
    pub(super) starts: Box<[(usize, CycleTotals)]>,
    steps: usize,
    seen: usize,
    /// The bin of the next step, and the step the bin after it starts at.
    bin: usize,
    next_start: usize,
    soc: f64,
}

impl PassRecorder {
    /// A recorder for a pass of `forces`' cycle from `soc_start`.
    pub fn new(forces: &CycleForces, soc_start: f64) -> Self {
        let steps = forces.kinematics().steps().len().max(1);
        PassRecorder {
            bins: vec![Bin::EMPTY; RECORDED_BINS].into_boxed_slice(),
            starts: vec![(0, CycleTotals::default()); RECORDED_BINS].into_boxed_slice(),
            steps,
            seen: 0,
            bin: 0,
            next_start: start_of(1, steps),
            soc: soc_start,
        }
    }

    /// Records one served step.
    #[inline]
    pub fn observe(&mut self, record: &StepRecord<'_>) {
        let battery = &record.outcome.battery;
        let after = battery.soc_after;
        self.bins[self.bin].add(self.soc, after, battery.terminal_power_w, record.step.dt_s);
        self.soc = after;
        self.seen += 1;
        // The bins starting at the next step (more than one when some are
        // empty).
        if self.seen >= self.next_start && self.seen < self.steps {
            let mut before = *record.totals;
            before.engine_on_at_end = record.outcome.engine_on;
            while self.seen >= self.next_start && self.bin + 1 < RECORDED_BINS {
                self.bin += 1;
                self.starts[self.bin] = (self.seen, before);
                self.next_start = start_of(self.bin + 1, self.steps);
            }
        }
    }

    /// The recorded bins merged into [`BINS`] of about equal SOC drop, and
    /// the range of recorded bins each merges.
    pub(super) fn merged(&self) -> ([Bin; BINS], [(usize, usize); BINS]) {
        let total: f64 = self.bins.iter().map(|b| b.drop).sum();
        let mut merged = [Bin::EMPTY; BINS];
        let mut parts = [(0, 0); BINS];
        let (mut index, mut dropped) = (0, 0.0);
        for (i, bin) in self.bins.iter().enumerate() {
            merged[index].append(bin);
            parts[index].1 = i + 1;
            dropped += bin.drop;
            if index + 1 < BINS
                && bin.steps > 0
                && dropped >= total * (index + 1) as f64 / BINS as f64
            {
                index += 1;
                parts[index] = (i + 1, i + 1);
            }
        }
        (merged, parts)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A bin of one-second steps at `powers_w` (W), and the loss they
    /// draw at κ `kappa` (1/W), J: Σ P·(c(κP) − 1).
    fn bin_and_loss(powers_w: &[f64], kappa: f64) -> (Bin, f64) {
        let mut bin = Bin::EMPTY;
        let mut loss_j = 0.0;
        for (i, &p) in powers_w.iter().enumerate() {
            bin.add(0.9 - 1e-4 * i as f64, 0.9 - 1e-4 * (i + 1) as f64, p, 1.0);
            loss_j += p * (chemical_per_terminal(kappa * p) - 1.0);
        }
        (bin, loss_j)
    }

    #[test]
    fn the_series_tail_bound_holds_and_is_near_the_loss_left_out() {
        let powers_w = [80e3, 52e3, 20e3, 1.2e3, -35e3, -8e3, 65e3];
        // κP at the discharge peak from 0.01 to 0.22.
        for x in [0.01, 0.05, 0.1, 0.15, 0.2, 0.22] {
            let kappa = x / 80e3;
            let (bin, loss_j) = bin_and_loss(&powers_w, kappa);
            let left_out_j = (loss_j - bin.loss_j([kappa; 2], [0.0; 2], 0.0)).abs();
            let bound_j = bin.tail_bound_j([kappa; 2]);
            assert!(left_out_j <= bound_j, "x {x}: {left_out_j} > {bound_j}");
            assert!(
                bound_j <= 4.0 * left_out_j + 1e-9 * loss_j,
                "x {x}: {bound_j} ≫ {left_out_j}"
            );
        }
        let (bin, _) = bin_and_loss(&powers_w, 0.25 / 80e3);
        assert_eq!(bin.tail_bound_j([0.25 / 80e3; 2]), f64::INFINITY);
    }
}
