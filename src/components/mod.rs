//! Physical components, one concept per file, each behind a small trait so a
//! family can have several models: road load ([`RoadLoad`], the glider),
//! engines, electric machines, batteries, transmissions, and the fuel.
//! Constructors take values; reading files is the loader's job (`config`).

/// Applies `$f` to the value inside one of the model enums, whose variants
/// are `Willans` and `Map` (engines, motors and their at-speed points).
macro_rules! each_model {
    ($enum:ident, $value:expr, $m:ident => $f:expr) => {
        match $value {
            $enum::Willans($m) => $f,
            $enum::Map($m) => $f,
        }
    };
}

pub mod battery;
pub mod engine;
pub mod fuel;
pub mod motor;
pub mod polynomial;
pub mod road_load;
pub mod transmission;

pub use road_load::{CycleForces, ForceTerms, Glider, RoadLoad};

use engine::Engine;
use motor::Motor;

/// A machine whose efficiency can be mapped (driving quadrant): what an
/// efficiency map (`pevsize map`) needs, for any engine or motor model.
pub trait Mappable {
    /// Speed range of the map, rad/s.
    fn map_speed_range_radps(&self) -> (f64, f64);

    /// Speeds the grid must contain (peaks), rad/s.
    fn key_speeds_radps(&self) -> Vec<f64>;

    /// Full-load torque, N·m.
    fn map_max_torque_nm(&self, speed_radps: f64) -> f64;

    /// Input power (fuel or electrical) at (ω, T), W.
    fn map_input_power_w(&self, speed_radps: f64, torque_nm: f64) -> f64;
}

/// An engine seen as a [`Mappable`] machine.
pub struct EngineMap<'a, E>(pub &'a E);

impl<E: Engine> Mappable for EngineMap<'_, E> {
    fn map_speed_range_radps(&self) -> (f64, f64) {
        (self.0.idle_speed_radps(), self.0.max_speed_radps())
    }

    fn key_speeds_radps(&self) -> Vec<f64> {
        let p = self.0.peaks();
        vec![
            p.torque_speed_radps,
            p.power_speed_radps,
            p.efficiency_speed_radps,
        ]
    }

    fn map_max_torque_nm(&self, speed_radps: f64) -> f64 {
        self.0.max_torque_nm(speed_radps)
    }

    fn map_input_power_w(&self, speed_radps: f64, torque_nm: f64) -> f64 {
        self.0.fuel_power_w(speed_radps, torque_nm)
    }
}

/// An electric machine seen as a [`Mappable`] machine.
pub struct MotorMap<'a, M>(pub &'a M);

impl<M: Motor> Mappable for MotorMap<'_, M> {
    /// From 1 % of ω_max (the model's efficiency is 0/0 at standstill) to ω_max.
    fn map_speed_range_radps(&self) -> (f64, f64) {
        (0.01 * self.0.max_speed_radps(), self.0.max_speed_radps())
    }

    fn key_speeds_radps(&self) -> Vec<f64> {
        vec![
            self.0.base_speed_radps(),
            self.0.peak_efficiency().speed_radps,
        ]
    }

    fn map_max_torque_nm(&self, speed_radps: f64) -> f64 {
        self.0.max_torque_nm(speed_radps)
    }

    fn map_input_power_w(&self, speed_radps: f64, torque_nm: f64) -> f64 {
        self.0.electrical_power_w(speed_radps, torque_nm)
    }
}
