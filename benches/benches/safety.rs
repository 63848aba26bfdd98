//! The safety filter: one exact QP, and a controller step of a crowded fleet with and
//! without the filter.
#![allow(missing_docs)]

use criterion::{Criterion, criterion_group, criterion_main};
use petrel_benches::{FrozenStep, fleet};
use petrel_core::Vec2;
use petrel_safety::{HalfPlane, closest_point};
use petrel_sim::Simulation;
use petrel_sim::laws::Safety;
use petrel_sim::scenario::SafetyFilterKind;
use std::hint::black_box;

/// A vessel's problem with four neighbours: the four edges of its input parallelogram and
/// four barrier half-planes, three of which the nominal violates.
fn qp(c: &mut Criterion) {
    let unit = |deg: f64| Vec2::new(deg.to_radians().cos(), deg.to_radians().sin());
    let planes: Vec<HalfPlane> = [
        (0.0, -0.78),
        (180.0, -0.78),
        (90.0, -1.8),
        (270.0, -1.8),
        (200.0, 0.1),
        (150.0, -0.2),
        (240.0, 0.05),
        (10.0, -0.5),
    ]
    .iter()
    .map(|&(deg, c)| HalfPlane::new(unit(deg), c))
    .collect();
    let target = Vec2::new(0.6, 0.4);
    c.bench_function("safety/qp_4_constraints", |b| {
        b.iter(|| black_box(closest_point(black_box(target), black_box(&planes))));
    });
}

/// A step of 1000 USVs (the generated fleet with its default limits) 8 s in, when the
/// vessels crowd within each other's ranges, with the CBF filter and with none, on the
/// same states.
fn crowd_step(c: &mut Criterion) {
    let scenario = fleet(1000, 10.0).with_safety(SafetyFilterKind::Cbf);
    let mut sim = Simulation::new(&scenario);
    for _ in 0..800 {
        sim.step(&mut ()).expect("the fleet runs");
    }
    let mut filtered = FrozenStep::of(&sim);
    filtered.step();
    let constraints: u32 = filtered.out.iter().map(|o| o.safety.constraints).sum();
    let count = |f: fn(&petrel_formation::SafetyReport) -> bool| {
        filtered.out.iter().filter(|o| f(&o.safety)).count()
    };
    eprintln!(
        "usvs_1000_cbf: {:.2} neighbours within the filter's range per vessel; {} vessels \
         corrected, {} infeasible",
        f64::from(constraints) / 1000.0,
        count(|r| r.active),
        count(|r| r.infeasible)
    );
    let mut plain = FrozenStep::of(&sim);
    plain.controller = plain.controller.with_safety_filter(Safety::None);
    let mut group = c.benchmark_group("controller_step");
    group.bench_function("usvs_1000_crowd", |b| {
        b.iter(|| {
            plain.step();
            black_box(plain.out[0].input)
        });
    });
    group.bench_function("usvs_1000_cbf", |b| {
        b.iter(|| {
            filtered.step();
            black_box(filtered.out[0].input)
        });
    });
    group.finish();
}

criterion_group!(benches, qp, crowd_step);
criterion_main!(benches);
