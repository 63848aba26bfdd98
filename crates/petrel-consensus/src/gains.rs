//! Part B of the paper: the Lyapunov function V₁ of (40), the gain condition of (43)–(46) and
//! the ultimate bound (47).
//!
//! With x̄₁ = x₁ − x_l − δ and x̄₂ = x₂ − x_l' stacked over agents, the errors are e₁ = L̃x̄₁,
//! e₂ = L̃x̄₂ and V₁ = ½ Z̄ᵀ(P ⊗ I_m)Z̄ with P = [[2L̃, L̃], [L̃, L̃]] (positive definite iff
//! L̃ is, by a Schur complement). Under the law (24) with exact F̂, and Young's inequality with
//! constants ζ_i on the leader's acceleration |F_l| ≤ α_l,
//!
//! ```text
//! V̇₁ ≤ −Z̄ᵀ((Θ_ρ − Ξ) ⊗ I)Z̄ + Δ,  Θ_ρ = [[L̃RL̃, L̃RL̃], [L̃RL̃, L̃RL̃]],  Ξ = [[0, L̃], [L̃, L̃]],
//! R = diag(ρ_i),  ρ_i = k_i − ζ_i,  Δ = Σ α_l²/(4ζ_i).
//! ```
//!
//! The paper's sufficient condition ρ > (λ_max(Ξ) + ½𝔖λ_max(P))/λ_min(Θ) divides by
//! λ_min(Θ), which is 0 (Θ has the null space x̄₂ = −x̄₁), so it can never be met. Petrel
//! checks the condition it stands for directly: Θ_ρ − Ξ positive definite. Then
//! V̇₁ ≤ −𝔖V₁ + Δ with 𝔖 = 2λ_min(Θ_ρ − Ξ)/λ_max(P), and (47) follows.

use crate::graph::symmetric_eigenvalues;
use crate::{CommGraph, GraphError, GraphKind};
use nalgebra::DMatrix;
use petrel_core::Vec2;

/// The matrix P of (40) (2n × 2n).
pub fn p_matrix(graph: &CommGraph) -> DMatrix<f64> {
    let l = graph.l_plus_b();
    let n = graph.len();
    let mut p = DMatrix::zeros(2 * n, 2 * n);
    p.view_mut((0, 0), (n, n)).copy_from(&(&l * 2.0));
    p.view_mut((0, n), (n, n)).copy_from(&l);
    p.view_mut((n, 0), (n, n)).copy_from(&l);
    p.view_mut((n, n), (n, n)).copy_from(&l);
    p
}

/// V₁ of (40) from the formation errors x̄₁, x̄₂ and the consensus errors e₁ = L̃x̄₁, e₂ = L̃x̄₂:
/// V₁ = ½ Σ_i (2 x̄₁ᵢ·e₁ᵢ + 2 x̄₁ᵢ·e₂ᵢ + x̄₂ᵢ·e₂ᵢ). O(agents).
pub fn lyapunov_v1(xbar1: &[Vec2], xbar2: &[Vec2], e1: &[Vec2], e2: &[Vec2]) -> f64 {
    let mut v = 0.0;
    for i in 0..xbar1.len() {
        v += 2.0 * xbar1[i].dot(&e1[i]) + 2.0 * xbar1[i].dot(&e2[i]) + xbar2[i].dot(&e2[i]);
    }
    0.5 * v
}

/// The outcome of the gain check.
#[derive(Debug, Clone, PartialEq)]
pub struct GainCheck {
    /// ρ_i = k_i − ζ_i.
    pub rho: Vec<f64>,
    /// λ_min(Θ_ρ − Ξ); the condition holds when it is positive.
    pub lambda_min: f64,
    /// Whether the gains satisfy the condition (all ρ_i > 0 and Θ_ρ − Ξ positive definite).
    pub satisfied: bool,
    /// λ_max(P).
    pub p_max: f64,
    /// The decay rate 𝔖 = 2λ_min(Θ_ρ − Ξ)/λ_max(P) of (46) (1/s); 0 when not satisfied.
    pub decay_rate: f64,
    /// Δ = Σ α_l²/(4ζ_i) of (45) (m²/s⁴ scale).
    pub delta: f64,
}

impl GainCheck {
    /// The right-hand side of (47): V₁(0)e^{−𝔖t} + (Δ/𝔖)(1 − e^{−𝔖t}); infinite when the
    /// condition fails.
    pub fn v1_envelope(&self, v1_0: f64, t: f64) -> f64 {
        if !self.satisfied {
            return f64::INFINITY;
        }
        let decay = (-self.decay_rate * t).exp();
        v1_0 * decay + self.delta / self.decay_rate * (1.0 - decay)
    }
}

/// Checks gains `k` (1/s², one per agent) with Young constants `zeta` (ζ_i > 0, one per
/// agent) against the condition of (43)–(46), for a leader acceleration bound `alpha_l`
/// (m/s², Assumption 1).
///
/// # Errors
/// A directed graph (the derivation needs a symmetric L̃), slices of the wrong length,
/// non-finite or non-positive entries, or an eigenvalue failure.
pub fn check_gains(
    graph: &CommGraph,
    k: &[f64],
    zeta: &[f64],
    alpha_l: f64,
) -> Result<GainCheck, GraphError> {
    let n = graph.len();
    if graph.kind() != GraphKind::Undirected {
        return Err(GraphError::Gains {
            what: "graph",
            detail: "the Lyapunov argument of (40)-(47) needs an undirected graph".into(),
        });
    }
    validate_gains(n, k, zeta)?;
    if !(alpha_l.is_finite() && alpha_l >= 0.0) {
        return Err(GraphError::Gains {
            what: "alpha_l",
            detail: format!("must be finite and non-negative, got {alpha_l}"),
        });
    }
    let rho: Vec<f64> = k.iter().zip(zeta).map(|(k, z)| k - z).collect();
    let l = graph.l_plus_b();
    let r = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&rho));
    let lrl = &l * r * &l;
    let mut m = DMatrix::zeros(2 * n, 2 * n);
    m.view_mut((0, 0), (n, n)).copy_from(&lrl);
    m.view_mut((0, n), (n, n)).copy_from(&(&lrl - &l));
    m.view_mut((n, 0), (n, n)).copy_from(&(&lrl - &l));
    m.view_mut((n, n), (n, n)).copy_from(&(&lrl - &l));
    let lambda_min = symmetric_eigenvalues(&m)?[0];
    let p_max = *symmetric_eigenvalues(&p_matrix(graph))?
        .last()
        .unwrap_or(&0.0);
    let satisfied = lambda_min > 0.0 && rho.iter().all(|&r| r > 0.0);
    let decay_rate = if satisfied {
        2.0 * lambda_min / p_max
    } else {
        0.0
    };
    let delta = zeta.iter().map(|z| alpha_l * alpha_l / (4.0 * z)).sum();
    Ok(GainCheck {
        rho,
        lambda_min,
        satisfied,
        p_max,
        decay_rate,
        delta,
    })
}

/// One positive, finite gain `k` and Young constant `zeta` per agent of an `n`-agent team.
pub(crate) fn validate_gains(n: usize, k: &[f64], zeta: &[f64]) -> Result<(), GraphError> {
    for (what, v) in [("gains k", k), ("Young constants zeta", zeta)] {
        if v.len() != n {
            return Err(GraphError::Gains {
                what,
                detail: format!("expected {n} entries, got {}", v.len()),
            });
        }
        if let Some((i, x)) = v
            .iter()
            .enumerate()
            .find(|(_, x)| !(x.is_finite() && **x > 0.0))
        {
            return Err(GraphError::Gains {
                what,
                detail: format!("entry {i} must be positive and finite, got {x}"),
            });
        }
    }
    Ok(())
}
