//! The delay margin of the linear consensus part of the formation law.
//!
//! With exact F̂ the law (24) leaves each agent a double integrator driven by the errors
//! (22)–(23), x̄̈ = −K L̃ (x̄ + x̄̇) stacked over agents (K = diag(k_i)). When the whole error
//! an agent acts on is τ old, x̄̈(t) = −K L̃ (x̄ + x̄̇)(t − τ). For an undirected graph K L̃ has
//! real positive eigenvalues μ (it is similar to K^{1/2} L̃ K^{1/2}), and each mode obeys
//! s² + μ(1 + s)e^{−sτ} = 0. Its loop μ(1 + s)e^{−sτ}/s² crosses unit gain once, at
//!
//! ```text
//! ω_c² = (μ² + √(μ⁴ + 4μ²)) / 2,
//! ```
//!
//! with phase atan(ω_c) − ω_cτ − π, so the mode is stable iff τ < atan(ω_c)/ω_c (the Nyquist
//! argument of Olfati-Saber and Murray, "Consensus problems in networks of agents with
//! switching topology and time-delays", IEEE TAC 2004, Theorem 10, there for first-order
//! agents, τ < π/(2λ_max)). atan(ω)/ω falls as ω grows, so the team's margin is that of its
//! largest μ, at most k_max·λ_max(L̃): [`delay_margin`] of that is exact for equal gains and
//! a lower bound otherwise. `docs/paper-deviations.md`.

/// The delay margin τ* (s) of one mode of gain `mu` = k·λ (1/s²): the mode
/// s² + μ(1 + s)e^{−sτ} = 0 is stable exactly for τ < τ*. Infinite for μ ≤ 0.
pub fn delay_margin(mu: f64) -> f64 {
    if mu <= 0.0 {
        return f64::INFINITY;
    }
    let omega = crossover(mu);
    omega.atan() / omega
}

/// The crossover frequency ω_c (rad/s) of the mode of gain `mu`: the frequency at which a
/// delay just past the margin makes it oscillate.
pub fn crossover(mu: f64) -> f64 {
    let mu2 = mu * mu;
    (0.5 * (mu2 + (mu2 * mu2 + 4.0 * mu2).sqrt())).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// At the crossover the loop gain is one, and at the margin its phase is −π.
    #[test]
    fn the_margin_is_where_the_loop_phase_reaches_minus_pi() {
        for mu in [0.1, 1.0, 16.0, 250.0] {
            let w = crossover(mu);
            assert_relative_eq!(mu * (1.0 + w * w).sqrt() / (w * w), 1.0, epsilon = 1e-12);
            let tau = delay_margin(mu);
            assert_relative_eq!(w.atan() - w * tau, 0.0, epsilon = 1e-12);
        }
        // Larger gains tolerate less delay.
        assert!(delay_margin(10.0) < delay_margin(1.0));
        assert!(delay_margin(0.0).is_infinite());
    }
}
