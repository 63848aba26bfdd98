//! The distributed formation controller of Section 3.1, eqs. (24)–(26), for any number of
//! UAVs and USVs on any valid communication graph.
//!
//! ```
//! use petrel_formation::petrel_altitude::{AltitudeReference, PdAltitude};
//! use petrel_formation::petrel_apf::NoAvoidance;
//! use petrel_formation::petrel_consensus::CommGraph;
//! use petrel_formation::petrel_observer::NoObserver;
//! use petrel_formation::*;
//! use petrel_core::{Mat2, Vec2};
//! // Five double integrators (G = I) on the paper's graph, every one 1 m east of its slot.
//! let offsets: Vec<Vec2> = (0..5).map(|i| Vec2::new(0.0, 2.0 * i as f64)).collect();
//! let specs = offsets.iter().map(|&offset| AgentSpec::<_, PdAltitude> {
//!     kind: AgentKind::Usv, gain: 2.0, offset, observer: NoObserver::new(0.01),
//!     altitude: None, input_bound: Vec2::repeat(f64::INFINITY),
//! }).collect();
//! let mut c = FormationController::new(CommGraph::paper_section4(), specs, NoAvoidance).unwrap();
//! let m: Vec<AgentMeasurement> = offsets.iter().map(|o| AgentMeasurement {
//!     position: o + Vec2::new(1.0, 0.0), velocity: Vec2::zeros(), heading: 0.0,
//!     yaw_rate: 0.0, input_matrix: Mat2::identity(), altitude: None,
//! }).collect();
//! let leader = LeaderState { position: Vec2::zeros(), velocity: Vec2::zeros() };
//! let altitude = AltitudeReference { c_p: 0.0, c_v: 0.0, c_v_dot: 0.0 };
//! let mut out = vec![AgentCommand::default(); 5];
//! c.step(0.0, &m, &leader, &altitude, 0.01, &mut out).unwrap();
//! // Only USV4 hears the leader: it alone is pulled back west (−k·b·1 m); the others agree.
//! assert!((out[4].input.x + 2.0).abs() < 1e-12);
//! assert!(out[..4].iter().all(|c| c.input.norm() < 1e-12));
//! ```
//!
//! More: `cargo run -p petrel-formation --example formation_step`, and a custom avoidance
//! law and safety filter in `cargo run -p petrel-sim --example custom_laws`.
//!
//! For agent i of the unified model (11) with input matrix G_i:
//!
//! ```text
//! u_i = G_i⁻¹ (−F̂_i − k_i (e1_i + e2_i) + a_ca_i)
//! ```
//!
//! with e1, e2 the consensus errors (22)–(23), F̂ from the agent's [`DisturbanceObserver`](petrel_observer::DisturbanceObserver) and
//! a_ca the [`CollisionAvoidance`](petrel_apf::CollisionAvoidance) acceleration (USVs only; the UAV flies above). The paper's
//! scalar 1/ϑ_i needs G symmetric (Assumption 4), which a USV's G(ψ) is not; G⁻¹ is the
//! general form, and for the UAV G⁻¹ = m_a I is exactly the paper's 1/ϑ. UAVs also get the
//! vertical force of their [`AltitudeController`](petrel_altitude::AltitudeController).
//!
//! The controller is generic over the three laws, so the paper's set (ESO, improved APF,
//! adaptive altitude), the baselines (no observer, classic APF, PD) and a user's own law are
//! all drop-in, and over the two [`stages`] around them: a [`NeighbourChannel`] (what each
//! agent knows of the others) and a [`SafetyFilter`] (which corrects an agent's nominal G·u
//! inside what its actuators deliver), both `()` by default. A control step allocates
//! nothing: every buffer is sized at construction.

mod controller;
mod types;

pub mod channel;
pub mod stages;

pub use channel::{ChannelError, ChannelParams, RadioChannel};
pub use controller::{FormationController, PARALLEL_FROM};
pub use stages::{
    ChannelStats, InputSet, NeighbourChannel, NeighbourView, SafetyFilter, SafetyInput,
    SafetyReport,
};
pub use types::{
    AgentCommand, AgentKind, AgentMeasurement, AgentSpec, FormationError, LeaderState,
    NeighbourSearch, SMALL_TEAM,
};

pub use petrel_altitude;
pub use petrel_apf;
pub use petrel_consensus;
pub use petrel_observer;
