//! A crossing (Rule 15): own vessel heads north at 1 m/s, another heads west at 1 m/s from
//! her starboard side, on a collision course. Own vessel must give way. Three ways of doing
//! it, each judged by the assessment ([`EncounterJudge`]): holding on (no action), turning to
//! port late, and the COLREGs guidance, which alters to starboard early and holds it until
//! the other is past and clear.
//!
//! `cargo run -p petrel-colregs --example crossing`

use petrel_colregs::{AssessParams, Course, EncounterJudge, Guidance, GuidanceParams};
use petrel_core::Vec2;
use petrel_encounter::VesselState;

#[derive(Clone, Copy)]
enum Conduct {
    HoldOn,
    LatePort,
    Guided,
}

fn encounter(conduct: Conduct) {
    let dt = 0.05;
    let guidance = Guidance::new(GuidanceParams::default()).expect("default parameters");
    let mut course = Course::default();
    let route = Vec2::new(0.0, 1.0);
    let (mut own, mut other) = (Vec2::new(0.0, -15.0), Vec2::new(15.0, 0.0));
    let other_v = Vec2::new(-1.0, 0.0);
    let mut own_v = route;
    let mut judge = EncounterJudge::new(AssessParams::default());
    let state = |p: Vec2, v: Vec2| VesselState::new(p, v, v.y.atan2(v.x));
    for k in 0..800u32 {
        let t = f64::from(k) * dt;
        let (a, b) = (state(own, own_v), state(other, other_v));
        if let Some(assessment) = judge.sample(t, &a, &b, None) {
            report(conduct, &assessment);
            return;
        }
        let wanted = match conduct {
            // Within 6 m, swing hard to port (left of north: −x).
            Conduct::LatePort if (other - own).norm() < 6.0 => Vec2::new(-0.7, 0.7),
            Conduct::HoldOn | Conduct::LatePort => route,
            Conduct::Guided => guidance.steer(&mut course, &a, route, &[(1, b)], dt),
        };
        // Own vessel follows the wanted velocity with a 1 s time constant.
        own_v += (wanted - own_v) * dt;
        own += own_v * dt;
        other += other_v * dt;
    }
    if let Some(assessment) = judge.finish() {
        report(conduct, &assessment);
    }
}

fn report(conduct: Conduct, a: &petrel_colregs::Assessment) {
    let name = match conduct {
        Conduct::HoldOn => "holding on",
        Conduct::LatePort => "a late turn to port",
        Conduct::Guided => "the COLREGs guidance",
    };
    println!("{name}:");
    println!(
        "  situation {:?}, CPA {:.2} m at {:.1} s, safety score {:.2}",
        a.situation, a.cpa, a.cpa_t, a.score
    );
    if let Some(m) = &a.manoeuvre {
        println!(
            "  first manoeuvre at {:.1} s, {} by {:.0}°, {:.1} s before the CPA",
            m.t,
            m.direction.name(),
            m.course_change_deg,
            m.tcpa
        );
    }
    println!(
        "  rules {}: {}{}",
        a.verdict.rules,
        if a.verdict.compliant {
            "complied"
        } else {
            "did not comply"
        },
        if a.verdict.reasons.is_empty() {
            String::new()
        } else {
            format!(" ({})", a.verdict.reasons.join("; "))
        }
    );
    match conduct {
        Conduct::Guided => assert!(a.verdict.compliant && a.cpa >= 2.0),
        _ => assert!(!a.verdict.compliant),
    }
}

fn main() {
    for conduct in [Conduct::HoldOn, Conduct::LatePort, Conduct::Guided] {
        encounter(conduct);
    }
}
