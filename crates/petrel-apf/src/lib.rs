//! COLREGs-aware collision avoidance for surface vessels (Section 2.3 of the paper).
//!
//! * [`geometry`] and [`encounter`], re-exported from `petrel-encounter`: the pair's range,
//!   bearing and CPA; the zones A–D by relative bearing (give-way or stand-on), the rings
//!   (safe, negotiation, emergency, prohibited) and the named COLREGs situation (Rules 13–17).
//! * [`CollisionAvoidance`]: own vessel + neighbours → avoidance acceleration; the APFs here
//!   also give a per-pair [`PairReport`] for diagnostics (`pair`). Implementations: [`ImprovedApf`] (eqs. 14–17 as resolved
//!   in `docs/paper-deviations.md`), [`ClassicApf`] (radial repulsion, no COLREGs) and
//!   [`NoAvoidance`] (also implemented by `()`).
//! * [`NeighbourGrid`]: a spatial hash with cells of side r₃, so finding every vessel's
//!   neighbours costs O(vessels) per step and allocates nothing once sized.
//!
//! Forces are accelerations of the hand point (m/s²), to be added before G⁻¹ in the formation
//! law. They are never NaN or infinite: a pair at or inside the collision distance d_c = 2 r₁
//! gets the barrier evaluated at d_c + `min_gap`, and is flagged as a violation.
//!
//! ```
//! use petrel_apf::{ApfParams, CollisionAvoidance, ImprovedApf, VesselState};
//! use petrel_core::Vec2;
//! let apf = ImprovedApf::new(ApfParams::default()).unwrap();
//! let own = VesselState::new(Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0), 0.0);
//! let other = VesselState::new(Vec2::new(1.8, 0.0), Vec2::new(-1.0, 0.0), std::f64::consts::PI);
//! let a = apf.acceleration(&own, &[other]);
//! assert!(a.x < 0.0 && a.y < 0.0); // pushed back and to starboard (−y when heading +x)
//! ```
//!
//! More: `cargo run -p petrel-apf --example head_on`.

pub mod neighbours;
mod params;
mod potential;

pub use neighbours::{NeighbourGrid, PairList};
pub use params::{ApfError, ApfParams, GiveWayTurn};
pub use petrel_encounter::{
    Encounter, HeldSituation, PairGeometry, Ring, Rings, Role, Sighting, Situation, VesselState,
    Zone, encounter, geometry, hold, judge, role_toward,
};
pub use potential::{ClassicApf, ImprovedApf, barrier, barrier_gradient, closing_potential};

use petrel_core::Vec2;
use petrel_core::obstacle::Obstacle;

/// The contribution of one neighbour to own vessel's avoidance, with its classification.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairReport {
    /// The encounter geometry.
    pub geometry: PairGeometry,
    /// Zone of the other vessel by relative bearing.
    pub zone: Zone,
    /// Distance ring.
    pub ring: Ring,
    /// Own role by zone: give-way (A, B, C) or stand-on (D).
    pub role: Role,
    /// The named COLREGs situation.
    pub situation: Situation,
    /// Danger index D ∈ [0, 1] (0 off a collision course).
    pub danger: f64,
    /// Emergency barrier term (m/s²).
    pub emergency: Vec2,
    /// Negotiation term (m/s²), zero for a stand-on vessel.
    pub negotiation: Vec2,
    /// Closing-speed term (m/s²).
    pub closing: Vec2,
    /// Whether the pair is at or inside the collision distance d_c.
    pub violation: bool,
}

impl PairReport {
    /// The pair's total acceleration (before the overall gain and cap).
    pub fn total(&self) -> Vec2 {
        self.emergency + self.negotiation + self.closing
    }

    /// A report for a pair that exerts no force.
    pub fn inactive(geometry: PairGeometry, zone: Zone, ring: Ring, situation: Situation) -> Self {
        Self {
            geometry,
            zone,
            ring,
            role: zone.role(),
            situation,
            danger: 0.0,
            emergency: Vec2::zeros(),
            negotiation: Vec2::zeros(),
            closing: Vec2::zeros(),
            violation: ring == Ring::Prohibited,
        }
    }
}

/// A collision-avoidance law: own vessel and its neighbours → an acceleration of own hand
/// point (m/s²). This is all every law has; a law built pair by pair, like the APFs here,
/// offers its per-pair diagnostics ([`PairReport`]) through its own API. `Sync`: the
/// controller's threads share one law.
pub trait CollisionAvoidance: Sync {
    /// Beyond this range (m) a neighbour exerts no force, so a neighbour search may drop it.
    fn detection_radius(&self) -> f64;

    /// The total avoidance acceleration of `own` (m/s²) from the neighbours within
    /// [`Self::detection_radius`]. Never NaN or infinite; no allocation.
    fn acceleration(&self, own: &VesselState, neighbours: &[VesselState]) -> Vec2;

    /// The total avoidance acceleration of `own` (m/s²) from the vessels `neighbours` and
    /// the static `obstacles`, the controller's entry. Never NaN or infinite; no
    /// allocation. Default: [`Self::acceleration`] from the neighbours, plus for each
    /// obstacle its acceleration from the obstacle as own sees it
    /// ([`VesselState::facing`]) within [`Self::detection_radius`]; a law that caps its
    /// total (as the APFs here do) sums the obstacles into the one capped total instead.
    fn acceleration_among(
        &self,
        own: &VesselState,
        neighbours: &[VesselState],
        obstacles: &[Obstacle],
    ) -> Vec2 {
        let r = self.detection_radius();
        obstacles
            .iter()
            .map(|o| own.facing(o))
            .filter(|seen| (seen.position - own.position).norm_squared() <= r * r)
            .fold(self.acceleration(own, neighbours), |a, seen| {
                a + self.acceleration(own, &[seen])
            })
    }
}

/// No avoidance at all (the ablation of the paper's Fig. 5).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct NoAvoidance;

impl NoAvoidance {
    /// A pair that exerts no force, with its geometry.
    pub fn pair(&self, own: &VesselState, other: &VesselState) -> PairReport {
        let g = PairGeometry::new(own, other, 0.0);
        PairReport::inactive(g, Zone::of(g.bearing), Ring::Safe, Situation::None)
    }
}

impl CollisionAvoidance for NoAvoidance {
    fn detection_radius(&self) -> f64 {
        0.0
    }

    fn acceleration(&self, _own: &VesselState, _neighbours: &[VesselState]) -> Vec2 {
        Vec2::zeros()
    }
}

impl CollisionAvoidance for () {
    fn detection_radius(&self) -> f64 {
        0.0
    }

    fn acceleration(&self, _own: &VesselState, _neighbours: &[VesselState]) -> Vec2 {
        Vec2::zeros()
    }
}
