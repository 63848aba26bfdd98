//! The recorder: one sample per control step, pairwise vessel distances and hull clearances,
//! encounter events and COLREGs assessments, and the CSV outputs.

use crate::body::Body;
use crate::leader::LeaderSample;
use crate::links::{self, LinkChange, LinkWatch};
use crate::metrics::{
    Accumulator, AgentAcc, ColregsSummary, CommunicationSummary, Summary, SwitchingSummary,
};
use crate::observe::{StepContext, StepObserver};
use crate::scenario::{AgentConfig, Scenario};
use petrel_apf::{ImprovedApf, PairList, PairReport, Ring, Role, Situation, VesselState, Zone};
use petrel_colregs::{AssessParams, Assessment, EncounterJudge};
use petrel_core::footprint::Footprint;
use petrel_core::obstacle::Obstacle;
use petrel_core::{Vec2, Vec3};
use petrel_formation::{AgentMeasurement, ChannelStats};
use petrel_vehicles::hull::Hull;
use rayon::prelude::*;
use std::io::{self, Write};

pub use crate::sample::AgentSample;

/// What an [`Event`] records.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EventKind {
    /// A change of ring or situation in an ordered pair.
    Encounter,
    /// The pair's hulls came to touch (clearance ≤ 0): a contact episode begins.
    HullContact,
    /// The pair's hulls are apart again: the episode ends.
    HullClear,
    /// A USV's hull came to touch an obstacle (the other is the obstacle).
    ObstacleContact,
    /// It is clear of the obstacle again.
    ObstacleClear,
    /// A link of the graph went out of the radio's range (own < other).
    LinkDown,
    /// It is within range again.
    LinkUp,
    /// No path of links within range leads from the leader to own (other = own).
    LeaderLost,
    /// A path leads to it again.
    LeaderRegained,
    /// The graph switched to one without this link (own < other).
    LinkRemoved,
    /// The graph switched to one with this link.
    LinkAdded,
}

impl EventKind {
    /// The name in `events.csv`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Encounter => "encounter",
            Self::HullContact => "hull_contact",
            Self::HullClear => "hull_clear",
            Self::ObstacleContact => "obstacle_contact",
            Self::ObstacleClear => "obstacle_clear",
            Self::LinkDown => "link_down",
            Self::LinkUp => "link_up",
            Self::LeaderLost => "leader_lost",
            Self::LeaderRegained => "leader_regained",
            Self::LinkRemoved => "link_removed",
            Self::LinkAdded => "link_added",
        }
    }
}

/// A change in a pair of USVs: of the encounter's ring or situation (an ordered pair), or of
/// hull contact (own < other); or of a USV's contact with an obstacle (the other).
#[derive(Debug, Clone, PartialEq)]
pub struct Event {
    /// What changed.
    pub kind: EventKind,
    /// Time (s).
    pub t: f64,
    /// Own vessel (agent index).
    pub own: usize,
    /// Other vessel (agent index).
    pub other: usize,
    /// Range (m).
    pub range: f64,
    /// Clearance between the two hulls (m; ≤ 0 when touching).
    pub clearance: f64,
    /// Zone of the other vessel.
    pub zone: Zone,
    /// Ring.
    pub ring: Ring,
    /// Own role.
    pub role: Role,
    /// Named situation.
    pub situation: Situation,
}

/// Up to this many USVs every pair's distance is kept as a time series (CSV columns, the
/// distance figure), and metrics use every pair; above it only pairs within r₃ are examined,
/// found through a pair list over the spatial grid, so recording stays O(agents) per step.
pub const ALL_PAIRS_MAX: usize = 16;

/// The pair list's margin, as a fraction of the range it finds pairs within: the list is
/// rebuilt once a vessel has moved half of it, so a wider skin rebuilds less often and checks
/// more pairs between builds.
const PAIR_SKIN: f64 = 0.25;

/// How much a [`Recording`] keeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Detail {
    /// Every sample of every agent (for `timeseries.csv` and figures).
    Full,
    /// Only what the summary needs, accumulated on the fly (Monte Carlo sweeps).
    Metrics,
}

impl Event {
    /// The event of `kind` with the encounter `report` and hull `clearance` (m), for own
    /// vessel `own` and the other `other` at time `t`.
    fn new(
        kind: EventKind,
        t: f64,
        (own, other): (usize, usize),
        report: &PairReport,
        clearance: f64,
    ) -> Self {
        Self {
            kind,
            t,
            own,
            other,
            range: report.geometry.range,
            clearance,
            zone: report.zone,
            ring: report.ring,
            role: report.role,
            situation: report.situation,
        }
    }
}

/// The communication graph in use at the last sample, how many times it switched, and how
/// many samples each graph was in use.
#[derive(Debug, Clone)]
struct GraphLog {
    graph: usize,
    switches: usize,
    samples: Vec<usize>,
    /// The control period (s).
    dt: f64,
}

impl GraphLog {
    fn new(scenario: &Scenario) -> Self {
        Self {
            graph: 0,
            switches: 0,
            samples: vec![0; scenario.graphs().len()],
            dt: scenario.dt(),
        }
    }
}

/// Everything recorded along a run.
#[derive(Debug, Clone)]
pub struct Recording {
    /// Agent names.
    pub names: Vec<String>,
    /// Whether each agent is a UAV.
    pub is_uav: Vec<bool>,
    /// Indices of the USVs.
    pub usvs: Vec<usize>,
    /// The traffic ships' names; ship k is vessel `names.len() + k` in pairs and events.
    pub traffic_names: Vec<String>,
    /// Every vessel whose pairs are examined: the USVs, then the traffic ships.
    pub vessels: Vec<usize>,
    /// `times.len() × traffic_names.len()` traffic states ([`Detail::Full`] only).
    pub traffic: Vec<VesselState>,
    /// Each vessel's collision radius r₁ under the hand-point criterion (m): half of d_c
    /// for a USV, a traffic ship's own radius.
    radii: Vec<f64>,
    /// The vessel pairs (i < j, vessel indices) whose distances are kept as time series: all
    /// of them up to [`ALL_PAIRS_MAX`] vessels, none above.
    pub pairs: Vec<(usize, usize)>,
    /// Sample times (s).
    pub times: Vec<f64>,
    /// Leader samples.
    pub leader: Vec<LeaderSample>,
    /// `times.len() × names.len()` agent samples, row-major ([`Detail::Full`] only).
    pub agents: Vec<AgentSample>,
    /// `times.len() × pairs.len()` hand-point distances (m).
    pub distances: Vec<f64>,
    /// `times.len() × usvs.len()` clearances from each USV's hull to the nearest obstacle (m;
    /// ≤ 0 when touching; empty without obstacles).
    pub obstacle_clearances: Vec<f64>,
    /// `times.len() × pairs.len()` hull clearances (m; ≤ 0 when touching).
    pub clearances: Vec<f64>,
    /// Encounter and hull contact events ([`Detail::Full`] only; [`Self::event_count`] counts
    /// the encounter events either way).
    pub events: Vec<Event>,
    /// How many encounter events were logged.
    event_count: usize,
    /// Collision distance d_c = 2r₁ (m).
    pub collision_distance: f64,
    /// The metrics, accumulated at every sample.
    pub metrics: Accumulator,
    detail: Detail,
    classifier: ImprovedApf,
    /// The pairs of vessels (by place in `vessels`) that may be within the larger of r₃ and
    /// `hull_range`, kept until one has moved half the skin ([`PAIR_SKIN`] of that range).
    pair_list: PairList,
    /// Each agent's hull (`None` for a UAV).
    hulls: Vec<Option<Hull>>,
    /// The static obstacles, numbered after the agents and the traffic ships, and their names.
    obstacles: Vec<Obstacle>,
    obstacle_names: Vec<String>,
    /// (USV, obstacle index) of the hulls touching an obstacle, sorted ([`Detail::Full`]).
    aground: Vec<(usize, usize)>,
    /// The graph's links under a limited radio range (`None` when unlimited).
    links: Option<LinkWatch>,
    /// The communication graph in use, and how it switched.
    graphs: GraphLog,
    /// What the channel has carried, at the last sample (`None` for the ideal channel).
    channel: Option<ChannelStats>,
    /// Every agent's position at the current sample (for the links).
    positions: Vec<Vec2>,
    /// The time (s) of the sample observed and not yet settled, and the first obstacle's
    /// vessel number.
    settling: Option<(f64, usize)>,
    /// Each vessel's footprint at the current sample (agents, then traffic; `None` for a UAV).
    footprints: Vec<Option<Footprint>>,
    /// Vessels farther apart than this (m) cannot touch: twice the largest reach of a
    /// footprint from the point the pair search uses (a hull's hand point, a ship's centre).
    hull_range: f64,
    /// Pairs (i < j) within `hull_range` at the current sample.
    near: Vec<(usize, usize)>,
    /// One COLREGs judge per ordered pair of a USV and another vessel (fleets up to
    /// [`ALL_PAIRS_MAX`] vessels).
    judges: Vec<((usize, usize), EncounterJudge)>,
    /// Encounters that have ended: (own, other, assessment).
    assessed: Vec<(usize, usize, Assessment)>,
    /// The assessment's parameters.
    colregs: AssessParams,
    /// Pairs (i < j) whose hulls touched at the last sample, sorted ([`Detail::Full`] only,
    /// for the contact events).
    touching: Vec<(usize, usize)>,
    /// The same at the current sample.
    touching_now: Vec<(usize, usize)>,
    /// Pairs inside r₃ at the last sample with their ring and situation, sorted by pair: a
    /// vector rather than a map, so that pairs coming and going reuse its room and a
    /// recorded step allocates nothing once the crowd has formed.
    last: Vec<((usize, usize), (Ring, Situation))>,
    /// The same at this sample, merged from `last` and `seen` in one pass (inserting into
    /// `last` moved its tail at every pair that came into r₃).
    next_last: Vec<((usize, usize), (Ring, Situation))>,
    seen: Vec<(usize, usize)>,
    /// Pairs that left r₃ this sample.
    gone: Vec<(usize, usize)>,
    /// Every body's x₁, x₂, ψ at the current sample, as measured for the controller: the
    /// hand point costs a sine and a cosine, and a crowded sample would otherwise recompute it
    /// for every pair.
    states: Vec<VesselState>,
    /// Work of the current sample done ahead of the serial bookkeeping.
    ahead: Ahead,
}

/// What a sample computes before its serial bookkeeping: every agent's sample, and on
/// several threads the hull clearance of each pair in `near` and the ring and situation of
/// each pair in `seen` (on one, these are computed as used).
#[derive(Debug, Clone, Default)]
struct Ahead {
    /// Whether the step ran on several threads ([`StepContext::threads`]).
    parallel: bool,
    samples: Vec<AgentSample>,
    near_clearances: Vec<f64>,
    encounters: Vec<(Ring, Situation)>,
}

impl Ahead {
    /// Room for `agents` samples and `pairs` pairs.
    fn new(agents: usize, pairs: usize) -> Self {
        Self {
            parallel: false,
            samples: vec![AgentSample::default(); agents],
            near_clearances: Vec::with_capacity(pairs),
            encounters: Vec::with_capacity(pairs),
        }
    }
}

impl Summary {
    /// The summary of a finished recording: its metrics and how many encounter events it
    /// logged.
    pub fn of(rec: &Recording, scenario: &str, avoidance: &str, duration: f64) -> Self {
        let colregs = ColregsSummary::of(&rec.assessments(), &rec.colregs);
        let mut summary =
            rec.metrics
                .summary(rec.event_count, colregs, scenario, avoidance, duration);
        summary.communication = rec.communication();
        summary.switching = rec.switching();
        summary
    }
}

/// The recorder's pair list for vessels of collision radius `half` (m) within `range` (m) of
/// each other, with room for as many pairs as fit within its reach with no two closer than
/// 2·`half` (as `Recording::new` counts them), never more than there are pairs; none for a
/// small fleet, which has no list.
fn pair_list(range: f64, half: f64, vessels: usize) -> PairList {
    let reach = range * (1.0 + PAIR_SKIN);
    let around = (((reach + half) / half).powi(2) as usize).saturating_sub(1);
    let room = if vessels <= ALL_PAIRS_MAX {
        0
    } else {
        around.min(vessels).saturating_mul(vessels) / 2
    };
    PairList::new(range, PAIR_SKIN * range).with_room(room)
}

impl Recording {
    /// An empty recording for `scenario`, with room for every step it keeps.
    pub fn new(scenario: &Scenario, detail: Detail) -> Self {
        let names: Vec<String> = scenario
            .agents()
            .iter()
            .map(|a| a.name().to_string())
            .collect();
        let is_uav: Vec<bool> = scenario.agents().iter().map(AgentConfig::is_uav).collect();
        let usvs: Vec<usize> = (0..names.len()).filter(|&i| !is_uav[i]).collect();
        let n = names.len();
        let ships = scenario.traffic();
        let vessels: Vec<usize> = usvs.iter().copied().chain(n..n + ships.len()).collect();
        let mut pairs = Vec::new();
        if vessels.len() <= ALL_PAIRS_MAX {
            for (a, &i) in vessels.iter().enumerate() {
                for &j in &vessels[a + 1..] {
                    pairs.push((i, j));
                }
            }
        }
        // Only a full recording keeps time series.
        let steps = if detail == Detail::Full {
            scenario.steps()
        } else {
            0
        };
        let params = scenario.avoidance_params();
        let hulls: Vec<Option<Hull>> = scenario
            .agents()
            .iter()
            .map(|a| a.hull().map(|(hull, _)| hull))
            .collect();
        // How far a footprint reaches from the point the pair search uses: the hand point of
        // a hull, the centre of a traffic ship's disc.
        let reach = scenario
            .agents()
            .iter()
            .filter_map(AgentConfig::hull)
            .map(|(hull, l)| hull.reach(l))
            .chain(ships.iter().map(|s| s.radius))
            .fold(0.0, f64::max);
        let hull_range = 2.0 * reach;
        let half = params.collision_distance() / 2.0;
        let radii = (0..n)
            .map(|_| half)
            .chain(ships.iter().map(|s| s.radius))
            .collect();
        // Room for every ordered pair a sample can see inside r₃ or within reach of touching
        // hulls: all of them in a small fleet; in a large one as many per vessel as fit
        // within the larger range R of it with no pair closer than d_c (discs of d_c/2 inside
        // one of R + d_c/2: 29 at the defaults, R = 2.255 m). A crowd that collides may still
        // grow it.
        let around =
            (((params.r3.max(hull_range) + half) / half).powi(2) as usize).saturating_sub(1);
        let tracked = if vessels.len() <= ALL_PAIRS_MAX {
            vessels.len() * vessels.len().saturating_sub(1)
        } else {
            around * vessels.len()
        };
        Self {
            agents: Vec::with_capacity(steps * names.len()),
            distances: Vec::with_capacity(steps * pairs.len()),
            clearances: Vec::with_capacity(steps * pairs.len()),
            obstacle_clearances: Vec::new(),
            times: Vec::with_capacity(steps),
            leader: Vec::with_capacity(steps),
            events: Vec::new(),
            event_count: 0,
            collision_distance: scenario.avoidance_params().collision_distance(),
            metrics: Accumulator::new(scenario),
            detail,
            classifier: scenario.classifier(),
            pair_list: pair_list(params.r3.max(hull_range), half, vessels.len()),
            hulls,
            obstacles: scenario.obstacles().into_iter().map(|(_, o)| o).collect(),
            obstacle_names: scenario.obstacles().into_iter().map(|(n, _)| n).collect(),
            aground: Vec::new(),
            links: LinkWatch::of(scenario),
            graphs: GraphLog::new(scenario),
            channel: None,
            positions: Vec::with_capacity(n),
            settling: None,
            footprints: Vec::with_capacity(scenario.agents().len()),
            hull_range,
            near: Vec::with_capacity(tracked),
            touching: Vec::new(),
            touching_now: Vec::new(),
            // The team's conduct is judged: own vessel a USV, the other any vessel.
            judges: pairs
                .iter()
                .flat_map(|&(i, j)| [(i, j), (j, i)])
                .filter(|&(own, _)| own < n)
                .map(|pair| (pair, EncounterJudge::new(*scenario.colregs_params())))
                .collect(),
            assessed: Vec::new(),
            colregs: *scenario.colregs_params(),
            last: Vec::with_capacity(tracked),
            next_last: Vec::with_capacity(tracked),
            seen: Vec::with_capacity(tracked),
            gone: Vec::with_capacity(tracked),
            states: Vec::with_capacity(n + ships.len()),
            ahead: Ahead::new(n, tracked),
            traffic_names: ships.iter().map(|s| s.name.clone()).collect(),
            traffic: Vec::with_capacity(steps * ships.len()),
            radii,
            names,
            is_uav,
            usvs,
            vessels,
            pairs,
        }
    }

    /// The number of samples.
    pub fn len(&self) -> usize {
        self.times.len()
    }

    /// Whether nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    /// The name of vessel `i`: an agent's, or for i ≥ the agents' count a traffic ship's.
    pub fn name(&self, i: usize) -> &str {
        let (n, s) = (self.names.len(), self.traffic_names.len());
        match i {
            _ if i < n => &self.names[i],
            _ if i < n + s => &self.traffic_names[i - n],
            _ => &self.obstacle_names[i - n - s],
        }
    }

    /// The controlled point of vessel or agent `i` (an agent index, or the agents' count plus
    /// a traffic ship's) at sample `k` (m; [`Detail::Full`] only).
    pub fn position(&self, k: usize, i: usize) -> Vec2 {
        match i.checked_sub(self.names.len()) {
            None => self.agent(k, i).position,
            Some(s) => self.traffic_at(k, s).position,
        }
    }

    /// The static obstacles, with their names.
    pub fn obstacles(&self) -> impl Iterator<Item = (&str, &Obstacle)> {
        self.obstacle_names
            .iter()
            .map(String::as_str)
            .zip(&self.obstacles)
    }

    /// Traffic ship `s` at sample `k`.
    pub fn traffic_at(&self, k: usize, s: usize) -> &VesselState {
        &self.traffic[k * self.traffic_names.len() + s]
    }

    /// Agent `i` at sample `k`.
    pub fn agent(&self, k: usize, i: usize) -> &AgentSample {
        &self.agents[k * self.names.len() + i]
    }

    /// Pair `p`'s hand-point distance at sample `k` (m).
    pub fn distance(&self, k: usize, p: usize) -> f64 {
        self.distances[k * self.pairs.len() + p]
    }

    /// Pair `p`'s hull clearance at sample `k` (m; ≤ 0 when touching).
    pub fn clearance_at(&self, k: usize, p: usize) -> f64 {
        self.clearances[k * self.pairs.len() + p]
    }
}

impl StepObserver for Recording {
    /// Takes one sample.
    fn observe(&mut self, step: &StepContext<'_>) {
        let StepContext {
            t,
            leader,
            bodies,
            measurements,
            traffic,
            ..
        } = *step;
        let full = self.detail == Detail::Full;
        if full {
            self.times.push(t);
            self.leader.push(*leader);
            self.traffic.extend_from_slice(traffic);
        }
        self.metrics.begin_sample(t);
        // The agents' states are written as they are sampled (on the step's threads, each
        // where its measurement is read anyway); traffic ships are vessels `names.len()` on.
        let still = VesselState::new(Vec2::zeros(), Vec2::zeros(), 0.0);
        self.states.resize(measurements.len(), still);
        self.ahead.parallel = step.threads > 1;
        self.sample_agents(step);
        self.states.extend_from_slice(traffic);
        for (i, c) in step.commands.iter().enumerate() {
            self.metrics.safety(t, i, &c.safety);
        }
        if full {
            self.agents.extend_from_slice(&self.ahead.samples);
        }
        let ships = traffic.iter().zip(&self.radii[self.names.len()..]);
        self.footprints.truncate(bodies.len());
        self.footprints.extend(ships.map(|(s, &r)| {
            let bow = Vec2::new(s.heading.cos(), s.heading.sin());
            Some(Footprint::capsule(s.position, bow, 2.0 * r, 2.0 * r))
        }));
        if full {
            for &(i, j) in &self.pairs {
                self.distances
                    .push((self.states[i].position - self.states[j].position).norm());
                self.clearances.push(self.clearance(i, j));
            }
        }
        self.channel = step.channel;
        self.examine_graph(t, step.scenario, step.graph);
        if self.links.is_some() {
            self.positions.clear();
            self.positions
                .extend(measurements.iter().map(|m| m.position));
        }
        self.settling = Some((t, self.names.len() + traffic.len()));
    }

    /// The links, the obstacles, the pairs and the encounters' judges at the sample
    /// [`Self::observe`] took: its own copies only, so the plants may advance meanwhile.
    fn settle(&mut self) {
        let Some((t, first_obstacle)) = self.settling.take() else {
            return;
        };
        self.examine_links(t);
        // Before the pairs, which end the metrics' sample.
        self.examine_obstacles(t, first_obstacle);
        self.examine_pairs(t);
        for k in 0..self.judges.len() {
            let (i, j) = self.judges[k].0;
            let clearance = self.clearance(i, j);
            let (states, judge) = (&self.states, &mut self.judges[k].1);
            if let Some(a) = judge.sample(t, &states[i], &states[j], Some(clearance)) {
                self.assessed.push((i, j, a));
            }
        }
    }
}

impl Recording {
    /// A switch of the communication graph to `graph`: the links it removed and added, as
    /// events.
    fn examine_graph(&mut self, t: f64, scenario: &Scenario, graph: usize) {
        let log = &mut self.graphs;
        log.samples[graph] += 1;
        if graph == log.graph {
            return;
        }
        let (before, after) = (&scenario.graphs()[log.graph], &scenario.graphs()[graph]);
        log.graph = graph;
        log.switches += 1;
        if let Some(watch) = &mut self.links {
            watch.use_graph(after);
        }
        if self.detail != Detail::Full {
            return;
        }
        let (before, after) = (links::pairs(before), links::pairs(after));
        let removed = before.iter().filter(|p| after.binary_search(p).is_err());
        let added = after.iter().filter(|p| before.binary_search(p).is_err());
        let changes = (removed.map(|&p| (EventKind::LinkRemoved, p)))
            .chain(added.map(|&p| (EventKind::LinkAdded, p)));
        for (kind, pair) in changes {
            let r = self
                .classifier
                .pair(&self.states[pair.0], &self.states[pair.1]);
            self.events.push(Event::new(kind, t, pair, &r, f64::NAN));
        }
    }

    /// How often the communication graph switched, and how long each was in use (`None`
    /// for a fixed graph).
    pub fn switching(&self) -> Option<SwitchingSummary> {
        let log = &self.graphs;
        (log.samples.len() > 1).then(|| SwitchingSummary {
            switches: log.switches,
            time_in_graph_s: log.samples.iter().map(|&k| k as f64 * log.dt).collect(),
        })
    }

    /// The graph's links under the radio's range at `t`, from the positions that
    /// [`StepObserver::observe`] kept: link and leader-reach events.
    fn examine_links(&mut self, t: f64) {
        let Some(watch) = &mut self.links else {
            return;
        };
        let (states, classifier, events) = (&self.states, &self.classifier, &mut self.events);
        let full = self.detail == Detail::Full;
        watch.update(&self.positions, |change| {
            let (kind, pair) = match change {
                LinkChange::Down(i, j) => (EventKind::LinkDown, (i, j)),
                LinkChange::Up(i, j) => (EventKind::LinkUp, (i, j)),
                LinkChange::LeaderLost(i) => (EventKind::LeaderLost, (i, i)),
                LinkChange::LeaderRegained(i) => (EventKind::LeaderRegained, (i, i)),
            };
            if full {
                let r = classifier.pair(&states[pair.0], &states[pair.1]);
                events.push(Event::new(kind, t, pair, &r, f64::NAN));
            }
        });
    }

    /// What the channel carried, and how often the graph switched (`None` for the ideal
    /// channel).
    pub fn communication(&self) -> Option<CommunicationSummary> {
        self.channel.map(|c| CommunicationSummary {
            delivered_fraction: c.delivered_fraction(),
            mean_age_s: c.mean_age(),
            packets: c.packets,
            link_changes: self.links.as_ref().map_or(0, LinkWatch::changes),
        })
    }

    /// Each USV hull's clearance to each obstacle (numbered from `first_obstacle`): metrics,
    /// the nearest one's time series, and contact events.
    fn examine_obstacles(&mut self, t: f64, first_obstacle: usize) {
        let full = self.detail == Detail::Full;
        for i in 0..self.names.len() {
            let Some(footprint) = self.footprints[i] else {
                continue;
            };
            let mut nearest = f64::INFINITY;
            for k in 0..self.obstacles.len() {
                let obstacle = &self.obstacles[k];
                let clearance = obstacle.clearance(&footprint);
                nearest = nearest.min(clearance);
                self.metrics.obstacle(t, i, first_obstacle + k, clearance);
                if !full {
                    continue;
                }
                let touching = self.aground.binary_search(&(i, k));
                let kind = match (clearance <= 0.0, touching) {
                    (true, Err(at)) => {
                        self.aground.insert(at, (i, k));
                        EventKind::ObstacleContact
                    }
                    (false, Ok(at)) => {
                        self.aground.remove(at);
                        EventKind::ObstacleClear
                    }
                    _ => continue,
                };
                // The report of the nearest shore point, as the avoidance law sees it.
                let own = self.states[i];
                let (point, _) = self.obstacles[k].nearest(&own.position);
                let shore = VesselState::new(point, Vec2::zeros(), own.heading);
                let r = self.classifier.pair(&own, &shore);
                self.events
                    .push(Event::new(kind, t, (i, first_obstacle + k), &r, clearance));
            }
            if full && !self.obstacles.is_empty() {
                self.obstacle_clearances.push(nearest);
            }
        }
    }

    /// Into `seen`, every ordered vessel pair within r₃, and into `near`, every pair (i < j)
    /// within `hull_range`, both sorted (all pairs for small fleets). Whether the fleet is
    /// small.
    fn find_pairs(&mut self) -> bool {
        let (r3, hull_range) = (self.classifier.params().r3, self.hull_range);
        let small = self.vessels.len() <= ALL_PAIRS_MAX;
        let states = &self.states;
        self.seen.clear();
        self.near.clear();
        if small {
            for &i in &self.vessels {
                for &j in &self.vessels {
                    if i != j {
                        self.seen.push((i, j));
                    }
                    if i < j {
                        self.near.push((i, j));
                    }
                }
            }
        } else {
            let vessels = &self.vessels;
            self.pair_list
                .update(vessels.iter().map(|&i| states[i].position));
            // Each pair once, from its lower index (`vessels` is in index order): the
            // distance is symmetric to the bit, and both lists are sorted afterwards.
            for &(a, b) in self.pair_list.candidates() {
                let (i, j) = (vessels[a], vessels[b]);
                let d = (states[j].position - states[i].position).norm();
                if d <= r3 {
                    self.seen.push((i, j));
                    self.seen.push((j, i));
                }
                if d <= hull_range {
                    self.near.push((i, j));
                }
            }
            // No two pairs are equal, so the sorts' order is the one order, on any thread.
            if self.ahead.parallel {
                self.seen.par_sort_unstable();
                self.near.par_sort_unstable();
            } else {
                self.seen.sort_unstable();
                self.near.sort_unstable();
            }
        }
        small
    }

    /// The hull clearance of every pair in `near` for the metrics, and with
    /// [`Detail::Full`] the start and end of each contact for the event log.
    fn examine_hulls(&mut self, t: f64) {
        let full = self.detail == Detail::Full;
        self.touching_now.clear();
        let ahead = &mut self.ahead;
        ahead.near_clearances.clear();
        if ahead.parallel {
            let (near, footprints) = (&self.near, &self.footprints);
            let each = (near.par_iter().with_min_len(PAIRS_PER_TASK))
                .map(|&(i, j)| clearance_between(footprints, i, j));
            ahead.near_clearances.par_extend(each);
        }
        for k in 0..self.near.len() {
            let (i, j) = self.near[k];
            let clearance = match self.ahead.near_clearances.get(k) {
                Some(&c) => c,
                None => self.clearance(i, j),
            };
            self.metrics.hulls(t, i, j, clearance);
            if full && clearance <= 0.0 {
                self.touching_now.push((i, j));
                if self.touching.binary_search(&(i, j)).is_err() {
                    self.hull_event(EventKind::HullContact, t, (i, j));
                }
            }
        }
        if full {
            for k in 0..self.touching.len() {
                let pair = self.touching[k];
                if self.touching_now.binary_search(&pair).is_err() {
                    self.hull_event(EventKind::HullClear, t, pair);
                }
            }
            std::mem::swap(&mut self.touching, &mut self.touching_now);
        }
    }

    /// Every ordered vessel pair (USVs and traffic) within r₃ (all pairs for small fleets): distances for the
    /// metrics, and ring or situation changes for the event log. A pair that leaves r₃ is
    /// logged once as safe. Then the hulls of the pairs within reach of touching.
    fn examine_pairs(&mut self, t: f64) {
        let small = self.find_pairs();
        self.examine_hulls(t);
        let ahead = &mut self.ahead;
        ahead.encounters.clear();
        if ahead.parallel {
            let (seen, states, classifier) = (&self.seen, &self.states, &self.classifier);
            let each = (seen.par_iter().with_min_len(PAIRS_PER_TASK))
                .map(|&(i, j)| classifier.ring_and_situation(&states[i], &states[j]));
            ahead.encounters.par_extend(each);
        }
        // `last` and `seen` are both sorted by pair: walked together, the pairs of `last`
        // passed over are those out of `seen`.
        let mut old = 0;
        self.next_last.clear();
        self.gone.clear();
        for k in 0..self.seen.len() {
            let (i, j) = self.seen[k];
            while self.last.get(old).is_some_and(|e| e.0 < (i, j)) {
                self.pass_over(small, old);
                old += 1;
            }
            let before = match self.last.get(old) {
                Some(&(pair, was)) if pair == (i, j) => {
                    old += 1;
                    Some(was)
                }
                _ => None,
            };
            let (own, other) = (&self.states[i], &self.states[j]);
            if i < j {
                let d = (own.position - other.position).norm();
                self.metrics.pair(t, i, j, d, self.radii[i] + self.radii[j]);
            }
            let now = match self.ahead.encounters.get(k) {
                Some(&now) => now,
                None => self.classifier.ring_and_situation(own, other),
            };
            let ring = now.0;
            // Pairs that come into view already safe are not news.
            if before != Some(now) && !(before.is_none() && ring == Ring::Safe) {
                self.encounter_event(t, (i, j));
            }
            if ring != Ring::Safe {
                self.next_last.push(((i, j), now));
            }
        }
        for k in old..self.last.len() {
            self.pass_over(small, k);
        }
        std::mem::swap(&mut self.last, &mut self.next_last);
        // Pairs tracked before but out of range now have left the detection radius (none
        // when every pair is examined).
        for k in 0..self.gone.len() {
            self.encounter_event(t, self.gone[k]);
        }
        self.metrics.end_sample();
    }

    /// The pair `last[k]`, which this sample did not see: with every pair examined (`small`)
    /// it stays as it was; otherwise it has left r₃.
    fn pass_over(&mut self, small: bool, k: usize) {
        if small {
            self.next_last.push(self.last[k]);
        } else {
            self.gone.push(self.last[k].0);
        }
    }

    /// Counts an encounter event of the ordered pair at time `t`, and keeps it with
    /// [`Detail::Full`], with the pair's whole report (only then is it needed).
    fn encounter_event(&mut self, t: f64, (i, j): (usize, usize)) {
        self.event_count += 1;
        if self.detail == Detail::Full {
            let r = self.classifier.pair(&self.states[i], &self.states[j]);
            let clearance = self.clearance(i, j);
            self.events
                .push(Event::new(EventKind::Encounter, t, (i, j), &r, clearance));
        }
    }

    /// Logs a hull contact event of the pair (i < j) at time `t`.
    fn hull_event(&mut self, kind: EventKind, t: f64, (i, j): (usize, usize)) {
        let r = self.classifier.pair(&self.states[i], &self.states[j]);
        self.events
            .push(Event::new(kind, t, (i, j), &r, self.clearance(i, j)));
    }

    /// Every encounter's assessment so far, those still under way judged as they stand:
    /// (own, other, assessment), in order of onset, then of pair.
    pub fn assessments(&self) -> Vec<(usize, usize, Assessment)> {
        let mut all = self.assessed.clone();
        all.extend(
            self.judges
                .iter()
                .filter_map(|&((i, j), ref judge)| judge.clone().finish().map(|a| (i, j, a))),
        );
        all.sort_by(|a, b| {
            a.2.onset_t
                .total_cmp(&b.2.onset_t)
                .then((a.0, a.1).cmp(&(b.0, b.1)))
        });
        all
    }

    /// Writes the COLREGs assessment, one row per vessel and encounter.
    ///
    /// # Errors
    /// I/O errors of `w`.
    pub fn write_encounters_csv(&self, w: &mut impl Write) -> io::Result<()> {
        writeln!(
            w,
            "own,other,situation,rules,onset_t_s,onset_range_m,cpa_m,cpa_t_s,\
             min_hull_clearance_m,manoeuvre_t_s,direction,course_change_deg,speed_change,\
             apparent,compliant,score,reasons"
        )?;
        for (i, j, a) in self.assessments() {
            let m = a.manoeuvre.as_ref();
            let or_empty = |v: Option<String>| v.unwrap_or_default();
            writeln!(
                w,
                "{},{},{:?},\"{}\",{},{},{},{},{},{},{},{},{},{},{},{},\"{}\"",
                self.name(i),
                self.name(j),
                a.situation,
                a.verdict.rules,
                a.onset_t,
                a.onset_range,
                a.cpa,
                a.cpa_t,
                or_empty(a.min_clearance.map(|c| c.to_string())),
                or_empty(m.map(|m| m.t.to_string())),
                or_empty(m.map(|m| m.direction.name().to_string())),
                or_empty(m.map(|m| m.course_change_deg.to_string())),
                or_empty(m.map(|m| m.speed_change.to_string())),
                or_empty(m.map(|m| m.apparent.to_string())),
                a.verdict.compliant,
                a.score,
                a.verdict.reasons.join("; ")
            )?;
        }
        Ok(())
    }

    /// The clearance between USVs `i` and `j`'s hulls at the current sample (m).
    fn clearance(&self, i: usize, j: usize) -> f64 {
        clearance_between(&self.footprints, i, j)
    }

    /// Every agent's sample at this step (into `ahead.samples` when the run keeps them) and
    /// footprint (into the first `footprints`), and what each sample adds to its agent's
    /// metrics (on the step's threads when there are several: read back on another thread,
    /// the samples cost more than the metrics).
    fn sample_agents(&mut self, step: &StepContext<'_>) {
        /// An agent's index, sample, metrics, footprint and hull, body, and state with the
        /// measurement it is taken from.
        type Agent<'a> = (
            usize,
            (
                (
                    (
                        (&'a mut AgentSample, &'a mut AgentAcc),
                        (&'a mut Option<Footprint>, &'a Option<Hull>),
                    ),
                    &'a Body,
                ),
                (&'a mut VesselState, &'a AgentMeasurement),
            ),
        );
        let StepContext {
            t,
            leader,
            altitude_reference: altitude,
            bodies,
            measurements,
            disturbances,
            commands,
            offsets,
            applied,
            ..
        } = *step;
        let is_uav = &self.is_uav;
        let keep = self.detail == Detail::Full;
        let (rules, metrics) = self.metrics.agents_mut();
        let sample = |(i, ((((s, m), (f, hull)), b), (state, measured))): Agent<'_>| {
            let (z, vz) = b.altitude().map_or((0.0, 0.0), |a| (a.z, a.vz));
            let AgentMeasurement {
                position,
                velocity,
                heading,
                ..
            } = *measured;
            *state = VesselState::new(position, velocity, heading);
            // The calls first: with one among the fields, the sample was built aside and
            // copied over (a fifth of the recorder's time). Built on the stack, it is stored
            // only when the run keeps its samples: written out at every step, a metrics-only
            // run's 300-byte samples cost 1.5 ms of a 1000-agent, 2 s run. The footprint is
            // made here too, while the body is in cache (a pass of its own cost 0.8 ms on two
            // threads). The true lumped term is taken only where it is read: by a kept sample,
            // or by the metrics after the observer's transient (before, a 1000-USV, 2 s run
            // spent 2 % of its instructions on values nobody read).
            let lumped = if keep || rules.reads_lumped(t) {
                b.lumped(t, &disturbances[i])
            } else {
                Vec2::zeros()
            };
            let centre = b.centre();
            let body_velocity = b.body_velocity().unwrap_or_else(Vec3::zeros);
            let built = AgentSample {
                position,
                velocity,
                heading,
                body_velocity,
                z,
                vz,
                z_ref: if is_uav[i] { altitude.c_p } else { 0.0 },
                error: position - leader.position - offsets[i],
                velocity_error: velocity - leader.velocity,
                command: commands[i],
                applied: applied[i].xy,
                applied_vertical: applied[i].vertical,
                limited: applied[i].limited,
                lumped,
                centre,
            };
            rules.add(m, t, is_uav[i], &built);
            if keep {
                *s = built;
            }
            *f = hull.map(|h| h.footprint_at(centre, b.heading_sin_cos()));
        };
        self.footprints.resize(bodies.len(), None);
        let (samples, footprints, hulls, states) = (
            &mut self.ahead.samples,
            &mut self.footprints[..bodies.len()],
            &self.hulls,
            &mut self.states,
        );
        if self.ahead.parallel {
            let run = bodies.len().div_ceil(step.threads);
            let outlines = footprints.par_iter_mut().zip(hulls);
            let agents = (samples.par_iter_mut().zip(metrics).zip(outlines))
                .zip(bodies)
                .zip(states.par_iter_mut().zip(measurements));
            agents.enumerate().with_min_len(run).for_each(sample);
        } else {
            let outlines = footprints.iter_mut().zip(hulls);
            let agents = (samples.iter_mut().zip(metrics).zip(outlines))
                .zip(bodies)
                .zip(states.iter_mut().zip(measurements));
            agents.enumerate().for_each(sample);
        }
    }

    /// How many encounter events were logged (also with [`Detail::Metrics`], which keeps
    /// none).
    pub fn event_count(&self) -> usize {
        self.event_count
    }

    /// The CSV header: every column with its unit.
    pub fn header(&self) -> Vec<String> {
        let mut h = vec![
            "t_s".to_string(),
            "leader_x_m".into(),
            "leader_y_m".into(),
            "leader_vx_m_s".into(),
            "leader_vy_m_s".into(),
        ];
        for (i, n) in self.names.iter().enumerate() {
            let mut col = |s: &str| h.push(format!("{n}_{s}"));
            for s in ["x_m", "y_m", "vx_m_s", "vy_m_s", "heading_rad"] {
                col(s);
            }
            if self.is_uav[i] {
                for s in ["z_m", "vz_m_s", "z_ref_m"] {
                    col(s);
                }
            } else {
                for s in ["surge_m_s", "sway_m_s", "yaw_rate_rad_s"] {
                    col(s);
                }
            }
            for s in [
                "ex_m", "ey_m", "evx_m_s", "evy_m_s", "e1x_m", "e1y_m", "e2x_m_s", "e2y_m_s",
            ] {
                col(s);
            }
            if self.is_uav[i] {
                for s in [
                    "ux_n",
                    "uy_n",
                    "uz_n",
                    "ux_applied_n",
                    "uy_applied_n",
                    "uz_applied_n",
                ] {
                    col(s);
                }
            } else {
                for s in ["tau_u_n", "tau_r_nm", "tau_u_applied_n", "tau_r_applied_nm"] {
                    col(s);
                }
            }
            for s in [
                "fhat_x_m_s2",
                "fhat_y_m_s2",
                "f_x_m_s2",
                "f_y_m_s2",
                "aca_x_m_s2",
                "aca_y_m_s2",
            ] {
                col(s);
            }
        }
        for name in &self.traffic_names {
            for s in ["x_m", "y_m", "vx_m_s", "vy_m_s", "heading_rad"] {
                h.push(format!("{name}_{s}"));
            }
        }
        for &(i, j) in &self.pairs {
            h.push(format!("d_{}_{}_m", self.name(i), self.name(j)));
        }

        for &(i, j) in &self.pairs {
            h.push(format!(
                "hull_clearance_{}_{}_m",
                self.name(i),
                self.name(j)
            ));
        }
        if !self.obstacles.is_empty() {
            for &i in &self.usvs {
                h.push(format!("obstacle_clearance_{}_m", self.names[i]));
            }
        }
        h
    }

    /// Writes the time series as CSV: the header, then one row per control sample.
    /// Numbers use Rust's shortest round-trip formatting, so output is reproducible bit for bit.
    ///
    /// # Errors
    /// I/O errors of `w`.
    pub fn write_csv(&self, w: &mut impl Write) -> io::Result<()> {
        writeln!(w, "{}", self.header().join(","))?;
        let mut row: Vec<f64> = Vec::new();
        for k in 0..self.len() {
            row.clear();
            let l = &self.leader[k];
            row.extend([
                self.times[k],
                l.position.x,
                l.position.y,
                l.velocity.x,
                l.velocity.y,
            ]);
            for i in 0..self.names.len() {
                let a = self.agent(k, i);
                let c = &a.command;
                row.extend([
                    a.position.x,
                    a.position.y,
                    a.velocity.x,
                    a.velocity.y,
                    a.heading,
                ]);
                if self.is_uav[i] {
                    row.extend([a.z, a.vz, a.z_ref]);
                } else {
                    row.extend(a.body_velocity.iter().copied());
                }
                row.extend([
                    a.error.x,
                    a.error.y,
                    a.velocity_error.x,
                    a.velocity_error.y,
                    c.e1.x,
                    c.e1.y,
                    c.e2.x,
                    c.e2.y,
                ]);
                row.extend([c.input.x, c.input.y]);
                if self.is_uav[i] {
                    row.push(c.vertical);
                }
                row.extend([a.applied.x, a.applied.y]);
                if self.is_uav[i] {
                    row.push(a.applied_vertical);
                }
                row.extend([
                    c.lumped_estimate.x,
                    c.lumped_estimate.y,
                    a.lumped.x,
                    a.lumped.y,
                    c.avoidance.x,
                    c.avoidance.y,
                ]);
            }
            for s in 0..self.traffic_names.len() {
                let ship = self.traffic_at(k, s);
                row.extend([
                    ship.position.x,
                    ship.position.y,
                    ship.velocity.x,
                    ship.velocity.y,
                    ship.heading,
                ]);
            }
            let p = self.pairs.len();
            row.extend_from_slice(&self.distances[k * p..(k + 1) * p]);
            row.extend_from_slice(&self.clearances[k * p..(k + 1) * p]);
            if !self.obstacles.is_empty() {
                let u = self.usvs.len();
                row.extend_from_slice(&self.obstacle_clearances[k * u..(k + 1) * u]);
            }
            let mut first = true;
            for v in &row {
                if !first {
                    w.write_all(b",")?;
                }
                first = false;
                write!(w, "{v}")?;
            }
            w.write_all(b"\n")?;
        }
        Ok(())
    }

    /// Writes the encounter events as CSV.
    ///
    /// # Errors
    /// I/O errors of `w`.
    pub fn write_events_csv(&self, w: &mut impl Write) -> io::Result<()> {
        writeln!(
            w,
            "t_s,event,own,other,range_m,hull_clearance_m,zone,ring,role,situation,colregs_rules"
        )?;
        for e in &self.events {
            writeln!(
                w,
                "{},{},{},{},{},{},{:?},{:?},{:?},{:?},\"{}\"",
                e.t,
                e.kind.name(),
                self.name(e.own),
                self.name(e.other),
                e.range,
                // None for an event that is not about hulls (a link's).
                if e.clearance.is_finite() {
                    e.clearance.to_string()
                } else {
                    String::new()
                },
                e.zone,
                e.ring,
                e.role,
                e.situation,
                e.situation.rules()
            )?;
        }
        Ok(())
    }
}

/// The clearance between footprints i and j (m; ≤ 0 touching; infinite when one has none).
fn clearance_between(footprints: &[Option<Footprint>], i: usize, j: usize) -> f64 {
    match (&footprints[i], &footprints[j]) {
        (Some(a), Some(b)) => a.clearance(b),
        _ => f64::INFINITY,
    }
}

/// The fewest pairs one thread takes at a time: a COLREGs report costs a few hundred
/// nanoseconds, so 32 of them outweigh handing them to another thread. (At 256 a crowd of a
/// thousand, with a few hundred pairs in r₃, was classified on the stepping thread alone.)
const PAIRS_PER_TASK: usize = 32;
