//! The COLREGs geometry of a pair of surface vessels: what the potential field, the safety
//! filter, the assessment and the guidance all read, in one crate below them.
//!
//! * [`geometry`]: range, relative bearing T_r, relative velocity, the angle θ between line of
//!   sight and relative velocity, the collision-cone half-angle θ_m, closing speed, DCPA, TCPA
//!   ([`PairGeometry`]), and the part that needs no inverse trigonometry ([`Sighting`]).
//! * [`encounter`]: the zones A–D by relative bearing with own role (give-way or stand-on),
//!   the rings (safe, negotiation, emergency, prohibited) and the named COLREGs situation
//!   (Rules 13–17).
//! * [`judge`]: the whole [`Encounter`] of a pair under the [`Rings`] of the avoidance
//!   parameters, as the laws, the filter and the recorder all judge it.
//! * [`hold`]: the situation a pair keeps from the onset of its encounter until it is past
//!   and clear ([`HeldSituation`]), and the duty each situation gives.
//!
//! ```
//! use petrel_core::Vec2;
//! use petrel_encounter::encounter::classify;
//! use petrel_encounter::{PairGeometry, Role, Situation, VesselState, Zone};
//! // Own vessel heading +x; the other 10 m ahead on the reciprocal course.
//! let own = VesselState::new(Vec2::zeros(), Vec2::new(1.0, 0.0), 0.0);
//! let other = VesselState::new(Vec2::new(10.0, 0.0), Vec2::new(-1.0, 0.0), std::f64::consts::PI);
//! let g = PairGeometry::new(&own, &other, 1.0);
//! assert_eq!(Zone::of(g.bearing), Zone::A);
//! assert_eq!(Zone::A.role(), Role::GiveWay);
//! assert_eq!(classify(own.heading, other.heading, &g), Situation::HeadOn);
//! ```
//!
//! More: `cargo run -p petrel-encounter --example sectors`.

pub mod encounter;
pub mod geometry;
pub mod hold;
pub mod judge;

pub use encounter::{Ring, Role, Situation, Zone, role_toward};
pub use geometry::{PairGeometry, Sighting};
pub use hold::HeldSituation;
pub use judge::{Encounter, Rings};

use petrel_core::Vec2;
use petrel_core::obstacle::Obstacle;

/// What a vessel shares with its neighbours: hand-point position (m), velocity (m/s) and
/// heading ψ (rad, CCW from +x).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VesselState {
    /// Position of the controlled (hand) point (m).
    pub position: Vec2,
    /// Velocity of that point (m/s).
    pub velocity: Vec2,
    /// Heading ψ (rad).
    pub heading: f64,
}

impl VesselState {
    /// A vessel state.
    pub fn new(position: Vec2, velocity: Vec2, heading: f64) -> Self {
        Self {
            position,
            velocity,
            heading,
        }
    }

    /// How this vessel sees a static obstacle: the nearest point of its boundary (from
    /// inside, that point's mirror image, so that it pushes outwards), moving with this
    /// vessel's velocity along the boundary, on this vessel's heading. A law that avoids
    /// vessels avoids the obstacle through it (`docs/safety.md`, "Static obstacles").
    #[must_use]
    pub fn facing(&self, obstacle: &Obstacle) -> Self {
        let (point, distance) = obstacle.nearest(&self.position);
        let normal = (self.position - point) / distance.abs().max(f64::MIN_POSITIVE);
        Self {
            position: if distance < 0.0 {
                2.0 * self.position - point
            } else {
                point
            },
            velocity: self.velocity - normal * self.velocity.dot(&normal),
            heading: self.heading,
        }
    }
}
