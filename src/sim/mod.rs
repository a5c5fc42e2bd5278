//! Simulation: free functions over a [`crate::Vehicle`] and its
//! [`crate::powertrain::Powertrain`] — the glider's "at the wheels"
//! analysis, whole-vehicle evaluation over a procedure, the hybrid CD/CS
//! procedure and its SOC balancing, the BEV range test, phase results and label figures,
//! wide-open-throttle performance, per-step traces and machine maps.

pub mod balance;
pub mod depletion;
pub mod evaluate;
pub mod hybrid;
pub mod label;
pub mod map;
pub mod performance;
pub mod phases;
pub mod range;
pub mod trace;
pub mod wheels;

pub use crate::procedure::PreparedCycle;
