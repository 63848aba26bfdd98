//! The paper's study: one control step of the whole team (ESO, consensus, APF, control law,
//! altitude law for five agents), and the whole 80 s run without I/O.
#![allow(missing_docs)]

use criterion::{Criterion, criterion_group, criterion_main};
use petrel_benches::{paper, paper_after};
use petrel_formation::{AgentCommand, AgentMeasurement, LeaderState};
use petrel_sim::Simulation;
use std::hint::black_box;

fn controller_step(c: &mut Criterion) {
    // 0.8 s in: the USVs are inside each other's avoidance rings, the busiest moment.
    let sim = paper_after(80);
    let s = sim.scenario();
    let mut ctl = sim.controller().clone();
    let meas: Vec<AgentMeasurement> = sim
        .bodies()
        .iter()
        .map(|b| AgentMeasurement {
            position: b.position(),
            velocity: b.velocity(),
            heading: b.heading(),
            input_matrix: b.input_matrix(),
            altitude: b.altitude(),
        })
        .collect();
    let t = sim.time();
    let l = s.leader.at(t);
    let leader = LeaderState {
        position: l.position,
        velocity: l.velocity,
    };
    let reference = s.file.altitude.reference.at(t);
    let mut out = vec![AgentCommand::default(); meas.len()];
    c.bench_function("controller_step/paper", |b| {
        b.iter(|| {
            ctl.step(black_box(&meas), &leader, &reference, 0.01, &mut out)
                .unwrap();
            black_box(out[1].input)
        });
    });
}

fn whole_run(c: &mut Criterion) {
    let s = paper();
    let mut group = c.benchmark_group("scenario");
    group.sample_size(20);
    group.bench_function("paper_80s", |b| {
        b.iter(|| {
            let mut sim = Simulation::new(black_box(&s));
            sim.run().unwrap();
            black_box(sim.time())
        });
    });
    group.finish();
}

criterion_group!(benches, controller_step, whole_run);
criterion_main!(benches);
