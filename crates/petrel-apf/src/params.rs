//! Parameters of the potential fields, validated.

use petrel_core::param::{self, ParamError};
use petrel_encounter::Rings;

/// Parameters of [`crate::ImprovedApf`] (and, where they apply, [`crate::ClassicApf`]).
/// `Default` gives the paper's Section 4 values completed as recorded in `docs/paper-deviations.md`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
pub struct ApfParams {
    /// r₁ = r_in (m): the prohibited radius of each vessel; two vessels collide at
    /// d ≤ d_c = 2 r₁. Default 0.5.
    pub r1: f64,
    /// r₂ (m): outer edge of the emergency ring, and the collision-cone radius. Not given in
    /// the paper; default 1.5.
    pub r2: f64,
    /// r₃ = r_out (m): detection distance, outer edge of the negotiation ring. Default 2.0.
    pub r3: f64,
    /// ω_i of (17): overall gain on the avoidance acceleration. Default 1.
    pub omega: f64,
    /// ω̄ on the emergency barrier (15) (m³/s² scale). Default 0.3.
    pub emergency_gain: f64,
    /// ω̄ on the negotiation term (14) (folds R_j·η_d). Default 0.3.
    pub negotiation_gain: f64,
    /// ω̄ on the closing-speed term of (15) (1/m scale). Default 0.3.
    pub closing_gain: f64,
    /// Rotation of a give-way vessel's negotiation force, counter-clockwise (rad), which keeps
    /// the other vessel on own port side: head-on this turns own to starboard (Rules 14–15).
    /// Default π/4 (45°). In files: `starboard_bias_deg`, in degrees.
    #[cfg_attr(
        feature = "serde",
        serde(rename = "starboard_bias_deg", with = "degrees")
    )]
    pub starboard_bias: f64,
    /// Which way a give-way vessel's negotiation force turns it. Default
    /// [`GiveWayTurn::Rotated`], the reading of `docs/paper-deviations.md`. In files:
    /// `give_way_turn = "rotated" | "starboard"`.
    pub give_way_turn: GiveWayTurn,
    /// Gap above d_c (m) at which the barrier saturates: a pair closer than d_c + `min_gap`
    /// gets the force of d_c + `min_gap`, so the response stays finite. Default 0.02.
    pub min_gap: f64,
    /// Cap on the magnitude of a vessel's total avoidance acceleration (m/s²). Default 50.
    pub max_accel: f64,
}

impl Default for ApfParams {
    fn default() -> Self {
        Self {
            r1: 0.5,
            r2: 1.5,
            r3: 2.0,
            omega: 1.0,
            emergency_gain: 0.3,
            negotiation_gain: 0.3,
            closing_gain: 0.3,
            starboard_bias: std::f64::consts::FRAC_PI_4,
            give_way_turn: GiveWayTurn::Rotated,
            min_gap: 0.02,
            max_accel: 50.0,
        }
    }
}

/// The direction of a give-way vessel's negotiation force (14).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "snake_case")
)]
pub enum GiveWayTurn {
    /// The repulsion rotated counter-clockwise by `starboard_bias` β. Head-on (other dead
    /// ahead) it points to own starboard quarter, a turn to starboard; but with the other on
    /// the starboard bow at bearing T it points at bearing T + 180° − β: straight astern at
    /// T = β and to port beyond, so in a crossing from starboard the give-way vessel's first
    /// move is to port, against Rules 15 and 16.
    #[default]
    Rotated,
    /// As `Rotated`, but never further to port than bearing 180° − β (the starboard
    /// quarter): whatever the bearing of the other, the give-way vessel slows and turns to
    /// starboard, passing astern of a vessel crossing from starboard (Rules 15, 16).
    /// Head-on, and for bearings just to port of the bow, the same as `Rotated`.
    Starboard,
}

/// Invalid potential-field parameters.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ApfError {
    /// A parameter outside its domain (not finite, not positive, or negative).
    #[error(transparent)]
    Param(#[from] ParamError),
    /// The radii are out of order.
    #[error("radii must satisfy 2*r1 < r2 < r3, got 2*r1 = {d_c}, r2 = {r2}, r3 = {r3}")]
    RadiiOrder {
        /// 2 r₁ (m).
        d_c: f64,
        /// r₂ (m).
        r2: f64,
        /// r₃ (m).
        r3: f64,
    },
    /// The saturation gap does not fit inside the emergency ring.
    #[error("min_gap must be below r2 - 2*r1 = {width}, got {value}")]
    GapTooLarge {
        /// The gap (m).
        value: f64,
        /// Width of the emergency ring (m).
        width: f64,
    },
}

impl ApfError {
    /// The name of the parameter at fault (r2 for radii out of order).
    pub fn field(&self) -> &'static str {
        match self {
            Self::Param(e) => e.field(),
            Self::RadiiOrder { .. } => "r2",
            Self::GapTooLarge { .. } => "min_gap",
        }
    }
}

impl ApfParams {
    /// The collision distance d_c = 2 r₁ (m).
    pub fn collision_distance(&self) -> f64 {
        2.0 * self.r1
    }

    /// The rings these radii draw: d_c, r₂ and r₃.
    pub fn rings(&self) -> Rings {
        Rings {
            collision: self.collision_distance(),
            r2: self.r2,
            r3: self.r3,
        }
    }

    /// Checks every field: all finite; r₁, min_gap, max_accel positive; gains non-negative;
    /// 2 r₁ < r₂ < r₃; min_gap < r₂ − 2 r₁.
    ///
    /// # Errors
    /// The first violated rule, naming the field and its value.
    pub fn validate(&self) -> Result<(), ApfError> {
        let all = [
            ("r1", self.r1),
            ("r2", self.r2),
            ("r3", self.r3),
            ("omega", self.omega),
            ("emergency_gain", self.emergency_gain),
            ("negotiation_gain", self.negotiation_gain),
            ("closing_gain", self.closing_gain),
            ("starboard_bias", self.starboard_bias),
            ("min_gap", self.min_gap),
            ("max_accel", self.max_accel),
        ];
        param::finite(&all)?;
        param::positive(&[
            ("r1", self.r1),
            ("min_gap", self.min_gap),
            ("max_accel", self.max_accel),
        ])?;
        param::non_negative(&[
            ("omega", self.omega),
            ("emergency_gain", self.emergency_gain),
            ("negotiation_gain", self.negotiation_gain),
            ("closing_gain", self.closing_gain),
        ])?;
        let d_c = self.collision_distance();
        if !(d_c < self.r2 && self.r2 < self.r3) {
            return Err(ApfError::RadiiOrder {
                d_c,
                r2: self.r2,
                r3: self.r3,
            });
        }
        if self.min_gap >= self.r2 - d_c {
            return Err(ApfError::GapTooLarge {
                value: self.min_gap,
                width: self.r2 - d_c,
            });
        }
        Ok(())
    }
}

/// Serialises an angle held in radians as degrees (the file boundary).
#[cfg(feature = "serde")]
mod degrees {
    use serde::{Deserialize, Deserializer, Serializer};

    #[allow(clippy::trivially_copy_pass_by_ref)] // the signature serde's `with` expects
    pub fn serialize<S: Serializer>(rad: &f64, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_f64(rad.to_degrees())
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        f64::deserialize(d).map(f64::to_radians)
    }
}
