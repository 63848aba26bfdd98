//! The simulation harness of Petrel: scenario files, the runner, the recorder and the metrics.
//!
//! * [`scenario`]: TOML scenario files (agents, graph, offsets, leader, disturbances, rates,
//!   laws and their parameters), parsed with unknown fields refused and validated field by
//!   field ([`Scenario`]).
//! * [`Simulation`]: zero-order-hold control at the control rate, RK4 plants (the 3-DOF hull
//!   for USVs; the reduced UAV model by default, the full model with its inner loop
//!   selectable), stopping with [`SimError`] on divergence. Generic over the controller's
//!   laws and stages ([`Simulation::map_controller`]).
//! * [`StepObserver`]: sees every control sample ([`StepContext`]); [`Recording`] is one.
//! * [`offsets`]: formation offsets that move ([`offsets::OffsetPath`]): at a velocity, or
//!   through scheduled knots.
//! * [`switching`]: the communication graph switched at given times or by a Markov chain.
//! * [`traffic`]: traffic ships, kinematic and non-cooperative ([`traffic::TrafficSpec`]).
//! * [`actuators`]: the plant side of a step, each vehicle's actuator [`actuators::Limits`].
//! * [`Recording`]: per-agent samples, pairwise distances and encounter events, written as CSV.
//! * `foxglove` (feature `mcap`): a run as an MCAP file that Foxglove opens, a step
//!   observer.
//! * [`Summary`]: minimum distances, collisions, tracking, observer, effort and altitude
//!   metrics, written as JSON.
//!
//! ```
//! use petrel_sim::{Scenario, Simulation, Summary, record::Detail};
//! // One second is enough for an example.
//! let scenario = Scenario::paper().with_duration(1.0).unwrap();
//! let rec = Simulation::new(&scenario).record(Detail::Full).unwrap();
//! assert_eq!(rec.len(), 100);
//! let summary = Summary::of(&rec, "paper", "improved", 1.0);
//! assert!(summary.min_distance_m.unwrap() > 0.0);
//! ```
//!
//! More: `cargo run --release -p petrel-sim --example paper_study`, and your own laws in
//! `cargo run --release -p petrel-sim --example custom_laws`.

pub mod actuators;
pub mod body;
#[cfg(feature = "mcap")]
pub mod foxglove;
pub mod generate;
pub mod laws;
pub mod leader;
pub mod links;
pub mod locate;
pub mod metrics;
pub mod observe;
pub mod obstacles;
pub mod offsets;
pub mod record;
pub mod runner;
pub mod sample;
pub mod scenario;
pub mod sweep;
pub mod switching;
pub mod traffic;

pub use metrics::{SafetySummary, Summary};
pub use observe::{StepContext, StepObserver};
pub use record::Recording;
pub use runner::{SimError, Simulation};
pub use scenario::{Scenario, ScenarioError};
