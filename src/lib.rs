//! # pevsize — powertrain sizing by quasi-static drive-cycle simulation
//!
//! pevsize evaluates vehicles — a glider with a conventional, battery-electric
//! or plug-in hybrid powertrain — over standard drive cycles, and sweeps
//! design grids into Pareto fronts. The physics is docs/model.md in the
//! repository (cited by section in each module); the keys of a vehicle file
//! are listed in docs/vehicle-file.md.
//!
//! ## Using pevsize as a library
//!
//! Depend on the crate without the command line (the `cli` feature, on by
//! default, adds clap, the tables, plots and progress bars):
//!
//! ```toml
//! [dependencies]
//! pevsize = { path = "../pevsize", default-features = false }
//! ```
//!
//! Load a vehicle file, evaluate it — performance, every cycle of its test
//! procedure, the weighted figures and the requirement checks, exactly what
//! `pevsize simulate` prints — and read the numbers:
//!
//! ```
//! use pevsize::metrics::{self, Capabilities};
//! use pevsize::Vehicle;
//!
//! let vehicle = Vehicle::from_file("vehicles/hrv.toml".as_ref())?;
//! assert_eq!(vehicle.name, "HR-V R18A 6MT");
//! let mass = &vehicle.mass; // kg, derived from the components
//! assert_eq!(mass.engine, Some(101.0));
//! assert!((mass.test - (1500.0 + 101.0 + 66.3 + 37.85 * 0.746)).abs() < 1e-9);
//!
//! let report = pevsize::evaluate(&vehicle)?;
//!
//! // Typed fields: weighted over the EcoCAR 4-cycle, per cycle, performance.
//! let weighted = report.weighted.as_ref().expect("the 4-cycle carries weights");
//! let fuel = weighted.fuel.as_ref().expect("a car with an engine burns fuel");
//! assert!(weighted.energy_wh_per_km > 370.0); // a conventional car misses the target
//! let (first, udds505) = &report.cycles[0];
//! assert_eq!(first, "udds505");
//! assert!(udds505.distance_km > 5.77 && udds505.distance_km < 5.78);
//! let zero_to_sixty_s = report.performance.accel_0_60_mph_s.expect("it reaches 60 mph");
//! assert!(zero_to_sixty_s < 11.0);
//!
//! // Any metric by the name a sweep's CSV column has.
//! let caps = Capabilities::of(vehicle.powertrain.as_ref().expect("it has a powertrain"));
//! let mpg = metrics::resolve("mpg", caps, &vehicle.procedure).expect("a fuel metric");
//! assert_eq!(mpg.value(&report), Some(fuel.mpg));
//!
//! // The requirement checks, in the file's order.
//! let checks = report.requirements.as_ref().expect("checked on the weighted figures");
//! let failed: Vec<&str> = checks
//!     .iter()
//!     .filter(|(_, check)| !check.pass)
//!     .map(|(name, _)| name.as_str())
//!     .collect();
//! assert_eq!(failed, ["energy_wh_per_km", "ghg_g_per_km"]);
//! # Ok::<(), pevsize::Error>(())
//! ```
//!
//! The `examples/` folder of the repository has three complete programs
//! (`cargo run --release --example NAME`; `cargo test` runs them all):
//!
//! * `change_a_field` — load a file as a TOML table ([`config::load_table`]),
//!   merge a change over it ([`config::merge_into`]), build
//!   ([`config::vehicle_from_table`]), simulate both and compare;
//! * `build_in_code` — a car from values: an engine
//!   ([`components::engine::WillansEngine`]), a gearbox, a powertrain
//!   ([`powertrain::Conventional::new`] derives the clutch launch speed) and
//!   [`Vehicle::builder`] (derives the masses), checked against the same car
//!   loaded from its file;
//! * `small_sweep` — a sweep from a table ([`sweep::Sweep::from_table`])
//!   run on the grid solver, its Pareto front read design by design.
//!
//! The API takes TOML as [`toml::Table`]: the crate re-exports the [`toml`]
//! it uses, so `pevsize::toml::Table` needs no dependency of your own.
//! Errors are [`Error`] values naming the file and the dotted key; the
//! library never prints.
//!
//! ## Layers
//!
//! Each layer uses only the ones before it:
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
//! The glider alone gives the energy at the wheels:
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

/// The TOML crate the API takes tables of ([`config::load_table`],
/// [`config::merge_into`], [`sweep::Sweep::from_table`]).
pub use toml;
