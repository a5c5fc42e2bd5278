//! Recording a pass's battery demand (see the parent module): per bin of
//! steps, the terminal energy, power moments by side (discharge, charge),
//! where in the bin the loss falls, the squared SOC steps, the SOC
//! excursions and the peak powers.

use crate::components::CycleForces;
use crate::powertrain::StepRecord;

/// Bins of steps a pass is recorded in, by step index.
pub const RECORDED_BINS: usize = 64;
/// Bins of about equal SOC drop a pass is followed in.
pub const BINS: usize = 8;

/// What the battery saw in one bin of a recorded pass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Bin {
    /// Steps in the bin.
    pub(super) steps: usize,
    /// Terminal energy Σ P·Δt, J.
    pub(super) terminal_j: f64,
    /// Σ Δt·P², …, Σ Δt·P⁶ over the discharge (0) and the charge (1)
    /// steps, W^j·s.
    pub(super) moments: [[f64; 5]; 2],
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
        moments: [[0.0; 5]; 2],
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
        let moments = &mut self.moments[side];
        moments[0] += p2;
        moments[1] += p2 * p;
        moments[2] += p2 * p * p;
        moments[3] += p2 * p * p * p;
        moments[4] += p2 * p * p * p * p;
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
    fn append(&mut self, next: &Bin) {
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
            let [m2, m3, m4, m5, m6] = self.moments[side];
            let [n2, n3] = self.offsets[side];
            let k = kappa[side];
            loss_j += k * (m2 + k * (2.0 * m3 + k * (5.0 * m4 + k * (14.0 * m5 + 42.0 * k * m6))));
            // κ at a step is κ_mid − slope·ρ·u; d(loss)/dκ = Δt·(P² + 4κP³ + …).
            loss_j -= slope[side] * rho * (n2 + 4.0 * k * n3);
        }
        loss_j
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

/// Records a pass's battery demand for the depletion model: give it every
/// step of one whole pass of the cycle it was made for. Fixed size, no
/// allocation.
#[derive(Debug, Clone, PartialEq)]
pub struct PassRecorder {
    /// The [`RECORDED_BINS`] bins, on the heap: a recorder moves between
    /// passes and models, and these are most of its size.
    pub(super) bins: Box<[Bin]>,
    steps: usize,
    seen: usize,
    soc: f64,
}

impl PassRecorder {
    /// A recorder for a pass of `forces`' cycle from `soc_start`.
    pub fn new(forces: &CycleForces, soc_start: f64) -> Self {
        PassRecorder {
            bins: vec![Bin::EMPTY; RECORDED_BINS].into_boxed_slice(),
            steps: forces.kinematics().steps().len().max(1),
            seen: 0,
            soc: soc_start,
        }
    }

    /// Records one served step.
    #[inline]
    pub fn observe(&mut self, record: &StepRecord<'_>) {
        let index = (self.seen * RECORDED_BINS / self.steps).min(RECORDED_BINS - 1);
        self.seen += 1;
        let battery = &record.outcome.battery;
        let after = battery.soc_after;
        self.bins[index].add(self.soc, after, battery.terminal_power_w, record.step.dt_s);
        self.soc = after;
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
