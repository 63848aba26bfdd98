//! An exact solver for the filter's quadratic programs in two variables:
//!
//! ```text
//! minimise ‖x − target‖²  subject to  nₖᵀx ≥ cₖ,  k = 1..K.
//! ```
//!
//! The incremental algorithm of Seidel's small-dimension LP, specialised to a point objective:
//! take the constraints in order; when the optimum x of the first k − 1 violates constraint
//! k, the optimum of the first k lies on k's boundary line (the objective is strictly convex),
//! so it is the target's projection onto that line, clamped to the interval the earlier
//! constraints leave on it. Exact up to rounding, O(K²) in the worst case, no allocation.

use petrel_core::Vec2;

/// The half-plane nᵀx ≥ c.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HalfPlane {
    /// Inward normal n (any non-zero length).
    pub normal: Vec2,
    /// Offset c (units of x times units of n).
    pub offset: f64,
}

impl HalfPlane {
    /// The half-plane nᵀx ≥ c.
    pub const fn new(normal: Vec2, offset: f64) -> Self {
        Self { normal, offset }
    }

    /// nᵀx − c: non-negative inside.
    pub fn slack(&self, x: &Vec2) -> f64 {
        self.normal.dot(x) - self.offset
    }

    /// The same half-plane with a unit normal, or `None` when the normal is zero or not
    /// finite.
    pub fn normalised(&self) -> Option<Self> {
        let norm = self.normal.norm();
        (norm > 0.0 && norm.is_finite() && self.offset.is_finite()).then(|| Self {
            normal: self.normal / norm,
            offset: self.offset / norm,
        })
    }
}

/// The constraints have no common point: `conflict` is the index of the first constraint
/// that cannot be met together with the ones before it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error(
    "the constraints have no common point: constraint {conflict} conflicts with the ones before it"
)]
pub struct Infeasible {
    /// Index of the first constraint that cannot be met with its predecessors.
    pub conflict: usize,
}

/// Slack below which a point counts as inside a half-plane, relative to the problem's scale
/// (the largest |c| and ‖target‖, at least 1).
pub const TOLERANCE: f64 = 1e-12;

/// The point of `planes` (unit normals: see [`HalfPlane::normalised`]) closest to `target`.
///
/// # Errors
/// [`Infeasible`] when the half-planes have no common point.
pub fn closest_point(target: Vec2, planes: &[HalfPlane]) -> Result<Vec2, Infeasible> {
    let scale = planes
        .iter()
        .fold(target.amax().max(1.0), |s, p| s.max(p.offset.abs()));
    let tol = TOLERANCE * scale;
    let mut x = target;
    for (k, plane) in planes.iter().enumerate() {
        if plane.slack(&x) >= -tol {
            continue;
        }
        // The boundary line n·x = c as p0 + s·d.
        let p0 = plane.normal * plane.offset;
        let d = Vec2::new(-plane.normal.y, plane.normal.x);
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        for earlier in &planes[..k] {
            // earlier.n·(p0 + s d) ≥ earlier.c  ⇔  a s ≥ b
            let a = earlier.normal.dot(&d);
            let b = earlier.offset - earlier.normal.dot(&p0);
            if a.abs() <= TOLERANCE {
                // Parallel: the whole line is inside or outside.
                if b > tol {
                    return Err(Infeasible { conflict: k });
                }
            } else if a > 0.0 {
                lo = lo.max(b / a);
            } else {
                hi = hi.min(b / a);
            }
        }
        if lo > hi + tol {
            return Err(Infeasible { conflict: k });
        }
        let s = d.dot(&(target - p0)).clamp(lo, hi.max(lo));
        x = p0 + d * s;
    }
    Ok(x)
}

/// The least-violation answer for constraints that have no common point: the smallest s ≥ 0
/// such that `planes[..hard]` and every plane of `planes[hard..]` loosened by s (nᵀx ≥ c − s)
/// have a common point, found by bisection to a relative 1e-12, and that set's point closest
/// to `target`. `scratch` holds the loosened planes (reused: no allocation once sized).
///
/// # Errors
/// [`Infeasible`] when `planes[..hard]` alone have no common point.
pub fn least_violation(
    target: Vec2,
    planes: &[HalfPlane],
    hard: usize,
    scratch: &mut Vec<HalfPlane>,
) -> Result<(Vec2, f64), Infeasible> {
    let base = closest_point(target, &planes[..hard])?;
    // Loosened by the worst violation at `base`, every plane holds there.
    let mut high = planes[hard..]
        .iter()
        .fold(0.0, |s: f64, p| s.max(-p.slack(&base)));
    let mut best = closest_point_loosened(target, planes, hard, high, scratch).unwrap_or(base);
    let mut low = 0.0;
    for _ in 0..60 {
        if high - low <= 1e-12 * high.max(1e-300) {
            break;
        }
        let mid = 0.5 * (low + high);
        match closest_point_loosened(target, planes, hard, mid, scratch) {
            Ok(x) => {
                high = mid;
                best = x;
            }
            Err(_) => low = mid,
        }
    }
    Ok((best, high))
}

fn closest_point_loosened(
    target: Vec2,
    planes: &[HalfPlane],
    hard: usize,
    by: f64,
    scratch: &mut Vec<HalfPlane>,
) -> Result<Vec2, Infeasible> {
    scratch.clear();
    scratch.extend_from_slice(&planes[..hard]);
    scratch.extend(
        planes[hard..]
            .iter()
            .map(|p| HalfPlane::new(p.normal, p.offset - by)),
    );
    closest_point(target, scratch)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn plane(nx: f64, ny: f64, c: f64) -> HalfPlane {
        HalfPlane::new(Vec2::new(nx, ny), c).normalised().unwrap()
    }

    #[test]
    fn an_inside_target_is_its_own_answer() {
        let x = closest_point(Vec2::new(0.3, -0.2), &[plane(1.0, 0.0, -1.0)]).unwrap();
        assert_eq!(x, Vec2::new(0.3, -0.2));
    }

    #[test]
    fn one_violated_plane_projects_the_target() {
        // x + y ≥ 2 from the origin: (1, 1).
        let x = closest_point(Vec2::zeros(), &[plane(1.0, 1.0, 2.0)]).unwrap();
        assert_relative_eq!(x, Vec2::new(1.0, 1.0), epsilon = 1e-15);
    }

    #[test]
    fn two_planes_meet_at_their_corner() {
        // x ≥ 1 and y ≥ 2 from the origin: the corner (1, 2).
        let planes = [plane(1.0, 0.0, 1.0), plane(0.0, 1.0, 2.0)];
        let x = closest_point(Vec2::zeros(), &planes).unwrap();
        assert_relative_eq!(x, Vec2::new(1.0, 2.0), epsilon = 1e-15);
    }

    #[test]
    fn a_later_plane_moves_the_point_along_an_earlier_one() {
        // y ≥ 1 first gives (5, 1); x ≤ 2 then slides it to (2, 1).
        let planes = [plane(0.0, 1.0, 1.0), plane(-1.0, 0.0, -2.0)];
        let x = closest_point(Vec2::new(5.0, 0.0), &planes).unwrap();
        assert_relative_eq!(x, Vec2::new(2.0, 1.0), epsilon = 1e-15);
    }

    #[test]
    fn the_least_violation_splits_two_opposed_planes() {
        // x ≥ 1 and x ≤ −1 (soft) inside |y| ≤ 1 (hard): loosened by 1 they meet at x = 0.
        let planes = [
            plane(0.0, 1.0, -1.0),
            plane(0.0, -1.0, -1.0),
            plane(1.0, 0.0, 1.0),
            plane(-1.0, 0.0, 1.0),
        ];
        let (x, s) = least_violation(Vec2::new(3.0, 5.0), &planes, 2, &mut Vec::new()).unwrap();
        assert!((s - 1.0).abs() < 1e-9, "{s}");
        assert!(x.x.abs() < 1e-9 && (x.y - 1.0).abs() < 1e-9, "{x:?}");
    }

    #[test]
    fn disjoint_planes_are_infeasible() {
        let planes = [plane(1.0, 0.0, 1.0), plane(-1.0, 0.0, 0.0)];
        assert_eq!(
            closest_point(Vec2::zeros(), &planes),
            Err(Infeasible { conflict: 1 })
        );
        // Three planes whose pairs meet but whose triple does not.
        let planes = [
            plane(1.0, 0.0, 0.0),
            plane(0.0, 1.0, 0.0),
            plane(-1.0, -1.0, 1.0),
        ];
        assert_eq!(
            closest_point(Vec2::zeros(), &planes),
            Err(Infeasible { conflict: 2 })
        );
    }
}
