//! Scale: grid and all-pairs neighbour search agree; sweeps are reproducible and independent
//! of thread count and sharding.

use petrel_core::param::ParamError;
use petrel_sim::generate::{GenerateError, GenerateSpec, GraphShape, Layout, generate};
use petrel_sim::record::Detail;
use petrel_sim::scenario::NeighbourSearchSpec;
use petrel_sim::sweep::{
    RunRow, Shard, SweepError, SweepSpec, Vary, parse_runs_csv, runs_csv, sweep,
};
use petrel_sim::{Scenario, Simulation, Summary};

fn summary(s: Scenario, search: NeighbourSearchSpec) -> String {
    let s = s.with_neighbour_search(search);
    let rec = Simulation::new(&s).record(Detail::Metrics).unwrap();
    serde_json::to_string(&Summary::of(&rec, "x", "y", s.duration())).unwrap()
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
    assert!(
        one.iter()
            .all(|r| r.status == petrel_sim::sweep::RunStatus::Ok),
        "{one:?}"
    );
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
        let err = sweep(&short_paper(), &spec, None, 1, &|_, _| {}).unwrap_err();
        let path = bad.split('=').next().unwrap();
        assert!(
            matches!(&err, SweepError::Vary { path: p, .. } if p == path),
            "{bad}: {err:?}"
        );
        let text = err.to_string();
        assert!(text.contains(path) && !text.contains("--"), "{text}");
    }
}

#[test]
fn campaign_errors_are_typed_and_name_no_flag() {
    let err = sweep("agents = [", &campaign(), None, 1, &|_, _| {}).unwrap_err();
    assert!(matches!(err, SweepError::Toml(_)), "{err:?}");
    let csv = runs_csv(&campaign().vary, &[]).replace('\n', "");
    // Every field after run, seed and status (the header's count) a number.
    let bad = format!(
        "{csv}\n0,1,exploded{}\n",
        ",0".repeat(csv.split(',').count() - 3)
    );
    match parse_runs_csv(&bad, &campaign().vary).unwrap_err() {
        SweepError::Row { line, message } => {
            assert_eq!(line, 2);
            assert!(message.contains("exploded"), "{message}");
        }
        other => panic!("{other:?}"),
    }
    let e = "controller.gain=1".parse::<Vary>().unwrap_err();
    assert!(!e.contains("--"), "{e}");
    let e = "3/2".parse::<Shard>().unwrap_err();
    assert!(!e.contains("--"), "{e}");
    let spec = GenerateSpec::new(0, 0, Layout::Ring, GraphShape::Ring, 1);
    assert_eq!(generate(&spec).unwrap_err(), GenerateError::NoVessels);
    let mut spec = GenerateSpec::new(3, 0, Layout::Ring, GraphShape::Ring, 1);
    spec.usv_limits.1 = -1.0;
    let e = generate(&spec).unwrap_err();
    assert!(
        matches!(e, GenerateError::Param(ParamError::NotPositive { value, .. }) if value < 0.0),
        "{e:?}"
    );
    assert!(!e.to_string().contains("--"), "{e}");
}

#[test]
fn a_categorical_parameter_draws_among_its_names() {
    let spec = SweepSpec {
        runs: 12,
        vary: vec!["avoidance.law=improved,none".parse().unwrap()],
        ..campaign()
    };
    assert_eq!(spec.vary[0].to_string(), "avoidance.law=improved,none");
    let rows = sweep(&short_paper(), &spec, None, 2, &|_, _| {}).unwrap();
    let law = |r: &RunRow| r.values[0].to_string();
    let with: Vec<&RunRow> = rows.iter().filter(|r| law(r) == "improved").collect();
    let without: Vec<&RunRow> = rows.iter().filter(|r| law(r) == "none").collect();
    assert_eq!(with.len() + without.len(), 12, "{rows:?}");
    assert!(!with.is_empty() && !without.is_empty());
    // The law really changes: without avoidance the starts that force crossings collide.
    assert!(with.iter().all(|r| r.collisions == 0), "{with:?}");
    assert!(without.iter().any(|r| r.collisions > 0), "{without:?}");
    // runs.csv writes the names and reads them back.
    let csv = runs_csv(&spec.vary, &rows);
    assert!(csv.lines().nth(1).unwrap().contains(&law(&rows[0])));
    let back = parse_runs_csv(&csv, &spec.vary).unwrap();
    assert_eq!(runs_csv(&spec.vary, &back), csv);
    assert_eq!(
        back.iter().map(law).collect::<Vec<_>>(),
        rows.iter().map(law).collect::<Vec<_>>()
    );
    // A name outside the list is refused on reading, naming the parameter.
    let tampered = csv.replacen(&format!(",{},", law(&rows[0])), ",classic,", 1);
    let e = parse_runs_csv(&tampered, &spec.vary)
        .unwrap_err()
        .to_string();
    assert!(e.contains("avoidance.law") && e.contains("classic"), "{e}");
    assert!("avoidance.law=improved".parse::<Vary>().is_err());
}
