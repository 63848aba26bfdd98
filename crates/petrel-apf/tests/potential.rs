//! The potentials: analytic gradients against finite differences, continuity at the rings,
//! finiteness at and inside the collision distance, parameter validation.

use petrel_apf::{
    ApfError, ApfParams, ClassicApf, CollisionAvoidance, ImprovedApf, Ring, Role, VesselState,
    Zone, barrier, barrier_gradient, closing_potential,
};
use petrel_core::Vec2;
use petrel_core::param::ParamError;
use proptest::prelude::*;
use std::f64::consts::PI;

const D_C: f64 = 1.0;
const R2: f64 = 1.5;
const R3: f64 = 2.0;

/// Central difference of a scalar field along both axes.
fn fd_gradient(f: impl Fn(&Vec2) -> f64, at: &Vec2, h: f64) -> Vec2 {
    let ex = Vec2::new(h, 0.0);
    let ey = Vec2::new(0.0, h);
    Vec2::new(
        (f(&(at + ex)) - f(&(at - ex))) / (2.0 * h),
        (f(&(at + ey)) - f(&(at - ey))) / (2.0 * h),
    )
}

fn polar(d: f64, angle: f64) -> Vec2 {
    Vec2::new(d * angle.cos(), d * angle.sin())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Emergency barrier (15) in the emergency ring; relative tolerance 1e-5 with h = 1e-6.
    #[test]
    fn emergency_gradient_matches_finite_differences(d in 1.03..1.49f64, a in 0.0..std::f64::consts::TAU, k in 0.01..3.0f64) {
        let at = polar(d, a);
        let analytic = barrier_gradient(&at, k, D_C, R2);
        let fd = fd_gradient(|r| barrier(r, k, D_C, R2), &at, 1e-6);
        prop_assert!((analytic - fd).norm() <= 1e-5 * analytic.norm().max(1e-3), "{analytic} vs {fd}");
    }

    /// Negotiation term (14) in both the emergency and negotiation rings.
    #[test]
    fn negotiation_gradient_matches_finite_differences(d in 1.03..1.99f64, a in 0.0..std::f64::consts::TAU, k in 0.01..3.0f64) {
        let at = polar(d, a);
        let analytic = barrier_gradient(&at, k, D_C, R3);
        let fd = fd_gradient(|r| barrier(r, k, D_C, R3), &at, 1e-6);
        prop_assert!((analytic - fd).norm() <= 1e-5 * analytic.norm().max(1e-3), "{analytic} vs {fd}");
    }

    /// The closing-speed term: its velocity gradient, through the law's output, against a
    /// finite difference of the potential in own velocity.
    #[test]
    fn closing_term_is_the_negative_velocity_gradient(
        d in 1.05..1.45f64, a in 0.0..std::f64::consts::TAU, speed in 0.1..2.0f64, dir in -1.0..1.0f64,
    ) {
        let params = ApfParams { negotiation_gain: 0.0, emergency_gain: 0.0, ..ApfParams::default() };
        let apf = ImprovedApf::new(params).unwrap();
        let other_pos = polar(d, a);
        // Own velocity pointing roughly at the other vessel (closing).
        let v_own = polar(speed, a + dir);
        let own = VesselState::new(Vec2::zeros(), v_own, 0.0);
        let other = VesselState::new(other_pos, Vec2::zeros(), 0.0);
        let r = -other_pos;
        let report = apf.pair(&own, &other);
        let fd = fd_gradient(|v| closing_potential(&r, v, params.closing_gain, D_C, R2), &v_own, 1e-7);
        prop_assert!((report.closing + fd).norm() <= 1e-5 * fd.norm().max(1e-3), "{} vs {}", report.closing, -fd);
    }

    /// The law never returns NaN or infinity, wherever the other vessel is, even on top.
    #[test]
    fn forces_are_always_finite(
        x in -3.0..3.0f64, y in -3.0..3.0f64, vx in -3.0..3.0f64, vy in -3.0..3.0f64, h in -7.0..7.0f64,
    ) {
        let apf = ImprovedApf::new(ApfParams::default()).unwrap();
        let own = VesselState::new(Vec2::zeros(), Vec2::new(vx, vy), h);
        let other = VesselState::new(Vec2::new(x, y), Vec2::new(-vy, vx), -h);
        let a = apf.acceleration(&own, &[other, other]);
        prop_assert!(a.iter().all(|c| c.is_finite()));
        prop_assert!(a.norm() <= apf.params().max_accel * (1.0 + 1e-12));
    }
}

/// A vessel heading +x at 0.5 m/s with another dead ahead coming at it.
fn head_on_at(d: f64) -> (VesselState, VesselState) {
    (
        VesselState::new(Vec2::zeros(), Vec2::new(0.5, 0.0), 0.0),
        VesselState::new(Vec2::new(d, 0.0), Vec2::new(-0.5, 0.0), PI),
    )
}

#[test]
fn force_is_continuous_across_r2_and_vanishes_smoothly_at_r3() {
    let apf = ImprovedApf::new(ApfParams::default()).unwrap();
    let force = |d: f64| {
        let (own, other) = head_on_at(d);
        apf.acceleration(&own, &[other])
    };
    for h in [1e-3, 1e-5, 1e-7] {
        let jump = (force(R2 + h) - force(R2 - h)).norm();
        assert!(jump < 50.0 * h, "jump {jump} across r2 at h = {h}");
        let edge = force(R3 - h).norm();
        assert!(edge < 10.0 * h, "force {edge} just inside r3 at h = {h}");
    }
    assert_eq!(force(R3 + 1e-9), Vec2::zeros());
    assert!(force(R2).norm() > 0.0, "the negotiation term acts at r2");
}

#[test]
fn pair_at_and_inside_collision_distance_is_finite_and_a_violation() {
    let apf = ImprovedApf::new(ApfParams::default()).unwrap();
    let saturated = {
        let (own, other) = head_on_at(D_C + 0.02);
        apf.acceleration(&own, &[other])
    };
    for d in [D_C, 0.9, 0.3, 0.0] {
        let (own, other) = head_on_at(d);
        let report = apf.pair(&own, &other);
        assert!(
            report.violation && report.ring == Ring::Prohibited,
            "d = {d}"
        );
        let a = apf.acceleration(&own, &[other]);
        assert!(a.iter().all(|c| c.is_finite()), "d = {d}: {a}");
        assert!(a.norm() <= 50.0 + 1e-9, "d = {d}: capped");
        assert!(a.x < 0.0, "d = {d}: pushed away from the other vessel: {a}");
        assert!(
            (a.norm() - saturated.norm()).abs() < 1e-9,
            "same response as at d_c + min_gap"
        );
    }
}

#[test]
fn stand_on_vessel_gets_the_barrier_but_no_negotiation() {
    let apf = ImprovedApf::new(ApfParams::default()).unwrap();
    // Own heads +x; the other is on own port quarter (T_r = 225°), coming at own.
    let own = VesselState::new(Vec2::zeros(), Vec2::new(0.2, 0.0), 0.0);
    for d in [1.8, 1.2] {
        let pos = polar(d, 135f64.to_radians());
        let other = VesselState::new(pos, -pos.normalize(), -PI / 4.0);
        let r = apf.pair(&own, &other);
        assert_eq!((r.zone, r.role), (Zone::D, Role::StandOn));
        assert_eq!(r.negotiation, Vec2::zeros(), "d = {d}");
        if d < R2 {
            assert!(
                r.emergency.norm() > 0.1,
                "emergency barrier acts whatever the bearing"
            );
        } else {
            assert_eq!(r.emergency, Vec2::zeros());
        }
    }
    // The same geometry mirrored to starboard (T_r = 45°) is give-way and negotiates.
    let pos = polar(1.8, -PI / 4.0);
    let other = VesselState::new(pos, -pos.normalize(), PI / 4.0);
    let r = apf.pair(&own, &other);
    assert_eq!(r.role, Role::GiveWay);
    assert!(r.negotiation.norm() > 0.0);
}

#[test]
fn classic_baseline_is_radial_and_ignores_bearing() {
    let apf = ClassicApf::new(ApfParams::default()).unwrap();
    let own = VesselState::new(Vec2::zeros(), Vec2::zeros(), 0.0);
    let a = apf.acceleration(
        &own,
        &[VesselState::new(Vec2::new(0.0, 1.5), Vec2::zeros(), 0.0)],
    );
    let b = apf.acceleration(
        &own,
        &[VesselState::new(Vec2::new(0.0, -1.5), Vec2::zeros(), 0.0)],
    );
    assert!(a.y < 0.0 && a.x.abs() < 1e-15);
    assert!((a + b).norm() < 1e-12, "symmetric: {a} vs {b}");
}

#[test]
fn every_parameter_rule_has_its_error() {
    let base = ApfParams::default();
    let check = |p: ApfParams| ImprovedApf::new(p).unwrap_err();
    assert_eq!(
        check(ApfParams { r1: -0.5, ..base }),
        ApfError::Param(ParamError::NotPositive {
            field: "r1",
            value: -0.5
        })
    );
    assert!(matches!(
        check(ApfParams {
            r2: f64::NAN,
            ..base
        }),
        ApfError::Param(ParamError::NotFinite { field: "r2", .. })
    ));
    assert_eq!(
        check(ApfParams { r2: 0.9, ..base }),
        ApfError::RadiiOrder {
            d_c: 1.0,
            r2: 0.9,
            r3: 2.0
        }
    );
    assert_eq!(
        check(ApfParams { r3: 1.2, ..base }),
        ApfError::RadiiOrder {
            d_c: 1.0,
            r2: 1.5,
            r3: 1.2
        }
    );
    assert_eq!(
        check(ApfParams {
            negotiation_gain: -1.0,
            ..base
        }),
        ApfError::Param(ParamError::Negative {
            field: "negotiation_gain",
            value: -1.0
        })
    );
    assert_eq!(
        check(ApfParams {
            max_accel: 0.0,
            ..base
        }),
        ApfError::Param(ParamError::NotPositive {
            field: "max_accel",
            value: 0.0
        })
    );
    assert_eq!(
        check(ApfParams {
            min_gap: 0.6,
            ..base
        }),
        ApfError::GapTooLarge {
            value: 0.6,
            width: 0.5
        }
    );
    assert!(
        check(ApfParams { r2: 0.9, ..base })
            .to_string()
            .contains("2*r1 < r2 < r3")
    );
}

/// The negotiation force's sense for a give-way vessel heading +x with the other closing from
/// relative bearing T (clockwise from the bow): `Rotated` points to port for T beyond β = 45°
/// (the port-first turn in a crossing from starboard); `Starboard` never does, and agrees
/// with `Rotated` head-on.
#[test]
fn the_starboard_give_way_turn_never_points_to_port() {
    let own = VesselState::new(Vec2::zeros(), Vec2::new(0.5, 0.0), 0.0);
    let law = |turn| {
        ImprovedApf::new(ApfParams {
            give_way_turn: turn,
            ..ApfParams::default()
        })
        .unwrap()
    };
    let (rotated, starboard) = (
        law(petrel_apf::GiveWayTurn::Rotated),
        law(petrel_apf::GiveWayTurn::Starboard),
    );
    for t_deg in [-4.0f64, 0.0, 3.0, 30.0, 45.0, 60.0, 90.0, 110.0] {
        // Clockwise bearing T is the world angle −T; the other heads for own position.
        let at = polar(1.8, -t_deg.to_radians());
        let other = VesselState::new(at, -at.normalize() * 0.5, (-at).y.atan2(-at.x));
        let (r, s) = (
            rotated.pair(&own, &other).negotiation,
            starboard.pair(&own, &other).negotiation,
        );
        assert!(r.norm() > 0.0, "T = {t_deg}°: own gives way");
        assert!(
            (r.norm() - s.norm()).abs() < 1e-12,
            "T = {t_deg}°: same magnitude"
        );
        // +y is port for a vessel heading +x.
        assert!(
            s.y < 0.0,
            "T = {t_deg}°: starboard turn points to port: {s:?}"
        );
        if t_deg > 45.0 {
            assert!(
                r.y > 0.0,
                "T = {t_deg}°: the rotated force points to starboard: {r:?}"
            );
        }
        if t_deg <= 0.0 {
            assert!((r - s).norm() < 1e-12, "T = {t_deg}°: head-on unchanged");
        }
    }
}
