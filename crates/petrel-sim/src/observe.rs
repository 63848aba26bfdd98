//! Step observers: what sees a run as it goes. Recording and metrics are observers; so is any
//! exporter a user writes.

use crate::actuators::AppliedInput;
use crate::body::Body;
use crate::laws::DisturbanceModel;
use crate::leader::LeaderSample;
use crate::scenario::Scenario;
use petrel_altitude::AltitudeReference;
use petrel_apf::VesselState;
use petrel_core::Vec2;
use petrel_formation::{AgentCommand, AgentMeasurement, ChannelStats};

/// One control sample at time `t`: the states measured at t, the commands computed from them
/// and the inputs the plants will hold over [t, t + dt).
#[derive(Debug, Clone, Copy)]
pub struct StepContext<'a> {
    /// Simulated time (s).
    pub t: f64,
    /// The index of the control step (t = step · dt).
    pub step: usize,
    /// The scenario being run.
    pub scenario: &'a Scenario,
    /// The virtual leader at t.
    pub leader: &'a LeaderSample,
    /// The UAVs' altitude reference at t.
    pub altitude_reference: &'a AltitudeReference,
    /// The true plants at t.
    pub bodies: &'a [Body],
    /// What the controller measured of each body.
    pub measurements: &'a [AgentMeasurement],
    /// Each agent's disturbance model.
    pub disturbances: &'a [DisturbanceModel],
    /// The controller's commands, with the terms that made them.
    pub commands: &'a [AgentCommand],
    /// The formation offsets δ_i at t (m).
    pub offsets: &'a [Vec2],
    /// The inputs after the actuator limits.
    pub applied: &'a [AppliedInput],
    /// The traffic ships at t, in the scenario's order.
    pub traffic: &'a [VesselState],
    /// What the neighbour channel has carried so far (`None` for the ideal channel).
    pub channel: Option<ChannelStats>,
    /// The communication graph in use: an index into [`Scenario::graphs`].
    pub graph: usize,
    /// How many lanes the step ran on (`Simulation::with_threads`): an observer with work
    /// per agent or pair may split it as finely, on the same rayon pool.
    pub threads: usize,
}

/// Receives every control sample of a run.
pub trait StepObserver {
    /// Called once per control step, after the commands are computed and limited and before
    /// the plants advance.
    fn observe(&mut self, step: &StepContext<'_>);

    /// The rest of the last sample's work, which needs nothing more of the step (what it
    /// needs, [`Self::observe`] kept): called once after each `observe`, before the plants
    /// advance, or for a run's recording beside their advance, on another of the step's
    /// threads. Default: nothing.
    fn settle(&mut self) {}
}

/// Observes nothing.
impl StepObserver for () {
    fn observe(&mut self, _step: &StepContext<'_>) {}
}

impl<T: StepObserver + ?Sized> StepObserver for &mut T {
    fn observe(&mut self, step: &StepContext<'_>) {
        (**self).observe(step);
    }

    fn settle(&mut self) {
        (**self).settle();
    }
}

/// An observer that may be absent (an exporter the user did not ask for).
impl<T: StepObserver> StepObserver for Option<T> {
    fn observe(&mut self, step: &StepContext<'_>) {
        if let Some(o) = self {
            o.observe(step);
        }
    }

    fn settle(&mut self) {
        if let Some(o) = self {
            o.settle();
        }
    }
}

/// Both, in order.
impl<A: StepObserver, B: StepObserver> StepObserver for (A, B) {
    fn observe(&mut self, step: &StepContext<'_>) {
        self.0.observe(step);
        self.1.observe(step);
    }

    fn settle(&mut self) {
        self.0.settle();
        self.1.settle();
    }
}
