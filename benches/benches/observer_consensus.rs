//! ESO update per agent, and the consensus errors (22)–(23) on sparse graphs of growing size:
//! the cost must grow with the number of links, not with N².
#![allow(missing_docs)]

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use petrel_consensus::{CommGraph, GraphKind};
use petrel_core::Vec2;
use petrel_observer::{DisturbanceObserver, Eso, EsoParams};
use std::hint::black_box;

fn eso_update(c: &mut Criterion) {
    let mut eso = Eso::<2>::new(EsoParams::default(), 0.01).unwrap();
    eso.reset(&Vec2::zeros(), &Vec2::zeros());
    let (y, gu) = (Vec2::new(0.01, -0.02), Vec2::new(0.3, 0.1));
    c.bench_function("eso_update/agent", |b| {
        b.iter(|| {
            eso.update(black_box(&y), black_box(&gu));
            eso.lumped()
        });
    });
}

/// A ring with a chord every 10 agents: 2–3 links per agent, the leader heard by agent 0.
fn sparse_graph(n: usize) -> CommGraph {
    let mut links: Vec<(usize, usize, f64)> = (0..n).map(|i| (i, (i + 1) % n, 1.0)).collect();
    links.extend((0..n).step_by(10).map(|i| (i, (i + n / 2) % n, 0.5)));
    links.retain(|(i, j, _)| i != j);
    let mut leader = vec![0.0; n];
    leader[0] = 1.0;
    CommGraph::from_edges(n, &links, &leader, GraphKind::Undirected).unwrap()
}

fn consensus_errors(c: &mut Criterion) {
    let mut group = c.benchmark_group("consensus_errors");
    for n in [5usize, 100, 1000] {
        let g = sparse_graph(n);
        let x: Vec<Vec2> = (0..n)
            .map(|i| Vec2::new(i as f64, (i % 7) as f64))
            .collect();
        let v = vec![Vec2::new(0.5, 0.0); n];
        let d: Vec<Vec2> = (0..n).map(|i| Vec2::new(-(i as f64), 0.0)).collect();
        let rates = vec![Vec2::zeros(); n];
        let (mut e1, mut e2) = (vec![Vec2::zeros(); n], vec![Vec2::zeros(); n]);
        let leader = (Vec2::new(6.0, 2.0), Vec2::new(0.5, 0.0));
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| {
                g.errors(&x, &v, &d, &rates, (&leader.0, &leader.1), &mut e1, &mut e2);
                black_box(e1[0])
            });
        });
    }
    group.finish();
}

criterion_group!(benches, eso_update, consensus_errors);
criterion_main!(benches);
