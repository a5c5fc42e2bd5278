//! Powertrains: how a vehicle turns fuel and electricity into wheel work.
//! One file per architecture; the [`Powertrain`] enum dispatches statically.

pub mod control;
pub mod conventional;
pub mod electric;
pub mod parallel;

pub use conventional::{
    Conventional, ConventionalControl, ConventionalTotals, EngineStep, TraceMisses,
};
pub use electric::{Electric, ElectricStep, ElectricTotals, ElectricalSettings, SocWindow};

/// The powertrain of a vehicle.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Powertrain {
    /// No powertrain: a glider for the "at the wheels" analysis.
    Glider,
    /// Engine, clutch and stepped gearbox.
    Conventional(Box<Conventional>),
    /// Motor, single reduction and battery.
    Electric(Box<Electric>),
    /// Engine, clutch, motor, stepped gearbox and battery (P2).
    Parallel(Box<parallel::Parallel>),
}
