//! # pevsize — powertrain sizing by quasi-static drive-cycle simulation
//!
//! pevsize evaluates vehicles — a glider with a conventional, battery-electric
//! or plug-in hybrid powertrain — over standard drive cycles, and sweeps
//! design grids into Pareto fronts. The physics contract is MODEL.md (cited by
//! section in each module).
//!
//! Layers, each using only the ones before it:
//!
//! * [`cycle`], [`kinematics`], [`table`], [`units`], [`fit`]: data and
//!   numerics (least-squares fits of model coefficients to measured data);
//! * [`components`]: road load, engines, motors, batteries, transmissions,
//!   fuel — each a trait with its models;
//! * [`powertrain`]: the [`powertrain::Powertrain`] trait, the architectures,
//!   their energy management, the one cycle runner;
//! * [`vehicle`], [`procedure`], [`requirement`]: a whole vehicle, its test
//!   procedure (presets: EcoCAR, EPA combined, WLTP, NEDC) and its
//!   requirements;
//! * [`sim`]: free functions over a vehicle — evaluation, the hybrid
//!   procedure, range, phase results and label figures, performance,
//!   traces, maps, the "at the wheels" table;
//! * [`metrics`]: the named metrics and the requirement checks;
//! * [`config`]: vehicle files, their schema and the typed parameters;
//! * [`sweep`]: design problems and the grid solver, Pareto fronts, shards.
//!
//! Everything inside is SI; names carry their unit where it is not obvious.
//!
//! ```
//! use pevsize::{Scheme, Vehicle};
//!
//! let glider = Vehicle::ecocar_glider().with_scheme(Scheme::Backward);
//! let report = pevsize::sim::wheels::wheels_report(&glider).unwrap();
//! let (name, udds505) = &report.cycles[0];
//! assert_eq!(name, "udds505");
//! assert!((udds505.propulsion_wh_per_km - 122.72704).abs() < 1e-3);
//! ```
#![warn(missing_docs)]

pub mod components;
pub mod config;
pub mod cycle;
pub mod error;
pub mod fit;
pub mod kinematics;
pub mod metrics;
pub mod powertrain;
pub mod procedure;
pub mod report;
pub mod requirement;
pub mod sim;
pub mod sweep;
pub mod table;
pub mod units;
pub mod vehicle;

pub use cycle::{DriveCycle, StandardCycle, FOUR_CYCLE};
pub use error::{Error, Result};
pub use kinematics::{Kinematics, Scheme, Step, StepKind};
pub use metrics::{evaluate, evaluate_on};
pub use vehicle::Vehicle;
