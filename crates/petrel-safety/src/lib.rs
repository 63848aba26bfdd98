//! A safety filter that keeps vessels apart within their actuators' limits.
//!
//! The hand point of every vessel obeys ẍ = F + G(ψ)u (11). With G invertible this is a fully
//! actuated double integrator, and with |u_k| ≤ ū_k the accelerations it can command form a
//! parallelogram. For each pair within range the filter keeps a braking-distance barrier h ≥ 0
//! ([`barrier`]: "braking at α stops the pair short of the safe distance") by the condition
//! ḣ ≥ −γh: a vessel that gives way (the other ahead or to starboard) takes the pair on its own
//! braking, one that stands on keeps its share of the pair's joint barrier, in proportion to
//! braking capacity. Each vessel solves
//!
//! ```text
//! minimise ‖G·u − (G·u)_nominal‖²  subject to  one half-plane per neighbour, |u_k| ≤ ū_k
//! ```
//!
//! exactly with [`qp::closest_point`]; where a constraint acts the nominal is first shifted to
//! starboard, so a choice between sides falls the way COLREGs Rules 8, 14 and 15 turn. If the
//! constraints cannot all be met the filter gives up its speed cap, then loosens the barriers
//! as little as it can and brakes within that, and says so in its report. The derivation, the assumptions under which no collision is guaranteed,
//! and every default are in `docs/safety.md`.
//!
//! ```
//! use petrel_core::{Mat2, Vec2};
//! use petrel_formation::{AgentMeasurement, InputSet, NeighbourView, SafetyFilter, SafetyInput};
//! use petrel_safety::{CbfFilter, CbfParams};
//!
//! // Two vessels 3 m apart closing head-on at 1.2 m/s.
//! let g = Mat2::new(1.0 / 25.8, 0.0, 0.0, 0.5 / 2.76);
//! let own = AgentMeasurement {
//!     position: Vec2::zeros(),
//!     velocity: Vec2::new(0.6, 0.0),
//!     heading: 0.0,
//!     yaw_rate: 0.0,
//!     input_matrix: g,
//!     altitude: None,
//! };
//! let other = NeighbourView {
//!     agent: 1,
//!     position: Vec2::new(3.0, 0.0),
//!     velocity: Vec2::new(-0.6, 0.0),
//!     heading: std::f64::consts::PI,
//!     age: 0.0,
//!     extrapolated: false,
//! };
//! let filter = CbfFilter::new(CbfParams::default(), vec![0.5, 0.5]).unwrap();
//! let mut scratch = filter.scratch(); // working memory, one per thread
//! let (command, report) = filter.filter(&SafetyInput {
//!     agent: 0,
//!     own: &own,
//!     lumped_estimate: Vec2::zeros(),
//!     nominal: Vec2::new(0.5, 0.0), // the nominal law wants to speed up
//!     inputs: InputSet { input_matrix: g, bound: Vec2::new(30.0, 10.0) },
//!     neighbours: &[other],
//!     obstacles: &[],
//!     first_obstacle: 0,
//!     dt: 0.01,
//! }, &mut scratch);
//! assert!(report.active && command.x < 0.0); // it brakes instead
//! assert!(command.y < 0.0); // and turns to starboard (−y when heading +x)
//! ```
//!
//! More: `cargo run -p petrel-safety --example swap`.

pub mod barrier;
mod filter;
mod inputs;
pub mod qp;

pub use barrier::PairBarrier;
pub use filter::{CbfFilter, CbfParams, CbfScratch, SafetyError};
pub use inputs::inscribed_radius;
pub use qp::{HalfPlane, Infeasible, closest_point, least_violation};
