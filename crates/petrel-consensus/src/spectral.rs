//! What `check` reports of a team, computed from the sparse structure of L̃ = L + B: its
//! extreme eigenvalues (Theorem 4), and the gain condition of (43)–(46), in time close to
//! linear in the number of links instead of the dense path's O(N³).
//!
//! Every figure is an [`Interval`] that contains the true value, up to rounding:
//!
//! * **Undirected graphs** (L̃ symmetric). A sparse Cholesky factorisation of L̃ succeeds, which
//!   proves L̃ positive definite (Theorem 4). Lanczos with full reorthogonalisation, on L̃⁻¹ for
//!   λ_min and on L̃ for λ_max, gives a Ritz vector y whose Rayleigh quotient q bounds the
//!   eigenvalue from one side (λ_min ≤ q ≤ λ_max). The other side comes from Sylvester's law of
//!   inertia: a Cholesky factorisation of L̃ − σI (or σI − L̃) succeeds only if every eigenvalue
//!   lies above (below) σ. The interval is [σ, q] (or [q, σ]) with σ = q(1 ∓ `tolerance`).
//! * **Directed graphs.** L̃ is a Z-matrix, and a nonsingular M-matrix because the leader
//!   reaches every agent, so its eigenvalue of least real part is real and positive. Permuted
//!   to its strongly connected components, L̃ is block triangular: λ_min is the least of the
//!   blocks' λ_min. A one-agent block's is its diagonal entry; for a larger block B the inverse
//!   B⁻¹ is positive, so power iteration on B⁻¹ (sparse LU solves) brackets its Perron root by
//!   the Collatz–Wielandt bounds min_i (B⁻¹x)_i/x_i ≤ ρ(B⁻¹) ≤ max_i (B⁻¹x)_i/x_i. The largest
//!   real part is bracketed by the blocks' mean diagonals (their traces) and Gershgorin's discs.
//! * **The gain condition** (undirected). Θ_ρ − Ξ is a polynomial in L̃ when the gains are
//!   uniform, so its eigenvalues are those of the 2 × 2 matrices
//!   μ·[[ρμ, ρμ − 1], [ρμ − 1, ρμ − 1]] over the eigenvalues μ of L̃. The smaller one, g_ρ(μ),
//!   is quasi-convex in μ (it falls to a minimum below μ = 1/ρ and rises after), and Θ_ρ grows
//!   with every ρ_i, so with ρ_min ≤ ρ_i ≤ ρ_max, min over μ ∈ [λ_min, λ_max] of g_{ρ_min}(μ) ≤
//!   λ_min(Θ_ρ − Ξ) ≤ min(g_{ρ_max}(λ_min), g_{ρ_max}(λ_max)). With uniform gains and the
//!   condition met (ρλ_min > 1) the interval is as tight as λ_min's. Likewise
//!   P = [[2, 1], [1, 1]] ⊗ L̃, so λ_max(P) = λ_max(L̃)(3 + √5)/2.
//!
//! The dense path ([`Strategy::Exact`]) computes the whole spectrum and the 2N × 2N gain
//! matrix; it is the oracle the sparse path is tested against.

use crate::gains::{check_gains, validate_gains};
use crate::{CommGraph, GraphError, GraphKind};
use faer::Side;
use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Llt, Lu, SymbolicLlt, SymbolicLu};
use faer::sparse::{SparseColMat, Triplet};
use nalgebra::{DMatrix, SymmetricEigen};

/// The relative width the sparse path aims for on each eigenvalue (1e-6).
pub const TOLERANCE: f64 = 1e-6;

/// Up to this many agents [`Strategy::Auto`] takes the dense path, which gives every
/// eigenvalue exactly. The sparse path is faster at every size measured (`check_paths`
/// benchmarks: 32 against 46 µs at 8 agents, 0.29 against 0.66 ms at 32, 0.63 against 2.8 ms at
/// 64, 2.7 against 69 ms at 256), so the dense path is kept only while it costs under a
/// millisecond.
pub const DENSE_UP_TO: usize = 32;

/// Most Lanczos steps per eigenvalue, and most power steps per strongly connected block.
const MAX_ITERATIONS: usize = 400;

/// A closed interval that contains a quantity, up to rounding.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    /// Lower end.
    pub lower: f64,
    /// Upper end.
    pub upper: f64,
}

impl Interval {
    /// The interval [v, v].
    pub fn exact(v: f64) -> Self {
        Self { lower: v, upper: v }
    }

    /// The midpoint, the figure to quote.
    pub fn mid(&self) -> f64 {
        0.5 * (self.lower + self.upper)
    }

    /// The width relative to the larger end's magnitude (0 for [0, 0]).
    pub fn relative_width(&self) -> f64 {
        let scale = self.lower.abs().max(self.upper.abs());
        if scale == 0.0 {
            0.0
        } else {
            (self.upper - self.lower) / scale
        }
    }
}

/// How the figures were obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// The full spectrum of dense matrices (faer): exact up to rounding.
    Dense,
    /// Sparse factorisations with Lanczos (undirected) or Collatz–Wielandt power iteration on
    /// strongly connected blocks (directed), certified by inertia or by the bounds themselves.
    Sparse,
}

/// Which path [`CommGraph::analyse`] takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Strategy {
    /// Dense up to [`DENSE_UP_TO`] agents, sparse above.
    Auto,
    /// Always dense (`petrel check --exact`).
    Exact,
    /// Always sparse.
    Sparse,
}

/// Whether a condition holds, given intervals rather than exact numbers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Certainly holds.
    Holds,
    /// Certainly fails.
    Fails,
    /// The interval straddles the threshold: the dense path decides.
    Undecided,
}

impl Verdict {
    /// The verdict on "x > 0" for x in `i`.
    pub fn positive(i: Interval) -> Self {
        if i.lower > 0.0 {
            Self::Holds
        } else if i.upper <= 0.0 {
            Self::Fails
        } else {
            Self::Undecided
        }
    }
}

/// The extreme eigenvalues of L̃ = L + B (real parts for a directed graph).
#[derive(Debug, Clone, PartialEq)]
pub struct Extremes {
    /// The number of eigenvalues (agents).
    pub count: usize,
    /// λ_min.
    pub min: Interval,
    /// λ_max.
    pub max: Interval,
    /// How they were computed.
    pub method: Method,
    /// The whole spectrum, in nondecreasing order, when the dense path ran.
    pub all: Option<Vec<f64>>,
}

/// The gain condition of (43)–(46) for gains k and Young constants ζ.
#[derive(Debug, Clone, PartialEq)]
pub struct GainBounds {
    /// The smallest and largest ρ_i = k_i − ζ_i.
    pub rho: (f64, f64),
    /// λ_min(Θ_ρ − Ξ); the condition holds when it is positive.
    pub lambda_min: Interval,
    /// λ_max(P) of (40).
    pub p_max: Interval,
    /// Whether the condition holds (every ρ_i > 0 and Θ_ρ − Ξ positive definite).
    pub verdict: Verdict,
    /// The guaranteed decay rate 2 λ_min(Θ_ρ − Ξ)/λ_max(P) of (46), from the interval ends
    /// that make it smallest (1/s); 0 unless the condition certainly holds.
    pub decay_rate: f64,
}

/// Everything `check` reports of the graph and gains.
#[derive(Debug, Clone, PartialEq)]
pub struct Analysis {
    /// The extreme eigenvalues of L̃.
    pub extremes: Extremes,
    /// Theorem 4: L̃ positive definite (undirected) or every eigenvalue in the open right
    /// half-plane (directed).
    pub theorem4: Verdict,
    /// The gain condition, for an undirected graph with gains given.
    pub gains: Option<GainBounds>,
}

impl CommGraph {
    /// The extreme eigenvalues of L̃, Theorem 4 and, for an undirected graph with gains `k`
    /// and Young constants `zeta` given, the gain condition of (43)–(46).
    ///
    /// # Errors
    /// Gains of the wrong length or sign (see [`check_gains`]), or a failed factorisation or
    /// eigenvalue iteration.
    pub fn analyse(
        &self,
        strategy: Strategy,
        gains: Option<(&[f64], &[f64])>,
    ) -> Result<Analysis, GraphError> {
        let dense = match strategy {
            Strategy::Auto => self.len() <= DENSE_UP_TO,
            Strategy::Exact => true,
            Strategy::Sparse => false,
        };
        let extremes = if dense {
            let s = self.spectrum()?;
            Extremes {
                count: s.real.len(),
                min: Interval::exact(s.real[0]),
                max: Interval::exact(s.real[s.real.len() - 1]),
                method: Method::Dense,
                all: Some(s.real),
            }
        } else {
            self.sparse_extremes()?
        };
        let theorem4 = Verdict::positive(extremes.min);
        let gains = match (gains, self.kind()) {
            (Some((k, zeta)), GraphKind::Undirected) => Some(if dense {
                let c = check_gains(self, k, zeta, 0.0)?;
                GainBounds {
                    rho: rho_range(&c.rho),
                    lambda_min: Interval::exact(c.lambda_min),
                    p_max: Interval::exact(c.p_max),
                    verdict: if c.satisfied {
                        Verdict::Holds
                    } else {
                        Verdict::Fails
                    },
                    decay_rate: c.decay_rate,
                }
            } else {
                validate_gains(self.len(), k, zeta)?;
                let rho: Vec<f64> = k.iter().zip(zeta).map(|(k, z)| k - z).collect();
                gain_bounds(&extremes, rho_range(&rho))
            }),
            _ => None,
        };
        Ok(Analysis {
            extremes,
            theorem4,
            gains,
        })
    }

    /// The extreme eigenvalues of L̃ from its sparse structure (see the module docs).
    ///
    /// # Errors
    /// When a factorisation fails (L̃ is then not what the graph's checks guarantee).
    pub fn sparse_extremes(&self) -> Result<Extremes, GraphError> {
        let (min, max) = match self.kind() {
            GraphKind::Undirected => symmetric_extremes(self)?,
            GraphKind::Directed => directed_extremes(self)?,
        };
        Ok(Extremes {
            count: self.len(),
            min,
            max,
            method: Method::Sparse,
            all: None,
        })
    }

    /// The entries of `sign`·(L̃ − σI) (σ = `shift`) on the principal submatrix of the agents
    /// with `local[i] != usize::MAX`, agent i becoming row and column `local[i]`.
    fn shifted_triplets(
        &self,
        shift: f64,
        sign: f64,
        local: &[usize],
    ) -> Vec<Triplet<usize, usize, f64>> {
        let mut t = Vec::with_capacity(self.len() + self.link_count());
        for i in 0..self.len() {
            let li = local[i];
            if li == usize::MAX {
                continue;
            }
            t.push(Triplet::new(
                li,
                li,
                sign * (self.degree(i) + self.leader_weight(i) - shift),
            ));
            for (j, w) in self.neighbours(i) {
                if local[j] != usize::MAX {
                    t.push(Triplet::new(li, local[j], -sign * w));
                }
            }
        }
        t
    }
}

fn rho_range(rho: &[f64]) -> (f64, f64) {
    rho.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &r| {
            (lo.min(r), hi.max(r))
        })
}

fn factor_error(what: &str, e: impl std::fmt::Debug) -> GraphError {
    GraphError::Eigen(format!("{what}: {e:?}"))
}

fn sparse(
    n: usize,
    t: &[Triplet<usize, usize, f64>],
) -> Result<SparseColMat<usize, f64>, GraphError> {
    SparseColMat::try_new_from_triplets(n, n, t).map_err(|e| factor_error("sparse L + B", e))
}

/// Whether the symmetric matrix with these entries is positive definite (its Cholesky
/// factorisation succeeds), reusing the symbolic factorisation of L̃.
fn is_positive_definite(
    symbolic: &SymbolicLlt<usize>,
    n: usize,
    t: &[Triplet<usize, usize, f64>],
) -> Result<bool, GraphError> {
    let m = sparse(n, t)?;
    Ok(Llt::try_new_with_symbolic(symbolic.clone(), m.as_ref(), Side::Lower).is_ok())
}

/// λ_min and λ_max of a symmetric L̃ (see the module docs).
fn symmetric_extremes(g: &CommGraph) -> Result<(Interval, Interval), GraphError> {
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

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(a, b)| a * b).sum()
}

fn normalise(v: &mut [f64]) -> f64 {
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
fn lanczos_largest(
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

/// λ_min and the largest real part of a directed L̃ (see the module docs).
fn directed_extremes(g: &CommGraph) -> Result<(Interval, Interval), GraphError> {
    let n = g.len();
    let diag = |i: usize| g.degree(i) + g.leader_weight(i);
    let mut min = Interval::exact(f64::INFINITY);
    let mut max_lower = f64::NEG_INFINITY;
    let mut local = vec![usize::MAX; n];
    for block in strongly_connected_components(g) {
        let trace: f64 = block.iter().map(|&i| diag(i)).sum();
        max_lower = max_lower.max(trace / block.len() as f64);
        let b = if block.len() == 1 {
            Interval::exact(diag(block[0]))
        } else {
            for (k, &i) in block.iter().enumerate() {
                local[i] = k;
            }
            let m = sparse(block.len(), &g.shifted_triplets(0.0, 1.0, &local))?;
            for &i in &block {
                local[i] = usize::MAX;
            }
            perron_bracket(&m)?
        };
        min.lower = min.lower.min(b.lower);
        min.upper = min.upper.min(b.upper);
    }
    // Gershgorin by rows (radius d_i) and by columns (radius Σ_i a_ij).
    let mut col_sum = vec![0.0; n];
    for i in 0..n {
        for (j, w) in g.neighbours(i) {
            col_sum[j] += w;
        }
    }
    let rows = (0..n).map(|i| diag(i) + g.degree(i)).fold(0.0, f64::max);
    let cols = (0..n).map(|i| diag(i) + col_sum[i]).fold(0.0, f64::max);
    Ok((
        min,
        Interval {
            lower: max_lower,
            upper: rows.min(cols),
        },
    ))
}

/// The least eigenvalue of an irreducible nonsingular M-matrix, bracketed by the
/// Collatz–Wielandt bounds of power iteration on its (positive) inverse.
fn perron_bracket(m: &SparseColMat<usize, f64>) -> Result<Interval, GraphError> {
    let n = m.nrows();
    let symbolic = SymbolicLu::try_new(m.symbolic())
        .map_err(|e| factor_error("symbolic LU of a block of L + B", e))?;
    let lu = Lu::try_new_with_symbolic(symbolic, m.as_ref())
        .map_err(|e| factor_error("LU of a block of L + B", e))?;
    let mut x = vec![1.0; n];
    let mut best = Interval {
        lower: 0.0,
        upper: f64::INFINITY,
    };
    for _ in 0..MAX_ITERATIONS {
        let mut col = faer::Mat::from_fn(n, 1, |i, _| x[i]);
        lu.solve_in_place(col.as_mut());
        let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
        for (i, xi) in x.iter().enumerate() {
            let r = col[(i, 0)] / xi;
            lo = lo.min(r);
            hi = hi.max(r);
        }
        // λ = 1/ρ(B⁻¹) ∈ [1/hi, 1/lo]; every iterate's bounds are valid, keep the tightest.
        best.lower = best.lower.max(1.0 / hi);
        best.upper = best.upper.min(1.0 / lo);
        if !(lo > 0.0 && lo.is_finite()) {
            return Err(GraphError::Eigen(
                "power iteration on a block of L + B lost positivity".into(),
            ));
        }
        if best.relative_width() <= TOLERANCE {
            break;
        }
        let scale = (0..n).map(|i| col[(i, 0)]).fold(0.0, f64::max);
        for (i, xi) in x.iter_mut().enumerate() {
            *xi = col[(i, 0)] / scale;
        }
    }
    Ok(best)
}

/// The strongly connected components of the graph "i hears j" (Tarjan's algorithm without
/// recursion, so a 10 000-agent chain does not overflow the stack).
fn strongly_connected_components(g: &CommGraph) -> Vec<Vec<usize>> {
    let n = g.len();
    let mut index = vec![usize::MAX; n];
    let mut low = vec![0; n];
    let mut on_stack = vec![false; n];
    let mut stack = Vec::new();
    let mut components = Vec::new();
    let mut next = 0;
    let cols: Vec<Vec<usize>> = (0..n)
        .map(|i| g.neighbours(i).map(|(j, _)| j).collect())
        .collect();
    for root in 0..n {
        if index[root] != usize::MAX {
            continue;
        }
        // (vertex, position in its neighbour list)
        let mut call = vec![(root, 0usize)];
        index[root] = next;
        low[root] = next;
        next += 1;
        stack.push(root);
        on_stack[root] = true;
        while let Some(&mut (v, ref mut pos)) = call.last_mut() {
            if let Some(&w) = cols[v].get(*pos) {
                *pos += 1;
                if index[w] == usize::MAX {
                    index[w] = next;
                    low[w] = next;
                    next += 1;
                    stack.push(w);
                    on_stack[w] = true;
                    call.push((w, 0));
                } else if on_stack[w] {
                    low[v] = low[v].min(index[w]);
                }
            } else {
                call.pop();
                if let Some(&(parent, _)) = call.last() {
                    low[parent] = low[parent].min(low[v]);
                }
                if low[v] == index[v] {
                    let mut c = Vec::new();
                    while let Some(w) = stack.pop() {
                        on_stack[w] = false;
                        c.push(w);
                        if w == v {
                            break;
                        }
                    }
                    components.push(c);
                }
            }
        }
    }
    components
}

/// g_ρ(μ): the smaller eigenvalue of μ·[[ρμ, ρμ − 1], [ρμ − 1, ρμ − 1]].
fn g_rho(rho: f64, mu: f64) -> f64 {
    let a = rho * mu * mu;
    let b = a - mu;
    0.5 * ((a + b) - ((a - b) * (a - b) + 4.0 * b * b).sqrt())
}

/// The minimum of the quasi-convex g_ρ over [lo, hi], by golden-section search.
fn g_min(rho: f64, lo: f64, hi: f64) -> f64 {
    let phi = 0.5 * (5f64.sqrt() - 1.0);
    let (mut a, mut b) = (lo, hi);
    for _ in 0..200 {
        let c = b - phi * (b - a);
        let d = a + phi * (b - a);
        if g_rho(rho, c) < g_rho(rho, d) {
            b = d;
        } else {
            a = c;
        }
    }
    g_rho(rho, lo)
        .min(g_rho(rho, hi))
        .min(g_rho(rho, 0.5 * (a + b)))
}

/// The gain condition from the extreme eigenvalues of L̃ and the range of ρ_i.
pub fn gain_bounds(e: &Extremes, (rho_min, rho_max): (f64, f64)) -> GainBounds {
    let (mu, mu_max) = (e.min, e.max);
    let upper = g_rho(rho_max, mu.lower)
        .max(g_rho(rho_max, mu.upper))
        .min(g_rho(rho_max, mu_max.lower).max(g_rho(rho_max, mu_max.upper)));
    // With ρ_min λ_min > 1, g_{ρ_min} rises over the whole spectrum: its minimum is at λ_min.
    let lower = if rho_min * mu.lower >= 1.0 {
        g_rho(rho_min, mu.lower)
    } else {
        g_min(rho_min, mu.lower, mu_max.upper)
    };
    let lambda_min = Interval {
        lower: lower.min(upper),
        upper,
    };
    let golden = 0.5 * (3.0 + 5f64.sqrt());
    let p_max = Interval {
        lower: mu_max.lower * golden,
        upper: mu_max.upper * golden,
    };
    let verdict = if rho_min <= 0.0 {
        // Some ρ_i ≤ 0 fails the condition whatever the graph.
        Verdict::Fails
    } else {
        Verdict::positive(lambda_min)
    };
    let decay_rate = if verdict == Verdict::Holds {
        2.0 * lambda_min.lower / p_max.upper
    } else {
        0.0
    };
    GainBounds {
        rho: (rho_min, rho_max),
        lambda_min,
        p_max,
        verdict,
        decay_rate,
    }
}
