//! Metrics of a recorded run, written as `summary.json`.

mod episodes;
mod summary;

use crate::laws::Safety;
use crate::sample::AgentSample;
use crate::scenario::{AgentConfig, CollisionCriterion, Scenario};
use petrel_formation::SafetyReport;
use std::collections::BTreeMap;

use episodes::Episodes;
pub use summary::{
    ArrivalSummary, AssumptionsSummary, Breach, Collision, ColregsSummary, CommunicationSummary,
    SafetySummary, Summary, SwitchingSummary, Unsettled, WorstBreach,
};

/// Length of the final window for tracking and altitude errors (s).
pub const FINAL_WINDOW_S: f64 = 10.0;

/// Observer transient excluded from the ESO error (s).
pub const TRANSIENT_S: f64 = 10.0;

/// The default of `simulation.slot_tolerance`: an agent this close to its slot has reached
/// it (m).
pub const SLOT_TOLERANCE_M: f64 = 0.5;

/// A tracking error that swings by more than this over the final window (m) does not
/// settle: the team oscillates or diverges (a steady offset, such as that of held states of
/// a moving team, does not swing).
pub const SWING_TOLERANCE_M: f64 = 0.2;

/// An agent beyond the slot tolerance whose distance to its slot has not shrunk by
/// [`STALL_PROGRESS_M`] for this long (s) is stalled: short of its slot and making no
/// progress (`docs/safety.md`, "Time to formation"). Watched from [`TRANSIENT_S`] on.
pub const STALL_S: f64 = 5.0;

/// The progress toward its slot (m) that ends a stall, or keeps one from starting.
pub const STALL_PROGRESS_M: f64 = 0.1;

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
    /// The first sample within the slot tolerance of the slot (s).
    arrived: Option<f64>,
    /// The controlled point at the first sample (m).
    start: Option<petrel_core::Vec2>,
    /// The agent's speed cap (m/s; ∞ when none caps it).
    speed_cap: f64,
    /// The first sample whose slot a straight run at the speed cap from `start` reaches
    /// within the slot tolerance (s): the free-motion bound on its arrival.
    free_motion: Option<f64>,
    /// The filter's assumptions on this agent (∞ without a filter): the observer's error
    /// per axis, and the drift ‖F‖ (m/s²).
    estimate_error: f64,
    drift_budget: f64,
    /// Samples beyond each, and the worst (value, t) of each.
    observer_breaches: usize,
    observer_worst: (f64, f64),
    drift_breaches: usize,
    drift_worst: (f64, f64),
    /// At the latest sample, the observer's error and the drift where each broke its bound
    /// (m/s²).
    breaching: [Option<f64>; 2],
    /// The last progress toward the slot: (time, distance) (s, m).
    progress: Option<(f64, f64)>,
    /// When the current stall began (s), if the agent is stalled.
    stall_since: Option<f64>,
    /// Stall episodes, and the longest (s; an unfinished one until the last sample).
    stalls: usize,
    longest_stall: f64,
    /// The latest sample's time (s).
    last_t: f64,
}

impl AgentAcc {
    /// Follows the agent's progress toward its slot, `distance` (m) away at `t` (s).
    fn follow_progress(&mut self, t: f64, distance: f64, tolerance: f64) {
        self.last_t = t;
        let (since, from) = *self.progress.get_or_insert((t, distance));
        if distance <= tolerance || distance < from - STALL_PROGRESS_M {
            self.progress = Some((t, distance));
            if let Some(start) = self.stall_since.take() {
                self.longest_stall = self.longest_stall.max(t - start);
            }
        } else if self.stall_since.is_none() && t - since >= STALL_S {
            self.stall_since = Some(since);
            self.stalls += 1;
        }
    }

    /// The longest stall (s), an unfinished one counted to the last sample.
    fn longest_stall(&self) -> Option<f64> {
        let open = self.stall_since.map_or(0.0, |start| self.last_t - start);
        (self.stalls > 0).then(|| self.longest_stall.max(open))
    }
}

/// The summary's metrics, accumulated sample by sample so that a run needs no stored time
/// series to be summarised (sweeps run thousands of them).
#[derive(Debug, Clone, PartialEq)]
pub struct Accumulator {
    window_start: f64,
    /// `simulation.slot_tolerance` (m).
    slot_tolerance: f64,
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
    /// With the CBF filter, its range and the range its team needs (m).
    range: Option<(f64, f64)>,
}

impl Accumulator {
    /// An empty accumulator for `scenario`.
    pub fn new(scenario: &Scenario) -> Self {
        let duration = scenario.duration();
        let (range, estimate_error) = match scenario.safety() {
            Safety::Cbf(f) => (
                Some((f.params().range, f.needed_range(scenario.agents().len()))),
                f.params().estimate_error,
            ),
            Safety::None => (None, f64::INFINITY),
        };
        let budgets = scenario.drift_budgets();
        Self {
            window_start: duration - FINAL_WINDOW_S,
            slot_tolerance: scenario.slot_tolerance(),
            transient: TRANSIENT_S.min(duration * 0.5),
            collision_distance: scenario.avoidance_params().collision_distance(),
            agents: (0..scenario.agents().len())
                .map(|i| AgentAcc {
                    speed_cap: scenario.speed_cap(i).unwrap_or(f64::INFINITY),
                    estimate_error: range.map_or(f64::INFINITY, |_| estimate_error),
                    drift_budget: budgets.as_ref().map_or(f64::INFINITY, |b| b[i]),
                    ..AgentAcc::default()
                })
                .collect(),
            range,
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

    /// With the CBF filter, how far its assumptions held.
    fn assumptions(&self) -> Option<AssumptionsSummary> {
        let (range_m, needed_range_m) = self.range?;
        let breach = |count: &dyn Fn(&AgentAcc) -> usize,
                      worst: &dyn Fn(&AgentAcc) -> (f64, f64),
                      bound: &dyn Fn(&AgentAcc) -> f64| {
            let broken = || (self.agents.iter().enumerate()).filter(|(_, a)| count(a) > 0);
            Breach {
                samples: self.agents.iter().map(count).sum(),
                agents: broken().count(),
                worst: broken()
                    .max_by(|x, y| {
                        let excess = |a: &AgentAcc| worst(a).0 - bound(a);
                        excess(x.1).total_cmp(&excess(y.1))
                    })
                    .map(|(i, a)| WorstBreach {
                        agent: self.names[i].clone(),
                        t_s: worst(a).1,
                        value_m_s2: worst(a).0,
                        bound_m_s2: bound(a),
                    }),
            }
        };
        Some(AssumptionsSummary {
            observer_error: breach(&|a| a.observer_breaches, &|a| a.observer_worst, &|a| {
                a.estimate_error
            }),
            drift: breach(&|a| a.drift_breaches, &|a| a.drift_worst, &|a| {
                a.drift_budget
            }),
            range_m,
            needed_range_m,
        })
    }

    /// When each agent first came within the slot tolerance of its slot, beside its
    /// free-motion bound.
    fn arrival(&self) -> ArrivalSummary {
        let names = || self.agents.iter().zip(&self.names);
        // The median and the latest of `times`, `None` standing for never: the median is
        // known when more than half are, the latest only when all are.
        let order = |times: &[Option<f64>]| {
            let mut known: Vec<f64> = times.iter().flatten().copied().collect();
            known.sort_by(f64::total_cmp);
            let n = times.len();
            let median = (n > 0 && 2 * known.len() > n).then(|| {
                if n % 2 == 1 {
                    known[n / 2]
                } else {
                    0.5 * (known[n / 2 - 1] + known[n / 2])
                }
            });
            let latest = (known.len() == n).then(|| known.last().copied()).flatten();
            (median, latest)
        };
        let arrived: Vec<Option<f64>> = self.agents.iter().map(|a| a.arrived).collect();
        let bounds: Vec<Option<f64>> = (self.agents.iter())
            .filter(|a| a.speed_cap.is_finite())
            .map(|a| a.free_motion)
            .collect();
        let (median_s, latest_s) = order(&arrived);
        let (free_motion_median_s, free_motion_latest_s) = order(&bounds);
        ArrivalSummary {
            slot_tolerance_m: self.slot_tolerance,
            arrived: arrived.iter().flatten().count(),
            agents: arrived.len(),
            median_s,
            latest_s,
            first_within_s: names().map(|(a, n)| (n.clone(), a.arrived)).collect(),
            free_motion_median_s,
            free_motion_latest_s,
            stalls: self.agents.iter().map(|a| a.stalls).sum(),
            stalled_agents: self.agents.iter().filter(|a| a.stalls > 0).count(),
            longest_stall_s: self
                .agents
                .iter()
                .filter_map(AgentAcc::longest_stall)
                .reduce(f64::max),
            free_motion_s: names()
                .filter(|(a, _)| a.speed_cap.is_finite())
                .map(|(a, n)| (n.clone(), a.free_motion))
                .collect(),
        }
    }

    pub(crate) fn begin_sample(&mut self, t: f64) {
        self.t = t;
        self.safety_acting = false;
        self.samples += 1;
    }

    /// What each agent's sample adds to its own metrics ([`AgentRules::add`]), with them:
    /// the part of a sample that needs no other agent, which the recorder does where it
    /// builds the sample. The rest is [`Self::safety`], agent by agent in order.
    /// Agent i's observer error and drift at the latest sample where each broke its bound
    /// (m/s²).
    pub(crate) fn breaching(&self, i: usize) -> [Option<f64>; 2] {
        self.agents[i].breaching
    }

    /// Agent i's distance to its slot (m) at the latest sample if it is stalled there.
    pub(crate) fn stalled(&self, i: usize) -> Option<f64> {
        let a = &self.agents[i];
        a.stall_since.map(|_| a.track_last)
    }

    pub(crate) fn agents_mut(&mut self) -> (AgentRules, &mut [AgentAcc]) {
        let rules = AgentRules {
            window_start: self.window_start,
            transient: self.transient,
            slot_tolerance: self.slot_tolerance,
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
    /// How close to its slot an agent has arrived (m).
    slot_tolerance: f64,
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
        // From the observer's transient on, as the assumptions are: a team starting from
        // rest behind a moving leader first falls back.
        if self.reads_lumped(t) {
            m.follow_progress(t, m.track_last, self.slot_tolerance);
        }
        if m.arrived.is_none() && m.track_last <= self.slot_tolerance {
            m.arrived = Some(t);
        }
        let start = *m.start.get_or_insert(a.position);
        if m.free_motion.is_none() && m.speed_cap.is_finite() {
            let slot = a.position - a.error;
            if (slot - start).norm() <= m.speed_cap * t + self.slot_tolerance {
                m.free_motion = Some(t);
            }
        }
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
        m.breaching = [None; 2];
        if self.reads_lumped(t) {
            let error = a.lumped - c.lumped_estimate;
            m.eso_max = m.eso_max.max(error.norm());
            let drift = a.lumped.norm();
            m.lumped_max = m.lumped_max.max(drift);
            // The filter's assumptions 3 and 2 (`docs/safety.md`).
            let axis = error.x.abs().max(error.y.abs());
            if axis > m.estimate_error {
                m.breaching[0] = Some(axis);
                m.observer_breaches += 1;
                if axis > m.observer_worst.0 {
                    m.observer_worst = (axis, t);
                }
            }
            if drift > m.drift_budget {
                m.breaching[1] = Some(drift);
                m.drift_breaches += 1;
                if drift > m.drift_worst.0 {
                    m.drift_worst = (drift, t);
                }
            }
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
            hand_point_collision_episodes: m.hand_points.count(),
            hull_contact_episodes: m.hulls.count(),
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
            assumptions: m.assumptions(),
            tracking_error_last10s_m: per_agent(&|a| a.track_max),
            tracking_error_last10s_mean_m: per_agent(&|a| {
                a.track_sum / a.window_samples.max(1) as f64
            }),
            final_tracking_error_m: per_agent(&|a| a.track_last),
            agents_at_slot: m
                .agents
                .iter()
                .filter(|a| a.samples > 0 && a.track_last <= m.slot_tolerance)
                .count(),
            arrival: m.arrival(),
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
