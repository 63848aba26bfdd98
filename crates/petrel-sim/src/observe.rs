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
    pub lanes: usize,
}

/// Why an observer stopped a run: which observer, and what went wrong.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{observer}: {message}")]
pub struct ObserverError {
    /// The observer that failed (an exporter's name, say `mcap`).
    pub observer: String,
    /// What went wrong.
    pub message: String,
}

impl ObserverError {
    /// `observer` failed with `error`.
    pub fn new(observer: impl Into<String>, error: impl std::fmt::Display) -> Self {
        Self {
            observer: observer.into(),
            message: error.to_string(),
        }
    }
}

/// What an observer returns: nothing, or the error that stops the run.
pub type Observed = Result<(), ObserverError>;

/// Receives every control sample of a run, as argmin's observers do: each call may fail,
/// which stops the run with [`crate::SimError::Observer`], and [`Self::finish`] closes the
/// observer when the run ends.
pub trait StepObserver {
    /// Called once per control step, after the commands are computed and limited and before
    /// the plants advance.
    ///
    /// # Errors
    /// Whatever stops the observer (an exporter's write error).
    fn observe(&mut self, step: &StepContext<'_>) -> Observed;

    /// The rest of the last sample's work, which needs nothing more of the step (what it
    /// needs, [`Self::observe`] kept): called once after each `observe`, beside the plants'
    /// advance on the step's threads when it has several, before it otherwise. Default:
    /// nothing.
    ///
    /// # Errors
    /// As [`Self::observe`].
    fn settle(&mut self) -> Observed {
        Ok(())
    }

    /// Called once when a run has reached its end (not when it fails): an exporter writes
    /// what closes its file. Default: nothing.
    ///
    /// # Errors
    /// As [`Self::observe`].
    fn finish(&mut self) -> Observed {
        Ok(())
    }
}

/// Observes nothing.
impl StepObserver for () {
    fn observe(&mut self, _step: &StepContext<'_>) -> Observed {
        Ok(())
    }
}

impl<T: StepObserver + ?Sized> StepObserver for &mut T {
    fn observe(&mut self, step: &StepContext<'_>) -> Observed {
        (**self).observe(step)
    }

    fn settle(&mut self) -> Observed {
        (**self).settle()
    }

    fn finish(&mut self) -> Observed {
        (**self).finish()
    }
}

/// An observer that may be absent (an exporter the user did not ask for).
impl<T: StepObserver> StepObserver for Option<T> {
    fn observe(&mut self, step: &StepContext<'_>) -> Observed {
        self.as_mut().map_or(Ok(()), |o| o.observe(step))
    }

    fn settle(&mut self) -> Observed {
        self.as_mut().map_or(Ok(()), StepObserver::settle)
    }

    fn finish(&mut self) -> Observed {
        self.as_mut().map_or(Ok(()), StepObserver::finish)
    }
}

/// Both, in order.
impl<A: StepObserver, B: StepObserver> StepObserver for (A, B) {
    fn observe(&mut self, step: &StepContext<'_>) -> Observed {
        self.0.observe(step)?;
        self.1.observe(step)
    }

    fn settle(&mut self) -> Observed {
        self.0.settle()?;
        self.1.settle()
    }

    fn finish(&mut self) -> Observed {
        self.0.finish()?;
        self.1.finish()
    }
}

/// Every observer of the list, in order.
impl<T: StepObserver> StepObserver for [T] {
    fn observe(&mut self, step: &StepContext<'_>) -> Observed {
        self.iter_mut().try_for_each(|o| o.observe(step))
    }

    fn settle(&mut self) -> Observed {
        self.iter_mut().try_for_each(StepObserver::settle)
    }

    fn finish(&mut self) -> Observed {
        self.iter_mut().try_for_each(StepObserver::finish)
    }
}

impl<T: StepObserver + ?Sized> StepObserver for Box<T> {
    fn observe(&mut self, step: &StepContext<'_>) -> Observed {
        (**self).observe(step)
    }

    fn settle(&mut self) -> Observed {
        (**self).settle()
    }

    fn finish(&mut self) -> Observed {
        (**self).finish()
    }
}
