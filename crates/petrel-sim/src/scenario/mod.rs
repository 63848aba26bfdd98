//! Scenario files (TOML): the schema ([`schema`]), validation, and building the laws and
//! plants a validated [`Scenario`] describes.
//!
//! A file is parsed with unknown fields refused, then every value is checked; all the errors
//! found are reported together, each with the path of its field (`agents[3].params.m_u`).

use crate::leader::Leader;
use crate::offsets::OffsetPath;
use crate::switching::GraphSchedule;
use crate::traffic::TrafficSpec;
use petrel_altitude::AltitudeReference;
use petrel_apf::ApfParams;
use petrel_colregs::{AssessParams, Guidance};
use petrel_consensus::CommGraph;
use petrel_core::Vec2;
use petrel_core::obstacle::Obstacle;
use petrel_formation::{ChannelParams, RadioChannel};
use petrel_observer::EsoParams;
use petrel_vehicles::hull::Hull;
use std::fmt;

mod build;
pub mod schema;
mod validate;

pub use schema::{
    AgentFile, AltitudeLaw, AltitudeSpec, AvoidanceLaw, AvoidanceSpec, CollisionCriterion,
    ControllerSpec, DisturbanceSpec, GraphModeSpec, GraphSpec, GuidanceKind, GuidanceSpec, Limits,
    MarkovSpec, NeighbourSearchSpec, ObserverSpec, SafetyFilterKind, SafetySpec, ScenarioFile,
    SensingSpec, SimulationSpec, UavModel,
};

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

impl ScenarioError {
    /// The error as `petrel` reports it: "invalid scenario", then each field at fault with
    /// its path, line and column, one to a line.
    pub fn report(&self) -> String {
        match self {
            Self::Invalid(list) => format!(
                "invalid scenario ({} error{}):\n  {}",
                list.len(),
                if list.len() == 1 { "" } else { "s" },
                self.to_string().replace('\n', "\n  ")
            ),
            _ => format!("invalid scenario: {self}"),
        }
    }
}

/// A validated agent.
#[derive(Debug, Clone, PartialEq)]
pub struct AgentConfig {
    name: String,
    file: AgentFile,
    gain: f64,
}

impl AgentConfig {
    /// Its name (unique in the scenario).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Its formation gain k_i (1/s²), `controller.gain` unless the agent sets its own.
    pub fn gain(&self) -> f64 {
        self.gain
    }

    /// Whether it is a UAV.
    pub fn is_uav(&self) -> bool {
        self.file.is_uav()
    }

    /// Its formation offset δ_i (m).
    pub fn offset(&self) -> Vec2 {
        self.file.offset()
    }

    /// How its formation offset moves (fixed unless the file says otherwise).
    pub fn offset_path(&self) -> OffsetPath {
        self.file.offset_path()
    }

    /// Its actuator limits.
    pub fn limits(&self) -> Limits {
        self.file.limits()
    }

    /// A USV's hull footprint and hand-point distance L (m); `None` for a UAV.
    pub fn hull(&self) -> Option<(Hull, f64)> {
        match &self.file {
            AgentFile::Usv { hull, params, .. } => Some((*hull, params.l)),
            AgentFile::Uav { .. } => None,
        }
    }

    /// A USV's top speed (m/s): the steady surge u at which its damping d_u·u + d_u1·u²
    /// of (4) takes its whole surge limit τ_u. `None` for a UAV or an unlimited τ_u.
    pub fn top_speed(&self) -> Option<f64> {
        match &self.file {
            AgentFile::Usv { limits, params, .. } => limits
                .tau_u
                .map(|tau| {
                    let (a, b) = (params.d_u1, params.d_u);
                    if a > 0.0 {
                        ((b * b + 4.0 * a * tau).sqrt() - b) / (2.0 * a)
                    } else {
                        tau / b
                    }
                })
                .filter(|u| u.is_finite()),
            AgentFile::Uav { .. } => None,
        }
    }

    /// The bound on each x-y input component the safety filter may command (infinite where
    /// unlimited): a USV's |τ_u| (N) and |τ_r| (N·m); a UAV's horizontal force per axis (N)
    /// at hover, within its thrust and tilt ([`Limits::uav_input_bound`]).
    pub fn input_bound(&self) -> Vec2 {
        match &self.file {
            AgentFile::Uav { limits, params, .. } => limits.uav_input_bound(params.m * params.g),
            AgentFile::Usv { limits, .. } => limits.usv_input_bound(),
        }
    }
}

/// A validated scenario, ready to run. Built only by validation, and changed only through
/// setters that validate again, so one that exists is always runnable.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    file: ScenarioFile,
    dt: f64,
    steps: usize,
    leader: Leader,
    /// `[graph]`, then each `[[graph.switch]]`.
    graphs: Vec<CommGraph>,
    agents: Vec<AgentConfig>,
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
    pub const PAPER_TOML: &'static str = include_str!("../../scenarios/paper.toml");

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
        let file: ScenarioFile = toml::from_str(text)
            .map_err(|e| ScenarioError::Parse(validate::parse_error(text, &e)))?;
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
        validate::validate(file)
    }

    /// The same scenario with `edit` applied to its file, validated again.
    fn edited(mut self, edit: impl FnOnce(&mut ScenarioFile)) -> Result<Self, ScenarioError> {
        edit(&mut self.file);
        Self::from_file(self.file)
    }

    /// The same scenario with another avoidance law.
    #[must_use]
    pub fn with_avoidance(mut self, law: AvoidanceLaw) -> Self {
        // Every law is valid with parameters that already are.
        self.file.avoidance.law = law;
        self
    }

    /// The same scenario with another safety filter (its parameters unchanged).
    #[must_use]
    pub fn with_safety(mut self, filter: SafetyFilterKind) -> Self {
        // The parameters were validated whatever the filter.
        self.file.safety.filter = filter;
        self
    }

    /// The same scenario lasting `seconds`.
    ///
    /// # Errors
    /// A duration that is not positive and finite, or too many steps.
    pub fn with_duration(self, seconds: f64) -> Result<Self, ScenarioError> {
        self.edited(|f| f.simulation.duration = seconds)
    }

    /// The same scenario with its UAVs simulated by `model`.
    #[must_use]
    pub fn with_uav_model(mut self, model: UavModel) -> Self {
        self.file.simulation.uav_model = model;
        self
    }

    /// The same scenario with its avoidance neighbours found by `search`.
    #[must_use]
    pub fn with_neighbour_search(mut self, search: NeighbourSearchSpec) -> Self {
        self.file.simulation.neighbour_search = search;
        self
    }

    /// The scenario's name (`name`, empty when the file gives none).
    pub fn name(&self) -> &str {
        &self.file.name
    }

    /// The control period dt = 1/`simulation.control_rate` (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The number of control steps.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// `simulation.control_rate` (Hz).
    pub fn control_rate(&self) -> f64 {
        self.file.simulation.control_rate
    }

    /// `simulation.duration` (s).
    pub fn duration(&self) -> f64 {
        self.file.simulation.duration
    }

    /// `simulation.slot_tolerance` (m): how close to its slot an agent counts as arrived.
    pub fn slot_tolerance(&self) -> f64 {
        self.file.simulation.slot_tolerance
    }

    /// RK4 sub-steps per control period.
    pub fn substeps(&self) -> usize {
        self.file.simulation.substeps
    }

    /// How the UAVs' true plants are simulated.
    pub fn uav_model(&self) -> UavModel {
        self.file.simulation.uav_model
    }

    /// `controller.link_cap` (m), ∞ when unset (the paper's consensus law).
    pub fn link_cap(&self) -> f64 {
        self.file.controller.link_cap.unwrap_or(f64::INFINITY)
    }

    /// How avoidance neighbours are found.
    pub fn neighbour_search(&self) -> NeighbourSearchSpec {
        self.file.simulation.neighbour_search
    }

    /// The virtual leader (12).
    pub fn leader(&self) -> &Leader {
        &self.leader
    }

    /// The communication graph at the start (`[graph]`).
    pub fn graph(&self) -> &CommGraph {
        &self.graphs[0]
    }

    /// Every graph the team may use: `[graph]`, then each `[[graph.switch]]`.
    pub fn graphs(&self) -> &[CommGraph] {
        &self.graphs
    }

    /// When the graph in use changes.
    pub fn graph_schedule(&self) -> GraphSchedule {
        let g = &self.file.graph;
        match g.markov {
            Some(m) => GraphSchedule::Markov {
                graphs: self.graphs.len(),
                mean_dwell_s: m.mean_dwell_s,
                seed: m.seed,
            },
            None if g.switch.is_empty() => GraphSchedule::Fixed,
            None => GraphSchedule::Timed(
                (g.switch.iter().enumerate())
                    .filter_map(|(k, mode)| mode.t_s.map(|t| (t, k + 1)))
                    .collect(),
            ),
        }
    }

    /// The agents, in graph order.
    pub fn agents(&self) -> &[AgentConfig] {
        &self.agents
    }

    /// The avoidance law's name.
    pub fn avoidance_law(&self) -> AvoidanceLaw {
        self.file.avoidance.law
    }

    /// The safety filter's name.
    pub fn safety_filter(&self) -> SafetyFilterKind {
        self.file.safety.filter
    }

    /// The speed cap of agent `i` (m/s): the safety filter's `max_speed` when a filter acts,
    /// and a USV's top speed under its surge limit, the lower; `None` when neither caps it.
    pub fn speed_cap(&self, i: usize) -> Option<f64> {
        let filter = (self.file.safety.filter != SafetyFilterKind::None)
            .then_some(self.file.safety.params.max_speed);
        match (filter, self.agents[i].top_speed()) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        }
    }

    /// What counts as a collision: judged in the summary, guarded by the filter.
    pub fn collision_criterion(&self) -> CollisionCriterion {
        self.file.safety.collision_criterion
    }

    /// The traffic ships.
    pub fn traffic(&self) -> &[TrafficSpec] {
        &self.file.traffic
    }

    /// The COLREGs guidance of the USVs' references, when the scenario asks for it.
    ///
    /// # Panics
    /// Never: validation checked the parameters.
    pub fn guidance(&self) -> Option<Guidance> {
        match self.file.guidance.law {
            GuidanceKind::None => None,
            GuidanceKind::Colregs => {
                Some(Guidance::new(self.file.guidance.params).expect("validated scenario"))
            }
        }
    }

    /// The radio between the agents.
    pub fn communication(&self) -> &ChannelParams {
        &self.file.communication
    }

    /// The neighbour channel of `[communication]`: ideal unless it asks for a radio.
    ///
    /// # Panics
    /// Never: validation built it.
    pub fn channel(&self) -> crate::laws::Channel {
        let p = self.file.communication;
        if p.is_ideal() {
            crate::laws::Channel::Ideal(())
        } else {
            crate::laws::Channel::Radio(
                RadioChannel::new(p, self.agents().len(), self.dt()).expect("validated scenario"),
            )
        }
    }

    /// The noise on the agents' own measurements.
    pub fn sensing(&self) -> &SensingSpec {
        &self.file.sensing
    }

    /// The static obstacles, with their names.
    ///
    /// # Panics
    /// Never: validation built each one.
    pub fn obstacles(&self) -> Vec<(String, Obstacle)> {
        self.file
            .obstacles
            .iter()
            .enumerate()
            .map(|(k, spec)| {
                (
                    crate::obstacles::name(spec, k),
                    spec.build().expect("validated scenario"),
                )
            })
            .collect()
    }

    /// The COLREGs assessment's parameters.
    pub fn colregs_params(&self) -> &AssessParams {
        &self.file.colregs
    }

    /// The avoidance parameters (radii r₁ < r₂ < r₃, gains).
    pub fn avoidance_params(&self) -> &ApfParams {
        &self.file.avoidance.params
    }

    /// The ESO's parameters, `None` without an observer.
    pub fn eso_params(&self) -> Option<EsoParams> {
        self.file.controller.observer.eso_params()
    }

    /// The UAVs' altitude reference at time `t` (s).
    pub fn altitude_reference(&self, t: f64) -> AltitudeReference {
        self.file.altitude.reference.at(t)
    }
}
