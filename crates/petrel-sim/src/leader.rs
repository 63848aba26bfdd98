//! The virtual leader (12): ẋ_l1 = x_l2, ẋ_l2 = F_l. The paper does not give its trajectory.

use petrel_core::Vec2;
use serde::Deserialize;

/// A leader trajectory, as written in a scenario file (`[leader]`, `kind = …`).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum LeaderSpec {
    /// A straight line from `start` (m) at constant `velocity` (m/s). The default study: from
    /// (6, 2) at 0.5 m/s along +x.
    Line {
        /// Start position (m).
        start: [f64; 2],
        /// Velocity (m/s).
        velocity: [f64; 2],
    },
    /// A line with a sinusoidal sideways deviation `amplitude`·sin(`omega`·t) (m, rad/s)
    /// perpendicular to `velocity` (to its left); for example amplitude 1, ω 0.1 along +x.
    Sinusoid {
        /// Start position (m).
        start: [f64; 2],
        /// Mean velocity (m/s), non-zero.
        velocity: [f64; 2],
        /// Deviation amplitude (m).
        amplitude: f64,
        /// Deviation angular frequency (rad/s).
        omega: f64,
    },
    /// Through `points` (m) at about `speed` (m/s): a Catmull–Rom cubic spline (C¹), timed by
    /// chord length, starting and ending at rest, holding the last point afterwards.
    Waypoints {
        /// At least two points (m).
        points: Vec<[f64; 2]>,
        /// Mean speed along the path (m/s), > 0.
        speed: f64,
    },
}

/// The leader's position (m), velocity (m/s) and acceleration (m/s²) at a time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LeaderSample {
    /// x_l1 (m).
    pub position: Vec2,
    /// x_l2 (m/s).
    pub velocity: Vec2,
    /// F_l (m/s²).
    pub acceleration: Vec2,
}

/// A validated leader trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct Leader {
    spec: LeaderSpec,
    /// Waypoint times (s), for the spline.
    times: Vec<f64>,
}

impl Leader {
    /// Validates `spec`.
    ///
    /// # Errors
    /// `(field, message)` for the first bad value.
    pub fn new(spec: LeaderSpec) -> Result<Self, (String, String)> {
        let bad = |f: &str, m: String| Err((f.to_string(), m));
        let finite = |f: &str, v: &[f64]| -> Result<(), (String, String)> {
            match v.iter().find(|x| !x.is_finite()) {
                Some(x) => Err((f.to_string(), format!("must be finite, got {x}"))),
                None => Ok(()),
            }
        };
        let mut times = Vec::new();
        match &spec {
            LeaderSpec::Line { start, velocity } => {
                finite("start", start)?;
                finite("velocity", velocity)?;
            }
            LeaderSpec::Sinusoid {
                start,
                velocity,
                amplitude,
                omega,
            } => {
                finite("start", start)?;
                finite("velocity", velocity)?;
                finite("amplitude", &[*amplitude])?;
                finite("omega", &[*omega])?;
                if velocity[0] == 0.0 && velocity[1] == 0.0 {
                    return bad(
                        "velocity",
                        "must be non-zero for a sinusoid (it sets the deviation's direction)"
                            .into(),
                    );
                }
            }
            LeaderSpec::Waypoints { points, speed } => {
                if points.len() < 2 {
                    return bad(
                        "points",
                        format!("need at least 2 waypoints, got {}", points.len()),
                    );
                }
                for (k, p) in points.iter().enumerate() {
                    finite(&format!("points[{k}]"), p)?;
                }
                if !(speed.is_finite() && *speed > 0.0) {
                    return bad("speed", format!("must be positive and finite, got {speed}"));
                }
                times.push(0.0);
                for w in points.windows(2) {
                    let chord = Vec2::from(w[1]) - Vec2::from(w[0]);
                    if chord.norm() == 0.0 {
                        return bad("points", "consecutive waypoints must differ".into());
                    }
                    times.push(times.last().copied().unwrap_or(0.0) + chord.norm() / speed);
                }
            }
        }
        Ok(Self { spec, times })
    }

    /// The state at time `t` (s).
    pub fn at(&self, t: f64) -> LeaderSample {
        match &self.spec {
            LeaderSpec::Line { start, velocity } => {
                let v = Vec2::from(*velocity);
                LeaderSample {
                    position: Vec2::from(*start) + v * t,
                    velocity: v,
                    acceleration: Vec2::zeros(),
                }
            }
            LeaderSpec::Sinusoid {
                start,
                velocity,
                amplitude,
                omega,
            } => {
                let v = Vec2::from(*velocity);
                let side = Vec2::new(-v.y, v.x) / v.norm();
                let (s, c) = (omega * t).sin_cos();
                LeaderSample {
                    position: Vec2::from(*start) + v * t + side * (amplitude * s),
                    velocity: v + side * (amplitude * omega * c),
                    acceleration: -side * (amplitude * omega * omega * s),
                }
            }
            LeaderSpec::Waypoints { points, .. } => self.spline(points, t),
        }
    }

    /// Catmull–Rom Hermite segment through the waypoints; end tangents zero.
    fn spline(&self, points: &[[f64; 2]], t: f64) -> LeaderSample {
        let n = points.len();
        let last = self.times[n - 1];
        if t >= last {
            return LeaderSample {
                position: Vec2::from(points[n - 1]),
                velocity: Vec2::zeros(),
                acceleration: Vec2::zeros(),
            };
        }
        let t = t.max(0.0);
        let k = self.times.partition_point(|&tk| tk <= t).clamp(1, n - 1) - 1;
        let (t0, t1) = (self.times[k], self.times[k + 1]);
        let h = t1 - t0;
        let p = |i: usize| Vec2::from(points[i]);
        let tangent = |i: usize| {
            if i == 0 || i == n - 1 {
                Vec2::zeros()
            } else {
                (p(i + 1) - p(i - 1)) / (self.times[i + 1] - self.times[i - 1])
            }
        };
        let (p0, p1, m0, m1) = (p(k), p(k + 1), tangent(k) * h, tangent(k + 1) * h);
        let s = (t - t0) / h;
        let (s2, s3) = (s * s, s * s * s);
        let position = p0 * (2.0 * s3 - 3.0 * s2 + 1.0)
            + m0 * (s3 - 2.0 * s2 + s)
            + p1 * (-2.0 * s3 + 3.0 * s2)
            + m1 * (s3 - s2);
        let velocity = (p0 * (6.0 * s2 - 6.0 * s)
            + m0 * (3.0 * s2 - 4.0 * s + 1.0)
            + p1 * (-6.0 * s2 + 6.0 * s)
            + m1 * (3.0 * s2 - 2.0 * s))
            / h;
        let acceleration = (p0 * (12.0 * s - 6.0)
            + m0 * (6.0 * s - 4.0)
            + p1 * (-12.0 * s + 6.0)
            + m1 * (6.0 * s - 2.0))
            / (h * h);
        LeaderSample {
            position,
            velocity,
            acceleration,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spline_passes_through_waypoints_with_consistent_velocity() {
        let l = Leader::new(LeaderSpec::Waypoints {
            points: vec![[0.0, 0.0], [4.0, 0.0], [4.0, 3.0], [0.0, 6.0]],
            speed: 0.5,
        })
        .unwrap();
        for (k, &tk) in l.times.iter().enumerate() {
            let p = l.at(tk).position;
            let w = [[0.0, 0.0], [4.0, 0.0], [4.0, 3.0], [0.0, 6.0]][k];
            assert!((p - Vec2::from(w)).norm() < 1e-12, "waypoint {k}");
        }
        let h = 1e-6;
        for t in [1.0, 7.9, 8.0, 8.1, 13.0, 19.0] {
            let fd = (l.at(t + h).position - l.at(t - h).position) / (2.0 * h);
            assert!((fd - l.at(t).velocity).norm() < 1e-6, "velocity at {t}");
        }
        assert_eq!(l.at(1e3).velocity, Vec2::zeros());
    }

    #[test]
    fn sinusoid_derivatives() {
        let l = Leader::new(LeaderSpec::Sinusoid {
            start: [6.0, 2.0],
            velocity: [0.5, 0.0],
            amplitude: 1.0,
            omega: 0.1,
        })
        .unwrap();
        let h = 1e-5;
        for t in [0.0, 3.0, 40.0] {
            let a = l.at(t);
            assert!(
                ((l.at(t + h).position - l.at(t - h).position) / (2.0 * h) - a.velocity).norm()
                    < 1e-8
            );
            assert!(
                ((l.at(t + h).velocity - l.at(t - h).velocity) / (2.0 * h) - a.acceleration).norm()
                    < 1e-8
            );
        }
        assert!(
            (l.at(5.0 * std::f64::consts::PI).position.y - 3.0).abs() < 1e-12,
            "y += sin(0.1 t)"
        );
    }
}
