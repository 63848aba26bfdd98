//! The improved APF (14)–(17) alone, on two vessels meeting head-on. Each is a point that
//! wants to keep its course at 0.5 m/s (a velocity-holding law) and adds the APF's avoidance
//! acceleration; the APF sees the other through its rings r₁ < r₂ < r₃ and COLREGs zones.
//! Nearly bow to bow, the two stop short of each other, back off a little and slide past to
//! starboard (Rule 14): a potential field trades speed for clearance. They never come
//! within the collision distance 2r₁. (The vessels are symmetric, so only A's view is printed.)
//!
//! `cargo run -p petrel-apf --example head_on`

use petrel_apf::{ApfParams, CollisionAvoidance, ImprovedApf, VesselState};
use petrel_core::Vec2;

fn main() {
    let params = ApfParams::default();
    let apf = ImprovedApf::new(params).expect("default radii are ordered");
    let (dt, hold_gain, speed) = (0.01, 1.0, 0.5);
    // A heads east along y = 0, B west along y = 0.05 (nearly on A's track).
    let routes = [Vec2::new(speed, 0.0), Vec2::new(-speed, 0.0)];
    let mut position = [Vec2::new(-4.0, 0.0), Vec2::new(4.0, 0.05)];
    let mut velocity = routes;
    let (mut closest, mut at) = (f64::INFINITY, 0.0);
    let mut last = String::new();
    let mut passed = None;
    for k in 0..3000u32 {
        let t = f64::from(k) * dt;
        let state = |i: usize| {
            let v: Vec2 = velocity[i];
            VesselState::new(position[i], v, v.y.atan2(v.x))
        };
        let (a, b) = (state(0), state(1));
        let r = apf.pair(&a, &b);
        let now = format!(
            "ring {:?}, situation {:?}, A {:?}",
            r.ring, r.situation, r.role
        );
        if now != last {
            println!("t = {t:5.2} s  d = {:.3} m  {now}", r.geometry.range);
            last = now;
        }
        if passed.is_none() && position[0].x > position[1].x {
            passed = Some(t);
        }
        let accelerations = [
            (routes[0] - velocity[0]) * hold_gain + apf.acceleration(&a, &[b]),
            (routes[1] - velocity[1]) * hold_gain + apf.acceleration(&b, &[a]),
        ];
        for i in 0..2 {
            velocity[i] += accelerations[i] * dt;
            position[i] += velocity[i] * dt;
        }
        let d = (position[0] - position[1]).norm();
        if d < closest {
            (closest, at) = (d, t);
        }
    }
    println!(
        "closest approach {closest:.3} m at {at:.2} s (collision distance 2r1 = {} m); \
         abeam at {:.2} s",
        params.collision_distance(),
        passed.expect("they pass within the run")
    );
    let lateral = [position[0].y, position[1].y - 0.05];
    println!(
        "A ends {:.3} m to the right of its track, B {:.3} m to the right of its own",
        -lateral[0], lateral[1]
    );
    assert!(closest > params.collision_distance());
    assert!(
        lateral[0] < 0.0 && lateral[1] > 0.0,
        "both turned to starboard"
    );
}
