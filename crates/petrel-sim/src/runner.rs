//! The runner: zero-order-hold control at the control rate, RK4 plants in between.
//!
//! Each control step at t_k: measure every agent; the formation controller computes the
//! inputs (neighbour channel, nominal law with the observers' F̂_k, the consensus errors and
//! the avoidance law, safety filter); the plant side applies each vehicle's actuator limits;
//! the observers advance with the G·u the plant actually receives
//! ([`Body::applied_acceleration`]); the step observer (recording, metrics, exporters) sees the
//! sample; the plants advance to t_{k+1} with the inputs held. After every step the states
//! are checked: a non-finite or runaway value stops the run with the time, the agent and the
//! quantity.
//!
//! [`Simulation`] is generic over the controller's laws and stages, with the scenario's
//! enums and `()` stages as defaults; [`Simulation::map_controller`] swaps any of them.

use crate::actuators::{AppliedInput, Limits};
use crate::body::{Body, BodyInput};
use crate::laws::{Altitude, Avoidance, Channel, DisturbanceModel, Observer, Safety};
use crate::observe::{StepContext, StepObserver};
use crate::offsets::OffsetPath;
use crate::record::{Detail, Recording};
use crate::scenario::{AgentConfig, NeighbourSearchSpec, Scenario};
use crate::switching::Switcher;
use petrel_colregs::{Course, Guidance};
use petrel_core::rng::SplitMix64;
use petrel_core::{Mat2, Vec2};
use petrel_formation::petrel_altitude::AltitudeController;
use petrel_formation::petrel_apf::{CollisionAvoidance, NeighbourGrid, VesselState};
use petrel_formation::petrel_observer::DisturbanceObserver;
use petrel_formation::{
    AgentCommand, AgentKind, AgentMeasurement, AgentSpec, FormationController, FormationError,
    LeaderState, NeighbourChannel, NeighbourSearch, NeighbourView, PARALLEL_FROM, SafetyFilter,
};
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};

/// Why a run stopped early.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// A state or input became non-finite or ran away.
    #[error("simulation diverged at t = {t:.3} s: agent {agent} has {quantity} = {value}")]
    Diverged {
        /// Simulated time (s).
        t: f64,
        /// The agent's name.
        agent: String,
        /// The state or input component.
        quantity: String,
        /// Its value.
        value: f64,
    },
    /// The run was asked to stop (an interrupt).
    #[error("interrupted at t = {t:.3} s")]
    Interrupted {
        /// Simulated time (s).
        t: f64,
    },
    /// The controller failed (a singular input matrix).
    #[error("controller failed at t = {t:.3} s: {source}")]
    Controller {
        /// Simulated time (s).
        t: f64,
        /// The controller's error.
        source: FormationError,
    },
}

/// A scenario being simulated, with the controller's laws `O`, `A`, `H` and stages `C`, `S`.
#[derive(Debug, Clone)]
pub struct Simulation<
    O = Observer,
    A = Avoidance,
    H = Altitude,
    C = Channel,
    S: SafetyFilter = Safety,
> {
    scenario: Scenario,
    controller: FormationController<O, A, H, C, S>,
    bodies: Vec<Body>,
    /// Each vehicle's actuator limits (the plant side of the step).
    actuators: Vec<Limits>,
    disturbances: Vec<DisturbanceModel>,
    measurements: Vec<AgentMeasurement>,
    commands: Vec<AgentCommand>,
    inputs: Vec<BodyInput>,
    /// The input of each agent after its limits.
    applied: Vec<AppliedInput>,
    /// Each agent's offset path, when some offset moves (empty otherwise).
    offset_paths: Vec<OffsetPath>,
    /// δ_i(t) and δ̇_i(t) at the current step (when some offset moves).
    offsets: Vec<Vec2>,
    offset_rates: Vec<Vec2>,
    /// The traffic ships at the current step, and as the controller sees them.
    traffic: Vec<VesselState>,
    traffic_views: Vec<NeighbourView>,
    /// COLREGs guidance of the USVs' references, with each agent's course and the vessels
    /// near the one being steered (when the scenario asks for guidance).
    guidance: Option<Guided>,
    /// Noise on the agents' own measurements, and what they sensed this step (when the
    /// scenario asks for noise): the controller, its observers and the guidance see these,
    /// the recorder the truth.
    sensor: Option<Sensor>,
    sensed: Vec<AgentMeasurement>,
    /// The team's detection of the traffic ships, when it is not perfect.
    radar: Option<Radar>,
    /// Which communication graph is in use.
    switcher: Switcher,
    step: usize,
}

/// The team's shared picture of the traffic ships (`[sensing.traffic]`): every `period` a
/// ship within `range` of some agent (a USV, or a UAV overhead) is detected, with noise; in
/// between each detection is extrapolated at its detected velocity and ages. A ship out of
/// every agent's range is lost.
#[derive(Debug, Clone)]
struct Radar {
    rng: SplitMix64,
    range: f64,
    /// Between refreshes (s); 0 refreshes every step.
    period: f64,
    /// σ of position (m) and velocity (m/s).
    sigma: (f64, f64),
    next: f64,
    /// Each ship's last detection and its time.
    last: Vec<Option<(VesselState, f64)>>,
}

impl Radar {
    /// Into `views`, the ships (`truth`, numbered from `first`) as the team sees them at `t`,
    /// from the positions of `agents`, which carry the sensors.
    fn detect(
        &mut self,
        t: f64,
        truth: &[VesselState],
        agents: &[AgentMeasurement],
        first: usize,
        views: &mut Vec<NeighbourView>,
    ) {
        let due = t + 1e-9 >= self.next;
        if due {
            self.next += self.period;
        }
        for (k, ship) in truth.iter().enumerate() {
            let in_range = agents
                .iter()
                .any(|m| (m.position - ship.position).norm() <= self.range);
            if !in_range {
                self.last[k] = None;
                continue;
            }
            if due {
                let (p, v) = self.sigma;
                let noise =
                    |rng: &mut SplitMix64, s: f64| Vec2::new(rng.normal(), rng.normal()) * s;
                let position = ship.position + noise(&mut self.rng, p);
                let velocity = ship.velocity + noise(&mut self.rng, v);
                let heading = velocity.y.atan2(velocity.x);
                self.last[k] = Some((VesselState::new(position, velocity, heading), t));
            }
            if let Some((d, at)) = self.last[k] {
                views.push(NeighbourView {
                    agent: first + k,
                    position: d.position + d.velocity * (t - at),
                    velocity: d.velocity,
                    heading: d.heading,
                    age: t - at,
                    extrapolated: true,
                });
            }
        }
    }
}

/// Seeded Gaussian noise on measurements (`[sensing]`), drawn in agent order, five normals
/// per agent and step whatever the σ, so a run is a pure function of its scenario.
#[derive(Debug, Clone)]
struct Sensor {
    rng: SplitMix64,
    /// σ of position (m), velocity (m/s) and heading (rad).
    sigma: (f64, f64, f64),
}

impl Sensor {
    /// What an agent senses of its true state `truth`. A USV's input matrix G(ψ) turns with
    /// the heading it believes, as the law would compute it from the compass.
    fn sense(&mut self, truth: &AgentMeasurement, usv: bool) -> AgentMeasurement {
        let (p, v, h) = self.sigma;
        let mut m = *truth;
        m.position += Vec2::new(self.rng.normal(), self.rng.normal()) * p;
        m.velocity += Vec2::new(self.rng.normal(), self.rng.normal()) * v;
        let error = self.rng.normal() * h;
        m.heading += error;
        if usv {
            let (sin, cos) = error.sin_cos();
            m.input_matrix = Mat2::new(cos, -sin, sin, cos) * m.input_matrix;
        }
        m
    }
}

/// The formation controller of `scenario`: its agents, graphs, laws and stages.
fn controller_of(
    scenario: &Scenario,
) -> FormationController<Observer, Avoidance, Altitude, Channel, Safety> {
    // One observer copied to every agent: building one checks its discretisation's
    // eigenvalues, about 2 µs, which for 1000 agents cost as much as eight of their steps.
    let observer = scenario.observer();
    let specs = scenario
        .agents()
        .iter()
        .map(|a| AgentSpec {
            kind: if a.is_uav() {
                AgentKind::Uav
            } else {
                AgentKind::Usv
            },
            gain: a.gain(),
            offset: a.offset(),
            observer: observer.clone(),
            altitude: a.is_uav().then(|| scenario.altitude_law()),
            input_bound: a.input_bound(),
        })
        .collect();
    FormationController::new(scenario.graph().clone(), specs, scenario.avoidance())
        .expect("validated scenario")
        .with_neighbour_search(match scenario.neighbour_search() {
            NeighbourSearchSpec::Grid => NeighbourSearch::Grid,
            NeighbourSearchSpec::AllPairs => NeighbourSearch::AllPairs,
        })
        .with_channel(scenario.channel())
        .with_safety_filter(scenario.safety())
        .with_graphs(scenario.graphs()[1..].iter().cloned())
        .expect("validated scenario")
}

/// The guidance's state between steps.
#[derive(Debug, Clone)]
struct Guided {
    law: Guidance,
    courses: Vec<Course>,
    /// Every vessel (USV hand points, then traffic) by position, at the guidance's range.
    grid: NeighbourGrid<(usize, VesselState)>,
    nearby: Vec<(usize, VesselState)>,
}

impl Simulation {
    /// Builds the plants and the scenario's laws at t = 0.
    ///
    /// # Panics
    /// Never for a validated scenario.
    pub fn new(scenario: &Scenario) -> Self {
        let bodies: Vec<Body> = (0..scenario.agents().len())
            .map(|i| scenario.initial_body(i))
            .collect();
        let mut controller = controller_of(scenario);
        let obstacles: Vec<_> = scenario.obstacles().into_iter().map(|(_, o)| o).collect();
        controller.set_obstacles(&obstacles, bodies.len() + scenario.traffic().len());
        let disturbances = (0..bodies.len()).map(|i| scenario.disturbance(i)).collect();
        let measurements: Vec<AgentMeasurement> = bodies.iter().map(measure).collect();
        controller.initialise(&measurements);
        let commands = vec![AgentCommand::default(); bodies.len()];
        let n_agents = bodies.len();
        let actuators = scenario.agents().iter().map(AgentConfig::limits).collect();
        let inputs = bodies
            .iter()
            .map(|b| b.input(&Vec2::zeros(), 0.0))
            .collect();
        let paths: Vec<OffsetPath> = scenario
            .agents()
            .iter()
            .map(AgentConfig::offset_path)
            .collect();
        let guidance = scenario.guidance().map(|law| Guided {
            law,
            courses: vec![Course::default(); n_agents],
            grid: NeighbourGrid::new(law.params().range),
            nearby: Vec::new(),
        });
        let sensing = scenario.sensing();
        let sensor = sensing.noisy().then(|| Sensor {
            rng: SplitMix64::new(sensing.seed),
            sigma: (
                sensing.position_sigma_m,
                sensing.velocity_sigma_m_s,
                sensing.heading_sigma_deg.to_radians(),
            ),
        });
        let detection = sensing.traffic;
        let radar = detection.imperfect().then(|| Radar {
            // Its own stream, so the agents' noise does not depend on the traffic.
            rng: SplitMix64::new(sensing.seed ^ 0x5241_4441_5200_0000),
            range: detection.range_m.unwrap_or(f64::INFINITY),
            period: detection.rate_hz.map_or(0.0, |r| 1.0 / r),
            sigma: (detection.position_sigma_m, detection.velocity_sigma_m_s),
            next: 0.0,
            last: vec![None; scenario.traffic().len()],
        });
        let sensed = if sensor.is_some() {
            measurements.clone()
        } else {
            Vec::new()
        };
        // A team whose offsets are all fixed and unguided never touches them again.
        let offset_paths = if guidance.is_some() || paths.iter().any(OffsetPath::moves) {
            paths
        } else {
            Vec::new()
        };
        Self {
            scenario: scenario.clone(),
            controller,
            bodies,
            actuators,
            disturbances,
            measurements,
            commands,
            applied: vec![AppliedInput::default(); n_agents],
            inputs,
            offsets: vec![Vec2::zeros(); offset_paths.len()],
            offset_rates: vec![Vec2::zeros(); offset_paths.len()],
            offset_paths,
            traffic: Vec::with_capacity(scenario.traffic().len()),
            traffic_views: Vec::with_capacity(scenario.traffic().len()),
            guidance,
            sensed,
            sensor,
            radar,
            switcher: Switcher::new(scenario.graph_schedule(), scenario.dt()),
            step: 0,
        }
    }
}

impl<O, A, H, C, S> Simulation<O, A, H, C, S>
where
    O: DisturbanceObserver,
    A: CollisionAvoidance,
    H: AltitudeController,
    C: NeighbourChannel,
    S: SafetyFilter,
{
    /// The same simulation with its controller rebuilt by `f` — another avoidance law,
    /// observer, altitude law, neighbour channel or safety filter — and its observers
    /// initialised again from the current measurements. Use it before the first step.
    ///
    /// ```
    /// # use petrel_sim::{Scenario, Simulation};
    /// let sim = Simulation::new(&Scenario::paper())
    ///     .map_controller(|c| c.with_avoidance(petrel_formation::petrel_apf::NoAvoidance));
    /// assert_eq!(sim.controller().avoidance(), &petrel_formation::petrel_apf::NoAvoidance);
    /// ```
    pub fn map_controller<O2, A2, H2, C2, S2>(
        self,
        f: impl FnOnce(FormationController<O, A, H, C, S>) -> FormationController<O2, A2, H2, C2, S2>,
    ) -> Simulation<O2, A2, H2, C2, S2>
    where
        O2: DisturbanceObserver,
        A2: CollisionAvoidance,
        H2: AltitudeController,
        C2: NeighbourChannel,
        S2: SafetyFilter,
    {
        let mut controller = f(self.controller);
        controller.initialise(&self.measurements);
        Simulation {
            scenario: self.scenario,
            controller,
            bodies: self.bodies,
            actuators: self.actuators,
            disturbances: self.disturbances,
            measurements: self.measurements,
            commands: self.commands,
            inputs: self.inputs,
            applied: self.applied,
            offset_paths: self.offset_paths,
            offsets: self.offsets,
            offset_rates: self.offset_rates,
            traffic: self.traffic,
            traffic_views: self.traffic_views,
            guidance: self.guidance,
            sensor: self.sensor,
            sensed: self.sensed,
            radar: self.radar,
            switcher: self.switcher,
            step: self.step,
        }
    }

    /// The scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The current simulated time (s).
    pub fn time(&self) -> f64 {
        self.step as f64 * self.scenario.dt()
    }

    /// Whether every step has been taken.
    pub fn finished(&self) -> bool {
        self.step >= self.scenario.steps()
    }

    /// The bodies.
    pub fn bodies(&self) -> &[Body] {
        &self.bodies
    }

    /// The controller.
    pub fn controller(&self) -> &FormationController<O, A, H, C, S> {
        &self.controller
    }

    /// The same simulation stepping on `threads` threads of the current rayon pool when the
    /// team has at least [`PARALLEL_FROM`] agents (smaller teams stay on one thread, which is
    /// faster): the measurements, the controller ([`FormationController::with_threads`]) and
    /// the plants. The results are bit-identical to one thread's. `petrel run --threads`
    /// sizes the pool. `run` and `run_recorded*` keep the pool's threads awake through the
    /// run; [`Self::step`] called alone is as correct but slower, each parallel part waking
    /// them.
    #[must_use]
    pub fn with_threads(mut self, threads: usize) -> Self {
        // Four lanes a thread: rayon hands them out as threads come free, which evens out a
        // crowd in one part of the grid (two lanes on two threads: 1.42 times as fast
        // against 1.31 with one lane each, 1,000 USVs).
        let lanes = if threads > 1 && self.bodies.len() >= PARALLEL_FROM {
            4 * threads
        } else {
            1
        };
        self.controller = self.controller.with_threads(lanes);
        self
    }

    /// What moves by itself at time `t`: the traffic ships and the offsets on their paths,
    /// turned by the guidance where it steers a USV off its route; handed to the controller
    /// before it computes.
    fn move_world(&mut self, t: f64, leader: &LeaderState) {
        let s = &self.scenario;
        if !s.traffic().is_empty() {
            let n = self.bodies.len();
            self.traffic.clear();
            self.traffic
                .extend(s.traffic().iter().map(|ship| ship.at(t)));
            self.traffic_views.clear();
            if let Some(radar) = &mut self.radar {
                radar.detect(
                    t,
                    &self.traffic,
                    &self.measurements,
                    n,
                    &mut self.traffic_views,
                );
            } else {
                self.traffic_views
                    .extend(self.traffic.iter().enumerate().map(|(k, v)| NeighbourView {
                        agent: n + k,
                        position: v.position,
                        velocity: v.velocity,
                        heading: v.heading,
                        age: 0.0,
                        extrapolated: false,
                    }));
            }
            self.controller.set_traffic(&self.traffic_views);
        }
        if self.offset_paths.is_empty() {
            return;
        }
        for (k, path) in self.offset_paths.iter().enumerate() {
            (self.offsets[k], self.offset_rates[k]) = path.at(t);
        }
        if let Some(g) = &mut self.guidance {
            let vessel = |m: &AgentMeasurement| VesselState::new(m.position, m.velocity, m.heading);
            let seen = sensed_or_true(self.sensor.as_ref(), &self.sensed, &self.measurements);
            let usvs = seen
                .iter()
                .enumerate()
                .filter(|(i, _)| !s.agents()[*i].is_uav())
                .map(|(i, m)| (i, vessel(m)));
            // The ships as the team sees them.
            let ships = self.traffic_views.iter().map(|v| (v.agent, v.vessel()));
            g.grid
                .rebuild(usvs.clone().chain(ships), |(_, v)| v.position);
            for (i, own) in usvs {
                g.nearby.clear();
                g.grid.for_each_candidate(&own.position, |&(j, v)| {
                    if j != i {
                        g.nearby.push((j, v));
                    }
                });
                let route_velocity = leader.velocity + self.offset_rates[i];
                g.law
                    .steer(&mut g.courses[i], &own, route_velocity, &g.nearby, s.dt());
                self.offsets[i] += g.courses[i].detour;
                self.offset_rates[i] += g.courses[i].rate;
            }
        }
        self.controller
            .set_offsets(&self.offsets, &self.offset_rates);
    }

    /// One control step; `observer` sees its sample (pass `&mut ()` for none).
    ///
    /// # Errors
    /// Divergence or a controller failure, with the time and agent.
    pub fn step(&mut self, observer: &mut impl StepObserver) -> Result<(), SimError> {
        let t = self.control(observer)?;
        observer.settle();
        let faulty = self.advance_plants(t);
        self.end_step(faulty)
    }

    /// [`Self::step`] seen by `rec` and then `also`, the recording settling
    /// ([`StepObserver::settle`]) beside the plants' advance when the step has several
    /// threads: its pair and encounter bookkeeping is serial, and the plants need none of it.
    /// The step of [`Self::run_recorded_with`]; the same result as `step(&mut (rec, also))`.
    ///
    /// # Errors
    /// As [`Self::step`].
    pub fn step_recorded(
        &mut self,
        rec: &mut Recording,
        also: &mut impl StepObserver,
    ) -> Result<(), SimError> {
        let t = self.control(&mut (&mut *rec, &mut *also))?;
        also.settle();
        let faulty = if self.controller.threads() > 1 {
            let plants = self.plants(t);
            rayon::join(|| plants.advance(), || rec.settle()).0
        } else {
            rec.settle();
            self.advance_plants(t)
        };
        self.end_step(faulty)
    }

    /// A step up to `observer`'s sample: the world, the controller, the limits and the
    /// observers. The time of the step (s).
    fn control(&mut self, observer: &mut impl StepObserver) -> Result<f64, SimError> {
        let t = self.time();
        let leader = self.scenario.leader().at(t);
        let leader_state = LeaderState {
            position: leader.position,
            velocity: leader.velocity,
        };
        // `measurements` are of the bodies as they are: taken at the start and after each
        // advance.
        if let Some(sensor) = &mut self.sensor {
            for ((seen, truth), b) in self
                .sensed
                .iter_mut()
                .zip(&self.measurements)
                .zip(&self.bodies)
            {
                *seen = sensor.sense(truth, matches!(b, Body::Usv { .. }));
            }
        }
        self.move_world(t, &leader_state);
        let graph = self.switcher.at(self.step, t);
        if graph != self.controller.graph_in_use() {
            self.controller
                .use_graph(graph)
                .map_err(|source| SimError::Controller { t, source })?;
        }
        let s = &self.scenario;
        let altitude_reference = s.altitude_reference(t);
        let seen = sensed_or_true(self.sensor.as_ref(), &self.sensed, &self.measurements);
        self.controller
            .compute(
                t,
                seen,
                &leader_state,
                &altitude_reference,
                s.dt(),
                &mut self.commands,
            )
            .map_err(|source| SimError::Controller { t, source })?;
        if self.limit_commands() {
            for (i, c) in self.commands.iter().enumerate() {
                if let Some((quantity, value)) = [
                    ("input[0]", c.input.x),
                    ("input[1]", c.input.y),
                    ("vertical input", c.vertical),
                ]
                .into_iter()
                .find(|(_, v)| !v.is_finite())
                {
                    return Err(self.diverged(t, i, quantity, value));
                }
            }
        }
        let (bodies, inputs) = (&self.bodies, &self.inputs);
        let seen = sensed_or_true(self.sensor.as_ref(), &self.sensed, &self.measurements);
        self.controller
            .observe(seen, |i| bodies[i].applied_acceleration(&inputs[i]));
        observer.observe(&StepContext {
            t,
            step: self.step,
            scenario: &self.scenario,
            leader: &leader,
            altitude_reference: &altitude_reference,
            bodies: &self.bodies,
            measurements: &self.measurements,
            disturbances: &self.disturbances,
            commands: &self.commands,
            offsets: self.controller.offsets(),
            applied: &self.applied,
            traffic: &self.traffic,
            channel: self.controller.channel().stats(),
            graph,
            threads: self.controller.threads(),
        });
        Ok(t)
    }

    /// The step's end, after the plants' advance: whether one of them, `faulty`, has
    /// diverged.
    fn end_step(&mut self, faulty: bool) -> Result<(), SimError> {
        self.step += 1;
        let t_next = self.time();
        if faulty {
            for i in 0..self.bodies.len() {
                if let Some((quantity, value)) = self.bodies[i].fault() {
                    return Err(self.diverged(t_next, i, quantity, value));
                }
            }
        }
        Ok(())
    }

    /// Every command through its vehicle's actuator limits into the plant's input (on the
    /// step's threads when there are several: the commands were computed there). Whether
    /// some command is not finite: the step then fails, and what the limits made of it is
    /// never used.
    fn limit_commands(&mut self) -> bool {
        type Vehicle<'a> = (&'a Body, (&'a AgentCommand, &'a Limits));
        let limit = |((input, applied), (b, (c, limits))): (
            (&mut BodyInput, &mut AppliedInput),
            Vehicle<'_>,
        )| {
            let is_uav = !matches!(b, Body::Usv { .. });
            *applied = limits.apply(is_uav, c.input, c.vertical);
            *input = b.input(&applied.xy, applied.vertical);
            !(c.input.x.is_finite() && c.input.y.is_finite() && c.vertical.is_finite())
        };
        let (inputs, applied) = (&mut self.inputs, &mut self.applied);
        if self.controller.threads() > 1 {
            let run = self.bodies.len().div_ceil(self.controller.threads());
            let vehicles =
                (self.bodies.par_iter()).zip(self.commands.par_iter().zip(&self.actuators));
            (inputs.par_iter_mut().zip(applied))
                .zip(vehicles)
                .with_min_len(run)
                .map(limit)
                .reduce(|| false, |a, b| a | b)
        } else {
            let vehicles = (self.bodies.iter()).zip(self.commands.iter().zip(&self.actuators));
            (inputs.iter_mut().zip(applied))
                .zip(vehicles)
                .fold(false, |bad, vehicle| limit(vehicle) | bad)
        }
    }

    /// Advances every plant from `t` over one control period with its input held, and
    /// measures it for the next step: on the step's threads when there are several, in runs
    /// of plants (each hand-over to a thread costs). Whether some state has become
    /// non-finite or runaway ([`Body::is_sound`]): checked here, on the thread that has it in
    /// cache.
    fn advance_plants(&mut self, t: f64) -> bool {
        self.plants(t).advance()
    }

    /// The plants' part of the simulation, for their advance from `t`.
    fn plants(&mut self, t: f64) -> Plants<'_> {
        Plants {
            bodies: &mut self.bodies,
            measurements: &mut self.measurements,
            inputs: &self.inputs,
            disturbances: &self.disturbances,
            t,
            dt: self.scenario.dt(),
            substeps: self.scenario.substeps(),
            threads: self.controller.threads(),
        }
    }

    fn diverged(&self, t: f64, agent: usize, quantity: &str, value: f64) -> SimError {
        SimError::Diverged {
            t,
            agent: self.scenario.agents()[agent].name().to_string(),
            quantity: quantity.to_string(),
            value,
        }
    }

    /// How many of the pool's other threads a run keeps awake: all of them when the step is
    /// split (it has four lanes a thread, not one), none otherwise.
    fn helpers(&self) -> usize {
        if self.controller.threads() > 1 {
            rayon::current_num_threads() - 1
        } else {
            0
        }
    }

    /// Runs to the end without recording (the benchmark path).
    ///
    /// # Errors
    /// As [`Self::step`].
    pub fn run(&mut self) -> Result<(), SimError> {
        let helpers = self.helpers();
        awake(helpers, || {
            while !self.finished() {
                self.step(&mut ())?;
            }
            Ok(())
        })
    }

    /// Runs to the end, recording every sample at `detail`; `progress` is called with the
    /// fraction done about a hundred times.
    ///
    /// # Errors
    /// As [`Self::step`]; the samples up to the failure are lost with it.
    pub fn run_recorded(
        &mut self,
        detail: Detail,
        progress: impl FnMut(f64),
    ) -> Result<Recording, SimError> {
        self.run_recorded_until(detail, progress, &AtomicBool::new(false))
    }

    /// [`Self::run_recorded`], stopping with [`SimError::Interrupted`] soon after `stop` is set
    /// (it is read at every progress report).
    ///
    /// # Errors
    /// As [`Self::step`], or the interruption.
    pub fn run_recorded_until(
        &mut self,
        detail: Detail,
        progress: impl FnMut(f64),
        stop: &AtomicBool,
    ) -> Result<Recording, SimError> {
        self.run_recorded_with(detail, &mut (), progress, stop)
    }

    /// [`Self::run_recorded_until`] with `also` seeing every sample after the recording
    /// (an exporter, such as `foxglove::McapExport`).
    ///
    /// # Errors
    /// As [`Self::step`], or the interruption.
    pub fn run_recorded_with(
        &mut self,
        detail: Detail,
        also: &mut impl StepObserver,
        mut progress: impl FnMut(f64),
        stop: &AtomicBool,
    ) -> Result<Recording, SimError> {
        let mut rec = Recording::new(&self.scenario, detail);
        let every = (self.scenario.steps() / 100).max(1);
        let helpers = self.helpers();
        awake(helpers, || {
            while !self.finished() {
                self.step_recorded(&mut rec, also)?;
                if self.step % every == 0 {
                    progress(self.step as f64 / self.scenario.steps() as f64);
                    if stop.load(Ordering::Relaxed) {
                        return Err(SimError::Interrupted { t: self.time() });
                    }
                }
            }
            Ok(())
        })?;
        Ok(rec)
    }
}

/// What the plants' advance over a control period touches: borrowed apart from the rest of
/// the simulation, so that an observer may settle beside it.
struct Plants<'a> {
    bodies: &'a mut [Body],
    measurements: &'a mut [AgentMeasurement],
    inputs: &'a [BodyInput],
    disturbances: &'a [DisturbanceModel],
    /// The period's start, the control period (s) and the RK4 steps within it.
    t: f64,
    dt: f64,
    substeps: usize,
    /// The step's threads.
    threads: usize,
}

impl Plants<'_> {
    /// [`Simulation::advance_plants`].
    fn advance(self) -> bool {
        let Self {
            t, dt, substeps, ..
        } = self;
        let advance = |(((b, m), input), d): (((&mut Body, &mut AgentMeasurement), _), _)| {
            b.advance(t, input, d, dt, substeps);
            *m = measure(b);
            !b.is_sound()
        };
        if self.threads > 1 {
            // Eight runs a thread rather than one: an observer settling beside the advance
            // may hold one of the threads for a while, and the other takes up its runs.
            let run = self.bodies.len().div_ceil(8 * self.threads);
            // Not `any`, which would leave the plants after a faulty one unstepped.
            (self.bodies.par_iter_mut().zip(self.measurements))
                .zip(self.inputs)
                .zip(self.disturbances)
                .with_min_len(run)
                .map(advance)
                .reduce(|| false, |a, b| a | b)
        } else {
            (self.bodies.iter_mut().zip(self.measurements))
                .zip(self.inputs)
                .zip(self.disturbances)
                .fold(false, |faulty, plant| advance(plant) | faulty)
        }
    }
}

/// Runs `f` with `helpers` other threads of the current rayon pool kept awake: each runs a
/// job that takes whatever work the pool has, spinning in between, until `f` returns. A
/// parallel part of a step is a few hundred microseconds, and waking a sleeping thread for
/// each costs about as much (measured: a 1000-USV run on two threads was no faster than on
/// one, with 8 context switches a step).
fn awake<R>(helpers: usize, f: impl FnOnce() -> R) -> R {
    /// Tells the helpers to stop, also when `f` panics (the scope waits for them).
    struct Done<'a>(&'a AtomicBool);
    impl Drop for Done<'_> {
        fn drop(&mut self) {
            self.0.store(true, Ordering::Release);
        }
    }
    if helpers == 0 {
        return f();
    }
    let done = AtomicBool::new(false);
    let leader = rayon::current_thread_index();
    rayon::in_place_scope(|scope| {
        for _ in 0..helpers {
            scope.spawn(|_| {
                // On the leader's own thread it would wait for itself: leave at once.
                if leader.is_some() && rayon::current_thread_index() == leader {
                    return;
                }
                while !done.load(Ordering::Acquire) {
                    if rayon::yield_now() != Some(rayon::Yield::Executed) {
                        std::hint::spin_loop();
                    }
                }
            });
        }
        let _done = Done(&done);
        f()
    })
}

/// What the agents measured this step: the sensed measurements when there is a sensor, else
/// the true ones.
fn sensed_or_true<'a>(
    sensor: Option<&Sensor>,
    sensed: &'a [AgentMeasurement],
    truth: &'a [AgentMeasurement],
) -> &'a [AgentMeasurement] {
    if sensor.is_some() { sensed } else { truth }
}

/// What the controller measures of a body.
fn measure(b: &Body) -> AgentMeasurement {
    let (position, velocity, input_matrix) = b.unified_state();
    AgentMeasurement {
        position,
        velocity,
        heading: b.heading(),
        yaw_rate: b.body_velocity().map_or(0.0, |v| v.z),
        input_matrix,
        altitude: b.altitude(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The sensed errors have the configured σ on every component, and the USV's G turns
    /// with the heading error.
    #[test]
    fn the_sensor_adds_noise_of_the_configured_sigma() {
        let truth = AgentMeasurement {
            position: Vec2::new(1.0, 2.0),
            velocity: Vec2::new(0.5, 0.0),
            heading: 0.3,
            yaw_rate: 0.0,
            input_matrix: Mat2::new(0.04, -0.1, 0.01, 0.5),
            altitude: None,
        };
        let mut sensor = Sensor {
            rng: SplitMix64::new(3),
            sigma: (0.2, 0.05, 0.02),
        };
        let n = 20_000;
        let mut sq = [0.0; 5];
        for _ in 0..n {
            let m = sensor.sense(&truth, true);
            let e = [
                m.position.x - 1.0,
                m.position.y - 2.0,
                m.velocity.x - 0.5,
                m.velocity.y,
                m.heading - 0.3,
            ];
            for (s, e) in sq.iter_mut().zip(e) {
                *s += e * e;
            }
            let (sin, cos) = (m.heading - 0.3).sin_cos();
            let turned = Mat2::new(cos, -sin, sin, cos) * truth.input_matrix;
            assert!((m.input_matrix - turned).norm() < 1e-15);
        }
        for (k, sigma) in [0.2, 0.2, 0.05, 0.05, 0.02].into_iter().enumerate() {
            let measured = (sq[k] / f64::from(n)).sqrt();
            assert!(
                (measured / sigma - 1.0).abs() < 0.03,
                "component {k}: σ {measured} against {sigma}"
            );
        }
    }
}
