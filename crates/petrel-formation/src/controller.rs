//! The team controller: its graph, its per-agent laws and the stages around them, how they
//! are exchanged, and the buffers of a step. The step itself is in `step`, the neighbour
//! search in `search`, the per-agent law in `law` and obstacles in `obstacles`.

mod law;
mod obstacles;
mod search;
mod step;

use crate::stages::{NeighbourChannel, NeighbourView, SafetyFilter};
use crate::types::{AgentKind, AgentSpec, FormationError, NeighbourSearch};
use petrel_altitude::AltitudeController;
use petrel_apf::{CollisionAvoidance, NeighbourGrid, VesselState};
use petrel_consensus::CommGraph;
use petrel_core::Vec2;
use petrel_core::obstacle::Obstacle;
use petrel_observer::DisturbanceObserver;
use search::{Lane, Padded, ViewRange};

/// Where a step reads what each agent knows of the others.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Views {
    /// The measurements themselves: the channel is ideal.
    Measured,
    /// The channel's views of them.
    Channel,
}

/// Below this many agents a step stays on one thread: the threads' hand-overs cost about what
/// they save (`docs/performance.md`).
pub const PARALLEL_FROM: usize = 64;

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
    /// Measured formation-relative states (x_i − δ_i, v_i − δ̇_i), the inputs of (22)–(23)
    /// when the channel is ideal.
    relative: Vec<(Vec2, Vec2)>,
    /// (agent, state) of every USV, in index order (all-pairs search).
    vessels: Vec<(usize, VesselState)>,
    avoidance_acc: Vec<Vec2>,
    /// The lanes a step is split over ([`Self::with_lanes`]).
    lanes: Vec<Lane>,
    /// The safety filter's working memory, one per lane.
    scratch: Vec<Padded<S::Scratch>>,
    /// Where each agent's neighbours for the safety filter are: agent i's are
    /// `lanes[r.lane].views[r.start..r.end]` for `r = view_ranges[i]`.
    view_ranges: Vec<ViewRange>,
    search: NeighbourSearch,
    grid: NeighbourGrid<(usize, VesselState)>,
    /// Vessels outside the team that every USV sees (traffic), numbered from the team's
    /// size: avoidance and the safety filter take them as neighbours, after the team's.
    traffic: Vec<NeighbourView>,
    /// Static obstacles, numbered from `first_obstacle` on: the avoidance law and the safety
    /// filter of each USV take them beside its neighbours.
    obstacles: Vec<Obstacle>,
    first_obstacle: usize,
    /// Whether a vessel pushed into an obstacle slides along it ([`Self::slide`]).
    slide: bool,
    /// The longest formation-relative offset to one neighbour the consensus sums (22)–(23)
    /// take at full weight ([`Self::with_link_cap`]; m, ∞ for the paper's law).
    link_cap: f64,
}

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
            vessels: Vec::with_capacity(n),
            avoidance_acc: Vec::with_capacity(n),
            lanes: vec![Lane::with_capacity(n)],
            scratch: vec![Padded(())],
            view_ranges: vec![ViewRange::default(); n],
            search: NeighbourSearch::default(),
            grid: NeighbourGrid::new(avoidance.detection_radius()),
            traffic: Vec::new(),
            obstacles: Vec::new(),
            first_obstacle: 0,
            slide: true,
            link_cap: f64::INFINITY,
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
        self.map_laws(|l| Laws {
            observers: l.observers,
            altitude: l.altitude,
            avoidance: l.avoidance,
            channel,
            filter: l.filter,
        })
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
            vessels: self.vessels,
            avoidance_acc: self.avoidance_acc,
            lanes: self.lanes,
            scratch,
            view_ranges: self.view_ranges,
            search: self.search,
            grid: NeighbourGrid::new(radius),
            traffic: self.traffic,
            obstacles: self.obstacles,
            first_obstacle: self.first_obstacle,
            slide: self.slide,
            link_cap: self.link_cap,
        }
    }

    /// Where this step reads what each agent knows of the others.
    fn views(&self) -> Views {
        if C::IDEAL || self.channel.is_ideal() {
            Views::Measured
        } else {
            Views::Channel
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

    /// The same controller splitting a step over `lanes` lanes (at least 1): with more than
    /// one, the neighbour search, avoidance, the law and the safety filter of a step run on
    /// the current rayon pool's threads, and the observers update there too. Every agent's
    /// command is computed from the same inputs in the same order whatever the split, so the
    /// results are bit-identical to one thread. A channel that is not ideal keeps its
    /// per-link state on the stepping thread: the views of a step are read there, in one
    /// pass for avoidance (between the lanes' search and their serving) and one for the
    /// consensus errors (before the law).
    #[must_use]
    pub fn with_lanes(mut self, lanes: usize) -> Self {
        let n = self.len();
        let lanes = lanes.max(1);
        self.lanes.resize_with(lanes, || Lane::with_capacity(n));
        self.lanes.truncate(lanes);
        self.scratch.truncate(lanes);
        while self.scratch.len() < lanes {
            self.scratch.push(Padded(self.filter.scratch()));
        }
        self
    }

    /// How many lanes a step is split over ([`Self::with_lanes`]).
    pub fn lanes(&self) -> usize {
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
        self.first_obstacle = first_id;
    }

    /// The controller with sliding along obstacles on (the default) or off: off, a vessel
    /// whose slot lies behind an obstacle can stall against it.
    #[must_use]
    pub fn with_obstacle_slide(mut self, on: bool) -> Self {
        self.slide = on;
        self
    }

    /// The controller with each neighbour's terms of the consensus errors (22)–(23) scaled
    /// down where the two agents' formation-relative positions x̄ᵢ − x̄ⱼ lie more than `cap`
    /// (m) apart: by cap/‖x̄ᵢ − x̄ⱼ‖, on the position and the velocity difference alike, so
    /// a neighbour held far from its slot pulls with at most `cap` of offset while the
    /// leader's term still pulls in full. ∞ (the default) is the paper's law; a team at
    /// formation, every link within `cap`, is unchanged (`docs/paper-deviations.md`).
    #[must_use]
    pub fn with_link_cap(mut self, cap: f64) -> Self {
        self.link_cap = cap;
        self
    }
}
