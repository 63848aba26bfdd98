//! Encounter classification: zones by relative bearing, rings by range, and the named
//! COLREGs situation.
//!
//! Sector boundaries (relative bearing T_r of the other vessel, clockwise from own bow):
//!
//! | zone | T_r | own role |
//! |---|---|---|
//! | A | [355°, 360°) ∪ [0°, 5°) — ahead (head-on sector) | give way |
//! | B | [5°, 67.5°] — starboard bow | give way |
//! | C | (67.5°, 112.5°] — starboard beam | give way |
//! | D | (112.5°, 355°) — astern and port side | stand on |
//!
//! The paper gives A ∪ B = [355°, 360°) ∪ [0°, 67.5°) and C = (67.5°, 112.5°], leaving 67.5°
//! itself in no zone; Petrel puts it in B. The paper does not split A from B; Petrel takes
//! A as the ±5° head-on sector (Rule 14's "ahead or nearly ahead").

use crate::geometry::{PairGeometry, Sighting};
use petrel_core::Vec2;
use petrel_core::frames::{deg, relative_bearing, wrap_pi};

/// Lower edge of zone A (rad): 355°.
pub const ZONE_A_START: f64 = 355.0 * std::f64::consts::PI / 180.0;
/// Edge between zones A and B (rad): 5°.
pub const ZONE_B_START: f64 = 5.0 * std::f64::consts::PI / 180.0;
/// Edge between zones B and C (rad): 67.5° (in B).
pub const ZONE_B_END: f64 = 67.5 * std::f64::consts::PI / 180.0;
/// Edge between zones C and D (rad): 112.5° (in C). Also the stern-light sector edge of
/// Rule 13 (22.5° abaft the beam).
pub const ZONE_C_END: f64 = 112.5 * std::f64::consts::PI / 180.0;

/// Zone of the other vessel by relative bearing (Section 2.3, Fig. 2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub enum Zone {
    /// Ahead: [355°, 5°).
    A,
    /// Starboard bow: [5°, 67.5°].
    B,
    /// Starboard beam: (67.5°, 112.5°].
    C,
    /// Astern and port side: (112.5°, 355°).
    D,
}

impl Zone {
    /// The zone of relative bearing `t_r` (rad, clockwise from the bow, any range).
    pub fn of(t_r: f64) -> Self {
        let t = petrel_core::frames::wrap_two_pi(t_r);
        if !(ZONE_B_START..ZONE_A_START).contains(&t) {
            Self::A
        } else if t <= ZONE_B_END {
            Self::B
        } else if t <= ZONE_C_END {
            Self::C
        } else {
            Self::D
        }
    }

    /// Own role: give-way in A, B, C; stand-on in D.
    pub fn role(self) -> Role {
        if self == Self::D {
            Role::StandOn
        } else {
            Role::GiveWay
        }
    }
}

/// (cos, sin) of 355°, [`ZONE_A_START`].
const EDGE_355: (f64, f64) = (0.996_194_698_091_745_5, -0.087_155_742_747_658_17);
/// (cos, sin) of 112.5°, [`ZONE_C_END`].
const EDGE_112_5: (f64, f64) = (-0.382_683_432_365_089_8, 0.923_879_532_511_286_7);

/// Own role toward a vessel at line of sight `los` (from own position to it), for own bow
/// along `bow` (cos ψ, sin ψ): the role of [`Zone::of`] its relative bearing, without the
/// arctangent. Give-way bearings, [355°, 112.5°] clockwise, span less than 180°, so `los` is
/// among them iff it lies clockwise of the 355° edge and counter-clockwise of the 112.5° one:
/// two cross products.
#[inline]
pub fn role_toward(bow: Vec2, los: &Vec2) -> Role {
    // (ahead, to starboard) components of a direction at clockwise bearing t: (cos t, sin t).
    let ahead = los.dot(&bow);
    let starboard = los.x * bow.y - los.y * bow.x;
    // cross(edge, los) in the (ahead, starboard) plane, clockwise positive, for the edges'
    // (cos, sin): 355° and 112.5°.
    let past = |(c, s): (f64, f64)| c * starboard - s * ahead;
    if past(EDGE_355) >= 0.0 && past(EDGE_112_5) <= 0.0 {
        Role::GiveWay
    } else {
        Role::StandOn
    }
}

/// Own responsibility in an encounter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub enum Role {
    /// Must take action to keep out of the way (COLREGs Rules 14–16).
    GiveWay,
    /// Keeps course and speed (Rule 17); the emergency barrier still acts.
    StandOn,
}

/// Distance ring of the other vessel (Fig. 2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub enum Ring {
    /// d ≤ d_c = 2 r₁: collided.
    Prohibited,
    /// d_c < d ≤ r₂: emergency avoidance, may momentarily break the rules.
    Emergency,
    /// r₂ < d ≤ r₃: negotiation avoidance following COLREGs.
    Negotiation,
    /// d > r₃: no force.
    Safe,
}

impl Ring {
    /// The ring of range `d` (m) for collision distance `d_c`, radii `r2` < `r3` (m).
    pub fn of(d: f64, d_c: f64, r2: f64, r3: f64) -> Self {
        if d <= d_c {
            Self::Prohibited
        } else if d <= r2 {
            Self::Emergency
        } else if d <= r3 {
            Self::Negotiation
        } else {
            Self::Safe
        }
    }
}

/// The named COLREGs situation, from own point of view.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub enum Situation {
    /// Not closing, or out of range: no risk of collision.
    None,
    /// Rule 14: reciprocal or nearly reciprocal courses; both alter to starboard.
    HeadOn,
    /// Rule 15: the other is on own starboard side; own keeps out of the way.
    CrossingGiveWay,
    /// Rules 15 and 17: the other is on own port side; own stands on.
    CrossingStandOn,
    /// Rule 13: own comes up from more than 22.5° abaft the other's beam; own keeps clear.
    Overtaking,
    /// Rules 13 and 17: the other is overtaking own; own stands on.
    BeingOvertaken,
}

impl Situation {
    /// The COLREGs rule numbers that govern the situation.
    pub fn rules(self) -> &'static str {
        match self {
            Self::None => "",
            Self::HeadOn => "14",
            Self::CrossingGiveWay => "15, 16",
            Self::CrossingStandOn => "15, 17",
            Self::Overtaking => "13, 16",
            Self::BeingOvertaken => "13, 17",
        }
    }
}

/// Tolerance on reciprocal headings for a head-on situation: 15°.
pub const HEAD_ON_TOLERANCE_DEG: f64 = 15.0;

/// Classifies the encounter from own point of view. `other_heading` is the other's ψ (rad).
/// Only pairs that are closing are at risk; then, in order: overtaking (the other sees own
/// more than 22.5° abaft its beam), being overtaken (own sees the other there), head-on
/// (other in zone A on a nearly reciprocal course), crossing by side.
pub fn classify(own_heading: f64, other_heading: f64, g: &PairGeometry) -> Situation {
    classify_by(own_heading, other_heading, g.closing_speed, &g.away, || {
        g.bearing
    })
}

/// [`classify`] from a [`Sighting`]: the same situation, with the bearing taken only when the
/// pair closes.
pub fn classify_sighting(own_heading: f64, other_heading: f64, s: &Sighting) -> Situation {
    classify_by(own_heading, other_heading, s.closing_speed, &s.away, || {
        s.bearing(own_heading)
    })
}

/// [`classify`] from the geometry's closing speed (m/s), unit vector away from the other and
/// own bearing of the other (rad).
fn classify_by(
    own_heading: f64,
    other_heading: f64,
    closing_speed: f64,
    away: &Vec2,
    bearing: impl FnOnce() -> f64,
) -> Situation {
    if closing_speed <= 0.0 {
        return Situation::None;
    }
    let astern = |t_r: f64| t_r > ZONE_C_END && t_r < std::f64::consts::TAU - ZONE_C_END;
    // Bearing of own as seen from the other's bow: the line of sight reversed.
    let own_from_other = relative_bearing(other_heading, away);
    if astern(own_from_other) {
        return Situation::Overtaking;
    }
    let bearing = bearing();
    if astern(bearing) {
        return Situation::BeingOvertaken;
    }
    let reciprocal = wrap_pi(other_heading - own_heading - std::f64::consts::PI).abs();
    if Zone::of(bearing) == Zone::A && reciprocal <= deg(HEAD_ON_TOLERANCE_DEG) {
        return Situation::HeadOn;
    }
    if bearing < std::f64::consts::PI {
        Situation::CrossingGiveWay
    } else {
        Situation::CrossingStandOn
    }
}
