//! `[[agents]]`: a UAV or a USV, its start, formation offset, parameters and limits.

use super::CollisionCriterion;
use crate::offsets::OffsetPath;
use petrel_core::Vec2;
use petrel_vehicles::hull::Hull;
use petrel_vehicles::quadrotor::{AttitudeGains, QuadrotorParams};
use petrel_vehicles::usv::UsvParams;
use serde::Deserialize;

/// `[[agents]]`, in graph order.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum AgentFile {
    /// A quadrotor.
    Uav {
        /// Display name (unique).
        name: String,
        /// Initial position [x, y, z] (m).
        position: [f64; 3],
        /// Initial velocity [ẋ, ẏ, ż] (m/s). Default at rest.
        #[serde(default)]
        velocity: [f64; 3],
        /// Formation offset δ_i (m); where it starts when it moves.
        offset: [f64; 2],
        /// The offset's velocity [vx, vy] (m/s): δ(t) = offset + v·t. Default none (fixed).
        offset_velocity: Option<[f64; 2]>,
        /// The offset's knots [[t, x, y], …] (s, m), times increasing from above 0: δ moves
        /// smoothly from `offset` through each, then holds. Default none (fixed).
        offset_schedule: Option<Vec<[f64; 3]>>,
        /// Formation gain k_i (1/s²). Default `controller.gain`.
        gain: Option<f64>,
        /// Actuator limits (`thrust`, `tilt_deg`). Default none.
        #[serde(default)]
        limits: Limits,
        /// Physical parameters. Default Table 1.
        #[serde(default)]
        params: QuadrotorParams,
        /// Inner attitude loop (full model only).
        #[serde(default)]
        attitude: AttitudeGains,
    },
    /// A surface vessel.
    Usv {
        /// Display name (unique).
        name: String,
        /// Initial hand-point position [x, y] (m), eq. (7).
        position: [f64; 2],
        /// Initial heading, degrees CCW from +x. Default 0.
        #[serde(default)]
        heading_deg: f64,
        /// Initial surge speed u (m/s). Default 0.1 (Assumption 3 asks v ≠ 0).
        #[serde(default = "default_surge")]
        surge: f64,
        /// Initial sway speed v (m/s). Default 0.
        #[serde(default)]
        sway: f64,
        /// Initial yaw rate r (rad/s). Default 0.
        #[serde(default)]
        yaw_rate: f64,
        /// Formation offset δ_i (m); where it starts when it moves.
        offset: [f64; 2],
        /// The offset's velocity [vx, vy] (m/s): δ(t) = offset + v·t. Default none (fixed).
        offset_velocity: Option<[f64; 2]>,
        /// The offset's knots [[t, x, y], …] (s, m), times increasing from above 0: δ moves
        /// smoothly from `offset` through each, then holds. Default none (fixed).
        offset_schedule: Option<Vec<[f64; 3]>>,
        /// Formation gain k_i (1/s²). Default `controller.gain`.
        gain: Option<f64>,
        /// Actuator limits (`tau_u`, `tau_r`). Default none.
        #[serde(default)]
        limits: Limits,
        /// Physical parameters. Default CyberShip II (Table 2).
        #[serde(default)]
        params: UsvParams,
        /// The hull's footprint (`shape`, `length`, `beam`). Default CyberShip II: a capsule
        /// 1.255 m by 0.29 m.
        #[serde(default)]
        hull: Hull,
    },
}

pub use crate::actuators::Limits;

pub(super) fn default_surge() -> f64 {
    0.1
}

impl AgentFile {
    /// The agent's name.
    pub fn name(&self) -> &str {
        match self {
            Self::Uav { name, .. } | Self::Usv { name, .. } => name,
        }
    }

    /// The initial position in the x-y plane (m): a USV's hand point, a UAV's x, y.
    pub fn start_xy(&self) -> [f64; 2] {
        match self {
            Self::Uav { position, .. } => [position[0], position[1]],
            Self::Usv { position, .. } => *position,
        }
    }

    /// The formation offset δ_i (m).
    pub fn offset(&self) -> Vec2 {
        match self {
            Self::Uav { offset, .. } | Self::Usv { offset, .. } => Vec2::from(*offset),
        }
    }

    /// How the offset moves: [`OffsetPath::Fixed`] unless `offset_velocity` or
    /// `offset_schedule` is given (validation refuses both).
    pub fn offset_path(&self) -> OffsetPath {
        let (offset, velocity, schedule) = match self {
            Self::Uav {
                offset,
                offset_velocity,
                offset_schedule,
                ..
            }
            | Self::Usv {
                offset,
                offset_velocity,
                offset_schedule,
                ..
            } => (Vec2::from(*offset), offset_velocity, offset_schedule),
        };
        match (velocity, schedule) {
            (Some(v), _) => OffsetPath::Moving {
                start: offset,
                velocity: Vec2::from(*v),
            },
            (None, Some(knots)) => OffsetPath::Schedule(
                std::iter::once((0.0, offset))
                    .chain(knots.iter().map(|k| (k[0], Vec2::new(k[1], k[2]))))
                    .collect(),
            ),
            (None, None) => OffsetPath::Fixed(offset),
        }
    }

    /// The per-agent gain override.
    pub fn gain(&self) -> Option<f64> {
        match self {
            Self::Uav { gain, .. } | Self::Usv { gain, .. } => *gain,
        }
    }

    /// The actuator limits.
    pub fn limits(&self) -> Limits {
        match self {
            Self::Uav { limits, .. } | Self::Usv { limits, .. } => *limits,
        }
    }

    /// Whether the agent is a UAV.
    pub fn is_uav(&self) -> bool {
        matches!(self, Self::Uav { .. })
    }

    /// The radius about its controlled point that the safety filter keeps clear of any
    /// other's (m): half the collision distance `collision_distance` under the hand-point
    /// criterion and for UAVs, the hull's reach from the hand point under the hull criterion.
    pub fn reach(&self, criterion: CollisionCriterion, collision_distance: f64) -> f64 {
        match (self, criterion) {
            (Self::Usv { hull, params, .. }, CollisionCriterion::Hull) => hull.reach(params.l),
            _ => 0.5 * collision_distance,
        }
    }
}
