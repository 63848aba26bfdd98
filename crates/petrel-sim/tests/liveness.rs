//! Liveness: one vessel held back does not hold up the team (`controller.link_cap`,
//! `docs/safety.md`, "Time to formation").

use petrel_sim::record::{Detail, EventKind, Recording};
use petrel_sim::{Scenario, Simulation, Summary};
use std::fmt::Write as _;

/// Four USVs in a chain A–B–C–D, all hearing a leader that moves at 0.5 m/s; D's surge is
/// limited to `d_thrust` (N), so that it falls behind. `cap` is `controller.link_cap`.
fn chain(cap: Option<f64>, d_thrust: f64) -> Summary {
    chain_recorded(cap, d_thrust).0
}

/// [`chain`] with its recording.
fn chain_recorded(cap: Option<f64>, d_thrust: f64) -> (Summary, Recording) {
    let mut text = String::from(
        "name = \"held-back\"\n\
         [simulation]\nduration = 60.0\n\
         [leader]\nkind = \"line\"\nstart = [0.0, 0.0]\nvelocity = [0.5, 0.0]\n\
         [graph]\nleader = [1.0, 1.0, 1.0, 1.0]\nlinks = [[0, 1, 1.0], [1, 2, 1.0], [2, 3, 1.0]]\n\
         [avoidance]\nlaw = \"none\"\n[disturbance]\nkind = \"none\"\n",
    );
    if let Some(cap) = cap {
        let _ = write!(text, "[controller]\nlink_cap = {cap:?}\n");
    }
    for (k, name) in ["A", "B", "C", "D"].iter().enumerate() {
        let y = 3.0 * k as f64;
        let thrust = if *name == "D" { d_thrust } else { 20.0 };
        let _ = write!(
            text,
            "[[agents]]\nkind = \"usv\"\nname = \"{name}\"\nposition = [0.0, {y:?}]\n\
             offset = [0.0, {y:?}]\nlimits = {{ tau_u = {thrust:?}, tau_r = 10.0 }}\n"
        );
    }
    let scenario = Scenario::parse(&text).unwrap();
    let rec = Simulation::new(&scenario).record(Detail::Full).unwrap();
    let summary = Summary::of(&rec, "held-back", "none", scenario.duration());
    (summary, rec)
}

fn error(s: &Summary, agent: &str) -> f64 {
    s.tracking_error_last10s_m[agent]
}

/// D, at 0.5 N of thrust, cannot keep up and ends over 10 m behind. With its link's pull
/// capped at 0.5 m its neighbours stay within the slot tolerance of their slots; with the
/// paper's law (no cap) C is dragged 4.2 m from its slot, B 1.7 m and A 0.8 m.
#[test]
fn one_held_back_vessel_does_not_hold_up_the_team() {
    let capped = chain(Some(0.5), 0.5);
    let paper = chain(None, 0.5);
    for s in [&capped, &paper] {
        assert!(error(s, "D") > 10.0, "D is held back: {}", error(s, "D"));
    }
    for agent in ["A", "B", "C"] {
        assert!(
            error(&capped, agent) < 0.5,
            "{agent} with the cap: {} m",
            error(&capped, agent)
        );
    }
    // Measured 0.316 m: the cap binds on position and velocity alike (capping the position
    // term alone leaves C at 0.384 m).
    let c = error(&capped, "C");
    assert!((c - 0.316).abs() < 0.01, "C with the cap: {c} m");
    assert!(
        error(&paper, "C") > 4.0,
        "C without the cap: {}",
        error(&paper, "C")
    );
    assert!(
        error(&paper, "A") > 0.5,
        "A without the cap: {}",
        error(&paper, "A")
    );
}

/// A team that can keep its formation never sees the cap: its outputs are the paper law's,
/// bit for bit.
#[test]
fn a_team_within_the_cap_runs_the_papers_law() {
    let capped = chain(Some(0.5), 20.0);
    let paper = chain(None, 20.0);
    assert_eq!(
        capped.tracking_error_last10s_m, paper.tracking_error_last10s_m,
        "every link stays within 0.5 m"
    );
    assert_eq!(capped.final_tracking_error_m, paper.final_tracking_error_m);
}

#[test]
fn a_cap_must_be_positive() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/paper.toml"
    ))
    .unwrap();
    let text = text.replacen("[controller]", "[controller]\nlink_cap = -1.0", 1);
    let err = Scenario::parse(&text).unwrap_err().to_string();
    assert!(err.contains("controller.link_cap"), "{err}");
}

/// A stall is an agent short of its slot making no progress: in the chain, D alone with the
/// cap (it falls behind from the observer's transient to the end, 50 s), all four without
/// it; the paper's study, which settles within 7 s, has none.
#[test]
fn a_stall_is_an_agent_short_of_its_slot_making_no_progress() {
    let (summary, rec) = chain_recorded(Some(0.5), 0.5);
    let capped = summary.arrival;
    assert_eq!((capped.stalled_agents, capped.stalls), (1, 1), "{capped:?}");
    // One `stall` row, when D has gone 5 s without progress after the transient.
    let rows: Vec<_> = rec
        .events
        .iter()
        .filter(|e| matches!(e.kind, EventKind::Stall | EventKind::Progress))
        .collect();
    assert_eq!(rows.len(), 1, "{rows:?}");
    let (e, d) = (rows[0], 3);
    assert!(e.kind == EventKind::Stall && e.own == d && (e.t - 15.0).abs() < 1e-9);
    assert!(e.value > 0.5, "D is {} m from its slot", e.value);
    let longest = capped.longest_stall_s.unwrap();
    assert!(
        (longest - 50.0).abs() < 0.02,
        "D stalls to the end: {longest} s"
    );
    let paper = chain(None, 0.5).arrival;
    assert_eq!(paper.stalled_agents, 4, "{paper:?}");
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/paper.toml"
    ))
    .unwrap();
    let study = Scenario::parse(&text).unwrap();
    let rec = Simulation::new(&study).record(Detail::Metrics).unwrap();
    let arrival = Summary::of(&rec, "", "", study.duration()).arrival;
    assert_eq!((arrival.stalls, arrival.longest_stall_s), (0, None));
}
