//! Traffic ships: non-cooperative vessels that keep course and speed, or follow a route of
//! straight legs joined by turns at a bounded rate, and never react. The team sees their
//! true state and gives way to them by the rules, bearing the whole responsibility (the
//! safety filter gives them no braking).

use petrel_apf::VesselState;
use petrel_core::Vec2;
use serde::Deserialize;

/// `[[traffic]]`: one traffic ship.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrafficSpec {
    /// Display name (unique among agents and traffic).
    pub name: String,
    /// Position at t = 0 [x, y] (m).
    pub position: [f64; 2],
    /// Heading, degrees CCW from +x (the agents' convention). Default 0. Ignored after the
    /// first waypoint is set: the ship then heads along each leg.
    #[serde(default)]
    pub heading_deg: f64,
    /// Speed (m/s), along the heading, or along the first leg of a route.
    pub speed: f64,
    /// A route: [[x, y], …] (m), legs from `position` to each in turn; after the last the ship
    /// stops. Default none: a straight course.
    #[serde(default)]
    pub waypoints: Vec<[f64; 2]>,
    /// Speed per leg (m/s), one per waypoint. Default `speed` on every leg.
    #[serde(default)]
    pub leg_speeds: Vec<f64>,
    /// Radius of the disc it occupies, for collisions and the filter (m). Default r₁ = 0.5.
    #[serde(default = "default_radius")]
    pub radius: f64,
    /// Rate of turn at a waypoint (degrees/s): the ship turns from one leg onto the next on
    /// the arc of radius speed/rate tangent to both, cutting the corner, its centripetal
    /// acceleration speed × rate. Default 3, a harbour vessel's (0.04 m/s² at 0.8 m/s, well
    /// inside the filter's `max_acceleration`); ∞ turns on the spot.
    #[serde(default = "default_turn_rate")]
    pub turn_rate_deg_s: f64,
}

fn default_radius() -> f64 {
    0.5
}

fn default_turn_rate() -> f64 {
    3.0
}

/// A stretch of a route at constant speed.
#[derive(Debug, Clone, Copy)]
enum Stretch {
    /// From `from` along the unit `direction` for `length` (m).
    Line {
        from: Vec2,
        direction: Vec2,
        length: f64,
    },
    /// Round `centre` at `radius` (m), from the bearing `start` (rad, from +x) through the
    /// signed `sweep` (rad, positive counter-clockwise).
    Arc {
        centre: Vec2,
        radius: f64,
        start: f64,
        sweep: f64,
    },
}

impl Stretch {
    fn length(&self) -> f64 {
        match *self {
            Self::Line { length, .. } => length,
            Self::Arc { radius, sweep, .. } => radius * sweep.abs(),
        }
    }

    /// Position, unit direction of travel and heading `s` (m) along it.
    fn at(&self, s: f64) -> (Vec2, Vec2, f64) {
        match *self {
            Self::Line {
                from, direction, ..
            } => (
                from + direction * s,
                direction,
                direction.y.atan2(direction.x),
            ),
            Self::Arc {
                centre,
                radius,
                start,
                sweep,
            } => {
                let turn = sweep.signum();
                let angle = start + turn * s / radius;
                let out = Vec2::new(angle.cos(), angle.sin());
                let direction = Vec2::new(-out.y, out.x) * turn;
                let heading = direction.y.atan2(direction.x);
                (centre + out * radius, direction, heading)
            }
        }
    }
}

impl TrafficSpec {
    /// Every rule the ship's fields must keep, as (field, message) pairs.
    pub fn problems(&self) -> Vec<(String, String)> {
        let mut out = Vec::new();
        let mut finite = |field: String, v: &[f64]| {
            if let Some(x) = v.iter().find(|x| !x.is_finite()) {
                out.push((field, format!("must be finite, got {x}")));
            }
        };
        finite("position".into(), &self.position);
        finite("heading_deg".into(), &[self.heading_deg]);
        for (k, w) in self.waypoints.iter().enumerate() {
            finite(format!("waypoints[{k}]"), w);
        }
        if !(self.speed >= 0.0 && self.speed.is_finite()) {
            out.push((
                "speed".into(),
                format!("must be non-negative and finite, got {}", self.speed),
            ));
        }
        if !(self.radius > 0.0 && self.radius.is_finite()) {
            out.push((
                "radius".into(),
                format!("must be positive and finite, got {}", self.radius),
            ));
        }
        if !self.leg_speeds.is_empty() && self.leg_speeds.len() != self.waypoints.len() {
            out.push((
                "leg_speeds".into(),
                format!(
                    "needs one speed per waypoint ({}), got {}",
                    self.waypoints.len(),
                    self.leg_speeds.len()
                ),
            ));
        }
        for (k, v) in self.leg_speeds.iter().enumerate() {
            if !(*v > 0.0 && v.is_finite()) {
                out.push((
                    format!("leg_speeds[{k}]"),
                    format!("must be positive and finite, got {v}"),
                ));
            }
        }
        if self.turn_rate_deg_s.is_nan() || self.turn_rate_deg_s <= 0.0 {
            out.push((
                "turn_rate_deg_s".into(),
                format!(
                    "must be positive (∞ to turn on the spot), got {}",
                    self.turn_rate_deg_s
                ),
            ));
        }
        let mut from = self.position;
        for (k, w) in self.waypoints.iter().enumerate() {
            if (Vec2::from(*w) - Vec2::from(from)).norm_squared() <= 0.0 {
                out.push((
                    format!("waypoints[{k}]"),
                    "repeats the point before it".into(),
                ));
            }
            from = *w;
        }
        if out.is_empty() {
            out.extend(self.crowded_turns());
        }
        out
    }

    /// The route's points: the start, then each waypoint.
    fn points(&self) -> Vec<Vec2> {
        std::iter::once(self.position)
            .chain(self.waypoints.iter().copied())
            .map(Vec2::from)
            .collect()
    }

    fn leg_speed(&self, k: usize) -> f64 {
        self.leg_speeds.get(k).copied().unwrap_or(self.speed)
    }

    /// At waypoint `k` (not the last), the turn from leg k onto leg k + 1: its signed angle
    /// (rad) and how far (m) before and after the waypoint its arc meets the legs.
    fn corner(&self, points: &[Vec2], k: usize) -> (f64, f64) {
        let (a, b, c) = (points[k], points[k + 1], points[k + 2]);
        let (d_in, d_out) = ((b - a).normalize(), (c - b).normalize());
        let angle = d_in.perp(&d_out).atan2(d_in.dot(&d_out));
        let rate = self.turn_rate_deg_s.to_radians();
        let radius = self.leg_speed(k) / rate;
        let tangent = if angle == 0.0 || radius == 0.0 {
            0.0
        } else {
            radius * (0.5 * angle.abs()).tan()
        };
        (angle, tangent)
    }

    /// Every leg too short for the turns at its ends, as a problem of the waypoint it ends at.
    fn crowded_turns(&self) -> Vec<(String, String)> {
        let points = self.points();
        let corners = points.len().saturating_sub(2);
        let tangent = |k: usize| {
            if k < corners {
                self.corner(&points, k).1
            } else {
                0.0
            }
        };
        (0..self.waypoints.len())
            .filter_map(|k| {
                let need = if k == 0 { 0.0 } else { tangent(k - 1) } + tangent(k);
                let leg = (points[k + 1] - points[k]).norm();
                (need > leg).then(|| {
                    (
                        format!("waypoints[{k}]"),
                        format!(
                            "the leg to it is {leg:.2} m long, but turning at \
                             turn_rate_deg_s = {} at its ends needs {need:.2} m of it",
                            self.turn_rate_deg_s
                        ),
                    )
                })
            })
            .collect()
    }

    /// The route as stretches of constant speed (m/s): each leg's line, the arc onto the
    /// next at the leg's speed, and so on.
    fn stretches(&self) -> Vec<(Stretch, f64)> {
        let points = self.points();
        let corners = points.len().saturating_sub(2);
        let mut out = Vec::with_capacity(2 * self.waypoints.len());
        let mut from = points[0];
        for k in 0..self.waypoints.len() {
            let (to, speed) = (points[k + 1], self.leg_speed(k));
            let direction = (to - points[k]).normalize();
            let (angle, tangent) = if k < corners {
                self.corner(&points, k)
            } else {
                (0.0, 0.0)
            };
            let end = to - direction * tangent;
            let line = Stretch::Line {
                from,
                direction,
                length: (end - from).norm(),
            };
            out.push((line, speed));
            from = end;
            if tangent > 0.0 {
                let radius = speed / self.turn_rate_deg_s.to_radians();
                let left = Vec2::new(-direction.y, direction.x) * angle.signum();
                let centre = end + left * radius;
                let start = (end - centre).y.atan2((end - centre).x);
                let arc = Stretch::Arc {
                    centre,
                    radius,
                    start,
                    sweep: angle,
                };
                out.push((arc, speed));
                from = arc.at(arc.length()).0;
            }
        }
        out
    }

    /// The ship's state at time `t` (s), kinematic: constant speed along the heading, or
    /// along each leg of the route and round each turn in turn, at rest after its end.
    pub fn at(&self, t: f64) -> VesselState {
        let start = Vec2::from(self.position);
        if self.waypoints.is_empty() {
            let psi = self.heading_deg.to_radians();
            let v = Vec2::new(psi.cos(), psi.sin()) * self.speed;
            return VesselState::new(start + v * t, v, psi);
        }
        let mut elapsed = 0.0;
        let mut last = (start, self.heading_deg.to_radians());
        for (stretch, speed) in self.stretches() {
            let length = stretch.length();
            let duration = if speed > 0.0 {
                length / speed
            } else {
                f64::INFINITY
            };
            let (_, _, heading) = stretch.at(0.0);
            if t < elapsed + duration {
                let (position, direction, heading) = stretch.at(speed * (t - elapsed));
                return VesselState::new(position, direction * speed, heading);
            }
            elapsed += duration;
            let (end, _, end_heading) = stretch.at(length);
            last = (end, if length > 0.0 { end_heading } else { heading });
        }
        VesselState::new(last.0, Vec2::zeros(), last.1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn ship(waypoints: Vec<[f64; 2]>, leg_speeds: Vec<f64>) -> TrafficSpec {
        TrafficSpec {
            name: "T".into(),
            position: [0.0, 0.0],
            heading_deg: 90.0,
            speed: 1.0,
            waypoints,
            leg_speeds,
            radius: 0.5,
            turn_rate_deg_s: f64::INFINITY,
        }
    }

    #[test]
    fn a_ship_keeps_course_and_speed() {
        let s = ship(vec![], vec![]).at(3.0);
        assert_relative_eq!(s.position, Vec2::new(0.0, 3.0), epsilon = 1e-12);
        assert_relative_eq!(s.velocity, Vec2::new(0.0, 1.0), epsilon = 1e-12);
    }

    #[test]
    fn a_route_is_sailed_leg_by_leg_and_ends_at_rest() {
        let route = ship(vec![[4.0, 0.0], [4.0, 6.0]], vec![2.0, 1.0]);
        assert!(route.problems().is_empty());
        // 2 s on the first leg, then 6 s on the second.
        assert_relative_eq!(route.at(1.0).position, Vec2::new(2.0, 0.0), epsilon = 1e-12);
        let s = route.at(5.0);
        assert_relative_eq!(s.position, Vec2::new(4.0, 3.0), epsilon = 1e-12);
        assert_relative_eq!(s.velocity, Vec2::new(0.0, 1.0), epsilon = 1e-12);
        let end = route.at(20.0);
        assert_relative_eq!(end.position, Vec2::new(4.0, 6.0), epsilon = 1e-12);
        assert_eq!(end.velocity, Vec2::zeros());
    }

    /// A right-angle turn at 1 m/s and 0.5 rad/s: the arc of radius 2 m tangent to both
    /// legs 2 m from the corner, sailed in π s.
    #[test]
    fn a_turn_is_the_arc_tangent_to_both_legs() {
        let mut turn = ship(vec![[10.0, 0.0], [10.0, 10.0]], vec![]);
        turn.turn_rate_deg_s = 0.5f64.to_degrees();
        assert!(turn.problems().is_empty(), "{:?}", turn.problems());
        let mid = turn.at(8.0 + std::f64::consts::FRAC_PI_4 * 2.0);
        let r = std::f64::consts::SQRT_2;
        assert_relative_eq!(mid.position, Vec2::new(8.0 + r, 2.0 - r), epsilon = 1e-9);
        assert_relative_eq!(mid.velocity, Vec2::new(1.0, 1.0) / r, epsilon = 1e-9);
        assert_relative_eq!(mid.heading, std::f64::consts::FRAC_PI_4, epsilon = 1e-9);
        let after = turn.at(8.0 + std::f64::consts::PI + 3.0);
        assert_relative_eq!(after.position, Vec2::new(10.0, 5.0), epsilon = 1e-9);
        let end = turn.at(30.0);
        assert_relative_eq!(end.position, Vec2::new(10.0, 10.0), epsilon = 1e-9);
        assert_eq!(end.velocity, Vec2::zeros());
    }

    /// Along a route with turns both ways the ship never jumps and never turns faster than
    /// its rate; with an unbounded rate it turns on the spot.
    #[test]
    fn the_heading_turns_no_faster_than_the_rate() {
        let mut route = ship(vec![[12.0, 0.0], [12.0, 12.0], [30.0, 2.0]], vec![]);
        route.turn_rate_deg_s = 20.0;
        assert!(route.problems().is_empty(), "{:?}", route.problems());
        let (dt, rate) = (0.01, 20f64.to_radians());
        let mut worst = 0.0f64;
        for k in 0..6000 {
            let (a, b) = (route.at(f64::from(k) * dt), route.at(f64::from(k + 1) * dt));
            assert!(
                (b.position - a.position).norm() <= dt * (1.0 + 1e-9),
                "step {k}"
            );
            let turn = petrel_core::frames::wrap_pi(b.heading - a.heading).abs();
            worst = worst.max(turn / dt);
        }
        assert!(worst <= rate * (1.0 + 1e-9), "{worst} rad/s");
        assert!(worst > 0.99 * rate, "it turned at {worst} rad/s");
        route.turn_rate_deg_s = f64::INFINITY;
        let corner = route.at(12.0 + 1e-9);
        assert_relative_eq!(corner.heading, std::f64::consts::FRAC_PI_2, epsilon = 1e-12);
    }

    #[test]
    fn a_leg_too_short_for_its_turns_is_named() {
        let mut tight = ship(vec![[3.0, 0.0], [3.0, 3.0], [0.0, 3.0]], vec![]);
        tight.turn_rate_deg_s = 10.0;
        let problems = tight.problems();
        let fields: Vec<&str> = problems.iter().map(|(f, _)| f.as_str()).collect();
        assert_eq!(
            fields,
            ["waypoints[0]", "waypoints[1]", "waypoints[2]"],
            "{problems:?}"
        );
        assert!(
            problems[1].1.contains("turn_rate_deg_s = 10"),
            "{problems:?}"
        );
        tight.turn_rate_deg_s = 0.0;
        assert_eq!(tight.problems()[0].0, "turn_rate_deg_s");
    }

    #[test]
    fn bad_fields_are_named() {
        let mut bad = ship(vec![[0.0, 0.0]], vec![1.0, 2.0]);
        bad.radius = -1.0;
        let fields: Vec<String> = bad.problems().into_iter().map(|(f, _)| f).collect();
        assert_eq!(fields, ["radius", "leg_speeds", "waypoints[0]"]);
    }
}
