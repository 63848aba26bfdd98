//! The true plants the runner integrates: every kind of vehicle behind [`Vehicle`], one
//! module each, gathered in [`Body`].
//!
//! A new kind of vehicle is a module with a type implementing [`Vehicle`] and one line in the
//! `vehicles!` list below (and its section in the scenario file, `scenario/build.rs`).

mod quadrotor;
mod usv;

pub use quadrotor::{FullUav, ReducedUav};
pub use usv::UsvHull;

use crate::laws::DisturbanceModel;
use nalgebra::Vector2;
use petrel_altitude::AltitudeState;
use petrel_core::{Mat2, Vec2, Vec3};
use petrel_formation::{AgentKind, AgentMeasurement};
use petrel_vehicles::disturbance::SinCos;

/// The magnitude beyond which a state component has run away: a run has diverged long
/// before any float overflows.
const RUNAWAY: f64 = 1e6;

/// The plant input held over one control period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BodyInput {
    /// `[τ_u, τ_r]`.
    Usv(Vector2<f64>),
    /// The force vector u_a (N).
    Uav(Vec3),
}

/// One kind of vehicle and its true state: what the runner measures of it, how the
/// controller's command becomes its input, how it advances, and when it has diverged.
pub trait Vehicle {
    /// What the controller takes it for: a USV avoids its neighbours, a UAV flies its
    /// altitude law.
    fn kind(&self) -> AgentKind;

    /// x₁ of (11) (m).
    fn position(&self) -> Vec2;

    /// x₂ of (11) (m/s).
    fn velocity(&self) -> Vec2;

    /// Heading ψ (rad): a hull's heading, a UAV's yaw.
    fn heading(&self) -> f64;

    /// The heading's sine and cosine.
    fn heading_sin_cos(&self) -> SinCos {
        SinCos::new(self.heading())
    }

    /// G of (11).
    fn input_matrix(&self) -> Mat2;

    /// x₁, x₂ and G of the unified model (11) at once.
    fn unified_state(&self) -> (Vec2, Vec2, Mat2) {
        (self.position(), self.velocity(), self.input_matrix())
    }

    /// The true lumped F of (18) at time `t` (m/s²).
    fn lumped(&self, t: f64, d: &DisturbanceModel) -> Vec2;

    /// Altitude and vertical speed (UAVs).
    fn altitude(&self) -> Option<AltitudeState> {
        None
    }

    /// A hull's body-frame velocities: surge u (m/s), sway v (m/s), yaw rate r (rad/s).
    fn body_velocity(&self) -> Option<Vec3> {
        None
    }

    /// Where its footprint is centred (m): a hull's centre, a UAV's x-y position.
    fn centre(&self) -> Vec2 {
        self.position()
    }

    /// The plant input for the controller's x-y input and vertical force.
    fn input(&self, xy: &Vec2, vertical: f64) -> BodyInput;

    /// The x-y acceleration `input` actually produces at the current state, G·u of (11):
    /// what the observer is fed.
    fn applied_acceleration(&self, input: &BodyInput) -> Vec2;

    /// Advances the true state over `period` (s) in `substeps` RK4 steps with `input` held.
    fn advance(
        &mut self,
        t: f64,
        input: &BodyInput,
        d: &DisturbanceModel,
        period: f64,
        substeps: usize,
    );

    /// The state vector, and the name of each component (for [`Self::fault`]).
    fn state(&self) -> (&[f64], &'static [&'static str]);

    /// What the controller measures of it.
    fn measure(&self) -> AgentMeasurement {
        let (position, velocity, input_matrix) = self.unified_state();
        AgentMeasurement {
            position,
            velocity,
            heading: self.heading(),
            yaw_rate: self.body_velocity().map_or(0.0, |v| v.z),
            input_matrix,
            altitude: self.altitude(),
        }
    }

    /// What the vessel shares with its neighbours: x₁, x₂ and heading.
    fn vessel(&self) -> petrel_apf::VesselState {
        petrel_apf::VesselState::new(self.position(), self.velocity(), self.heading())
    }

    /// Whether every state component is finite and within the runaway bound of
    /// [`Self::fault`]: `fault().is_none()`, without the search for the name (every plant
    /// is checked at every step, and almost always passes).
    fn is_sound(&self) -> bool {
        // One pass with no early exit, which the compiler vectorises; NaN fails `<=`.
        let (values, _) = self.state();
        values.iter().fold(true, |ok, v| ok & (v.abs() <= RUNAWAY))
    }

    /// The first non-finite or runaway state component, as (name, value).
    fn fault(&self) -> Option<(&'static str, f64)> {
        let (values, names) = self.state();
        let bad = |v: f64| !v.is_finite() || v.abs() > RUNAWAY;
        names
            .iter()
            .zip(values)
            .find(|(_, v)| bad(**v))
            .map(|(n, v)| (*n, *v))
    }
}

/// Declares [`Body`], one variant a kind of vehicle, and its [`Vehicle`] implementation,
/// which hands each call to the variant's own.
macro_rules! vehicles {
    ($($(#[$doc:meta])* $kind:ident($vehicle:ty),)*) => {
        /// A vehicle and its true state: one of the kinds of vehicle.
        #[derive(Debug, Clone, PartialEq)]
        pub enum Body {
            $($(#[$doc])* $kind($vehicle),)*
        }

        impl Vehicle for Body {
            fn kind(&self) -> AgentKind { match self { $(Self::$kind(v) => v.kind(),)* } }
            fn position(&self) -> Vec2 { match self { $(Self::$kind(v) => v.position(),)* } }
            fn velocity(&self) -> Vec2 { match self { $(Self::$kind(v) => v.velocity(),)* } }
            fn heading(&self) -> f64 { match self { $(Self::$kind(v) => v.heading(),)* } }
            fn heading_sin_cos(&self) -> SinCos {
                match self { $(Self::$kind(v) => v.heading_sin_cos(),)* }
            }
            fn input_matrix(&self) -> Mat2 {
                match self { $(Self::$kind(v) => v.input_matrix(),)* }
            }
            fn unified_state(&self) -> (Vec2, Vec2, Mat2) {
                match self { $(Self::$kind(v) => v.unified_state(),)* }
            }
            fn lumped(&self, t: f64, d: &DisturbanceModel) -> Vec2 {
                match self { $(Self::$kind(v) => v.lumped(t, d),)* }
            }
            fn altitude(&self) -> Option<AltitudeState> {
                match self { $(Self::$kind(v) => v.altitude(),)* }
            }
            fn body_velocity(&self) -> Option<Vec3> {
                match self { $(Self::$kind(v) => v.body_velocity(),)* }
            }
            fn centre(&self) -> Vec2 { match self { $(Self::$kind(v) => v.centre(),)* } }
            fn input(&self, xy: &Vec2, vertical: f64) -> BodyInput {
                match self { $(Self::$kind(v) => v.input(xy, vertical),)* }
            }
            fn applied_acceleration(&self, input: &BodyInput) -> Vec2 {
                match self { $(Self::$kind(v) => v.applied_acceleration(input),)* }
            }
            fn advance(
                &mut self,
                t: f64,
                input: &BodyInput,
                d: &DisturbanceModel,
                period: f64,
                substeps: usize,
            ) {
                match self { $(Self::$kind(v) => v.advance(t, input, d, period, substeps),)* }
            }
            fn state(&self) -> (&[f64], &'static [&'static str]) {
                match self { $(Self::$kind(v) => v.state(),)* }
            }
            fn measure(&self) -> AgentMeasurement {
                match self { $(Self::$kind(v) => v.measure(),)* }
            }
            fn is_sound(&self) -> bool { match self { $(Self::$kind(v) => v.is_sound(),)* } }
        }
    };
}

vehicles! {
    /// A USV: the 3-DOF hull (4)–(6).
    Usv(UsvHull),
    /// A UAV simulated with the reduced model (3).
    UavReduced(ReducedUav),
    /// A UAV simulated with the full model (1)–(2) and its inner loop.
    UavFull(FullUav),
}

/// The names of a UAV's state components, in state order.
const UAV_STATE: [&str; 12] = [
    "x",
    "y",
    "z",
    "vx",
    "vy",
    "vz",
    "roll",
    "pitch",
    "yaw",
    "roll_rate",
    "pitch_rate",
    "yaw_rate",
];

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{SVector, Vector6};
    use petrel_vehicles::quadrotor::{AttitudeGains, Quadrotor, QuadrotorParams, ReducedQuadrotor};
    use petrel_vehicles::usv::{Usv, UsvParams};

    /// `is_sound` is `fault().is_none()` on every kind of body, for every component and each
    /// kind of value: ordinary, on the runaway bound, past it, infinite and NaN.
    #[test]
    fn soundness_is_the_absence_of_a_fault() {
        let usv = Body::Usv(UsvHull::new(
            Usv::new(UsvParams::default()).unwrap(),
            Vector6::zeros(),
        ));
        let reduced = Body::UavReduced(ReducedUav {
            model: ReducedQuadrotor::new(QuadrotorParams::default()).unwrap(),
            state: Vector6::zeros(),
        });
        let full = Body::UavFull(FullUav {
            model: Quadrotor::new(QuadrotorParams::default(), AttitudeGains::default()).unwrap(),
            state: SVector::zeros(),
        });
        let values = [
            0.5,
            -RUNAWAY,
            RUNAWAY,
            RUNAWAY * (1.0 + f64::EPSILON),
            f64::NEG_INFINITY,
        ];
        let mut checked = 0;
        for body in [usv, reduced, full] {
            let (state, names) = body.state();
            assert_eq!(state.len(), names.len());
            for (k, &name) in names.iter().enumerate() {
                for v in values.into_iter().chain([f64::NAN]) {
                    let mut b = body.clone();
                    match &mut b {
                        Body::Usv(h) => h.state[k] = v,
                        Body::UavReduced(u) => u.state[k] = v,
                        Body::UavFull(u) => u.state[k] = v,
                    }
                    assert_eq!(b.is_sound(), b.fault().is_none(), "component {k} = {v}");
                    assert_eq!(b.is_sound(), v.abs() <= RUNAWAY, "component {k} = {v}");
                    assert_eq!(b.fault().map(|f| f.0), (!b.is_sound()).then_some(name));
                    checked += 1;
                }
            }
        }
        assert_eq!(checked, 24 * 6);
    }
}
