//! The extreme eigenvalues of a symmetric L̃, certified: sparse Cholesky factorisations
//! (faer) for inertia tests, and Lanczos with full reorthogonalisation for the largest.

use super::{Interval, MAX_ITERATIONS, TOLERANCE, factor_error};
use crate::{CommGraph, GraphError};
use faer::Side;
use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Llt, SymbolicLlt};
use faer::sparse::{SparseColMat, Triplet};
use nalgebra::{DMatrix, SymmetricEigen};

pub(super) fn sparse(
    n: usize,
    t: &[Triplet<usize, usize, f64>],
) -> Result<SparseColMat<usize, f64>, GraphError> {
    SparseColMat::try_new_from_triplets(n, n, t).map_err(|e| factor_error("sparse L + B", e))
}

/// Whether the symmetric matrix with these entries is positive definite (its Cholesky
/// factorisation succeeds), reusing the symbolic factorisation of L̃.
pub(super) fn is_positive_definite(
    symbolic: &SymbolicLlt<usize>,
    n: usize,
    t: &[Triplet<usize, usize, f64>],
) -> Result<bool, GraphError> {
    let m = sparse(n, t)?;
    Ok(Llt::try_new_with_symbolic(symbolic.clone(), m.as_ref(), Side::Lower).is_ok())
}

/// λ_min and λ_max of a symmetric L̃ (see the module docs).
pub(super) fn symmetric_extremes(g: &CommGraph) -> Result<(Interval, Interval), GraphError> {
    let n = g.len();
    let all: Vec<usize> = (0..n).collect();
    let a = sparse(n, &g.shifted_triplets(0.0, 1.0, &all))?;
    let symbolic = SymbolicLlt::try_new(a.symbolic(), Side::Lower)
        .map_err(|e| factor_error("symbolic Cholesky of L + B", e))?;
    let llt = Llt::try_new_with_symbolic(symbolic.clone(), a.as_ref(), Side::Lower)
        .map_err(|e| factor_error("L + B is not positive definite: Cholesky", e))?;
    let apply = |x: &[f64], y: &mut [f64]| {
        for (i, yi) in y.iter_mut().enumerate() {
            *yi = (g.degree(i) + g.leader_weight(i)) * x[i]
                - g.neighbours(i).map(|(j, w)| w * x[j]).sum::<f64>();
        }
    };
    let rayleigh = |v: &[f64]| {
        let mut av = vec![0.0; n];
        apply(v, &mut av);
        dot(v, &av) / dot(v, v)
    };

    // λ_min: the largest eigenvalue of L̃⁻¹.
    let solve = |x: &[f64], y: &mut [f64]| {
        let mut col = faer::Mat::from_fn(n, 1, |i, _| x[i]);
        llt.solve_in_place(col.as_mut());
        for (i, yi) in y.iter_mut().enumerate() {
            *yi = col[(i, 0)];
        }
    };
    let y = lanczos_largest(n, solve, 0x5eed_0001)?;
    let q = rayleigh(&y).max(0.0);
    let mut width = TOLERANCE;
    let min = loop {
        let sigma = q * (1.0 - width);
        if sigma <= 0.0 {
            break Interval {
                lower: 0.0,
                upper: q,
            };
        }
        if is_positive_definite(&symbolic, n, &g.shifted_triplets(sigma, 1.0, &all))? {
            break Interval {
                lower: sigma,
                upper: q,
            };
        }
        width *= 4.0;
    };

    // λ_max.
    let y = lanczos_largest(n, apply, 0x5eed_0002)?;
    let q = rayleigh(&y);
    let gershgorin = (0..n)
        .map(|i| 2.0 * g.degree(i) + g.leader_weight(i))
        .fold(0.0, f64::max);
    let mut width = TOLERANCE;
    let max = loop {
        let sigma = q * (1.0 + width);
        if sigma >= gershgorin {
            break Interval {
                lower: q,
                upper: gershgorin.max(q),
            };
        }
        if is_positive_definite(&symbolic, n, &g.shifted_triplets(sigma, -1.0, &all))? {
            break Interval {
                lower: q,
                upper: sigma,
            };
        }
        width *= 4.0;
    };
    Ok((min, max))
}

pub(super) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(a, b)| a * b).sum()
}

pub(super) fn normalise(v: &mut [f64]) -> f64 {
    let norm = dot(v, v).sqrt();
    if norm > 0.0 {
        for x in v.iter_mut() {
            *x /= norm;
        }
    }
    norm
}

/// The Ritz vector of the largest eigenvalue of the symmetric positive semi-definite operator
/// `apply` on ℝⁿ, by Lanczos with full reorthogonalisation, stopped when the residual
/// estimate falls below 1e-10 of the Ritz value. The start vector is seeded, so results are
/// reproducible.
pub(super) fn lanczos_largest(
    n: usize,
    mut apply: impl FnMut(&[f64], &mut [f64]),
    seed: u64,
) -> Result<Vec<f64>, GraphError> {
    let mut rng = petrel_core::rng::SplitMix64::new(seed);
    let mut v: Vec<f64> = (0..n).map(|_| rng.uniform(0.5, 1.5)).collect();
    normalise(&mut v);
    let m_max = MAX_ITERATIONS.min(n);
    let mut basis: Vec<Vec<f64>> = Vec::with_capacity(m_max);
    let (mut alpha, mut beta) = (Vec::with_capacity(m_max), Vec::with_capacity(m_max));
    let mut w = vec![0.0; n];
    loop {
        apply(&v, &mut w);
        let a = dot(&v, &w);
        basis.push(std::mem::take(&mut v));
        // Full reorthogonalisation, twice ("twice is enough"), subsumes the three-term
        // recurrence and keeps the basis orthonormal to working precision.
        for _ in 0..2 {
            for b in &basis {
                let c = dot(b, &w);
                w.iter_mut().zip(b).for_each(|(wi, bi)| *wi -= c * bi);
            }
        }
        alpha.push(a);
        let b = normalise(&mut w);
        let m = basis.len();
        let done = m == m_max || b <= 1e-14 * a.abs().max(1e-300);
        if done || m % 8 == 0 {
            let t = DMatrix::from_fn(m, m, |i, j| {
                if i == j {
                    alpha[i]
                } else if i + 1 == j {
                    beta[i]
                } else if j + 1 == i {
                    beta[j]
                } else {
                    0.0
                }
            });
            let eig = SymmetricEigen::new(t);
            let (k, theta) = eig
                .eigenvalues
                .iter()
                .copied()
                .enumerate()
                .max_by(|x, y| x.1.total_cmp(&y.1))
                .ok_or_else(|| GraphError::Eigen("empty Lanczos basis".into()))?;
            let s = eig.eigenvectors.column(k);
            if done || (b * s[m - 1]).abs() <= 1e-10 * theta.abs() {
                let mut y = vec![0.0; n];
                for (bi, si) in basis.iter().zip(s.iter()) {
                    y.iter_mut().zip(bi).for_each(|(yi, x)| *yi += si * x);
                }
                normalise(&mut y);
                return Ok(y);
            }
        }
        beta.push(b);
        v = std::mem::replace(&mut w, vec![0.0; n]);
    }
}
