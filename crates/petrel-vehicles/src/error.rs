//! Errors of parameter validation.

use petrel_core::param::ParamError;

/// A parameter set that does not describe a physical vehicle.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum VehicleError {
    /// A parameter outside its domain: a mass, inertia or gain that is not positive, a
    /// damping or drag coefficient that is negative (it would pump energy in), or a value
    /// that is not finite.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// The hand-point distance is so small that G(ψ) is (nearly) singular: det G = L/(m_u m_r).
    #[error(
        "hand-point distance l must satisfy |l| >= {min} m so that G is invertible, got {value}"
    )]
    HandPointTooSmall {
        /// The offending value (m).
        value: f64,
        /// The smallest accepted |L| (m).
        min: f64,
    },
    /// A hull wider than it is long.
    #[error("beam must not exceed the hull's length {length} m, got {beam}")]
    BeamExceedsLength {
        /// The beam (m).
        beam: f64,
        /// The length (m).
        length: f64,
    },
}

impl VehicleError {
    /// The name of the parameter at fault.
    pub fn field(&self) -> &'static str {
        match self {
            Self::Param(e) => e.field(),
            Self::HandPointTooSmall { .. } => "l",
            Self::BeamExceedsLength { .. } => "beam",
        }
    }
}
