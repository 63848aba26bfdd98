//! The scenario file's schema: every table of the TOML file as a serde type, with unknown
//! fields refused. Only the scenario module reads it; the rest of the crate asks [`Scenario`].
//!
//! [`Scenario`]: super::Scenario

mod agent;
mod choices;

use crate::leader::LeaderSpec;
use crate::obstacles::ObstacleSpec;
use crate::traffic::TrafficSpec;
use petrel_altitude::{AdaptiveAltitudeParams, PdParams, Reference};
use petrel_apf::ApfParams;
use petrel_colregs::{AssessParams, GuidanceParams};
use petrel_formation::ChannelParams;
use petrel_observer::EsoParams;
use petrel_safety::CbfParams;
use petrel_vehicles::disturbance::UsvReading;
use serde::Deserialize;

pub use agent::{AgentFile, Limits};
pub use choices::{AvoidanceLaw, CollisionCriterion, SafetyFilterKind};

/// `[simulation]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulationSpec {
    /// Simulated time (s).
    pub duration: f64,
    /// Control rate (Hz). Default 100.
    #[serde(default = "default_rate")]
    pub control_rate: f64,
    /// RK4 steps per control period, input held. Default 1 (on the paper's study 1 and 4 sub-steps
    /// differ by less than 1e-8 m); raise it for stiffer plants.
    #[serde(default = "default_substeps")]
    pub substeps: usize,
    /// Seed of random models (gusts). Default 0.
    #[serde(default)]
    pub seed: u64,
    /// How UAVs are simulated. Default `reduced`.
    #[serde(default)]
    pub uav_model: UavModel,
    /// How avoidance neighbours are found. Default `grid`; `all_pairs` gives the same forces
    /// bit for bit, at O(N²) per step.
    #[serde(default)]
    pub neighbour_search: NeighbourSearchSpec,
    /// How close to its slot an agent counts as arrived in the summary (`arrival`,
    /// `agents_at_slot`) (m). Default 0.5.
    #[serde(default = "default_slot_tolerance")]
    pub slot_tolerance: f64,
}

fn default_slot_tolerance() -> f64 {
    crate::metrics::SLOT_TOLERANCE_M
}

/// `simulation.neighbour_search`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NeighbourSearchSpec {
    /// The spatial hash grid.
    #[default]
    Grid,
    /// Every pair.
    AllPairs,
}

fn default_rate() -> f64 {
    100.0
}

fn default_substeps() -> usize {
    1
}

/// How a UAV's true plant is simulated.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum UavModel {
    /// The reduced translational model (3), flown by the commanded force directly.
    #[default]
    Reduced,
    /// The full model (1)–(2) with its inner attitude loop.
    Full,
}

/// `[graph]`: exactly one of `adjacency` (dense) and `links` (sparse, for large fleets).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GraphSpec {
    /// Adjacency rows, in agent order: `adjacency[i][j]` = a_ij (agent i hears agent j).
    pub adjacency: Option<Vec<Vec<f64>>>,
    /// Links `[i, j, a_ij]` (agent indices from 0); undirected links are added both ways.
    pub links: Option<Vec<(usize, usize, f64)>>,
    /// Leader weights b_i, one per agent.
    pub leader: Vec<f64>,
    /// Directed links. Default false (the paper's undirected graph).
    #[serde(default)]
    pub directed: bool,
    /// Other graphs the team switches to (`[[graph.switch]]`): at given times, or between
    /// which a Markov chain jumps (`graph.markov`). Default none: the graph is fixed.
    #[serde(default)]
    pub switch: Vec<GraphModeSpec>,
    /// Markov switching among this graph and the `switch` graphs. Default none.
    pub markov: Option<MarkovSpec>,
}

/// `[[graph.switch]]`: a graph the team switches to, given as `[graph]` is, with the same
/// agents and direction.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GraphModeSpec {
    /// When the team switches to it (s), increasing along the list; absent under
    /// `graph.markov`, whose chain decides.
    pub t_s: Option<f64>,
    /// Adjacency rows, as in `[graph]`.
    pub adjacency: Option<Vec<Vec<f64>>>,
    /// Links `[i, j, a_ij]`, as in `[graph]`.
    pub links: Option<Vec<(usize, usize, f64)>>,
    /// Leader weights b_i. Default `[graph]`'s.
    pub leader: Option<Vec<f64>>,
}

/// `[graph.markov]`: the graph in use jumps, at random times, to another of the graphs
/// (`[graph]` and each `[[graph.switch]]`), chosen uniformly.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MarkovSpec {
    /// The mean time between jumps (s): each control step jumps with probability
    /// 1 − exp(−dt / mean_dwell_s).
    pub mean_dwell_s: f64,
    /// Seed of the jumps. Default 1.
    #[serde(default = "default_seed")]
    pub seed: u64,
}

fn default_seed() -> u64 {
    1
}

/// `[controller]`: the formation law (24).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerSpec {
    /// Default formation gain k_i (1/s²); an agent's `gain` overrides it. Default 2.
    #[serde(default = "default_gain")]
    pub gain: f64,
    /// The observer. Default the ESO at ω_o = 40 rad/s.
    #[serde(default)]
    pub observer: ObserverSpec,
    /// The longest formation-relative offset to a neighbour that the consensus errors
    /// (22)–(23) take at full weight (m); a farther neighbour's terms are scaled down to it
    /// (`FormationController::with_link_cap`). Default none: the paper's law.
    #[serde(default)]
    pub link_cap: Option<f64>,
}

fn default_gain() -> f64 {
    2.0
}

impl Default for ControllerSpec {
    fn default() -> Self {
        Self {
            gain: default_gain(),
            observer: ObserverSpec::default(),
            link_cap: None,
        }
    }
}

/// `[controller.observer]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ObserverSpec {
    /// The ESO (19) in bandwidth form, α = (3, 3, 1), ε = 1/ω_o.
    Eso {
        /// Observer bandwidth ω_o (rad/s). Default 40.
        #[serde(default = "default_omega_o")]
        omega_o: f64,
    },
    /// The ESO (19) with explicit gains.
    EsoGains(EsoParams),
    /// No observer (F̂ = 0).
    None,
}

fn default_omega_o() -> f64 {
    40.0
}

impl Default for ObserverSpec {
    fn default() -> Self {
        Self::Eso {
            omega_o: default_omega_o(),
        }
    }
}

impl ObserverSpec {
    /// The ESO gains, if any.
    pub fn eso_params(&self) -> Option<EsoParams> {
        match *self {
            Self::Eso { omega_o } => Some(EsoParams::bandwidth(omega_o)),
            Self::EsoGains(p) => Some(p),
            Self::None => None,
        }
    }
}

/// `[avoidance]`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AvoidanceSpec {
    /// The law. Default `improved`.
    #[serde(default)]
    pub law: AvoidanceLaw,
    /// Its parameters (`[avoidance.params]`). Also used to classify encounters for the event
    /// log whatever the law.
    #[serde(default)]
    pub params: ApfParams,
}

/// `[sensing]`: seeded Gaussian noise on what each agent measures of itself, in the x-y
/// plane (`docs/sensing.md`). Zero by default: the true state.
#[derive(Debug, Clone, Copy, Default, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SensingSpec {
    /// σ of each position component (m), as GNSS would give. Default 0.
    pub position_sigma_m: f64,
    /// σ of each velocity component (m/s). Default 0.
    pub velocity_sigma_m_s: f64,
    /// σ of the heading, as a compass would give (degrees). Default 0.
    pub heading_sigma_deg: f64,
    /// Seed of the noise. Default 0.
    pub seed: u64,
    /// How the team detects traffic ships (radar or AIS). Default: every ship, exactly, at
    /// every step.
    pub traffic: DetectionSpec,
}

/// `[sensing.traffic]`: the team's picture of the traffic ships, shared by its vessels.
#[derive(Debug, Clone, Copy, Default, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DetectionSpec {
    /// A ship is detected only within this range of some USV (m). Default unlimited.
    pub range_m: Option<f64>,
    /// Detections are refreshed at this rate (Hz); in between each is extrapolated at its
    /// detected velocity, and its age grows. Default: every control step.
    pub rate_hz: Option<f64>,
    /// σ of each position component of a detection (m). Default 0.
    pub position_sigma_m: f64,
    /// σ of each velocity component of a detection (m/s). Default 0.
    pub velocity_sigma_m_s: f64,
}

impl SensingSpec {
    /// Whether any noise is asked for on the agents' own measurements.
    pub fn noisy(&self) -> bool {
        self.position_sigma_m > 0.0 || self.velocity_sigma_m_s > 0.0 || self.heading_sigma_deg > 0.0
    }
}

impl DetectionSpec {
    /// Whether the picture differs from the truth.
    pub fn imperfect(&self) -> bool {
        self.range_m.is_some()
            || self.rate_hz.is_some()
            || self.position_sigma_m > 0.0
            || self.velocity_sigma_m_s > 0.0
    }
}

/// `[guidance]`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GuidanceSpec {
    /// The guidance. Default `none`: each USV's reference follows its offset's path.
    #[serde(default)]
    pub law: GuidanceKind,
    /// Its parameters (`[guidance.params]`, every field optional; units and defaults in
    /// `docs/colregs.md`).
    #[serde(default)]
    pub params: GuidanceParams,
}

/// `guidance.law`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GuidanceKind {
    /// None (the paper's).
    #[default]
    None,
    /// COLREGs guidance (`petrel_colregs::Guidance`): each USV's reference turns away from
    /// the vessels it must keep clear of, early and to starboard.
    Colregs,
}

/// `[safety]`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SafetySpec {
    /// The filter. Default `none`.
    #[serde(default)]
    pub filter: SafetyFilterKind,
    /// Its parameters (`[safety.params]`, every field optional; units and defaults in
    /// `docs/safety.md`).
    #[serde(default)]
    pub params: CbfParams,
    /// What counts as a collision: judged in the summary, and what the filter guards. Default
    /// `hand_point` (the paper's).
    #[serde(default)]
    pub collision_criterion: CollisionCriterion,
}

/// Which altitude law the UAVs use.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AltitudeLaw {
    /// The adaptive fuzzy law (28)–(33).
    #[default]
    Adaptive,
    /// PD with gravity compensation.
    Pd,
}

/// `[altitude]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AltitudeSpec {
    /// The law. Default `adaptive`.
    #[serde(default)]
    pub law: AltitudeLaw,
    /// The altitude reference c_p(t). Default constant 10 m.
    #[serde(default = "default_reference")]
    pub reference: Reference,
    /// Parameters of the adaptive law (`[altitude.adaptive]`).
    #[serde(default)]
    pub adaptive: AdaptiveAltitudeParams,
    /// Gains of the PD law (`[altitude.pd]`).
    #[serde(default)]
    pub pd: PdParams,
}

fn default_reference() -> Reference {
    Reference::Constant { altitude: 10.0 }
}

impl Default for AltitudeSpec {
    fn default() -> Self {
        Self {
            law: AltitudeLaw::default(),
            reference: default_reference(),
            adaptive: AdaptiveAltitudeParams::default(),
            pd: PdParams::default(),
        }
    }
}

/// `[disturbance]`: the same model acts on every agent (a gust is seeded per agent).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum DisturbanceSpec {
    /// No disturbance.
    None,
    /// The paper's Section 4 signals.
    Paper {
        /// How the USV signal acts. Default `earth_force`.
        #[serde(default)]
        usv_reading: UsvReading,
    },
    /// A steady current and wind.
    Constant {
        /// Earth-frame force on each USV (N). Default 0.
        #[serde(default)]
        usv_force: [f64; 2],
        /// Yaw moment on each USV (N·m). Default 0.
        #[serde(default)]
        usv_moment: f64,
        /// Acceleration on each UAV (m/s²). Default 0.
        #[serde(default)]
        uav_accel: [f64; 3],
    },
    /// A seeded random gust, seeded by `simulation.seed` and the agent's index.
    Gust {
        /// RMS force per Earth axis on a USV (N).
        usv_force_rms: f64,
        /// RMS acceleration per axis on a UAV (m/s²).
        uav_accel_rms: f64,
        /// Lowest frequency (rad/s). Default 0.05.
        #[serde(default = "default_omega_min")]
        omega_min: f64,
        /// Highest frequency (rad/s). Default 1.
        #[serde(default = "default_omega_max")]
        omega_max: f64,
    },
}

fn default_omega_min() -> f64 {
    0.05
}

fn default_omega_max() -> f64 {
    1.0
}

impl Default for DisturbanceSpec {
    fn default() -> Self {
        Self::Paper {
            usv_reading: UsvReading::default(),
        }
    }
}

/// A whole scenario file.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// A title for reports.
    #[serde(default)]
    pub name: String,
    /// Timing.
    pub simulation: SimulationSpec,
    /// The virtual leader.
    pub leader: LeaderSpec,
    /// The communication graph.
    pub graph: GraphSpec,
    /// The formation law.
    #[serde(default)]
    pub controller: ControllerSpec,
    /// Collision avoidance.
    #[serde(default)]
    pub avoidance: AvoidanceSpec,
    /// The safety filter.
    #[serde(default)]
    pub safety: SafetySpec,
    /// The COLREGs assessment's ranges and thresholds (`docs/colregs.md`).
    #[serde(default)]
    pub colregs: AssessParams,
    /// COLREGs guidance of the USVs' references (`docs/colregs.md`).
    #[serde(default)]
    pub guidance: GuidanceSpec,
    /// The radio between the agents (`docs/communication.md`); ideal by default.
    #[serde(default)]
    pub communication: ChannelParams,
    /// Noise on the agents' own measurements.
    #[serde(default)]
    pub sensing: SensingSpec,
    /// Altitude control.
    #[serde(default)]
    pub altitude: AltitudeSpec,
    /// Disturbances.
    #[serde(default)]
    pub disturbance: DisturbanceSpec,
    /// The agents, in graph order.
    pub agents: Vec<AgentFile>,
    /// Traffic ships: vessels outside the team that keep their course or route.
    #[serde(default)]
    pub traffic: Vec<TrafficSpec>,
    /// Static obstacles: islands, piers, banks.
    #[serde(default)]
    pub obstacles: Vec<ObstacleSpec>,
}
