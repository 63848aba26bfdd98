//! Extended state observers for the unified model (18): ẋ₁ = x₂, ẋ₂ = F + G u.
//!
//! * [`DisturbanceObserver`]: the capability the formation controller needs — update from the
//!   measured position and the *applied* G·u, read x̂₁, x̂₂ and F̂.
//! * [`Eso`]: the linear ESO of eq. (19), for agents of any dimension `D` (2 in the x-y plane),
//!   discretised by forward Euler (see [`Eso`] for the stability range in ω_o·dt).
//! * [`bound`]: Part A of the paper — the Lyapunov equation (39) for Ā of (21) and the error
//!   bound (38).
//! * [`NoObserver`]: F̂ = 0, the baseline for ablations.
//!
//! ```
//! use petrel_observer::{DisturbanceObserver, Eso, EsoParams};
//! use petrel_core::Vec2;
//! let mut eso = Eso::<2>::new(EsoParams::bandwidth(40.0), 0.01).unwrap();
//! eso.reset(&Vec2::zeros(), &Vec2::zeros());
//! // A constant unknown acceleration of 1 m/s² along x, no input.
//! let (mut x, mut v) = (Vec2::zeros(), Vec2::zeros());
//! for _ in 0..300 {
//!     eso.update(&x, &Vec2::zeros());
//!     v.x += 0.01;
//!     x += v * 0.01;
//! }
//! assert!((eso.lumped().x - 1.0).abs() < 1e-3);
//! ```
//!
//! More: `cargo run -p petrel-observer --example eso_signal`.

pub mod bound;
mod eso;

pub use bound::{EsoBound, solve_lyapunov};
pub use eso::{Eso, EsoParams, NoObserver};

use petrel_core::Vec2;
use petrel_core::param::ParamError;

/// Errors of observer construction and of the bound computation.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ObserverError {
    /// A parameter outside its domain (not finite, not positive, or negative).
    #[error(transparent)]
    Param(#[from] ParamError),
    /// The gains do not make s³ + α₁s² + α₂s + α₃ Hurwitz (Routh: α₁α₂ > α₃).
    #[error(
        "ESO gains are not Hurwitz: need alpha1*alpha2 > alpha3, got {alpha1}*{alpha2} <= {alpha3}"
    )]
    NotHurwitz {
        /// α₁.
        alpha1: f64,
        /// α₂.
        alpha2: f64,
        /// α₃.
        alpha3: f64,
    },
    /// The forward-Euler discretisation is unstable at this step: spectral radius ≥ 1.
    #[error(
        "ESO discretisation unstable at dt = {dt} s: spectral radius {radius} >= 1 (for the bandwidth form this means omega_o*dt = {omega_dt} >= 2)"
    )]
    UnstableDiscretisation {
        /// The control period (s).
        dt: f64,
        /// Spectral radius of the discrete error dynamics.
        radius: f64,
        /// ω_o·dt for the equivalent bandwidth 1/ε.
        omega_dt: f64,
    },
    /// The Lyapunov equation (39) has no symmetric positive definite solution.
    #[error("Lyapunov equation has no positive definite solution: {reason}")]
    Lyapunov {
        /// Why.
        reason: String,
    },
}

impl ObserverError {
    /// The name of the parameter at fault.
    pub fn field(&self) -> &'static str {
        match self {
            Self::Param(e) => e.field(),
            Self::NotHurwitz { .. } => "alpha3",
            Self::UnstableDiscretisation { .. } => "omega_o",
            Self::Lyapunov { .. } => "q",
        }
    }
}

/// An observer of the lumped unknown dynamics F of one agent in the x-y plane. `Send + Sync`:
/// the controller's threads read and update the observers of their agents.
pub trait DisturbanceObserver: Send + Sync {
    /// Initialises the estimates from a first measurement: x̂₁ = `position`, x̂₂ = `velocity`,
    /// F̂ = 0.
    fn reset(&mut self, position: &Vec2, velocity: &Vec2);
    /// Advances one sample period with the measured position x₁ (m) and the *applied*
    /// acceleration G·u (m/s²) that will be held over the period.
    fn update(&mut self, position: &Vec2, applied: &Vec2);
    /// Estimate x̂₁ of the position (m).
    fn position(&self) -> Vec2;
    /// Estimate x̂₂ of the velocity (m/s).
    fn velocity(&self) -> Vec2;
    /// Estimate F̂ of the lumped unknown dynamics (m/s²).
    fn lumped(&self) -> Vec2;
}
