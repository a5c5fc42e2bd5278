//! Physical components, one concept per file, each behind a small trait so a
//! family can have several models.

pub mod battery;
pub mod engine;
pub mod motor;
pub mod polynomial;
pub mod road_load;
pub mod transmission;

pub use road_load::{CycleForces, ForceTerms, Glider, RoadLoad};
