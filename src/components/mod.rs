//! Physical components, one concept per file, each behind a small trait so a
//! family can have several models.

pub mod road_load;

pub use road_load::{CycleForces, ForceTerms, Glider, RoadLoad};
