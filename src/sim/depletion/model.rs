//! Following a recorded pass on the battery alone (see the parent module),
//! bin by bin, on the pieces of SOC where the battery's electrical state is
//! linear.

use super::record::{Bin, PassRecorder, BINS};
use crate::components::battery::{Battery, PackElectrical, SocWindow};
use crate::powertrain::CycleTotals;
use crate::units::C_PER_AH;

/// Share of the battery's power limits a skipped pass may use at most.
pub const HEADROOM: f64 = 0.02;
/// Largest disagreement between the model and the recorded pass it was
/// built from, as a share of that pass's SOC drop.
pub const SELF_CHECK: f64 = 1e-6;
/// Largest bound on the loss the series leaves out over a pass, as a share
/// of its chemical energy.
pub const SERIES_TAIL: f64 = 1e-7;
/// Share of a bin's SOC excursions added to them as a margin.
const EXCURSION_MARGIN: f64 = 0.03;
/// Share of the recorded pass's SOC drop by which a skipped pass keeps
/// clear of the stop SOC (and the window's bottom), beyond its bins' own
/// excursions: the model's SOC at a bin's start may be off by about 10⁻³
/// of a pass's drop at SOC far from the recording's (near a LiFePO4 pack's
/// knee), and a pass whose lowest SOC comes that near the stop must be
/// simulated to say whether it reaches it.
pub const CLEARANCE: f64 = 0.01;
/// Bin drops below this (fraction of SOC) take the slopes of their piece.
const MIN_DROP: f64 = 1e-9;

/// The battery on an interval of SOC where its state is linear in the SOC.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Piece {
    /// Index among the pieces the breakpoints make.
    index: usize,
    /// Lower end (−∞ for the first piece).
    lo: f64,
    /// Upper end (+∞ for the last).
    hi: f64,
    /// SOC of `state`.
    at: f64,
    /// Open-circuit voltage (V), discharge and charge resistance (Ω) at `at`.
    state: [f64; 3],
    /// Their slopes per unit SOC.
    slope: [f64; 3],
}

impl Piece {
    /// Piece `index` of `battery` (between breakpoints `index − 1` and `index`).
    fn new(battery: &dyn Battery, index: usize) -> Self {
        let points = battery.soc_breakpoints();
        let lo = index
            .checked_sub(1)
            .map_or(f64::NEG_INFINITY, |i| points[i]);
        let hi = points.get(index).copied().unwrap_or(f64::INFINITY);
        let values = |soc: f64| {
            let s = battery.electrical_state(soc);
            [s.v_oc, s.r_discharge_ohm, s.r_charge_ohm]
        };
        let (at, state, slope) = match (lo.is_finite(), hi.is_finite()) {
            (true, true) => {
                let (a, b) = (values(lo), values(hi));
                let per_soc = |i: usize| (b[i] - a[i]) / (hi - lo);
                (lo, a, [per_soc(0), per_soc(1), per_soc(2)])
            }
            // Held beyond the ends (with no breakpoints at all: constant).
            (true, false) => (lo, values(lo), [0.0; 3]),
            (false, true) => (hi, values(hi), [0.0; 3]),
            (false, false) => (0.0, values(0.0), [0.0; 3]),
        };
        Piece {
            index,
            lo,
            hi,
            at,
            state,
            slope,
        }
    }

    /// The piece of `battery` holding `soc`.
    fn holding(battery: &dyn Battery, soc: f64) -> Self {
        Piece::new(
            battery,
            battery.soc_breakpoints().partition_point(|&x| x <= soc),
        )
    }

    /// This piece if it holds `soc`, else the one that does.
    #[inline]
    fn or_holding(&self, battery: &dyn Battery, soc: f64) -> Self {
        if self.lo <= soc && soc <= self.hi {
            *self
        } else {
            Piece::holding(battery, soc)
        }
    }

    /// The state at `soc` (on this piece's line).
    #[inline]
    fn state(&self, soc: f64) -> PackElectrical {
        let d = soc - self.at;
        PackElectrical {
            v_oc: self.state[0] + self.slope[0] * d,
            r_discharge_ohm: self.state[1] + self.slope[1] * d,
            r_charge_ohm: self.state[2] + self.slope[2] * d,
        }
    }

    /// κ = R/V_oc² of discharge and charge at `state` (1/W) and their
    /// slopes per unit SOC on this piece.
    #[inline]
    fn kappas(&self, state: &PackElectrical) -> ([f64; 2], [f64; 2]) {
        let (v, dv) = (state.v_oc, self.slope[0]);
        let r = [state.r_discharge_ohm, state.r_charge_ohm];
        let dr = [self.slope[1], self.slope[2]];
        let inv_v2 = 1.0 / (v * v);
        let kappa = [r[0] * inv_v2, r[1] * inv_v2];
        // d(R/V²) = (R' − 2R·V'/V)/V².
        let slope = [
            (dr[0] - 2.0 * r[0] * dv / v) * inv_v2,
            (dr[1] - 2.0 * r[1] * dv / v) * inv_v2,
        ];
        (kappa, slope)
    }
}

/// A bin as the model follows it: centred, with the open-circuit voltage
/// at its recorded middle (V).
#[derive(Debug, Clone, Copy, PartialEq)]
struct ModelBin {
    bin: Bin,
    recorded_v: f64,
}

impl ModelBin {
    fn new(mut bin: Bin, battery: &dyn Battery) -> Self {
        bin.centre();
        let recorded_v = battery
            .electrical_state(bin.soc_start - 0.5 * bin.drop)
            .v_oc;
        ModelBin { bin, recorded_v }
    }
}

/// Where the model stands between bins: the SOC, the piece holding it, the
/// electrical power limits there (discharge, charge; W), the chemical
/// energy so far (J) and the largest κ of discharge and charge met (1/W).
#[derive(Debug, Clone, Copy)]
struct Position {
    soc: f64,
    piece: Piece,
    limits_w: (f64, f64),
    chemical_j: f64,
    kappa_max: [f64; 2],
}

/// What [`PassModel::predict`] makes of a pass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Prediction {
    /// The whole pass.
    Whole(CycleTotals),
    /// The pass up to the start of cycle step `first_step`, where the model
    /// stops following it: its sums so far, with the SOC and the engine
    /// state there.
    Until {
        first_step: usize,
        totals: CycleTotals,
    },
    /// Nothing: the pass is simulated from its start.
    Nothing,
}

/// Passes alike to a recorded one, followed on the battery alone.
pub(super) struct PassModel<'a> {
    battery: &'a dyn Battery,
    bins: [ModelBin; BINS],
    /// The recorded bins each of `bins` merges, as a range of `fine`.
    parts: [(usize, usize); BINS],
    /// The recorded bins, for a bin that may cross a breakpoint (on the
    /// heap: the model is returned by value).
    fine: Box<[ModelBin]>,
    /// The whole pass as one bin (its moments and peaks bound the loss the
    /// series leaves out).
    whole: Bin,
    /// Where each recorded bin starts ([`PassRecorder::starts`]).
    starts: Box<[(usize, CycleTotals)]>,
    capacity_c: f64,
    window: SocWindow,
    stop_soc: f64,
    /// [`CLEARANCE`] of the recorded pass's SOC drop.
    clearance_soc: f64,
    recorded: CycleTotals,
}

impl<'a> PassModel<'a> {
    /// The model of the pass recorded in `recorder` from `soc_start` with
    /// totals `recorded` within `window`, its passes ending at `stop_soc`;
    /// `None` when it does not reproduce that pass within [`SELF_CHECK`].
    pub(super) fn new(
        battery: &'a dyn Battery,
        window: SocWindow,
        stop_soc: f64,
        recorder: PassRecorder,
        soc_start: f64,
        recorded: CycleTotals,
    ) -> Option<Self> {
        let (merged, parts) = recorder.merged();
        let model = PassModel {
            battery,
            bins: merged.map(|b| ModelBin::new(b, battery)),
            parts,
            fine: recorder
                .bins
                .iter()
                .map(|&b| ModelBin::new(b, battery))
                .collect(),
            whole: merged.iter().fold(Bin::EMPTY, |mut whole, bin| {
                whole.append(bin);
                whole
            }),
            starts: recorder.starts,
            capacity_c: battery.capacity_ah() * C_PER_AH,
            window,
            stop_soc,
            clearance_soc: CLEARANCE * (soc_start - recorded.soc_end).abs(),
            recorded,
        };
        let Prediction::Whole(again) = model.predict(soc_start) else {
            return None;
        };
        let drop = soc_start - recorded.soc_end;
        ((again.soc_end - recorded.soc_end).abs() <= SELF_CHECK * drop).then_some(model)
    }

    /// The pass from `soc_start`: whole, or as far as it stays clear of the
    /// stop SOC and the battery's limits, with the loss series leaving out
    /// at most [`SERIES_TAIL`] of its chemical energy.
    pub(super) fn predict(&self, soc_start: f64) -> Prediction {
        let piece = Piece::holding(self.battery, soc_start);
        let mut at = Position {
            soc: soc_start,
            limits_w: self.limits_w(&piece.state(soc_start)),
            piece,
            chemical_j: 0.0,
            kappa_max: [0.0; 2],
        };
        for (bin, &(from, to)) in self.bins.iter().zip(&self.parts) {
            if self.within_piece(bin, &at) {
                match self.advance(bin, &at) {
                    Some(next) => at = next,
                    None => return self.until(from, &at),
                }
            } else {
                for (part, index) in self.fine[from..to].iter().zip(from..) {
                    match self.advance(part, &at) {
                        Some(next) => at = next,
                        None => return self.until(index, &at),
                    }
                }
            }
        }
        if !self.tail_bounded(&at) {
            return Prediction::Nothing;
        }
        Prediction::Whole(with_battery(&self.recorded, &at))
    }

    /// The pass followed up to the start of recorded bin `index`, where the
    /// model stands `at`: nothing at the first bin or where the series'
    /// tail is not bounded.
    fn until(&self, index: usize, at: &Position) -> Prediction {
        match self.starts.get(index) {
            Some(&(first_step, before)) if first_step > 0 && self.tail_bounded(at) => {
                Prediction::Until {
                    first_step,
                    totals: with_battery(&before, at),
                }
            }
            _ => Prediction::Nothing,
        }
    }

    /// Whether the loss the series left out up to `at` is within
    /// [`SERIES_TAIL`] of its chemical energy (bounded over the whole
    /// pass's moments).
    fn tail_bounded(&self, at: &Position) -> bool {
        // κ over a bin lies between its ends (1 % margin).
        let kappa_max = at.kappa_max.map(|k| 1.01 * k);
        self.whole.tail_bound_j(kappa_max) <= SERIES_TAIL * at.chemical_j.abs()
    }

    /// Whether every SOC `bin` may pass from `at` lies on `at`'s piece.
    #[inline]
    fn within_piece(&self, bin: &ModelBin, at: &Position) -> bool {
        let reach = 1.1 * bin.recorded_v / at.piece.state(at.soc).v_oc;
        let lowest = at.soc - reach * bin.bin.deepest.max(0.0);
        let highest = at.soc + reach * bin.bin.highest.max(0.0);
        at.piece.lo < lowest && highest < at.piece.hi
    }

    /// The electrical power limits (discharge, charge) at `state`, W (the
    /// window is checked on the SOC instead).
    #[inline]
    fn limits_w(&self, state: &PackElectrical) -> (f64, f64) {
        let inf = f64::INFINITY;
        self.battery.window_limits_with(state, 0.0, -inf, inf, 1.0)
    }

    /// Follows `model_bin` from `at`, or `None` when it may come near the
    /// stop SOC or the battery's limits.
    #[inline]
    fn advance(&self, model_bin: &ModelBin, at: &Position) -> Option<Position> {
        let bin = &model_bin.bin;
        if bin.steps == 0 {
            return Some(*at);
        }
        let q = self.capacity_c;
        let start_state = at.piece.state(at.soc);
        let (k0, local_slope) = at.piece.kappas(&start_state);
        let guess_j = bin.terminal_j + bin.loss_j(k0, [0.0; 2], 0.0);
        let (guess, end_piece) = self.soc_after(at.piece, at.soc, guess_j / q);
        let end_state = end_piece.state(guess);
        let (k1, _) = end_piece.kappas(&end_state);
        // Middle values and secant slopes over the bin (across a breakpoint,
        // the slopes of both pieces by their shares); the piece's own slopes
        // for a bin that ends where it starts.
        let drop = at.soc - guess;
        let (slope, v_slope) = if drop.abs() > MIN_DROP {
            let secant = |a: f64, b: f64| (a - b) / drop;
            let kappa = [secant(k0[0], k1[0]), secant(k0[1], k1[1])];
            (kappa, secant(start_state.v_oc, end_state.v_oc))
        } else {
            (local_slope, at.piece.slope[0])
        };
        let kappa = [0.5 * (k0[0] + k1[0]), 0.5 * (k0[1] + k1[1])];
        let v_mid = 0.5 * (start_state.v_oc + end_state.v_oc);
        let rho = model_bin.recorded_v / v_mid;
        let bin_j = bin.terminal_j + bin.loss_j(kappa, slope, rho);
        // The steps' voltage is the one at their start: Q·∫V dSOC falls by
        // ½·V'·Σ(V·ΔSOC)²·Q/V² less than the chemical energy.
        let explicit_j = 0.5 * v_slope * bin.squared_j2(kappa) / (q * v_mid * v_mid);
        let soc = guess - (bin_j - explicit_j - guess_j) / (q * end_state.v_oc);
        let limits_w = self.limits_w(&end_state);
        let usable_w = (at.limits_w.0.min(limits_w.0), at.limits_w.1.min(limits_w.1));
        self.clear(bin, at.soc, rho, usable_w)?;
        Some(Position {
            soc,
            piece: end_piece.or_holding(self.battery, soc),
            limits_w,
            chemical_j: at.chemical_j + bin_j,
            kappa_max: [
                at.kappa_max[0].max(k0[0]).max(k1[0]),
                at.kappa_max[1].max(k0[1]).max(k1[1]),
            ],
        })
    }

    /// The SOC after drawing the open-circuit energy `area` (V per unit
    /// SOC, ∫V_oc dSOC; < 0 charges) from `soc` on `piece`, and the piece
    /// it ends on: exact on the battery's linear pieces.
    fn soc_after(&self, mut piece: Piece, mut soc: f64, mut area: f64) -> (f64, Piece) {
        let last = self.battery.soc_breakpoints().len();
        // A round ends on its piece or moves to the next; the end pieces
        // reach any area.
        for _ in 0..=last + 1 {
            let down = area >= 0.0;
            let edge = if down { piece.lo } else { piece.hi };
            let v = piece.state(soc).v_oc;
            let dv = piece.slope[0];
            let to_edge = if edge.is_finite() {
                0.5 * (soc - edge) * (v + piece.state(edge).v_oc)
            } else {
                area
            };
            if area.abs() <= to_edge.abs() {
                // ∫ from soc − δ to soc of (v + dv·(s − soc)) ds = area.
                let root = (v * v - 2.0 * dv * area).max(0.0).sqrt();
                return (soc - 2.0 * area / (v + root), piece);
            }
            area -= to_edge;
            soc = edge;
            let next = if down {
                piece.index - 1
            } else {
                piece.index + 1
            };
            piece = Piece::new(self.battery, next.min(last));
        }
        (soc, piece)
    }

    /// `Some` when `bin`, from `soc` with its excursions scaled by `rho`,
    /// stays above the stop SOC, within the window and [`HEADROOM`] inside
    /// the electrical limits `limits_w` (discharge, charge; W).
    #[inline]
    fn clear(&self, bin: &Bin, soc: f64, rho: f64, limits_w: (f64, f64)) -> Option<()> {
        let reach = rho * (1.0 + EXCURSION_MARGIN);
        let lowest = soc - reach * bin.deepest.max(0.0) + rho * (-bin.deepest).max(0.0);
        let highest = soc + reach * bin.highest.max(0.0) - rho * (-bin.highest).max(0.0);
        let usable = 1.0 - HEADROOM;
        let clear = lowest > self.stop_soc.max(self.window.min) + self.clearance_soc
            && highest < self.window.max
            && bin.peak_discharge_w <= usable * limits_w.0
            && bin.peak_charge_w <= usable * limits_w.1;
        clear.then_some(())
    }
}

/// The recorded sums `recorded` with the battery's figures where the
/// model stands `at`.
fn with_battery(recorded: &CycleTotals, at: &Position) -> CycleTotals {
    CycleTotals {
        soc_end: at.soc,
        chemical_j: at.chemical_j,
        battery_loss_j: at.chemical_j - recorded.terminal_j,
        ..*recorded
    }
}
