//! A UAV: the reduced translational model (3), or the full model (1)–(2) with its inner
//! attitude loop.

use super::{BodyInput, UAV_STATE, Vehicle};
use crate::laws::DisturbanceModel;
use nalgebra::{SVector, Vector6};
use petrel_altitude::AltitudeState;
use petrel_core::{Mat2, Vec2};
use petrel_formation::AgentKind;
use petrel_vehicles::quadrotor::{Quadrotor, ReducedQuadrotor, thrust_direction};
use petrel_vehicles::{Plant, UnifiedModel};

/// A UAV flown by the commanded force directly, (3).
#[derive(Debug, Clone, PartialEq)]
pub struct ReducedUav {
    /// The model.
    pub model: ReducedQuadrotor,
    /// `[p, ṗ]`.
    pub state: Vector6<f64>,
}

/// A UAV with the full model (1)–(2): the force becomes a thrust and an attitude set-point
/// at the control rate, and the attitude loop runs inside the plant.
#[derive(Debug, Clone, PartialEq)]
pub struct FullUav {
    /// The model.
    pub model: Quadrotor,
    /// `[p, ṗ, φ, θ, ψ, φ̇, θ̇, ψ̇]`.
    pub state: SVector<f64, 12>,
}

/// The force vector u_a of a UAV's input.
fn force(input: &BodyInput) -> &petrel_core::Vec3 {
    let BodyInput::Uav(u) = input else {
        unreachable!("a UAV is always given a force vector")
    };
    u
}

/// The parts of [`Vehicle`] every UAV model has alike: x₁, x₂, G and F of its
/// [`UnifiedModel`], its altitude from `[p, ṗ, …]`, and a force vector as its input.
macro_rules! uav_common {
    () => {
        fn kind(&self) -> AgentKind {
            AgentKind::Uav
        }

        fn position(&self) -> Vec2 {
            self.model.position(&self.state)
        }

        fn velocity(&self) -> Vec2 {
            self.model.velocity(&self.state)
        }

        fn input_matrix(&self) -> Mat2 {
            self.model.input_matrix(&self.state)
        }

        fn lumped(&self, t: f64, d: &DisturbanceModel) -> Vec2 {
            self.model.lumped(t, &self.state, d)
        }

        fn altitude(&self) -> Option<AltitudeState> {
            Some(AltitudeState {
                z: self.state[2],
                vz: self.state[5],
            })
        }

        fn input(&self, xy: &Vec2, vertical: f64) -> BodyInput {
            BodyInput::Uav(petrel_core::Vec3::new(xy.x, xy.y, vertical))
        }
    };
}

impl Vehicle for ReducedUav {
    uav_common!();

    /// The reduced model has no attitude: 0.
    fn heading(&self) -> f64 {
        0.0
    }

    fn applied_acceleration(&self, input: &BodyInput) -> Vec2 {
        force(input).xy() / self.model.params().m
    }

    fn advance(
        &mut self,
        t: f64,
        input: &BodyInput,
        d: &DisturbanceModel,
        period: f64,
        substeps: usize,
    ) {
        self.state = self
            .model
            .advance(t, &self.state, force(input), d, period, substeps);
    }

    fn state(&self) -> (&[f64], &'static [&'static str]) {
        (self.state.as_slice(), &UAV_STATE[..6])
    }
}

impl Vehicle for FullUav {
    uav_common!();

    /// The yaw ψ.
    fn heading(&self) -> f64 {
        self.state[8]
    }

    /// The thrust acts along the *current* attitude, not the commanded one: fed the
    /// commanded force, the ESO would read the attitude loop's lag as a disturbance and
    /// destabilise the outer loop.
    fn applied_acceleration(&self, input: &BodyInput) -> Vec2 {
        let (model, state) = (&self.model, &self.state);
        let cmd = model.command_for_force(force(input), 0.0);
        (thrust_direction(state[6], state[7], state[8]) * (cmd.thrust / model.params().m)).xy()
    }

    fn advance(
        &mut self,
        t: f64,
        input: &BodyInput,
        d: &DisturbanceModel,
        period: f64,
        substeps: usize,
    ) {
        // The force map runs at the control rate; the attitude loop inside the plant.
        let cmd = self.model.command_for_force(force(input), 0.0);
        self.state = self
            .model
            .advance(t, &self.state, &cmd, d, period, substeps);
    }

    fn state(&self) -> (&[f64], &'static [&'static str]) {
        (self.state.as_slice(), &UAV_STATE)
    }
}
