//! The laws a scenario can choose, as enums so one runner serves every combination without
//! dynamic dispatch. Each enum holds one law a variant and hands every call of the law's
//! trait to it (`forward!`): a new law is a variant and its line in the list.

use petrel_altitude::{
    AdaptiveFuzzyAltitude, AltitudeController, AltitudeReference, AltitudeState, PdAltitude,
};
use petrel_apf::{ClassicApf, CollisionAvoidance, ImprovedApf, NoAvoidance, VesselState};
use petrel_core::obstacle::Obstacle;
use petrel_core::{Vec2, Vec3};
use petrel_formation::{
    AgentMeasurement, ChannelStats, NeighbourChannel, NeighbourView, RadioChannel, SafetyFilter,
    SafetyInput, SafetyReport,
};
use petrel_observer::{DisturbanceObserver, Eso, NoObserver};
use petrel_safety::{CbfFilter, CbfScratch};
use petrel_vehicles::Disturbance;
use petrel_vehicles::disturbance::{
    ConstantDisturbance, NoDisturbance, PaperDisturbance, RandomGust, SinCos,
};
use petrel_vehicles::usv::UsvParams;

/// Writes each listed method of a trait so that it calls the method of the law the enum's
/// variant holds: `forward! { A, B; fn f(&self, x: T) -> R; … }` inside the `impl`.
macro_rules! forward {
    ($($variant:ident),+;) => {};
    (
        $($variant:ident),+;
        $(#[$attr:meta])* fn $f:ident(&mut self $(, $a:ident: $t:ty)*) $(-> $r:ty)?;
        $($rest:tt)*
    ) => {
        $(#[$attr])*
        fn $f(&mut self $(, $a: $t)*) $(-> $r)? {
            forward!(@call self, $f, ($($a),*), $($variant),+)
        }
        forward! { $($variant),+; $($rest)* }
    };
    (
        $($variant:ident),+;
        $(#[$attr:meta])* fn $f:ident(&self $(, $a:ident: $t:ty)* $(,)?) $(-> $r:ty)?;
        $($rest:tt)*
    ) => {
        $(#[$attr])*
        fn $f(&self $(, $a: $t)*) $(-> $r)? {
            forward!(@call self, $f, ($($a),*), $($variant),+)
        }
        forward! { $($variant),+; $($rest)* }
    };
    (@call $law:ident, $f:ident, $args:tt, $($variant:ident),+) => {
        match $law {
            $(Self::$variant(law) => law.$f $args,)+
        }
    };
}

/// The observer of one agent.
#[derive(Debug, Clone, PartialEq)]
pub enum Observer {
    /// The ESO (19).
    Eso(Eso<2>),
    /// F̂ = 0.
    None(NoObserver),
}

impl DisturbanceObserver for Observer {
    forward! { Eso, None;
        fn reset(&mut self, position: &Vec2, velocity: &Vec2);
        fn update(&mut self, position: &Vec2, applied: &Vec2);
        fn position(&self) -> Vec2;
        fn velocity(&self) -> Vec2;
        fn lumped(&self) -> Vec2;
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
    None(NoAvoidance),
}

impl CollisionAvoidance for Avoidance {
    forward! { Improved, Classic, None;
        fn detection_radius(&self) -> f64;
        fn acceleration(&self, own: &VesselState, neighbours: &[VesselState]) -> Vec2;
        fn acceleration_among(
            &self,
            own: &VesselState,
            neighbours: &[VesselState],
            obstacles: &[Obstacle],
        ) -> Vec2;
    }
}

/// The neighbour channel: ideal (the paper), or the radio of `[communication]`.
// One per run, read every step: not worth an indirection.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum Channel {
    /// Every agent knows every other's true current state.
    Ideal(()),
    /// Broadcasts at a rate, late, lossy and range-limited.
    Radio(RadioChannel),
}

impl NeighbourChannel for Channel {
    forward! { Ideal, Radio;
        fn is_ideal(&self) -> bool;
        fn broadcast(&mut self, t: f64, measurements: &[AgentMeasurement]);
        #[inline]
        fn view(&self, receiver: usize, sender: usize, truth: &AgentMeasurement) -> NeighbourView;
        fn linked(&self, receiver: usize, sender: usize) -> bool;
        fn stats(&self) -> Option<ChannelStats>;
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
    forward! { Adaptive, Pd;
        fn control(&mut self, state: &AltitudeState, reference: &AltitudeReference, dt: f64) -> f64;
    }
}

/// One agent's disturbance.
#[derive(Debug, Clone, PartialEq)]
pub enum DisturbanceModel {
    /// None.
    None(NoDisturbance),
    /// The paper's Section 4 signals.
    Paper(PaperDisturbance),
    /// A steady current/wind.
    Constant(ConstantDisturbance),
    /// A seeded random gust (boxed: its spectrum is large).
    Gust(Box<RandomGust>),
}

impl Disturbance for DisturbanceModel {
    forward! { None, Paper, Constant, Gust;
        // Inlined into the RK4 stages, which would otherwise spill their live registers
        // around each of the four calls a hull-step (`docs/performance.md`).
        #[allow(clippy::inline_always)]
        #[inline(always)]
        fn usv(&self, t: f64, heading: SinCos, params: &UsvParams) -> Vec3;
        fn uav(&self, t: f64) -> Vec3;
    }
}
