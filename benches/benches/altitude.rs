//! One step of the adaptive altitude law (28)–(33).
#![allow(missing_docs)]

use criterion::{Criterion, criterion_group, criterion_main};
use petrel_altitude::{
    AdaptiveAltitudeParams, AdaptiveFuzzyAltitude, AltitudeController, AltitudeState, Reference,
};
use std::hint::black_box;

fn step(c: &mut Criterion) {
    let mut law = AdaptiveFuzzyAltitude::new(AdaptiveAltitudeParams::default()).unwrap();
    let r = Reference::Constant { altitude: 10.0 }.at(0.0);
    let s = AltitudeState { z: 9.97, vz: 0.02 };
    c.bench_function("altitude_step/adaptive_fuzzy", |b| {
        b.iter(|| law.control(black_box(&s), black_box(&r), 0.01));
    });
}

criterion_group!(benches, step);
criterion_main!(benches);
