//! Two-vessel COLREGs encounters in closed loop, with actuator limits (20 N, 10 N·m), the
//! improved APF with the starboard give-way turn, and the CBF filter: head-on (Rule 14),
//! crossing (Rules 15–17) and overtaking (Rule 13); and head-on with the filter alone.

use petrel_apf::{Situation, VesselState};
use petrel_core::frames::wrap_pi;
use petrel_sim::record::{Detail, EventKind, Recording};
use petrel_sim::{Scenario, Simulation, Summary};
use std::fmt::Write as _;

/// A vessel: start, heading (degrees), slot offset from a leader at the origin.
struct Vessel {
    start: [f64; 2],
    heading_deg: f64,
    offset: [f64; 2],
}

fn vessel(start: [f64; 2], heading_deg: f64, offset: [f64; 2]) -> Vessel {
    Vessel {
        start,
        heading_deg,
        offset,
    }
}

/// Runs two vessels, both hearing a leader moving at `leader_speed` along +x, not linked to
/// each other (so each steers for its own slot), for `seconds`, with the avoidance law `law`
/// (`improved`, with the starboard give-way turn, or `none`), the safety filter `filter`
/// (`cbf`, or `none` for the twins) and its `starboard_bias` (times own braking capacity
/// α = 0.39 m/s²; default 2.6), judging collisions by `criterion` (`hand_point` or `hull`).
fn encounter(
    (law, filter, criterion): Setup,
    vessels: &[Vessel; 2],
    leader_speed: f64,
    starboard_bias: f64,
    seconds: f64,
) -> Recording {
    // Hulls reach 1.13 m from their hand points: the filter must look further (docs/safety.md).
    let range = if criterion == "hull" { 6.0 } else { 5.0 };
    let turn = if law == "improved" {
        "[avoidance.params]\ngive_way_turn = \"starboard\"\n"
    } else {
        ""
    };
    let mut text = format!(
        "name = \"encounter\"\n\
         [simulation]\nduration = {seconds:?}\ncontrol_rate = 100.0\nsubsteps = 1\n\
         [leader]\nkind = \"line\"\nstart = [0.0, 0.0]\nvelocity = [{leader_speed:?}, 0.0]\n\
         [graph]\nleader = [1.0, 1.0]\nlinks = []\n\
         [avoidance]\nlaw = \"{law}\"\n{turn}\
         [disturbance]\nkind = \"none\"\n\
         [safety]\nfilter = \"{filter}\"\ncollision_criterion = \"{criterion}\"\n\
         [safety.params]\nstarboard_bias = {starboard_bias:?}\nrange = {range:?}\n"
    );
    for (k, v) in vessels.iter().enumerate() {
        let _ = write!(
            text,
            "[[agents]]\nkind = \"usv\"\nname = \"{}\"\nposition = [{:?}, {:?}]\n\
             heading_deg = {:?}\noffset = [{:?}, {:?}]\nlimits = {{ tau_u = 20.0, tau_r = 10.0 }}\n",
            ["A", "B"][k],
            v.start[0],
            v.start[1],
            v.heading_deg,
            v.offset[0],
            v.offset[1]
        );
    }
    let scenario = Scenario::parse(&text).unwrap();
    Simulation::new(&scenario).record(Detail::Full).unwrap()
}

const DT: f64 = 0.01;

/// (avoidance law, filter, collision criterion).
type Setup = (&'static str, &'static str, &'static str);

/// The improved APF with the filter on hand points, the twins without it, and the filter
/// alone.
const CBF: Setup = ("improved", "cbf", "hand_point");
const NONE: Setup = ("improved", "none", "hand_point");
const FILTER_ALONE: Setup = ("none", "cbf", "hand_point");

/// The filter's default starboard bias (times own braking capacity).
const DEFAULT_BIAS: f64 = 2.6;
/// r₂ and r₃ of the default APF (m).
const R2: f64 = 1.5;
const R3: f64 = 2.0;

fn range(rec: &Recording, k: usize) -> f64 {
    (rec.agent(k, 0).position - rec.agent(k, 1).position).norm()
}

fn closest(rec: &Recording) -> f64 {
    (0..rec.len())
        .map(|k| range(rec, k))
        .fold(f64::INFINITY, f64::min)
}

/// Vessel `i`'s heading change from sample `from` to `k`, CCW positive (rad): a turn to
/// starboard is negative.
fn turn(rec: &Recording, i: usize, from: usize, k: usize) -> f64 {
    wrap_pi(rec.agent(k, i).heading - rec.agent(from, i).heading)
}

/// The first sample at which the pair is within `r` (m).
fn first_within(rec: &Recording, r: f64) -> usize {
    (0..rec.len())
        .find(|&k| range(rec, k) <= r)
        .expect("the vessels meet")
}

/// The first sample at or after `from` at which vessel `i` has turned by more than 2° either
/// way, and the sense (negative: starboard).
fn first_turn(rec: &Recording, i: usize, from: usize) -> Option<(usize, f64)> {
    (from..rec.len())
        .map(|k| (k, turn(rec, i, from, k)))
        .find(|(_, t)| t.abs() > 2f64.to_radians())
}

/// Reciprocal courses on one line, 16 m apart.
fn head_on(setup: Setup) -> Recording {
    head_on_at(setup, 16.0, 0.0, 30.0)
}

/// Reciprocal courses `separation` (m) apart, B's track `lateral` (m) to the north of A's,
/// each steering for the other's start, for `seconds`.
fn head_on_at(setup: Setup, separation: f64, lateral: f64, seconds: f64) -> Recording {
    let half = 0.5 * separation;
    encounter(
        setup,
        &[
            vessel([-half, 0.0], 0.0, [half, lateral]),
            vessel([half, lateral], 180.0, [-half, 0.0]),
        ],
        0.0,
        DEFAULT_BIAS,
        seconds,
    )
}

/// Abeam (same x), whether A (eastbound) is south of B (westbound), each with the other to
/// port; `None` when they never draw level.
fn passes_port_to_port(rec: &Recording) -> Option<bool> {
    let abeam =
        (0..rec.len()).find(|&k| rec.agent(k, 0).position.x >= rec.agent(k, 1).position.x)?;
    Some(rec.agent(abeam, 0).position.y < rec.agent(abeam, 1).position.y)
}

/// Head-on: both turn to starboard, pass port to port.
#[test]
fn head_on_both_turn_to_starboard_and_pass_port_to_port() {
    let rec = head_on(CBF);
    for i in 0..2 {
        let (k, sense) = first_turn(&rec, i, 0).expect("both turn");
        assert!(
            sense < 0.0,
            "vessel {i} turns to port first, at {} s",
            k as f64 * DT
        );
    }
    assert_eq!(passes_port_to_port(&rec), Some(true));
    assert!(closest(&rec) > 1.0, "closest {} m", closest(&rec));
}

/// Rule 14 from 10, 20 and 50 m, on one line and with B's track 0.3 m to either side of A's,
/// with the improved APF and with the filter alone: both pass port to port, apart, and
/// neither stalls (no 5 s without 0.1 m of progress while short of its slot). Measured with
/// the filter alone: passes after 7.2 s, 13.7 s and 33.4 s on the line, closest 1.39–1.49 m.
/// With the nominal clipped to the nearest point of the input set instead of along its
/// direction, the filter alone stopped the two bow to bow (from 20 m, for the 50 s to the
/// end; from 10 m for 25 s, then passing starboard to starboard).
#[test]
fn head_on_from_any_range_passes_port_to_port_without_a_stall() {
    for setup in [FILTER_ALONE, CBF] {
        for separation in [10.0, 20.0, 50.0] {
            for lateral in [-0.3, 0.0, 0.3] {
                let case = format!("{} law, {separation} m, lateral {lateral} m", setup.0);
                let rec = head_on_at(setup, separation, lateral, separation / 0.8 + 20.0);
                let s = Summary::of(&rec, "head-on", setup.0, rec.times[rec.len() - 1]);
                assert_eq!(passes_port_to_port(&rec), Some(true), "{case}");
                assert!(closest(&rec) > 1.0, "{case}: closest {} m", closest(&rec));
                assert_eq!(
                    s.arrival.stalls, 0,
                    "{case}: longest stall {:?} s",
                    s.arrival.longest_stall_s
                );
                assert_eq!(s.arrival.arrived, 2, "{case}");
            }
        }
    }
}

/// How many times vessel `i`'s recorded duty toward the other changes over the encounter
/// rows of `events.csv`.
fn recorded_role_changes(rec: &Recording, i: usize) -> usize {
    let roles: Vec<_> = (rec.events.iter())
        .filter(|e| e.kind == EventKind::Encounter && e.own == i)
        .map(|e| e.role)
        .collect();
    roles.windows(2).filter(|w| w[0] != w[1]).count()
}

/// The twin of the held situations: vessel `i`'s situation classified afresh at every
/// sample within r₃, and how many times it changes.
fn instantaneous_changes(rec: &Recording, i: usize) -> usize {
    let rings = Scenario::paper().encounter_rings();
    let state = |k: usize, i: usize| {
        let a = rec.agent(k, i);
        VesselState::new(a.position, a.velocity, a.heading)
    };
    let roles: Vec<_> = (0..rec.len())
        .filter(|&k| range(rec, k) <= R3)
        .map(|k| rings.judge(&state(k, i), &state(k, 1 - i)).situation)
        .collect();
    roles.windows(2).filter(|w| w[0] != w[1]).count()
}

/// The duties hold through the manoeuvre: the situation is classified when the pair comes
/// within the filter's 5 m closing, and kept until it has opened for 2 s, so each vessel's
/// recorded situation is one through the encounter and its duty changes at most once (here
/// never: head-on, both give way; or, where both have already turned a few degrees to
/// starboard of each other when they come within 5 m, a port-to-port crossing in which both
/// stand on). Classified afresh at every sample within r₃, the situation changes up to
/// twice in these passes, where the held one never does.
#[test]
fn head_on_duties_hold_through_the_manoeuvre() {
    let mut flickers = 0;
    for separation in [10.0, 20.0, 50.0] {
        for lateral in [-0.3, 0.0, 0.3] {
            let rec = head_on_at(CBF, separation, lateral, separation / 0.8 + 20.0);
            for i in 0..2 {
                let case = format!("vessel {i}, {separation} m, lateral {lateral} m");
                assert!(recorded_role_changes(&rec, i) <= 1, "{case}");
                let situations: Vec<_> = (rec.events.iter())
                    .filter(|e| e.kind == EventKind::Encounter && e.own == i)
                    .map(|e| e.situation)
                    .collect();
                assert!(
                    situations.windows(2).all(|w| w[0] == w[1]) && situations[0] != Situation::None,
                    "{case}: {situations:?}"
                );
                flickers = flickers.max(instantaneous_changes(&rec, i));
            }
        }
    }
    assert!(
        flickers > 1,
        "the instantaneous situation flickers: {flickers}"
    );
}

/// A heads east, B north from A's starboard side, both on course for the origin.
fn crossing(setup: Setup, starboard_bias: f64) -> Recording {
    encounter(
        setup,
        &[
            vessel([-8.0, 0.0], 0.0, [8.0, 0.0]),
            vessel([0.0, -8.0], 90.0, [0.0, 8.0]),
        ],
        0.0,
        starboard_bias,
        30.0,
    )
}

/// Rules 15–17. The give-way vessel A's first turn is to starboard, no later than 1 s after
/// the pair comes within r₃, and it passes astern of B; the stand-on vessel B holds its course
/// (within 2°) until the pair is inside the emergency ring r₂.
#[test]
fn crossing_from_starboard_the_give_way_vessel_turns_to_starboard_and_passes_astern() {
    let rec = crossing(CBF, DEFAULT_BIAS);
    let enter = first_within(&rec, R3);
    let (k, sense) = first_turn(&rec, 0, 0).expect("A gives way");
    assert!(
        sense < 0.0,
        "A's first turn is to port, at {} s",
        k as f64 * DT
    );
    assert!(
        k <= enter + 100,
        "A turns {} s after r3",
        (k as f64 - enter as f64) * DT
    );
    // Where A crosses B's track (x = B's x), B is already north of A: A passed astern.
    let across = (0..rec.len())
        .find(|&k| rec.agent(k, 0).position.x >= rec.agent(k, 1).position.x)
        .expect("A crosses B's track");
    assert!(rec.agent(across, 1).position.y > rec.agent(across, 0).position.y);
    let emergency = first_within(&rec, R2);
    for k in 0..emergency {
        let t = turn(&rec, 1, 0, k);
        assert!(
            t.abs() <= 2f64.to_radians(),
            "B turns {t} rad at {} s",
            k as f64 * DT
        );
    }
    assert!(closest(&rec) > 1.0, "closest {} m", closest(&rec));
}

/// The twin: with the starboard shift at 1.5 α (0.58 m/s²) the least correction of the radial
/// barrier (away from B, to port-astern) wins, and the same give-way vessel's first turn is
/// to port.
#[test]
fn crossing_from_starboard_with_a_small_starboard_bias_turns_to_port_first() {
    let rec = crossing(CBF, 1.5);
    let (_, sense) = first_turn(&rec, 0, 0).expect("A gives way");
    assert!(sense > 0.0, "A's first turn is to starboard");
}

/// A comes up from astern of B on the same line, faster.
fn overtaking(setup: Setup) -> Recording {
    encounter(
        setup,
        &[
            vessel([-8.0, 0.0], 0.0, [8.0, 0.0]),
            vessel([0.0, 0.0], 0.0, [0.0, 0.0]),
        ],
        0.3,
        DEFAULT_BIAS,
        40.0,
    )
}

/// Rule 13: the overtaking vessel passes clear.
#[test]
fn overtaking_passes_clear() {
    let rec = overtaking(CBF);
    let end = rec.len() - 1;
    assert!(
        rec.agent(end, 0).position.x > rec.agent(end, 1).position.x + 4.0,
        "A is ahead at the end"
    );
    assert!(closest(&rec) > 1.0, "closest {} m", closest(&rec));
}

/// The twins of the "no collision" claims above: the same three encounters under the same
/// limits, with the APF alone, do collide. Measured: head-on 0.191 m, crossing 0.161 m,
/// overtaking 0.692 m.
#[test]
fn without_the_filter_the_same_encounters_collide() {
    for (name, rec) in [
        ("head-on", head_on(NONE)),
        ("crossing", crossing(NONE, DEFAULT_BIAS)),
        ("overtaking", overtaking(NONE)),
    ] {
        let d = closest(&rec);
        assert!(d < 1.0, "{name}: closest {d} m without the filter");
    }
}

/// The hull criterion: the filter keeps the footprints (CyberShip II capsules, 1.255 m by
/// 0.29 m) of both vessels apart in all three encounters, and without it they touch.
#[test]
fn under_the_hull_criterion_the_filter_keeps_the_hulls_apart_and_they_touch_without() {
    for (filter, apart) in [("cbf", true), ("none", false)] {
        let setup = ("improved", filter, "hull");
        for (name, rec) in [
            ("head-on", head_on(setup)),
            ("crossing", crossing(setup, DEFAULT_BIAS)),
            ("overtaking", overtaking(setup)),
        ] {
            let s = Summary::of(&rec, name, "improved", rec.times[rec.len() - 1]);
            let clearance = s.min_hull_clearance_m.unwrap();
            eprintln!("{name}, filter {filter}: closest hull clearance {clearance:.3} m");
            assert_eq!(
                s.hull_contact_episodes == 0,
                apart,
                "{name} with filter {filter}: closest hull clearance {clearance} m"
            );
            assert_eq!(
                s.collisions.len(),
                s.hull_contact_episodes,
                "judged by hulls"
            );
        }
    }
}
