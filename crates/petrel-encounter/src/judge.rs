//! An encounter as every law, the filter and the recorder judge it: the pair's geometry, the
//! other's zone and own role, the ring its range is in and the named situation.

use crate::encounter::{classify, classify_sighting};
use crate::{PairGeometry, Ring, Role, Sighting, Situation, VesselState, Zone};

/// The rings of an encounter (m): inside the collision distance d_c = 2 r₁ prohibited, then
/// emergency to r₂, negotiation to r₃, safe beyond (the radii of the avoidance parameters,
/// whatever law acts). `r2` is also the safety radius of the collision cone θ_m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rings {
    /// The collision distance d_c = 2 r₁ (m).
    pub collision: f64,
    /// r₂ (m).
    pub r2: f64,
    /// r₃, the detection radius (m).
    pub r3: f64,
}

/// One vessel's view of an encounter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Encounter {
    /// The pair's geometry.
    pub geometry: PairGeometry,
    /// The other's zone by relative bearing.
    pub zone: Zone,
    /// Own role by that zone.
    pub role: Role,
    /// The ring of the pair's range.
    pub ring: Ring,
    /// The named COLREGs situation.
    pub situation: Situation,
}

impl Rings {
    /// The ring of a pair at `range` (m).
    pub fn ring(&self, range: f64) -> Ring {
        Ring::of(range, self.collision, self.r2, self.r3)
    }

    /// The encounter of `other` as `own` sees it.
    pub fn judge(&self, own: &VesselState, other: &VesselState) -> Encounter {
        let geometry = PairGeometry::new(own, other, self.r2);
        let zone = Zone::of(geometry.bearing);
        Encounter {
            geometry,
            zone,
            role: zone.role(),
            ring: self.ring(geometry.range),
            situation: classify(own.heading, other.heading, &geometry),
        }
    }

    /// The ring and situation of [`Self::judge`], bit for bit, from a [`Sighting`]: no cone
    /// angles or closest approach, and the bearing only for a pair that closes. For a
    /// watcher of every pair in range, which needs no more.
    pub fn ring_and_situation(&self, own: &VesselState, other: &VesselState) -> (Ring, Situation) {
        let s = Sighting::new(own, other);
        (
            self.ring(s.range),
            classify_sighting(own.heading, other.heading, &s),
        )
    }
}
