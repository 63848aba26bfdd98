//! Metrics of a recorded run, written as `summary.json`.

use crate::sample::AgentSample;
use crate::scenario::{AgentConfig, CollisionCriterion, Scenario};
use petrel_colregs::{AssessParams, Assessment};
use petrel_formation::SafetyReport;
use serde::Serialize;
use std::collections::BTreeMap;

/// Length of the final window for tracking and altitude errors (s).
pub const FINAL_WINDOW_S: f64 = 10.0;
/// Observer transient excluded from the ESO error (s).
pub const TRANSIENT_S: f64 = 10.0;
/// An agent this close to its slot at the end has reached it (m).
pub const SLOT_TOLERANCE_M: f64 = 0.5;
/// A tracking error that swings by more than this over the final window (m) does not
/// settle: the team oscillates or diverges (a steady offset, such as that of held states of
/// a moving team, does not swing).
pub const SWING_TOLERANCE_M: f64 = 0.2;

/// A team whose tracking error did not settle: the agent whose error swung most over the
/// final window, and by how much.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Unsettled {
    /// The agent.
    pub agent: String,
    /// Its tracking error's largest less smallest value over the final window (m).
    pub swing_m: f64,
}

/// A time interval during which a pair collided: hand points at or inside the collision
/// distance, or hull footprints touching, by the criterion it was judged by.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Collision {
    /// The two USVs.
    pub pair: [String; 2],
    /// First sample inside (s).
    pub start_s: f64,
    /// Last sample inside (s).
    pub end_s: f64,
    /// Smallest hand-point distance (m), or hull clearance (m, ≤ 0), during the event.
    pub min_distance_m: f64,
    /// How far inside the pair came: d_c − the smallest hand-point distance, or minus the
    /// smallest hull clearance (m).
    pub depth_m: f64,
}

/// Collision episodes by pair under one criterion: a pair is inside while its value (a
/// distance or a clearance) is at most a threshold.
#[derive(Debug, Clone, Default, PartialEq)]
struct Episodes {
    /// Open episodes by pair, and the last sample time each was seen inside.
    open: BTreeMap<(usize, usize), (Collision, f64)>,
    closed: Vec<Collision>,
}

impl Episodes {
    /// Pair (i, j) at `value` at time `t`, inside at or below `threshold`.
    fn sample(
        &mut self,
        t: f64,
        (i, j): (usize, usize),
        (value, threshold): (f64, f64),
        names: &[String],
    ) {
        if value > threshold {
            return;
        }
        let (c, last) = self.open.entry((i, j)).or_insert_with(|| {
            (
                Collision {
                    pair: [names[i].clone(), names[j].clone()],
                    start_s: t,
                    end_s: t,
                    min_distance_m: value,
                    depth_m: 0.0,
                },
                t,
            )
        });
        c.end_s = t;
        *last = t;
        c.min_distance_m = c.min_distance_m.min(value);
        c.depth_m = threshold - c.min_distance_m;
    }

    /// Closes the episodes of pairs not seen inside at time `t`.
    fn end_sample(&mut self, t: f64) {
        let ended: Vec<(usize, usize)> = self
            .open
            .iter()
            .filter(|(_, (_, last))| *last < t)
            .map(|(k, _)| *k)
            .collect();
        for k in ended {
            if let Some((c, _)) = self.open.remove(&k) {
                self.closed.push(c);
            }
        }
    }

    /// Every episode, in order of start.
    fn all(&self) -> Vec<Collision> {
        let mut all: Vec<Collision> = self
            .closed
            .iter()
            .cloned()
            .chain(self.open.values().map(|(c, _)| c.clone()))
            .collect();
        all.sort_by(|a, b| {
            a.start_s
                .total_cmp(&b.start_s)
                .then_with(|| a.pair.cmp(&b.pair))
        });
        all
    }
}

/// What the radio between the agents carried over a run (`[communication]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CommunicationSummary {
    /// The fraction of packets delivered, over every link.
    pub delivered_fraction: f64,
    /// The mean age of the neighbour states the agents used (s).
    pub mean_age_s: f64,
    /// Packets whose fate was drawn.
    pub packets: u64,
    /// How many times a link of the graph went out of range or came back.
    pub link_changes: usize,
}

/// How the communication graph switched over a run (`[[graph.switch]]`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SwitchingSummary {
    /// How many times the graph in use changed.
    pub switches: usize,
    /// How long each graph was in use (s): `[graph]` first, then each `[[graph.switch]]`.
    pub time_in_graph_s: Vec<f64>,
}

/// What the safety filter did over a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SafetySummary {
    /// The filter in force (`none` or `cbf`).
    pub filter: String,
    /// Fraction of control steps at which a constraint of the filter (a barrier, the speed
    /// cap) changed at least one agent's command beyond what its actuator limits do.
    pub active_fraction: f64,
    /// Vessel-steps at which the constraints could not all be met (the filter braked).
    pub infeasible_steps: usize,
    /// Smallest barrier value h over every vessel and step (m/s); null without a filter or
    /// without neighbours in range.
    pub min_barrier_m_s: Option<f64>,
    /// The vessel and neighbour at the smallest barrier value.
    pub min_barrier_pair: Option<[String; 2]>,
    /// When it happened (s).
    pub min_barrier_t_s: Option<f64>,
}

/// The COLREGs assessment of a run's encounters (`docs/colregs.md`): fleets of up to
/// [`crate::record::ALL_PAIRS_MAX`] USVs, every ordered pair.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct ColregsSummary {
    /// Encounters assessed (one per vessel and encounter: a pair meeting once counts twice).
    pub encounters: usize,
    /// Those in which the vessel did what its rules ask.
    pub compliant: usize,
    /// Those in which it did not, by the rules judged ("14", "15, 16", …).
    pub non_compliant: BTreeMap<String, usize>,
    /// Encounters with a CPA below the near-miss range but above the collision range.
    pub near_misses: usize,
    /// Encounters with a CPA at or below the collision range.
    pub collisions: usize,
    /// Mean safety score of the CPAs, in [0, 1]; null without encounters.
    pub mean_score: Option<f64>,
}

impl ColregsSummary {
    /// The summary of `assessments` judged with `params`.
    pub fn of(assessments: &[(usize, usize, Assessment)], params: &AssessParams) -> Self {
        let mut s = Self {
            encounters: assessments.len(),
            ..Self::default()
        };
        let mut score = 0.0;
        for (_, _, a) in assessments {
            if a.verdict.compliant {
                s.compliant += 1;
            } else {
                *s.non_compliant
                    .entry(a.verdict.rules.to_string())
                    .or_default() += 1;
            }
            s.near_misses += usize::from(a.near_miss(params));
            s.collisions += usize::from(a.collision(params));
            score += a.score;
        }
        s.mean_score = (!assessments.is_empty()).then(|| score / assessments.len() as f64);
        s
    }
}

/// The run's summary.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Scenario name.
    pub scenario: String,
    /// Avoidance law in force.
    pub avoidance: String,
    /// Simulated time (s).
    pub duration_s: f64,
    /// Control steps.
    pub steps: usize,
    /// Collision distance d_c = 2r₁ (m).
    pub collision_distance_m: f64,
    /// Smallest hand-point distance between two USVs (m). Exact up to
    /// [`crate::record::ALL_PAIRS_MAX`] USVs; above, over the pairs that came within r₃
    /// (null when none did, or with fewer than two USVs).
    pub min_distance_m: Option<f64>,
    /// The pair at the smallest distance.
    pub min_distance_pair: Option<[String; 2]>,
    /// When it happened (s).
    pub min_distance_t_s: Option<f64>,
    /// Smallest clearance between two USVs' hull footprints (m; ≤ 0 when they touched), over
    /// every pair within reach of touching. Null with fewer than two USVs.
    pub min_hull_clearance_m: Option<f64>,
    /// The pair at the smallest hull clearance.
    pub min_hull_clearance_pair: Option<[String; 2]>,
    /// When it happened (s).
    pub min_hull_clearance_t_s: Option<f64>,
    /// What counts as a collision in `collisions`: `hand_point` (hand points within d_c, the
    /// paper's) or `hull` (footprints touching).
    pub collision_criterion: String,
    /// Start of the first collision (s), null when none.
    pub first_collision_s: Option<f64>,
    /// Every collision episode by the criterion, in order of start: a pair that touches,
    /// parts and touches again has two.
    pub collisions: Vec<Collision>,
    /// How many distinct pairs collided at least once.
    pub collision_pairs: usize,
    /// Episodes of hand points within d_c, whatever the criterion.
    pub hand_point_collision_episodes: usize,
    /// Episodes of hull footprints touching, whatever the criterion.
    pub hull_contact_episodes: usize,
    /// Smallest clearance between a USV's hull and an obstacle (m; ≤ 0 when they touched).
    /// Absent without obstacles.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub min_obstacle_clearance_m: Option<f64>,
    /// The USV and the obstacle then.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub min_obstacle_clearance_pair: Option<[String; 2]>,
    /// When (s).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub min_obstacle_clearance_t_s: Option<f64>,
    /// Every episode of a hull touching an obstacle (also among `collisions`). Absent without
    /// obstacles.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub obstacle_contacts: Vec<Collision>,
    /// What the radio carried (absent for the ideal channel).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub communication: Option<CommunicationSummary>,
    /// How the graph switched (absent for a fixed graph).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub switching: Option<SwitchingSummary>,
    /// Present when the tracking error did not settle over the final window: it swung by
    /// more than [`SWING_TOLERANCE_M`] (an oscillating or diverging team).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub unsettled: Option<Unsettled>,
    /// What the safety filter did.
    pub safety: SafetySummary,
    /// Largest ‖x₁ − x_l − δ‖ over the last 10 s, per agent (m).
    pub tracking_error_last10s_m: BTreeMap<String, f64>,
    /// Mean ‖x₁ − x_l − δ‖ over the last 10 s, per agent (m).
    pub tracking_error_last10s_mean_m: BTreeMap<String, f64>,
    /// ‖x₁ − x_l − δ‖ at the last sample, per agent (m).
    pub final_tracking_error_m: BTreeMap<String, f64>,
    /// Agents within [`SLOT_TOLERANCE_M`] of their slot at the last sample: a filter that
    /// keeps a crowd apart by stopping it scores low here.
    pub agents_at_slot: usize,
    /// Largest ‖x₂ − x_l2‖ over the last 10 s, per agent (m/s).
    pub velocity_error_last10s_m_s: BTreeMap<String, f64>,
    /// Largest ‖F − F̂‖ after the 10 s transient, per agent (m/s²).
    pub eso_error_max_m_s2: BTreeMap<String, f64>,
    /// Largest ‖F‖ after the 10 s transient, per agent (m/s²), the scale of the ESO error.
    pub lumped_peak_after_transient_m_s2: BTreeMap<String, f64>,
    /// Largest applied |τ_u| over the USVs (N).
    pub peak_tau_u_n: f64,
    /// Largest applied |τ_r| over the USVs (N·m).
    pub peak_tau_r_nm: f64,
    /// RMS τ_u per USV (N).
    pub rms_tau_u_n: BTreeMap<String, f64>,
    /// RMS τ_r per USV (N·m).
    pub rms_tau_r_nm: BTreeMap<String, f64>,
    /// Largest applied ‖u_a‖ over the UAVs (N).
    pub peak_uav_force_n: f64,
    /// Fraction of samples at which an actuator limit acted, per agent.
    pub saturated_fraction: BTreeMap<String, f64>,
    /// Largest |z − c_p| over the UAVs in the last 10 s (m); 0 without UAVs.
    pub altitude_error_last10s_m: f64,
    /// Number of encounter events logged.
    pub encounter_events: usize,
    /// The COLREGs assessment.
    pub colregs: ColregsSummary,
}

/// Per-agent running metrics.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct AgentAcc {
    track_max: f64,
    /// Smallest tracking error in the final window (+∞ before it).
    track_min: f64,
    track_sum: f64,
    track_last: f64,
    window_samples: usize,
    velocity_max: f64,
    eso_max: f64,
    lumped_max: f64,
    input_peak: [f64; 2],
    input_sumsq: [f64; 2],
    samples: usize,
    force_peak: f64,
    altitude_max: f64,
    limited: usize,
}

/// The summary's metrics, accumulated sample by sample so that a run needs no stored time
/// series to be summarised (sweeps run thousands of them).
#[derive(Debug, Clone, PartialEq)]
pub struct Accumulator {
    window_start: f64,
    transient: f64,
    collision_distance: f64,
    agents: Vec<AgentAcc>,
    /// (distance, t, i, j) of the closest hand points.
    closest: Option<(f64, f64, usize, usize)>,
    /// (clearance, t, i, j) of the closest hulls.
    closest_hull: Option<(f64, f64, usize, usize)>,
    /// Hand points within d_c.
    hand_points: Episodes,
    /// Hulls touching.
    hulls: Episodes,
    /// (clearance, t, USV, obstacle) of the hull closest to an obstacle.
    closest_obstacle: Option<(f64, f64, usize, usize)>,
    /// Hulls touching an obstacle.
    obstacle_contacts: Episodes,
    criterion: CollisionCriterion,
    names: Vec<String>,
    is_uav: Vec<bool>,
    t: f64,
    safety_filter: &'static str,
    /// Whether the filter acted on some vessel at the current sample.
    safety_acting: bool,
    safety_active_samples: usize,
    samples: usize,
    infeasible: usize,
    /// (h, t, vessel, neighbour) of the smallest barrier value.
    min_barrier: Option<(f64, f64, usize, usize)>,
}

impl Accumulator {
    /// An empty accumulator for `scenario`.
    pub fn new(scenario: &Scenario) -> Self {
        let duration = scenario.duration();
        Self {
            window_start: duration - FINAL_WINDOW_S,
            transient: TRANSIENT_S.min(duration * 0.5),
            collision_distance: scenario.avoidance_params().collision_distance(),
            agents: vec![AgentAcc::default(); scenario.agents().len()],
            closest: None,
            closest_hull: None,
            hand_points: Episodes::default(),
            hulls: Episodes::default(),
            closest_obstacle: None,
            obstacle_contacts: Episodes::default(),
            criterion: scenario.collision_criterion(),
            // Agents, then traffic ships (vessel indices past the agents' in pairs), then
            // obstacles.
            names: scenario
                .agents()
                .iter()
                .map(|a| a.name().to_string())
                .chain(scenario.traffic().iter().map(|s| s.name.clone()))
                .chain(scenario.obstacles().into_iter().map(|(name, _)| name))
                .collect(),
            is_uav: scenario.agents().iter().map(AgentConfig::is_uav).collect(),
            t: 0.0,
            safety_filter: scenario.safety_filter().name(),
            safety_acting: false,
            safety_active_samples: 0,
            samples: 0,
            infeasible: 0,
            min_barrier: None,
        }
    }

    /// The agent whose tracking error swung most over the final window, if by more than
    /// [`SWING_TOLERANCE_M`].
    fn unsettled(&self) -> Option<Unsettled> {
        (self.agents.iter().enumerate())
            .filter(|(_, a)| a.window_samples > 0)
            .map(|(i, a)| (i, a.track_max - a.track_min))
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .filter(|&(_, swing)| swing > SWING_TOLERANCE_M)
            .map(|(i, swing)| Unsettled {
                agent: self.names[i].clone(),
                swing_m: swing,
            })
    }

    pub(crate) fn begin_sample(&mut self, t: f64) {
        self.t = t;
        self.safety_acting = false;
        self.samples += 1;
    }

    /// What each agent's sample adds to its own metrics ([`AgentRules::add`]), with them:
    /// the part of a sample that needs no other agent, which the recorder does where it
    /// builds the sample. The rest is [`Self::safety`], agent by agent in order.
    pub(crate) fn agents_mut(&mut self) -> (AgentRules, &mut [AgentAcc]) {
        let rules = AgentRules {
            window_start: self.window_start,
            transient: self.transient,
        };
        (rules, &mut self.agents)
    }

    /// Agent i's safety filter report at this sample: whether the filter acted, and the
    /// smallest barrier.
    pub(crate) fn safety(&mut self, t: f64, i: usize, safety: &SafetyReport) {
        if safety.active && !self.safety_acting {
            self.safety_acting = true;
            self.safety_active_samples += 1;
        }
        self.infeasible += usize::from(safety.infeasible);
        if let Some(j) = safety.closest {
            if self.min_barrier.is_none_or(|b| safety.min_barrier < b.0) {
                self.min_barrier = Some((safety.min_barrier, t, i, j));
            }
        }
    }

    /// Vessel pair (i < j) at hand-point distance `d` (m), colliding at or below
    /// `collision` (m): d_c = 2r₁ for two USVs, r₁ plus a traffic ship's radius.
    pub(crate) fn pair(&mut self, t: f64, i: usize, j: usize, d: f64, collision: f64) {
        if self.closest.is_none_or(|c| d < c.0) {
            self.closest = Some((d, t, i, j));
        }
        self.hand_points
            .sample(t, (i, j), (d, collision), &self.names);
    }

    /// USV pair (i < j) at hull clearance `clearance` (m).
    pub(crate) fn hulls(&mut self, t: f64, i: usize, j: usize, clearance: f64) {
        if self.closest_hull.is_none_or(|c| clearance < c.0) {
            self.closest_hull = Some((clearance, t, i, j));
        }
        self.hulls.sample(t, (i, j), (clearance, 0.0), &self.names);
    }

    /// USV `i`'s hull at clearance `clearance` (m) from obstacle `k` (its index among the
    /// names, after the traffic).
    pub(crate) fn obstacle(&mut self, t: f64, i: usize, k: usize, clearance: f64) {
        if self.closest_obstacle.is_none_or(|c| clearance < c.0) {
            self.closest_obstacle = Some((clearance, t, i, k));
        }
        self.obstacle_contacts
            .sample(t, (i, k), (clearance, 0.0), &self.names);
    }

    pub(crate) fn end_sample(&mut self) {
        self.hand_points.end_sample(self.t);
        self.hulls.end_sample(self.t);
        self.obstacle_contacts.end_sample(self.t);
    }
}

/// When an agent's sample counts toward its metrics: from the start of the final window
/// and from the end of the transient (s).
#[derive(Debug, Clone, Copy)]
pub(crate) struct AgentRules {
    window_start: f64,
    transient: f64,
}

impl AgentRules {
    /// Whether [`Self::add`] reads a sample's true lumped term at `t`: only after the
    /// observer's transient.
    pub(crate) fn reads_lumped(self, t: f64) -> bool {
        t >= self.transient
    }

    /// Adds the agent's sample `a` at `t` to its metrics `m`.
    pub(crate) fn add(self, m: &mut AgentAcc, t: f64, is_uav: bool, a: &AgentSample) {
        let c = &a.command;
        m.samples += 1;
        m.track_last = a.error.norm();
        if t >= self.window_start {
            let e = m.track_last;
            m.track_max = m.track_max.max(e);
            m.track_min = if m.window_samples == 0 {
                e
            } else {
                m.track_min.min(e)
            };
            m.track_sum += e;
            m.window_samples += 1;
            m.velocity_max = m.velocity_max.max(a.velocity_error.norm());
            if is_uav {
                m.altitude_max = m.altitude_max.max((a.z - a.z_ref).abs());
            }
        }
        if self.reads_lumped(t) {
            m.eso_max = m.eso_max.max((a.lumped - c.lumped_estimate).norm());
            m.lumped_max = m.lumped_max.max(a.lumped.norm());
        }
        // Effort is what the actuators delivered, after the limits.
        for k in 0..2 {
            m.input_peak[k] = m.input_peak[k].max(a.applied[k].abs());
            m.input_sumsq[k] += a.applied[k] * a.applied[k];
        }
        if is_uav {
            m.force_peak = m
                .force_peak
                .max((a.applied.norm_squared() + a.applied_vertical * a.applied_vertical).sqrt());
        }
        m.limited += usize::from(a.limited);
    }
}

impl Accumulator {
    /// The summary of what was accumulated, for a run of scenario `scenario` with law
    /// `avoidance` lasting `duration` (s) that logged `encounter_events` events.
    pub fn summary(
        &self,
        encounter_events: usize,
        colregs: ColregsSummary,
        scenario: &str,
        avoidance: &str,
        duration: f64,
    ) -> Summary {
        let m = self;
        let usvs: Vec<usize> = (0..m.is_uav.len()).filter(|&i| !m.is_uav[i]).collect();
        let per_agent = |f: &dyn Fn(&AgentAcc) -> f64| -> BTreeMap<String, f64> {
            m.agents
                .iter()
                .zip(&m.names)
                .map(|(a, n)| (n.clone(), f(a)))
                .collect()
        };
        let usv_map = |f: &dyn Fn(&AgentAcc) -> f64| -> BTreeMap<String, f64> {
            usvs.iter()
                .map(|&i| (m.names[i].clone(), f(&m.agents[i])))
                .collect()
        };
        let rms = |k: usize| usv_map(&|a| (a.input_sumsq[k] / a.samples.max(1) as f64).sqrt());
        let usv_peak = |k: usize| {
            usvs.iter()
                .map(|&i| m.agents[i].input_peak[k])
                .fold(0.0, f64::max)
        };
        let uavs = || (0..m.agents.len()).filter(|&i| m.is_uav[i]);
        // A hull touching an obstacle is a collision whatever the criterion.
        let obstacle_contacts = m.obstacle_contacts.all();
        let mut collisions = match m.criterion {
            CollisionCriterion::HandPoint => m.hand_points.all(),
            CollisionCriterion::Hull => m.hulls.all(),
        };
        collisions.extend(obstacle_contacts.iter().cloned());
        collisions.sort_by(|a, b| {
            a.start_s
                .total_cmp(&b.start_s)
                .then_with(|| a.pair.cmp(&b.pair))
        });
        let names = |i: usize, j: usize| [m.names[i].clone(), m.names[j].clone()];
        Summary {
            scenario: scenario.to_string(),
            avoidance: avoidance.to_string(),
            duration_s: duration,
            steps: m.agents.first().map_or(0, |a| a.samples),
            collision_distance_m: m.collision_distance,
            min_distance_m: m.closest.map(|c| c.0),
            min_distance_pair: m.closest.map(|c| names(c.2, c.3)),
            min_distance_t_s: m.closest.map(|c| c.1),
            min_hull_clearance_m: m.closest_hull.map(|c| c.0),
            min_hull_clearance_pair: m.closest_hull.map(|c| names(c.2, c.3)),
            min_hull_clearance_t_s: m.closest_hull.map(|c| c.1),
            collision_criterion: m.criterion.name().to_string(),
            first_collision_s: collisions.first().map(|c| c.start_s),
            collision_pairs: collisions
                .iter()
                .map(|c| &c.pair)
                .collect::<std::collections::BTreeSet<_>>()
                .len(),
            collisions,
            hand_point_collision_episodes: m.hand_points.open.len() + m.hand_points.closed.len(),
            hull_contact_episodes: m.hulls.open.len() + m.hulls.closed.len(),
            min_obstacle_clearance_m: m.closest_obstacle.map(|c| c.0),
            min_obstacle_clearance_pair: m.closest_obstacle.map(|c| names(c.2, c.3)),
            min_obstacle_clearance_t_s: m.closest_obstacle.map(|c| c.1),
            obstacle_contacts,
            communication: None,
            switching: None,
            unsettled: m.unsettled(),
            safety: SafetySummary {
                filter: m.safety_filter.to_string(),
                active_fraction: m.safety_active_samples as f64 / m.samples.max(1) as f64,
                infeasible_steps: m.infeasible,
                min_barrier_m_s: m.min_barrier.map(|b| b.0),
                min_barrier_pair: m.min_barrier.map(|b| names(b.2, b.3)),
                min_barrier_t_s: m.min_barrier.map(|b| b.1),
            },
            tracking_error_last10s_m: per_agent(&|a| a.track_max),
            tracking_error_last10s_mean_m: per_agent(&|a| {
                a.track_sum / a.window_samples.max(1) as f64
            }),
            final_tracking_error_m: per_agent(&|a| a.track_last),
            agents_at_slot: m
                .agents
                .iter()
                .filter(|a| a.samples > 0 && a.track_last <= SLOT_TOLERANCE_M)
                .count(),
            velocity_error_last10s_m_s: per_agent(&|a| a.velocity_max),
            eso_error_max_m_s2: per_agent(&|a| a.eso_max),
            lumped_peak_after_transient_m_s2: per_agent(&|a| a.lumped_max),
            peak_tau_u_n: usv_peak(0),
            peak_tau_r_nm: usv_peak(1),
            rms_tau_u_n: rms(0),
            rms_tau_r_nm: rms(1),
            peak_uav_force_n: uavs().map(|i| m.agents[i].force_peak).fold(0.0, f64::max),
            saturated_fraction: per_agent(&|a| a.limited as f64 / a.samples.max(1) as f64),
            altitude_error_last10s_m: uavs().map(|i| m.agents[i].altitude_max).fold(0.0, f64::max),
            encounter_events,
            colregs,
        }
    }
}
