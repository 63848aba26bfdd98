//! A USV: the 3-DOF hull (4)–(6), measured at its hand point (7)–(10).

use super::{BodyInput, Vehicle};
use crate::laws::DisturbanceModel;
use nalgebra::Vector6;
use petrel_core::{Mat2, Vec2, Vec3};
use petrel_formation::AgentKind;
use petrel_vehicles::disturbance::SinCos;
use petrel_vehicles::usv::{PSI, Usv};

/// A hull and its state.
#[derive(Debug, Clone, PartialEq)]
pub struct UsvHull {
    /// The model.
    pub model: Usv,
    /// `[x, y, ψ, u, v, r]`.
    pub state: Vector6<f64>,
    /// sin ψ and cos ψ of `state`, kept with it by [`Self::new`] and `advance`: the
    /// measurement (7)–(10), G·u, the lumped term, the footprint and the next RK4 step all
    /// turn with the same heading, so it is taken once a step.
    heading: SinCos,
}

impl UsvHull {
    /// `model` in `state`, with its heading's sine and cosine.
    pub fn new(model: Usv, state: Vector6<f64>) -> Self {
        let heading = SinCos::new(state[PSI]);
        Self {
            model,
            state,
            heading,
        }
    }
}

impl Vehicle for UsvHull {
    fn kind(&self) -> AgentKind {
        AgentKind::Usv
    }

    fn position(&self) -> Vec2 {
        self.model.hand_point_at(self.heading, &self.state)
    }

    fn velocity(&self) -> Vec2 {
        self.model.hand_point_velocity_at(self.heading, &self.state)
    }

    fn heading(&self) -> f64 {
        self.state[PSI]
    }

    fn heading_sin_cos(&self) -> SinCos {
        self.heading
    }

    fn input_matrix(&self) -> Mat2 {
        self.model.input_matrix_from(self.heading)
    }

    /// From one sine and cosine of the heading.
    fn unified_state(&self) -> (Vec2, Vec2, Mat2) {
        self.model.hand_point_state_at(self.heading, &self.state)
    }

    fn lumped(&self, t: f64, d: &DisturbanceModel) -> Vec2 {
        self.model.lumped_at(self.heading, t, &self.state, d)
    }

    fn body_velocity(&self) -> Option<Vec3> {
        let s = &self.state;
        Some(Vec3::new(s[3], s[4], s[5]))
    }

    fn centre(&self) -> Vec2 {
        Vec2::new(self.state[0], self.state[1])
    }

    fn input(&self, xy: &Vec2, _vertical: f64) -> BodyInput {
        BodyInput::Usv(*xy)
    }

    fn applied_acceleration(&self, input: &BodyInput) -> Vec2 {
        let BodyInput::Usv(tau) = input else {
            unreachable!("a hull is always given forces and a moment")
        };
        self.model.input_matrix_from(self.heading) * tau
    }

    fn advance(
        &mut self,
        t: f64,
        input: &BodyInput,
        d: &DisturbanceModel,
        period: f64,
        substeps: usize,
    ) {
        let BodyInput::Usv(tau) = input else {
            unreachable!("a hull is always given forces and a moment")
        };
        (self.state, self.heading) =
            (self.model).advance_from(self.heading, t, &self.state, tau, d, period, substeps);
    }

    fn state(&self) -> (&[f64], &'static [&'static str]) {
        (self.state.as_slice(), &["x", "y", "psi", "u", "v", "r"])
    }
}
