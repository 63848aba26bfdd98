//! Scenario files (TOML) and their validation.
//!
//! A file is parsed with unknown fields refused, then every value is checked; all the errors
//! found are reported together, each with the path of its field (`agents[3].params.m_u`).

use crate::laws::{Altitude, Avoidance, DisturbanceModel, Observer};
use crate::leader::{Leader, LeaderSpec};
use petrel_altitude::{
    AdaptiveAltitudeParams, AdaptiveFuzzyAltitude, PdAltitude, PdParams, Reference,
};
use petrel_apf::{ApfParams, ClassicApf, ImprovedApf};
use petrel_consensus::{CommGraph, GraphError, GraphKind};
use petrel_core::{Vec2, Vec3};
use petrel_observer::{Eso, EsoParams, NoObserver};
use petrel_vehicles::disturbance::{ConstantDisturbance, PaperDisturbance, RandomGust, UsvReading};
use petrel_vehicles::quadrotor::{AttitudeGains, QuadrotorParams};
use petrel_vehicles::usv::UsvParams;
use serde::Deserialize;
use std::fmt::{self, Write as _};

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
}

fn default_gain() -> f64 {
    2.0
}

impl Default for ControllerSpec {
    fn default() -> Self {
        Self {
            gain: default_gain(),
            observer: ObserverSpec::default(),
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

/// Which avoidance law the USVs use.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AvoidanceLaw {
    /// The improved, COLREGs-aware APF.
    #[default]
    Improved,
    /// Radial repulsion, no COLREGs.
    Classic,
    /// No avoidance.
    None,
}

impl AvoidanceLaw {
    /// Every law, in the order of the scenario file's comment.
    pub const ALL: [Self; 3] = [Self::Improved, Self::Classic, Self::None];

    /// The name used in scenario files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::Improved => "improved",
            Self::Classic => "classic",
            Self::None => "none",
        }
    }
}

impl std::str::FromStr for AvoidanceLaw {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|l| l.name() == s)
            .ok_or_else(|| {
                format!("unknown avoidance law {s:?}: expected improved, classic or none")
            })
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

/// `[[agents]]`, in graph order.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum AgentFile {
    /// A quadrotor.
    Uav {
        /// Display name (unique).
        name: String,
        /// Initial position [x, y, z] (m).
        position: [f64; 3],
        /// Initial velocity [ẋ, ẏ, ż] (m/s). Default at rest.
        #[serde(default)]
        velocity: [f64; 3],
        /// Formation offset δ_i (m).
        offset: [f64; 2],
        /// Formation gain k_i (1/s²). Default `controller.gain`.
        gain: Option<f64>,
        /// Actuator limits (`thrust`, `tilt_deg`). Default none.
        #[serde(default)]
        limits: Limits,
        /// Physical parameters. Default Table 1.
        #[serde(default)]
        params: QuadrotorParams,
        /// Inner attitude loop (full model only).
        #[serde(default)]
        attitude: AttitudeGains,
    },
    /// A surface vessel.
    Usv {
        /// Display name (unique).
        name: String,
        /// Initial hand-point position [x, y] (m), eq. (7).
        position: [f64; 2],
        /// Initial heading, degrees CCW from +x. Default 0.
        #[serde(default)]
        heading_deg: f64,
        /// Initial surge speed u (m/s). Default 0.1 (Assumption 3 asks v ≠ 0).
        #[serde(default = "default_surge")]
        surge: f64,
        /// Initial sway speed v (m/s). Default 0.
        #[serde(default)]
        sway: f64,
        /// Initial yaw rate r (rad/s). Default 0.
        #[serde(default)]
        yaw_rate: f64,
        /// Formation offset δ_i (m).
        offset: [f64; 2],
        /// Formation gain k_i (1/s²). Default `controller.gain`.
        gain: Option<f64>,
        /// Actuator limits (`tau_u`, `tau_r`). Default none.
        #[serde(default)]
        limits: Limits,
        /// Physical parameters. Default CyberShip II (Table 2).
        #[serde(default)]
        params: UsvParams,
    },
}

pub use crate::actuators::Limits;

fn default_surge() -> f64 {
    0.1
}

impl AgentFile {
    /// The agent's name.
    pub fn name(&self) -> &str {
        match self {
            Self::Uav { name, .. } | Self::Usv { name, .. } => name,
        }
    }

    /// The formation offset δ_i (m).
    pub fn offset(&self) -> Vec2 {
        match self {
            Self::Uav { offset, .. } | Self::Usv { offset, .. } => Vec2::from(*offset),
        }
    }

    /// The per-agent gain override.
    pub fn gain(&self) -> Option<f64> {
        match self {
            Self::Uav { gain, .. } | Self::Usv { gain, .. } => *gain,
        }
    }

    /// The actuator limits.
    pub fn limits(&self) -> Limits {
        match self {
            Self::Uav { limits, .. } | Self::Usv { limits, .. } => *limits,
        }
    }

    /// Whether the agent is a UAV.
    pub fn is_uav(&self) -> bool {
        matches!(self, Self::Uav { .. })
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
    /// Altitude control.
    #[serde(default)]
    pub altitude: AltitudeSpec,
    /// Disturbances.
    #[serde(default)]
    pub disturbance: DisturbanceSpec,
    /// The agents, in graph order.
    pub agents: Vec<AgentFile>,
}

/// One invalid field.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FieldError {
    /// The field's path, e.g. `agents[3].params.m_u` (empty when it cannot be told).
    pub path: String,
    /// What is wrong, with the value.
    pub message: String,
    /// 1-based line in the file: of the field, or of its closest written ancestor when the
    /// field is absent (a default). `None` without file text.
    pub line: Option<usize>,
    /// 1-based column, with `line`.
    pub column: Option<usize>,
}

impl FieldError {
    fn new(path: &str, message: String) -> Self {
        Self {
            path: path.to_string(),
            message,
            line: None,
            column: None,
        }
    }

    fn at(mut self, text: &str, offset: Option<usize>) -> Self {
        if let Some(o) = offset {
            let (l, c) = crate::locate::line_column(text, o);
            self.line = Some(l);
            self.column = Some(c);
        }
        self
    }
}

impl fmt::Display for FieldError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let path = if self.path.is_empty() {
            "scenario"
        } else {
            &self.path
        };
        match (self.line, self.column) {
            (Some(l), Some(c)) => write!(f, "{path} (line {l}, column {c}): {}", self.message),
            _ => write!(f, "{path}: {}", self.message),
        }
    }
}

/// Why a scenario cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScenarioError {
    /// The file cannot be read.
    #[error("cannot read {path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// The OS error.
        message: String,
    },
    /// The text is not valid TOML, or does not fit the schema (unknown field, wrong type,
    /// missing field), with the field's path, line and column, and for a misspelt name the
    /// nearest valid one.
    #[error("{0}")]
    Parse(FieldError),
    /// Values out of their domains: every error found.
    #[error("{}", .0.iter().map(ToString::to_string).collect::<Vec<_>>().join("\n"))]
    Invalid(Vec<FieldError>),
}

/// A validated agent.
#[derive(Debug, Clone, PartialEq)]
pub struct AgentConfig {
    /// Its name.
    pub name: String,
    /// Its file entry (validated).
    pub file: AgentFile,
    /// Its formation gain k_i.
    pub gain: f64,
}

/// A validated scenario, ready to run.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// The file it came from (validated).
    pub file: ScenarioFile,
    /// The control period (s).
    pub dt: f64,
    /// The number of control steps.
    pub steps: usize,
    /// The leader.
    pub leader: Leader,
    /// The graph.
    pub graph: CommGraph,
    /// The agents.
    pub agents: Vec<AgentConfig>,
}

impl Scenario {
    /// Reads and validates a scenario file.
    ///
    /// # Errors
    /// I/O, parse or validation errors.
    pub fn load(path: &std::path::Path) -> Result<Self, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|e| ScenarioError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Self::parse(&text)
    }

    /// The text of the paper's Section 4 study (`scenarios/paper.toml`), shipped inside this
    /// crate so a dependent crate has it too.
    pub const PAPER_TOML: &'static str = include_str!("../scenarios/paper.toml");

    /// The paper's Section 4 study: one UAV and four USVs with the improved APF.
    ///
    /// # Panics
    /// Never: the shipped file is valid (a test parses it).
    pub fn paper() -> Self {
        Self::parse(Self::PAPER_TOML).expect("the shipped paper scenario is valid")
    }

    /// Parses and validates scenario text.
    ///
    /// # Errors
    /// Parse or validation errors.
    pub fn parse(text: &str) -> Result<Self, ScenarioError> {
        let file: ScenarioFile =
            toml::from_str(text).map_err(|e| ScenarioError::Parse(parse_error(text, &e)))?;
        Self::from_file(file).map_err(|e| match e {
            ScenarioError::Invalid(list) => ScenarioError::Invalid(
                list.into_iter()
                    .map(|f| {
                        let offset = crate::locate::locate(text, &f.path);
                        f.at(text, offset)
                    })
                    .collect(),
            ),
            other => other,
        })
    }

    /// Validates a parsed file.
    ///
    /// # Errors
    /// Every value out of its domain.
    pub fn from_file(file: ScenarioFile) -> Result<Self, ScenarioError> {
        let mut errs = Errors::default();
        let sim = &file.simulation;
        errs.positive("simulation.duration", sim.duration);
        errs.positive("simulation.control_rate", sim.control_rate);
        if !(1..=1000).contains(&sim.substeps) {
            errs.push(
                "simulation.substeps",
                format!("must be between 1 and 1000, got {}", sim.substeps),
            );
        }
        let dt = 1.0 / sim.control_rate;
        let steps = (sim.duration / dt).round();
        if steps > 1e8 {
            errs.push(
                "simulation.duration",
                format!("{steps} control steps is more than 1e8"),
            );
        }
        let leader = Leader::new(file.leader.clone())
            .map_err(|(f, m)| errs.push(&format!("leader.{f}"), m))
            .ok();

        errs.positive("controller.gain", file.controller.gain);
        // The observer's stability depends on dt: checked only when the rate itself is valid.
        let dt_valid = dt.is_finite() && dt > 0.0;
        if let (Some(p), true) = (file.controller.observer.eso_params(), dt_valid) {
            if let Err(e) = Eso::<2>::new(p, dt) {
                errs.push(&format!("controller.observer.{}", e.field()), e.to_string());
            }
        }
        if let Err(e) = file.avoidance.params.validate() {
            errs.push(&format!("avoidance.params.{}", e.field()), e.to_string());
        }
        if let Err(e) = file.altitude.reference.validate() {
            errs.push("altitude.reference", e.to_string());
        }
        if let Err(e) = file.altitude.adaptive.validate() {
            errs.push(&format!("altitude.adaptive.{}", e.field()), e.to_string());
        }
        if let Err(e) = PdAltitude::new(file.altitude.pd) {
            errs.push(&format!("altitude.pd.{}", e.field()), e.to_string());
        }
        validate_disturbance(&file.disturbance, &mut errs);

        if file.agents.is_empty() {
            errs.push("agents", "at least one agent is needed".into());
        }
        let mut seen = std::collections::HashSet::new();
        for (i, a) in file.agents.iter().enumerate() {
            if !seen.insert(a.name()) {
                errs.push(
                    &format!("agents[{i}].name"),
                    format!("duplicate name {:?}", a.name()),
                );
            }
        }
        let agents: Vec<AgentConfig> = file
            .agents
            .iter()
            .enumerate()
            .map(|(i, a)| validate_agent(i, a, &file, &mut errs))
            .collect();
        let graph = build_graph(&file, &mut errs);
        match (errs.0.is_empty(), leader, graph) {
            (true, Some(leader), Some(graph)) => Ok(Self {
                file,
                dt,
                steps: steps as usize,
                leader,
                graph,
                agents,
            }),
            _ => Err(ScenarioError::Invalid(errs.0)),
        }
    }

    /// The same scenario with another avoidance law.
    #[must_use]
    pub fn with_avoidance(mut self, law: AvoidanceLaw) -> Self {
        self.file.avoidance.law = law;
        self
    }

    /// The avoidance law, built.
    ///
    /// # Panics
    /// Never: the parameters were validated.
    pub fn avoidance(&self) -> Avoidance {
        let p = self.file.avoidance.params;
        match self.file.avoidance.law {
            AvoidanceLaw::Improved => Avoidance::Improved(ImprovedApf::new(p).expect("validated")),
            AvoidanceLaw::Classic => Avoidance::Classic(ClassicApf::new(p).expect("validated")),
            AvoidanceLaw::None => Avoidance::None,
        }
    }

    /// The improved APF with the scenario's parameters, used to classify encounters for the
    /// event log whatever law acts.
    ///
    /// # Panics
    /// Never: the parameters were validated.
    pub fn classifier(&self) -> ImprovedApf {
        ImprovedApf::new(self.file.avoidance.params).expect("validated")
    }

    /// A fresh observer for one agent.
    ///
    /// # Panics
    /// Never: the gains were validated at this period.
    pub fn observer(&self) -> Observer {
        match self.file.controller.observer.eso_params() {
            Some(p) => Observer::Eso(Eso::new(p, self.dt).expect("validated")),
            None => Observer::None(NoObserver::new(self.dt)),
        }
    }

    /// A fresh altitude law for one UAV.
    ///
    /// # Panics
    /// Never: the parameters were validated.
    pub fn altitude_law(&self) -> Altitude {
        let a = &self.file.altitude;
        match a.law {
            AltitudeLaw::Adaptive => Altitude::Adaptive(
                AdaptiveFuzzyAltitude::new(a.adaptive.clone()).expect("validated"),
            ),
            AltitudeLaw::Pd => Altitude::Pd(PdAltitude::new(a.pd).expect("validated")),
        }
    }

    /// The disturbance acting on agent `index`.
    pub fn disturbance(&self, index: usize) -> DisturbanceModel {
        match self.file.disturbance {
            DisturbanceSpec::None => DisturbanceModel::None,
            DisturbanceSpec::Paper { usv_reading } => {
                DisturbanceModel::Paper(PaperDisturbance { usv_reading })
            }
            DisturbanceSpec::Constant {
                usv_force,
                usv_moment,
                uav_accel,
            } => DisturbanceModel::Constant(ConstantDisturbance {
                usv_force: Vec2::from(usv_force),
                usv_moment,
                uav_accel: Vec3::from(uav_accel),
            }),
            DisturbanceSpec::Gust {
                usv_force_rms,
                uav_accel_rms,
                omega_min,
                omega_max,
            } => {
                let seed = self
                    .file
                    .simulation
                    .seed
                    .wrapping_mul(0x9E37_79B9)
                    .wrapping_add(index as u64);
                DisturbanceModel::Gust(Box::new(RandomGust::new(
                    seed,
                    usv_force_rms,
                    uav_accel_rms,
                    omega_min,
                    omega_max,
                )))
            }
        }
    }
}

/// Checks agent `i` and returns it with its gain resolved.
fn validate_agent(i: usize, a: &AgentFile, file: &ScenarioFile, errs: &mut Errors) -> AgentConfig {
    let at = |f: &str| format!("agents[{i}].{f}");
    if a.name().is_empty() {
        errs.push(&at("name"), "must not be empty".into());
    }
    errs.finite(&at("offset"), &[a.offset().x, a.offset().y]);
    let gain = a.gain().unwrap_or(file.controller.gain);
    if a.gain().is_some() {
        errs.positive(&at("gain"), gain);
    }
    let limits = a.limits();
    for (field, value, applies) in [
        ("tau_u", limits.tau_u, !a.is_uav()),
        ("tau_r", limits.tau_r, !a.is_uav()),
        ("thrust", limits.thrust, a.is_uav()),
        ("tilt_deg", limits.tilt_deg, a.is_uav()),
    ] {
        if let Some(v) = value {
            let path = at(&format!("limits.{field}"));
            if !applies {
                errs.push(
                    &path,
                    format!(
                        "applies to {} only",
                        if a.is_uav() { "USVs" } else { "UAVs" }
                    ),
                );
            } else if !(v.is_finite() && v > 0.0) || (field == "tilt_deg" && v >= 90.0) {
                errs.push(
                    &path,
                    format!(
                        "must be positive and finite{}, got {v}",
                        if field == "tilt_deg" {
                            " and below 90"
                        } else {
                            ""
                        }
                    ),
                );
            }
        }
    }
    match a {
        AgentFile::Uav {
            position,
            velocity,
            params,
            attitude,
            ..
        } => {
            errs.finite(&at("position"), position);
            errs.finite(&at("velocity"), velocity);
            if let Err(e) = params.validate() {
                errs.push(&at(&format!("params.{}", e.field())), e.to_string());
            }
            if let Err(e) = attitude.validate() {
                errs.push(&at(&format!("attitude.{}", e.field())), e.to_string());
            }
        }
        AgentFile::Usv {
            position,
            heading_deg,
            surge,
            sway,
            yaw_rate,
            params,
            ..
        } => {
            errs.finite(&at("position"), position);
            for (f, v) in [
                ("heading_deg", heading_deg),
                ("surge", surge),
                ("sway", sway),
                ("yaw_rate", yaw_rate),
            ] {
                errs.finite(&at(f), &[*v]);
            }
            if let Err(e) = params.validate() {
                errs.push(&at(&format!("params.{}", e.field())), e.to_string());
            }
        }
    }
    AgentConfig {
        name: a.name().to_string(),
        file: a.clone(),
        gain,
    }
}

/// A TOML or schema error as a field error: the path of the key at the error's position, the
/// message without TOML's source snippet, and a suggestion for a misspelt name.
fn parse_error(text: &str, e: &toml::de::Error) -> FieldError {
    let mut offset = e.span().map(|s| s.start);
    let mut path = offset
        .and_then(|o| crate::locate::path_at(text, o))
        .unwrap_or_default();
    let mut message = e.message().trim().to_string();
    // Inside internally tagged tables the reported position is the enclosing table: find the
    // misspelt key itself below it.
    if let Some(name) = crate::locate::unknown_field(&message) {
        let top = path.split(['.', '[']).next().unwrap_or_default();
        if let Some((p, o)) = crate::locate::find_key(text, name, top) {
            path = p;
            offset = Some(o);
        }
    }
    // Inside internally tagged tables a type error is reported at the first element of the
    // array or at the table: find the value it is about.
    if path.is_empty() {
        // Reported at a `[table]` header: that table.
        path = offset.map(|o| table_header(text, o)).unwrap_or_default();
    }
    if crate::locate::unknown_field(&message).is_none() {
        if let Some((p, o)) = crate::locate::refine(text, &path, &message, probe) {
            path = p;
            offset = Some(o);
        }
    }
    if let Some(s) = crate::locate::suggestion(&message) {
        let _ = write!(message, "; did you mean `{s}`?");
    }
    FieldError::new(&path, message).at(text, offset)
}

/// The dotted name of the `[table]` or `[[array]]` header on the line at byte `offset`, or "".
fn table_header(text: &str, offset: usize) -> String {
    let start = text[..offset.min(text.len())]
        .rfind('\n')
        .map_or(0, |i| i + 1);
    let line = text[start..].lines().next().unwrap_or_default();
    line.trim_start()
        .trim_start_matches('[')
        .split(']')
        .next()
        .filter(|_| line.trim_start().starts_with('['))
        .map(|name| name.trim().to_string())
        .unwrap_or_default()
}

/// The error message deserialising one element of the array `top` gives, if any.
fn probe(top: &str, element: &toml::Value) -> Option<String> {
    let message = |e: toml::de::Error| e.message().trim().to_string();
    match top {
        "agents" => AgentFile::deserialize(element.clone()).err().map(message),
        _ => None,
    }
}

/// The communication graph from whichever form the file uses.
fn build_graph(file: &ScenarioFile, errs: &mut Errors) -> Option<CommGraph> {
    let g = &file.graph;
    let kind = if g.directed {
        GraphKind::Directed
    } else {
        GraphKind::Undirected
    };
    let n = file.agents.len();
    let built = match (&g.adjacency, &g.links) {
        (Some(rows), None) => {
            if rows.len() != n {
                errs.push(
                    "graph.adjacency",
                    format!("has {} rows but there are {n} agents", rows.len()),
                );
                return None;
            }
            CommGraph::from_rows(rows, &g.leader, kind)
        }
        (None, Some(links)) => CommGraph::from_edges(n, links, &g.leader, kind),
        (Some(_), Some(_)) => {
            errs.push("graph", "give either adjacency or links, not both".into());
            return None;
        }
        (None, None) => {
            errs.push(
                "graph",
                "needs adjacency (dense rows) or links ([i, j, weight] triples)".into(),
            );
            return None;
        }
    };
    let field = if g.links.is_some() {
        "graph.links"
    } else {
        "graph.adjacency"
    };
    built
        .map_err(|e| {
            let path = match e {
                GraphError::LeaderLength { .. }
                | GraphError::BadLeaderWeight { .. }
                | GraphError::NoLeaderLink => "graph.leader",
                _ => field,
            };
            errs.push(path, name_agents(&e, &file.agents));
        })
        .ok()
}

/// The graph error's message, with agent indices followed by their names.
fn name_agents(e: &GraphError, agents: &[AgentFile]) -> String {
    match e {
        GraphError::Unreachable { agents: idx } => {
            let names: Vec<String> = idx
                .iter()
                .map(|&i| format!("{i} ({})", agents[i].name()))
                .collect();
            format!(
                "the leader reaches nobody among agents {}: no path of links leads from the leader to them",
                names.join(", ")
            )
        }
        other => other.to_string(),
    }
}

fn validate_disturbance(d: &DisturbanceSpec, errs: &mut Errors) {
    match d {
        DisturbanceSpec::None | DisturbanceSpec::Paper { .. } => {}
        DisturbanceSpec::Constant {
            usv_force,
            usv_moment,
            uav_accel,
        } => {
            errs.finite("disturbance.usv_force", usv_force);
            errs.finite("disturbance.usv_moment", &[*usv_moment]);
            errs.finite("disturbance.uav_accel", uav_accel);
        }
        DisturbanceSpec::Gust {
            usv_force_rms,
            uav_accel_rms,
            omega_min,
            omega_max,
        } => {
            for (f, v) in [
                ("usv_force_rms", usv_force_rms),
                ("uav_accel_rms", uav_accel_rms),
            ] {
                if !(v.is_finite() && *v >= 0.0) {
                    errs.push(
                        &format!("disturbance.{f}"),
                        format!("must be non-negative and finite, got {v}"),
                    );
                }
            }
            errs.positive("disturbance.omega_min", *omega_min);
            errs.positive("disturbance.omega_max", *omega_max);
            if omega_min > omega_max {
                errs.push(
                    "disturbance.omega_max",
                    format!("must be >= omega_min = {omega_min}, got {omega_max}"),
                );
            }
        }
    }
}

/// Collected field errors.
#[derive(Default)]
struct Errors(Vec<FieldError>);

impl Errors {
    fn push(&mut self, path: &str, message: String) {
        self.0.push(FieldError::new(path, message));
    }

    fn positive(&mut self, path: &str, v: f64) {
        if !(v.is_finite() && v > 0.0) {
            self.push(path, format!("must be positive and finite, got {v}"));
        }
    }

    fn finite(&mut self, path: &str, v: &[f64]) {
        if let Some(x) = v.iter().find(|x| !x.is_finite()) {
            self.push(path, format!("must be finite, got {x}"));
        }
    }
}
