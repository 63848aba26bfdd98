//! The potential fields and the two APF laws.

use crate::encounter::{Ring, Role};
use crate::geometry::PairGeometry;
use crate::params::{ApfError, ApfParams, GiveWayTurn};
use crate::{CollisionAvoidance, PairReport, VesselState};
use nalgebra::Rotation2;
use petrel_core::Vec2;
use petrel_core::frames::relative_bearing;
use petrel_core::obstacle::Obstacle;

/// The barrier potential k (1/(d − d_c) − 1/(ρ₀ − d_c))² for d_c < d < ρ₀, 0 for d ≥ ρ₀,
/// of the relative position `r` = p_i − p_j (m), d = ‖r‖. Singular at d_c, zero with zero
/// gradient at ρ₀ (C¹). This is the shape of both (14) and (15) once their singularities are
/// moved to d_c and ρ₀ is each ring's outer radius.
pub fn barrier(r: &Vec2, k: f64, d_c: f64, rho0: f64) -> f64 {
    let d = r.norm();
    if d >= rho0 {
        0.0
    } else {
        k * (1.0 / (d - d_c) - 1.0 / (rho0 - d_c)).powi(2)
    }
}

/// ∇_r of [`barrier`]: −2k (1/(d − d_c) − 1/(ρ₀ − d_c)) / (d − d_c)² · r/d. Its negative points
/// away from the other vessel.
pub fn barrier_gradient(r: &Vec2, k: f64, d_c: f64, rho0: f64) -> Vec2 {
    let d = r.norm();
    if d >= rho0 || d == 0.0 {
        return Vec2::zeros();
    }
    let s = d - d_c;
    let inner = 1.0 / s - 1.0 / (rho0 - d_c);
    r * (-2.0 * k * inner / (s * s) / d)
}

/// The closing-speed potential of (15), k·s(d)·max(0, c)², with c = (v_i − v_j)·(p_j − p_i)/d
/// the closing speed and s(d) a smoothstep ramp from 0 at d = r₂ to 1 at d = d_c. Used through
/// its velocity gradient only (−∇_v brakes the closing motion).
pub fn closing_potential(r: &Vec2, v_rel: &Vec2, k: f64, d_c: f64, r2: f64) -> f64 {
    let d = r.norm();
    let c = -v_rel.dot(r) / d;
    if d >= r2 || c <= 0.0 {
        0.0
    } else {
        k * ramp(d, d_c, r2) * c * c
    }
}

/// ∇_{v_i} of [`closing_potential`]: −2k s(d) c r/d for c > 0.
fn closing_velocity_gradient(r: &Vec2, v_rel: &Vec2, k: f64, d_c: f64, r2: f64) -> Vec2 {
    let d = r.norm();
    if d >= r2 || d == 0.0 {
        return Vec2::zeros();
    }
    let c = -v_rel.dot(r) / d;
    if c <= 0.0 {
        return Vec2::zeros();
    }
    -r * (2.0 * k * ramp(d, d_c, r2) * c / d)
}

/// Smoothstep from 0 at `d = outer` to 1 at `d = inner` (C¹ at both ends).
fn ramp(d: f64, inner: f64, outer: f64) -> f64 {
    let x = ((outer - d) / (outer - inner)).clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

/// The relative position clamped to at least `d_c + min_gap` from the other vessel, along the
/// repulsion direction: the force of a pair at or inside d_c is that of d_c + min_gap.
fn clamped_offset(g: &PairGeometry, d_c: f64, min_gap: f64) -> Vec2 {
    g.away * g.range.max(d_c + min_gap)
}

/// The geometry and classification of a pair, as a report with no force yet.
fn survey(p: &ApfParams, own: &VesselState, other: &VesselState) -> PairReport {
    let e = p.rings().judge(own, other);
    PairReport::inactive(e.geometry, e.zone, e.ring, e.situation)
}

/// `force` turned, where it points further to port than relative bearing π − β (clockwise
/// from the bow of a vessel heading `heading`), to exactly that bearing: its magnitude kept.
/// Bearings in (π − β, 2π) are to port of the starboard quarter (through astern).
fn starboard_capped(force: Vec2, heading: f64, bias: f64) -> Vec2 {
    let quarter = std::f64::consts::PI - bias;
    if force == Vec2::zeros() || relative_bearing(heading, &force) <= quarter {
        return force;
    }
    // Bearing b clockwise from the bow is the world angle ψ − b.
    let (s, c) = (heading - quarter).sin_cos();
    Vec2::new(c, s) * force.norm()
}

/// Caps the magnitude of `a` at `max` (m/s²).
fn cap(a: Vec2, max: f64) -> Vec2 {
    let n = a.norm();
    if n > max { a * (max / n) } else { a }
}

/// The improved, COLREGs-aware APF of Section 2.3, eqs. (14)–(17), as resolved in
/// `docs/paper-deviations.md`. For each neighbour j, with r = p_i − p_j, d = ‖r‖:
///
/// * emergency barrier (15), always active (whatever the bearing):
///   −∇_r ω̄_e (1/(d − d_c) − 1/(r₂ − d_c))²;
/// * closing-speed term (15), while closing, ramped in from r₂: −∇_v ω̄_v s(d)(v_rel·û)²;
/// * negotiation (14), only when own is the give-way vessel (zones A, B, C):
///   D · Rot(β) · (−∇_r ω̄_n (1/(d − d_c) − 1/(r₃ − d_c))²), D the danger index, β the
///   starboard bias; with [`GiveWayTurn::Starboard`] turned, where that points to port of
///   own starboard quarter, onto it;
///
/// superposed (not switched at r₂, so the force is continuous), summed over neighbours,
/// scaled by ω of (17) and capped at `max_accel`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImprovedApf {
    p: ApfParams,
    bias: Rotation2<f64>,
}

impl ImprovedApf {
    /// The law with parameters `p`.
    ///
    /// # Errors
    /// Whatever [`ApfParams::validate`] rejects.
    pub fn new(p: ApfParams) -> Result<Self, ApfError> {
        p.validate()?;
        Ok(Self {
            p,
            bias: Rotation2::new(p.starboard_bias),
        })
    }

    /// The parameters.
    pub fn params(&self) -> &ApfParams {
        &self.p
    }
}

impl ImprovedApf {
    /// The contribution of `other` to `own`'s avoidance (before the overall cap), with its
    /// encounter geometry, zone, ring and COLREGs situation: the APF's diagnostics.
    pub fn pair(&self, own: &VesselState, other: &VesselState) -> PairReport {
        let p = &self.p;
        let d_c = p.collision_distance();
        let report = survey(p, own, other);
        let (g, zone, ring, situation) =
            (report.geometry, report.zone, report.ring, report.situation);
        if ring == Ring::Safe {
            return report;
        }
        let r = clamped_offset(&g, d_c, p.min_gap);
        let w = p.omega;
        let emergency = -barrier_gradient(&r, p.emergency_gain, d_c, p.r2) * w;
        let closing =
            -closing_velocity_gradient(&r, &g.relative_velocity, p.closing_gain, d_c, p.r2) * w;
        let role = zone.role();
        let danger = g.danger();
        let negotiation = if role == Role::GiveWay && danger > 0.0 {
            let rotated =
                self.bias * (-barrier_gradient(&r, p.negotiation_gain, d_c, p.r3)) * (danger * w);
            match p.give_way_turn {
                GiveWayTurn::Rotated => rotated,
                GiveWayTurn::Starboard => starboard_capped(rotated, own.heading, p.starboard_bias),
            }
        } else {
            Vec2::zeros()
        };
        PairReport {
            geometry: g,
            zone,
            ring,
            role,
            situation,
            danger,
            emergency,
            negotiation,
            closing,
            violation: ring == Ring::Prohibited,
        }
    }
}

impl CollisionAvoidance for ImprovedApf {
    fn detection_radius(&self) -> f64 {
        self.p.r3
    }

    fn acceleration(&self, own: &VesselState, neighbours: &[VesselState]) -> Vec2 {
        self.acceleration_among(own, neighbours, &[])
    }

    /// The obstacles as own sees them, after the neighbours, in the one capped total.
    fn acceleration_among(
        &self,
        own: &VesselState,
        neighbours: &[VesselState],
        obstacles: &[Obstacle],
    ) -> Vec2 {
        capped_total(&self.p, |o| self.pair(own, o), own, neighbours, obstacles)
    }
}

/// The classic radial APF baseline: −∇ of k(1/(d − d_c) − 1/(r₃ − d_c))² inside r₃, whatever
/// the bearing or the motion (no COLREGs, no velocity term). Uses r₁, r₃, `emergency_gain`,
/// `omega`, `min_gap` and `max_accel` of [`ApfParams`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClassicApf {
    p: ApfParams,
}

impl ClassicApf {
    /// The baseline with parameters `p`.
    ///
    /// # Errors
    /// Whatever [`ApfParams::validate`] rejects.
    pub fn new(p: ApfParams) -> Result<Self, ApfError> {
        p.validate()?;
        Ok(Self { p })
    }
}

impl ClassicApf {
    /// The contribution of `other` to `own`'s avoidance (before the overall cap), with its
    /// encounter geometry, zone, ring and COLREGs situation: the APF's diagnostics.
    pub fn pair(&self, own: &VesselState, other: &VesselState) -> PairReport {
        let p = &self.p;
        let d_c = p.collision_distance();
        let mut report = survey(p, own, other);
        let (g, ring) = (report.geometry, report.ring);
        if ring != Ring::Safe {
            let r = clamped_offset(&g, d_c, p.min_gap);
            report.emergency = -barrier_gradient(&r, p.emergency_gain, d_c, p.r3) * p.omega;
        }
        report
    }
}

impl CollisionAvoidance for ClassicApf {
    fn detection_radius(&self) -> f64 {
        self.p.r3
    }

    fn acceleration(&self, own: &VesselState, neighbours: &[VesselState]) -> Vec2 {
        self.acceleration_among(own, neighbours, &[])
    }

    /// The obstacles as own sees them, after the neighbours, in the one capped total.
    fn acceleration_among(
        &self,
        own: &VesselState,
        neighbours: &[VesselState],
        obstacles: &[Obstacle],
    ) -> Vec2 {
        capped_total(&self.p, |o| self.pair(own, o), own, neighbours, obstacles)
    }
}

/// The capped Σ of pair totals over the neighbours, then the obstacles as own sees them,
/// within r₃; the range test comes first because classification (bearings, cone angles) is
/// the expensive part and most pairs are out of range.
fn capped_total(
    p: &ApfParams,
    pair: impl Fn(&VesselState) -> PairReport,
    own: &VesselState,
    neighbours: &[VesselState],
    obstacles: &[Obstacle],
) -> Vec2 {
    let r3 = p.r3;
    let sum = (neighbours.iter().copied())
        .chain(obstacles.iter().map(|o| own.facing(o)))
        .filter(|o| (o.position - own.position).norm_squared() <= r3 * r3)
        .map(|o| pair(&o).total())
        .fold(Vec2::zeros(), |a, b| a + b);
    cap(sum, p.max_accel)
}
