//! Scale: grid and all-pairs neighbour search agree; sweeps are reproducible and independent
//! of thread count and sharding.

use petrel_sim::generate::{GenerateSpec, GraphShape, Layout, generate};
use petrel_sim::record::Detail;
use petrel_sim::scenario::NeighbourSearchSpec;
use petrel_sim::sweep::{RunRow, Shard, SweepSpec, Vary, parse_runs_csv, runs_csv, sweep};
use petrel_sim::{Scenario, Simulation, Summary};

fn summary(mut s: Scenario, search: NeighbourSearchSpec) -> String {
    s.file.simulation.neighbour_search = search;
    let rec = Simulation::new(&s)
        .run_recorded(Detail::Metrics, |_| {})
        .unwrap();
    serde_json::to_string(&Summary::of(&rec, "x", "y", s.file.simulation.duration)).unwrap()
}

#[test]
fn grid_and_all_pairs_give_the_same_summary() {
    // A crowded generated fleet (many encounters) and the paper's study.
    let text = generate(&GenerateSpec {
        duration: 10.0,
        ..GenerateSpec::new(30, 1, Layout::Random, GraphShape::Knn(3), 4)
    })
    .unwrap();
    let crowded = Scenario::parse(&text).unwrap();
    assert_eq!(
        summary(crowded.clone(), NeighbourSearchSpec::Grid),
        summary(crowded, NeighbourSearchSpec::AllPairs)
    );
    let paper = Scenario::load(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/paper.toml"
    )))
    .unwrap();
    assert_eq!(
        summary(paper.clone(), NeighbourSearchSpec::Grid),
        summary(paper, NeighbourSearchSpec::AllPairs)
    );
}

fn short_paper() -> String {
    std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/paper.toml"
    ))
    .unwrap()
    .replacen("duration = 80.0", "duration = 6.0", 1)
}

fn campaign() -> SweepSpec {
    SweepSpec {
        runs: 9,
        seed: 42,
        vary: vec![
            "controller.gain=1.5..2.5".parse::<Vary>().unwrap(),
            "agents.usv.params.m_u=22..28".parse().unwrap(),
        ],
        jitter: 0.3,
        heading_jitter_deg: 10.0,
    }
}

fn rows(threads: usize, shard: Option<Shard>) -> Vec<RunRow> {
    sweep(&short_paper(), &campaign(), shard, threads, &|_, _| {}).unwrap()
}

#[test]
fn a_sweep_is_reproducible_for_any_thread_count_and_sharding() {
    let one = rows(1, None);
    assert_eq!(one.len(), 9);
    assert!(one.iter().all(|r| r.status == "ok"), "{one:?}");
    // The draws differ from run to run.
    assert!(
        one.windows(2)
            .all(|w| w[0].values != w[1].values && w[0].seed != w[1].seed)
    );
    let csv = runs_csv(&campaign().vary, &one);
    assert_eq!(
        csv,
        runs_csv(&campaign().vary, &rows(2, None)),
        "thread count changed the rows"
    );
    assert_eq!(
        csv,
        runs_csv(&campaign().vary, &rows(1, None)),
        "not reproducible"
    );
    let mut merged: Vec<RunRow> = (0..3)
        .flat_map(|i| rows(2, Some(Shard { index: i, count: 3 })))
        .collect();
    merged.sort_by_key(|r| r.run);
    assert_eq!(
        csv,
        runs_csv(&campaign().vary, &merged),
        "sharding changed the rows"
    );
    // And runs.csv parses back to the same rows, byte for byte.
    assert_eq!(
        runs_csv(
            &campaign().vary,
            &parse_runs_csv(&csv, &campaign().vary).unwrap()
        ),
        csv
    );
}

#[test]
fn a_vary_path_that_matches_nothing_is_refused() {
    for bad in [
        "controller.gian=1..2",
        "agents.*.params.m_u=20..30",
        "agents[9].gain=1..2",
    ] {
        let spec = SweepSpec {
            vary: vec![bad.parse().unwrap()],
            ..campaign()
        };
        let err = sweep(&short_paper(), &spec, None, 1, &|_, _| {})
            .unwrap_err()
            .to_string();
        let name = bad.split('=').next().unwrap().rsplit('.').next().unwrap();
        assert!(
            err.contains(name) || err.contains("no such field"),
            "{bad}: {err}"
        );
    }
}
