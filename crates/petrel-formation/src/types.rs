//! The controller's public data: what it is told of each agent and the leader, what it
//! commands, how an agent is specified, and its errors.

use crate::stages::SafetyReport;
use petrel_altitude::AltitudeState;
use petrel_core::{Mat2, Vec2};

/// Which kind of vehicle an agent is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AgentKind {
    /// A quadrotor: x-y through (11) with G = I/m, altitude through its own law.
    Uav,
    /// A surface vessel: x-y of the hand point, avoids other USVs.
    Usv,
}

/// What the controller needs to know about one agent at a sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AgentMeasurement {
    /// x₁: controlled point in the x-y plane (m).
    pub position: Vec2,
    /// x₂ (m/s).
    pub velocity: Vec2,
    /// Heading ψ (rad); used by collision avoidance.
    pub heading: f64,
    /// Yaw rate ψ̇ (rad/s, a USV's gyro; 0 for a UAV); used by the safety filter.
    pub yaw_rate: f64,
    /// G of (11) at this state.
    pub input_matrix: Mat2,
    /// Altitude and vertical speed (UAVs only).
    pub altitude: Option<AltitudeState>,
}

/// The leader's state at a sample: x_l1, x_l2 of (12).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LeaderState {
    /// Position (m).
    pub position: Vec2,
    /// Velocity (m/s).
    pub velocity: Vec2,
}

/// The controller's output for one agent, with the terms that made it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AgentCommand {
    /// The x-y input u_xi of (11): [τ_u (N), τ_r (N·m)] for a USV, [u_ax, u_ay] (N) for a UAV.
    pub input: Vec2,
    /// Vertical force u_az (N) for a UAV, 0 for a USV.
    pub vertical: f64,
    /// Consensus position error e1 of (22) (m).
    pub e1: Vec2,
    /// Consensus velocity error e2 of (23) (m/s).
    pub e2: Vec2,
    /// The observer's F̂ used (m/s²).
    pub lumped_estimate: Vec2,
    /// Collision-avoidance acceleration a_ca (m/s²).
    pub avoidance: Vec2,
    /// The nominal law's G·u (m/s²), before the safety filter; `input` = G⁻¹ times the
    /// filtered G·u.
    pub nominal: Vec2,
    /// What the safety filter did.
    pub safety: SafetyReport,
}

/// Teams of at most this many agents always test every pair: cheaper than a grid.
pub const SMALL_TEAM: usize = 16;

/// How a USV's avoidance neighbours are found.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum NeighbourSearch {
    /// Test every other USV: O(N) per agent, O(N²) per step. Fine for small teams.
    AllPairs,
    /// A uniform grid with cells of the avoidance law's detection radius: O(1) per agent on
    /// average (teams of up to [`SMALL_TEAM`] agents test all pairs, which is cheaper). The
    /// neighbours are visited in index order either way, so both give bit-identical forces.
    #[default]
    Grid,
}

/// One agent's laws and formation parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct AgentSpec<O, H> {
    /// UAV or USV.
    pub kind: AgentKind,
    /// Formation gain k_i of (24) (1/s²).
    pub gain: f64,
    /// Formation offset δ_i from the leader (m).
    pub offset: Vec2,
    /// The agent's observer.
    pub observer: O,
    /// The altitude law (UAVs; ignored for USVs).
    pub altitude: Option<H>,
    /// Largest |u_k| per x-y input component, for the safety filter's [`InputSet`](crate::InputSet)
    /// ([τ_u (N), τ_r (N·m)] for a USV, the horizontal force per axis (N) for a UAV);
    /// infinite when unlimited.
    pub input_bound: Vec2,
}

/// Errors of the formation controller.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FormationError {
    /// The number of agents does not match the graph.
    #[error("the graph has {graph} agents but {given} were given")]
    AgentCount {
        /// Nodes of the graph.
        graph: usize,
        /// Agents given.
        given: usize,
    },
    /// A switch to a graph the controller was not given ([`FormationController::with_graphs`](crate::FormationController::with_graphs)).
    #[error("no graph {graph}: the controller has {graphs}")]
    NoGraph {
        /// The graph asked for.
        graph: usize,
        /// How many it has.
        graphs: usize,
    },
    /// A gain that is not positive and finite.
    #[error("agent {agent}: formation gain k must be positive and finite, got {value}")]
    Gain {
        /// The agent.
        agent: usize,
        /// The gain.
        value: f64,
    },
    /// An offset that is not finite.
    #[error("agent {agent}: formation offset must be finite, got ({x}, {y})")]
    Offset {
        /// The agent.
        agent: usize,
        /// x (m).
        x: f64,
        /// y (m).
        y: f64,
    },
    /// A UAV without an altitude law.
    #[error("agent {agent} is a UAV but has no altitude controller")]
    MissingAltitude {
        /// The agent.
        agent: usize,
    },
    /// G is singular at the current state.
    #[error("agent {agent}: input matrix G is singular (det = {det})")]
    SingularInput {
        /// The agent.
        agent: usize,
        /// det G.
        det: f64,
    },
}
