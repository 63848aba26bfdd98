//! Errors of parameter validation.

/// A parameter set that does not describe a physical vehicle.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum VehicleError {
    /// A parameter is NaN or infinite.
    #[error("{field} must be finite, got {value}")]
    NotFinite {
        /// The parameter's name.
        field: &'static str,
        /// The offending value.
        value: f64,
    },
    /// A mass, inertia or gain that must be strictly positive is not.
    #[error("{field} must be positive, got {value}")]
    NotPositive {
        /// The parameter's name.
        field: &'static str,
        /// The offending value.
        value: f64,
    },
    /// A damping or drag coefficient is negative (it would pump energy into the vehicle).
    #[error("{field} must be non-negative, got {value}")]
    Negative {
        /// The parameter's name.
        field: &'static str,
        /// The offending value.
        value: f64,
    },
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
            Self::NotFinite { field, .. }
            | Self::NotPositive { field, .. }
            | Self::Negative { field, .. } => field,
            Self::HandPointTooSmall { .. } => "l",
            Self::BeamExceedsLength { .. } => "beam",
        }
    }
}

/// Checks finiteness, then positivity, of named fields.
pub(crate) fn positive(fields: &[(&'static str, f64)]) -> Result<(), VehicleError> {
    for &(field, value) in fields {
        finite(field, value)?;
        if value <= 0.0 {
            return Err(VehicleError::NotPositive { field, value });
        }
    }
    Ok(())
}

/// Checks finiteness, then non-negativity, of named fields.
pub(crate) fn non_negative(fields: &[(&'static str, f64)]) -> Result<(), VehicleError> {
    for &(field, value) in fields {
        finite(field, value)?;
        if value < 0.0 {
            return Err(VehicleError::Negative { field, value });
        }
    }
    Ok(())
}

pub(crate) fn finite(field: &'static str, value: f64) -> Result<(), VehicleError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(VehicleError::NotFinite { field, value })
    }
}
