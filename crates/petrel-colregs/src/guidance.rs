//! COLREGs guidance: the course a vessel steers so that it keeps out of the way early and
//! substantially (Rules 8, 13–17), ahead of the avoidance law and the safety filter, which act
//! only seconds before a CPA.
//!
//! The test is that of velocity-obstacle planners with COLREGs constraints (Kuwata, Wolf,
//! Zarzhitsky and Huntsberger, "Safe maritime autonomous navigation with COLREGS, using
//! velocity obstacles", IEEE J. Oceanic Engineering, 2014): a velocity is in *conflict* with
//! another vessel holding its velocity when the two would pass closer than `safe_cpa` within
//! `horizon_s`. Each control step, [`Guidance::steer`] asks it of the velocity the vessel's
//! route asks for, from where the vessel is now:
//!
//! * no conflict: follow the route, bringing any detour back at most at `return_speed`
//!   (and only along a velocity that is itself free of conflict);
//! * a conflict in which own vessel gives way (head-on, crossing with the other to starboard,
//!   overtaking), or stands on with the other not acting — the CPA `stand_on_tcpa_s` away and
//!   closer than `stand_on_cpa` (Rule 17(a)(ii)): turn the route velocity by the smallest angle from `min_turn_deg` to
//!   `max_turn_deg`, in steps of `turn_step_deg`, that is free of conflict with every vessel
//!   in range. Only starboard turns in a head-on or crossing (Rules 14, 15, 17(c)); either
//!   side when overtaking or overtaken. A turn that stays free of conflict is kept (Rule 8(b):
//!   no succession of small alterations); when none is, the one with the widest passing.
//!   The alteration is held until every vessel it was made for is past and clear (Rule 8(d)):
//!   out of range, or opening.
//!
//! The situation is classified with the route's course as own heading, so it does not change
//! as own vessel turns away. Defaults and units: `docs/colregs.md`.

use petrel_core::Vec2;
use petrel_core::param::{self, ParamError};
use petrel_encounter::encounter::classify;
use petrel_encounter::{PairGeometry, Situation, VesselState};

/// The guidance's ranges and thresholds.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
pub struct GuidanceParams {
    /// Vessels within this range are considered (m). Default 20.0 (the assessment's range).
    pub range: f64,
    /// A conflict whose CPA is at most this far ahead is acted on (s). Default 20.0: twice the
    /// assessment's `late_tcpa_s`, so a give-way vessel acts before it would be late.
    pub horizon_s: f64,
    /// The passing distance to keep (m, hand points). Default 3.0: r₃ plus 1 m.
    pub safe_cpa: f64,
    /// The smallest course alteration (degrees). Default 35: readily apparent (30°) with
    /// margin for the tracking lag.
    pub min_turn_deg: f64,
    /// The largest course alteration (degrees). Default 90.
    pub max_turn_deg: f64,
    /// The step between tried alterations (degrees). Default 5.
    pub turn_step_deg: f64,
    /// A stand-on vessel acts when the give-way vessel has left a conflict this close (s)…
    /// Default 8: below the assessment's `late_tcpa_s`, when the give-way vessel is late.
    pub stand_on_tcpa_s: f64,
    /// …and passing closer than this (m). Default 2.0 (r₃): a give-way vessel that passes
    /// between it and `safe_cpa` is keeping out of the way, if narrowly.
    pub stand_on_cpa: f64,
    /// The largest speed at which a detour is brought back to the route (m/s). Default 0.3.
    pub return_speed: f64,
}

impl Default for GuidanceParams {
    fn default() -> Self {
        Self {
            range: 20.0,
            horizon_s: 20.0,
            safe_cpa: 3.0,
            min_turn_deg: 35.0,
            max_turn_deg: 90.0,
            turn_step_deg: 5.0,
            stand_on_tcpa_s: 8.0,
            stand_on_cpa: 2.0,
            return_speed: 0.3,
        }
    }
}

/// A guidance parameter out of its range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GuidanceError {
    /// A parameter outside its domain (not finite, not positive, or negative).
    #[error(transparent)]
    Param(#[from] ParamError),
    /// The alterations are not ordered 0 < min_turn_deg ≤ max_turn_deg ≤ 180.
    #[error("turns must satisfy min_turn_deg <= max_turn_deg <= 180, got {min} and {max}")]
    TurnsOutOfOrder {
        /// min_turn_deg.
        min: f64,
        /// max_turn_deg.
        max: f64,
    },
    /// The stand-on vessel would act on a passing the guidance already accepts as safe.
    #[error("stand_on_cpa must not exceed safe_cpa ({safe}), got {value}")]
    StandOnBeyondSafe {
        /// stand_on_cpa.
        value: f64,
        /// safe_cpa.
        safe: f64,
    },
    /// The stand-on vessel would act after the horizon.
    #[error("stand_on_tcpa_s must not exceed horizon_s ({horizon}), got {value}")]
    StandOnBeyondHorizon {
        /// stand_on_tcpa_s.
        value: f64,
        /// horizon_s.
        horizon: f64,
    },
}

impl GuidanceError {
    /// The parameter at fault.
    pub fn field(&self) -> &'static str {
        match self {
            Self::Param(e) => e.field(),
            Self::TurnsOutOfOrder { .. } => "max_turn_deg",
            Self::StandOnBeyondHorizon { .. } => "stand_on_tcpa_s",
            Self::StandOnBeyondSafe { .. } => "stand_on_cpa",
        }
    }
}

impl GuidanceParams {
    /// Checks every parameter.
    ///
    /// # Errors
    /// The first one out of range, by name.
    pub fn validate(&self) -> Result<(), GuidanceError> {
        param::positive(&[
            ("range", self.range),
            ("horizon_s", self.horizon_s),
            ("safe_cpa", self.safe_cpa),
            ("min_turn_deg", self.min_turn_deg),
            ("max_turn_deg", self.max_turn_deg),
            ("turn_step_deg", self.turn_step_deg),
            ("stand_on_tcpa_s", self.stand_on_tcpa_s),
            ("stand_on_cpa", self.stand_on_cpa),
            ("return_speed", self.return_speed),
        ])?;
        if !(self.min_turn_deg <= self.max_turn_deg && self.max_turn_deg <= 180.0) {
            return Err(GuidanceError::TurnsOutOfOrder {
                min: self.min_turn_deg,
                max: self.max_turn_deg,
            });
        }
        if self.stand_on_cpa > self.safe_cpa {
            return Err(GuidanceError::StandOnBeyondSafe {
                value: self.stand_on_cpa,
                safe: self.safe_cpa,
            });
        }
        if self.stand_on_tcpa_s > self.horizon_s {
            return Err(GuidanceError::StandOnBeyondHorizon {
                value: self.stand_on_tcpa_s,
                horizon: self.horizon_s,
            });
        }
        Ok(())
    }
}

/// A detour brought back to the route in this time constant at most (s): fast enough to
/// rejoin, slow enough to be smooth.
const RETURN_TIME_S: f64 = 2.0;

/// Below this route speed there is no course to alter (m/s).
const STILL: f64 = 1e-3;

/// At most this many vessels are kept as the reasons for one alteration; a crowd beyond it
/// still shapes the choice of turn, and is found again every step while in conflict.
pub const MAX_THREATS: usize = 8;

/// One vessel's guidance state: the alteration it is holding, the vessels it is holding it
/// for, and how far its reference has left the route.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Course {
    /// The alteration held (rad, positive to starboard).
    pub turn: Option<f64>,
    /// The reference's offset from the route (m).
    pub detour: Vec2,
    /// Its rate (m/s): the steered velocity minus the route's.
    pub rate: Vec2,
    /// Whether the alteration must stay to starboard (a head-on or crossing is among them).
    starboard_only: bool,
    /// The vessels (caller's ids) the alteration is held for, until each is past and clear.
    threats: [usize; MAX_THREATS],
    threat_count: usize,
}

impl Course {
    /// The vessels the alteration is held for.
    pub fn threats(&self) -> &[usize] {
        &self.threats[..self.threat_count]
    }

    fn add_threat(&mut self, id: usize) {
        if !self.threats().contains(&id) && self.threat_count < MAX_THREATS {
            self.threats[self.threat_count] = id;
            self.threat_count += 1;
        }
    }

    /// Keeps the threats for which `keep(id)` holds.
    fn retain_threats(&mut self, keep: impl Fn(usize) -> bool) {
        let mut kept = 0;
        for k in 0..self.threat_count {
            if keep(self.threats[k]) {
                self.threats[kept] = self.threats[k];
                kept += 1;
            }
        }
        self.threat_count = kept;
    }
}

/// COLREGs guidance (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Guidance {
    params: GuidanceParams,
}

impl Guidance {
    /// Guidance with `params`.
    ///
    /// # Errors
    /// A parameter out of range.
    pub fn new(params: GuidanceParams) -> Result<Self, GuidanceError> {
        params.validate()?;
        Ok(Self { params })
    }

    /// The parameters.
    pub fn params(&self) -> &GuidanceParams {
        &self.params
    }

    /// The time (s) and distance (m) of the CPA with `other`, own vessel at `position` with
    /// velocity `velocity`, when it is a conflict: closer than `safe_cpa` within the horizon.
    fn conflict(
        &self,
        position: &Vec2,
        velocity: &Vec2,
        other: &VesselState,
    ) -> Option<(f64, f64)> {
        let p = &self.params;
        let los = other.position - position;
        let range = los.norm();
        if range > p.range {
            return None;
        }
        let w = other.velocity - velocity;
        let ww = w.norm_squared();
        // Vessels holding station on each other never meet, however close.
        if ww < STILL * STILL {
            return None;
        }
        let tcpa = -los.dot(&w) / ww;
        if tcpa <= 0.0 || tcpa > p.horizon_s {
            return (range < p.safe_cpa && tcpa > 0.0).then_some((tcpa, range));
        }
        let dcpa = (los + w * tcpa).norm();
        (dcpa < p.safe_cpa).then_some((tcpa, dcpa))
    }

    /// The narrowest passing (m) of `velocity` from `position` over the vessels in range
    /// within the horizon (+∞ when it meets none).
    fn narrowest(&self, position: &Vec2, velocity: &Vec2, others: &[(usize, VesselState)]) -> f64 {
        let p = &self.params;
        others
            .iter()
            .filter_map(|(_, o)| {
                let los = o.position - position;
                if los.norm() > p.range {
                    return None;
                }
                let w = o.velocity - velocity;
                let ww = w.norm_squared();
                let tcpa = if ww > 0.0 { -los.dot(&w) / ww } else { 0.0 };
                Some((los + w * tcpa.clamp(0.0, p.horizon_s)).norm())
            })
            .fold(f64::INFINITY, f64::min)
    }

    fn free(&self, position: &Vec2, velocity: &Vec2, others: &[(usize, VesselState)]) -> bool {
        others
            .iter()
            .all(|(_, o)| self.conflict(position, velocity, o).is_none())
    }

    /// Adds to `course` the vessels whose conflicts with `route` (own vessel with its route
    /// velocity) ask own vessel to act, noting when one asks for a starboard turn.
    fn find_threats(
        &self,
        course: &mut Course,
        route: &VesselState,
        others: &[(usize, VesselState)],
    ) {
        for (id, o) in others {
            let Some((tcpa, dcpa)) = self.conflict(&route.position, &route.velocity, o) else {
                continue;
            };
            let give_way_late =
                tcpa <= self.params.stand_on_tcpa_s && dcpa < self.params.stand_on_cpa;
            let g = PairGeometry::new(route, o, self.params.safe_cpa);
            let starboard_only = match classify(route.heading, o.heading, &g) {
                Situation::HeadOn | Situation::CrossingGiveWay => true,
                Situation::Overtaking => false,
                // Rule 17(a)(ii), and 17(c) for a vessel crossing from port.
                Situation::CrossingStandOn if give_way_late => true,
                Situation::BeingOvertaken if give_way_late => false,
                _ => continue,
            };
            course.add_threat(*id);
            course.starboard_only |= starboard_only;
        }
    }

    /// One control step of `dt` (s): updates `course` for own vessel at its measured state
    /// `own` (hand point), whose route asks for `route_velocity` (m/s), among `others` (any
    /// vessels, each with an id of the caller's; those beyond `range` are ignored). Returns
    /// the velocity to steer: the route velocity plus `course.rate`. Does not allocate.
    ///
    /// An alteration is held (Rule 8(d)) until every vessel it was made for is past and
    /// clear: out of range, or opening from own vessel as it moves now.
    pub fn steer(
        &self,
        course: &mut Course,
        own: &VesselState,
        route_velocity: Vec2,
        others: &[(usize, VesselState)],
        dt: f64,
    ) -> Vec2 {
        let p = &self.params;
        let closing = |id: usize| {
            others.iter().any(|(j, o)| {
                let los = o.position - own.position;
                *j == id && los.norm() <= p.range && los.dot(&(o.velocity - own.velocity)) < 0.0
            })
        };
        course.retain_threats(closing);
        if course.threat_count == 0 {
            course.starboard_only = false;
        }
        if route_velocity.norm() >= STILL {
            let route = VesselState::new(
                own.position,
                route_velocity,
                route_velocity.y.atan2(route_velocity.x),
            );
            self.find_threats(course, &route, others);
        }
        let velocity = if course.threat_count == 0 {
            course.turn = None;
            let back = -course.detour
                * (p.return_speed / course.detour.norm().max(f64::MIN_POSITIVE))
                    .min(1.0 / RETURN_TIME_S);
            if self.free(&own.position, &(route_velocity + back), others) {
                route_velocity + back
            } else {
                route_velocity
            }
        } else {
            let starboard_only = course.starboard_only;
            let turned = |turn: f64| rotate(route_velocity, -turn);
            let held = course
                .turn
                .filter(|&turn| !starboard_only || turn > 0.0)
                .filter(|&turn| self.free(&own.position, &turned(turn), others));
            let turn = held.unwrap_or_else(|| self.choose(own, &turned, starboard_only, others));
            course.turn = Some(turn);
            turned(turn)
        };
        course.rate = velocity - route_velocity;
        course.detour += course.rate * dt;
        velocity
    }

    /// The smallest alteration free of conflict, starboard first; when none is, the one with
    /// the widest passing.
    fn choose(
        &self,
        own: &VesselState,
        turned: &impl Fn(f64) -> Vec2,
        starboard_only: bool,
        others: &[(usize, VesselState)],
    ) -> f64 {
        let p = &self.params;
        let (min, max, step) = (
            p.min_turn_deg.to_radians(),
            p.max_turn_deg.to_radians(),
            p.turn_step_deg.to_radians(),
        );
        let sides: &[f64] = if starboard_only { &[1.0] } else { &[1.0, -1.0] };
        let mut widest = (f64::NEG_INFINITY, max);
        let mut k = 0.0;
        loop {
            let magnitude = (min + k * step).min(max);
            for &side in sides {
                let turn = side * magnitude;
                let velocity = turned(turn);
                if self.free(&own.position, &velocity, others) {
                    return turn;
                }
                let passing = self.narrowest(&own.position, &velocity, others);
                if passing > widest.0 {
                    widest = (passing, turn);
                }
            }
            if magnitude >= max {
                return widest.1;
            }
            k += 1.0;
        }
    }
}

/// `v` rotated by `angle` (rad, counter-clockwise).
fn rotate(v: Vec2, angle: f64) -> Vec2 {
    let (s, c) = angle.sin_cos();
    Vec2::new(c * v.x - s * v.y, s * v.x + c * v.y)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn east(x: f64, y: f64, speed: f64) -> VesselState {
        VesselState::new(Vec2::new(x, y), Vec2::new(speed, 0.0), 0.0)
    }

    fn heading(x: f64, y: f64, speed: f64, deg: f64) -> VesselState {
        let psi = deg.to_radians();
        VesselState::new(
            Vec2::new(x, y),
            Vec2::new(psi.cos(), psi.sin()) * speed,
            psi,
        )
    }

    fn guidance() -> Guidance {
        Guidance::new(GuidanceParams::default()).unwrap()
    }

    /// The angle of the steered velocity from the route's, positive to starboard (degrees).
    fn alteration(v: Vec2) -> f64 {
        -v.y.atan2(v.x).to_degrees()
    }

    #[test]
    fn a_give_way_vessel_turns_to_starboard_at_least_the_smallest_alteration() {
        let g = guidance();
        let own = east(0.0, 0.0, 1.0);
        // Crossing from starboard: a ship 12 m east, 12 m south, heading north at 1 m/s.
        let ship = heading(12.0, -12.0, 1.0, 90.0);
        let mut course = Course::default();
        let v = g.steer(&mut course, &own, own.velocity, &[(1, ship)], 0.1);
        let turn = alteration(v);
        assert!((35.0..=90.0).contains(&turn), "{turn}");
        assert_relative_eq!(v.norm(), 1.0, epsilon = 1e-12);
        assert!(g.free(&own.position, &v, &[(1, ship)]));
        assert_relative_eq!(course.detour, course.rate * 0.1, epsilon = 1e-15);
    }

    #[test]
    fn head_on_turns_to_starboard_and_overtaking_may_take_either_side() {
        let g = guidance();
        let own = east(0.0, 0.0, 1.0);
        let ship = heading(18.0, 0.3, 0.5, 180.0);
        let v = g.steer(
            &mut Course::default(),
            &own,
            own.velocity,
            &[(1, ship)],
            0.1,
        );
        assert!(alteration(v) >= 35.0);
        // Overtaking a slow ship with a consort close on the starboard quarter, holding
        // station: every starboard turn runs into the consort, so own vessel passes to port.
        let slow = east(10.0, -0.5, 0.4);
        let blocker = east(2.0, -2.0, 1.0);
        let v = g.steer(
            &mut Course::default(),
            &own,
            own.velocity,
            &[(1, slow), (2, blocker)],
            0.1,
        );
        assert!(g.free(&own.position, &v, &[(1, slow), (2, blocker)]));
        assert!(alteration(v) <= -35.0, "{}", alteration(v));
    }

    #[test]
    fn a_stand_on_vessel_holds_until_the_give_way_vessel_is_late() {
        let g = guidance();
        let own = east(0.0, 0.0, 1.0);
        // Crossing from port, heading south: the CPA 12 s away, then 6 s away.
        let far = heading(12.0, 12.0, 1.0, -90.0);
        let v = g.steer(&mut Course::default(), &own, own.velocity, &[(1, far)], 0.1);
        assert_eq!(v, own.velocity);
        let near = heading(6.0, 6.0, 1.0, -90.0);
        let v = g.steer(
            &mut Course::default(),
            &own,
            own.velocity,
            &[(1, near)],
            0.1,
        );
        assert!(
            alteration(v) >= 35.0,
            "Rule 17(c): not to port, got {}",
            alteration(v)
        );
    }

    #[test]
    fn a_held_turn_is_kept_then_the_detour_returns_at_the_return_speed() {
        let g = guidance();
        let own = east(0.0, 0.0, 1.0);
        let ship = heading(12.0, -12.0, 1.0, 90.0);
        let mut course = Course::default();
        let first = g.steer(&mut course, &own, own.velocity, &[(1, ship)], 0.1);
        let held = course.turn;
        g.steer(&mut course, &own, own.velocity, &[(1, ship)], 0.1);
        assert_eq!(course.turn, held);
        // The ship gone: back towards the route, no faster than the return speed.
        course.detour = Vec2::new(0.0, -5.0);
        let v = g.steer(&mut course, &own, own.velocity, &[], 0.1);
        assert_eq!(course.turn, None);
        assert_relative_eq!(course.rate, Vec2::new(0.0, 0.3), epsilon = 1e-12);
        assert_relative_eq!(v, Vec2::new(1.0, 0.3), epsilon = 1e-12);
        assert!(first != v);
        // Near the route the return slows with the time constant.
        course.detour = Vec2::new(0.0, -0.2);
        g.steer(&mut course, &own, own.velocity, &[], 0.1);
        assert_relative_eq!(course.rate, Vec2::new(0.0, 0.1), epsilon = 1e-12);
    }

    #[test]
    fn vessels_in_formation_or_out_of_range_ask_nothing() {
        let g = guidance();
        let own = east(0.0, 0.0, 1.0);
        let beside = east(0.0, 1.0, 1.0);
        let far = heading(30.0, 0.0, 1.0, 180.0);
        let v = g.steer(
            &mut Course::default(),
            &own,
            own.velocity,
            &[(1, beside), (2, far)],
            0.1,
        );
        assert_eq!(v, own.velocity);
        // Still: nothing to alter.
        let v = g.steer(
            &mut Course::default(),
            &own,
            Vec2::zeros(),
            &[(1, far)],
            0.1,
        );
        assert_eq!(v, Vec2::zeros());
    }

    #[test]
    fn validation_names_the_field() {
        let bad = GuidanceParams {
            safe_cpa: -1.0,
            ..GuidanceParams::default()
        };
        assert_eq!(bad.validate().unwrap_err().field(), "safe_cpa");
        let bad = GuidanceParams {
            min_turn_deg: 100.0,
            ..GuidanceParams::default()
        };
        assert_eq!(bad.validate().unwrap_err().field(), "max_turn_deg");
        let bad = GuidanceParams {
            stand_on_tcpa_s: 30.0,
            ..GuidanceParams::default()
        };
        assert_eq!(bad.validate().unwrap_err().field(), "stand_on_tcpa_s");
    }
}
