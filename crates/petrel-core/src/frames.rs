//! Angles and frames.
//!
//! Inside Petrel every angle is in radians and measured counter-clockwise (CCW) from the
//! Earth-fixed +x axis. Mariners measure a *relative bearing* clockwise (CW) from the own bow;
//! [`relative_bearing`] is the single conversion between the two conventions.

use crate::Vec2;
use std::f64::consts::{PI, TAU};

/// Wraps an angle into (−π, π].
pub fn wrap_pi(a: f64) -> f64 {
    let w = a.rem_euclid(TAU);
    if w > PI { w - TAU } else { w }
}

/// Wraps an angle into [0, 2π).
pub fn wrap_two_pi(a: f64) -> f64 {
    let w = a.rem_euclid(TAU);
    // rem_euclid may round up to exactly TAU for tiny negative inputs.
    if w >= TAU { 0.0 } else { w }
}

/// Relative bearing T_r of a target seen from own ship, **clockwise from own bow**, in
/// [0, 2π) rad.
///
/// `own_heading` is own ψ (CCW from +x, rad); `line_of_sight` is the vector from own ship to the
/// target in the Earth frame. A target dead ahead has T_r = 0, one on the starboard beam
/// (to the right of the bow) T_r = π/2, one on the port beam T_r = 3π/2.
pub fn relative_bearing(own_heading: f64, line_of_sight: &Vec2) -> f64 {
    let los_angle = line_of_sight.y.atan2(line_of_sight.x);
    // CCW angle of the target relative to the bow, negated to count clockwise.
    wrap_two_pi(own_heading - los_angle)
}

/// Degrees to radians (file and API boundary only).
pub fn deg(d: f64) -> f64 {
    d.to_radians()
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn bearing_conventions() {
        // Heading north (+y): a target to the east (+x) is on the starboard beam.
        let north = PI / 2.0;
        assert_relative_eq!(relative_bearing(north, &Vec2::new(1.0, 0.0)), PI / 2.0);
        assert_relative_eq!(relative_bearing(north, &Vec2::new(0.0, 1.0)), 0.0);
        assert_relative_eq!(relative_bearing(north, &Vec2::new(-1.0, 0.0)), 1.5 * PI);
        assert_relative_eq!(relative_bearing(north, &Vec2::new(0.0, -1.0)), PI);
        // Heading east: a target slightly to the left of the bow is just below 360°.
        let tr = relative_bearing(0.0, &Vec2::new(1.0, 0.01));
        assert!(tr > deg(359.0) && tr < TAU);
    }

    #[test]
    fn wraps() {
        assert_relative_eq!(wrap_pi(3.0 * PI), PI);
        assert_relative_eq!(wrap_pi(-PI / 2.0), -PI / 2.0);
        assert_relative_eq!(wrap_two_pi(-PI / 2.0), 1.5 * PI);
        assert!(wrap_two_pi(-1e-18) < TAU);
    }
}
