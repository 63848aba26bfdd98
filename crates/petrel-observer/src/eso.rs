//! The linear extended state observer (19) and the no-observer baseline.

use crate::{DisturbanceObserver, ObserverError};
use nalgebra::{Matrix3, SVector};
use petrel_core::Vec2;
use petrel_core::param::{self, ParamError};

/// Gains of the ESO (19): α₁, α₂, α₃ and ε, so that the observer gains are α₁/ε, α₂/ε², α₃/ε³.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct EsoParams {
    /// α₁ (dimensionless). Bandwidth form: 3.
    pub alpha1: f64,
    /// α₂ (dimensionless). Bandwidth form: 3.
    pub alpha2: f64,
    /// α₃ (dimensionless). Bandwidth form: 1.
    pub alpha3: f64,
    /// ε (s). Bandwidth form: 1/ω_o.
    pub epsilon: f64,
}

impl EsoParams {
    /// The bandwidth parameterisation: α = (3, 3, 1), ε = 1/ω_o, which places all three
    /// observer poles at −ω_o (rad/s). The paper does not give ω_o; Petrel's default is 40 rad/s
    /// at a 100 Hz control rate.
    pub fn bandwidth(omega_o: f64) -> Self {
        Self {
            alpha1: 3.0,
            alpha2: 3.0,
            alpha3: 1.0,
            epsilon: 1.0 / omega_o,
        }
    }

    /// The observer gains (α₁/ε, α₂/ε², α₃/ε³) of (19).
    pub fn gains(&self) -> (f64, f64, f64) {
        let e = self.epsilon;
        (
            self.alpha1 / e,
            self.alpha2 / (e * e),
            self.alpha3 / (e * e * e),
        )
    }

    /// Ā of (21): the observer error matrix in the scaled coordinates η.
    pub fn a_bar(&self) -> Matrix3<f64> {
        Matrix3::new(
            -self.alpha1,
            1.0,
            0.0, //
            -self.alpha2,
            0.0,
            1.0, //
            -self.alpha3,
            0.0,
            0.0,
        )
    }

    /// The forward-Euler error dynamics matrix I + dt·A_e over one period, where A_e is the
    /// error matrix of (20) in unscaled coordinates (x₁ − x̂₁, x₂ − x̂₂, F − F̂).
    pub fn discrete_error_matrix(&self, dt: f64) -> Matrix3<f64> {
        let (l1, l2, l3) = self.gains();
        Matrix3::identity()
            + Matrix3::new(
                -l1, 1.0, 0.0, //
                -l2, 0.0, 1.0, //
                -l3, 0.0, 0.0,
            ) * dt
    }

    /// Checks the gains: all positive and finite, Hurwitz (α₁α₂ > α₃).
    ///
    /// # Errors
    /// The first violated rule.
    pub fn validate(&self) -> Result<(), ObserverError> {
        param::positive(&[
            ("alpha1", self.alpha1),
            ("alpha2", self.alpha2),
            ("alpha3", self.alpha3),
            ("epsilon", self.epsilon),
        ])?;
        if self.alpha1 * self.alpha2 <= self.alpha3 {
            return Err(ObserverError::NotHurwitz {
                alpha1: self.alpha1,
                alpha2: self.alpha2,
                alpha3: self.alpha3,
            });
        }
        Ok(())
    }
}

impl Default for EsoParams {
    /// The bandwidth form at ω_o = 40 rad/s.
    fn default() -> Self {
        Self::bandwidth(40.0)
    }
}

/// The linear ESO (19) for a `D`-dimensional agent, one independent observer per axis:
///
/// ```text
/// x̂₁' = x̂₂ + (α₁/ε) k,   x̂₂' = G u + F̂ + (α₂/ε²) k,   F̂' = (α₃/ε³) k,   k = x₁ − x̂₁
/// ```
///
/// **Discretisation.** Forward Euler over the control period dt, with the measurement taken at
/// the start of the period and G·u the input that will be held over it. The observer error
/// then obeys e⁺ = (I + dt·A_e) e + dt·[0, 0, Ḟ]ᵀ. In the bandwidth form A_e has a triple
/// eigenvalue −ω_o, so the discrete eigenvalues are 1 − ω_o·dt: the observer alone is stable
/// for 0 < ω_o·dt < 2 (dead-beat at 1) and [`Eso::new`] refuses a period outside that range.
/// In closed loop, where F̂ is fed back into the input, the usable range is smaller (about
/// ω_o·dt ≤ 1); the default 40 rad/s at 100 Hz gives 0.4. An exact zero-order-hold
/// discretisation that holds the measurement over the step was seen to diverge at ω_o = 40,
/// which is why Euler is the scheme here.
#[derive(Debug, Clone, PartialEq)]
pub struct Eso<const D: usize> {
    params: EsoParams,
    dt: f64,
    gains: (f64, f64, f64),
    x1: SVector<f64, D>,
    x2: SVector<f64, D>,
    f: SVector<f64, D>,
}

impl<const D: usize> Eso<D> {
    /// An ESO with gains `params` sampled every `dt` seconds.
    ///
    /// # Errors
    /// Invalid gains, a non-positive `dt`, or a period at which the discretisation is unstable.
    pub fn new(params: EsoParams, dt: f64) -> Result<Self, ObserverError> {
        params.validate()?;
        if !(dt.is_finite() && dt > 0.0) {
            return Err(ObserverError::Param(ParamError::NotPositive {
                field: "dt",
                value: dt,
            }));
        }
        let m = params.discrete_error_matrix(dt);
        // An overflowing matrix (extreme gains or period) is unstable; eigenvalue iterations
        // on non-finite entries would not terminate.
        let radius = if m.iter().all(|x| x.is_finite()) {
            m.complex_eigenvalues()
                .iter()
                .map(|z| z.norm())
                .fold(0.0, f64::max)
        } else {
            f64::INFINITY
        };
        if radius.is_nan() || radius >= 1.0 {
            return Err(ObserverError::UnstableDiscretisation {
                dt,
                radius,
                omega_dt: dt / params.epsilon,
            });
        }
        Ok(Self {
            params,
            dt,
            gains: params.gains(),
            x1: SVector::zeros(),
            x2: SVector::zeros(),
            f: SVector::zeros(),
        })
    }

    /// The gains.
    pub fn params(&self) -> &EsoParams {
        &self.params
    }

    /// The sample period (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Initialises x̂₁, x̂₂ and sets F̂ = 0.
    pub fn reset_state(&mut self, position: &SVector<f64, D>, velocity: &SVector<f64, D>) {
        self.x1 = *position;
        self.x2 = *velocity;
        self.f = SVector::zeros();
    }

    /// One forward-Euler step of (19) for measurement `y` and applied acceleration `gu`.
    pub fn step(&mut self, y: &SVector<f64, D>, gu: &SVector<f64, D>) {
        let (l1, l2, l3) = self.gains;
        let k = y - self.x1;
        let dt = self.dt;
        let x1 = self.x1 + (self.x2 + k * l1) * dt;
        let x2 = self.x2 + (gu + self.f + k * l2) * dt;
        self.f += k * (l3 * dt);
        self.x1 = x1;
        self.x2 = x2;
    }

    /// The estimates (x̂₁, x̂₂, F̂).
    pub fn estimates(&self) -> (SVector<f64, D>, SVector<f64, D>, SVector<f64, D>) {
        (self.x1, self.x2, self.f)
    }
}

impl DisturbanceObserver for Eso<2> {
    fn reset(&mut self, position: &Vec2, velocity: &Vec2) {
        self.reset_state(position, velocity);
    }

    fn update(&mut self, position: &Vec2, applied: &Vec2) {
        self.step(position, applied);
    }

    fn position(&self) -> Vec2 {
        self.x1
    }

    fn velocity(&self) -> Vec2 {
        self.x2
    }

    fn lumped(&self) -> Vec2 {
        self.f
    }
}

/// No observer: F̂ = 0 always. x̂₁ is the last measurement and x̂₂ its backward difference.
/// The baseline of ablation studies (the formation law then fights F with feedback alone).
#[derive(Debug, Clone, PartialEq)]
pub struct NoObserver {
    dt: f64,
    position: Vec2,
    velocity: Vec2,
}

impl NoObserver {
    /// A no-op observer sampled every `dt` seconds (used for the velocity difference).
    pub fn new(dt: f64) -> Self {
        Self {
            dt,
            position: Vec2::zeros(),
            velocity: Vec2::zeros(),
        }
    }
}

impl DisturbanceObserver for NoObserver {
    fn reset(&mut self, position: &Vec2, velocity: &Vec2) {
        self.position = *position;
        self.velocity = *velocity;
    }

    fn update(&mut self, position: &Vec2, _applied: &Vec2) {
        self.velocity = (position - self.position) / self.dt;
        self.position = *position;
    }

    fn position(&self) -> Vec2 {
        self.position
    }

    fn velocity(&self) -> Vec2 {
        self.velocity
    }

    fn lumped(&self) -> Vec2 {
        Vec2::zeros()
    }
}
