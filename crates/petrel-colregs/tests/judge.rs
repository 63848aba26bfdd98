//! The judge against hand-made trajectories whose verdicts are known: a starboard turn, a
//! port turn, a late turn, a turn too small to see, a stand-on vessel that moves and one
//! that holds, head-on and overtaking.

// The scores at and beyond the breakpoints are exact by construction.
#![allow(clippy::float_cmp)]

use petrel_colregs::{AssessParams, Assessment, Direction, EncounterJudge};
use petrel_core::Vec2;
use petrel_encounter::{Situation, VesselState};

const DT: f64 = 0.1;

/// A kinematic vessel from `start` with heading `heading(t)` (degrees, CCW from +x) and
/// speed `speed(t)` (m/s), sampled every DT for `seconds`.
fn track(
    start: [f64; 2],
    heading: impl Fn(f64) -> f64,
    speed: impl Fn(f64) -> f64,
    seconds: f64,
) -> Vec<VesselState> {
    let mut p = Vec2::new(start[0], start[1]);
    (0..=(seconds / DT) as usize)
        .map(|k| {
            let t = k as f64 * DT;
            let psi = heading(t).to_radians();
            let v = Vec2::new(psi.cos(), psi.sin()) * speed(t);
            let state = VesselState::new(p, v, psi);
            p += v * DT;
            state
        })
        .collect()
}

/// A heading that turns from `from` by `by` degrees (negative: to starboard) over 3 s from
/// `at` s.
fn turn(from: f64, by: f64, at: f64) -> impl Fn(f64) -> f64 {
    move |t| from + by * ((t - at) / 3.0).clamp(0.0, 1.0)
}

/// Every assessment of `own` against `other`.
fn assess(own: &[VesselState], other: &[VesselState]) -> Vec<Assessment> {
    let mut judge = EncounterJudge::new(AssessParams::default());
    let mut out: Vec<Assessment> = own
        .iter()
        .zip(other)
        .enumerate()
        .filter_map(|(k, (a, b))| judge.sample(k as f64 * DT, a, b, None))
        .collect();
    out.extend(judge.finish());
    out
}

/// A heads east and B north, both at 1 m/s for the origin from 20 m out: B is on A's
/// starboard bow, A gives way (Rules 15, 16), B stands on (Rule 17).
fn crossing(
    a_heading: impl Fn(f64) -> f64,
    b_heading: impl Fn(f64) -> f64,
) -> (Vec<VesselState>, Vec<VesselState>) {
    (
        track([-20.0, 0.0], a_heading, |_| 1.0, 40.0),
        track([0.0, -20.0], b_heading, |_| 1.0, 40.0),
    )
}

fn only(list: Vec<Assessment>) -> Assessment {
    assert_eq!(list.len(), 1, "{list:?}");
    list.into_iter().next().unwrap()
}

#[test]
fn an_early_substantial_starboard_turn_by_the_give_way_vessel_complies() {
    let (a, b) = crossing(turn(0.0, -60.0, 7.0), |_| 90.0);
    let e = only(assess(&a, &b));
    assert_eq!(e.situation, Situation::CrossingGiveWay);
    let m = e.manoeuvre.expect("A turns");
    assert_eq!(m.direction, Direction::Starboard);
    assert!(m.apparent && m.course_change_deg > 55.0, "{m:?}");
    assert!(e.verdict.compliant, "{:?}", e.verdict);
    assert_eq!(e.verdict.rules, "15, 16");
    // B holds course and speed: compliant as the stand-on vessel.
    let e = only(assess(&b, &a));
    assert_eq!(e.situation, Situation::CrossingStandOn);
    assert!(e.manoeuvre.is_none() && e.verdict.compliant, "{e:?}");
    assert!(e.cpa > 2.0 && e.score == 1.0, "CPA {} m", e.cpa);
}

#[test]
fn a_port_turn_by_the_give_way_vessel_does_not() {
    let (a, b) = crossing(turn(0.0, 60.0, 7.0), |_| 90.0);
    let e = only(assess(&a, &b));
    assert_eq!(e.manoeuvre.unwrap().direction, Direction::Port);
    assert!(!e.verdict.compliant);
    assert!(
        e.verdict
            .reasons
            .iter()
            .any(|r| r.contains("turned to port")),
        "{:?}",
        e.verdict
    );
}

#[test]
fn a_late_turn_is_late() {
    // At 12 s the two are 11.3 m apart, 8 s from the CPA.
    let (a, b) = crossing(turn(0.0, -60.0, 12.0), |_| 90.0);
    let e = only(assess(&a, &b));
    let m = e.manoeuvre.unwrap();
    assert!(m.tcpa < 10.0, "{m:?}");
    assert!(
        e.verdict.reasons.iter().any(|r| r.contains("late")),
        "{:?}",
        e.verdict
    );
    assert!(!e.verdict.reasons.iter().any(|r| r.contains("port")));
}

#[test]
fn a_small_turn_is_not_readily_apparent_and_passes_close() {
    let (a, b) = crossing(turn(0.0, -10.0, 7.0), |_| 90.0);
    let e = only(assess(&a, &b));
    assert!(!e.manoeuvre.unwrap().apparent);
    assert!(
        e.verdict
            .reasons
            .iter()
            .any(|r| r.contains("not readily apparent")),
        "{:?}",
        e.verdict
    );
    assert!(
        e.cpa < 2.0 && e.score < 1.0,
        "CPA {} m, score {}",
        e.cpa,
        e.score
    );
}

#[test]
fn a_stand_on_vessel_that_moves_early_does_not_comply() {
    // B turns away to starboard at 7 s, 18 m out: Rule 17 asks it to hold on.
    let (a, b) = crossing(|_| 0.0, turn(90.0, -45.0, 7.0));
    let e = only(assess(&b, &a));
    assert_eq!(e.situation, Situation::CrossingStandOn);
    assert!(!e.verdict.compliant);
    assert!(
        e.verdict.reasons[0].contains("stand-on manoeuvred before the emergency ring"),
        "{e:?}"
    );
    assert!(e.verdict.reasons[0].contains("before the give-way vessel was late"));
    // A did nothing, and B's early turn left it clear: no duty was broken by A.
    let e = only(assess(&a, &b));
    assert!(e.cpa >= 2.0 && e.verdict.compliant, "{e:?}");
}

#[test]
fn a_stand_on_vessel_may_act_once_the_give_way_vessel_is_late_but_not_to_port() {
    // A holds on into B's path; B turns at 14 s, 8.5 m out and 6 s from the CPA.
    for (by, compliant) in [(-60.0, true), (60.0, false)] {
        let (a, b) = crossing(|_| 0.0, turn(90.0, by, 14.0));
        let e = only(assess(&b, &a));
        let m = e.manoeuvre.unwrap();
        assert!(m.tcpa < 10.0 && !m.other_acted, "{m:?}");
        assert_eq!(e.verdict.compliant, compliant, "{:?}", e.verdict);
        if !compliant {
            assert!(e.verdict.reasons[0].contains("turned to port"), "{e:?}");
        }
    }
    // The same late turn after A has acted is not 17(a)(ii): A was keeping out of the way.
    let (a, b) = crossing(turn(0.0, -60.0, 7.0), turn(90.0, -60.0, 14.0));
    let e = only(assess(&b, &a));
    let m = e.manoeuvre.unwrap();
    assert!(m.other_acted, "{m:?}");
    assert!(
        e.verdict.reasons[0].contains("after the give-way vessel acted"),
        "{e:?}"
    );
}

#[test]
fn a_risk_that_arises_late_asks_for_action_within_the_reaction_time() {
    // B, on A's starboard side, would pass 3.5 m ahead of it, until it turns 20° to port at
    // 12–15 s: the predicted CPA falls below 2 m at about 14 s, under 8 s from the CPA.
    let late_risk = |a_turns_at: f64| {
        (
            track([-20.0, 0.0], turn(0.0, -60.0, a_turns_at), |_| 1.0, 40.0),
            track([5.0, -20.0], turn(90.0, 20.0, 12.0), |_| 1.0, 40.0),
        )
    };
    let (a, b) = late_risk(14.2);
    let e = only(assess(&a, &b));
    let m = e.manoeuvre.unwrap();
    assert!(m.risk_tcpa < 10.0 && m.tcpa < 10.0, "{m:?}");
    assert!(m.t - m.risk_t <= 2.0, "{m:?}");
    assert!(
        !e.verdict.reasons.iter().any(|r| r.contains("late")),
        "{:?}",
        e.verdict
    );
    let (a, b) = late_risk(17.0);
    let e = only(assess(&a, &b));
    assert!(
        e.verdict
            .reasons
            .iter()
            .any(|r| r.contains("late") && r.contains("after the risk arose")),
        "{:?}",
        e.verdict
    );
}

#[test]
fn a_give_way_vessel_that_does_nothing_into_a_collision_did_not_act() {
    let (a, b) = crossing(|_| 0.0, |_| 90.0);
    let e = only(assess(&a, &b));
    assert!(e.manoeuvre.is_none());
    assert_eq!(
        e.verdict.reasons,
        vec!["give-way vessel did not act".to_string()]
    );
    assert!(e.cpa < 0.2 && e.score == 0.0, "CPA {} m", e.cpa);
    assert!(e.collision(&AssessParams::default()));
}

#[test]
fn head_on_both_turning_to_starboard_comply() {
    // At 0.5 m/s each from 24 m apart: in range at 8 s, 20 s from the CPA; both turn at 9 s.
    let a = track([-12.0, 0.5], turn(0.0, -40.0, 9.0), |_| 0.5, 60.0);
    let b = track([12.0, 0.0], turn(180.0, -40.0, 9.0), |_| 0.5, 60.0);
    for (own, other) in [(&a, &b), (&b, &a)] {
        let e = only(assess(own, other));
        assert_eq!(e.situation, Situation::HeadOn);
        assert_eq!(e.manoeuvre.unwrap().direction, Direction::Starboard);
        assert!(e.verdict.compliant, "{:?}", e.verdict);
        assert_eq!(e.verdict.rules, "14");
    }
}

#[test]
fn the_overtaking_vessel_may_pass_either_side_and_the_overtaken_holds() {
    // A at 1.5 m/s comes up on B at 0.5 m/s, 15 m ahead on the same line; A turns to port.
    let a = track([-15.0, 0.0], turn(0.0, 35.0, 3.0), |_| 1.5, 40.0);
    let b = track([0.0, 0.0], |_| 0.0, |_| 0.5, 40.0);
    let e = only(assess(&a, &b));
    assert_eq!(e.situation, Situation::Overtaking);
    assert!(e.verdict.compliant, "{:?}", e.verdict);
    let e = only(assess(&b, &a));
    assert_eq!(e.situation, Situation::BeingOvertaken);
    assert!(e.verdict.compliant && e.manoeuvre.is_none(), "{e:?}");
}

#[test]
fn the_safety_score_falls_through_the_near_miss_to_the_collision_range() {
    let p = AssessParams::default();
    assert_eq!(p.safety_score(3.0), 1.0);
    assert_eq!(p.safety_score(2.0), 1.0);
    assert!((p.safety_score(1.75) - 0.75).abs() < 1e-12);
    assert!((p.safety_score(1.5) - 0.5).abs() < 1e-12);
    assert!((p.safety_score(1.25) - 0.25).abs() < 1e-12);
    assert_eq!(p.safety_score(1.0), 0.0);
    assert_eq!(p.safety_score(0.3), 0.0);
    assert!(p.validate().is_ok());
    let bad = AssessParams {
        near_miss: 2.5,
        ..p
    };
    assert_eq!(bad.validate().unwrap_err().field(), "near_miss");
}
