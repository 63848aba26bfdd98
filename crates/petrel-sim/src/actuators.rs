//! The plant side of a control step: the input a vehicle's actuators actually deliver.

use petrel_core::Vec2;
use serde::Deserialize;

/// The input that reached a plant after its actuator limits.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AppliedInput {
    /// The x-y input ([τ_u (N), τ_r (N·m)] for a USV, horizontal force (N) for a UAV).
    pub xy: Vec2,
    /// The vertical force (N), UAVs.
    pub vertical: f64,
    /// Whether a limit acted.
    pub limited: bool,
}

/// Actuator limits of one vehicle (`agents[i].limits`); an absent field is unlimited. The
/// paper has none.
#[derive(Debug, Clone, Copy, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Limits {
    /// USV: largest |τ_u| (N).
    pub tau_u: Option<f64>,
    /// USV: largest |τ_r| (N·m).
    pub tau_r: Option<f64>,
    /// UAV: largest collective thrust ‖u_a‖ (N).
    pub thrust: Option<f64>,
    /// UAV: largest tilt of the thrust from vertical (degrees, below 90).
    pub tilt_deg: Option<f64>,
}

impl Limits {
    /// The input a vehicle can actually produce for the commanded x-y input and vertical
    /// force: a USV's [τ_u, τ_r] clamped per component; a UAV's force vector kept at or above
    /// the horizon and within the tilt cone (its horizontal part scaled down), then scaled to
    /// the thrust limit.
    pub fn apply(&self, is_uav: bool, xy: Vec2, vertical: f64) -> AppliedInput {
        let (xy, vertical, limited) = self.clamp(is_uav, xy, vertical);
        AppliedInput {
            xy,
            vertical,
            limited,
        }
    }

    /// The bound on |u_k| of a USV's [τ_u, τ_r] (infinite where unlimited), for the safety
    /// filter's set of deliverable inputs.
    pub fn usv_input_bound(&self) -> Vec2 {
        Vec2::new(
            self.tau_u.unwrap_or(f64::INFINITY),
            self.tau_r.unwrap_or(f64::INFINITY),
        )
    }

    /// The bound on |u_k| of a UAV's horizontal force [u_x, u_y] (N, infinite where
    /// unlimited), for the safety filter, at hover (vertical force `weight` = m·g, N): the
    /// horizontal force the tilt cone allows, weight·tan(tilt), and the thrust allows,
    /// √(thrust² − weight²), the smaller of the two, as the square inscribed in that disc
    /// (so each axis gets 1/√2 of it). Zero for a thrust that cannot hold the weight.
    pub fn uav_input_bound(&self, weight: f64) -> Vec2 {
        let tilt = self
            .tilt_deg
            .map_or(f64::INFINITY, |t| weight * t.to_radians().tan());
        let thrust = self
            .thrust
            .map_or(f64::INFINITY, |t| (t * t - weight * weight).max(0.0).sqrt());
        Vec2::repeat(tilt.min(thrust) / std::f64::consts::SQRT_2)
    }

    fn clamp(&self, is_uav: bool, xy: Vec2, vertical: f64) -> (Vec2, f64, bool) {
        if !is_uav {
            let mut limited = false;
            let mut clamp = |v: f64, max: Option<f64>| match max {
                Some(m) if v.abs() > m => {
                    limited = true;
                    m.copysign(v)
                }
                _ => v,
            };
            let out = Vec2::new(clamp(xy.x, self.tau_u), clamp(xy.y, self.tau_r));
            return (out, 0.0, limited);
        }
        let (mut h, mut z, mut limited) = (xy, vertical, false);
        if let Some(tilt) = self.tilt_deg {
            if z < 0.0 {
                z = 0.0;
                limited = true;
            }
            let most = z * tilt.to_radians().tan();
            if h.norm() > most {
                h *= most / h.norm();
                limited = true;
            }
        }
        if let Some(max) = self.thrust {
            let norm = (h.norm_squared() + z * z).sqrt();
            if norm > max {
                h *= max / norm;
                z *= max / norm;
                limited = true;
            }
        }
        (h, z, limited)
    }
}
