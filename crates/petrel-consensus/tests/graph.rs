//! The communication graph: the paper's Section 4 numbers, Theorem 4 on random graphs, and
//! every structural check.

use approx::assert_relative_eq;
use nalgebra::DMatrix;
use petrel_consensus::{CommGraph, GraphError, GraphKind};
use petrel_core::Vec2;
use proptest::prelude::*;

#[test]
fn paper_graph_gives_the_printed_laplacian() {
    let g = CommGraph::paper_section4();
    #[rustfmt::skip]
    let printed = DMatrix::from_row_slice(5, 5, &[
         3.0, -1.0, -1.0,  0.0, -1.0,
        -1.0,  3.0, -1.0, -1.0,  0.0,
        -1.0, -1.0,  2.0,  0.0,  0.0,
         0.0, -1.0,  0.0,  1.0,  0.0,
        -1.0,  0.0,  0.0,  0.0,  1.0,
    ]);
    assert_eq!(g.laplacian(), printed);
    let b = g.leader_matrix();
    assert_relative_eq!(b[(4, 4)], 1.0);
    assert_relative_eq!(b.sum(), 1.0);
}

#[test]
fn paper_graph_satisfies_theorem4_with_smallest_eigenvalue_about_0_1() {
    let g = CommGraph::paper_section4();
    let s = g.spectrum().unwrap();
    assert!(s.real.iter().all(|&l| l > 0.0), "{:?}", s.real);
    assert!(
        (s.real[0] - 0.100).abs() < 0.005,
        "smallest eigenvalue {}",
        s.real[0]
    );
    // Cross-check against nalgebra's symmetric eigen solver.
    let mut reference: Vec<f64> = g
        .l_plus_b()
        .symmetric_eigen()
        .eigenvalues
        .iter()
        .copied()
        .collect();
    reference.sort_by(f64::total_cmp);
    for (a, b) in s.real.iter().zip(&reference) {
        assert_relative_eq!(a, b, epsilon = 1e-12);
    }
    // Trace is preserved: Σλ = Σ d_i + Σ b_i = 10 + 1.
    assert_relative_eq!(s.real.iter().sum::<f64>(), 11.0, epsilon = 1e-12);
}

/// Random connected undirected graphs: a random spanning tree plus random extra links.
fn connected_graph() -> impl Strategy<Value = (usize, Vec<(usize, usize, f64)>, Vec<f64>)> {
    (2usize..30).prop_flat_map(|n| {
        let tree = proptest::collection::vec((0.0..1.0f64, 0.1..5.0f64), n - 1);
        let extra = proptest::collection::vec((0..n, 0..n, 0.1..5.0f64), 0..2 * n);
        let leader = (0..n, 0.1..3.0f64);
        (Just(n), tree, extra, leader).prop_map(|(n, tree, extra, (li, lw))| {
            let mut links: Vec<(usize, usize, f64)> = tree
                .iter()
                .enumerate()
                .map(|(k, &(u, w))| (k + 1, (u * (k + 1) as f64) as usize, w))
                .collect();
            links.extend(extra.into_iter().filter(|(i, j, _)| i != j));
            let mut leader = vec![0.0; n];
            leader[li] = lw;
            (n, links, leader)
        })
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// Theorem 4: a connected undirected graph with at least one leader link has L + B
    /// positive definite.
    #[test]
    fn connected_graphs_with_a_leader_link_are_positive_definite((n, links, leader) in connected_graph()) {
        let g = CommGraph::from_edges(n, &links, &leader, GraphKind::Undirected).unwrap();
        let v = g.theorem4().unwrap();
        prop_assert!(v.positive_definite, "λ_min = {}", v.min_eigenvalue);
    }

    /// Cutting one agent off from everyone is refused with an error naming exactly it.
    #[test]
    fn an_unreachable_agent_is_named((n, links, leader) in connected_graph(), pick in 0.0..1.0f64) {
        let lonely = n; // a new agent with no links and no leader weight
        let mut leader = leader;
        leader.push(0.0);
        let err = CommGraph::from_edges(n + 1, &links, &leader, GraphKind::Undirected).unwrap_err();
        prop_assert_eq!(err, GraphError::Unreachable { agents: vec![lonely] });
        let _ = pick;
    }
}

#[test]
fn directed_reachability_follows_the_direction_of_hearing() {
    // 0 hears the leader, 1 hears 0, 2 hears 1: a chain, fine.
    let chain = [(1, 0, 1.0), (2, 1, 1.0)];
    let g = CommGraph::from_edges(3, &chain, &[1.0, 0.0, 0.0], GraphKind::Directed).unwrap();
    assert!(g.theorem4().unwrap().positive_definite);
    // Reverse the last link: 1 hears 2, nobody passes information to 2.
    let broken = [(1, 0, 1.0), (1, 2, 1.0)];
    assert_eq!(
        CommGraph::from_edges(3, &broken, &[1.0, 0.0, 0.0], GraphKind::Directed).unwrap_err(),
        GraphError::Unreachable { agents: vec![2] }
    );
}

#[test]
fn structural_errors_name_the_entry() {
    let ok = vec![vec![0.0, 1.0], vec![1.0, 0.0]];
    let b = [1.0, 0.0];
    let u = GraphKind::Undirected;
    assert!(CommGraph::from_rows(&ok, &b, u).is_ok());
    assert_eq!(
        CommGraph::from_rows(&[vec![0.0, 1.0], vec![1.0]], &b, u).unwrap_err(),
        GraphError::NotSquare {
            row: 1,
            len: 1,
            expected: 2
        }
    );
    assert_eq!(
        CommGraph::from_rows(&[vec![0.0, -1.0], vec![-1.0, 0.0]], &b, u).unwrap_err(),
        GraphError::Negative {
            i: 0,
            j: 1,
            value: -1.0
        }
    );
    assert!(matches!(
        CommGraph::from_rows(&[vec![0.0, f64::NAN], vec![1.0, 0.0]], &b, u).unwrap_err(),
        GraphError::NonFinite { i: 0, j: 1, .. }
    ));
    assert_eq!(
        CommGraph::from_rows(&[vec![2.0, 1.0], vec![1.0, 0.0]], &b, u).unwrap_err(),
        GraphError::SelfLoop { i: 0, value: 2.0 }
    );
    assert_eq!(
        CommGraph::from_rows(&[vec![0.0, 1.0], vec![2.0, 0.0]], &b, u).unwrap_err(),
        GraphError::Asymmetric {
            i: 0,
            j: 1,
            a_ij: 1.0,
            a_ji: 2.0
        }
    );
    assert_eq!(
        CommGraph::from_rows(&ok, &[0.0, 0.0], u).unwrap_err(),
        GraphError::NoLeaderLink
    );
    assert_eq!(
        CommGraph::from_rows(&ok, &[1.0], u).unwrap_err(),
        GraphError::LeaderLength {
            got: 1,
            expected: 2
        }
    );
    assert_eq!(
        CommGraph::from_rows(&ok, &[1.0, -0.5], u).unwrap_err(),
        GraphError::BadLeaderWeight { i: 1, value: -0.5 }
    );
    assert_eq!(
        CommGraph::from_rows(&[], &[], u).unwrap_err(),
        GraphError::Empty
    );
    assert_eq!(
        CommGraph::from_edges(2, &[(0, 5, 1.0)], &b, u).unwrap_err(),
        GraphError::EdgeOutOfRange { i: 0, j: 5, n: 2 }
    );
    // The message names the unreachable agents.
    let e = GraphError::Unreachable { agents: vec![3, 4] };
    assert!(e.to_string().contains("[3, 4]"));
}

#[test]
fn consensus_errors_match_the_dense_formula() {
    let g = CommGraph::paper_section4();
    let n = g.len();
    let x: Vec<Vec2> = (0..n)
        .map(|i| Vec2::new(i as f64 * 1.3, (i * i) as f64 * 0.2))
        .collect();
    let v: Vec<Vec2> = (0..n).map(|i| Vec2::new(0.1 * i as f64, -0.3)).collect();
    let d: Vec<Vec2> = (0..n).map(|i| Vec2::new(-(i as f64), 0.5)).collect();
    let dd: Vec<Vec2> = (0..n).map(|i| Vec2::new(0.01 * i as f64, 0.0)).collect();
    let (xl, vl) = (Vec2::new(6.0, 2.0), Vec2::new(0.5, 0.0));
    let (mut e1, mut e2) = (vec![Vec2::zeros(); n], vec![Vec2::zeros(); n]);
    g.errors(&x, &v, &d, &dd, (&xl, &vl), &mut e1, &mut e2);
    // e1 = L̃ x̄1 with x̄1 = x − x_l − δ, e2 = L̃ x̄2 with x̄2 = v − v_l − δ̇.
    let l = g.l_plus_b();
    for i in 0..n {
        let mut a = Vec2::zeros();
        let mut b = Vec2::zeros();
        for j in 0..n {
            a += (x[j] - xl - d[j]) * l[(i, j)];
            b += (v[j] - vl - dd[j]) * l[(i, j)];
        }
        assert_relative_eq!(e1[i], a, epsilon = 1e-12);
        assert_relative_eq!(e2[i], b, epsilon = 1e-12);
    }
    // One agent at a time from formation-relative states: the same sums, bit for bit.
    let relative: Vec<(Vec2, Vec2)> = (0..n).map(|j| (x[j] - d[j], v[j] - dd[j])).collect();
    for i in 0..n {
        assert_eq!(g.error(i, &relative, (&xl, &vl)), (e1[i], e2[i]));
    }
}
