//! Powertrains: how a vehicle turns fuel and electricity into wheel work.
//! One file per architecture; the [`Powertrain`] enum dispatches statically.

pub mod conventional;
pub mod electric;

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
}
