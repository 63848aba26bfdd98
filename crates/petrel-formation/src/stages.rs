//! The seams of the control step that sit around the nominal law (24)–(26):
//!
//! ```text
//! measurements ─► NeighbourChannel (what i knows of j, and how old it is)
//!              ─► nominal law: consensus (22)–(23) + observer F̂ + CollisionAvoidance
//!              ─► SafetyFilter (correct G·u inside the actuators' set)  ─► u = G⁻¹(G·u)
//! ```
//!
//! Each stage is a trait with a pass-through implementation for `()`, which the controller
//! uses by default; with both at `()` a step is exactly the paper's law.

use crate::AgentMeasurement;
use petrel_apf::VesselState;
use petrel_core::obstacle::Obstacle;
use petrel_core::{Mat2, Vec2};

/// What a receiving agent knows of a sending agent at a control step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NeighbourView {
    /// The sender (agent index).
    pub agent: usize,
    /// Its controlled point's position (m).
    pub position: Vec2,
    /// Its velocity (m/s).
    pub velocity: Vec2,
    /// Its heading ψ (rad).
    pub heading: f64,
    /// How old the state is (s): 0 for the true current state.
    pub age: f64,
    /// Whether `position` was moved on from the state received at its velocity over `age`
    /// (then it is off the truth by at most ½·a·age² for accelerations up to a; held, by up
    /// to the distance covered in `age`).
    pub extrapolated: bool,
}

impl NeighbourView {
    /// The view of the true current state `m` of agent `agent`.
    pub fn current(agent: usize, m: &AgentMeasurement) -> Self {
        Self {
            agent,
            position: m.position,
            velocity: m.velocity,
            heading: m.heading,
            age: 0.0,
            extrapolated: false,
        }
    }

    /// The state as an avoidance law takes it.
    pub fn vessel(&self) -> VesselState {
        VesselState::new(self.position, self.velocity, self.heading)
    }

    /// A static obstacle as a vessel sees it ([`VesselState::facing`]), numbered `id`.
    pub fn obstacle(id: usize, seen: &VesselState) -> Self {
        Self {
            agent: id,
            position: seen.position,
            velocity: seen.velocity,
            heading: seen.heading,
            age: 0.0,
            extrapolated: false,
        }
    }
}

/// What a channel has carried so far.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ChannelStats {
    /// Packets whose fate was drawn, over every link.
    pub packets: u64,
    /// Of those, the ones delivered.
    pub delivered: u64,
    /// Neighbour views served (own excluded).
    pub views: u64,
    /// The sum of their ages (s).
    pub age_sum: f64,
}

impl ChannelStats {
    /// The fraction of packets delivered (1 when none was sent).
    pub fn delivered_fraction(&self) -> f64 {
        if self.packets == 0 {
            1.0
        } else {
            self.delivered as f64 / self.packets as f64
        }
    }

    /// The mean age of the neighbour states used (s; 0 when none was).
    pub fn mean_age(&self) -> f64 {
        if self.views == 0 {
            0.0
        } else {
            self.age_sum / self.views as f64
        }
    }
}

/// Stage 1: what agent `receiver` knows of agent `sender` — the consensus errors (22)–(23),
/// avoidance and the safety filter all read neighbours through it.
pub trait NeighbourChannel: Sync {
    /// Whether every view is the true current state, for every value of the type. The
    /// controller then reads the measurements directly, so the ideal channel costs nothing.
    const IDEAL: bool = false;

    /// Whether this channel's views are the true current states (a channel type whose
    /// values may be ideal or not, such as a radio with no loss, latency or range).
    fn is_ideal(&self) -> bool {
        Self::IDEAL
    }

    /// Called once per control step, at time `t` (s), with every agent's true measurement,
    /// before any view is asked for (a channel that models packets sends them here).
    fn broadcast(&mut self, t: f64, measurements: &[AgentMeasurement]) {
        let _ = (t, measurements);
    }

    /// What `receiver` knows of `sender` now; `truth` is the sender's true current
    /// measurement. With `receiver == sender`, the own state the consensus errors use.
    ///
    /// Views of different receivers are read at once on the step's threads, so a view must
    /// not depend on the order of the reads: what it changes belongs to its receiver alone.
    fn view(&self, receiver: usize, sender: usize, truth: &AgentMeasurement) -> NeighbourView;

    /// Whether the link from `sender` to `receiver` is up now: a link that is down drops
    /// out of the consensus errors (a switching graph). Default: always up.
    fn linked(&self, receiver: usize, sender: usize) -> bool {
        let _ = (receiver, sender);
        true
    }

    /// What the channel has carried, if it counts.
    fn stats(&self) -> Option<ChannelStats> {
        None
    }
}

/// The ideal channel: every agent knows every other's true current state.
impl NeighbourChannel for () {
    const IDEAL: bool = true;

    fn view(&self, _receiver: usize, sender: usize, truth: &AgentMeasurement) -> NeighbourView {
        NeighbourView::current(sender, truth)
    }
}

/// The accelerations an agent's actuators can deliver through (11): G·u for inputs with
/// |u_k| ≤ `bound[k]` (infinite when unlimited). The acceleration of the controlled point is
/// then F + G·u, with F estimated by the observer's F̂.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InputSet {
    /// G of (11) at the current state.
    pub input_matrix: Mat2,
    /// Largest |u_k| per input component ([τ_u (N), τ_r (N·m)] for a USV).
    pub bound: Vec2,
}

impl InputSet {
    /// The input that produces `g_u` = G·u.
    pub fn input_for(&self, g_u: Vec2) -> Option<Vec2> {
        self.input_matrix.try_inverse().map(|inv| inv * g_u)
    }

    /// Whether `g_u` = G·u is deliverable: u within its bounds (relative slack 1e-12).
    pub fn contains(&self, g_u: Vec2) -> bool {
        self.input_for(g_u)
            .is_some_and(|u| (0..2).all(|k| u[k].abs() <= self.bound[k] * (1.0 + 1e-12)))
    }
}

/// What a safety filter sees of one vessel at a control step.
#[derive(Debug, Clone, Copy)]
pub struct SafetyInput<'a> {
    /// The agent.
    pub agent: usize,
    /// Its measurement.
    pub own: &'a AgentMeasurement,
    /// The observer's F̂ (m/s²): the acceleration will be about F̂ + G·u.
    pub lumped_estimate: Vec2,
    /// The nominal law's G·u (m/s²).
    pub nominal: Vec2,
    /// The set of G·u the actuators can deliver.
    pub inputs: InputSet,
    /// The other vessels within [`SafetyFilter::range`], as the channel reports them, in
    /// agent order (the team's, then the traffic ships').
    pub neighbours: &'a [NeighbourView],
    /// The static obstacles, for a USV (none for a UAV), numbered from `first_obstacle` on.
    pub obstacles: &'a [Obstacle],
    /// The number of the first obstacle: the agents and the traffic ships come before.
    pub first_obstacle: usize,
    /// The control period (s).
    pub dt: f64,
}

impl SafetyInput<'_> {
    /// Each obstacle as the vessel sees it ([`VesselState::facing`]) within `range` (m) of
    /// its position, in order.
    pub fn obstacle_views(&self, range: f64) -> impl Iterator<Item = NeighbourView> + '_ {
        let own = VesselState::new(self.own.position, self.own.velocity, self.own.heading);
        (self.obstacles.iter().enumerate())
            .map(move |(k, o)| NeighbourView::obstacle(self.first_obstacle + k, &own.facing(o)))
            .filter(move |v| (v.position - own.position).norm_squared() <= range * range)
    }
}

/// What a safety filter did at one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SafetyReport {
    /// Whether a constraint changed the command beyond what the actuators' limits alone do
    /// to it (a filter may return the nominal already brought inside its input set).
    pub active: bool,
    /// The smallest barrier value over the constraints considered (+∞ when none).
    pub min_barrier: f64,
    /// The neighbour (agent index) whose constraint has the smallest barrier value.
    pub closest: Option<usize>,
    /// How many constraints were considered.
    pub constraints: u32,
    /// Whether the constraints could not all be met (the filter then chose a fallback).
    pub infeasible: bool,
}

impl Default for SafetyReport {
    fn default() -> Self {
        Self {
            active: false,
            min_barrier: f64::INFINITY,
            closest: None,
            constraints: 0,
            infeasible: false,
        }
    }
}

/// Stage 3: sees an agent's nominal G·u and returns the one actually commanded. A USV's
/// neighbours are the other USVs, a UAV's the other UAVs (the UAVs fly above the vessels).
///
/// A filter is a function of its parameters and its input: `filter` takes `&self`, and
/// whatever working memory it needs is its [`Self::Scratch`], one per thread, so the
/// controller can filter many agents at once on the step's threads with the same result.
pub trait SafetyFilter: Sync {
    /// Whether the filter always returns the nominal command unchanged. The controller then
    /// skips it, so having no filter costs nothing.
    const PASS_THROUGH: bool = false;

    /// The working memory of one thread (`()` for none).
    type Scratch: Send + Clone + std::fmt::Debug;

    /// Working memory sized for every agent this filter knows, so filtering never allocates.
    fn scratch(&self) -> Self::Scratch;

    /// Neighbours farther than this (m) are not passed to [`Self::filter`]; 0 passes none.
    fn range(&self) -> f64 {
        0.0
    }

    /// The G·u to command instead of `input.nominal`, and a report. Must not allocate.
    fn filter(&self, input: &SafetyInput<'_>, scratch: &mut Self::Scratch) -> (Vec2, SafetyReport);
}

/// No filter: the nominal command passes unchanged.
impl SafetyFilter for () {
    const PASS_THROUGH: bool = true;

    type Scratch = ();

    fn scratch(&self) {}

    fn filter(&self, input: &SafetyInput<'_>, (): &mut ()) -> (Vec2, SafetyReport) {
        (input.nominal, SafetyReport::default())
    }
}
