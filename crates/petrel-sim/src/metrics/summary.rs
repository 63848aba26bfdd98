//! `summary.json`: what a run's metrics come to, block by block.

use petrel_colregs::{AssessParams, Assessment};
use serde::Serialize;
use std::collections::BTreeMap;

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

/// How often one of the filter's assumptions broke over a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Breach {
    /// Agent-samples at which it was broken (after the observer's transient).
    pub samples: usize,
    /// Agents for which it broke at least once.
    pub agents: usize,
    /// The agent and sample that broke it by most; null when it held.
    pub worst: Option<WorstBreach>,
}

/// The sample at which an assumption broke by most.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WorstBreach {
    /// The agent.
    pub agent: String,
    /// When (s).
    pub t_s: f64,
    /// The value (m/s²).
    pub value_m_s2: f64,
    /// The bound it broke (m/s²).
    pub bound_m_s2: f64,
}

/// With the CBF filter, its assumptions (`docs/safety.md`, "When no collision is
/// guaranteed") as the run met them.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AssumptionsSummary {
    /// Assumption 3: the observer's error F − F̂ within `estimate_error` on each axis.
    pub observer_error: Breach,
    /// Assumption 2: the drift ‖F‖ within what braking leaves for it,
    /// (1 − `braking_fraction`)·r_W − √2·`estimate_error`.
    pub drift: Breach,
    /// Assumption 6: the filter's range (m) ...
    pub range_m: f64,
    /// ... and the range a pair closing at twice the speed cap needs (m).
    pub needed_range_m: f64,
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

/// When the agents reached their slots: each agent's first sample within the slot
/// tolerance of its slot (the leader's position plus its offset), and, for each agent with a
/// speed cap ([`crate::Scenario::speed_cap`]), its free-motion bound: the first time a
/// straight run at the cap from its start reaches its moving slot within the tolerance. No
/// law that keeps to the cap arrives sooner.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ArrivalSummary {
    /// How close to its slot counts as arrived (m).
    pub slot_tolerance_m: f64,
    /// Agents that arrived.
    pub arrived: usize,
    /// Agents.
    pub agents: usize,
    /// The median arrival over every agent (s); null unless more than half arrived.
    pub median_s: Option<f64>,
    /// The latest arrival (s); null unless every agent arrived.
    pub latest_s: Option<f64>,
    /// Each agent's first time within the tolerance (s; null if never).
    pub first_within_s: BTreeMap<String, Option<f64>>,
    /// The median free-motion bound over the capped agents (s).
    pub free_motion_median_s: Option<f64>,
    /// The latest free-motion bound (s): that of the slowest to reach its slot.
    pub free_motion_latest_s: Option<f64>,
    /// Stall episodes after the observer's transient: an agent beyond the tolerance whose
    /// distance to its slot did not shrink by `STALL_PROGRESS_M` (0.1 m) for `STALL_S` (5 s).
    pub stalls: usize,
    /// Agents that stalled at least once.
    pub stalled_agents: usize,
    /// The longest stall (s; one still going at the end counts to then); null without one.
    pub longest_stall_s: Option<f64>,
    /// Each capped agent's free-motion bound (s; null if its slot outran it to the end).
    pub free_motion_s: BTreeMap<String, Option<f64>>,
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
    /// more than [`SWING_TOLERANCE_M`](super::SWING_TOLERANCE_M) (an oscillating or diverging team).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub unsettled: Option<Unsettled>,
    /// What the safety filter did.
    pub safety: SafetySummary,
    /// How far the filter's assumptions held (absent without the filter).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub assumptions: Option<AssumptionsSummary>,
    /// Largest ‖x₁ − x_l − δ‖ over the last 10 s, per agent (m).
    pub tracking_error_last10s_m: BTreeMap<String, f64>,
    /// Mean ‖x₁ − x_l − δ‖ over the last 10 s, per agent (m).
    pub tracking_error_last10s_mean_m: BTreeMap<String, f64>,
    /// ‖x₁ − x_l − δ‖ at the last sample, per agent (m).
    pub final_tracking_error_m: BTreeMap<String, f64>,
    /// Agents within `simulation.slot_tolerance` of their slot at the last sample: a filter that
    /// keeps a crowd apart by stopping it scores low here.
    pub agents_at_slot: usize,
    /// When the agents reached their slots, beside how soon they could have.
    pub arrival: ArrivalSummary,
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
