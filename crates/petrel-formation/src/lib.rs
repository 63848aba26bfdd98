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
    altitude: Vec<Option<H>>,
    avoidance: A,
    // Step buffers, sized once.
    positions: Vec<Vec2>,
    velocities: Vec<Vec2>,
    e1: Vec<Vec2>,
    e2: Vec<Vec2>,
    vessels: Vec<VesselState>,
    neighbours: Vec<VesselState>,
    neighbour_ids: Vec<usize>,
    avoidance_acc: Vec<Vec2>,
    search: NeighbourSearch,
    grid: NeighbourGrid,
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
        let mut altitude = Vec::with_capacity(n);
        for a in agents {
            observers.push(a.observer);
            altitude.push(if a.kind == AgentKind::Uav {
                a.altitude
            } else {
                None
            });
        }
        let zero = vec![Vec2::zeros(); n];
        Ok(Self {
            graph,
            kinds,
            gains,
            offsets,
            offset_rates: zero.clone(),
            observers,
            altitude,
            positions: zero.clone(),
            velocities: zero.clone(),
            e1: zero.clone(),
            e2: zero,
            vessels: Vec::with_capacity(n),
            neighbours: Vec::with_capacity(n),
            neighbour_ids: Vec::with_capacity(n),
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
            self.positions[i] = m.position;
            self.velocities[i] = m.velocity;
        }
        self.graph.errors(
            &self.positions,
            &self.velocities,
            &self.offsets,
            &self.offset_rates,
            (&leader.position, &leader.velocity),
            &mut self.e1,
            &mut self.e2,
        );
        self.vessels.clear();
        self.vessels.extend(
            measurements
                .iter()
                .map(|m| VesselState::new(m.position, m.velocity, m.heading)),
        );
        // A law with no range (no avoidance) needs no neighbours at all.
        let avoiding = self.avoidance.detection_radius() > 0.0;
        // For small teams testing every pair is cheaper than building the grid; the forces
        // are identical either way.
        let search = if n <= SMALL_TEAM {
            NeighbourSearch::AllPairs
        } else {
            self.search
        };
        if avoiding && search == NeighbourSearch::Grid {
            self.grid.rebuild(self.vessels.iter().map(|v| v.position));
        }
        // Avoidance first, visiting the vessels cell by cell (grid order): consecutive
        // queries then touch neighbouring cells, which keeps large fleets in cache.
        self.avoidance_acc.clear();
        self.avoidance_acc.resize(n, Vec2::zeros());
        if avoiding {
            for k in 0..n {
                let i = match search {
                    NeighbourSearch::Grid => self.grid.visit_order(k),
                    NeighbourSearch::AllPairs => k,
                };
                if self.kinds[i] == AgentKind::Usv {
                    self.usv_neighbours(i, search);
                    self.avoidance_acc[i] = self
                        .avoidance
                        .acceleration(&self.vessels[i], &self.neighbours);
                }
            }
        }
        for i in 0..n {
            let m = &measurements[i];
            let avoidance = self.avoidance_acc[i];
            let f_hat = self.observers[i].lumped();
            let wanted = -f_hat - (self.e1[i] + self.e2[i]) * self.gains[i] + avoidance;
            let det = m.input_matrix.determinant();
            let g_inv = m
                .input_matrix
                .try_inverse()
                .filter(|_| det.abs() > f64::EPSILON)
                .ok_or(FormationError::SingularInput { agent: i, det })?;
            let vertical = match (&mut self.altitude[i], m.altitude) {
                (Some(law), Some(state)) => law.control(&state, altitude_reference, dt),
                (Some(_), None) => panic!("agent {i} is a UAV but its measurement has no altitude"),
                _ => 0.0,
            };
            out[i] = AgentCommand {
                input: g_inv * wanted,
                vertical,
                e1: self.e1[i],
                e2: self.e2[i],
                lumped_estimate: f_hat,
                avoidance,
            };
        }
        Ok(())
    }

    /// Fills the neighbour buffer with every other USV within the avoidance law's range, in
    /// index order.
    fn usv_neighbours(&mut self, i: usize, search: NeighbourSearch) {
        let own = self.vessels[i].position;
        let r2 = self.avoidance.detection_radius().powi(2);
        let (vessels, kinds, ids) = (&self.vessels, &self.kinds, &mut self.neighbour_ids);
        let wanted = |j: usize| {
            j != i && kinds[j] == AgentKind::Usv && (vessels[j].position - own).norm_squared() <= r2
        };
        ids.clear();
        match search {
            NeighbourSearch::AllPairs => ids.extend((0..vessels.len()).filter(|&j| wanted(j))),
            NeighbourSearch::Grid => {
                self.grid.for_each_candidate(&own, |j| {
                    if wanted(j) {
                        ids.push(j);
                    }
                });
                ids.sort_unstable();
            }
        }
        self.neighbours.clear();
        self.neighbours.extend(ids.iter().map(|&j| vessels[j]));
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
