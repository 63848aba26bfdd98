//! A COLREGs assessment of vessel encounters, judged from the trajectories alone.
//!
//! [`EncounterJudge`] follows one ordered pair (own vessel, other vessel) sample by sample.
//! An encounter begins when the pair, closing, comes within [`AssessParams::range`]; its
//! situation is classified then, from own vessel's point of view, by the bearings and
//! aspects of `petrel_encounter::encounter::classify` (head-on, Rule 14; crossing give-way or
//! stand-on, 15–17; overtaking or being overtaken, 13). It ends when the pair is out of range
//! again, or when the record ends ([`EncounterJudge::finish`]). The [`Assessment`] holds the
//! CPA, own vessel's first manoeuvre (when, which way, how much), a [`Verdict`] with its
//! reasons, and a safety score from the CPA after Woerner et al., "Quantifying protocol
//! evaluation for autonomous collision avoidance" (Autonomous Robots, 2019). Manoeuvres count
//! from when the risk of collision arises (Rule 7: the predicted CPA below `minimum_cpa`).
//!
//! [`Guidance`] (module [`guidance`]) is the other side: the course a vessel steers so that it
//! gives way early and substantially. Definitions and defaults: `docs/colregs.md`.
//!
//! ```
//! use petrel_encounter::VesselState;
//! use petrel_colregs::{Course, Guidance, GuidanceParams};
//! use petrel_core::Vec2;
//! // Own vessel heads north; another comes from starboard on a collision course.
//! let own = VesselState::new(Vec2::new(0.0, -10.0), Vec2::new(0.0, 1.0), std::f64::consts::FRAC_PI_2);
//! let other = VesselState::new(Vec2::new(10.0, 0.0), Vec2::new(-1.0, 0.0), std::f64::consts::PI);
//! let guidance = Guidance::new(GuidanceParams::default()).unwrap();
//! let mut course = Course::default();
//! let steered = guidance.steer(&mut course, &own, Vec2::new(0.0, 1.0), &[(1, other)], 0.05);
//! assert!(steered.x > 0.0); // it gives way to starboard (east, when heading north)
//! ```
//!
//! More: `cargo run -p petrel-colregs --example crossing`.

pub mod guidance;

pub use guidance::{Course, Guidance, GuidanceError, GuidanceParams};

use petrel_core::frames::wrap_pi;
use petrel_core::param::{self, ParamError};
use petrel_encounter::encounter::classify;
use petrel_encounter::{PairGeometry, Situation, VesselState};

/// Ranges and thresholds of the assessment. Defaults: `docs/colregs.md`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
pub struct AssessParams {
    /// A closing pair within this range is in an encounter (m). Default 20.0.
    pub range: f64,
    /// CPA at or above which an encounter is safe, full marks (m). Default 2.0 (r₃).
    pub minimum_cpa: f64,
    /// CPA below which it is a near miss (m). Default 1.5 (r₂).
    pub near_miss: f64,
    /// CPA at or below which it is a collision (m). Default 1.0 (2r₁).
    pub collision: f64,
    /// A course change of at least this much is a manoeuvre (degrees). Default 5.
    pub manoeuvre_course_deg: f64,
    /// A speed change of at least this fraction of the speed at onset is a manoeuvre.
    /// Default 0.2.
    pub manoeuvre_speed: f64,
    /// A manoeuvre is readily apparent (Rule 8) with a course change of at least this much
    /// (degrees). Default 30.
    pub apparent_course_deg: f64,
    /// …or a speed change of at least this fraction of the speed at onset. Default 0.5.
    pub apparent_speed: f64,
    /// Action is late (Rule 16) when it starts with less than this time to the CPA (s).
    /// Default 10.
    pub late_tcpa_s: f64,
    /// The stand-on vessel may manoeuvre only within this range (m), the emergency ring
    /// (Rule 17(b)). Default 1.5 (r₂).
    pub stand_on_range: f64,
    /// A risk that arises with less than `late_tcpa_s` to go asks the give-way vessel to act
    /// within this time (s). Default 2.
    pub reaction_s: f64,
}

impl Default for AssessParams {
    fn default() -> Self {
        Self {
            range: 20.0,
            minimum_cpa: 2.0,
            near_miss: 1.5,
            collision: 1.0,
            manoeuvre_course_deg: 5.0,
            manoeuvre_speed: 0.2,
            apparent_course_deg: 30.0,
            apparent_speed: 0.5,
            late_tcpa_s: 10.0,
            stand_on_range: 1.5,
            reaction_s: 2.0,
        }
    }
}

/// A parameter out of its range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AssessError {
    /// A parameter outside its domain (not finite, not positive, or negative).
    #[error(transparent)]
    Param(#[from] ParamError),
    /// The CPA ranges are not ordered collision < near_miss < minimum_cpa < range.
    #[error(
        "ranges must satisfy collision < near_miss < minimum_cpa < range, got {collision}, {near_miss}, {minimum_cpa}, {range}"
    )]
    RangesOutOfOrder {
        /// collision (m).
        collision: f64,
        /// near_miss (m).
        near_miss: f64,
        /// minimum_cpa (m).
        minimum_cpa: f64,
        /// range (m).
        range: f64,
    },
}

impl AssessError {
    /// The parameter at fault.
    pub fn field(&self) -> &'static str {
        match self {
            Self::Param(e) => e.field(),
            Self::RangesOutOfOrder { .. } => "near_miss",
        }
    }
}

impl AssessParams {
    /// Checks every parameter.
    ///
    /// # Errors
    /// The first one out of range, by name.
    pub fn validate(&self) -> Result<(), AssessError> {
        param::positive(&[
            ("range", self.range),
            ("minimum_cpa", self.minimum_cpa),
            ("near_miss", self.near_miss),
            ("collision", self.collision),
            ("manoeuvre_course_deg", self.manoeuvre_course_deg),
            ("manoeuvre_speed", self.manoeuvre_speed),
            ("apparent_course_deg", self.apparent_course_deg),
            ("apparent_speed", self.apparent_speed),
            ("late_tcpa_s", self.late_tcpa_s),
            ("stand_on_range", self.stand_on_range),
            ("reaction_s", self.reaction_s),
        ])?;
        if !(self.collision < self.near_miss
            && self.near_miss < self.minimum_cpa
            && self.minimum_cpa < self.range)
        {
            return Err(AssessError::RangesOutOfOrder {
                collision: self.collision,
                near_miss: self.near_miss,
                minimum_cpa: self.minimum_cpa,
                range: self.range,
            });
        }
        Ok(())
    }

    /// The safety score of a CPA `cpa` (m), in [0, 1]: 1 at or above `minimum_cpa`, falling
    /// linearly to 0.5 at `near_miss` and on to 0 at `collision`, 0 below.
    pub fn safety_score(&self, cpa: f64) -> f64 {
        if cpa >= self.minimum_cpa {
            1.0
        } else if cpa >= self.near_miss {
            0.5 + 0.5 * (cpa - self.near_miss) / (self.minimum_cpa - self.near_miss)
        } else if cpa > self.collision {
            0.5 * (cpa - self.collision) / (self.near_miss - self.collision)
        } else {
            0.0
        }
    }
}

/// Which way a manoeuvre went first.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub enum Direction {
    /// A turn to starboard (clockwise).
    Starboard,
    /// A turn to port.
    Port,
    /// Slowing down, course kept.
    SlowDown,
    /// Speeding up, course kept.
    SpeedUp,
}

impl Direction {
    /// The name in `encounters.csv`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Starboard => "starboard",
            Self::Port => "port",
            Self::SlowDown => "slow_down",
            Self::SpeedUp => "speed_up",
        }
    }
}

/// Own vessel's first manoeuvre in an encounter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Manoeuvre {
    /// When the course or speed first changed beyond the manoeuvre thresholds (s).
    pub t: f64,
    /// Which way.
    pub direction: Direction,
    /// The range then (m).
    pub range: f64,
    /// The predicted time to the CPA then (s).
    pub tcpa: f64,
    /// The largest course change from the course at onset, to the CPA (degrees; positive to
    /// starboard).
    pub course_change_deg: f64,
    /// The largest speed change from the speed at onset, to the CPA, as a fraction of it
    /// (negative when slower).
    pub speed_change: f64,
    /// Whether it is readily apparent (Rule 8(b)).
    pub apparent: bool,
    /// Whether the other vessel had manoeuvred before it (by the same thresholds).
    pub other_acted: bool,
    /// When the risk of collision arose (s), and the TCPA then (s).
    pub risk_t: f64,
    /// The TCPA when the risk arose (s).
    pub risk_tcpa: f64,
}

/// Own vessel's duty in the situation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Duty {
    /// Keep out of the way (Rules 13–16), or alter to starboard (Rule 14).
    GiveWay,
    /// Keep course and speed (Rule 17).
    StandOn,
}

/// The judgement of own vessel's conduct in one encounter.
#[derive(Debug, Clone, PartialEq)]
pub struct Verdict {
    /// The rules judged ("14", "15, 16", …).
    pub rules: &'static str,
    /// Whether own vessel did what they ask.
    pub compliant: bool,
    /// Why not (empty when compliant), e.g. "give-way turned to port".
    pub reasons: Vec<String>,
}

/// One encounter, assessed.
#[derive(Debug, Clone, PartialEq)]
pub struct Assessment {
    /// When it began (s).
    pub onset_t: f64,
    /// The range then (m).
    pub onset_range: f64,
    /// The situation then, from own vessel's point of view.
    pub situation: Situation,
    /// The closest range (m)…
    pub cpa: f64,
    /// …and when (s).
    pub cpa_t: f64,
    /// The smallest clearance between the two vessels' footprints during the encounter (m;
    /// ≤ 0 when they touched), when the samples gave it.
    pub min_clearance: Option<f64>,
    /// Own vessel's first manoeuvre before the CPA, if any.
    pub manoeuvre: Option<Manoeuvre>,
    /// The judgement.
    pub verdict: Verdict,
    /// The safety score of the CPA, in [0, 1] ([`AssessParams::safety_score`]).
    pub score: f64,
}

impl Assessment {
    /// Own vessel's duty, or `None` for a situation with no risk of collision.
    pub fn duty(&self) -> Option<Duty> {
        duty(self.situation)
    }

    /// Whether the CPA came below the near-miss range but not to a collision.
    pub fn near_miss(&self, p: &AssessParams) -> bool {
        self.cpa < p.near_miss && self.cpa > p.collision
    }

    /// Whether the CPA came to the collision range.
    pub fn collision(&self, p: &AssessParams) -> bool {
        self.cpa <= p.collision
    }
}

fn duty(situation: Situation) -> Option<Duty> {
    match situation {
        Situation::None => None,
        Situation::HeadOn | Situation::CrossingGiveWay | Situation::Overtaking => {
            Some(Duty::GiveWay)
        }
        Situation::CrossingStandOn | Situation::BeingOvertaken => Some(Duty::StandOn),
    }
}

/// An encounter under way.
#[derive(Debug, Clone, PartialEq)]
struct Open {
    onset_t: f64,
    onset_range: f64,
    situation: Situation,
    /// When the risk of collision arose (the predicted CPA below `minimum_cpa`) and the TCPA
    /// then; manoeuvres are looked for only from then on.
    risk: Option<(f64, f64)>,
    /// Own course and speed when the risk arose…
    heading: f64,
    speed: f64,
    /// …the other's, and whether it has manoeuvred since.
    other_heading: f64,
    other_speed: f64,
    other_acted: bool,
    cpa: f64,
    cpa_t: f64,
    min_clearance: Option<f64>,
    manoeuvre: Option<Manoeuvre>,
}

/// Follows one ordered pair and assesses each of its encounters.
#[derive(Debug, Clone, PartialEq)]
pub struct EncounterJudge {
    params: AssessParams,
    open: Option<Open>,
}

impl EncounterJudge {
    /// A judge with parameters `params` (validated by the caller: see
    /// [`AssessParams::validate`]).
    pub fn new(params: AssessParams) -> Self {
        Self { params, open: None }
    }

    /// One sample at time `t` (s) of own vessel and the other, with the clearance between
    /// their footprints (m) when the caller knows it. Returns the assessment of an encounter
    /// that ended with this sample (the pair out of range).
    pub fn sample(
        &mut self,
        t: f64,
        own: &VesselState,
        other: &VesselState,
        clearance: Option<f64>,
    ) -> Option<Assessment> {
        let p = self.params;
        // The cone radius only shapes the geometry's cone angle, unused here.
        let g = PairGeometry::new(own, other, p.near_miss);
        let Some(open) = &mut self.open else {
            if g.range <= p.range && g.closing_speed > 0.0 {
                let situation = classify(own.heading, other.heading, &g);
                if situation != Situation::None {
                    self.open = Some(Open {
                        onset_t: t,
                        onset_range: g.range,
                        situation,
                        heading: own.heading,
                        speed: own.velocity.norm(),
                        other_heading: other.heading,
                        other_speed: other.velocity.norm(),
                        other_acted: false,
                        risk: None,
                        cpa: g.range,
                        cpa_t: t,
                        min_clearance: clearance,
                        manoeuvre: None,
                    });
                }
            }
            return None;
        };
        if g.range > p.range {
            return self.finish();
        }
        if let Some(c) = clearance {
            open.min_clearance = Some(open.min_clearance.map_or(c, |m| m.min(c)));
        }
        // Rule 7: the risk exists once the predicted CPA is too close. What either vessel did
        // before then was not about this encounter (in a crowd, it may be about another).
        if open.risk.is_none() && g.tcpa > 0.0 && g.dcpa < p.minimum_cpa {
            open.risk = Some((t, g.tcpa));
            open.heading = own.heading;
            open.speed = own.velocity.norm();
            open.other_heading = other.heading;
            open.other_speed = other.velocity.norm();
        }
        // Only what own vessel does before the CPA counts: after it, returning to its course
        // is no manoeuvre of the encounter.
        if g.range >= open.cpa {
            return None;
        }
        open.cpa = g.range;
        open.cpa_t = t;
        let (risk_t, risk_tcpa) = open.risk?;
        let changed = |course: f64, speed: f64| {
            course.abs() >= p.manoeuvre_course_deg || speed.abs() >= p.manoeuvre_speed
        };
        // Starboard is clockwise: a positive course change here.
        let course = -wrap_pi(own.heading - open.heading).to_degrees();
        let speed = (own.velocity.norm() - open.speed) / open.speed.max(1e-3);
        let other_acted = open.other_acted;
        open.other_acted |= changed(
            wrap_pi(other.heading - open.other_heading).to_degrees(),
            (other.velocity.norm() - open.other_speed) / open.other_speed.max(1e-3),
        );
        match &mut open.manoeuvre {
            None => {
                let turned = course.abs() >= p.manoeuvre_course_deg;
                if changed(course, speed) {
                    let direction = match (turned, course > 0.0, speed < 0.0) {
                        (true, true, _) => Direction::Starboard,
                        (true, false, _) => Direction::Port,
                        (false, _, true) => Direction::SlowDown,
                        (false, _, false) => Direction::SpeedUp,
                    };
                    open.manoeuvre = Some(Manoeuvre {
                        t,
                        direction,
                        range: g.range,
                        tcpa: g.tcpa,
                        course_change_deg: course,
                        speed_change: speed,
                        apparent: false,
                        other_acted,
                        risk_t,
                        risk_tcpa,
                    });
                }
            }
            // Until the CPA, the largest change counts.
            Some(m) => {
                if course.abs() > m.course_change_deg.abs() {
                    m.course_change_deg = course;
                }
                if speed.abs() > m.speed_change.abs() {
                    m.speed_change = speed;
                }
            }
        }
        None
    }

    /// Ends the encounter under way, if any, and assesses it.
    pub fn finish(&mut self) -> Option<Assessment> {
        let open = self.open.take()?;
        let p = &self.params;
        let manoeuvre = open.manoeuvre.map(|m| Manoeuvre {
            apparent: m.course_change_deg.abs() >= p.apparent_course_deg
                || m.speed_change.abs() >= p.apparent_speed,
            ..m
        });
        let verdict = judge(p, open.situation, open.cpa, manoeuvre.as_ref());
        Some(Assessment {
            onset_t: open.onset_t,
            onset_range: open.onset_range,
            situation: open.situation,
            cpa: open.cpa,
            cpa_t: open.cpa_t,
            min_clearance: open.min_clearance,
            manoeuvre,
            verdict,
            score: p.safety_score(open.cpa),
        })
    }
}

/// The verdict for own vessel in `situation`, with CPA `cpa` (m) and its first manoeuvre.
fn judge(p: &AssessParams, situation: Situation, cpa: f64, m: Option<&Manoeuvre>) -> Verdict {
    let mut reasons = Vec::new();
    match (duty(situation), m) {
        (Some(Duty::GiveWay), None) if cpa < p.minimum_cpa => {
            reasons.push("give-way vessel did not act".to_string());
        }
        (Some(Duty::GiveWay), Some(m)) => {
            // Rule 16: keep well clear, whatever the manoeuvre was.
            if cpa < p.minimum_cpa {
                reasons.push(format!(
                    "did not keep clear: CPA {cpa:.2} m < {} m",
                    p.minimum_cpa
                ));
            }
            let starboard_asked =
                matches!(situation, Situation::HeadOn | Situation::CrossingGiveWay);
            if starboard_asked && m.direction == Direction::Port {
                reasons.push("give-way turned to port".to_string());
            }
            // Early means before the TCPA falls below `late_tcpa_s`, or, for a risk that arose
            // later than that, within `reaction_s` of it.
            if m.tcpa < p.late_tcpa_s {
                if m.risk_tcpa >= p.late_tcpa_s {
                    reasons.push(format!(
                        "action late: started with TCPA {:.1} s < {} s",
                        m.tcpa, p.late_tcpa_s
                    ));
                } else if m.t - m.risk_t > p.reaction_s {
                    reasons.push(format!(
                        "action late: started {:.1} s after the risk arose (TCPA {:.1} s) > {} s",
                        m.t - m.risk_t,
                        m.risk_tcpa,
                        p.reaction_s
                    ));
                }
            }
            if !m.apparent {
                reasons.push(format!(
                    "action not readily apparent: {:.0}° and {:.0} % of speed",
                    m.course_change_deg.abs(),
                    100.0 * m.speed_change.abs()
                ));
            }
        }
        // Rule 17(b): when collision can no longer be avoided by the give-way vessel alone,
        // the stand-on vessel must act too.
        (Some(Duty::StandOn), None) if cpa <= p.collision => {
            reasons.push("stand-on vessel did not act to avoid the collision".to_string());
        }
        // Rule 17(b): within the emergency ring the stand-on vessel acts as it must.
        (Some(Duty::StandOn), Some(m)) if m.range > p.stand_on_range => {
            // Rule 17(a)(ii): it may act once the give-way vessel is late and has not acted,
            // (c) not by a port turn for a vessel crossing from port.
            if m.tcpa < p.late_tcpa_s && !m.other_acted {
                if situation == Situation::CrossingStandOn && m.direction == Direction::Port {
                    reasons
                        .push("stand-on turned to port for a vessel on its port side".to_string());
                }
            } else {
                reasons.push(format!(
                    "stand-on manoeuvred before the emergency ring, at {:.1} m, {}",
                    m.range,
                    if m.other_acted {
                        "after the give-way vessel acted".to_string()
                    } else {
                        format!(
                            "with TCPA {:.1} s before the give-way vessel was late",
                            m.tcpa
                        )
                    }
                ));
            }
        }
        _ => {}
    }
    Verdict {
        rules: situation.rules(),
        compliant: reasons.is_empty(),
        reasons,
    }
}
