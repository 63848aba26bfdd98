//! The distributed formation controller of Section 3.1, eqs. (24)–(26), for any number of
//! UAVs and USVs on any valid communication graph.
//!
//! For agent i of the unified model (11) with input matrix G_i:
//!
//! ```text
//! u_i = G_i⁻¹ (−F̂_i − k_i (e1_i + e2_i) + a_ca_i)
//! ```
//!
//! with e1, e2 the consensus errors (22)–(23), F̂ from the agent's [`DisturbanceObserver`] and
//! a_ca the [`CollisionAvoidance`] acceleration (USVs only; the UAV flies above). The paper's
//! scalar 1/ϑ_i needs G symmetric (Assumption 4), which a USV's G(ψ) is not; G⁻¹ is the
//! general form, and for the UAV G⁻¹ = m_a I is exactly the paper's 1/ϑ. UAVs also get the
//! vertical force of their [`AltitudeController`].
//!
//! The controller is generic over the three laws, so the paper's set (ESO, improved APF,
//! adaptive altitude), the baselines (no observer, classic APF, PD) and a user's own law are
//! all drop-in. A control step allocates nothing: every buffer is sized at construction.

use petrel_altitude::{AltitudeController, AltitudeReference, AltitudeState};
use petrel_apf::{CollisionAvoidance, NeighbourGrid, VesselState};
use petrel_consensus::CommGraph;
use petrel_core::{Mat2, Vec2};
use petrel_observer::DisturbanceObserver;

pub use petrel_altitude;
pub use petrel_apf;
pub use petrel_consensus;
pub use petrel_observer;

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

/// The team controller: graph, per-agent laws, and the buffers of a step.
#[derive(Debug, Clone)]
pub struct FormationController<O, A, H> {
    graph: CommGraph,
    kinds: Vec<AgentKind>,
    gains: Vec<f64>,
    offsets: Vec<Vec2>,
    offset_rates: Vec<Vec2>,
    observers: Vec<O>,
    /// (agent, law) for the UAVs only: USVs carry no altitude state through the step.
    altitude: Vec<(usize, H)>,
    avoidance: A,
    // Step buffers, sized once.
    /// Formation-relative states (x_i − δ_i, v_i − δ̇_i), the inputs of (22)–(23).
    relative: Vec<(Vec2, Vec2)>,
    /// (agent, state) of every USV, in index order (all-pairs search).
    vessels: Vec<(usize, VesselState)>,
    /// (agent, state) of one vessel's neighbours as found, before sorting by agent.
    found: Vec<(usize, VesselState)>,
    neighbours: Vec<VesselState>,
    avoidance_acc: Vec<Vec2>,
    search: NeighbourSearch,
    grid: NeighbourGrid<(usize, VesselState)>,
}

impl<O: DisturbanceObserver, A: CollisionAvoidance, H: AltitudeController>
    FormationController<O, A, H>
{
    /// A controller for the agents `agents` (in graph order) on `graph` with avoidance law
    /// `avoidance` shared by the USVs.
    ///
    /// # Errors
    /// A count mismatch, a bad gain or offset, or a UAV without altitude law.
    pub fn new(
        graph: CommGraph,
        agents: Vec<AgentSpec<O, H>>,
        avoidance: A,
    ) -> Result<Self, FormationError> {
        let n = graph.len();
        if agents.len() != n {
            return Err(FormationError::AgentCount {
                graph: n,
                given: agents.len(),
            });
        }
        for (agent, a) in agents.iter().enumerate() {
            if !(a.gain.is_finite() && a.gain > 0.0) {
                return Err(FormationError::Gain {
                    agent,
                    value: a.gain,
                });
            }
            if !(a.offset.x.is_finite() && a.offset.y.is_finite()) {
                return Err(FormationError::Offset {
                    agent,
                    x: a.offset.x,
                    y: a.offset.y,
                });
            }
            if a.kind == AgentKind::Uav && a.altitude.is_none() {
                return Err(FormationError::MissingAltitude { agent });
            }
        }
        let kinds = agents.iter().map(|a| a.kind).collect();
        let gains = agents.iter().map(|a| a.gain).collect();
        let offsets = agents.iter().map(|a| a.offset).collect();
        let mut observers = Vec::with_capacity(n);
        let mut altitude = Vec::new();
        for (i, a) in agents.into_iter().enumerate() {
            observers.push(a.observer);
            if let (AgentKind::Uav, Some(law)) = (a.kind, a.altitude) {
                altitude.push((i, law));
            }
        }
        Ok(Self {
            graph,
            kinds,
            gains,
            offsets,
            offset_rates: vec![Vec2::zeros(); n],
            observers,
            altitude,
            relative: vec![(Vec2::zeros(), Vec2::zeros()); n],
            vessels: Vec::with_capacity(n),
            found: Vec::with_capacity(n),
            neighbours: Vec::with_capacity(n),
            avoidance_acc: Vec::with_capacity(n),
            search: NeighbourSearch::default(),
            grid: NeighbourGrid::new(avoidance.detection_radius()),
            avoidance,
        })
    }

    /// Chooses how avoidance neighbours are found (default [`NeighbourSearch::Grid`]).
    #[must_use]
    pub fn with_neighbour_search(mut self, search: NeighbourSearch) -> Self {
        self.search = search;
        self
    }

    /// The number of agents.
    pub fn len(&self) -> usize {
        self.kinds.len()
    }

    /// Never true: a graph has at least one agent.
    pub fn is_empty(&self) -> bool {
        self.kinds.is_empty()
    }

    /// The communication graph.
    pub fn graph(&self) -> &CommGraph {
        &self.graph
    }

    /// The formation offsets δ_i (m).
    pub fn offsets(&self) -> &[Vec2] {
        &self.offsets
    }

    /// The agents' kinds.
    pub fn kinds(&self) -> &[AgentKind] {
        &self.kinds
    }

    /// Agent `i`'s observer.
    pub fn observer(&self, i: usize) -> &O {
        &self.observers[i]
    }

    /// The avoidance law.
    pub fn avoidance(&self) -> &A {
        &self.avoidance
    }

    /// Replaces the offsets and their rates (time-varying formations).
    ///
    /// # Panics
    /// If a slice's length differs from the number of agents.
    pub fn set_offsets(&mut self, offsets: &[Vec2], rates: &[Vec2]) {
        self.offsets.copy_from_slice(offsets);
        self.offset_rates.copy_from_slice(rates);
    }

    /// Initialises every observer from the first measurements.
    pub fn initialise(&mut self, measurements: &[AgentMeasurement]) {
        for (o, m) in self.observers.iter_mut().zip(measurements) {
            o.reset(&m.position, &m.velocity);
        }
    }

    /// Computes every agent's command for this sample into `out` (the law (26)), without
    /// updating the observers: call [`Self::observe`] with the input actually applied.
    ///
    /// # Errors
    /// A singular input matrix.
    ///
    /// # Panics
    /// If `measurements` or `out` does not have one entry per agent, or a UAV's measurement has
    /// no altitude.
    pub fn compute(
        &mut self,
        measurements: &[AgentMeasurement],
        leader: &LeaderState,
        altitude_reference: &AltitudeReference,
        dt: f64,
        out: &mut [AgentCommand],
    ) -> Result<(), FormationError> {
        let n = self.len();
        assert!(
            measurements.len() == n && out.len() == n,
            "one measurement and command per agent"
        );
        for (i, m) in measurements.iter().enumerate() {
            self.relative[i] = (
                m.position - self.offsets[i],
                m.velocity - self.offset_rates[i],
            );
        }
        self.avoid(measurements);
        let leader = (&leader.position, &leader.velocity);
        for i in 0..n {
            let m = &measurements[i];
            let (e1, e2) = self.graph.error(i, &self.relative, leader);
            let avoidance = self.avoidance_acc[i];
            let f_hat = self.observers[i].lumped();
            let wanted = -f_hat - (e1 + e2) * self.gains[i] + avoidance;
            let det = m.input_matrix.determinant();
            let g_inv = m
                .input_matrix
                .try_inverse()
                .filter(|_| det.abs() > f64::EPSILON)
                .ok_or(FormationError::SingularInput { agent: i, det })?;
            out[i] = AgentCommand {
                input: g_inv * wanted,
                vertical: 0.0,
                e1,
                e2,
                lumped_estimate: f_hat,
                avoidance,
            };
        }
        for (i, law) in &mut self.altitude {
            let state = measurements[*i].altitude.unwrap_or_else(|| {
                panic!("agent {i} is a UAV but its measurement has no altitude")
            });
            out[*i].vertical = law.control(&state, altitude_reference, dt);
        }
        Ok(())
    }

    /// Every USV's avoidance acceleration into `avoidance_acc`. Each vessel's neighbours are
    /// the other USVs within the law's range, in index order whatever the search, so the grid
    /// and all pairs give bit-identical forces.
    fn avoid(&mut self, measurements: &[AgentMeasurement]) {
        let n = measurements.len();
        let Self {
            kinds,
            avoidance,
            vessels,
            found,
            neighbours,
            avoidance_acc,
            grid,
            ..
        } = self;
        avoidance_acc.clear();
        avoidance_acc.resize(n, Vec2::zeros());
        // A law with no range (no avoidance) needs no neighbours at all.
        let range = avoidance.detection_radius();
        if range <= 0.0 {
            return;
        }
        let usvs = measurements
            .iter()
            .zip(kinds.iter())
            .enumerate()
            .filter(|(_, (_, kind))| **kind == AgentKind::Usv)
            .map(|(i, (m, _))| (i, VesselState::new(m.position, m.velocity, m.heading)));
        let near = |i: usize, own: &VesselState, j: usize, other: &VesselState| {
            j != i && (other.position - own.position).norm_squared() <= range * range
        };
        // For small teams testing every pair is cheaper than building the grid.
        if n <= SMALL_TEAM || self.search == NeighbourSearch::AllPairs {
            vessels.clear();
            vessels.extend(usvs);
            for &(i, own) in vessels.iter() {
                neighbours.clear();
                let others = vessels.iter().filter(|(j, v)| near(i, &own, *j, v));
                neighbours.extend(others.map(|(_, v)| *v));
                avoidance_acc[i] = avoidance.acceleration(&own, neighbours);
            }
            return;
        }
        grid.rebuild(usvs, |(_, v)| v.position);
        // Vessels in grid order: consecutive queries touch neighbouring cells, and the
        // grid's own copies of the states, which keeps large fleets in cache.
        for k in 0..grid.len() {
            let (i, own) = *grid.item(k);
            found.clear();
            grid.for_each_candidate_of(k, |&(j, v)| {
                if near(i, &own, j, &v) {
                    found.push((j, v));
                }
            });
            found.sort_unstable_by_key(|&(j, _)| j);
            neighbours.clear();
            neighbours.extend(found.iter().map(|(_, v)| *v));
            avoidance_acc[i] = avoidance.acceleration(&own, neighbours);
        }
    }

    /// Advances every observer with the measured positions and the accelerations G·u that
    /// were actually applied over the coming period.
    pub fn observe(&mut self, measurements: &[AgentMeasurement], applied: impl Fn(usize) -> Vec2) {
        for (i, (o, m)) in self.observers.iter_mut().zip(measurements).enumerate() {
            o.update(&m.position, &applied(i));
        }
    }

    /// [`Self::compute`] then [`Self::observe`] with the commanded inputs (no actuator limits).
    ///
    /// # Errors
    /// A singular input matrix.
    pub fn step(
        &mut self,
        measurements: &[AgentMeasurement],
        leader: &LeaderState,
        altitude_reference: &AltitudeReference,
        dt: f64,
        out: &mut [AgentCommand],
    ) -> Result<(), FormationError> {
        self.compute(measurements, leader, altitude_reference, dt, out)?;
        self.observe(measurements, |i| {
            measurements[i].input_matrix * out[i].input
        });
        Ok(())
    }
}
