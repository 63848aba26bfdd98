//! Traffic ships: non-cooperative vessels that keep course and speed, or follow a route of
//! straight legs, and never react. The team sees their true state and gives way to them by
//! the rules, bearing the whole responsibility (the safety filter gives them no braking).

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
}

fn default_radius() -> f64 {
    0.5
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
        out
    }

    /// The ship's state at time `t` (s), kinematic: constant speed along the heading, or
    /// along each leg of the route in turn, at rest after its end.
    pub fn at(&self, t: f64) -> VesselState {
        let start = Vec2::from(self.position);
        if self.waypoints.is_empty() {
            let psi = self.heading_deg.to_radians();
            let v = Vec2::new(psi.cos(), psi.sin()) * self.speed;
            return VesselState::new(start + v * t, v, psi);
        }
        let mut from = start;
        let mut elapsed = 0.0;
        let mut heading = self.heading_deg.to_radians();
        for (k, w) in self.waypoints.iter().enumerate() {
            let to = Vec2::from(*w);
            let leg = to - from;
            let speed = self.leg_speeds.get(k).copied().unwrap_or(self.speed);
            heading = leg.y.atan2(leg.x);
            let duration = if speed > 0.0 {
                leg.norm() / speed
            } else {
                f64::INFINITY
            };
            if t < elapsed + duration {
                let along = leg / leg.norm();
                return VesselState::new(
                    from + along * (speed * (t - elapsed)),
                    along * speed,
                    heading,
                );
            }
            elapsed += duration;
            from = to;
        }
        VesselState::new(from, Vec2::zeros(), heading)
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

    #[test]
    fn bad_fields_are_named() {
        let mut bad = ship(vec![[0.0, 0.0]], vec![1.0, 2.0]);
        bad.radius = -1.0;
        let fields: Vec<String> = bad.problems().into_iter().map(|(f, _)| f).collect();
        assert_eq!(fields, ["radius", "leg_speeds", "waypoints[0]"]);
    }
}
