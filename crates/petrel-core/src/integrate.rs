//! Fixed-step integration.
//!
//! The controllers in Petrel are sampled: the input is held between samples (zero-order hold),
//! so an adaptive solver would restart at every sample anyway. A classical fourth-order
//! Runge–Kutta step over a fixed-size `SVector` is cheap, allocation-free and exactly
//! reproducible.

use nalgebra::SVector;

/// One classical RK4 step of `ẋ = f(t, x)` from `(t, x)` over `dt`.
pub fn rk4_step<const N: usize>(
    mut f: impl FnMut(f64, &SVector<f64, N>) -> SVector<f64, N>,
    t: f64,
    x: &SVector<f64, N>,
    dt: f64,
) -> SVector<f64, N> {
    let k1 = f(t, x);
    rk4_step_from(f, t, x, k1, dt)
}

/// [`rk4_step`] with its first stage `k1 = f(t, x)` already known: for a caller that shares
/// work between that stage and what it computed at `x` before (a USV's heading sine and
/// cosine). The result is the same, bit for bit.
pub fn rk4_step_from<const N: usize>(
    mut f: impl FnMut(f64, &SVector<f64, N>) -> SVector<f64, N>,
    t: f64,
    x: &SVector<f64, N>,
    k1: SVector<f64, N>,
    dt: f64,
) -> SVector<f64, N> {
    let h = 0.5 * dt;
    let k2 = f(t + h, &(x + k1 * h));
    let k3 = f(t + h, &(x + k2 * h));
    let k4 = f(t + dt, &(x + k3 * dt));
    x + (k1 + (k2 + k3) * 2.0 + k4) * (dt / 6.0)
}

/// Advances `ẋ = f(t, x)` over one control period `period` in `substeps` equal RK4 steps.
/// The caller holds its input fixed inside `f` (zero-order hold). `substeps == 0` is treated
/// as 1.
pub fn zoh_advance<const N: usize>(
    mut f: impl FnMut(f64, &SVector<f64, N>) -> SVector<f64, N>,
    t: f64,
    x: &SVector<f64, N>,
    period: f64,
    substeps: usize,
) -> SVector<f64, N> {
    let n = substeps.max(1);
    let dt = period / n as f64;
    let mut state = *x;
    for k in 0..n {
        state = rk4_step(&mut f, t + k as f64 * dt, &state, dt);
    }
    state
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector1;

    fn global_error(dt: f64) -> f64 {
        let lambda = -1.3;
        let steps = (2.0 / dt).round() as usize;
        let mut x = Vector1::new(1.0);
        for k in 0..steps {
            x = rk4_step(|_, x| x * lambda, k as f64 * dt, &x, dt);
        }
        (x[0] - (lambda * 2.0_f64).exp()).abs()
    }

    #[test]
    fn rk4_is_fourth_order() {
        let e1 = global_error(0.1);
        let e2 = global_error(0.05);
        let ratio = e1 / e2;
        assert!(
            (14.0..18.0).contains(&ratio),
            "error ratio {ratio}, expected about 16"
        );
    }

    #[test]
    fn zoh_matches_repeated_steps_and_uses_time() {
        // ẋ = t has x(1) = 1/2 exactly for RK4 (polynomial of degree 1 in t).
        let x = zoh_advance(|t, _| Vector1::new(t), 0.0, &Vector1::new(0.0), 1.0, 7);
        approx::assert_relative_eq!(x[0], 0.5, epsilon = 1e-14);
    }
}
