//! Altitude control of the UAV (Section 3.2 and Part D of the paper).
//!
//! * [`AltitudeController`]: altitude state and reference → vertical control force u_az (N).
//! * [`AdaptiveFuzzyAltitude`]: the adaptive law (28)–(33): errors e_zp, e_zv, virtual
//!   control ζ = −k_ζ e_zp, control (30), adaptive laws (31)–(32) for κ̂₁₁, κ̂₁₂ and the
//!   projection (33) keeping Ĥ_az in [H_min, H_max]; fuzzy basis [`FuzzyBasis`].
//! * [`PdAltitude`]: PD with gravity compensation, the baseline.
//! * [`Reference`]: c_p(t) with c_v = ċ_p and ċ_v (constant, smooth step, ramp).
//!
//! ```
//! use petrel_altitude::{AdaptiveAltitudeParams, AdaptiveFuzzyAltitude, AltitudeController, AltitudeState, Reference};
//! let mut law = AdaptiveFuzzyAltitude::new(AdaptiveAltitudeParams::default()).unwrap();
//! let r = Reference::Constant { altitude: 10.0 }.at(0.0);
//! // At the reference and at rest the law asks for about the hover force m·g = 19.6 N.
//! let u = law.control(&AltitudeState { z: 10.0, vz: 0.0 }, &r, 0.01);
//! assert!((u - 19.6).abs() < 1e-9);
//! ```
//!
//! More: `cargo run -p petrel-altitude --example adaptive_altitude`.

use petrel_core::param::ParamError;

mod adaptive;
mod reference;

pub use adaptive::{
    AdaptiveAltitudeParams, AdaptiveFuzzyAltitude, FuzzyBasis, PdAltitude, PdParams,
};
pub use reference::{AltitudeReference, Reference};

/// The vertical state of the UAV.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AltitudeState {
    /// Altitude p_az (m, z up).
    pub z: f64,
    /// Vertical speed v_az (m/s).
    pub vz: f64,
}

/// An altitude law: state and reference → the vertical force u_az (N) of (3), held for `dt`.
pub trait AltitudeController {
    /// The vertical control for one period of `dt` seconds; adaptive states advance by `dt`.
    fn control(&mut self, state: &AltitudeState, reference: &AltitudeReference, dt: f64) -> f64;
}

/// Invalid altitude-law parameters.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AltitudeError {
    /// A parameter outside its domain (not finite, not positive, or negative).
    #[error(transparent)]
    Param(#[from] ParamError),
    /// The projection bounds are out of order or the initial estimate is outside them.
    #[error(
        "need 0 < h_min < h_max and h_min <= h0 <= h_max, got h_min = {h_min}, h_max = {h_max}, h0 = {h0}"
    )]
    Bounds {
        /// H_min.
        h_min: f64,
        /// H_max.
        h_max: f64,
        /// Ĥ(0).
        h0: f64,
    },
    /// The fuzzy basis has no centres.
    #[error("the fuzzy basis needs at least one centre on each axis")]
    EmptyBasis,
    /// A reference is malformed.
    #[error("altitude reference: {0}")]
    Reference(String),
}

impl AltitudeError {
    /// The name of the parameter at fault.
    pub fn field(&self) -> &'static str {
        match self {
            Self::Param(e) => e.field(),
            Self::Bounds { .. } => "h_min",
            Self::EmptyBasis => "basis",
            Self::Reference(_) => "reference",
        }
    }
}
