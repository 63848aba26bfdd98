//! The sparse path of `check` against the dense oracle: on random graphs of 5–300 agents,
//! every interval it reports contains the dense value, and is as tight as stated.

use petrel_consensus::spectral::{Interval, Method, Strategy as Path, TOLERANCE, Verdict};
use petrel_consensus::{CommGraph, GraphKind};
use proptest::prelude::*;

/// Random graphs whose leader reaches everyone: a random tree in which agent k hears an
/// earlier agent (both ways when undirected), random extra links, and 1–3 leader links
/// (agent 0 always among them, so a directed tree is reachable).
fn graph(kind: GraphKind) -> impl Strategy<Value = CommGraph> {
    (5usize..=300).prop_flat_map(move |n| {
        let tree = proptest::collection::vec((0.0..1.0f64, 0.1..5.0f64), n - 1);
        let extra = proptest::collection::vec((0..n, 0..n, 0.1..5.0f64), 0..2 * n);
        let leaders = proptest::collection::vec((0..n, 0.1..3.0f64), 0..3);
        (Just(n), tree, extra, leaders, 0.1..3.0f64).prop_map(
            move |(n, tree, extra, leaders, b0)| {
                let mut links: Vec<(usize, usize, f64)> = tree
                    .iter()
                    .enumerate()
                    .map(|(k, &(u, w))| (k + 1, (u * (k + 1) as f64) as usize, w))
                    .collect();
                links.extend(extra.into_iter().filter(|(i, j, _)| i != j));
                let mut leader = vec![0.0; n];
                leader[0] = b0;
                for (i, w) in leaders {
                    leader[i] += w;
                }
                CommGraph::from_edges(n, &links, &leader, kind).unwrap()
            },
        )
    })
}

/// `i` contains `v`, allowing for the rounding of both computations.
fn contains(i: Interval, v: f64, scale: f64) -> bool {
    let slack = 1e-9 * scale;
    i.lower - slack <= v && v <= i.upper + slack
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(40))]

    #[test]
    fn undirected_extremes_and_gain_condition_contain_the_dense_values(
        g in graph(GraphKind::Undirected),
        k in 0.5..40.0f64,
        spread in prop_oneof![Just(0.0), 0.0..0.5f64],
    ) {
        let n = g.len();
        // Uniform gains, or gains spread by up to ±50 %.
        let k: Vec<f64> = (0..n).map(|i| k * (1.0 + spread * ((i * 7919 % 101) as f64 / 50.0 - 1.0))).collect();
        let zeta: Vec<f64> = k.iter().map(|k| k / 4.0).collect();
        let dense = g.analyse(Path::Exact, Some((&k, &zeta))).unwrap();
        let sparse = g.analyse(Path::Sparse, Some((&k, &zeta))).unwrap();
        prop_assert_eq!(sparse.extremes.method, Method::Sparse);
        prop_assert_eq!(sparse.extremes.count, n);
        let (dmin, dmax) = (dense.extremes.min.lower, dense.extremes.max.lower);
        prop_assert!(contains(sparse.extremes.min, dmin, dmax), "λ_min {dmin} outside {:?}", sparse.extremes.min);
        prop_assert!(contains(sparse.extremes.max, dmax, dmax), "λ_max {dmax} outside {:?}", sparse.extremes.max);
        prop_assert!(sparse.extremes.min.relative_width() <= TOLERANCE * 1.000_001, "{:?}", sparse.extremes.min);
        prop_assert!(sparse.extremes.max.relative_width() <= TOLERANCE * 1.000_001, "{:?}", sparse.extremes.max);
        prop_assert_eq!(sparse.theorem4, Verdict::Holds);

        let (dg, sg) = (dense.gains.unwrap(), sparse.gains.unwrap());
        let d = dg.lambda_min.lower;
        let scale = d.abs().max(dg.p_max.lower);
        prop_assert!(contains(sg.lambda_min, d, scale), "gain λ_min {d} outside {:?}", sg.lambda_min);
        prop_assert!(contains(sg.p_max, dg.p_max.lower, dg.p_max.lower), "λ_max(P) {} outside {:?}", dg.p_max.lower, sg.p_max);
        prop_assert!(sg.verdict == dg.verdict || sg.verdict == Verdict::Undecided, "{:?} vs {:?}", sg.verdict, dg.verdict);
        if sg.verdict == Verdict::Holds {
            prop_assert!(sg.decay_rate <= dg.decay_rate * (1.0 + 1e-9));
        }
        // Uniform gains that meet the condition: the interval widens only by λ_min(L + B)'s.
        // g(μ) = μ·h(ρμ) with 0 < h' < 2, so |dg/dμ|·μ ≤ μ(1.7 + 2ρμ): a relative width ε on
        // μ gives at most ε·μ(1.7 + 2ρμ) on g (relative widths blow up near the root ρμ = 1).
        if spread == 0.0 && dg.verdict == Verdict::Holds {
            let (mu, rho) = (dmin, 0.75 * k[0]);
            let allowed = 2.0 * TOLERANCE * mu * (1.7 + 2.0 * rho * mu);
            let width = sg.lambda_min.upper - sg.lambda_min.lower;
            prop_assert!(width <= allowed, "width {width} > {allowed}: {:?}", sg.lambda_min);
            let slack = 2.0 * width / dg.p_max.lower + 4.0 * TOLERANCE * dg.decay_rate;
            prop_assert!(sg.decay_rate >= dg.decay_rate - slack, "{} vs {}", sg.decay_rate, dg.decay_rate);
        }
    }

    #[test]
    fn directed_least_real_part_is_bracketed(g in graph(GraphKind::Directed)) {
        let dense = g.analyse(Path::Exact, None).unwrap();
        let sparse = g.analyse(Path::Sparse, None).unwrap();
        let (dmin, dmax) = (dense.extremes.min.lower, dense.extremes.max.lower);
        prop_assert!(contains(sparse.extremes.min, dmin, dmax), "λ_min {dmin} outside {:?}", sparse.extremes.min);
        prop_assert!(contains(sparse.extremes.max, dmax, dmax), "Re λ_max {dmax} outside {:?}", sparse.extremes.max);
        prop_assert!(sparse.extremes.min.lower > 0.0);
        prop_assert_eq!(sparse.theorem4, Verdict::Holds);
    }
}

#[test]
fn the_paper_graph_gives_the_same_figures_both_ways() {
    let g = CommGraph::paper_section4();
    let k = [16.0; 5];
    let zeta = [4.0; 5];
    let d = g.analyse(Path::Exact, Some((&k, &zeta))).unwrap();
    let s = g.analyse(Path::Sparse, Some((&k, &zeta))).unwrap();
    assert_eq!(d.extremes.all.as_ref().map(Vec::len), Some(5));
    assert!(s.extremes.all.is_none());
    assert!((s.extremes.min.mid() - d.extremes.min.lower).abs() < 1e-6 * d.extremes.min.lower);
    let (dg, sg) = (d.gains.unwrap(), s.gains.unwrap());
    assert_eq!(dg.verdict, sg.verdict);
    assert!((sg.lambda_min.mid() - dg.lambda_min.lower).abs() <= 1e-5 * dg.lambda_min.lower.abs());
}

#[test]
fn gains_that_fail_the_condition_fail_on_both_paths() {
    // A 200-agent path with one leader link has λ_min(L + B) ≈ 6e-6: no modest gain meets
    // ρ λ_min > 1.
    let n = 200;
    let links: Vec<_> = (1..n).map(|i| (i, i - 1, 1.0)).collect();
    let mut leader = vec![0.0; n];
    leader[0] = 1.0;
    let g = CommGraph::from_edges(n, &links, &leader, GraphKind::Undirected).unwrap();
    let k = vec![16.0; n];
    let zeta = vec![4.0; n];
    let d = g.analyse(Path::Exact, Some((&k, &zeta))).unwrap();
    let s = g.analyse(Path::Sparse, Some((&k, &zeta))).unwrap();
    assert_eq!(d.gains.unwrap().verdict, Verdict::Fails);
    let sg = s.gains.unwrap();
    assert_eq!(sg.verdict, Verdict::Fails);
    assert!(sg.decay_rate.abs() < f64::MIN_POSITIVE, "{}", sg.decay_rate);
}

#[test]
fn a_directed_chain_has_its_diagonal_as_spectrum() {
    // L + B of a chain in which each agent hears the one before is lower triangular: its
    // eigenvalues are its diagonal entries, here 2, 1, 1, …: exactly bracketed.
    let n = 50;
    let links: Vec<_> = (1..n).map(|i| (i, i - 1, 1.0)).collect();
    let mut leader = vec![0.0; n];
    leader[0] = 2.0;
    let g = CommGraph::from_edges(n, &links, &leader, GraphKind::Directed).unwrap();
    let s = g.analyse(Path::Sparse, None).unwrap();
    assert_eq!(s.extremes.min, Interval::exact(1.0));
    assert!(s.extremes.max.lower <= 2.0 && 2.0 <= s.extremes.max.upper);
}

/// Gains that differ between agents, high enough that ρ_min·λ_min(L + B) ≥ 1 on the paper's
/// graph: the sparse path's certified λ_min of the gain condition holds the dense value. Its
/// lower end comes from the smallest ρ; taken from the largest, it lies above the value.
#[test]
fn spread_gains_bound_the_gain_condition_from_the_smallest_rho() {
    let g = CommGraph::paper_section4();
    let k = [16.0, 20.0, 24.0, 28.0, 32.0];
    let zeta: Vec<f64> = k.iter().map(|k| k / 4.0).collect();
    let d = g.analyse(Path::Exact, Some((&k, &zeta))).unwrap();
    let s = g.analyse(Path::Sparse, Some((&k, &zeta))).unwrap();
    let rho_min = 0.75 * k[0];
    assert!(
        rho_min * d.extremes.min.lower >= 1.0,
        "the branch of ρ_min λ_min ≥ 1"
    );
    let (dg, sg) = (d.gains.unwrap(), s.gains.unwrap());
    let value = dg.lambda_min.lower;
    let scale = value.abs().max(dg.p_max.lower);
    assert!(
        contains(sg.lambda_min, value, scale),
        "gain λ_min {value} outside {:?}",
        sg.lambda_min
    );
}
