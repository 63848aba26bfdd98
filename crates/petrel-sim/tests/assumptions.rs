//! The safety filter's assumptions (`docs/safety.md`) watched at run time: `summary.json`'s
//! `assumptions` counts the samples and agents that broke each, against the bounds the filter
//! itself uses.

use petrel_sim::metrics::TRANSIENT_S;
use petrel_sim::record::{Detail, Recording};
use petrel_sim::sample::AgentSample;
use petrel_sim::{Scenario, Simulation, Summary};

/// The limited study over 30 s with `[safety] params` set to `params`, recorded.
fn limited_recording(params: &str) -> (Scenario, Recording) {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/paper_limited.toml"
    ))
    .unwrap()
    .replacen("duration = 80.0", "duration = 30.0", 1)
    .replacen(
        "filter = \"cbf\"",
        &format!("filter = \"cbf\"\nparams = {{ {params} }}"),
        1,
    );
    let s = Scenario::parse(&text).unwrap();
    let rec = Simulation::new(&s).record(Detail::Full).unwrap();
    (s, rec)
}

/// [`limited_recording`]'s summary.
fn limited(params: &str) -> (Scenario, Summary) {
    let (s, rec) = limited_recording(params);
    let summary = Summary::of(&rec, "", "", s.duration());
    (s, summary)
}

/// The agent-samples after the transient at which `broken(agent, sample)` holds, counted
/// from the time series.
fn count(rec: &Recording, broken: impl Fn(usize, &AgentSample) -> bool) -> usize {
    (0..rec.len())
        .filter(|&k| rec.times[k] >= TRANSIENT_S)
        .map(|k| {
            (0..rec.names.len())
                .filter(|&i| broken(i, rec.agent(k, i)))
                .count()
        })
        .sum()
}

#[test]
fn the_observer_error_is_judged_against_estimate_error() {
    let (_, loose) = limited("estimate_error = 1.0");
    let a = loose.assumptions.unwrap();
    assert_eq!((a.observer_error.agents, a.observer_error.samples), (0, 0));
    assert!(a.observer_error.worst.is_none());
    let (_, tight) = limited("estimate_error = 0.001");
    let a = tight.assumptions.unwrap();
    assert_eq!(a.observer_error.agents, 5, "{a:?}");
    let worst = a.observer_error.worst.unwrap();
    assert!((worst.bound_m_s2 - 0.001).abs() < 1e-15);
    assert!(
        worst.value_m_s2 > worst.bound_m_s2 && worst.t_s >= 10.0,
        "{worst:?}"
    );
}

/// The drift budget shrinks as braking takes a larger share of the inputs, and the bound
/// reported is the one `Scenario::drift_budgets` derives.
#[test]
fn the_drift_is_judged_against_what_braking_leaves() {
    let (_, small) = limited("braking_fraction = 0.2");
    let (s, large) = limited("braking_fraction = 0.9");
    let (small, large) = (small.assumptions.unwrap(), large.assumptions.unwrap());
    assert!(
        large.drift.samples > small.drift.samples,
        "{small:?} {large:?}"
    );
    let worst = large.drift.worst.unwrap();
    let budgets = s.drift_budgets().unwrap();
    assert!(budgets.iter().all(|b| *b > 0.0), "{budgets:?}");
    let i = s
        .agents()
        .iter()
        .position(|a| a.name() == worst.agent)
        .unwrap();
    assert!(
        (worst.bound_m_s2 - budgets[i]).abs() < 1e-12,
        "{worst:?} {budgets:?}"
    );
    assert!(worst.value_m_s2 > worst.bound_m_s2);
}

#[test]
fn without_a_filter_there_is_nothing_to_assume() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/paper.toml"
    ))
    .unwrap()
    .replacen("duration = 80.0", "duration = 2.0", 1);
    let s = Scenario::parse(&text).unwrap();
    let rec = Simulation::new(&s).record(Detail::Metrics).unwrap();
    assert!(Summary::of(&rec, "", "", 2.0).assumptions.is_none());
    assert!(s.drift_budgets().is_none() && s.short_range().is_none());
}

/// The counts are those of the time series, sample by sample.
#[test]
fn the_counts_are_the_time_series() {
    let (s, rec) = limited_recording("braking_fraction = 0.9, estimate_error = 0.01");
    let a = Summary::of(&rec, "", "", s.duration()).assumptions.unwrap();
    let budgets = s.drift_budgets().unwrap();
    let drift = count(&rec, |i, x| x.lumped.norm() > budgets[i]);
    let observer = count(&rec, |_, x| {
        let e = x.lumped - x.command.lumped_estimate;
        e.x.abs().max(e.y.abs()) > 0.01
    });
    assert!(drift > 0 && observer > 0, "{drift} {observer}");
    assert_eq!(
        (a.drift.samples, a.observer_error.samples),
        (drift, observer)
    );
}

/// Each broken assumption is an event: per agent, breach and recovery rows alternate, begin
/// with a breach, and each breach opens a run of breaking samples that the time series
/// shows, with the value the metrics measured above the bound.
#[test]
fn every_breach_is_an_event_and_each_ends() {
    use petrel_sim::record::EventKind;
    let (s, rec) = limited_recording("estimate_error = 0.02");
    let summary = Summary::of(&rec, "", "", s.duration());
    let a = summary.assumptions.unwrap();
    let budgets = s.drift_budgets().unwrap();
    let kinds = [
        (
            EventKind::ObserverErrorBreach,
            EventKind::ObserverErrorWithin,
        ),
        (EventKind::DriftBreach, EventKind::DriftWithin),
    ];
    for (k, (broke, held)) in kinds.into_iter().enumerate() {
        let mut agents = 0;
        for (i, budget) in budgets.iter().enumerate() {
            let rows: Vec<_> = rec
                .events
                .iter()
                .filter(|e| e.own == i && (e.kind == broke || e.kind == held))
                .collect();
            agents += usize::from(!rows.is_empty());
            for (n, e) in rows.iter().enumerate() {
                assert_eq!(e.other, i, "an agent's own assumption");
                assert_eq!(e.kind, if n % 2 == 0 { broke } else { held }, "{e:?}");
                assert!(e.t >= TRANSIENT_S);
                let bound = [0.02, *budget][k];
                if e.kind == broke {
                    assert!(e.value.is_finite() && e.value > bound, "{e:?}");
                } else {
                    assert!(e.value.is_nan());
                }
            }
        }
        let expected = [a.observer_error.agents, a.drift.agents][k];
        assert_eq!(agents, expected, "{broke:?}: agents with rows");
        assert!(expected > 0, "the fixture breaks {broke:?}");
    }
}

/// An infeasible step is an event naming the pair of the smallest barrier and its value, and
/// the steps in infeasible runs add up to the summary's count.
#[test]
fn infeasible_steps_are_events_with_their_pair() {
    use petrel_sim::generate::{GenerateSpec, GraphShape, Layout, generate};
    use petrel_sim::record::EventKind;
    let spec = GenerateSpec {
        duration: 15.0,
        link_cap: None,
        ..GenerateSpec::new(40, 0, Layout::Random, GraphShape::Knn(4), 3)
    };
    let s = Scenario::parse(&generate(&spec).unwrap()).unwrap();
    let rec = Simulation::new(&s).record(Detail::Full).unwrap();
    let summary = Summary::of(&rec, "", "", s.duration());
    let infeasible = summary.safety.infeasible_steps;
    assert!(infeasible > 0, "the fixture has infeasible steps");
    let dt = s.dt();
    let mut steps = 0.0;
    for i in 0..rec.names.len() {
        let mut open: Option<f64> = None;
        for e in rec.events.iter().filter(|e| e.own == i) {
            match e.kind {
                EventKind::Infeasible => {
                    assert!(open.is_none() && e.other != i, "{e:?}");
                    assert!(e.value.is_finite());
                    open = Some(e.t);
                }
                EventKind::Feasible => steps += (e.t - open.take().expect("opened")) / dt,
                _ => {}
            }
        }
        if let Some(t) = open {
            steps += (rec.times[rec.len() - 1] + dt - t) / dt;
        }
    }
    assert!(
        (steps - infeasible as f64).abs() < 0.5,
        "{steps} steps in runs against {infeasible}"
    );
}
