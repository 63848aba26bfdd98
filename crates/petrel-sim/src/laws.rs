//! The laws a scenario can choose, as enums so one runner serves every combination without
//! dynamic dispatch.

use petrel_altitude::{
    AdaptiveFuzzyAltitude, AltitudeController, AltitudeReference, AltitudeState, PdAltitude,
};
use petrel_apf::{ClassicApf, CollisionAvoidance, ImprovedApf, VesselState};
use petrel_core::{Vec2, Vec3};
use petrel_formation::{
    AgentMeasurement, ChannelStats, NeighbourChannel, NeighbourView, RadioChannel, SafetyFilter,
    SafetyInput, SafetyReport,
};
use petrel_observer::{DisturbanceObserver, Eso, NoObserver};
use petrel_safety::{CbfFilter, CbfScratch};
use petrel_vehicles::Disturbance;
use petrel_vehicles::disturbance::{ConstantDisturbance, Heading, PaperDisturbance, RandomGust};
use petrel_vehicles::usv::UsvParams;

/// The observer of one agent.
#[derive(Debug, Clone, PartialEq)]
pub enum Observer {
    /// The ESO (19).
    Eso(Eso<2>),
    /// F̂ = 0.
    None(NoObserver),
}

impl DisturbanceObserver for Observer {
    fn reset(&mut self, position: &Vec2, velocity: &Vec2) {
        match self {
            Self::Eso(o) => o.reset(position, velocity),
            Self::None(o) => o.reset(position, velocity),
        }
    }

    fn update(&mut self, position: &Vec2, applied: &Vec2) {
        match self {
            Self::Eso(o) => o.update(position, applied),
            Self::None(o) => o.update(position, applied),
        }
    }

    fn position(&self) -> Vec2 {
        match self {
            Self::Eso(o) => o.position(),
            Self::None(o) => o.position(),
        }
    }

    fn velocity(&self) -> Vec2 {
        match self {
            Self::Eso(o) => o.velocity(),
            Self::None(o) => o.velocity(),
        }
    }

    fn lumped(&self) -> Vec2 {
        match self {
            Self::Eso(o) => o.lumped(),
            Self::None(o) => o.lumped(),
        }
    }
}

/// The USVs' collision-avoidance law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Avoidance {
    /// The improved, COLREGs-aware APF (14)–(17).
    Improved(ImprovedApf),
    /// Radial repulsion, no COLREGs.
    Classic(ClassicApf),
    /// None (the paper's Fig. 5).
    None,
}

impl CollisionAvoidance for Avoidance {
    fn detection_radius(&self) -> f64 {
        match self {
            Self::Improved(a) => a.detection_radius(),
            Self::Classic(a) => a.detection_radius(),
            Self::None => 0.0,
        }
    }

    fn acceleration(&self, own: &VesselState, neighbours: &[VesselState]) -> Vec2 {
        match self {
            Self::Improved(a) => a.acceleration(own, neighbours),
            Self::Classic(a) => a.acceleration(own, neighbours),
            Self::None => Vec2::zeros(),
        }
    }
}

/// The neighbour channel: ideal (the paper), or the radio of `[communication]`.
// One per run, read every step: not worth an indirection.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum Channel {
    /// Every agent knows every other's true current state.
    Ideal,
    /// Broadcasts at a rate, late, lossy and range-limited.
    Radio(RadioChannel),
}

impl NeighbourChannel for Channel {
    fn is_ideal(&self) -> bool {
        match self {
            Self::Ideal => true,
            Self::Radio(r) => r.is_ideal(),
        }
    }

    fn broadcast(&mut self, t: f64, measurements: &[AgentMeasurement]) {
        if let Self::Radio(r) = self {
            r.broadcast(t, measurements);
        }
    }

    #[inline]
    fn view(&mut self, receiver: usize, sender: usize, truth: &AgentMeasurement) -> NeighbourView {
        match self {
            Self::Ideal => NeighbourView::current(sender, truth),
            Self::Radio(r) => r.view(receiver, sender, truth),
        }
    }

    #[inline]
    fn linked(&self, receiver: usize, sender: usize) -> bool {
        match self {
            Self::Ideal => true,
            Self::Radio(r) => r.linked(receiver, sender),
        }
    }

    fn stats(&self) -> Option<ChannelStats> {
        match self {
            Self::Ideal => None,
            Self::Radio(r) => r.stats(),
        }
    }
}

/// The safety filter of the USVs and UAVs.
// One per run, read every step: not worth an indirection.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq)]
pub enum Safety {
    /// None: the nominal command passes (the paper).
    None,
    /// The control-barrier-function filter.
    Cbf(CbfFilter),
}

impl SafetyFilter for Safety {
    /// The CBF filter's (empty, never used, without one).
    type Scratch = CbfScratch;

    fn scratch(&self) -> CbfScratch {
        match self {
            Self::None => CbfScratch::default(),
            Self::Cbf(f) => f.scratch(),
        }
    }

    fn range(&self) -> f64 {
        match self {
            Self::None => 0.0,
            Self::Cbf(f) => f.range(),
        }
    }

    fn filter(&self, input: &SafetyInput<'_>, scratch: &mut CbfScratch) -> (Vec2, SafetyReport) {
        match self {
            Self::None => (input.nominal, SafetyReport::default()),
            Self::Cbf(f) => f.filter(input, scratch),
        }
    }
}

/// A UAV's altitude law.
#[derive(Debug, Clone, PartialEq)]
pub enum Altitude {
    /// The adaptive fuzzy law (28)–(33).
    Adaptive(AdaptiveFuzzyAltitude),
    /// PD with gravity compensation.
    Pd(PdAltitude),
}

impl AltitudeController for Altitude {
    fn control(&mut self, state: &AltitudeState, reference: &AltitudeReference, dt: f64) -> f64 {
        match self {
            Self::Adaptive(a) => a.control(state, reference, dt),
            Self::Pd(a) => a.control(state, reference, dt),
        }
    }
}

/// One agent's disturbance.
#[derive(Debug, Clone, PartialEq)]
pub enum DisturbanceModel {
    /// None.
    None,
    /// The paper's Section 4 signals.
    Paper(PaperDisturbance),
    /// A steady current/wind.
    Constant(ConstantDisturbance),
    /// A seeded random gust (boxed: its spectrum is large).
    Gust(Box<RandomGust>),
}

impl Disturbance for DisturbanceModel {
    // Inlined into the RK4 stages: called, the stages spilled every live register around
    // each of the four calls a hull-step (66 instructions a call, a third of them the call).
    #[allow(clippy::inline_always)]
    #[inline(always)]
    fn usv(&self, t: f64, heading: Heading, params: &UsvParams) -> Vec3 {
        match self {
            Self::None => Vec3::zeros(),
            Self::Paper(d) => d.usv(t, heading, params),
            Self::Constant(d) => d.usv(t, heading, params),
            Self::Gust(d) => d.usv(t, heading, params),
        }
    }

    fn uav(&self, t: f64) -> Vec3 {
        match self {
            Self::None => Vec3::zeros(),
            Self::Paper(d) => d.uav(t),
            Self::Constant(d) => d.uav(t),
            Self::Gust(d) => d.uav(t),
        }
    }
}
