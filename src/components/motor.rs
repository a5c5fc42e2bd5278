//! Electric machines (motor/generator) as the solvers see them.
//!
//! A [`Motor`] answers point queries at shaft speed ω ≥ 0 (rad/s) and torque
//! T (N·m, > 0 motoring, < 0 generating): the electrical (DC) power
//! P_el(ω, T) (W, < 0 charging), the torque envelope |T| ≤ T_max(ω) and the
//! highest allowed speed ω_max (the model is never evaluated above it: a step
//! that needs more is a trace miss, docs/model.md §12). [`Motor::at_speed`] gives
//! the machine at one speed; where P_el is affine in T on each branch (the
//! Willans model), [`MotorAtSpeed::lines`] returns the branches — a
//! capability the hybrid's ECMS uses for its closed-form candidates.
//!
//! Models: [`WillansMotor`] (docs/model.md §12) and [`MapMotor`] (a measured
//! map, scaled by power as §12 scales the Willans machine). Vehicle files
//! load a [`MotorModel`]; code may implement [`Motor`] for its own model.

mod map;
mod willans;

pub use map::{envelope_peak_power_w, MapMotor, MapMotorParams, MapMotorPoint};
pub use willans::{WillansMotor, WillansMotorParams};

/// An electric machine seen from its shaft and its DC bus.
pub trait Motor {
    /// The machine at one shaft speed.
    type AtSpeed<'a>: MotorAtSpeed
    where
        Self: 'a;

    /// The machine at `speed_radps` (≤ ω_max; callers check
    /// [`Motor::max_speed_radps`] first). Does not allocate or fail.
    fn at_speed(&self, speed_radps: f64) -> Self::AtSpeed<'_>;

    /// Highest allowed shaft speed (inclusive), rad/s.
    fn max_speed_radps(&self) -> f64;

    /// Peak shaft torque, N·m.
    fn peak_torque_nm(&self) -> f64;

    /// Peak shaft power, W.
    fn peak_power_w(&self) -> f64;

    /// Mass of the machine with its inverter, kg.
    fn mass_kg(&self) -> f64;

    /// Largest torque magnitude at `speed_radps`, motoring and generating
    /// alike, N·m; zero above [`Motor::max_speed_radps`].
    fn max_torque_nm(&self, speed_radps: f64) -> f64 {
        self.at_speed(speed_radps).max_torque_nm()
    }

    /// Electrical power at (`speed_radps`, `torque_nm`), W (< 0 charging).
    fn electrical_power_w(&self, speed_radps: f64, torque_nm: f64) -> f64 {
        self.at_speed(speed_radps).electrical_power_w(torque_nm)
    }

    /// An upper bound on the electrical power along the motoring envelope,
    /// at every speed from 0 to ω_max, W (+∞: none known).
    fn full_load_electrical_bound_w(&self) -> f64 {
        f64::INFINITY
    }

    /// Base speed P_peak/T_peak, where the power limit takes over, rad/s.
    fn base_speed_radps(&self) -> f64 {
        self.peak_power_w() / self.peak_torque_nm()
    }

    /// Efficiency at a point: P_mech/P_el motoring, P_el/P_mech generating;
    /// `None` at zero speed or torque and outside the envelope. At small
    /// generating torques it can be ≤ 0 (the losses exceed the shaft power).
    fn efficiency(&self, speed_radps: f64, torque_nm: f64) -> Option<f64> {
        let in_envelope = speed_radps > 0.0
            && speed_radps <= self.max_speed_radps()
            && torque_nm != 0.0
            && torque_nm.abs() <= self.max_torque_nm(speed_radps);
        if !in_envelope {
            return None;
        }
        let mechanical_w = speed_radps * torque_nm;
        let electrical_w = self.electrical_power_w(speed_radps, torque_nm);
        Some(if torque_nm > 0.0 {
            mechanical_w / electrical_w
        } else {
            electrical_w / mechanical_w
        })
    }

    /// The best motoring efficiency over the envelope, by a grid search of
    /// [`PEAK_EFFICIENCY_SPEEDS`] speeds up to ω_max (inclusive) and
    /// [`PEAK_EFFICIENCY_TORQUES`] torques up to the envelope (inclusive).
    fn peak_efficiency(&self) -> EfficiencyPoint {
        let mut best = EfficiencyPoint::default();
        for i in 1..=PEAK_EFFICIENCY_SPEEDS {
            let speed_radps = self.max_speed_radps() * i as f64 / PEAK_EFFICIENCY_SPEEDS as f64;
            let limit_nm = self.max_torque_nm(speed_radps);
            for j in 1..=PEAK_EFFICIENCY_TORQUES {
                let torque_nm = limit_nm * j as f64 / PEAK_EFFICIENCY_TORQUES as f64;
                match self.efficiency(speed_radps, torque_nm) {
                    Some(efficiency) if efficiency > best.efficiency => {
                        best = EfficiencyPoint {
                            efficiency,
                            speed_radps,
                            torque_nm,
                        }
                    }
                    _ => {}
                }
            }
        }
        best
    }

    /// Calls `visitor` with the concrete machine: itself, or the model an
    /// enum of models holds (so that a cycle pass dispatches on the model
    /// once, not on every query).
    fn visit<V: MotorVisitor>(&self, visitor: V) -> V::Output
    where
        Self: Sized,
    {
        visitor.visit(self)
    }
}

/// Receives a machine as its concrete model ([`Motor::visit`]).
pub trait MotorVisitor {
    /// What the visit returns.
    type Output;

    /// Called with the concrete machine.
    fn visit<M: Motor>(self, motor: &M) -> Self::Output;
}

/// A borrowed machine is the machine.
impl<M: Motor> Motor for &M {
    type AtSpeed<'a>
        = M::AtSpeed<'a>
    where
        Self: 'a;

    #[inline(always)]
    fn at_speed(&self, speed_radps: f64) -> Self::AtSpeed<'_> {
        (**self).at_speed(speed_radps)
    }

    #[inline(always)]
    fn max_speed_radps(&self) -> f64 {
        (**self).max_speed_radps()
    }

    #[inline(always)]
    fn peak_torque_nm(&self) -> f64 {
        (**self).peak_torque_nm()
    }

    #[inline(always)]
    fn peak_power_w(&self) -> f64 {
        (**self).peak_power_w()
    }

    fn mass_kg(&self) -> f64 {
        (**self).mass_kg()
    }

    #[inline(always)]
    fn max_torque_nm(&self, speed_radps: f64) -> f64 {
        (**self).max_torque_nm(speed_radps)
    }

    #[inline(always)]
    fn electrical_power_w(&self, speed_radps: f64, torque_nm: f64) -> f64 {
        (**self).electrical_power_w(speed_radps, torque_nm)
    }

    fn full_load_electrical_bound_w(&self) -> f64 {
        (**self).full_load_electrical_bound_w()
    }

    #[inline(always)]
    fn base_speed_radps(&self) -> f64 {
        (**self).base_speed_radps()
    }

    fn efficiency(&self, speed_radps: f64, torque_nm: f64) -> Option<f64> {
        (**self).efficiency(speed_radps, torque_nm)
    }

    fn peak_efficiency(&self) -> EfficiencyPoint {
        (**self).peak_efficiency()
    }

    fn visit<V: MotorVisitor>(&self, visitor: V) -> V::Output {
        (**self).visit(visitor)
    }
}

/// The most motoring torque `motor` gives at `speed_radps` drawing at most
/// `electrical_w`, N·m (≥ 0; 0 above ω_max or without power). With
/// `covered` — `electrical_w` at least [`Motor::full_load_electrical_bound_w`]
/// — the envelope alone, without evaluating the machine's losses: the
/// power then never binds, and the result is the same.
#[inline]
pub fn full_load_torque_nm(
    motor: &impl Motor,
    speed_radps: f64,
    electrical_w: f64,
    covered: bool,
) -> f64 {
    if speed_radps > motor.max_speed_radps() || electrical_w <= 0.0 {
        return 0.0;
    }
    if covered {
        return motor.max_torque_nm(speed_radps).max(0.0);
    }
    let line = motor.at_speed(speed_radps);
    // At standstill any positive power allows the full envelope torque.
    let torque_nm = if speed_radps > 0.0 {
        line.max_torque_nm()
            .min(line.torque_for_power_nm(electrical_w))
    } else {
        line.max_torque_nm()
    };
    torque_nm.max(0.0)
}

/// Whether `electrical_w` covers `motor`'s whole motoring envelope (with a
/// margin of 10⁻⁹ for rounding): see [`full_load_torque_nm`].
pub fn covers_envelope(motor: &impl Motor, electrical_w: f64) -> bool {
    motor.full_load_electrical_bound_w() * (1.0 + 1e-9) <= electrical_w
}

/// A machine at one shaft speed.
pub trait MotorAtSpeed: Copy {
    /// Shaft speed, rad/s.
    fn speed_radps(&self) -> f64;

    /// Torque envelope magnitude at this speed, N·m.
    fn max_torque_nm(&self) -> f64;

    /// Electrical power at shaft torque `torque_nm`, W (< 0 charging).
    fn electrical_power_w(&self, torque_nm: f64) -> f64;

    /// The shaft torque whose electrical power is `power_w`, N·m (the
    /// inverse of [`MotorAtSpeed::electrical_power_w`], monotone in power);
    /// not clamped to the envelope.
    fn torque_for_power_nm(&self, power_w: f64) -> f64;

    /// The affine branches of P_el in T when the model has them.
    fn lines(&self) -> Option<MotorLines> {
        None
    }
}

/// Electrical power affine in torque on each branch at one speed:
/// P_el = (T + T_loss)·ω/e motoring (T ≥ 0), (e·T + T_loss)·ω generating.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotorLines {
    /// Internal efficiency e.
    pub e: f64,
    /// Loss torque T_loss, N·m.
    pub loss_torque_nm: f64,
}

/// A Willans machine at one speed (docs/model.md §12).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotorSpeedLine {
    /// Shaft speed, rad/s.
    pub speed_radps: f64,
    /// Torque envelope magnitude, N·m.
    pub max_torque_nm: f64,
    /// Loss torque T_loss = 2V_r·p_loss, N·m.
    pub loss_torque_nm: f64,
    /// Internal efficiency e.
    pub e: f64,
    /// Motoring electrical power per N·m, ω/e, W/(N·m).
    motoring_w_per_nm: f64,
    /// 1/e.
    inverse_e: f64,
    /// 1/ω, s/rad (+∞ at standstill).
    inverse_speed_s: f64,
}

impl MotorSpeedLine {
    /// The machine at `speed_radps` with torque envelope `max_torque_nm`
    /// (N·m), loss torque `loss_torque_nm` (N·m) and internal efficiency
    /// `e`; the divisions its power and torque conversions need are made
    /// here, once per speed.
    #[inline(always)]
    pub fn new(speed_radps: f64, max_torque_nm: f64, loss_torque_nm: f64, e: f64) -> Self {
        MotorSpeedLine {
            speed_radps,
            max_torque_nm,
            loss_torque_nm,
            e,
            motoring_w_per_nm: speed_radps / e,
            inverse_e: 1.0 / e,
            inverse_speed_s: 1.0 / speed_radps,
        }
    }
}

impl MotorAtSpeed for MotorSpeedLine {
    #[inline]
    fn speed_radps(&self) -> f64 {
        self.speed_radps
    }

    #[inline]
    fn max_torque_nm(&self) -> f64 {
        self.max_torque_nm
    }

    #[inline]
    fn electrical_power_w(&self, torque_nm: f64) -> f64 {
        if torque_nm >= 0.0 {
            (torque_nm + self.loss_torque_nm) * self.motoring_w_per_nm
        } else {
            (self.e * torque_nm + self.loss_torque_nm) * self.speed_radps
        }
    }

    /// The motoring branch down to T = 0, the generating branch below;
    /// powers in the gap at the kink map to T = 0.
    #[inline]
    fn torque_for_power_nm(&self, power_w: f64) -> f64 {
        if self.speed_radps <= 0.0 {
            return 0.0;
        }
        let per_speed = power_w * self.inverse_speed_s;
        let motoring = per_speed * self.e - self.loss_torque_nm;
        if motoring >= 0.0 {
            return motoring;
        }
        ((per_speed - self.loss_torque_nm) * self.inverse_e).min(0.0)
    }

    #[inline]
    fn lines(&self) -> Option<MotorLines> {
        Some(MotorLines {
            e: self.e,
            loss_torque_nm: self.loss_torque_nm,
        })
    }
}

/// Speeds of the [`Motor::peak_efficiency`] grid.
pub const PEAK_EFFICIENCY_SPEEDS: usize = 400;
/// Torques per speed of the [`Motor::peak_efficiency`] grid.
pub const PEAK_EFFICIENCY_TORQUES: usize = 100;

/// An operating point and its efficiency.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[non_exhaustive]
pub struct EfficiencyPoint {
    /// Efficiency, fraction.
    pub efficiency: f64,
    /// Shaft speed, rad/s.
    pub speed_radps: f64,
    /// Shaft torque, N·m.
    pub torque_nm: f64,
}

/// The machine models a vehicle file can name (`[motor] model`).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum MotorModel {
    /// The Willans model (docs/model.md §12), the default.
    Willans(WillansMotor),
    /// A measured map (`model = "map"`).
    Map(MapMotor),
}

/// A [`MotorModel`] at one shaft speed: its speed and torque envelope as
/// plain fields (no dispatch for the queries every solver makes most), and
/// how it prices electricity — a Willans machine's affine branches, or its
/// map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotorPoint<'a> {
    speed_radps: f64,
    max_torque_nm: f64,
    power: PointPower<'a>,
}

/// How a [`MotorPoint`] prices electricity.
#[derive(Debug, Clone, Copy, PartialEq)]
enum PointPower<'a> {
    /// Affine in torque on each branch (Willans).
    Lines(MotorLines),
    /// From a map.
    Map(&'a MapMotor),
}

impl MotorPoint<'_> {
    /// The Willans speed line of branches `lines` at this point.
    #[inline(always)]
    fn speed_line(&self, lines: MotorLines) -> MotorSpeedLine {
        MotorSpeedLine::new(
            self.speed_radps,
            self.max_torque_nm,
            lines.loss_torque_nm,
            lines.e,
        )
    }
}

impl From<MotorSpeedLine> for MotorPoint<'_> {
    #[inline(always)]
    fn from(line: MotorSpeedLine) -> Self {
        MotorPoint {
            speed_radps: line.speed_radps,
            max_torque_nm: line.max_torque_nm,
            power: PointPower::Lines(MotorLines {
                e: line.e,
                loss_torque_nm: line.loss_torque_nm,
            }),
        }
    }
}

impl<'a> From<MapMotorPoint<'a>> for MotorPoint<'a> {
    #[inline(always)]
    fn from(point: MapMotorPoint<'a>) -> Self {
        MotorPoint {
            speed_radps: point.speed_radps(),
            max_torque_nm: point.max_torque_nm(),
            power: PointPower::Map(point.motor()),
        }
    }
}

impl MotorAtSpeed for MotorPoint<'_> {
    #[inline(always)]
    fn speed_radps(&self) -> f64 {
        self.speed_radps
    }

    #[inline(always)]
    fn max_torque_nm(&self) -> f64 {
        self.max_torque_nm
    }

    #[inline(always)]
    fn electrical_power_w(&self, torque_nm: f64) -> f64 {
        match self.power {
            PointPower::Lines(lines) => self.speed_line(lines).electrical_power_w(torque_nm),
            PointPower::Map(motor) => motor.electrical_power_at(self.speed_radps, torque_nm),
        }
    }

    #[inline(always)]
    fn torque_for_power_nm(&self, power_w: f64) -> f64 {
        match self.power {
            PointPower::Lines(lines) => self.speed_line(lines).torque_for_power_nm(power_w),
            PointPower::Map(motor) => motor.torque_for_power_at(self.speed_radps, power_w),
        }
    }

    #[inline(always)]
    fn lines(&self) -> Option<MotorLines> {
        match self.power {
            PointPower::Lines(lines) => Some(lines),
            PointPower::Map(_) => None,
        }
    }
}

impl Motor for MotorModel {
    type AtSpeed<'a> = MotorPoint<'a>;

    #[inline(always)]
    fn at_speed(&self, speed_radps: f64) -> MotorPoint<'_> {
        match self {
            MotorModel::Willans(m) => m.at_speed(speed_radps).into(),
            MotorModel::Map(m) => m.at_speed(speed_radps).into(),
        }
    }

    #[inline]
    fn max_torque_nm(&self, speed_radps: f64) -> f64 {
        each_model!(MotorModel, self, m => m.max_torque_nm(speed_radps))
    }

    fn max_speed_radps(&self) -> f64 {
        each_model!(MotorModel, self, m => m.max_speed_radps())
    }

    fn peak_torque_nm(&self) -> f64 {
        each_model!(MotorModel, self, m => m.peak_torque_nm())
    }

    fn peak_power_w(&self) -> f64 {
        each_model!(MotorModel, self, m => m.peak_power_w())
    }

    fn mass_kg(&self) -> f64 {
        each_model!(MotorModel, self, m => m.mass_kg())
    }

    fn full_load_electrical_bound_w(&self) -> f64 {
        each_model!(MotorModel, self, m => m.full_load_electrical_bound_w())
    }

    fn visit<V: MotorVisitor>(&self, visitor: V) -> V::Output {
        each_model!(MotorModel, self, m => visitor.visit(m))
    }
}
