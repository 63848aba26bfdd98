//! The pairwise braking-distance barrier (after Wang, Ames & Egerstedt, "Safety barrier
//! certificates for collisions-free multirobot systems", IEEE T-RO 2017), for two points
//! with double-integrator dynamics p̈ = a. Derivation in `docs/safety.md`.
//!
//! With Δp = pᵢ − pⱼ, d = ‖Δp‖, n = Δp/d, Δv = vᵢ − vⱼ, ρ = nᵀΔv (the range rate) and
//! α = αᵢ + αⱼ the two braking capacities:
//!
//! ```text
//! h  = √(2α(d − D)) + ρ                                  (h ≥ 0: braking at α stops short of D)
//! ḣ  = nᵀΔa + αρ/√(2α(d − D)) + (‖Δv‖² − ρ²)/d
//! ```
//!
//! so ḣ ≥ −γh is the half-plane nᵀΔa ≥ −γh − drift in the relative acceleration.

use petrel_core::Vec2;

/// Gaps d − D below this (m) are evaluated at it, so the barrier's slope stays finite.
pub const MIN_GAP: f64 = 1e-6;

/// The barrier of one pair at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairBarrier {
    /// h (m/s): negative once the pair can no longer stop short of the safe distance.
    pub value: f64,
    /// n, the unit vector from the other point to own point.
    pub normal: Vec2,
    /// The part of ḣ that does not depend on the accelerations (m/s²).
    pub drift: f64,
}

impl PairBarrier {
    /// The barrier for own point (`p`, `v`) against another (`other_p`, `other_v`), with the
    /// pair's total braking capacity `alpha` (m/s², positive) and safe distance `distance`
    /// (m). Coincident points take n = +x.
    pub fn new(p: Vec2, v: Vec2, other_p: Vec2, other_v: Vec2, alpha: f64, distance: f64) -> Self {
        let dp = p - other_p;
        let dv = v - other_v;
        let d = dp.norm();
        let normal = if d > 0.0 { dp / d } else { Vec2::x() };
        let rho = normal.dot(&dv);
        let gap = d - distance;
        let root = (2.0 * alpha * gap.abs().max(MIN_GAP)).sqrt();
        let value = root.copysign(gap) + rho;
        let tangential = (dv.norm_squared() - rho * rho).max(0.0) / d.max(MIN_GAP);
        Self {
            value,
            normal,
            drift: alpha * rho / root + tangential,
        }
    }

    /// ḣ for the relative acceleration Δa = aᵢ − aⱼ (m/s²).
    pub fn rate(&self, relative_acceleration: Vec2) -> f64 {
        self.normal.dot(&relative_acceleration) + self.drift
    }

    /// The least nᵀΔa that keeps ḣ ≥ −γh, for the class-K gain `gamma` (1/s).
    pub fn required(&self, gamma: f64) -> f64 {
        -gamma * self.value - self.drift
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ḣ against a central difference of h along the exact motion under constant
    /// accelerations.
    #[test]
    fn the_rate_is_the_derivative_of_the_value() {
        let (alpha, distance) = (0.8, 1.0);
        let cases = [
            (
                Vec2::new(3.0, 1.0),
                Vec2::new(-0.7, 0.2),
                Vec2::new(0.3, -0.4),
            ),
            (
                Vec2::new(-2.0, 4.0),
                Vec2::new(0.5, -1.5),
                Vec2::new(-0.1, 0.6),
            ),
            (
                Vec2::new(1.5, 0.2),
                Vec2::new(0.9, 0.9),
                Vec2::new(0.0, 0.0),
            ),
        ];
        for (p, v, a) in cases {
            let at = |t: f64| {
                let other_a = Vec2::new(0.2, 0.1);
                let own = (p + v * t + a * (0.5 * t * t), v + a * t);
                let other = (other_a * (0.5 * t * t), other_a * t);
                PairBarrier::new(own.0, own.1, other.0, other.1, alpha, distance)
            };
            let dt = 1e-5;
            let numeric = (at(dt).value - at(-dt).value) / (2.0 * dt);
            let analytic = at(0.0).rate(a - Vec2::new(0.2, 0.1));
            assert!(
                (numeric - analytic).abs() < 1e-6 * analytic.abs().max(1.0),
                "{numeric} vs {analytic}"
            );
        }
    }

    #[test]
    fn braking_at_the_capacity_from_zero_barrier_stops_at_the_safe_distance() {
        // Closing head-on at 2 m/s with α = 1: h = 0 at d = D + v²/(2α) = 3 m.
        let b = PairBarrier::new(
            Vec2::new(3.0, 0.0),
            Vec2::new(-2.0, 0.0),
            Vec2::zeros(),
            Vec2::zeros(),
            1.0,
            1.0,
        );
        assert!(b.value.abs() < 1e-12);
        // Braking at α (Δa = +1 along n) holds h at zero: ḣ = 0.
        assert!(b.rate(Vec2::new(1.0, 0.0)).abs() < 1e-12);
    }

    #[test]
    fn inside_the_safe_distance_the_barrier_is_negative_and_finite() {
        let b = PairBarrier::new(
            Vec2::new(0.5, 0.0),
            Vec2::zeros(),
            Vec2::zeros(),
            Vec2::zeros(),
            1.0,
            1.0,
        );
        assert!(b.value < 0.0 && b.drift.is_finite());
        let b = PairBarrier::new(
            Vec2::zeros(),
            Vec2::x(),
            Vec2::zeros(),
            Vec2::zeros(),
            1.0,
            1.0,
        );
        assert!(b.value.is_finite() && b.drift.is_finite());
    }
}
