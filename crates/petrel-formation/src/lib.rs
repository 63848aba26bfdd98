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
//! with e1, e2 the consensus errors (22)–(23), F̂ from the agent's [`DisturbanceObserver`] and
//! a_ca the [`CollisionAvoidance`] acceleration (USVs only; the UAV flies above). The paper's
//! scalar 1/ϑ_i needs G symmetric (Assumption 4), which a USV's G(ψ) is not; G⁻¹ is the
//! general form, and for the UAV G⁻¹ = m_a I is exactly the paper's 1/ϑ. UAVs also get the
//! vertical force of their [`AltitudeController`].
//!
//! The controller is generic over the three laws, so the paper's set (ESO, improved APF,
//! adaptive altitude), the baselines (no observer, classic APF, PD) and a user's own law are
//! all drop-in, and over the two [`stages`] around them: a [`NeighbourChannel`] (what each
//! agent knows of the others) and a [`SafetyFilter`] (which corrects an agent's nominal G·u
//! inside what its actuators deliver), both `()` by default. A control step allocates
//! nothing: every buffer is sized at construction.

use petrel_altitude::{AltitudeController, AltitudeReference, AltitudeState};
use petrel_apf::{CollisionAvoidance, NeighbourGrid, VesselState};
use petrel_consensus::CommGraph;
use petrel_core::obstacle::Obstacle;
use petrel_core::{Mat2, Vec2};
use petrel_observer::DisturbanceObserver;
use rayon::prelude::*;

pub mod channel;
pub mod stages;

pub use channel::{ChannelError, ChannelParams, RadioChannel};
pub use stages::{
    ChannelStats, InputSet, NeighbourChannel, NeighbourView, SafetyFilter, SafetyInput,
    SafetyReport,
};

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
    /// Largest |u_k| per x-y input component, for the safety filter's [`InputSet`]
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
    /// A switch to a graph the controller was not given ([`FormationController::with_graphs`]).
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

/// The swappable parts of a controller, as [`FormationController`]'s `with_*` methods
/// exchange them.
struct Laws<O, A, H, C, S> {
    observers: Vec<O>,
    altitude: Vec<(usize, H)>,
    avoidance: A,
    channel: C,
    filter: S,
}

/// The team controller: graph, per-agent laws, the stages around them, and the buffers of a
/// step.
#[derive(Debug, Clone)]
pub struct FormationController<O, A, H, C = (), S: SafetyFilter = ()> {
    /// The graphs the team may switch between ([`Self::with_graphs`]); the first is the one
    /// given to [`Self::new`].
    graphs: Vec<CommGraph>,
    /// The one in use.
    graph_in_use: usize,
    kinds: Vec<AgentKind>,
    gains: Vec<f64>,
    offsets: Vec<Vec2>,
    offset_rates: Vec<Vec2>,
    observers: Vec<O>,
    /// (agent, law) for the UAVs only: USVs carry no altitude state through the step.
    altitude: Vec<(usize, H)>,
    avoidance: A,
    channel: C,
    filter: S,
    input_bounds: Vec<Vec2>,
    // Step buffers, sized once.
    /// Formation-relative states (x_i − δ_i, v_i − δ̇_i), the inputs of (22)–(23): measured,
    /// or through a channel that is not ideal, each agent's own as it uses it.
    relative: Vec<(Vec2, Vec2)>,
    /// Through a channel that is not ideal, what each agent heard of each agent it hears in
    /// the graph in use, link by link ([`CommGraph::error_heard`]); `None` for a link down.
    heard: Vec<Option<(Vec2, Vec2)>>,
    /// (agent, state) of every USV, in index order (all-pairs search).
    vessels: Vec<(usize, VesselState)>,
    avoidance_acc: Vec<Vec2>,
    /// One lane per thread of a step ([`Self::with_threads`]).
    lanes: Vec<Lane>,
    /// The safety filter's working memory, one per lane.
    scratch: Vec<Padded<S::Scratch>>,
    /// Where each agent's neighbours for the safety filter are: agent i's are
    /// `lanes[l].views[start..end]` for `(l, start, end) = view_ranges[i]`.
    view_ranges: Vec<(usize, usize, usize)>,
    search: NeighbourSearch,
    grid: NeighbourGrid<(usize, VesselState)>,
    /// Vessels outside the team that every USV sees (traffic), numbered from the team's
    /// size: avoidance and the safety filter take them as neighbours, after the team's.
    traffic: Vec<NeighbourView>,
    /// Static obstacles, numbered from `obstacle_ids` on: each USV sees the nearest point of
    /// each one within range as a neighbour, after the traffic.
    obstacles: Vec<Obstacle>,
    obstacle_ids: usize,
    /// Whether a vessel pushed into an obstacle slides along it ([`Self::slide`]).
    slide: bool,
}

/// The working memory of one thread of a step: the candidates and neighbours of the vessel it
/// is serving, and what it found for every vessel it served. Aligned to two cache lines so
/// that two threads pushing to their own lanes never write to one line (which made the
/// parallel search slower than one thread).
#[derive(Debug, Clone, Default)]
#[repr(align(128))]
struct Lane {
    /// (agent, state) of one vessel's neighbours as found, before sorting by agent.
    found: Vec<(usize, VesselState)>,
    /// Through a channel that is not ideal: the sorted candidates of every vessel the lane
    /// serves, one run per vessel, as (vessel, own state, start, end) in `runs`, and the
    /// channel's view of each candidate beside it in `seen`.
    candidates: Vec<(usize, VesselState)>,
    runs: Vec<(usize, VesselState, usize, usize)>,
    seen: Vec<NeighbourView>,
    /// What the lane's vessels were served.
    out: LaneOutput,
}

/// What [`Near::serve`] writes: apart from a lane's candidates and views, which it reads.
#[derive(Debug, Clone, Default)]
struct LaneOutput {
    /// The avoidance law's neighbours of the vessel being served.
    neighbours: Vec<VesselState>,
    /// The safety filter's neighbours of the vessels served, one run per vessel.
    views: Vec<NeighbourView>,
    /// (agent, avoidance acceleration, start and end of its run of views).
    served: Vec<(usize, Vec2, usize, usize)>,
}

impl Lane {
    fn with_capacity(n: usize) -> Self {
        Self {
            found: Vec::with_capacity(n),
            candidates: Vec::new(),
            runs: Vec::new(),
            seen: Vec::new(),
            out: LaneOutput {
                neighbours: Vec::with_capacity(n),
                views: Vec::new(),
                served: Vec::with_capacity(n),
            },
        }
    }
}

/// A value alone on its cache lines, so that threads writing to neighbouring ones do not
/// slow each other down.
#[derive(Debug, Clone, Default)]
#[repr(align(128))]
struct Padded<T>(T);

/// Below this many agents a step stays on one thread: the threads' hand-overs cost about what
/// they save. Measured with `petrel run --metrics-only` of generated crowds with the filter,
/// 20 s, best of three on two cores, threads 1 → 2: 32 USVs 0.100 → 0.100 s, 64 USVs
/// 0.140 → 0.135 s, 128 USVs 0.202 → 0.167 s, 256 USVs 0.402 → 0.282 s, 512 USVs 0.745 →
/// 0.482 s.
pub const PARALLEL_FROM: usize = 64;

/// How a USV at `own` sees `obstacle`: the nearest point of its boundary (inside, its mirror
/// image, so it pushes outwards), moving with own velocity along the boundary, as agent `id`.
fn boundary_view(own: &VesselState, obstacle: &Obstacle, id: usize) -> NeighbourView {
    let (point, distance) = obstacle.nearest(&own.position);
    let normal = (own.position - point) / distance.abs().max(f64::MIN_POSITIVE);
    NeighbourView {
        agent: id,
        position: if distance < 0.0 {
            2.0 * own.position - point
        } else {
            point
        },
        velocity: own.velocity - normal * own.velocity.dot(&normal),
        heading: own.heading,
        age: 0.0,
        extrapolated: false,
    }
}

/// A direction within about 6° of the boundary's normal does not pick a side to slide to.
const SLIDE_DEGENERATE: f64 = 0.1;

impl<O: DisturbanceObserver, A: CollisionAvoidance, H: AltitudeController>
    FormationController<O, A, H>
{
    /// A controller for the agents `agents` (in graph order) on `graph` with avoidance law
    /// `avoidance` shared by the USVs, the ideal channel and no safety filter.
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
        let input_bounds = agents.iter().map(|a| a.input_bound).collect();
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
            graphs: vec![graph],
            graph_in_use: 0,
            kinds,
            gains,
            offsets,
            offset_rates: vec![Vec2::zeros(); n],
            observers,
            altitude,
            relative: vec![(Vec2::zeros(), Vec2::zeros()); n],
            heard: Vec::new(),
            vessels: Vec::with_capacity(n),
            avoidance_acc: Vec::with_capacity(n),
            lanes: vec![Lane::with_capacity(n)],
            scratch: vec![Padded(())],
            view_ranges: vec![(0, 0, 0); n],
            search: NeighbourSearch::default(),
            grid: NeighbourGrid::new(avoidance.detection_radius()),
            traffic: Vec::new(),
            obstacles: Vec::new(),
            obstacle_ids: 0,
            slide: true,
            avoidance,
            channel: (),
            filter: (),
            input_bounds,
        })
    }
}

impl<O, A, H, C, S> FormationController<O, A, H, C, S>
where
    O: DisturbanceObserver,
    A: CollisionAvoidance,
    H: AltitudeController,
    C: NeighbourChannel,
    S: SafetyFilter,
{
    /// The same controller reading neighbours through `channel` (stage 1).
    pub fn with_channel<C2: NeighbourChannel>(
        self,
        channel: C2,
    ) -> FormationController<O, A, H, C2, S> {
        let mut c = self.map_laws(|l| Laws {
            observers: l.observers,
            altitude: l.altitude,
            avoidance: l.avoidance,
            channel,
            filter: l.filter,
        });
        c.reserve_heard();
        c
    }

    /// Room in `heard` for the links of the largest graph, so that a step through a channel
    /// that is not ideal does not allocate.
    fn reserve_heard(&mut self) {
        if !(C::IDEAL || self.channel.is_ideal()) {
            let most = self.graphs.iter().map(CommGraph::link_count).max();
            self.heard.reserve(most.unwrap_or(0));
        }
    }

    /// The same controller with `filter` between the nominal law and G⁻¹ (stage 3).
    pub fn with_safety_filter<S2: SafetyFilter>(
        self,
        filter: S2,
    ) -> FormationController<O, A, H, C, S2> {
        self.map_laws(|l| Laws {
            observers: l.observers,
            altitude: l.altitude,
            avoidance: l.avoidance,
            channel: l.channel,
            filter,
        })
    }

    /// The same controller with avoidance law `avoidance` (stage 2).
    pub fn with_avoidance<A2: CollisionAvoidance>(
        self,
        avoidance: A2,
    ) -> FormationController<O, A2, H, C, S> {
        self.map_laws(|l| Laws {
            observers: l.observers,
            altitude: l.altitude,
            avoidance,
            channel: l.channel,
            filter: l.filter,
        })
    }

    /// The same controller with agent i's observer replaced by `observer(i)`. Call
    /// [`Self::initialise`] before the next step.
    pub fn with_observers<O2: DisturbanceObserver>(
        self,
        observer: impl FnMut(usize) -> O2,
    ) -> FormationController<O2, A, H, C, S> {
        let n = self.len();
        self.map_laws(|l| Laws {
            observers: (0..n).map(observer).collect(),
            altitude: l.altitude,
            avoidance: l.avoidance,
            channel: l.channel,
            filter: l.filter,
        })
    }

    /// The same controller with UAV i's altitude law replaced by `law(i)`.
    pub fn with_altitude<H2: AltitudeController>(
        self,
        mut law: impl FnMut(usize) -> H2,
    ) -> FormationController<O, A, H2, C, S> {
        self.map_laws(|l| Laws {
            altitude: l.altitude.into_iter().map(|(i, _)| (i, law(i))).collect(),
            observers: l.observers,
            avoidance: l.avoidance,
            channel: l.channel,
            filter: l.filter,
        })
    }

    /// Rebuilds the controller around new laws and stages, keeping the graph, the gains and
    /// offsets; the neighbour grid is sized for the new ranges.
    fn map_laws<O2, A2: CollisionAvoidance, H2, C2, S2: SafetyFilter>(
        self,
        f: impl FnOnce(Laws<O, A, H, C, S>) -> Laws<O2, A2, H2, C2, S2>,
    ) -> FormationController<O2, A2, H2, C2, S2> {
        let laws = f(Laws {
            observers: self.observers,
            altitude: self.altitude,
            avoidance: self.avoidance,
            channel: self.channel,
            filter: self.filter,
        });
        let radius = laws.avoidance.detection_radius().max(laws.filter.range());
        let scratch = (self.lanes.iter())
            .map(|_| Padded(laws.filter.scratch()))
            .collect();
        FormationController {
            graphs: self.graphs,
            graph_in_use: self.graph_in_use,
            kinds: self.kinds,
            gains: self.gains,
            offsets: self.offsets,
            offset_rates: self.offset_rates,
            observers: laws.observers,
            altitude: laws.altitude,
            avoidance: laws.avoidance,
            channel: laws.channel,
            filter: laws.filter,
            input_bounds: self.input_bounds,
            relative: self.relative,
            heard: self.heard,
            vessels: self.vessels,
            avoidance_acc: self.avoidance_acc,
            lanes: self.lanes,
            scratch,
            view_ranges: self.view_ranges,
            search: self.search,
            grid: NeighbourGrid::new(radius),
            traffic: self.traffic,
            obstacles: self.obstacles,
            obstacle_ids: self.obstacle_ids,
            slide: self.slide,
        }
    }

    /// The neighbour channel.
    pub fn channel(&self) -> &C {
        &self.channel
    }

    /// The safety filter.
    pub fn safety_filter(&self) -> &S {
        &self.filter
    }

    /// The same controller splitting a step over `threads` lanes (at least 1): with more than
    /// one, the neighbour search, avoidance, the law and the safety filter of a step run on
    /// the current rayon pool's threads, and the observers update there too. Every agent's
    /// command is computed from the same inputs in the same order whatever the split, so the
    /// results are bit-identical to one thread. A channel that is not ideal keeps its
    /// per-link state on the stepping thread: the views of a step are read there, in one
    /// pass for avoidance (between the lanes' search and their serving) and one for the
    /// consensus errors (before the law).
    #[must_use]
    pub fn with_threads(mut self, threads: usize) -> Self {
        let n = self.len();
        let threads = threads.max(1);
        self.lanes.resize_with(threads, || Lane::with_capacity(n));
        self.lanes.truncate(threads);
        self.scratch.truncate(threads);
        while self.scratch.len() < threads {
            self.scratch.push(Padded(self.filter.scratch()));
        }
        self
    }

    /// How many lanes a step is split over ([`Self::with_threads`]).
    pub fn threads(&self) -> usize {
        self.lanes.len()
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

    /// The communication graph in use.
    pub fn graph(&self) -> &CommGraph {
        &self.graphs[self.graph_in_use]
    }

    /// The same controller able to switch to `others` too ([`Self::use_graph`]): graph k is
    /// `others[k − 1]`, graph 0 the one it was built with.
    ///
    /// # Errors
    /// A graph with another number of agents.
    pub fn with_graphs(
        mut self,
        others: impl IntoIterator<Item = CommGraph>,
    ) -> Result<Self, FormationError> {
        for graph in others {
            if graph.len() != self.len() {
                return Err(FormationError::AgentCount {
                    graph: graph.len(),
                    given: self.len(),
                });
            }
            self.graphs.push(graph);
        }
        self.reserve_heard();
        Ok(self)
    }

    /// Switches the consensus errors (22)–(23) to graph `k` from the next step (a switching
    /// topology); does not allocate.
    ///
    /// # Errors
    /// There is no graph `k`.
    pub fn use_graph(&mut self, k: usize) -> Result<(), FormationError> {
        if k >= self.graphs.len() {
            return Err(FormationError::NoGraph {
                graph: k,
                graphs: self.graphs.len(),
            });
        }
        self.graph_in_use = k;
        Ok(())
    }

    /// The index of the graph in use.
    pub fn graph_in_use(&self) -> usize {
        self.graph_in_use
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

    /// Sets the vessels outside the team that the USVs see this step (traffic ships), each
    /// view's `agent` numbered from [`Self::len`] on. Allocates only when there are more than
    /// ever before.
    pub fn set_traffic(&mut self, traffic: &[NeighbourView]) {
        self.traffic.clear();
        self.traffic.extend_from_slice(traffic);
    }

    /// Sets the static obstacles, numbered from `first_id` on (after the agents and the
    /// traffic ships). Each USV sees the nearest boundary point of each obstacle within range
    /// as a neighbour that moves with its own velocity along the boundary: the barrier and
    /// the APF then act across the boundary only, and a filter's barrier on it is the exact
    /// one for a straight edge and conservative for a convex curve (`docs/safety.md`).
    pub fn set_obstacles(&mut self, obstacles: &[Obstacle], first_id: usize) {
        self.obstacles = obstacles.to_vec();
        self.obstacle_ids = first_id;
    }

    /// The controller with sliding along obstacles on (the default) or off: off, a vessel
    /// whose slot lies behind an obstacle can stall against it.
    #[must_use]
    pub fn with_obstacle_slide(mut self, on: bool) -> Self {
        self.slide = on;
        self
    }

    /// Initialises every observer from the first measurements.
    pub fn initialise(&mut self, measurements: &[AgentMeasurement]) {
        for (o, m) in self.observers.iter_mut().zip(measurements) {
            o.reset(&m.position, &m.velocity);
        }
    }

    /// Computes every agent's command for the sample at time `t` (s) into `out` (the law
    /// (26), then the safety filter), without updating the observers: call
    /// [`Self::observe`] with the input actually applied.
    ///
    /// # Errors
    /// A singular input matrix (the first agent with one).
    ///
    /// # Panics
    /// If `measurements` or `out` does not have one entry per agent, or a UAV's measurement has
    /// no altitude.
    pub fn compute(
        &mut self,
        t: f64,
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
        self.channel.broadcast(t, measurements);
        let ideal = C::IDEAL || self.channel.is_ideal();
        self.avoid(measurements, ideal);
        self.uav_views(measurements, ideal);
        let leader = (&leader.position, &leader.velocity);
        let mut scratch = std::mem::take(&mut self.scratch);
        let result = self.commands(measurements, leader, dt, ideal, &mut scratch, out);
        self.scratch = scratch;
        result?;
        for (i, law) in &mut self.altitude {
            let state = measurements[*i].altitude.unwrap_or_else(|| {
                panic!("agent {i} is a UAV but its measurement has no altitude")
            });
            out[*i].vertical = law.control(&state, altitude_reference, dt);
        }
        Ok(())
    }

    /// Every agent's x-y command into `out`: its consensus errors (22)–(23), from the states
    /// measured, or through the channel unless it is `ideal` (read in one pass first, so the
    /// law runs the same way either way), then [`Law::command`]; on the lanes' threads when
    /// there are several, each lane with its own filter scratch and a contiguous run of
    /// agents.
    fn commands(
        &mut self,
        measurements: &[AgentMeasurement],
        leader: (&Vec2, &Vec2),
        dt: f64,
        ideal: bool,
        scratch: &mut [Padded<S::Scratch>],
        out: &mut [AgentCommand],
    ) -> Result<(), FormationError> {
        if ideal {
            for (i, m) in measurements.iter().enumerate() {
                self.relative[i] = (
                    m.position - self.offsets[i],
                    m.velocity - self.offset_rates[i],
                );
            }
        } else {
            self.hear(measurements);
        }
        let law = self.law(measurements, leader, dt);
        let graph = &self.graphs[self.graph_in_use];
        let (relative, heard) = (&self.relative, &self.heard);
        let errors = |i| {
            if ideal {
                graph.error(i, relative, leader)
            } else {
                graph.error_heard(i, relative[i], heard, leader)
            }
        };
        // Agents `first..` into `run`.
        let run = |first: usize, run: &mut [AgentCommand], scratch: &mut S::Scratch| {
            run.iter_mut().enumerate().try_for_each(|(k, o)| {
                let i = first + k;
                *o = law.command(i, errors(i), scratch)?;
                Ok(())
            })
        };
        if scratch.len() == 1 {
            return run(0, out, &mut scratch[0].0);
        }
        let chunk = self.len().div_ceil(scratch.len());
        // The first failing run holds the first failing agent, as on one thread.
        out.par_chunks_mut(chunk)
            .zip(scratch.par_iter_mut())
            .enumerate()
            .filter_map(|(c, (agents, scratch))| {
                let failed = run(c * chunk, agents, &mut scratch.0);
                failed.err().map(|e| (c, e))
            })
            .min_by_key(|(c, _)| *c)
            .map_or(Ok(()), |(_, e)| Err(e))
    }

    /// Through a channel that is not ideal: each agent's own state as its law uses it into
    /// `relative`, and what it heard of each agent it hears in the graph in use into `heard`.
    /// The channel's per-link state stays on this thread, read agent by agent and link by
    /// link in the graph's order.
    fn hear(&mut self, measurements: &[AgentMeasurement]) {
        let Self {
            graphs,
            graph_in_use,
            channel,
            offsets,
            offset_rates,
            relative,
            heard,
            ..
        } = self;
        let graph = &graphs[*graph_in_use];
        let formation_relative =
            |j: usize, v: NeighbourView| (v.position - offsets[j], v.velocity - offset_rates[j]);
        heard.clear();
        for (i, own) in relative.iter_mut().enumerate() {
            *own = formation_relative(i, channel.view(i, i, &measurements[i]));
            for (j, _) in graph.neighbours(i) {
                let up = channel.linked(i, j);
                heard.push(up.then(|| formation_relative(j, channel.view(i, j, &measurements[j]))));
            }
        }
    }

    /// What the law of every agent reads this step.
    fn law<'a>(
        &'a self,
        measurements: &'a [AgentMeasurement],
        leader: (&'a Vec2, &'a Vec2),
        dt: f64,
    ) -> Law<'a, O, A, S> {
        Law {
            measurements,
            leader,
            dt,
            kinds: &self.kinds,
            gains: &self.gains,
            offsets: &self.offsets,
            observers: &self.observers,
            avoidance: &self.avoidance,
            filter: &self.filter,
            input_bounds: &self.input_bounds,
            avoidance_acc: &self.avoidance_acc,
            view_ranges: &self.view_ranges,
            lanes: &self.lanes,
            obstacles: &self.obstacles,
            slide: self.slide,
        }
    }

    /// Every USV's avoidance acceleration into `avoidance_acc`, and its neighbours for the
    /// safety filter into the lanes' views. Each vessel's neighbours are the other USVs within
    /// range, seen through the channel, in index order whatever the search, so the grid and
    /// all pairs give bit-identical forces. With the grid, each lane serves a contiguous run
    /// of the vessels in grid order, on its thread when there are several; through a channel
    /// that is not ideal, the views are read on this thread between the lanes' search and
    /// their serving, in the same order whatever the split.
    fn avoid(&mut self, measurements: &[AgentMeasurement], ideal: bool) {
        let n = measurements.len();
        let Self {
            kinds,
            avoidance,
            channel,
            filter,
            vessels,
            avoidance_acc,
            lanes,
            view_ranges,
            grid,
            search,
            traffic,
            obstacles,
            obstacle_ids,
            ..
        } = self;
        avoidance_acc.clear();
        avoidance_acc.resize(n, Vec2::zeros());
        for lane in lanes.iter_mut() {
            lane.out.views.clear();
            lane.out.served.clear();
        }
        if !S::PASS_THROUGH {
            view_ranges.fill((0, 0, 0));
        }
        let (avoid_range, filter_range) = (avoidance.detection_radius(), filter.range());
        let range = avoid_range.max(filter_range);
        // No range (no avoidance, no filter) needs no neighbours at all.
        if range <= 0.0 {
            return;
        }
        let near = Near {
            measurements,
            avoidance: &*avoidance,
            avoid_range,
            filter_range: if S::PASS_THROUGH { 0.0 } else { filter_range },
            range,
            traffic,
            obstacles,
            obstacle_ids: *obstacle_ids,
        };
        let usvs = measurements
            .iter()
            .zip(kinds.iter())
            .enumerate()
            .filter(|(_, (_, kind))| **kind == AgentKind::Usv)
            .map(|(i, (m, _))| (i, VesselState::new(m.position, m.velocity, m.heading)));
        let channel = (!ideal).then_some(channel);
        // For small teams testing every pair is cheaper than building the grid.
        if n <= SMALL_TEAM || *search == NeighbourSearch::AllPairs {
            vessels.clear();
            vessels.extend(usvs);
            near.serve_all_pairs(vessels, &mut lanes[0], channel);
        } else {
            grid.rebuild(usvs, |(_, v)| v.position);
            near.serve_grid(grid, lanes, channel);
        }
        for (l, lane) in lanes.iter().enumerate() {
            for &(i, acc, start, end) in &lane.out.served {
                avoidance_acc[i] = acc;
                if !S::PASS_THROUGH {
                    view_ranges[i] = (l, start, end);
                }
            }
        }
    }

    /// Every UAV's neighbours for the safety filter into lane 0's views: the other UAVs
    /// within its range in the x-y plane, whatever their altitudes (so horizontal separation
    /// keeps them apart in 3-D too), seen through the channel. All pairs: teams carry few
    /// UAVs.
    fn uav_views(&mut self, measurements: &[AgentMeasurement], ideal: bool) {
        let range = self.filter.range();
        if S::PASS_THROUGH || range <= 0.0 {
            return;
        }
        let Self {
            kinds,
            channel,
            lanes,
            view_ranges,
            ..
        } = self;
        let views = &mut lanes[0].out.views;
        let uavs = || (0..kinds.len()).filter(|&i| kinds[i] == AgentKind::Uav);
        for i in uavs() {
            let start = views.len();
            for j in uavs().filter(|&j| j != i) {
                let gap = measurements[j].position - measurements[i].position;
                if gap.norm_squared() <= range * range {
                    views.push(if ideal {
                        NeighbourView::current(j, &measurements[j])
                    } else {
                        channel.view(i, j, &measurements[j])
                    });
                }
            }
            view_ranges[i] = (0, start, views.len());
        }
    }

    /// Advances every observer with the measured positions and the accelerations G·u that
    /// were actually applied over the coming period (on the lanes' threads when there are
    /// several).
    pub fn observe(
        &mut self,
        measurements: &[AgentMeasurement],
        applied: impl Fn(usize) -> Vec2 + Sync,
    ) {
        let update = |(i, (o, m)): (usize, (&mut O, &AgentMeasurement))| {
            o.update(&m.position, &applied(i));
        };
        if self.lanes.len() > 1 {
            // One run of agents per lane: each hand-over to a thread costs a wake-up.
            let run = self.observers.len().div_ceil(self.lanes.len());
            self.observers
                .par_iter_mut()
                .zip(measurements)
                .enumerate()
                .with_min_len(run)
                .for_each(update);
        } else {
            self.observers
                .iter_mut()
                .zip(measurements)
                .enumerate()
                .for_each(update);
        }
    }

    /// [`Self::compute`] then [`Self::observe`] with the commanded inputs (no actuator limits).
    ///
    /// # Errors
    /// A singular input matrix.
    pub fn step(
        &mut self,
        t: f64,
        measurements: &[AgentMeasurement],
        leader: &LeaderState,
        altitude_reference: &AltitudeReference,
        dt: f64,
        out: &mut [AgentCommand],
    ) -> Result<(), FormationError> {
        self.compute(t, measurements, leader, altitude_reference, dt, out)?;
        self.observe(measurements, |i| {
            measurements[i].input_matrix * out[i].input
        });
        Ok(())
    }
}

/// Whether `other` is within `r` (m) of `own`.
fn within(r: f64, own: &VesselState, other: &VesselState) -> bool {
    (other.position - own.position).norm_squared() <= r * r
}

/// What the search for one vessel's neighbours reads: shared by the step's threads.
struct Near<'a, A> {
    measurements: &'a [AgentMeasurement],
    avoidance: &'a A,
    /// The avoidance law's range and the filter's (0 when there is no filter), and the larger.
    avoid_range: f64,
    filter_range: f64,
    range: f64,
    traffic: &'a [NeighbourView],
    obstacles: &'a [Obstacle],
    obstacle_ids: usize,
}

impl<A: CollisionAvoidance> Near<'_, A> {
    /// Every vessel of a small team, each tested against all others, served into `lane`.
    fn serve_all_pairs<C: NeighbourChannel>(
        &self,
        vessels: &[(usize, VesselState)],
        lane: &mut Lane,
        mut channel: Option<&mut C>,
    ) {
        for &(i, own) in vessels {
            lane.found.clear();
            let others = vessels
                .iter()
                .filter(|(j, v)| *j != i && within(self.range, &own, v));
            lane.found.extend(others);
            let seen = channel.as_deref_mut().map(|channel| {
                lane.seen.clear();
                let views =
                    (lane.found.iter()).map(|&(j, _)| channel.view(i, j, &self.measurements[j]));
                lane.seen.extend(views);
                &lane.seen[..]
            });
            self.serve(&mut lane.out, &lane.found, seen, i, &own);
        }
    }

    /// Every vessel of `grid`, in grid order, a contiguous run per lane (on the lanes' threads
    /// when there are several): consecutive queries touch neighbouring cells, and the grid's
    /// own copies of the states, which keeps large fleets in cache. Through a channel, its
    /// per-link state stays on this thread: the lanes search, this thread reads every
    /// candidate's view in grid order, and the lanes serve.
    fn serve_grid<C: NeighbourChannel>(
        &self,
        grid: &NeighbourGrid<(usize, VesselState)>,
        lanes: &mut [Lane],
        channel: Option<&mut C>,
    ) {
        let range = self.range;
        // Vessel k's candidates within range, in agent order, into `found`.
        let search = |k: usize, found: &mut Vec<(usize, VesselState)>| {
            let (i, own) = *grid.item(k);
            found.clear();
            grid.for_each_candidate_of(k, |&(j, v)| {
                if j != i && within(range, &own, &v) {
                    found.push((j, v));
                }
            });
            found.sort_unstable_by_key(|&(j, _)| j);
            (i, own)
        };
        let per = grid.len().div_ceil(lanes.len());
        let run_of = |l: usize| l * per..((l + 1) * per).min(grid.len());
        let each = |lanes: &mut [Lane], f: &(dyn Fn((usize, &mut Lane)) + Sync)| {
            if lanes.len() > 1 {
                lanes.par_iter_mut().enumerate().for_each(f);
            } else {
                lanes.iter_mut().enumerate().for_each(f);
            }
        };
        let Some(channel) = channel else {
            each(lanes, &|(l, lane)| {
                for k in run_of(l) {
                    let (i, own) = search(k, &mut lane.found);
                    self.serve(&mut lane.out, &lane.found, None, i, &own);
                }
            });
            return;
        };
        each(lanes, &|(l, lane)| {
            lane.candidates.clear();
            lane.runs.clear();
            for k in run_of(l) {
                let (i, own) = search(k, &mut lane.found);
                let start = lane.candidates.len();
                lane.candidates.extend_from_slice(&lane.found);
                lane.runs.push((i, own, start, lane.candidates.len()));
            }
        });
        for lane in lanes.iter_mut() {
            lane.seen.clear();
            for &(i, _, start, end) in &lane.runs {
                let views = (lane.candidates[start..end].iter())
                    .map(|&(j, _)| channel.view(i, j, &self.measurements[j]));
                lane.seen.extend(views);
            }
        }
        each(lanes, &|(_, lane)| {
            for &(i, own, start, end) in &lane.runs {
                let (found, seen) = (&lane.candidates[start..end], &lane.seen[start..end]);
                self.serve(&mut lane.out, found, Some(seen), i, &own);
            }
        });
    }

    /// Vessel i at `own`, with its candidates (j, true state) in agent order in `found`: its
    /// avoidance acceleration and the run of its filter's neighbours, into `out`. Each
    /// candidate is seen as the channel's view of it in `seen`, beside it (the truth when
    /// there is none), and the view is shared by avoidance and the filter.
    fn serve(
        &self,
        out: &mut LaneOutput,
        found: &[(usize, VesselState)],
        seen: Option<&[NeighbourView]>,
        i: usize,
        own: &VesselState,
    ) {
        let LaneOutput {
            neighbours,
            views,
            served,
        } = out;
        let (avoid_range, filter_range) = (self.avoid_range, self.filter_range);
        neighbours.clear();
        let start = views.len();
        for (k, &(j, truth)) in found.iter().enumerate() {
            let view = seen.map(|seen| seen[k]);
            let seen = view.map_or(truth, |v| v.vessel());
            // Candidates are within the larger range already.
            if avoid_range >= self.range || within(avoid_range, own, &truth) {
                neighbours.push(seen);
            }
            if filter_range > 0.0 && within(filter_range, own, &truth) {
                views
                    .push(view.unwrap_or_else(|| NeighbourView::current(j, &self.measurements[j])));
            }
        }
        // Traffic after the team, so neighbours stay in index order; obstacles last.
        let boundary = (self.obstacles.iter().enumerate())
            .map(|(k, obstacle)| boundary_view(own, obstacle, self.obstacle_ids + k));
        for view in self.traffic.iter().copied().chain(boundary) {
            let seen = view.vessel();
            if avoid_range > 0.0 && within(avoid_range, own, &seen) {
                neighbours.push(seen);
            }
            if filter_range > 0.0 && within(filter_range, own, &seen) {
                views.push(view);
            }
        }
        let acc = if avoid_range > 0.0 {
            self.avoidance.acceleration(own, neighbours)
        } else {
            Vec2::zeros()
        };
        served.push((i, acc, start, views.len()));
    }
}

/// What the law (26) and the safety filter of every agent read in a step: shared by the
/// step's threads.
struct Law<'a, O, A, S> {
    measurements: &'a [AgentMeasurement],
    leader: (&'a Vec2, &'a Vec2),
    dt: f64,
    kinds: &'a [AgentKind],
    gains: &'a [f64],
    offsets: &'a [Vec2],
    observers: &'a [O],
    avoidance: &'a A,
    filter: &'a S,
    input_bounds: &'a [Vec2],
    avoidance_acc: &'a [Vec2],
    view_ranges: &'a [(usize, usize, usize)],
    lanes: &'a [Lane],
    obstacles: &'a [Obstacle],
    slide: bool,
}

impl<O: DisturbanceObserver, A: CollisionAvoidance, S: SafetyFilter> Law<'_, O, A, S> {
    /// Agent i's command from its consensus errors `(e1, e2)`: the nominal law (26), slid
    /// along nearby obstacles, through the safety filter, then G⁻¹.
    #[inline]
    fn command(
        &self,
        i: usize,
        (e1, e2): (Vec2, Vec2),
        scratch: &mut S::Scratch,
    ) -> Result<AgentCommand, FormationError> {
        let m = &self.measurements[i];
        let avoidance = self.avoidance_acc[i];
        let f_hat = self.observers[i].lumped();
        let mut nominal = -f_hat - (e1 + e2) * self.gains[i] + avoidance;
        if self.slide && self.kinds[i] == AgentKind::Usv && !self.obstacles.is_empty() {
            nominal += self.slide(m, nominal - avoidance, self.leader.0, &self.offsets[i]);
        }
        let (wanted, safety) = if S::PASS_THROUGH {
            (nominal, SafetyReport::default())
        } else {
            let (lane, start, end) = self.view_ranges[i];
            self.filter.filter(
                &SafetyInput {
                    agent: i,
                    own: m,
                    lumped_estimate: f_hat,
                    nominal,
                    inputs: InputSet {
                        input_matrix: m.input_matrix,
                        bound: self.input_bounds[i],
                    },
                    neighbours: &self.lanes[lane].out.views[start..end],
                    dt: self.dt,
                },
                scratch,
            )
        };
        let det = m.input_matrix.determinant();
        let g_inv = m
            .input_matrix
            .try_inverse()
            .filter(|_| det.abs() > f64::EPSILON)
            .ok_or(FormationError::SingularInput { agent: i, det })?;
        Ok(AgentCommand {
            input: g_inv * wanted,
            vertical: 0.0,
            e1,
            e2,
            lumped_estimate: f_hat,
            avoidance,
            nominal,
            safety,
        })
    }

    /// For a USV at `m` whose law without avoidance asks for `tracking` (G·u), the part of it
    /// that pushes into a nearby obstacle, turned along the obstacle's boundary: added to the
    /// nominal, a vessel whose slot lies behind an obstacle slides around it instead of
    /// stalling where the push and the repulsion balance (the local minimum of potential
    /// fields). It slides toward its slot (the leader's position plus `offset`); when the
    /// slot is straight behind the obstacle, toward the leader; when that too is straight
    /// behind, to starboard. The turned part grows from nothing at the
    /// range (the avoidance law's or the filter's, the larger) to all of it at half of it
    /// (`docs/safety.md`).
    fn slide(&self, m: &AgentMeasurement, tracking: Vec2, leader: &Vec2, offset: &Vec2) -> Vec2 {
        let range = self.avoidance.detection_radius().max(self.filter.range());
        let mut out = Vec2::zeros();
        for obstacle in self.obstacles {
            let (point, distance) = obstacle.nearest(&m.position);
            if distance >= range {
                continue;
            }
            // Outward normal (inside, the nearest boundary point is outward).
            let normal = if distance > 0.0 {
                (m.position - point) / distance
            } else {
                (point - m.position) / (-distance).max(f64::MIN_POSITIVE)
            };
            let push = -normal.dot(&tracking);
            if push <= 0.0 {
                continue;
            }
            let tangent = Vec2::new(-normal.y, normal.x);
            let starboard = Vec2::new(m.heading.sin(), -m.heading.cos());
            let side = [leader + offset - m.position, leader - m.position, starboard]
                .into_iter()
                .map(|toward| tangent.dot(&toward) / toward.norm().max(f64::MIN_POSITIVE))
                .find(|c| c.abs() > SLIDE_DEGENERATE)
                .map_or(1.0, f64::signum);
            let weight = (2.0 * (range - distance) / range).min(1.0);
            out += tangent * (side * push * weight);
        }
        out
    }
}
