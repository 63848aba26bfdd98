//! Altitude references c_p(t), with c_v = ċ_p (the feasibility condition of Part D) and ċ_v.

use crate::AltitudeError;

/// The reference at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AltitudeReference {
    /// Desired altitude c_p (m).
    pub c_p: f64,
    /// Desired vertical speed c_v = ċ_p (m/s).
    pub c_v: f64,
    /// Desired vertical acceleration ċ_v (m/s²).
    pub c_v_dot: f64,
}

/// An altitude reference signal.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)
)]
pub enum Reference {
    /// c_p = `altitude` (m). The paper's study: 10 m.
    Constant {
        /// Altitude (m).
        altitude: f64,
    },
    /// From `from` to `to` (m) over `duration` (s) starting at `start` (s), with a quintic
    /// smoothstep (zero speed and acceleration at both ends).
    SmoothStep {
        /// Initial altitude (m).
        from: f64,
        /// Final altitude (m).
        to: f64,
        /// Start time (s).
        start: f64,
        /// Duration (s), > 0.
        duration: f64,
    },
    /// `from` (m) until `start` (s), then climbing at `rate` (m/s).
    Ramp {
        /// Initial altitude (m).
        from: f64,
        /// Climb rate (m/s).
        rate: f64,
        /// Start time (s).
        start: f64,
    },
}

impl Reference {
    /// Checks that every value is finite and a smooth step's duration positive.
    ///
    /// # Errors
    /// A description naming the field.
    pub fn validate(&self) -> Result<(), AltitudeError> {
        let fields: &[(&str, f64)] = match *self {
            Self::Constant { altitude } => &[("altitude", altitude)],
            Self::SmoothStep {
                from,
                to,
                start,
                duration,
            } => {
                if !(duration.is_finite() && duration > 0.0) {
                    return Err(AltitudeError::Reference(format!(
                        "duration must be positive, got {duration}"
                    )));
                }
                &[("from", from), ("to", to), ("start", start)]
            }
            Self::Ramp { from, rate, start } => &[("from", from), ("rate", rate), ("start", start)],
        };
        match fields.iter().find(|(_, v)| !v.is_finite()) {
            Some((name, v)) => Err(AltitudeError::Reference(format!(
                "{name} must be finite, got {v}"
            ))),
            None => Ok(()),
        }
    }

    /// The reference at time `t` (s).
    pub fn at(&self, t: f64) -> AltitudeReference {
        match *self {
            Self::Constant { altitude } => AltitudeReference {
                c_p: altitude,
                c_v: 0.0,
                c_v_dot: 0.0,
            },
            Self::SmoothStep {
                from,
                to,
                start,
                duration,
            } => {
                let s = ((t - start) / duration).clamp(0.0, 1.0);
                let inside = t > start && t < start + duration;
                // Quintic 10s³ − 15s⁴ + 6s⁵ and its derivatives.
                let h = s * s * s * (10.0 + s * (-15.0 + 6.0 * s));
                let dh = if inside {
                    30.0 * s * s * (1.0 - s) * (1.0 - s) / duration
                } else {
                    0.0
                };
                let ddh = if inside {
                    60.0 * s * (1.0 - s) * (1.0 - 2.0 * s) / (duration * duration)
                } else {
                    0.0
                };
                let span = to - from;
                AltitudeReference {
                    c_p: from + span * h,
                    c_v: span * dh,
                    c_v_dot: span * ddh,
                }
            }
            Self::Ramp { from, rate, start } => {
                let climbing = t > start;
                AltitudeReference {
                    c_p: from + if climbing { rate * (t - start) } else { 0.0 },
                    c_v: if climbing { rate } else { 0.0 },
                    c_v_dot: 0.0,
                }
            }
        }
    }
}
