//! Encounter geometry of a pair of vessels.

use crate::VesselState;
use petrel_core::{Vec2, frames::relative_bearing};

/// The geometry of `other` as seen from `own`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairGeometry {
    /// Range ‖p_j − p_i‖ (m).
    pub range: f64,
    /// Unit vector from the other vessel to own (the direction of repulsion); when the two
    /// coincide, own stern direction.
    pub away: Vec2,
    /// Relative bearing T_r of the other vessel, clockwise from own bow, in [0, 2π) (rad).
    pub bearing: f64,
    /// Relative velocity v_i − v_j (m/s).
    pub relative_velocity: Vec2,
    /// Angle θ ∈ [0, π] between the line of sight i → j and v_i − v_j (rad); π/2 when the
    /// relative velocity is zero.
    pub theta: f64,
    /// Collision-cone half-angle θ_m = asin(min(1, r_cone/range)) (rad).
    pub theta_m: f64,
    /// Closing speed (v_i − v_j)·(line of sight unit) (m/s), positive when closing.
    pub closing_speed: f64,
    /// Time to the closest point of approach (s); 0 when already past it or not moving.
    pub tcpa: f64,
    /// Distance at the closest point of approach (m).
    pub dcpa: f64,
}

/// What a pair's range, ring and COLREGs situation need of its geometry: the part of
/// [`PairGeometry`] without an inverse trigonometric function (the bearing is taken apart,
/// [`Sighting::bearing`], only where it is needed).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sighting {
    /// The line of sight p_j − p_i (m).
    pub line_of_sight: Vec2,
    /// Range ‖p_j − p_i‖ (m).
    pub range: f64,
    /// [`PairGeometry::away`].
    pub away: Vec2,
    /// Relative velocity v_i − v_j (m/s).
    pub relative_velocity: Vec2,
    /// [`PairGeometry::closing_speed`] (m/s).
    pub closing_speed: f64,
}

impl Sighting {
    /// `other` as seen from `own`: the same values as [`PairGeometry::new`]'s, bit for bit.
    pub fn new(own: &VesselState, other: &VesselState) -> Self {
        let los = other.position - own.position;
        let range = los.norm();
        let away = if range > 0.0 {
            -los / range
        } else {
            -Vec2::new(own.heading.cos(), own.heading.sin())
        };
        let rel = own.velocity - other.velocity;
        Self {
            line_of_sight: los,
            range,
            away,
            relative_velocity: rel,
            closing_speed: -rel.dot(&away),
        }
    }

    /// [`PairGeometry::bearing`] for own heading `own_heading` (rad).
    pub fn bearing(&self, own_heading: f64) -> f64 {
        relative_bearing(own_heading, &self.line_of_sight)
    }
}

impl PairGeometry {
    /// The geometry, with `cone_radius` (m) the radius of the collision cone (r₂ for the
    /// improved APF).
    pub fn new(own: &VesselState, other: &VesselState, cone_radius: f64) -> Self {
        let sighting = Sighting::new(own, other);
        let Sighting {
            line_of_sight: los,
            range,
            away,
            relative_velocity: rel,
            closing_speed,
        } = sighting;
        let speed = rel.norm();
        let theta = if speed > 0.0 && range > 0.0 {
            (closing_speed / speed).clamp(-1.0, 1.0).acos()
        } else {
            std::f64::consts::FRAC_PI_2
        };
        let theta_m = if range > 0.0 {
            (cone_radius / range).min(1.0).asin()
        } else {
            std::f64::consts::FRAC_PI_2
        };
        // Other relative to own moves with w = v_j − v_i = −rel from r = los.
        let tcpa = if speed > 0.0 {
            (los.dot(&rel) / (speed * speed)).max(0.0)
        } else {
            0.0
        };
        let dcpa = (los - rel * tcpa).norm();
        Self {
            range,
            away,
            bearing: sighting.bearing(own.heading),
            relative_velocity: rel,
            theta,
            theta_m,
            closing_speed,
            tcpa,
            dcpa,
        }
    }

    /// The danger index D = (e^{θ_m − θ} − 1)/(e^{θ_m} − 1) for θ < θ_m, else 0: 1 on a
    /// head-on collision course, falling to 0 at the edge of the collision cone, 0 in a steady
    /// formation.
    pub fn danger(&self) -> f64 {
        if self.theta >= self.theta_m || self.theta_m <= 0.0 || self.closing_speed <= 0.0 {
            0.0
        } else {
            ((self.theta_m - self.theta).exp_m1() / self.theta_m.exp_m1()).clamp(0.0, 1.0)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn head_on_geometry() {
        let own = VesselState::new(Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0), 0.0);
        let other = VesselState::new(
            Vec2::new(10.0, 0.5),
            Vec2::new(-1.0, 0.0),
            std::f64::consts::PI,
        );
        let g = PairGeometry::new(&own, &other, 1.5);
        assert_relative_eq!(g.range, (100.25f64).sqrt());
        assert_relative_eq!(g.tcpa, 5.0, epsilon = 1e-12);
        assert_relative_eq!(g.dcpa, 0.5, epsilon = 1e-12);
        assert!(g.closing_speed > 1.99);
        assert!(
            g.bearing > 6.0 || g.bearing < 0.1,
            "dead ahead, slightly to port: {}",
            g.bearing
        );
        let (theta, theta_m) = (0.5f64.atan2(10.0), (1.5 / g.range).asin());
        assert_relative_eq!(g.theta, theta, epsilon = 1e-12);
        assert_relative_eq!(
            g.danger(),
            (theta_m - theta).exp_m1() / theta_m.exp_m1(),
            epsilon = 1e-12
        );
        // Dead on course the danger is 1.
        let dead_ahead = VesselState::new(
            Vec2::new(10.0, 0.0),
            Vec2::new(-1.0, 0.0),
            std::f64::consts::PI,
        );
        assert_relative_eq!(PairGeometry::new(&own, &dead_ahead, 1.5).danger(), 1.0);
    }

    #[test]
    fn receding_pair_has_no_danger() {
        let own = VesselState::new(Vec2::zeros(), Vec2::new(-1.0, 0.0), 0.0);
        let other = VesselState::new(Vec2::new(1.8, 0.0), Vec2::new(1.0, 0.0), 0.0);
        let g = PairGeometry::new(&own, &other, 1.5);
        assert!(g.closing_speed < 0.0);
        assert_relative_eq!(g.tcpa, 0.0);
        assert_relative_eq!(g.danger(), 0.0);
    }
}
