//! A switching communication graph (`[[graph.switch]]`, `[graph.markov]`): a schedule switches
//! the consensus errors at its times and records the links it removed and added; a switch to
//! the same graph changes nothing, to the byte; a Markov chain is seeded, jumps about as often
//! as its mean dwell says, and the team still reaches its slots; and bad schedules are named.

use petrel_sim::record::{Detail, EventKind};
use petrel_sim::{Recording, Scenario, Simulation, Summary};

fn run(text: &str) -> (Recording, Summary) {
    let scenario = Scenario::parse(text).unwrap();
    let rec = Simulation::new(&scenario).record(Detail::Full).unwrap();
    let summary = Summary::of(&rec, "paper", "improved", scenario.duration());
    (rec, summary)
}

fn bytes(rec: &Recording) -> (Vec<u8>, Vec<u8>) {
    let (mut series, mut events) = (Vec::new(), Vec::new());
    rec.write_csv(&mut series).unwrap();
    rec.write_events_csv(&mut events).unwrap();
    (series, events)
}

/// The paper's team on a chain: USV4 (hears the leader) – UAV – USV1 – USV2 – USV3. Against
/// the paper's graph it lacks UAV–USV2 and USV1–USV3, and adds USV2–USV3.
const CHAIN: &str = "links = [[4, 0, 1.0], [0, 1, 1.0], [1, 2, 1.0], [2, 3, 1.0]]\n";

/// The paper's graph again, as a `[[graph.switch]]` entry.
const PAPER_GRAPH: &str = "adjacency = [[0, 1, 1, 0, 1], [1, 0, 1, 1, 0], [1, 1, 0, 0, 0], \
                           [0, 1, 0, 0, 0], [1, 0, 0, 0, 0]]\n";

fn switch(t: f64, graph: &str) -> String {
    format!("\n[[graph.switch]]\nt_s = {t}\n{graph}")
}

/// To the chain at 20 s and back at 40 s: the links removed and added are events at those
/// times, the summary counts two switches and the time in each graph, and the team ends at
/// its slots.
#[test]
fn a_schedule_switches_at_its_times_and_records_the_links() {
    let text = Scenario::PAPER_TOML.to_string() + &switch(20.0, CHAIN) + &switch(40.0, PAPER_GRAPH);
    let (rec, summary) = run(&text);
    let changes: Vec<(EventKind, f64, &str, &str)> = rec
        .events
        .iter()
        .filter(|e| matches!(e.kind, EventKind::LinkRemoved | EventKind::LinkAdded))
        .map(|e| (e.kind, e.t, rec.name(e.own), rec.name(e.other)))
        .collect();
    let (removed, added) = (EventKind::LinkRemoved, EventKind::LinkAdded);
    assert_eq!(
        changes,
        [
            (removed, 20.0, "UAV", "USV2"),
            (removed, 20.0, "USV1", "USV3"),
            (added, 20.0, "USV2", "USV3"),
            (removed, 40.0, "USV2", "USV3"),
            (added, 40.0, "UAV", "USV2"),
            (added, 40.0, "USV1", "USV3"),
        ]
    );
    let switching = summary.switching.unwrap();
    assert_eq!(switching.switches, 2);
    let times = &switching.time_in_graph_s;
    // Graph 2, the paper's again, counts as a graph of its own.
    let expected = [20.0, 20.0, 40.0];
    assert!(
        times
            .iter()
            .zip(expected)
            .all(|(t, e)| (t - e).abs() < 1e-6),
        "{times:?}"
    );
    assert_eq!(
        summary.agents_at_slot, 5,
        "{:?}",
        summary.final_tracking_error_m
    );
}

/// Switching to a copy of `[graph]` leaves the run byte-identical to one that never switches
/// (only the summary's `switching` block tells them apart); switching to the chain does not.
#[test]
fn switching_to_the_same_graph_changes_nothing() {
    let (fixed, fixed_summary) = run(Scenario::PAPER_TOML);
    let same = Scenario::PAPER_TOML.to_string() + &switch(20.0, PAPER_GRAPH);
    let (rec, mut summary) = run(&same);
    assert!(
        bytes(&rec) == bytes(&fixed),
        "a switch to the same graph moved the run"
    );
    assert_eq!(summary.switching.take().unwrap().switches, 1);
    assert_eq!(
        serde_json::to_string(&summary).unwrap(),
        serde_json::to_string(&fixed_summary).unwrap()
    );
    let chain = Scenario::PAPER_TOML.to_string() + &switch(20.0, CHAIN);
    let (rec, _) = run(&chain);
    assert!(
        bytes(&rec).0 != bytes(&fixed).0,
        "the chain changed nothing"
    );
}

/// A Markov chain between the paper's graph and the chain, 4 s between jumps on average: two
/// runs are identical, the 80 s hold about 20 jumps, and the team still reaches its slots
/// (at consensus every graph's errors vanish, so switching leaves the formation alone).
#[test]
fn markov_switching_is_seeded_and_keeps_the_formation() {
    let text = Scenario::PAPER_TOML.to_string()
        + "\n[graph.markov]\nmean_dwell_s = 4.0\nseed = 5\n[[graph.switch]]\n"
        + CHAIN;
    let (a, summary) = run(&text);
    let (b, _) = run(&text);
    assert!(bytes(&a) == bytes(&b), "two runs of one seed differ");
    let switching = summary.switching.unwrap();
    // Poisson with mean 20: 8 to 35 holds all but about 10⁻³ of the seeds.
    assert!((8..=35).contains(&switching.switches), "{switching:?}");
    let total: f64 = switching.time_in_graph_s.iter().sum();
    assert!((total - 80.0).abs() < 1e-6, "{switching:?}");
    assert_eq!(
        summary.agents_at_slot, 5,
        "{:?}",
        summary.final_tracking_error_m
    );
    let other_seed = text.replace("seed = 5", "seed = 6");
    let (c, _) = run(&other_seed);
    assert!(bytes(&c) != bytes(&a), "the seed changed nothing");
}

#[test]
fn a_bad_schedule_is_named() {
    let paper = Scenario::PAPER_TOML;
    for (extra, field) in [
        (
            "\n[[graph.switch]]\n".to_string() + CHAIN,
            "graph.switch[0].t_s",
        ),
        (
            switch(20.0, CHAIN) + &switch(10.0, CHAIN),
            "graph.switch[1].t_s",
        ),
        (switch(-1.0, CHAIN), "graph.switch[0].t_s"),
        (
            "\n[graph.markov]\nmean_dwell_s = 4.0\n".to_string() + &switch(5.0, CHAIN),
            "graph.switch[0].t_s",
        ),
        (
            "\n[graph.markov]\nmean_dwell_s = 4.0\n".to_string(),
            "graph.markov",
        ),
        (
            "\n[graph.markov]\nmean_dwell_s = 0.0\n[[graph.switch]]\n".to_string() + CHAIN,
            "graph.markov.mean_dwell_s",
        ),
        // USV3 is heard by nobody it can hear through.
        (
            switch(5.0, "links = [[4, 0, 1.0], [0, 1, 1.0], [1, 2, 1.0]]\n"),
            "graph.switch[0]",
        ),
        (
            switch(5.0, "links = [[4, 9, 1.0]]\n"),
            "graph.switch[0].links[0]",
        ),
        (
            switch(5.0, &format!("{CHAIN}leader = [0, 0, 0, 0, -1]\n")),
            "graph.switch[0].leader[4]",
        ),
        (switch(5.0, &format!("{CHAIN}weight = 2\n")), "weight"),
    ] {
        let e = Scenario::parse(&format!("{paper}{extra}"))
            .unwrap_err()
            .to_string();
        assert!(e.contains(field), "{extra}: {e}");
    }
}
