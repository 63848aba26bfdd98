//! A run on several threads is the run on one, byte for byte: across the step's stages that
//! split (search, avoidance, law, filter, observers, plants, the recorder's samples and pairs)
//! and the ones that stay serial (a radio's links, traffic, obstacles, the recorder's
//! bookkeeping), with a full recording.

use petrel_sim::generate::{GenerateSpec, GraphShape, Layout, generate};
use petrel_sim::record::Detail;
use petrel_sim::scenario::SafetyFilterKind;
use petrel_sim::{Scenario, Simulation, Summary};

/// summary.json, events.csv and timeseries.csv of `scenario` stepped on `threads` threads.
fn outputs(scenario: &Scenario, threads: usize) -> (String, Vec<u8>, Vec<u8>) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let mut sim = Simulation::new(scenario).with_threads(threads);
        assert_eq!(sim.controller().lanes() > 1, threads > 1, "split as asked");
        let rec = sim.record(Detail::Full).unwrap();
        let summary = Summary::of(&rec, "threads", "improved", scenario.duration());
        let (mut events, mut series) = (Vec::new(), Vec::new());
        rec.write_events_csv(&mut events).unwrap();
        rec.write_csv(&mut series).unwrap();
        (serde_json::to_string(&summary).unwrap(), events, series)
    })
}

fn crowd(extra: &str) -> Scenario {
    let text = generate(&GenerateSpec {
        duration: 8.0,
        ..GenerateSpec::new(120, 2, Layout::Random, GraphShape::Knn(4), 5)
    })
    .unwrap();
    Scenario::parse(&(text + extra)).unwrap()
}

#[test]
fn an_unfiltered_crowd_among_traffic_and_an_island_is_the_same_on_two_threads() {
    let world = "\n[[traffic]]\nname = \"Ship\"\nposition = [-30.0, 0.0]\nheading_deg = 0.0\n\
                 speed = 1.5\n\n[[obstacles]]\nkind = \"circle\"\ncenter = [-14.0, 26.0]\n\
                 radius = 2.0\n";
    // Without the filter, so that pairs close in within r₃ and the event log fills.
    let s = crowd(world).with_safety(SafetyFilterKind::None);
    let one = outputs(&s, 1);
    let events = String::from_utf8_lossy(&one.1).lines().count();
    assert!(
        events > 10,
        "the crowd has encounters to log: {events} lines"
    );
    assert!(one == outputs(&s, 2), "the outputs differ on two threads");
}

#[test]
fn a_filtered_crowd_over_a_lossy_radio_is_the_same_on_two_threads() {
    let radio = "\n[communication]\nloss = 0.2\nburst = 2.0\nlatency_s = 0.05\nseed = 3\n";
    let s = crowd(radio);
    let one = outputs(&s, 1);
    assert!(one.0.contains("\"delivered_fraction\""), "{}", one.0);
    assert!(one == outputs(&s, 2), "the outputs differ on two threads");
}
