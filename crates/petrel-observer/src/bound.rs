//! Part A of the paper: the observer error bound (38) from the Lyapunov equation (39).

use crate::{EsoParams, ObserverError};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

/// Solves the continuous Lyapunov equation AᵀP + PA + Q = 0 for P, for any square A, in
/// Kronecker form: (I ⊗ Aᵀ + Aᵀ ⊗ I) vec(P) = −vec(Q). O(n⁶): meant for small n (3 here).
///
/// # Errors
/// When the Kronecker system is singular (A has eigenvalues λᵢ + λⱼ = 0).
pub fn solve_lyapunov(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<DMatrix<f64>, ObserverError> {
    let n = a.nrows();
    let at = a.transpose();
    let eye = DMatrix::<f64>::identity(n, n);
    let k = eye.kronecker(&at) + at.kronecker(&eye);
    let rhs = -DVector::from_column_slice(q.as_slice());
    let vec_p = k.lu().solve(&rhs).ok_or_else(|| ObserverError::Lyapunov {
        reason: "the Kronecker system is singular (A has eigenvalues summing to zero)".into(),
    })?;
    let p = DMatrix::from_column_slice(n, n, vec_p.as_slice());
    // Symmetrise away rounding.
    Ok((&p + p.transpose()) * 0.5)
}

/// The ESO error bound of Part A for given gains and weighting Q.
///
/// With η = [(x₁ − x̂₁)/ε², (x₂ − x̂₂)/ε, F − F̂] (per axis) and V₀ = ε ηᵀPη,
/// V̇₀ ≤ −λ_min(Q)‖η‖² + 2ε‖PB̄‖‖η‖|Ḟ| (37), so V̇₀ < 0 outside the ball of radius
/// r = 2ε|Ḟ|‖PB̄‖/λ_min(Q) — the paper's (38). A trajectory that leaves a ball does not
/// immediately return to it, so the *ultimate* bound is the smallest level set of V₀ containing
/// the ball: ‖η‖ ≤ r·√(λ_max(P)/λ_min(P)). [`EsoBound::ultimate`] returns that rigorous bound;
/// [`EsoBound::radius_38`] the paper's r.
#[derive(Debug, Clone, PartialEq)]
pub struct EsoBound {
    /// P of (39), symmetric positive definite.
    pub p: Matrix3<f64>,
    /// The weighting Q of (39).
    pub q: Matrix3<f64>,
    /// ε of the gains (s).
    pub epsilon: f64,
    /// ‖P B̄‖ with B̄ = [0, 0, 1]ᵀ.
    pub p_b_norm: f64,
    /// λ_min(Q).
    pub q_min: f64,
    /// λ_min(P).
    pub p_min: f64,
    /// λ_max(P).
    pub p_max: f64,
}

impl EsoBound {
    /// Solves (39) for Ā of (21) built from `params` and weighting `q` (symmetric positive
    /// definite).
    ///
    /// # Errors
    /// Invalid gains, or a Q or P that is not symmetric positive definite.
    pub fn new(params: &EsoParams, q: &Matrix3<f64>) -> Result<Self, ObserverError> {
        params.validate()?;
        if !q.iter().all(|x| x.is_finite()) {
            return Err(ObserverError::Lyapunov {
                reason: "Q must be finite".into(),
            });
        }
        let q_eigs = q.symmetric_eigenvalues();
        let q_min = q_eigs.min();
        if (q - q.transpose()).amax() > 1e-12 * q.amax() || q_min <= 0.0 {
            return Err(ObserverError::Lyapunov {
                reason: format!(
                    "Q must be symmetric positive definite, smallest eigenvalue {q_min}"
                ),
            });
        }
        let a = params.a_bar();
        let a_dyn = DMatrix::from_column_slice(3, 3, a.as_slice());
        let q_dyn = DMatrix::from_column_slice(3, 3, q.as_slice());
        let p_dyn = solve_lyapunov(&a_dyn, &q_dyn)?;
        let p = Matrix3::from_column_slice(p_dyn.as_slice());
        if !p.iter().all(|x| x.is_finite()) {
            return Err(ObserverError::Lyapunov {
                reason: "P overflows: the gains are too extreme".into(),
            });
        }
        let p_eigs = p.symmetric_eigenvalues();
        let (p_min, p_max) = (p_eigs.min(), p_eigs.max());
        if p_min <= 0.0 {
            return Err(ObserverError::Lyapunov {
                reason: format!("P is not positive definite, smallest eigenvalue {p_min}"),
            });
        }
        Ok(Self {
            p,
            q: *q,
            epsilon: params.epsilon,
            p_b_norm: (p * Vector3::z()).norm(),
            q_min,
            p_min,
            p_max,
        })
    }

    /// The residual ‖ĀᵀP + PĀ + Q‖ (Frobenius) for the gains it was built from.
    pub fn residual(&self, params: &EsoParams) -> f64 {
        let a = params.a_bar();
        (a.transpose() * self.p + self.p * a + self.q).norm()
    }

    /// The paper's (38): r = 2ε|Ḟ|‖PB̄‖/λ_min(Q), for |Ḟ| ≤ `f_dot_max` (m/s³).
    pub fn radius_38(&self, f_dot_max: f64) -> f64 {
        2.0 * self.epsilon * f_dot_max * self.p_b_norm / self.q_min
    }

    /// The rigorous ultimate bound on ‖η‖, and so on |F − F̂| per axis (m/s²):
    /// r·√(λ_max(P)/λ_min(P)).
    pub fn ultimate(&self, f_dot_max: f64) -> f64 {
        self.radius_38(f_dot_max) * (self.p_max / self.p_min).sqrt()
    }

    /// The bound for the sampled observer ([`crate::Eso`]) at period `dt` (s): Euler's model
    /// x⁺ = x + x₂dt misses the ½ẍdt² of the exact increment, so the sampled ESO tracks
    /// F + ½dt(Ḟ + d(G·u)/dt) instead of F. The bound adds that offset to [`Self::ultimate`];
    /// `input_rate_max` bounds |d(G·u)/dt| (m/s³). First order in dt.
    pub fn sampled(&self, f_dot_max: f64, input_rate_max: f64, dt: f64) -> f64 {
        self.ultimate(f_dot_max) + 0.5 * dt * (f_dot_max + input_rate_max)
    }
}
