//! The recorder: one sample per control step, pairwise vessel distances and hull clearances,
//! encounter, contact and link events, COLREGs assessments, and the CSV outputs. The sample of
//! each agent is in `samples`, the pairs and their encounters in `pairs`, hull and
//! obstacle contacts in `contacts`, the graph and its links in `network`, and the CSV
//! writers in `csv`.

mod assumptions;
mod contacts;
mod csv;
mod events;
mod network;
mod pairs;
mod samples;

use crate::leader::LeaderSample;
use crate::links::LinkWatch;
use crate::metrics::{Accumulator, ColregsSummary, Summary};
use crate::observe::{Observed, StepContext, StepObserver};
use crate::scenario::{AgentConfig, Scenario};
use petrel_apf::{HeldSituation, PairList, Ring, Rings, Situation, VesselState};
use petrel_colregs::{AssessParams, Assessment, EncounterJudge};
use petrel_core::Vec2;
use petrel_core::footprint::Footprint;
use petrel_core::obstacle::Obstacle;
use petrel_formation::ChannelStats;
use petrel_vehicles::hull::Hull;

pub use crate::sample::AgentSample;
pub use events::{Event, EventKind};
use network::GraphLog;
use pairs::pair_list;

/// Up to this many USVs every pair's distance is kept as a time series (CSV columns, the
/// distance figure), and metrics use every pair; above it only pairs within r₃ are examined,
/// found through a pair list over the spatial grid, so recording stays O(agents) per step.
pub const ALL_PAIRS_MAX: usize = 16;

/// How much a [`Recording`] keeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Detail {
    /// Every sample of every agent (for `timeseries.csv` and figures).
    Full,
    /// Only what the summary needs, accumulated on the fly (Monte Carlo sweeps).
    Metrics,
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
    /// The rings every encounter is judged by: the avoidance parameters', whatever law acts.
    rings: Rings,
    /// The pairs of vessels (by place in `vessels`) that may be within the largest of r₃,
    /// `watch` and `hull_range`, kept until one has moved half the skin ([`PAIR_SKIN`] of that
    /// range).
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
    /// A closing pair within this range (m) begins an encounter whose situation it keeps
    /// ([`Scenario::encounter_watch`]).
    watch: f64,
    /// The control period (s): the time between samples.
    dt: f64,
    /// Ordered pairs within `watch` at the current sample, sorted.
    watched: Vec<(usize, usize)>,
    /// Ordered pairs within `watch` at the last sample with the situation each holds, sorted
    /// by pair; a pair out of `watch` has none.
    held: Vec<((usize, usize), HeldSituation)>,
    /// The same at this sample, merged from `held` and `watched`.
    next_held: Vec<((usize, usize), HeldSituation)>,
    /// Pairs inside r₃ at the last sample with their ring and held situation, sorted by pair: a
    /// vector rather than a map, so that pairs coming and going reuse its room and a
    /// recorded step allocates nothing once the crowd has formed.
    last: Vec<((usize, usize), (Ring, Situation))>,
    /// The same at this sample, merged from `last` and `seen` in one pass (an insertion into
    /// `last` would move its tail).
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
    /// Per agent, whether its observer error, drift and feasibility assumptions were broken
    /// at the last sample, and whether it was stalled ([`Detail::Full`] only, for the
    /// events).
    broken: Vec<[bool; 4]>,
}

/// What a sample computes before its serial bookkeeping: every agent's sample, and on
/// several threads the hull clearance of each pair in `near` (on one, these are computed as
/// used).
#[derive(Debug, Clone, Default)]
struct Ahead {
    /// Whether the step was split over several lanes ([`StepContext::lanes`]).
    parallel: bool,
    samples: Vec<AgentSample>,
    near_clearances: Vec<f64>,
}

impl Ahead {
    /// Room for `agents` samples and `pairs` pairs.
    fn new(agents: usize, pairs: usize) -> Self {
        Self {
            parallel: false,
            samples: vec![AgentSample::default(); agents],
            near_clearances: Vec::with_capacity(pairs),
        }
    }
}

/// Room for every ordered pair of `vessels` a sample can see within `range` (m): all of them
/// in a small fleet; in a large one as many per vessel as fit within `range` of it with no
/// pair closer than d_c = 2·`half` (discs of d_c/2 inside one of `range` + d_c/2: 29 at the
/// defaults for r₃ and hulls, 2.255 m). A crowd that collides may still grow it.
fn pair_room(vessels: usize, range: f64, half: f64) -> usize {
    let all = vessels * vessels.saturating_sub(1);
    if vessels <= ALL_PAIRS_MAX {
        all
    } else {
        let around = (((range + half) / half).powi(2) as usize).saturating_sub(1);
        (around * vessels).min(all)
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
        let watch = scenario.encounter_watch();
        let search = params.r3.max(hull_range);
        let half = params.collision_distance() / 2.0;
        let radii = (0..n)
            .map(|_| half)
            .chain(ships.iter().map(|s| s.radius))
            .collect();
        let tracked = pair_room(vessels.len(), search, half);
        let in_watch = pair_room(vessels.len(), watch.max(search), half);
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
            rings: scenario.encounter_rings(),
            pair_list: pair_list(search.max(watch), half, vessels.len()),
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
            broken: vec![[false; 4]; scenario.agents().len()],
            touching_now: Vec::new(),
            judges: judges(&pairs, n, scenario),
            assessed: Vec::new(),
            colregs: *scenario.colregs_params(),
            watch,
            dt: scenario.dt(),
            watched: Vec::with_capacity(in_watch),
            held: Vec::with_capacity(in_watch),
            next_held: Vec::with_capacity(in_watch),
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
    fn observe(&mut self, step: &StepContext<'_>) -> Observed {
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
        self.ahead.parallel = step.lanes > 1;
        self.sample_agents(step);
        self.states.extend_from_slice(traffic);
        for (i, c) in step.commands.iter().enumerate() {
            self.metrics.safety(t, i, &c.safety);
        }
        if full {
            self.examine_assumptions(t, step.commands);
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
        Ok(())
    }

    /// The links, the obstacles, the pairs and the encounters' judges at the sample
    /// [`Self::observe`] took: its own copies only, so the plants may advance meanwhile.
    fn settle(&mut self) -> Observed {
        let Some((t, first_obstacle)) = self.settling.take() else {
            return Ok(());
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
        Ok(())
    }
}

impl Recording {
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

    /// The clearance between USVs `i` and `j`'s hulls at the current sample (m).
    fn clearance(&self, i: usize, j: usize) -> f64 {
        clearance_between(&self.footprints, i, j)
    }

    /// How many encounter events were logged (also with [`Detail::Metrics`], which keeps
    /// none).
    pub fn event_count(&self) -> usize {
        self.event_count
    }
}

/// The clearance between footprints i and j (m; ≤ 0 touching; infinite when one has none).
/// One COLREGs judge per ordered pair of `pairs` whose own vessel is one of the `n` agents:
/// the team's conduct is judged, the other may be any vessel.
fn judges(
    pairs: &[(usize, usize)],
    n: usize,
    scenario: &Scenario,
) -> Vec<((usize, usize), EncounterJudge)> {
    pairs
        .iter()
        .flat_map(|&(i, j)| [(i, j), (j, i)])
        .filter(|&(own, _)| own < n)
        .map(|pair| (pair, EncounterJudge::new(*scenario.colregs_params())))
        .collect()
}

pub(super) fn clearance_between(footprints: &[Option<Footprint>], i: usize, j: usize) -> f64 {
    match (&footprints[i], &footprints[j]) {
        (Some(a), Some(b)) => a.clearance(b),
        _ => f64::INFINITY,
    }
}
