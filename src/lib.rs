//! # pevsize — powertrain sizing by quasi-static drive-cycle simulation
//!
//! pevsize evaluates vehicles — a glider with a conventional, battery-electric
//! or plug-in hybrid powertrain — over standard drive cycles, and sweeps
//! design grids into Pareto fronts. The physics contract is MODEL.md (cited by
//! section in each module): drive cycles (§1, [`cycle`]), the two
//! discretisation schemes (§2, [`kinematics`]), road load (§3,
//! [`components::road_load`]) and the "at the wheels" analysis (§4,
//! [`sim::wheels`]).
//!
//! Everything inside is SI; names carry their unit where it is not obvious.
//!
//! ```
//! use pevsize::{Scheme, Vehicle};
//!
//! let glider = Vehicle::ecocar_glider().with_scheme(Scheme::Backward);
//! let report = glider.wheels_report().unwrap();
//! let (name, udds505) = &report.cycles[0];
//! assert_eq!(name, "udds505");
//! assert!((udds505.propulsion_wh_per_km - 122.72704).abs() < 1e-3);
//! ```
#![warn(missing_docs)]

pub mod components;
pub mod config;
pub mod cycle;
pub mod error;
pub mod kinematics;
pub mod metrics;
pub mod powertrain;
pub mod report;
pub mod sim;
pub mod sweep;
pub mod table;
pub mod units;
pub mod vehicle;

pub use cycle::{DriveCycle, StandardCycle, FOUR_CYCLE};
pub use error::{Error, Result};
pub use kinematics::{Kinematics, Scheme, Step, StepKind};
pub use vehicle::Vehicle;
