//! Fuzzing parse → validate → a one-second run: arbitrary text, and random mutations of the
//! paper's scenario. Nothing may panic; a run either completes or stops with its error.
//! The number of cases is `PETREL_FUZZ_CASES` (default 300 each, for CI); set it to 100000
//! for a long local campaign.

use petrel_sim::record::Detail;
use petrel_sim::{Scenario, Simulation};
use proptest::prelude::*;
use proptest::test_runner::Config;

fn cases() -> u32 {
    std::env::var("PETREL_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(300)
}

fn paper() -> String {
    std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/paper.toml"
    ))
    .unwrap()
}

/// Parse, validate, and when valid run one second.
fn exercise(text: &str) {
    if let Ok(s) = Scenario::parse(text) {
        let seconds = s.duration().min(100.0 * s.dt());
        let s = s
            .with_duration(seconds)
            .expect("a shorter run of a valid scenario is valid");
        let _ = Simulation::new(&s).run_recorded(Detail::Metrics, |_| {});
    }
}

/// Values that stress a field: out of domain, non-finite, wrong type, huge.
fn value() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        Just("0".to_string()),
        Just("-1.0".to_string()),
        Just("1e308".to_string()),
        Just("1e-308".to_string()),
        Just("\"text\"".to_string()),
        Just("true".to_string()),
        Just("[]".to_string()),
        Just("[1.0, 2.0, 3.0]".to_string()),
        Just("{}".to_string()),
        (-1e6..1e6f64).prop_map(|x| format!("{x:?}")),
        (-3.0..3.0f64).prop_map(|x| format!("{x:?}")),
        (0u64..10_000).prop_map(|x| x.to_string()),
    ]
}

proptest! {
    #![proptest_config(Config { cases: cases(), failure_persistence: None, ..Config::default() })]

    #[test]
    fn arbitrary_text_never_panics(text in "\\PC{0,300}") {
        exercise(&text);
    }

    /// Replace the values of up to three assignments of the paper's file, and maybe drop or
    /// duplicate a line.
    #[test]
    fn mutated_scenarios_never_panic(
        picks in proptest::collection::vec((any::<prop::sample::Index>(), value()), 1..4),
        drop in proptest::option::of(any::<prop::sample::Index>()),
        dup in proptest::option::of(any::<prop::sample::Index>()),
    ) {
        let text = paper();
        let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
        let assignments: Vec<usize> = (0..lines.len()).filter(|&i| lines[i].contains(" = ") && !lines[i].trim_start().starts_with('#')).collect();
        for (at, v) in &picks {
            let i = assignments[at.index(assignments.len())];
            let key = lines[i].split(" = ").next().unwrap_or_default().to_string();
            lines[i] = format!("{key} = {v}");
        }
        if let Some(d) = drop {
            let i = d.index(lines.len());
            lines.remove(i);
        }
        if let Some(d) = dup {
            let i = d.index(lines.len());
            let copy = lines[i].clone();
            lines.insert(i, copy);
        }
        exercise(&lines.join("\n"));
    }
}
