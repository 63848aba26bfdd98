//! Static obstacles as an input of their own: how a vessel sees one (`VesselState::facing`),
//! and the APFs summing them into their one capped total, bit for bit as if the obstacles
//! were vessels listed after the neighbours.

use petrel_apf::{ApfParams, ClassicApf, CollisionAvoidance, ImprovedApf, VesselState};
use petrel_core::Vec2;
use petrel_core::obstacle::Obstacle;
use proptest::prelude::*;

fn island() -> Obstacle {
    Obstacle::circle(Vec2::new(0.0, 0.0), 2.0).unwrap()
}

#[test]
fn a_vessel_sees_the_nearest_boundary_point_moving_along_it() {
    // 1 m outside the circle on +x, heading north-east at 1 m/s.
    let own = VesselState::new(Vec2::new(3.0, 0.0), Vec2::new(1.0, 1.0), 0.785);
    let seen = own.facing(&island());
    assert!((seen.position - Vec2::new(2.0, 0.0)).norm() < 1e-12);
    // The normal (+x) part of the velocity is gone, the tangential part stays.
    assert!((seen.velocity - Vec2::new(0.0, 1.0)).norm() < 1e-12);
    assert_eq!(seen.heading.to_bits(), own.heading.to_bits());
}

#[test]
fn from_inside_the_point_is_mirrored_so_it_pushes_outwards() {
    let own = VesselState::new(Vec2::new(1.5, 0.0), Vec2::new(-1.0, 0.0), 0.0);
    let seen = own.facing(&island());
    // The boundary point (2, 0) mirrored through own position: (1, 0), inward of own.
    assert!((seen.position - Vec2::new(1.0, 0.0)).norm() < 1e-12);
    let apf = ImprovedApf::new(ApfParams::default()).unwrap();
    let push = apf.acceleration_among(&own, &[], &[island()]);
    assert!(push.x > 0.0, "pushed outwards, got {push}");
}

/// A law that only knows vessels: the trait's default gives it the obstacles one at a time.
struct Radial;

impl CollisionAvoidance for Radial {
    fn detection_radius(&self) -> f64 {
        4.0
    }

    fn acceleration(&self, own: &VesselState, neighbours: &[VesselState]) -> Vec2 {
        (neighbours.iter())
            .map(|n| (own.position - n.position).normalize())
            .fold(Vec2::zeros(), |a, b| a + b)
    }
}

#[test]
fn the_default_avoids_each_obstacle_in_range_as_a_vessel() {
    let own = VesselState::new(Vec2::new(3.0, 0.0), Vec2::zeros(), 0.0);
    let far = Obstacle::circle(Vec2::new(30.0, 0.0), 1.0).unwrap();
    let a = Radial.acceleration_among(&own, &[], &[island(), far]);
    assert!((a - Vec2::new(1.0, 0.0)).norm() < 1e-12, "{a}");
}

proptest! {
    /// The APFs' obstacles go into the one capped total, after the neighbours: the same
    /// bits as listing each obstacle's point as one more neighbour.
    #[test]
    fn the_apfs_sum_obstacles_as_trailing_neighbours(
        x in -6.0..6.0f64, y in -6.0..6.0f64, heading in -3.0..3.0f64,
        speed in 0.0..2.0f64, ox in -4.0..4.0f64, oy in -4.0..4.0f64,
    ) {
        let own = VesselState::new(
            Vec2::new(x, y),
            Vec2::new(heading.cos(), heading.sin()) * speed,
            heading,
        );
        let other = VesselState::new(Vec2::new(x + ox, y + oy), Vec2::new(-0.5, 0.2), 2.0);
        let shoal = Obstacle::polygon(vec![
            Vec2::new(1.0, 1.0), Vec2::new(4.0, 1.0), Vec2::new(4.0, 3.0), Vec2::new(1.0, 3.0),
        ]).unwrap();
        let obstacles = [island(), shoal];
        let mut listed = vec![other];
        listed.extend(obstacles.iter().map(|o| own.facing(o)));
        let improved = ImprovedApf::new(ApfParams::default()).unwrap();
        let classic = ClassicApf::new(ApfParams::default()).unwrap();
        prop_assert_eq!(
            improved.acceleration_among(&own, &[other], &obstacles),
            improved.acceleration(&own, &listed)
        );
        prop_assert_eq!(
            classic.acceleration_among(&own, &[other], &obstacles),
            classic.acceleration(&own, &listed)
        );
    }
}
