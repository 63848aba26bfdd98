//! The extreme eigenvalues of a directed graph's L̃, bracketed: its strongly connected
//! blocks, each by Collatz–Wielandt power iteration on a sparse LU factorisation.

use super::symmetric::sparse;
use super::{Interval, MAX_ITERATIONS, TOLERANCE, factor_error};
use crate::{CommGraph, GraphError};
use faer::linalg::solvers::Solve;
use faer::sparse::SparseColMat;
use faer::sparse::linalg::solvers::{Lu, SymbolicLu};

/// λ_min and the largest real part of a directed L̃ (see the module docs).
pub(super) fn directed_extremes(g: &CommGraph) -> Result<(Interval, Interval), GraphError> {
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
pub(super) fn perron_bracket(m: &SparseColMat<usize, f64>) -> Result<Interval, GraphError> {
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
pub(super) fn strongly_connected_components(g: &CommGraph) -> Vec<Vec<usize>> {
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
