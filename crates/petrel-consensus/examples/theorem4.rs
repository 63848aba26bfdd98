//! Consensus on a graph you build: six agents on a ring, with the leader heard by agent 0
//! only. Prints L + B and its spectrum, Theorem 4's verdict, the delay margin of the linear
//! consensus part, and the consensus errors (22)–(23) of a team that stands in formation
//! except for one agent 0.5 m out of its slot.
//!
//! `cargo run -p petrel-consensus --example theorem4`

use petrel_consensus::{CommGraph, GraphKind};
use petrel_core::Vec2;

fn main() {
    let n = 6;
    // An undirected ring 0–1–2–3–4–5–0, every weight 1.
    let links: Vec<(usize, usize, f64)> = (0..n).map(|i| (i, (i + 1) % n, 1.0)).collect();
    let mut leader = vec![0.0; n];
    leader[0] = 1.0;
    let graph =
        CommGraph::from_edges(n, &links, &leader, GraphKind::Undirected).expect("a valid graph");
    println!("L + B =\n{:.1}", graph.l_plus_b());

    let verdict = graph.theorem4().expect("the eigenvalues");
    println!(
        "Theorem 4: smallest eigenvalue {:.4}, largest {:.4}: L + B is {}positive definite",
        verdict.min_eigenvalue,
        verdict.max_eigenvalue,
        if verdict.positive_definite {
            ""
        } else {
            "NOT "
        }
    );
    let gain = 2.0; // k (1/s²)
    let mu = gain * verdict.max_eigenvalue;
    println!(
        "delay margin of x̄¨ = −k (L + B)(x̄ + x̄˙)(t − τ) at k = {gain}: τ* = {:.4} s",
        petrel_consensus::delay::delay_margin(mu)
    );

    // The slots: a hexagon of radius 3 m around the leader at the origin, at rest.
    let offsets: Vec<Vec2> = (0..n)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / n as f64;
            Vec2::new(a.cos(), a.sin()) * 3.0
        })
        .collect();
    let mut positions = offsets.clone();
    positions[3].x += 0.5; // agent 3 is half a metre out
    let zeros = vec![Vec2::zeros(); n];
    let (mut e1, mut e2) = (vec![Vec2::zeros(); n], vec![Vec2::zeros(); n]);
    let (x_l, v_l) = (Vec2::zeros(), Vec2::zeros());
    graph.errors(
        &positions,
        &zeros,
        &offsets,
        &zeros,
        (&x_l, &v_l),
        &mut e1,
        &mut e2,
    );
    println!("consensus errors e1 (22) with agent 3 out of its slot by 0.5 m along x:");
    for (i, e) in e1.iter().enumerate() {
        println!("  agent {i}: ({:+.2}, {:+.2}) m", e.x, e.y);
    }
    // Agent 3 sees both neighbours off by 0.5 m; its neighbours see it; nobody else does.
    assert!((e1[3].x - 1.0).abs() < 1e-12 && (e1[2].x + 0.5).abs() < 1e-12);
    assert!(e1[0].norm() < 1e-12 && e2.iter().all(|e| e.norm() == 0.0));
}
