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

mod directed;
mod symmetric;

use crate::gains::{check_gains, validate_gains};
use crate::{CommGraph, GraphError, GraphKind};
use directed::directed_extremes;
use faer::sparse::Triplet;
use symmetric::symmetric_extremes;

/// The relative width the sparse path aims for on each eigenvalue (1e-6).
pub const TOLERANCE: f64 = 1e-6;

/// Up to this many agents [`Strategy::Auto`] takes the dense path, which gives every
/// eigenvalue exactly. The sparse path is faster at every size (the `check_paths`
/// benchmarks), so the dense path is kept only while it costs under a millisecond.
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
