//! The radio between the agents (`[communication]`) in closed loop: a radio that is ideal in
//! effect is the paper's run to the byte; loss and latency are what the summary reports; the
//! safety filter keeps a limited team apart on stale states, where the same team without it
//! collides; the delay margin of `petrel check` separates a converging team from a diverging
//! one; and a range-limited team's graph switches as it splits and rejoins.

use petrel_formation::{ChannelParams, RadioChannel};
use petrel_sim::record::{Detail, EventKind};
use petrel_sim::{Recording, Scenario, SimError, Simulation, Summary};
use proptest::prelude::*;

fn run(text: &str) -> Result<(Recording, Summary), SimError> {
    let scenario = Scenario::parse(text).unwrap();
    let rec = Simulation::new(&scenario).record(Detail::Full)?;
    let summary = Summary::of(&rec, "paper", "improved", scenario.duration());
    Ok((rec, summary))
}

fn json(s: &Summary) -> String {
    serde_json::to_string_pretty(s).unwrap()
}

/// The paper's study with |τ_u| ≤ 30 N and |τ_r| ≤ 10 N·m on every USV.
fn limited_paper(filter: &str) -> String {
    let text = Scenario::PAPER_TOML
        .replace(
            "kind = \"usv\"\n",
            "kind = \"usv\"\nlimits = { tau_u = 30.0, tau_r = 10.0 }\n",
        )
        .replacen("filter = \"none\"", &format!("filter = \"{filter}\""), 1);
    assert_eq!(text.matches("tau_u = 30.0").count(), 4, "four USVs limited");
    text
}

const LOSSY: &str = "\n[communication]\nloss = 0.3\nlatency_s = 0.2\nseed = 4\n";

/// A radio with no loss, no latency, a broadcast every step and a range no pair reaches goes
/// through every view of the channel, and gives the paper's run to the byte, both ways.
#[test]
fn a_radio_that_carries_everything_at_once_is_the_paper() {
    let scenario = Scenario::paper();
    for avoidance in [
        petrel_sim::scenario::AvoidanceLaw::Improved,
        petrel_sim::scenario::AvoidanceLaw::None,
    ] {
        let s = scenario.clone().with_avoidance(avoidance);
        let ideal = Simulation::new(&s).record(Detail::Full).unwrap();
        let params = ChannelParams {
            range_m: 1e9,
            ..ChannelParams::default()
        };
        let radio = RadioChannel::new(params, s.agents().len(), s.dt()).unwrap();
        let rec = Simulation::new(&s)
            .map_controller(|c| c.with_channel(radio))
            .record(Detail::Full)
            .unwrap();
        let mut a = Vec::new();
        let mut b = Vec::new();
        ideal.write_csv(&mut a).unwrap();
        rec.write_csv(&mut b).unwrap();
        assert!(a == b, "{avoidance:?}: time series differ");
        let mut summary = Summary::of(&rec, "paper", "x", s.duration());
        // The radio reports what it carried; the rest is the paper's.
        let carried = summary.communication.take().unwrap();
        assert!((carried.delivered_fraction - 1.0).abs() < 1e-12);
        assert!(carried.mean_age_s.abs() < 1e-12);
        assert_eq!(
            json(&summary),
            json(&Summary::of(&ideal, "paper", "x", s.duration()))
        );
    }
}

/// 30 % loss and 0.2 s latency: the summary reports about 70 % delivered and states about
/// 0.2 s old; held states of a moving team leave it offset from its slots (each hop lags
/// v·τ), which extrapolation removes.
#[test]
fn loss_and_latency_are_reported_and_extrapolation_removes_the_lag() {
    let (_, held) = run(&(Scenario::PAPER_TOML.to_string() + LOSSY)).unwrap();
    let c = held.communication.unwrap();
    assert!((c.delivered_fraction - 0.7).abs() < 0.02, "{c:?}");
    assert!((c.mean_age_s - 0.2).abs() < 0.01, "{c:?}");
    let (_, moved) =
        run(&(Scenario::PAPER_TOML.to_string() + LOSSY + "extrapolate = true\n")).unwrap();
    let worst = |s: &Summary| {
        s.tracking_error_last10s_m
            .values()
            .copied()
            .fold(0.0, f64::max)
    };
    assert!(worst(&held) > 0.5, "held states lag: {}", worst(&held));
    assert!(worst(&moved) < 0.1, "extrapolated: {}", worst(&moved));
    assert!(held.unsettled.is_none() && moved.unsettled.is_none());
}

/// Measured: with the filter the closest pair stays 1.278 m apart (2r₁ = 1 m); without it
/// USV1 and USV3 come within 0.600 m.
#[test]
fn the_filter_keeps_the_limited_paper_study_apart_on_stale_states() {
    let (_, with) = run(&(limited_paper("cbf") + LOSSY)).unwrap();
    assert!(with.collisions.is_empty(), "{:?}", with.collisions);
    assert!(with.min_distance_m.unwrap() > with.collision_distance_m);
    let (_, without) = run(&(limited_paper("none") + LOSSY)).unwrap();
    assert!(!without.collisions.is_empty(), "the twin must collide");
}

/// `petrel generate --usvs 100 --layout random --seed 1 --tau-u 30`, 30 % loss, 0.2 s
/// latency, 30 s. Measured: with the filter no hulls touch; without it they do.
#[test]
fn a_generated_crossing_of_100_stays_apart_on_stale_states() {
    use petrel_sim::generate::{GenerateSpec, GraphShape, Layout, generate};
    let spec = GenerateSpec {
        duration: 30.0,
        usv_limits: (30.0, 10.0),
        ..GenerateSpec::new(100, 0, Layout::Random, GraphShape::Knn(4), 1)
    };
    let text = generate(&spec).unwrap() + LOSSY;
    assert!(text.contains("filter = \"cbf\""));
    let summary = |text: &str| {
        let s = Scenario::parse(text).unwrap();
        let rec = Simulation::new(&s).record(Detail::Metrics).unwrap();
        Summary::of(&rec, "crowd", "improved", s.duration())
    };
    let with = summary(&text);
    assert!(with.collisions.is_empty(), "{:?}", &with.collisions[..1]);
    assert!(with.communication.unwrap().delivered_fraction < 0.72);
    let without = summary(&text.replacen("filter = \"cbf\"", "filter = \"none\"", 1));
    assert!(without.collision_pairs > 0, "the twin must collide");
}

/// Random connected undirected graphs of the paper's five agents (a random tree plus extra
/// links, the leader heard by one to three agents) and a gain.
fn team() -> impl Strategy<Value = (Vec<(usize, usize, f64)>, Vec<f64>, f64)> {
    let tree = proptest::collection::vec((0.0..1.0f64, 0.5..2.0f64), 4);
    let extra = proptest::collection::vec((0..5usize, 0..5usize, 0.5..2.0f64), 0..3);
    let leaders = proptest::collection::vec((0..5usize, 0.5..1.5f64), 1..3);
    (tree, extra, leaders, 1.0..4.0f64).prop_map(|(tree, extra, leaders, k)| {
        let mut links: Vec<(usize, usize, f64)> = tree
            .iter()
            .enumerate()
            .map(|(i, &(u, w))| (i + 1, (u * (i + 1) as f64) as usize, w))
            .collect();
        links.extend(extra.into_iter().filter(|(i, j, _)| i != j));
        links.sort_by_key(|&(i, j, _)| (i.min(j), i.max(j)));
        links.dedup_by_key(|&mut (i, j, _)| (i.min(j), i.max(j)));
        let mut leader = vec![0.0; 5];
        for (i, w) in leaders {
            leader[i] += w;
        }
        (links, leader, k)
    })
}

/// The paper's study with `graph` and gain `k`, the leader at rest, for 60 s, with own
/// state and the neighbours' `latency` old (`self_delay`): the delayed consensus the margin
/// is about.
fn delayed_team(links: &[(usize, usize, f64)], leader: &[f64], k: f64, latency: f64) -> String {
    let start = Scenario::PAPER_TOML.find("[graph]").unwrap();
    let end = Scenario::PAPER_TOML.find("[controller]").unwrap();
    let graph = format!(
        "[graph]\nlinks = {:?}\nleader = {leader:?}\n\n",
        links.iter().map(|&(i, j, w)| (i, j, w)).collect::<Vec<_>>()
    )
    .replace('(', "[")
    .replace(')', "]");
    let text = format!(
        "{}{graph}{}",
        &Scenario::PAPER_TOML[..start],
        &Scenario::PAPER_TOML[end..]
    )
    .replacen("duration = 80.0", "duration = 60.0", 1)
    .replacen("velocity = [0.5, 0.0]", "velocity = [0.0, 0.0]", 1)
    .replacen("gain = 2.0", &format!("gain = {k}"), 1);
    format!("{text}\n[communication]\nlatency_s = {latency}\nself_delay = true\n")
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]

    /// At 0.6 τ* the team settles at its slots; at 2.5 τ* the run diverges (stopped with an
    /// error naming the time and agent) or its summary reports that it did not settle.
    #[test]
    fn the_team_converges_below_the_delay_margin_and_not_far_above((links, leader, k) in team()) {
        let graph = petrel_consensus::CommGraph::from_edges(
            5, &links, &leader, petrel_consensus::GraphKind::Undirected,
        ).unwrap();
        let eigenvalues = graph.l_plus_b().symmetric_eigen().eigenvalues;
        let margin = petrel_consensus::delay::delay_margin(k * eigenvalues.max());
        // The margin is about the fastest mode; a mode slower than about 3 s would not settle
        // within the run whatever the delay.
        prop_assume!(k * eigenvalues.min() >= 0.3);
        // Whole control periods; the channel holds at most 1.19 s in flight at 100 Hz.
        let steps = |tau: f64| (tau * 100.0).round() / 100.0;
        prop_assume!(steps(2.5 * margin) <= 1.1 && steps(0.6 * margin) >= 0.01);
        let (_, below) = run(&delayed_team(&links, &leader, k, steps(0.6 * margin))).unwrap();
        let worst = below.tracking_error_last10s_m.values().copied().fold(0.0, f64::max);
        prop_assert!(worst < 0.1 && below.unsettled.is_none(),
            "τ* = {margin:.3} s: at 0.6 τ* the error is {worst} m, {:?}", below.unsettled);
        match run(&delayed_team(&links, &leader, k, steps(2.5 * margin))) {
            Err(SimError::Diverged { .. }) => {}
            Err(e) => prop_assert!(false, "{e}"),
            Ok((_, above)) => prop_assert!(above.unsettled.is_some(),
                "τ* = {margin:.3} s: at 2.5 τ* the team settled: {:?}",
                above.tracking_error_last10s_m),
        }
    }
}

/// The paper's team with a 6 m radio range, the leader heard by the UAV as well as USV4:
/// USV4 runs 11.5 m out of its slot and back. The link UAV–USV4 drops and comes back, both
/// recorded as events, and the team ends at its slots. (Which agents lose their path to the
/// leader is tested with the link watch itself, `links.rs`.)
#[test]
fn a_range_limited_team_splits_and_rejoins_as_events() {
    let text = Scenario::PAPER_TOML
        .replacen(
            "offset = [0.0, 1.5]\n",
            "offset = [0.0, 1.5]\noffset_schedule = [[15.0, 0.0, -10.0], [30.0, 0.0, -10.0], \
             [45.0, 0.0, 1.5]]\n",
            1,
        )
        .replacen("leader = [0, 0, 0, 0, 1]", "leader = [1, 0, 0, 0, 1]", 1)
        + "\n[communication]\nrange_m = 6.0\n";
    let (rec, summary) = run(&text).unwrap();
    let links: Vec<(EventKind, f64, &str, &str)> = rec
        .events
        .iter()
        .filter(|e| !matches!(e.kind, EventKind::Encounter))
        .map(|e| (e.kind, e.t, rec.name(e.own), rec.name(e.other)))
        .collect();
    assert_eq!(links.len(), 2, "{links:?}");
    let (down, up) = (links[0], links[1]);
    assert_eq!(
        (down.0, down.2, down.3),
        (EventKind::LinkDown, "UAV", "USV4")
    );
    assert_eq!((up.0, up.2, up.3), (EventKind::LinkUp, "UAV", "USV4"));
    assert!(down.1 < 15.0 && up.1 > 30.0 && up.1 < 45.0, "{links:?}");
    assert_eq!(summary.communication.unwrap().link_changes, 2);
    assert_eq!(
        summary.agents_at_slot, 5,
        "{:?}",
        summary.final_tracking_error_m
    );
}

#[test]
fn a_bad_channel_parameter_is_named() {
    for (line, field) in [
        ("loss = 1.5", "communication.loss"),
        ("burst = 0.5\nloss = 0.2", "communication.burst"),
        ("latency_s = -0.1", "communication.latency_s"),
        ("range_m = 0.0", "communication.range_m"),
        ("latency_s = 5.0", "communication.latency_s"),
        ("bandwidth = 3", "bandwidth"),
    ] {
        let text = format!("{}\n[communication]\n{line}\n", Scenario::PAPER_TOML);
        let e = Scenario::parse(&text).unwrap_err().to_string();
        assert!(e.contains(field), "{line}: {e}");
    }
}
