//! One agent at one control sample, as the recorder keeps it and the metrics read it.

use petrel_core::{Vec2, Vec3};
use petrel_formation::AgentCommand;

/// One agent at one sample.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AgentSample {
    /// x₁ (m).
    pub position: Vec2,
    /// x₂ (m/s).
    pub velocity: Vec2,
    /// Heading ψ (rad).
    pub heading: f64,
    /// Surge u (m/s), sway v (m/s) and yaw rate r (rad/s), USVs; zero for UAVs.
    pub body_velocity: Vec3,
    /// Altitude (m), UAVs.
    pub z: f64,
    /// Vertical speed (m/s), UAVs.
    pub vz: f64,
    /// Altitude reference c_p (m), UAVs.
    pub z_ref: f64,
    /// Formation tracking error x₁ − x_l − δ (m), x̄₁ of (13).
    pub error: Vec2,
    /// Velocity error x₂ − x_l2 (m/s), x̄₂ of (13).
    pub velocity_error: Vec2,
    /// The controller's command and its terms.
    pub command: AgentCommand,
    /// The x-y input actually applied, after the vehicle's limits.
    pub applied: Vec2,
    /// The vertical force actually applied (UAVs), after the limits (N).
    pub applied_vertical: f64,
    /// Whether a limit acted at this sample.
    pub limited: bool,
    /// The true lumped F (m/s²).
    pub lumped: Vec2,
    /// Hull centre (m), USVs; x-y position for UAVs.
    pub centre: Vec2,
}
