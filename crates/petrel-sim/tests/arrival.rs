//! Time to formation (`summary.json`'s `arrival`): each agent's first time within the slot
//! tolerance of its slot, against its free-motion bound, the straight run at its speed cap.

use petrel_core::Vec2;
use petrel_sim::metrics::SLOT_TOLERANCE_M;
use petrel_sim::record::{Detail, Recording};
use petrel_sim::{Scenario, Simulation, Summary};

fn limited(edits: &[(&str, &str)]) -> Scenario {
    let mut text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/paper_limited.toml"
    ))
    .unwrap();
    for (from, to) in edits {
        assert!(text.contains(from), "fixture lacks {from:?}");
        text = text.replacen(from, to, 1);
    }
    Scenario::parse(&text).unwrap()
}

fn run(s: &Scenario) -> (Recording, Summary) {
    let rec = Simulation::new(s).record(Detail::Full).unwrap();
    let summary = Summary::of(&rec, "", "", s.duration());
    (rec, summary)
}

/// With the leader at rest every slot is fixed, and the bound is the first sample at which a
/// run at the filter's `max_speed` (0.8 m/s, below a hull's 4.49 m/s at 30 N) from the
/// start covers the distance to the slot less the tolerance.
#[test]
fn the_free_motion_bound_is_the_straight_run_at_the_cap() {
    let s = limited(&[
        ("velocity = [0.5, 0.0]", "velocity = [0.0, 0.0]"),
        ("duration = 80.0", "duration = 40.0"),
    ]);
    let (rec, summary) = run(&s);
    let dt = s.dt();
    let leader = Vec2::new(6.0, 2.0);
    let a = &summary.arrival;
    assert_eq!(
        a.free_motion_s.len(),
        5,
        "every agent is capped by the filter"
    );
    for (i, agent) in s.agents().iter().enumerate() {
        assert_eq!(s.speed_cap(i), Some(0.8));
        let distance = (leader + agent.offset() - rec.agent(0, i).position).norm();
        let expected = ((distance - SLOT_TOLERANCE_M).max(0.0) / 0.8 / dt).ceil() * dt;
        let bound = a.free_motion_s[agent.name()].unwrap();
        assert!(
            (bound - expected).abs() <= 1.01 * dt,
            "{}: bound {bound} s, expected {expected} s ({distance} m at 0.8 m/s)",
            agent.name()
        );
    }
    assert!(
        a.free_motion_latest_s.unwrap() > 1.0,
        "some slot is metres away"
    );
}

/// Each agent arrives, no sooner than its bound allows (the filter keeps it under its speed
/// cap), and the latest and median are those of the agents' times.
#[test]
fn every_agent_arrives_no_sooner_than_its_bound() {
    let s = limited(&[]);
    let (_, summary) = run(&s);
    let a = &summary.arrival;
    assert_eq!((a.arrived, a.agents), (5, 5));
    let mut times: Vec<f64> = a.first_within_s.values().map(|t| t.unwrap()).collect();
    times.sort_by(f64::total_cmp);
    assert_eq!(a.latest_s, times.last().copied());
    assert_eq!(a.median_s, Some(times[2]));
    for (name, t) in &a.first_within_s {
        let bound = a.free_motion_s[name].unwrap();
        assert!(
            t.unwrap() >= bound - 1e-9,
            "{name} arrived at {t:?} before its bound {bound}"
        );
    }
}

/// A run too short to arrive reports who did not: no latest arrival, and the free-motion
/// bound of a slot the cap cannot reach in time is null.
#[test]
fn a_team_that_has_not_arrived_says_so() {
    let s = limited(&[
        ("velocity = [0.5, 0.0]", "velocity = [0.0, 0.0]"),
        ("duration = 80.0", "duration = 1.5"),
    ]);
    let (_, summary) = run(&s);
    let a = &summary.arrival;
    assert!(a.arrived < a.agents, "{a:?}");
    assert_eq!(a.latest_s, None);
    let never = a.first_within_s.values().filter(|t| t.is_none()).count();
    assert_eq!(never, a.agents - a.arrived);
    assert!(a.free_motion_s.values().any(Option::is_none), "{a:?}");
}

/// `simulation.slot_tolerance` sets what counts as arrived: a wider one is reached no later,
/// and a bad one is refused by name.
#[test]
fn the_slot_tolerance_is_the_scenarios() {
    let (_, default) = run(&limited(&[]));
    let wide = limited(&[("substeps = 1", "substeps = 1\nslot_tolerance = 2.0")]);
    let (_, wide) = run(&wide);
    assert_eq!(
        (
            default.arrival.slot_tolerance_m,
            wide.arrival.slot_tolerance_m
        ),
        (0.5, 2.0)
    );
    for (name, t) in &wide.arrival.first_within_s {
        let (t, before) = (t.unwrap(), default.arrival.first_within_s[name].unwrap());
        assert!(t <= before, "{name}: {t} after {before}");
    }
    assert!(wide.arrival.latest_s < default.arrival.latest_s);
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/paper_limited.toml"
    ))
    .unwrap()
    .replacen("substeps = 1", "substeps = 1\nslot_tolerance = -1.0", 1);
    let err = Scenario::parse(&text).unwrap_err().to_string();
    assert!(err.contains("simulation.slot_tolerance"), "{err}");
}
