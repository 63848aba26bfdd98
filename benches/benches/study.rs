//! The paper's study: one control step of the whole team (ESO, consensus, APF, control law,
//! altitude law for five agents), and the whole 80 s run without I/O.
#![allow(missing_docs)]

use criterion::{Criterion, criterion_group, criterion_main};
use petrel_benches::{FrozenStep, fleet, fleet_with, paper, paper_after};
use petrel_sim::Simulation;
use petrel_sim::record::Detail;
use petrel_sim::sweep::{SweepSpec, sweep};
use std::hint::black_box;

fn controller_step(c: &mut Criterion) {
    // 0.8 s in: the USVs are inside each other's avoidance rings, the busiest moment.
    let mut frozen = FrozenStep::of(&paper_after(80));
    c.bench_function("controller_step/paper", |b| {
        b.iter(|| {
            frozen.step();
            black_box(frozen.out[1].input)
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
            sim.run(petrel_sim::runner::Run::new()).unwrap();
            black_box(sim.time())
        });
    });
    // A large team end to end (plants, controller, metrics): 200 steps of 1000 USVs.
    let fleet = fleet(1000, 2.0);
    group.sample_size(10);
    group.bench_function("usvs_1000_2s_metrics", |b| {
        b.iter(|| {
            let mut sim = Simulation::new(black_box(&fleet));
            let rec = sim.record(Detail::Metrics).unwrap();
            black_box(rec.event_count())
        });
    });
    // The same on two threads, stepping from one of the pool's own (as `petrel run` does).
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    group.bench_function("usvs_1000_2s_metrics_2_threads", |b| {
        b.iter(|| {
            pool.install(|| {
                let mut sim = Simulation::new(black_box(&fleet)).with_threads(2);
                let rec = sim.record(Detail::Metrics).unwrap();
                black_box(rec.event_count())
            })
        });
    });
    group.finish();
}

/// One control step of a generated fleet of N USVs (random starts at least 3 m apart, kNN
/// graph) with the grid neighbour search, at the first step. Later in these runs the fleets
/// crowd together (the unlimited formation law overpowers the avoidance law), and the
/// step cost then measures the crowd's density rather than the algorithm. Reported per step;
/// divide by N for ns per agent-step.
fn fleet_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("controller_step");
    for n in [10usize, 100, 1000, 4000, 10000] {
        let mut sim = Simulation::new(&fleet(n, 10.0));
        sim.step(&mut ()).unwrap();
        let mut frozen = FrozenStep::of(&sim);
        if n >= 4000 {
            group.sample_size(20);
        }
        group.bench_function(format!("usvs_{n}"), |b| {
            b.iter(|| {
                frozen.step();
                black_box(frozen.out[0].input)
            });
        });
    }
    // The same 1000 with the consensus links capped at 0.3 m (`controller.link_cap`, which
    // `petrel generate` writes): far from formation at the first step, most links bind.
    let mut sim = Simulation::new(&fleet_with(1000, 10.0, "\n[controller]\nlink_cap = 0.3\n"));
    sim.step(&mut ()).unwrap();
    let mut frozen = FrozenStep::of(&sim);
    group.bench_function("usvs_1000_link_cap", |b| {
        b.iter(|| {
            frozen.step();
            black_box(frozen.out[0].input)
        });
    });
    // The same 1000 with a radio at 30 % loss in bursts of 3 and 0.1 s latency: the clock
    // advances every step, so every step broadcasts and every link draws its packet.
    let radio = "\n[communication]\nloss = 0.3\nburst = 3.0\nlatency_s = 0.1\n";
    let mut sim = Simulation::new(&fleet_with(1000, 10.0, radio));
    sim.step(&mut ()).unwrap();
    let mut frozen = FrozenStep::of(&sim);
    group.bench_function("usvs_1000_lossy", |b| {
        b.iter(|| {
            frozen.t += 0.01;
            frozen.step();
            black_box(frozen.out[0].input)
        });
    });
    // The same radio at 10 Hz, each agent at its own phase: a link's state is renewed every
    // tenth step, and read as held on the other nine.
    let radio_10hz = format!("{radio}rate_hz = 10.0\n");
    let mut sim = Simulation::new(&fleet_with(1000, 10.0, &radio_10hz));
    sim.step(&mut ()).unwrap();
    let mut frozen = FrozenStep::of(&sim);
    group.bench_function("usvs_1000_lossy_10hz", |b| {
        b.iter(|| {
            frozen.t += 0.01;
            frozen.step();
            black_box(frozen.out[0].input)
        });
    });
    // The ideal and the lossy step on two threads: the lanes read the channel's views on
    // their own threads.
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    for (name, extra) in [
        ("usvs_1000_2_threads", ""),
        ("usvs_1000_lossy_2_threads", radio),
    ] {
        let mut sim = Simulation::new(&fleet_with(1000, 10.0, extra)).with_threads(2);
        pool.install(|| sim.step(&mut ()).unwrap());
        let mut frozen = FrozenStep::of(&sim);
        group.bench_function(name, |b| {
            b.iter(|| {
                pool.install(|| {
                    frozen.t += 0.01;
                    frozen.step();
                });
                black_box(frozen.out[0].input)
            });
        });
    }
    group.finish();
}

/// A campaign of 8 runs of 10 s of the paper's study on 1 and on 2 threads.
fn campaign(c: &mut Criterion) {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../scenarios/paper.toml"
    ))
    .unwrap()
    .replacen("duration = 80.0", "duration = 10.0", 1);
    let spec = SweepSpec {
        runs: 8,
        seed: 1,
        vary: vec![],
        jitter: 0.3,
        heading_jitter_deg: 10.0,
    };
    let mut group = c.benchmark_group("sweep");
    group.sample_size(10);
    for threads in [1usize, 2] {
        group.bench_function(format!("threads_{threads}"), |b| {
            b.iter(|| sweep(black_box(&text), &spec, None, threads, &|_, _| {}).unwrap());
        });
    }
    group.finish();
}

/// `petrel generate`'s work for a random layout and a kNN graph: the scenario text of N USVs.
fn generate_fleet(c: &mut Criterion) {
    use petrel_sim::generate::{GenerateSpec, GraphShape, Layout, generate};
    let mut group = c.benchmark_group("generate");
    group.sample_size(10);
    for n in [1000usize, 10000] {
        let spec = GenerateSpec::new(n, 0, Layout::Random, GraphShape::Knn(4), 7);
        group.bench_function(format!("random_knn4_{n}"), |b| {
            b.iter(|| generate(black_box(&spec)).unwrap().len());
        });
    }
    group.finish();
}

/// What `petrel check` computes of a generated fleet's graph and gains (Theorem 4, the
/// extremes of L + B, the gain condition): `check/usvs_N` the default path, and
/// `check_paths/{dense,sparse}_N` both paths, which set `DENSE_UP_TO`.
fn check_graph(c: &mut Criterion) {
    use petrel_consensus::spectral::Strategy;
    let analyse = |s: &petrel_sim::Scenario, strategy| {
        let k: Vec<f64> = s
            .agents()
            .iter()
            .map(petrel_sim::scenario::AgentConfig::gain)
            .collect();
        let zeta: Vec<f64> = k.iter().map(|k| k / 4.0).collect();
        s.graph().analyse(strategy, Some((&k, &zeta))).unwrap()
    };
    let mut group = c.benchmark_group("check");
    group.sample_size(10);
    for n in [1000usize, 10000] {
        let s = petrel_benches::fleet(n, 1.0);
        group.bench_function(format!("usvs_{n}"), |b| {
            b.iter(|| analyse(black_box(&s), Strategy::Auto));
        });
    }
    group.finish();
    let mut group = c.benchmark_group("check_paths");
    group.sample_size(10);
    for n in [8usize, 16, 32, 64, 128, 256] {
        let s = petrel_benches::fleet(n, 1.0);
        for (name, strategy) in [("dense", Strategy::Exact), ("sparse", Strategy::Sparse)] {
            group.bench_function(format!("{name}_{n}"), |b| {
                b.iter(|| analyse(black_box(&s), strategy));
            });
        }
    }
    group.finish();
}

criterion_group!(
    benches,
    check_graph,
    controller_step,
    whole_run,
    fleet_step,
    campaign,
    generate_fleet
);
criterion_main!(benches);
