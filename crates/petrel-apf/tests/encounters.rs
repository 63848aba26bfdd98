//! Encounter classification at the sector boundaries, and closed-loop encounters of two
//! CyberShip II hulls: head-on (both turn to starboard, pass port to port) and crossing
//! (the give-way vessel acts, the stand-on vessel does not negotiate).

use nalgebra::{Vector2, Vector6};
use petrel_apf::encounter::classify;
use petrel_apf::{
    ApfParams, CollisionAvoidance, ImprovedApf, PairGeometry, Role, Situation, VesselState, Zone,
};
use petrel_core::Vec2;
use petrel_core::frames::deg;
use petrel_vehicles::usv::{PSI, Usv, UsvParams};
use petrel_vehicles::{NoDisturbance, Plant, UnifiedModel};
use std::f64::consts::PI;

#[test]
fn sector_boundaries_give_the_documented_zone_and_role() {
    let cases = [
        (354.9, Zone::D, Role::StandOn),
        (355.0, Zone::A, Role::GiveWay),
        (0.0, Zone::A, Role::GiveWay),
        (4.99, Zone::A, Role::GiveWay),
        (5.0, Zone::B, Role::GiveWay),
        (67.5, Zone::B, Role::GiveWay),
        (67.6, Zone::C, Role::GiveWay),
        (112.5, Zone::C, Role::GiveWay),
        (112.6, Zone::D, Role::StandOn),
        (180.0, Zone::D, Role::StandOn),
        (270.0, Zone::D, Role::StandOn),
    ];
    for (t_r, zone, role) in cases {
        let z = Zone::of(deg(t_r));
        assert_eq!((z, z.role()), (zone, role), "T_r = {t_r}°");
    }
    // Through the geometry: own heading north, other bearing 112.5° / 112.6° clockwise.
    let own = VesselState::new(Vec2::zeros(), Vec2::zeros(), PI / 2.0);
    for (t_r, zone) in [
        (112.5, Zone::C),
        (112.6, Zone::D),
        (355.0, Zone::A),
        (354.9, Zone::D),
    ] {
        // Clockwise from north by T_r is CCW angle 90° − T_r.
        let a = deg(90.0 - t_r);
        let other = VesselState::new(Vec2::new(a.cos(), a.sin()) * 1.8, Vec2::zeros(), 0.0);
        let g = PairGeometry::new(&own, &other, 1.5);
        assert_eq!(
            Zone::of(g.bearing),
            zone,
            "T_r = {t_r}° via geometry ({})",
            g.bearing.to_degrees()
        );
    }
}

#[test]
fn named_situations() {
    let s = |own: VesselState, other: VesselState| {
        let g = PairGeometry::new(&own, &other, 1.5);
        classify(own.heading, other.heading, &g)
    };
    let east =
        |x: f64, y: f64, speed: f64| VesselState::new(Vec2::new(x, y), Vec2::new(speed, 0.0), 0.0);
    let west = |x: f64, y: f64| VesselState::new(Vec2::new(x, y), Vec2::new(-0.5, 0.0), PI);
    let north = |x: f64, y: f64| VesselState::new(Vec2::new(x, y), Vec2::new(0.0, 0.5), PI / 2.0);
    let south = |x: f64, y: f64| VesselState::new(Vec2::new(x, y), Vec2::new(0.0, -0.5), -PI / 2.0);
    assert_eq!(s(east(0.0, 0.0, 0.5), west(5.0, 0.1)), Situation::HeadOn);
    assert_eq!(
        s(east(0.0, 0.0, 0.5), north(3.0, -3.0)),
        Situation::CrossingGiveWay
    );
    assert_eq!(
        s(east(0.0, 0.0, 0.5), south(3.0, 3.0)),
        Situation::CrossingStandOn
    );
    assert_eq!(
        s(east(0.0, 0.0, 1.0), east(2.0, 0.2, 0.3)),
        Situation::Overtaking
    );
    assert_eq!(
        s(east(2.0, 0.2, 0.3), east(0.0, 0.0, 1.0)),
        Situation::BeingOvertaken
    );
    assert_eq!(
        s(east(0.0, 0.0, 0.5), west(-5.0, 0.0)),
        Situation::None,
        "receding"
    );
    assert_eq!(Situation::HeadOn.rules(), "14");
}

/// Two hulls, each tracking a cruise velocity with a feedback-linearising hand-point law
/// u = G⁻¹(k_v (v_ref − v) + a_ca − f(β)) (exact model, no observer), plus the APF.
struct Encounter {
    usv: Usv,
    states: [Vector6<f64>; 2],
    cruise: [Vec2; 2],
}

impl Encounter {
    fn new(starts: [(Vec2, f64); 2], speed: f64) -> Self {
        let usv = Usv::new(UsvParams::cybership2()).unwrap();
        let states = starts.map(|(p, psi)| usv.state_from_hand_point(&p, psi, speed, 0.0, 0.0));
        let cruise = starts.map(|(_, psi)| Vec2::new(psi.cos(), psi.sin()) * speed);
        Self {
            usv,
            states,
            cruise,
        }
    }

    fn vessel(&self, i: usize) -> VesselState {
        let x = &self.states[i];
        VesselState::new(self.usv.position(x), self.usv.velocity(x), x[PSI])
    }

    /// Steps `steps` times at 100 Hz, calling `observe` after each step.
    fn run(&mut self, apf: &impl CollisionAvoidance, steps: usize, mut observe: impl FnMut(&Self)) {
        let dt = 0.01;
        for k in 0..steps {
            let vessels = [self.vessel(0), self.vessel(1)];
            let mut inputs = [Vector2::zeros(); 2];
            for i in 0..2 {
                let x = &self.states[i];
                let a_ca = apf.acceleration(&vessels[i], &vessels[1 - i..2 - i]);
                let wanted =
                    (self.cruise[i] - vessels[i].velocity) * 1.0 + a_ca - self.usv.drift(x);
                inputs[i] = self.usv.input_matrix(x).try_inverse().unwrap() * wanted;
            }
            for (x, u) in self.states.iter_mut().zip(&inputs) {
                *x = self.usv.advance(k as f64 * dt, x, u, &NoDisturbance, dt, 2);
            }
            observe(self);
        }
    }
}

#[test]
fn head_on_both_turn_to_starboard_and_pass_port_to_port() {
    let apf = ImprovedApf::new(ApfParams::default()).unwrap();
    // Reciprocal courses on the same line, 8 m apart, 0.5 m/s each.
    let mut enc = Encounter::new(
        [(Vec2::new(-4.0, 0.0), 0.0), (Vec2::new(4.0, 0.0), PI)],
        0.5,
    );
    let psi0 = [0.0, PI];
    let mut min_turn = [0.0f64; 2];
    let mut min_range = f64::INFINITY;
    let mut passed_port_to_port = false;
    enc.run(&apf, 2500, |e| {
        let (a, b) = (e.vessel(0), e.vessel(1));
        for (i, v) in [a, b].iter().enumerate() {
            min_turn[i] = min_turn[i].min(petrel_core::frames::wrap_pi(v.heading - psi0[i]));
        }
        min_range = min_range.min((a.position - b.position).norm());
        // When abeam (same x), vessel 0 (eastbound) must be south of vessel 1 (westbound):
        // each has the other on its port side.
        if (a.position.x - b.position.x).abs() < 0.05 {
            passed_port_to_port = a.position.y < b.position.y;
        }
    });
    // Clockwise heading change = turn to starboard, for both.
    assert!(
        min_turn[0] < -deg(10.0) && min_turn[1] < -deg(10.0),
        "turns {min_turn:?} rad"
    );
    assert!(passed_port_to_port, "vessels must pass port to port");
    assert!(min_range > 1.0, "no collision: closest {min_range} m");
    let (a, b) = (enc.vessel(0), enc.vessel(1));
    assert!(
        a.position.x > 4.0 && b.position.x < -4.0,
        "both carried on past each other"
    );
}

#[test]
fn crossing_from_starboard_own_gives_way_other_stands_on() {
    let apf = ImprovedApf::new(ApfParams::default()).unwrap();
    // Own (0) heads east, the other (1) heads north and comes from own starboard side; both
    // would meet at the origin at the same time.
    let mut enc = Encounter::new(
        [
            (Vec2::new(-4.0, 0.0), 0.0),
            (Vec2::new(0.0, -4.0), PI / 2.0),
        ],
        0.5,
    );
    let mut own_first_situation = None;
    let mut other_negotiated = false;
    let mut min_range = f64::INFINITY;
    enc.run(&apf, 2500, |e| {
        let (a, b) = (e.vessel(0), e.vessel(1));
        let ra = apf.pair(&a, &b);
        let rb = apf.pair(&b, &a);
        if ra.negotiation.norm() > 0.0 && own_first_situation.is_none() {
            own_first_situation = Some(ra.situation);
        }
        if rb.negotiation.norm() > 0.0 {
            other_negotiated = true;
        }
        min_range = min_range.min((a.position - b.position).norm());
    });
    assert_eq!(
        own_first_situation,
        Some(Situation::CrossingGiveWay),
        "the give-way vessel must act, and first as the crossing give-way vessel"
    );
    assert!(!other_negotiated, "the stand-on vessel must not negotiate");
    assert!(min_range > 1.0, "no collision: closest {min_range} m");
}

proptest::proptest! {
    /// The arctangent-free role agrees with the zone of the relative bearing, away from the
    /// sector edges (where the two roundings may differ by an ulp).
    #[test]
    fn role_toward_agrees_with_the_zone(heading in -7.0..7.0f64, x in -10.0..10.0f64, y in -10.0..10.0f64) {
        let los = Vec2::new(x, y);
        let t = petrel_core::frames::relative_bearing(heading, &los);
        let near_edge = [355.0f64, 112.5].iter().any(|e| {
            petrel_core::frames::wrap_pi(t - e.to_radians()).abs() < 1e-9
        });
        proptest::prop_assume!(!near_edge && los.norm() > 1e-9);
        let bow = Vec2::new(heading.cos(), heading.sin());
        proptest::prop_assert_eq!(petrel_apf::role_toward(bow, &los), Zone::of(t).role());
    }
}

/// A heading (rad): any, or a multiple of 2.5°, which puts bearings on the sectors' edges.
fn any_heading() -> impl proptest::strategy::Strategy<Value = f64> {
    use proptest::strategy::Strategy;
    proptest::prop_oneof![
        -7.0..7.0f64,
        (0i32..144).prop_map(|k| deg(f64::from(k) * 2.5)),
    ]
}

proptest::proptest! {
    #![proptest_config(proptest::test_runner::Config::with_cases(4096))]
    /// The recorder's judgement, and its cheap ring and situation, are the report's, exactly: every ring (positions
    /// on a half-metre lattice over ±6 m span them all, with coincident vessels), closing
    /// and opening pairs, still vessels (zero closing speed), any headings and headings on
    /// the sectors' edges.
    #[test]
    fn ring_and_situation_are_the_reports(
        own_at in (-12i32..12, -12i32..12), other_at in (-12i32..12, -12i32..12),
        own_v in (-4i32..4, -4i32..4), other_v in (-4i32..4, -4i32..4),
        own_heading in any_heading(), other_heading in any_heading(),
    ) {
        let state = |(x, y): (i32, i32), (vx, vy): (i32, i32), heading| VesselState::new(
            Vec2::new(f64::from(x) * 0.5, f64::from(y) * 0.5),
            Vec2::new(f64::from(vx) * 0.25, f64::from(vy) * 0.25),
            heading,
        );
        let own = state(own_at, own_v, own_heading);
        let other = state(other_at, other_v, other_heading);
        let apf = ImprovedApf::new(ApfParams::default()).unwrap();
        let report = apf.pair(&own, &other);
        let rings = ApfParams::default().rings();
        proptest::prop_assert_eq!(
            rings.ring_and_situation(&own, &other),
            (report.ring, report.situation)
        );
        let judged = rings.judge(&own, &other);
        proptest::prop_assert_eq!(
            (judged.geometry, judged.zone, judged.role, judged.ring, judged.situation),
            (report.geometry, report.zone, report.role, report.ring, report.situation)
        );
    }
}

#[test]
fn role_toward_at_the_sector_edges() {
    let bow = Vec2::new(1.0, 0.0);
    // Clockwise bearing t is the world direction (cos t, −sin t) for a bow along +x.
    let at = |t: f64| Vec2::new(deg(t).cos(), -deg(t).sin());
    for (t, role) in [
        (0.0, Role::GiveWay),
        (354.0, Role::StandOn),
        (356.0, Role::GiveWay),
        (112.0, Role::GiveWay),
        (113.0, Role::StandOn),
        (180.0, Role::StandOn),
        (270.0, Role::StandOn),
    ] {
        assert_eq!(petrel_apf::role_toward(bow, &at(t)), role, "T_r = {t}°");
    }
}
