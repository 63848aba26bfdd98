//! The parameter error every law's and model's validation shares: a named value outside
//! its domain, with the checks that find it.
//!
//! ```
//! use petrel_core::param::{self, ParamError};
//! assert_eq!(param::positive(&[("m_u", 25.8), ("l", 0.5)]), Ok(()));
//! let e = param::positive(&[("m_u", -25.8)]).unwrap_err();
//! assert_eq!(e, ParamError::NotPositive { field: "m_u", value: -25.8 });
//! assert_eq!(e.to_string(), "m_u must be positive and finite, got -25.8");
//! ```

/// A named parameter outside its domain.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum ParamError {
    /// A parameter that must be finite is NaN or infinite.
    #[error("{field} must be finite, got {value}")]
    NotFinite {
        /// The parameter's name.
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// A mass, inertia, gain, radius or period that must be positive and finite is not.
    #[error("{field} must be positive and finite, got {value}")]
    NotPositive {
        /// The parameter's name.
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// A damping, drag or gain that must be non-negative and finite is not (negative, it
    /// would pump energy in).
    #[error("{field} must be non-negative and finite, got {value}")]
    Negative {
        /// The parameter's name.
        field: &'static str,
        /// Its value.
        value: f64,
    },
}

impl ParamError {
    /// The name of the parameter at fault.
    pub fn field(&self) -> &'static str {
        match *self {
            Self::NotFinite { field, .. }
            | Self::NotPositive { field, .. }
            | Self::Negative { field, .. } => field,
        }
    }

    /// Its value.
    pub fn value(&self) -> f64 {
        match *self {
            Self::NotFinite { value, .. }
            | Self::NotPositive { value, .. }
            | Self::Negative { value, .. } => value,
        }
    }
}

/// The first of `fields` (name, value) that is NaN or infinite.
///
/// # Errors
/// [`ParamError::NotFinite`] naming it.
pub fn finite(fields: &[(&'static str, f64)]) -> Result<(), ParamError> {
    match fields.iter().find(|(_, v)| !v.is_finite()) {
        Some(&(field, value)) => Err(ParamError::NotFinite { field, value }),
        None => Ok(()),
    }
}

/// The first of `fields` that is not positive and finite.
///
/// # Errors
/// [`ParamError::NotPositive`] naming it.
pub fn positive(fields: &[(&'static str, f64)]) -> Result<(), ParamError> {
    match fields.iter().find(|(_, v)| !(v.is_finite() && *v > 0.0)) {
        Some(&(field, value)) => Err(ParamError::NotPositive { field, value }),
        None => Ok(()),
    }
}

/// The first of `fields` that is not non-negative and finite.
///
/// # Errors
/// [`ParamError::Negative`] naming it.
pub fn non_negative(fields: &[(&'static str, f64)]) -> Result<(), ParamError> {
    match fields.iter().find(|(_, v)| !(v.is_finite() && *v >= 0.0)) {
        Some(&(field, value)) => Err(ParamError::Negative { field, value }),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each check names the first field out of its domain, and only such a field: the
    /// boundaries (0 for positive, −0 and 0 for non-negative), the infinities and NaN.
    #[test]
    fn each_check_names_the_first_field_out_of_its_domain() {
        let cases = [
            (0.5, true, true, true),
            (0.0, true, false, true),
            (-0.0, true, false, true),
            (-1e-300, true, false, false),
            (f64::INFINITY, false, false, false),
            (f64::NEG_INFINITY, false, false, false),
            (f64::NAN, false, false, false),
        ];
        for (v, is_finite, is_positive, is_non_negative) in cases {
            let fields = [("ok", 1.0), ("bad", v), ("later", f64::NAN)];
            let first_bad = |r: Result<(), ParamError>| r.err().map(|e| e.field());
            let expect = |ok: bool| if ok { Some("later") } else { Some("bad") };
            assert_eq!(first_bad(finite(&fields)), expect(is_finite), "finite {v}");
            assert_eq!(
                first_bad(positive(&fields)),
                expect(is_positive),
                "positive {v}"
            );
            assert_eq!(
                first_bad(non_negative(&fields)),
                expect(is_non_negative),
                "non-negative {v}"
            );
        }
        assert_eq!(finite(&[]), Ok(()));
    }
}
