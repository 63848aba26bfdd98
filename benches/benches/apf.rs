//! The improved APF: one vessel with three neighbours in range, and all pairs of four USVs.
#![allow(missing_docs)]

use criterion::{Criterion, criterion_group, criterion_main};
use petrel_apf::{ApfParams, CollisionAvoidance, ImprovedApf, VesselState};
use petrel_core::Vec2;
use std::hint::black_box;

fn fleet() -> [VesselState; 4] {
    [
        VesselState::new(Vec2::new(0.0, 0.0), Vec2::new(0.5, 0.1), 0.2),
        VesselState::new(Vec2::new(1.6, 0.3), Vec2::new(-0.4, 0.0), 3.0),
        VesselState::new(Vec2::new(0.4, -1.4), Vec2::new(0.0, 0.5), 1.6),
        VesselState::new(Vec2::new(-1.2, 1.1), Vec2::new(0.3, -0.3), -0.8),
    ]
}

fn apf(c: &mut Criterion) {
    let law = ImprovedApf::new(ApfParams::default()).unwrap();
    let v = fleet();
    c.bench_function("apf/one_vessel_3_neighbours", |b| {
        b.iter(|| law.acceleration(black_box(&v[0]), black_box(&v[1..])));
    });
    c.bench_function("apf/all_pairs_4_usvs", |b| {
        b.iter(|| {
            let v = black_box(&v);
            let mut total = Vec2::zeros();
            for i in 0..4 {
                for j in 0..4 {
                    if i != j {
                        total += law.pair(&v[i], &v[j]).total();
                    }
                }
            }
            total
        });
    });
}

criterion_group!(benches, apf);
criterion_main!(benches);
