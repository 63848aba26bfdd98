//! The runner: zero-order-hold control at the control rate, RK4 plants in between.
//!
//! Each control step at t_k: measure every agent; the formation controller computes the
//! inputs (neighbour channel, nominal law with the observers' F̂_k, the consensus errors and
//! the avoidance law, safety filter); the plant side applies each vehicle's actuator limits;
//! the observers advance with the G·u the plant actually receives
//! ([`Vehicle::applied_acceleration`]); the step observer (recording, metrics, exporters) sees the
//! sample; the plants advance to t_{k+1} with the inputs held. After every step the states
//! are checked: a non-finite or runaway value stops the run with the time, the agent and the
//! quantity.
//!
//! [`Simulation`] is generic over the controller's laws and stages, with the scenario's
//! enums and `()` stages as defaults; [`Simulation::map_controller`] swaps any of them.
//! [`Simulation::run`] runs it as a [`Run`] says. The world around the team (traffic,
//! offsets, guidance, sensor noise) is in `world`, the plants' advance in `plants`.

use crate::actuators::{AppliedInput, Limits};
use crate::body::{Body, BodyInput, Vehicle};
use crate::laws::{Altitude, Avoidance, Channel, DisturbanceModel, Observer, Safety};
use crate::observe::{ObserverError, StepContext, StepObserver};
use crate::offsets::OffsetPath;
use crate::record::{Detail, Recording};
use crate::scenario::{AgentConfig, NeighbourSearchSpec, Scenario};
use crate::switching::Switcher;
use petrel_colregs::{Course, Guidance};
use petrel_core::Vec2;
use petrel_formation::petrel_altitude::AltitudeController;
use petrel_formation::petrel_apf::{CollisionAvoidance, NeighbourGrid, VesselState};
use petrel_formation::petrel_observer::DisturbanceObserver;
use petrel_formation::{
    AgentCommand, AgentKind, AgentMeasurement, AgentSpec, FormationController, FormationError,
    LeaderState, NeighbourChannel, NeighbourSearch, NeighbourView, PARALLEL_FROM, SafetyFilter,
};
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};

mod plants;
mod world;

use plants::with_helpers_awake;
use world::{Radar, Sensor, sensed_or_true};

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
    /// An observer failed (an exporter's write error).
    #[error("at t = {t:.3} s, {source}")]
    Observer {
        /// Simulated time (s).
        t: f64,
        /// The observer's error.
        source: ObserverError,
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

/// How [`Simulation::run`] goes: who observes it, in order, what it reports as it goes and
/// what stops it. The threads of its steps are the simulation's own
/// ([`Simulation::with_threads`]).
#[derive(Default)]
pub struct Run<'a> {
    observers: Vec<&'a mut (dyn StepObserver + Send)>,
    progress: Option<Box<dyn FnMut(f64) + 'a>>,
    stop: Option<&'a AtomicBool>,
}

impl<'a> Run<'a> {
    /// A run that nothing observes, to the end.
    pub fn new() -> Self {
        Self::default()
    }

    /// `observer` sees every step too, after those given before it.
    #[must_use]
    pub fn observer(mut self, observer: &'a mut (dyn StepObserver + Send)) -> Self {
        self.observers.push(observer);
        self
    }

    /// `report` is called with the fraction done about a hundred times.
    #[must_use]
    pub fn progress(mut self, report: impl FnMut(f64) + 'a) -> Self {
        self.progress = Some(Box::new(report));
        self
    }

    /// The run stops with [`SimError::Interrupted`] soon after `stop` is set.
    #[must_use]
    pub fn interrupt(mut self, stop: &'a AtomicBool) -> Self {
        self.stop = Some(stop);
        self
    }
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

/// The formation controller of `scenario`: its agents, graphs, laws and stages.
fn controller_of(
    scenario: &Scenario,
) -> FormationController<Observer, Avoidance, Altitude, Channel, Safety> {
    // One observer copied to every agent: building one checks its discretisation's
    // eigenvalues, which costs more than several of the agent's steps.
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
        .with_link_cap(scenario.link_cap())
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
        let measurements: Vec<AgentMeasurement> = bodies.iter().map(Vehicle::measure).collect();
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
        let sensor = Sensor::of(scenario);
        let radar = Radar::of(scenario);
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
    /// faster): the measurements, the controller ([`FormationController::with_lanes`]) and
    /// the plants. The results are bit-identical to one thread's. `petrel run --threads`
    /// sizes the pool. `run` and `record` keep the pool's threads awake through the
    /// run; [`Self::step`] called alone is as correct but slower, each parallel part waking
    /// them.
    #[must_use]
    pub fn with_threads(mut self, threads: usize) -> Self {
        // Four lanes a thread: rayon hands them out as threads come free, which evens out a
        // crowd in one part of the grid (`docs/performance.md`).
        let lanes = if threads > 1 && self.bodies.len() >= PARALLEL_FROM {
            4 * threads
        } else {
            1
        };
        self.controller = self.controller.with_lanes(lanes);
        self
    }

    /// One control step; `observer` sees its sample (pass `&mut ()` for none) and settles it
    /// beside the plants' advance when the step has several threads (its bookkeeping needs
    /// nothing of the plants), before it otherwise.
    ///
    /// # Errors
    /// Divergence, a controller failure or an observer's error, with the time (and agent).
    pub fn step(
        &mut self,
        observer: &mut (impl StepObserver + Send + ?Sized),
    ) -> Result<(), SimError> {
        let t = self.control(observer)?;
        let (faulty, settled) = if self.controller.lanes() > 1 {
            let plants = self.plants(t);
            rayon::join(|| plants.advance(), || observer.settle())
        } else {
            let settled = observer.settle();
            (self.advance_plants(t), settled)
        };
        settled.map_err(|source| SimError::Observer { t, source })?;
        self.end_step(faulty)
    }

    /// A step up to `observer`'s sample: the world, the controller, the limits and the
    /// observers. The time of the step (s).
    fn control(&mut self, observer: &mut (impl StepObserver + ?Sized)) -> Result<f64, SimError> {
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
                *seen = sensor.sense(truth, b.kind() == AgentKind::Usv);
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
        observer
            .observe(&StepContext {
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
                lanes: self.controller.lanes(),
            })
            .map_err(|source| SimError::Observer { t, source })?;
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
            let is_uav = b.kind() == AgentKind::Uav;
            *applied = limits.apply(is_uav, c.input, c.vertical);
            *input = b.input(&applied.xy, applied.vertical);
            !(c.input.x.is_finite() && c.input.y.is_finite() && c.vertical.is_finite())
        };
        let (inputs, applied) = (&mut self.inputs, &mut self.applied);
        if self.controller.lanes() > 1 {
            let run = self.bodies.len().div_ceil(self.controller.lanes());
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

    fn diverged(&self, t: f64, agent: usize, quantity: &str, value: f64) -> SimError {
        SimError::Diverged {
            t,
            agent: self.scenario.agents()[agent].name().to_string(),
            quantity: quantity.to_string(),
            value,
        }
    }

    /// Runs to the end as `run` says: each of its observers sees every step in order, and
    /// is finished when the run reaches its end.
    ///
    /// ```
    /// # use petrel_sim::{Scenario, Simulation, runner::Run, record::{Detail, Recording}};
    /// let scenario = Scenario::paper().with_duration(1.0).unwrap();
    /// let mut rec = Recording::new(&scenario, Detail::Full);
    /// let mut calls = 0;
    /// Simulation::new(&scenario)
    ///     .run(Run::new().observer(&mut rec).progress(|_| calls += 1))
    ///     .unwrap();
    /// assert_eq!(rec.len(), 100);
    /// assert!(calls >= 100);
    /// ```
    ///
    /// # Errors
    /// As [`Self::step`], or [`SimError::Interrupted`] soon after the run's stop flag is set
    /// (it is read at every progress report). A failed run finishes no observer.
    pub fn run(&mut self, run: Run<'_>) -> Result<(), SimError> {
        let Run {
            mut observers,
            mut progress,
            stop,
        } = run;
        let steps = self.scenario.steps();
        let every = (steps / 100).max(1);
        let helpers = self.helpers();
        with_helpers_awake(helpers, || {
            while !self.finished() {
                self.step(&mut observers[..])?;
                if self.step % every == 0 {
                    if let Some(report) = &mut progress {
                        report(self.step as f64 / steps as f64);
                    }
                    if stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
                        return Err(SimError::Interrupted { t: self.time() });
                    }
                }
            }
            let t = self.time();
            observers[..]
                .finish()
                .map_err(|source| SimError::Observer { t, source })
        })
    }

    /// [`Self::run`] with a new recording at `detail` as its one observer: the recording.
    ///
    /// # Errors
    /// As [`Self::run`]; the samples up to the failure are lost with it.
    pub fn record(&mut self, detail: Detail) -> Result<Recording, SimError> {
        let mut rec = Recording::new(&self.scenario, detail);
        self.run(Run::new().observer(&mut rec))?;
        Ok(rec)
    }
}
