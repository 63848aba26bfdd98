//! The delay margin against simulation: on random undirected graphs with random gains, the
//! team whose errors (22)–(23) are τ old converges below the computed margin and diverges
//! above it.

use petrel_consensus::delay::{crossover, delay_margin};
use petrel_consensus::{CommGraph, GraphKind};
use proptest::prelude::*;

/// Random connected undirected graphs of 3–8 agents (a random tree plus extra links) with
/// 1–3 leader links, and a gain.
fn team() -> impl Strategy<Value = (CommGraph, f64)> {
    (3usize..=8).prop_flat_map(|n| {
        let tree = proptest::collection::vec((0.0..1.0f64, 0.2..3.0f64), n - 1);
        let extra = proptest::collection::vec((0..n, 0..n, 0.2..3.0f64), 0..n);
        let leaders = proptest::collection::vec((0..n, 0.2..2.0f64), 0..3);
        (Just(n), tree, extra, leaders, 0.2..2.0f64, 0.5..20.0f64).prop_map(
            |(n, tree, extra, leaders, b0, k)| {
                let mut links: Vec<(usize, usize, f64)> = tree
                    .iter()
                    .enumerate()
                    .map(|(i, &(u, w))| (i + 1, (u * (i + 1) as f64) as usize, w))
                    .collect();
                links.extend(extra.into_iter().filter(|(i, j, _)| i != j));
                let mut leader = vec![0.0; n];
                leader[0] = b0;
                for (i, w) in leaders {
                    leader[i] += w;
                }
                let g = CommGraph::from_edges(n, &links, &leader, GraphKind::Undirected).unwrap();
                (g, k)
            },
        )
    })
}

/// The largest |x̄_i| + |x̄̇_i| over the last of `periods` oscillation periods of the team
/// x̄̈ = −k L̃ (x̄ + x̄̇)(t − τ) from `start` at rest (semi-implicit Euler, a thousandth of the
/// crossover period per step, the delay rounded to whole steps).
fn late_size(g: &CommGraph, k: f64, tau: f64, omega: f64, periods: f64, start: &[f64]) -> f64 {
    let l = g.l_plus_b();
    let n = g.len();
    let dt = std::f64::consts::TAU / omega / 1000.0;
    let lag = (tau / dt).round() as usize;
    let steps = (periods * 1000.0) as usize;
    let mut x = start.to_vec();
    let mut v = vec![0.0; n];
    // The error x̄ + x̄̇ of past steps, newest last.
    let mut history: std::collections::VecDeque<Vec<f64>> =
        std::iter::repeat_n(x.clone(), lag + 1).collect();
    let mut late: f64 = 0.0;
    for s in 0..steps {
        let old = &history[0];
        for i in 0..n {
            let e: f64 = (0..n).map(|j| l[(i, j)] * old[j]).sum();
            v[i] -= k * e * dt;
        }
        for i in 0..n {
            x[i] += v[i] * dt;
        }
        history.pop_front();
        history.push_back((0..n).map(|i| x[i] + v[i]).collect());
        if s + 1000 >= steps {
            late = late.max((0..n).map(|i| x[i].abs() + v[i].abs()).fold(0.0, f64::max));
        }
    }
    late
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// Started along the mode of λ_max (the one the margin is about), at 0.7 τ* the team has
    /// shrunk and at 1.4 τ* it has grown, after 60 periods of the crossover oscillation.
    #[test]
    fn the_team_converges_below_the_margin_and_diverges_above((g, k) in team()) {
        let eigen = g.l_plus_b().symmetric_eigen();
        let top = eigen.eigenvalues.imax();
        let mu = k * eigen.eigenvalues[top];
        let mode = eigen.eigenvectors.column(top);
        let start: Vec<f64> = mode.iter().map(|c| c / mode.amax()).collect();
        let (tau, omega) = (delay_margin(mu), crossover(mu));
        let below = late_size(&g, k, 0.7 * tau, omega, 60.0, &start);
        let above = late_size(&g, k, 1.4 * tau, omega, 60.0, &start);
        // From a size of 1: shrunk below the margin, grown above it.
        prop_assert!(below < 1.0, "k λ_max = {mu:.2}, τ* = {tau:.4} s: at 0.7 τ* size {below}");
        prop_assert!(above > 1.0, "k λ_max = {mu:.2}, τ* = {tau:.4} s: at 1.4 τ* size {above}");
    }
}
