//! The true plants the runner integrates.

use crate::laws::DisturbanceModel;
use nalgebra::{SVector, Vector2, Vector6};
use petrel_altitude::AltitudeState;
use petrel_core::{Mat2, Vec2, Vec3};
use petrel_vehicles::disturbance::Heading;
use petrel_vehicles::quadrotor::{Quadrotor, ReducedQuadrotor, thrust_direction};
use petrel_vehicles::usv::{PSI, Usv};
use petrel_vehicles::{Plant, UnifiedModel};

/// A vehicle and its true state.
#[derive(Debug, Clone, PartialEq)]
pub enum Body {
    /// A USV: the 3-DOF hull (4)–(6).
    Usv {
        /// The model.
        model: Usv,
        /// `[x, y, ψ, u, v, r]`.
        state: Vector6<f64>,
        /// sin ψ and cos ψ of `state`, kept with it by [`Body::usv`] and [`Body::advance`]:
        /// the measurement (7)–(10), G·u, the lumped term, the footprint and the next RK4
        /// step all turn with the same heading, so it is taken once a step.
        heading: Heading,
    },
    /// A UAV simulated with the reduced model (3).
    UavReduced {
        /// The model.
        model: ReducedQuadrotor,
        /// `[p, ṗ]`.
        state: Vector6<f64>,
    },
    /// A UAV simulated with the full model (1)–(2) and its inner loop.
    UavFull {
        /// The model.
        model: Quadrotor,
        /// `[p, ṗ, φ, θ, ψ, φ̇, θ̇, ψ̇]`.
        state: SVector<f64, 12>,
    },
}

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

impl Body {
    /// A USV body in `state`, with its heading's sine and cosine.
    pub fn usv(model: Usv, state: Vector6<f64>) -> Self {
        let heading = Heading::new(state[PSI]);
        Self::Usv {
            model,
            state,
            heading,
        }
    }

    /// x₁ of (11) (m).
    pub fn position(&self) -> Vec2 {
        match self {
            Self::Usv {
                model,
                state,
                heading,
            } => model.hand_point_at(*heading, state),
            Self::UavReduced { model, state } => model.position(state),
            Self::UavFull { model, state } => model.position(state),
        }
    }

    /// x₂ of (11) (m/s).
    pub fn velocity(&self) -> Vec2 {
        match self {
            Self::Usv {
                model,
                state,
                heading,
            } => model.hand_point_velocity_at(*heading, state),
            Self::UavReduced { model, state } => model.velocity(state),
            Self::UavFull { model, state } => model.velocity(state),
        }
    }

    /// Heading ψ (rad): a USV's hull heading, a UAV's yaw (0 for the reduced model).
    pub fn heading(&self) -> f64 {
        match self {
            Self::Usv { state, .. } => state[PSI],
            Self::UavReduced { .. } => 0.0,
            Self::UavFull { state, .. } => state[8],
        }
    }

    /// The heading's sine and cosine (a UAV's yaw; 0 for the reduced model).
    pub fn heading_sin_cos(&self) -> Heading {
        match self {
            Self::Usv { heading, .. } => *heading,
            _ => Heading::new(self.heading()),
        }
    }

    /// What the vessel shares with its neighbours: x₁, x₂ and heading.
    pub fn vessel(&self) -> petrel_apf::VesselState {
        petrel_apf::VesselState::new(self.position(), self.velocity(), self.heading())
    }

    /// x₁, x₂ and G of the unified model (11) at once (a USV's from one sine and cosine of
    /// its heading).
    pub fn unified_state(&self) -> (Vec2, Vec2, Mat2) {
        match self {
            Self::Usv {
                model,
                state,
                heading,
            } => model.hand_point_state_at(*heading, state),
            _ => (self.position(), self.velocity(), self.input_matrix()),
        }
    }

    /// G of (11).
    pub fn input_matrix(&self) -> Mat2 {
        match self {
            Self::Usv { model, heading, .. } => model.input_matrix_from(*heading),
            Self::UavReduced { model, state } => model.input_matrix(state),
            Self::UavFull { model, state } => model.input_matrix(state),
        }
    }

    /// The true lumped F of (18) at time `t` (m/s²).
    pub fn lumped(&self, t: f64, d: &DisturbanceModel) -> Vec2 {
        match self {
            Self::Usv {
                model,
                state,
                heading,
            } => model.lumped_at(*heading, t, state, d),
            Self::UavReduced { model, state } => model.lumped(t, state, d),
            Self::UavFull { model, state } => model.lumped(t, state, d),
        }
    }

    /// Altitude and vertical speed (UAVs).
    pub fn altitude(&self) -> Option<AltitudeState> {
        match self {
            Self::Usv { .. } => None,
            Self::UavReduced { state, .. } => Some(AltitudeState {
                z: state[2],
                vz: state[5],
            }),
            Self::UavFull { state, .. } => Some(AltitudeState {
                z: state[2],
                vz: state[5],
            }),
        }
    }

    /// A USV's body-frame velocities: surge u (m/s), sway v (m/s), yaw rate r (rad/s).
    pub fn body_velocity(&self) -> Option<Vec3> {
        match self {
            Self::Usv { state, .. } => Some(Vec3::new(state[3], state[4], state[5])),
            _ => None,
        }
    }

    /// The hull centre of a USV (m); the x-y position of a UAV.
    pub fn centre(&self) -> Vec2 {
        match self {
            Self::Usv { state, .. } => Vec2::new(state[0], state[1]),
            _ => self.position(),
        }
    }

    /// The plant input for the controller's x-y input and vertical force.
    pub fn input(&self, xy: &Vec2, vertical: f64) -> BodyInput {
        match self {
            Self::Usv { .. } => BodyInput::Usv(*xy),
            _ => BodyInput::Uav(Vec3::new(xy.x, xy.y, vertical)),
        }
    }

    /// The x-y acceleration the input actually produces at the current state, G·u of (11):
    /// what the observer is fed. For the full UAV model the thrust acts along the *current*
    /// attitude, not the commanded one; feeding the commanded force would make the ESO read
    /// the attitude loop's lag as a disturbance and destabilise the outer loop.
    pub fn applied_acceleration(&self, input: &BodyInput) -> Vec2 {
        match (self, input) {
            (Self::Usv { model, heading, .. }, BodyInput::Usv(tau)) => {
                model.input_matrix_from(*heading) * tau
            }
            (Self::UavReduced { model, .. }, BodyInput::Uav(u)) => u.xy() / model.params().m,
            (Self::UavFull { model, state }, BodyInput::Uav(u)) => {
                let cmd = model.command_for_force(u, 0.0);
                (thrust_direction(state[6], state[7], state[8]) * (cmd.thrust / model.params().m))
                    .xy()
            }
            _ => unreachable!("a body is always given its own kind of input"),
        }
    }

    /// Advances the true state over `period` (s) in `substeps` RK4 steps with `input` held.
    pub fn advance(
        &mut self,
        t: f64,
        input: &BodyInput,
        d: &DisturbanceModel,
        period: f64,
        substeps: usize,
    ) {
        match (self, input) {
            (
                Self::Usv {
                    model,
                    state,
                    heading,
                },
                BodyInput::Usv(tau),
            ) => {
                (*state, *heading) =
                    model.advance_from(*heading, t, state, tau, d, period, substeps);
            }
            (Self::UavReduced { model, state }, BodyInput::Uav(u)) => {
                *state = model.advance(t, state, u, d, period, substeps);
            }
            (Self::UavFull { model, state }, BodyInput::Uav(u)) => {
                // The force map runs at the control rate; the attitude loop inside the plant.
                let cmd = model.command_for_force(u, 0.0);
                *state = model.advance(t, state, &cmd, d, period, substeps);
            }
            _ => unreachable!("a body is always given its own kind of input"),
        }
    }

    /// Whether every state component is finite and within the runaway bound of
    /// [`Self::fault`]: `fault().is_none()`, without the search for the name (every plant
    /// is checked at every step, and almost always passes).
    pub fn is_sound(&self) -> bool {
        // One pass with no early exit, which the compiler vectorises; NaN fails `<=`.
        let sound = |values: &[f64]| values.iter().fold(true, |ok, v| ok & (v.abs() <= RUNAWAY));
        match self {
            Self::Usv { state, .. } | Self::UavReduced { state, .. } => sound(state.as_slice()),
            Self::UavFull { state, .. } => sound(state.as_slice()),
        }
    }

    /// The first non-finite or runaway state component, as (name, value).
    pub fn fault(&self) -> Option<(&'static str, f64)> {
        const USV: [&str; 6] = ["x", "y", "psi", "u", "v", "r"];
        const UAV: [&str; 12] = [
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
        let bad = |v: f64| !v.is_finite() || v.abs() > RUNAWAY;
        let scan = |names: &[&'static str], values: &[f64]| {
            names
                .iter()
                .zip(values)
                .find(|(_, v)| bad(**v))
                .map(|(n, v)| (*n, *v))
        };
        match self {
            Self::Usv { state, .. } => scan(&USV, state.as_slice()),
            Self::UavReduced { state, .. } => scan(&UAV[..6], state.as_slice()),
            Self::UavFull { state, .. } => scan(&UAV, state.as_slice()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use petrel_vehicles::quadrotor::{AttitudeGains, QuadrotorParams};
    use petrel_vehicles::usv::UsvParams;

    /// `is_sound` is `fault().is_none()` on every kind of body, for every component and each
    /// kind of value: ordinary, on the runaway bound, past it, infinite and NaN.
    #[test]
    fn soundness_is_the_absence_of_a_fault() {
        let usv = Body::usv(Usv::new(UsvParams::default()).unwrap(), Vector6::zeros());
        let reduced = Body::UavReduced {
            model: ReducedQuadrotor::new(QuadrotorParams::default()).unwrap(),
            state: Vector6::zeros(),
        };
        let full = Body::UavFull {
            model: Quadrotor::new(QuadrotorParams::default(), AttitudeGains::default()).unwrap(),
            state: SVector::zeros(),
        };
        let values = [
            0.5,
            -RUNAWAY,
            RUNAWAY,
            RUNAWAY * (1.0 + f64::EPSILON),
            f64::NEG_INFINITY,
        ];
        let mut checked = 0;
        for body in [usv, reduced, full] {
            let len = match &body {
                Body::Usv { .. } | Body::UavReduced { .. } => 6,
                Body::UavFull { .. } => 12,
            };
            for k in 0..len {
                for v in values.into_iter().chain([f64::NAN]) {
                    let mut b = body.clone();
                    match &mut b {
                        Body::Usv { state, .. } | Body::UavReduced { state, .. } => state[k] = v,
                        Body::UavFull { state, .. } => state[k] = v,
                    }
                    assert_eq!(b.is_sound(), b.fault().is_none(), "component {k} = {v}");
                    assert_eq!(b.is_sound(), v.abs() <= RUNAWAY, "component {k} = {v}");
                    checked += 1;
                }
            }
        }
        assert_eq!(checked, 24 * 6);
    }
}
