//! Engines as the cycle, performance and hybrid solvers see them.
//!
//! An [`Engine`] answers point queries at a crank speed ω (rad/s): the
//! full-load brake torque T_max(ω) and the fuel power P_f(ω, T) (W), on the
//! closed speed interval [ω_idle, ω_max] (zero full-load torque outside it).
//! [`Engine::at_speed`] gives the engine at one speed, so a solver that
//! prices several torques at that speed evaluates the speed-dependent part
//! once. Where fuel power is affine in torque at fixed speed (the Willans
//! model, docs/model.md §5), [`EngineAtSpeed::fuel_line`] returns that line — a
//! capability the hybrid's ECMS uses for its exact closed-form candidates;
//! solvers fall back to searching torques where it is absent.
//!
//! Models: [`WillansEngine`] (docs/model.md §5) and [`MapEngine`] (a measured
//! fuel map, scaled by displacement as §5 scales the Willans family).
//! Vehicle files load an [`EngineModel`], the closed set of models a file
//! can name; code may implement [`Engine`] for its own model and use it in
//! any powertrain.

mod map;
mod willans;

pub use map::{MapEngine, MapEngineParams, MapSpeedPoint};
pub use willans::{WillansEngine, WillansParams};

use crate::components::polynomial::Polynomial;

/// An engine seen from its crankshaft.
pub trait Engine {
    /// The engine at one crank speed.
    type AtSpeed<'a>: EngineAtSpeed
    where
        Self: 'a;

    /// The engine at crank speed `speed_radps`: full-load torque and fuel
    /// power over torque at that speed. Does not allocate or fail.
    fn at_speed(&self, speed_radps: f64) -> Self::AtSpeed<'_>;

    /// Idle speed ω_idle, rad/s.
    fn idle_speed_radps(&self) -> f64;

    /// Maximum speed ω_max (redline, inclusive), rad/s.
    fn max_speed_radps(&self) -> f64;

    /// Engine mass, kg.
    fn mass_kg(&self) -> f64;

    /// Peak power, torque and efficiency on the full-load curve (computed by
    /// [`find_peaks`] on every call unless the model caches them: for maps
    /// and reports, not hot paths).
    fn peaks(&self) -> EnginePeaks {
        find_peaks(self)
    }

    /// The full-load torque's peak, the part of [`Engine::peaks`] the cycle
    /// and performance tests use (the models compute it once, when built,
    /// by [`find_peak_torque`]).
    fn peak_torque(&self) -> PeakTorque {
        find_peak_torque(self)
    }

    /// Full-load torque at `speed_radps`, N·m (0 outside [ω_idle, ω_max]).
    fn max_torque_nm(&self, speed_radps: f64) -> f64 {
        self.at_speed(speed_radps).max_torque_nm()
    }

    /// Fuel power at (`speed_radps`, `torque_nm`), W.
    fn fuel_power_w(&self, speed_radps: f64, torque_nm: f64) -> f64 {
        self.at_speed(speed_radps).fuel_power_w(torque_nm)
    }

    /// Brake efficiency at (ω, T), or `None` outside the full-load envelope
    /// or for T ≤ 0.
    fn efficiency(&self, speed_radps: f64, torque_nm: f64) -> Option<f64> {
        let point = self.at_speed(speed_radps);
        (torque_nm > 0.0 && torque_nm <= point.max_torque_nm()).then(|| point.efficiency(torque_nm))
    }

    /// Whether delivering brake power `brake_w` (≥ 0) at `speed_radps`
    /// certainly takes more fuel power than `limit_w`: a cheap test before
    /// [`Engine::at_speed`] that lets the gear choice skip gears which could
    /// not be chosen. The default never says so.
    #[inline(always)]
    fn fuel_exceeds(&self, speed_radps: f64, brake_w: f64, limit_w: f64) -> bool {
        let _ = (speed_radps, brake_w, limit_w);
        false
    }

    /// Whether, at any one brake power, the fuel power is quasi-convex in
    /// speed between idle and redline (it never rises and then falls): a
    /// gear choice that prices speeds upwards may then stop at the first
    /// one that [`Engine::fuel_exceeds`] the best so far, as no faster one
    /// could undercut it. The default never says so.
    fn fuel_quasiconvex_in_speed(&self) -> bool {
        false
    }

    /// The full-load torque as a polynomial in crank speed, when the model
    /// has one: T_max(ω) = max(0, min(p(ω), cap)) on [ω_idle, ω_max] (what
    /// [`Engine::max_torque_nm`] gives, to rounding), for wide-open-throttle
    /// runs that fold a gearbox's ratios into it. The default has none.
    fn full_load_polynomial(&self) -> Option<FullLoadPolynomial<'_>> {
        None
    }

    /// Calls `visitor` with the concrete engine: itself, or the model an
    /// enum of models holds (so that a cycle pass dispatches on the model
    /// once, not on every query).
    fn visit<V: EngineVisitor>(&self, visitor: V) -> V::Output
    where
        Self: Sized,
    {
        visitor.visit(self)
    }
}

/// Receives an engine as its concrete model ([`Engine::visit`]).
pub trait EngineVisitor {
    /// What the visit returns.
    type Output;

    /// Called with the concrete engine.
    fn visit<E: Engine>(self, engine: &E) -> Self::Output;
}

/// A borrowed engine is the engine.
impl<E: Engine> Engine for &E {
    type AtSpeed<'a>
        = E::AtSpeed<'a>
    where
        Self: 'a;

    #[inline(always)]
    fn at_speed(&self, speed_radps: f64) -> Self::AtSpeed<'_> {
        (**self).at_speed(speed_radps)
    }

    #[inline(always)]
    fn idle_speed_radps(&self) -> f64 {
        (**self).idle_speed_radps()
    }

    #[inline(always)]
    fn max_speed_radps(&self) -> f64 {
        (**self).max_speed_radps()
    }

    fn mass_kg(&self) -> f64 {
        (**self).mass_kg()
    }

    #[inline(always)]
    fn peaks(&self) -> EnginePeaks {
        (**self).peaks()
    }

    #[inline(always)]
    fn peak_torque(&self) -> PeakTorque {
        (**self).peak_torque()
    }

    #[inline(always)]
    fn max_torque_nm(&self, speed_radps: f64) -> f64 {
        (**self).max_torque_nm(speed_radps)
    }

    #[inline(always)]
    fn fuel_power_w(&self, speed_radps: f64, torque_nm: f64) -> f64 {
        (**self).fuel_power_w(speed_radps, torque_nm)
    }

    fn efficiency(&self, speed_radps: f64, torque_nm: f64) -> Option<f64> {
        (**self).efficiency(speed_radps, torque_nm)
    }

    #[inline(always)]
    fn fuel_exceeds(&self, speed_radps: f64, brake_w: f64, limit_w: f64) -> bool {
        (**self).fuel_exceeds(speed_radps, brake_w, limit_w)
    }

    fn fuel_quasiconvex_in_speed(&self) -> bool {
        (**self).fuel_quasiconvex_in_speed()
    }

    fn full_load_polynomial(&self) -> Option<FullLoadPolynomial<'_>> {
        (**self).full_load_polynomial()
    }

    fn visit<V: EngineVisitor>(&self, visitor: V) -> V::Output {
        (**self).visit(visitor)
    }
}

/// Relative margin a [`Engine::fuel_exceeds`] test leaves for rounding.
pub const FUEL_TEST_MARGIN: f64 = 1e-9;

/// An engine at one crank speed.
pub trait EngineAtSpeed: Copy {
    /// Crank speed, rad/s.
    fn speed_radps(&self) -> f64;

    /// Full-load brake torque, N·m (0 outside [ω_idle, ω_max]).
    fn max_torque_nm(&self) -> f64;

    /// Fuel power to deliver brake torque `torque_nm` at this speed, W.
    fn fuel_power_w(&self, torque_nm: f64) -> f64;

    /// The fuel line P_f = (T + T_loss)·k when fuel power is affine in
    /// torque at this speed; `None` for models without that structure.
    fn fuel_line(&self) -> Option<FuelLine> {
        None
    }

    /// Brake efficiency at `torque_nm` (> 0): brake power over fuel power.
    fn efficiency(&self, torque_nm: f64) -> f64 {
        torque_nm * self.speed_radps() / self.fuel_power_w(torque_nm)
    }
}

/// A full-load torque curve given as a polynomial in crank speed
/// ([`Engine::full_load_polynomial`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FullLoadPolynomial<'a> {
    /// p(ω), N·m for ω in rad/s (before the cap).
    pub torque_nm: &'a Polynomial,
    /// Torque cap, N·m (+∞ for none).
    pub cap_nm: f64,
}

/// Fuel power affine in brake torque at one speed: P_f = (T + T_loss)·k.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FuelLine {
    /// Friction and pumping torque T_loss, N·m.
    pub loss_torque_nm: f64,
    /// Fuel power per N·m of brake torque k (ω/e for Willans), W/(N·m).
    pub fuel_w_per_nm: f64,
}

impl FuelLine {
    /// Fuel power at brake torque `torque_nm` (N·m), W.
    #[inline]
    pub fn fuel_w(&self, torque_nm: f64) -> f64 {
        (torque_nm + self.loss_torque_nm) * self.fuel_w_per_nm
    }
}

/// A Willans engine at one crank speed (docs/model.md §5).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedPoint {
    /// Crank speed, rad/s.
    pub speed_radps: f64,
    /// Full-load brake torque, N·m (0 outside [ω_idle, ω_max]).
    pub max_torque_nm: f64,
    /// Friction and pumping torque T_loss = p_loss·V_d/(4π), N·m; the
    /// motoring drag is −T_loss.
    pub loss_torque_nm: f64,
    /// Fuel power per N·m of brake torque, ω/e, W/(N·m).
    pub fuel_w_per_nm: f64,
}

impl EngineAtSpeed for SpeedPoint {
    #[inline]
    fn speed_radps(&self) -> f64 {
        self.speed_radps
    }

    #[inline]
    fn max_torque_nm(&self) -> f64 {
        self.max_torque_nm
    }

    #[inline]
    fn fuel_power_w(&self, torque_nm: f64) -> f64 {
        self.line().fuel_w(torque_nm)
    }

    #[inline]
    fn fuel_line(&self) -> Option<FuelLine> {
        Some(self.line())
    }
}

impl SpeedPoint {
    /// Its fuel line.
    #[inline]
    fn line(&self) -> FuelLine {
        FuelLine {
            loss_torque_nm: self.loss_torque_nm,
            fuel_w_per_nm: self.fuel_w_per_nm,
        }
    }
}

/// Characteristic points of an engine's full-load curve.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[non_exhaustive]
pub struct EnginePeaks {
    /// Peak power, W.
    pub power_w: f64,
    /// Speed of peak power, rad/s.
    pub power_speed_radps: f64,
    /// Peak torque, N·m.
    pub torque_nm: f64,
    /// Speed of peak torque, rad/s.
    pub torque_speed_radps: f64,
    /// Peak brake efficiency (on the full-load curve).
    pub efficiency: f64,
    /// Speed of peak efficiency, rad/s.
    pub efficiency_speed_radps: f64,
    /// Torque of peak efficiency, N·m.
    pub efficiency_torque_nm: f64,
}

/// The peak of a full-load torque curve.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[non_exhaustive]
pub struct PeakTorque {
    /// Peak torque, N·m.
    pub torque_nm: f64,
    /// Its speed, rad/s.
    pub speed_radps: f64,
}

/// Scans the full-load curve of `engine` on [ω_idle, ω_max] for its peak
/// torque ([`argmax`]), as [`find_peaks`] does.
pub fn find_peak_torque<E: Engine + ?Sized>(engine: &E) -> PeakTorque {
    let speed_radps = argmax(
        |w| engine.max_torque_nm(w),
        engine.idle_speed_radps(),
        engine.max_speed_radps(),
    );
    PeakTorque {
        torque_nm: engine.max_torque_nm(speed_radps),
        speed_radps,
    }
}

/// Scans the full-load curve of `engine` on [ω_idle, ω_max] for peak power,
/// torque and efficiency ([`argmax`] of each).
pub fn find_peaks<E: Engine + ?Sized>(engine: &E) -> EnginePeaks {
    let torque = |w: f64| engine.max_torque_nm(w);
    let power = |w: f64| w * engine.max_torque_nm(w);
    let efficiency = |w: f64| {
        let p = engine.at_speed(w);
        p.efficiency(p.max_torque_nm())
    };
    let (lo, hi) = (engine.idle_speed_radps(), engine.max_speed_radps());
    let peak_torque = find_peak_torque(engine);
    let power_speed_radps = argmax(power, lo, hi);
    let efficiency_speed_radps = argmax(efficiency, lo, hi);
    EnginePeaks {
        power_w: power(power_speed_radps),
        power_speed_radps,
        torque_nm: peak_torque.torque_nm,
        torque_speed_radps: peak_torque.speed_radps,
        efficiency: efficiency(efficiency_speed_radps),
        efficiency_speed_radps,
        efficiency_torque_nm: torque(efficiency_speed_radps),
    }
}

/// The maximiser of `f` on [lo, hi]: a grid scan, then golden-section search
/// in the grid cell pair around the best sample (exact at the interval ends).
pub fn argmax(f: impl Fn(f64) -> f64, lo: f64, hi: f64) -> f64 {
    const GRID: usize = 400;
    /// Golden-section steps: each shrinks the bracket by 0.618, so 200 reach
    /// any relative width a double can hold.
    const MAX_GOLDEN_STEPS: usize = 200;
    let at = |i: usize| lo + (hi - lo) * i as f64 / GRID as f64;
    let best = (0..=GRID)
        .map(|i| (i, f(at(i))))
        .fold(
            (0, f64::NEG_INFINITY),
            |b, (i, v)| if v > b.1 { (i, v) } else { b },
        );
    let (mut a, mut b) = (at(best.0.saturating_sub(1)), at((best.0 + 1).min(GRID)));
    let ratio = (5f64.sqrt() - 1.0) / 2.0;
    for _ in 0..MAX_GOLDEN_STEPS {
        if b - a <= 1e-10 * hi.abs().max(1.0) {
            break;
        }
        let (x1, x2) = (b - ratio * (b - a), a + ratio * (b - a));
        if f(x1) >= f(x2) {
            b = x2;
        } else {
            a = x1;
        }
    }
    let candidate = 0.5 * (a + b);
    [candidate, at(best.0)]
        .into_iter()
        .fold(candidate, |x, y| if f(y) > f(x) { y } else { x })
}

/// The engine models a vehicle file can name (`[engine] model`).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum EngineModel {
    /// The Willans model (docs/model.md §5), the default.
    Willans(WillansEngine),
    /// A measured fuel map (`model = "map"`).
    Map(MapEngine),
}

/// An [`EngineModel`] at one crank speed: its speed and full-load torque as
/// plain fields (no dispatch for the queries every solver makes most), and
/// how it prices fuel — a Willans engine's affine line, or its map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModelPoint<'a> {
    speed_radps: f64,
    max_torque_nm: f64,
    fuel: PointFuel<'a>,
}

/// How a [`ModelPoint`] prices fuel.
#[derive(Debug, Clone, Copy, PartialEq)]
enum PointFuel<'a> {
    /// Affine in torque (Willans).
    Line(FuelLine),
    /// From a map.
    Map(&'a MapEngine),
}

impl From<SpeedPoint> for ModelPoint<'_> {
    #[inline(always)]
    fn from(p: SpeedPoint) -> Self {
        ModelPoint {
            speed_radps: p.speed_radps,
            max_torque_nm: p.max_torque_nm,
            fuel: PointFuel::Line(FuelLine {
                loss_torque_nm: p.loss_torque_nm,
                fuel_w_per_nm: p.fuel_w_per_nm,
            }),
        }
    }
}

impl<'a> From<MapSpeedPoint<'a>> for ModelPoint<'a> {
    #[inline(always)]
    fn from(p: MapSpeedPoint<'a>) -> Self {
        ModelPoint {
            speed_radps: p.speed_radps(),
            max_torque_nm: p.max_torque_nm(),
            fuel: PointFuel::Map(p.engine()),
        }
    }
}

impl EngineAtSpeed for ModelPoint<'_> {
    #[inline(always)]
    fn speed_radps(&self) -> f64 {
        self.speed_radps
    }

    #[inline(always)]
    fn max_torque_nm(&self) -> f64 {
        self.max_torque_nm
    }

    #[inline(always)]
    fn fuel_power_w(&self, torque_nm: f64) -> f64 {
        match self.fuel {
            PointFuel::Line(line) => line.fuel_w(torque_nm),
            PointFuel::Map(engine) => engine.fuel_power_at(self.speed_radps, torque_nm),
        }
    }

    #[inline(always)]
    fn fuel_line(&self) -> Option<FuelLine> {
        match self.fuel {
            PointFuel::Line(line) => Some(line),
            PointFuel::Map(_) => None,
        }
    }
}

impl Engine for EngineModel {
    type AtSpeed<'a> = ModelPoint<'a>;

    #[inline(always)]
    fn at_speed(&self, speed_radps: f64) -> ModelPoint<'_> {
        match self {
            EngineModel::Willans(e) => e.at_speed(speed_radps).into(),
            EngineModel::Map(e) => e.at_speed(speed_radps).into(),
        }
    }

    fn idle_speed_radps(&self) -> f64 {
        each_model!(EngineModel, self, e => e.idle_speed_radps())
    }

    fn max_speed_radps(&self) -> f64 {
        each_model!(EngineModel, self, e => e.max_speed_radps())
    }

    fn mass_kg(&self) -> f64 {
        each_model!(EngineModel, self, e => e.mass_kg())
    }

    fn peaks(&self) -> EnginePeaks {
        each_model!(EngineModel, self, e => e.peaks())
    }

    #[inline(always)]
    fn peak_torque(&self) -> PeakTorque {
        each_model!(EngineModel, self, e => e.peak_torque())
    }

    #[inline(always)]
    fn max_torque_nm(&self, speed_radps: f64) -> f64 {
        each_model!(EngineModel, self, e => e.max_torque_nm(speed_radps))
    }

    #[inline(always)]
    fn fuel_exceeds(&self, speed_radps: f64, brake_w: f64, limit_w: f64) -> bool {
        each_model!(EngineModel, self, e => e.fuel_exceeds(speed_radps, brake_w, limit_w))
    }

    fn fuel_quasiconvex_in_speed(&self) -> bool {
        each_model!(EngineModel, self, e => e.fuel_quasiconvex_in_speed())
    }

    fn full_load_polynomial(&self) -> Option<FullLoadPolynomial<'_>> {
        each_model!(EngineModel, self, e => e.full_load_polynomial())
    }

    fn visit<V: EngineVisitor>(&self, visitor: V) -> V::Output {
        each_model!(EngineModel, self, e => visitor.visit(e))
    }
}
