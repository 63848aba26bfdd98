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
use crate::laws::{Altitude, Avoidance, DisturbanceModel, Observer, Safety};
use crate::observe::{StepContext, StepObserver};
use crate::offsets::OffsetPath;
use crate::record::{Detail, Recording};
use crate::scenario::{AgentConfig, NeighbourSearchSpec, Scenario};
use petrel_colregs::{Course, Guidance};
use petrel_core::Vec2;
use petrel_formation::petrel_altitude::AltitudeController;
use petrel_formation::petrel_apf::{CollisionAvoidance, NeighbourGrid, VesselState};
use petrel_formation::petrel_observer::DisturbanceObserver;
use petrel_formation::{
    AgentCommand, AgentKind, AgentMeasurement, AgentSpec, FormationController, FormationError,
    LeaderState, NeighbourChannel, NeighbourSearch, NeighbourView, SafetyFilter,
};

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
pub struct Simulation<O = Observer, A = Avoidance, H = Altitude, C = (), S = Safety> {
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
    step: usize,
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
                observer: scenario.observer(),
                altitude: a.is_uav().then(|| scenario.altitude_law()),
                input_bound: a.input_bound(),
            })
            .collect();
        let search = match scenario.neighbour_search() {
            NeighbourSearchSpec::Grid => NeighbourSearch::Grid,
            NeighbourSearchSpec::AllPairs => NeighbourSearch::AllPairs,
        };
        let mut controller =
            FormationController::new(scenario.graph().clone(), specs, scenario.avoidance())
                .expect("validated scenario")
                .with_neighbour_search(search)
                .with_safety_filter(scenario.safety());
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
            self.traffic_views
                .extend(self.traffic.iter().enumerate().map(|(k, v)| NeighbourView {
                    agent: n + k,
                    position: v.position,
                    velocity: v.velocity,
                    heading: v.heading,
                    age: 0.0,
                }));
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
            let usvs = self
                .measurements
                .iter()
                .enumerate()
                .filter(|(i, _)| !s.agents()[*i].is_uav())
                .map(|(i, m)| (i, vessel(m)));
            let n = self.bodies.len();
            g.grid.rebuild(
                usvs.clone()
                    .chain(self.traffic.iter().enumerate().map(|(k, v)| (n + k, *v))),
                |(_, v)| v.position,
            );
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
        let t = self.time();
        let leader = self.scenario.leader().at(t);
        let leader_state = LeaderState {
            position: leader.position,
            velocity: leader.velocity,
        };
        for (m, b) in self.measurements.iter_mut().zip(&self.bodies) {
            *m = measure(b);
        }
        self.move_world(t, &leader_state);
        let s = &self.scenario;
        let altitude_reference = s.altitude_reference(t);
        self.controller
            .compute(
                t,
                &self.measurements,
                &leader_state,
                &altitude_reference,
                s.dt(),
                &mut self.commands,
            )
            .map_err(|source| SimError::Controller { t, source })?;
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
        for (((input, applied), b), (c, limits)) in self
            .inputs
            .iter_mut()
            .zip(&mut self.applied)
            .zip(&self.bodies)
            .zip(self.commands.iter().zip(&self.actuators))
        {
            let is_uav = !matches!(b, Body::Usv { .. });
            *applied = limits.apply(is_uav, c.input, c.vertical);
            *input = b.input(&applied.xy, applied.vertical);
        }
        let (bodies, inputs) = (&self.bodies, &self.inputs);
        self.controller.observe(&self.measurements, |i| {
            bodies[i].applied_acceleration(&inputs[i])
        });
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
        });
        let (dt, substeps) = (s.dt(), s.substeps());
        for ((b, input), d) in self
            .bodies
            .iter_mut()
            .zip(&self.inputs)
            .zip(&self.disturbances)
        {
            b.advance(t, input, d, dt, substeps);
        }
        self.step += 1;
        let t_next = self.time();
        for i in 0..self.bodies.len() {
            if let Some((quantity, value)) = self.bodies[i].fault() {
                return Err(self.diverged(t_next, i, quantity, value));
            }
        }
        Ok(())
    }

    fn diverged(&self, t: f64, agent: usize, quantity: &str, value: f64) -> SimError {
        SimError::Diverged {
            t,
            agent: self.scenario.agents()[agent].name().to_string(),
            quantity: quantity.to_string(),
            value,
        }
    }

    /// Runs to the end without recording (the benchmark path).
    ///
    /// # Errors
    /// As [`Self::step`].
    pub fn run(&mut self) -> Result<(), SimError> {
        while !self.finished() {
            self.step(&mut ())?;
        }
        Ok(())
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
        self.run_recorded_until(detail, progress, &std::sync::atomic::AtomicBool::new(false))
    }

    /// [`Self::run_recorded`], stopping with [`SimError::Interrupted`] soon after `stop` is set
    /// (it is read at every progress report).
    ///
    /// # Errors
    /// As [`Self::step`], or the interruption.
    pub fn run_recorded_until(
        &mut self,
        detail: Detail,
        mut progress: impl FnMut(f64),
        stop: &std::sync::atomic::AtomicBool,
    ) -> Result<Recording, SimError> {
        let mut rec = Recording::new(&self.scenario, detail);
        let every = (self.scenario.steps() / 100).max(1);
        while !self.finished() {
            self.step(&mut rec)?;
            if self.step % every == 0 {
                progress(self.step as f64 / self.scenario.steps() as f64);
                if stop.load(std::sync::atomic::Ordering::Relaxed) {
                    return Err(SimError::Interrupted { t: self.time() });
                }
            }
        }
        Ok(rec)
    }
}

/// What the controller measures of a body.
fn measure(b: &Body) -> AgentMeasurement {
    AgentMeasurement {
        position: b.position(),
        velocity: b.velocity(),
        heading: b.heading(),
        yaw_rate: b.body_velocity().map_or(0.0, |v| v.z),
        input_matrix: b.input_matrix(),
        altitude: b.altitude(),
    }
}
