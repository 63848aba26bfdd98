//! The set of accelerations G·u a vessel can deliver, as the filter's QP sees it: its
//! half-planes (the input limits and the yaw-rate governor), its inscribed disc, the least
//! reach along a direction, and a command brought inside it along its own direction.

use crate::qp::{HalfPlane, closest_point};
use petrel_core::Vec2;
use petrel_formation::InputSet;

/// The radius (m/s²) of the largest disc about 0 inside {G·u : |u_k| ≤ bound_k}: the least
/// distance from 0 to an edge, bound_k / ‖row k of G⁻¹‖ (infinite when both are unlimited;
/// 0 for a singular G).
pub fn inscribed_radius(inputs: &InputSet) -> f64 {
    let Some(inverse) = inputs.input_matrix.try_inverse() else {
        return 0.0;
    };
    (0..2)
        .map(|k| inputs.bound[k] / inverse.row(k).norm())
        .fold(f64::INFINITY, f64::min)
}

/// The least nᵀw over the deliverable set {G·u : |u_k| ≤ bound_k}, a parallelogram:
/// −Σ_k bound_k·|nᵀg_k| for the columns g_k of G (−∞ along an unlimited input).
pub(crate) fn least_along(inputs: &InputSet, n: &Vec2) -> f64 {
    let g = &inputs.input_matrix;
    let reach = |k: usize| {
        let along = (n.x * g[(0, k)] + n.y * g[(1, k)]).abs();
        // An input that does not move along n reaches nothing along it, limited or not.
        if along == 0.0 {
            0.0
        } else {
            inputs.bound[k] * along
        }
    };
    -(reach(0) + reach(1))
}

/// Bounds shrink by this relative amount in the QP, so rounding in G⁻¹ cannot put the
/// filtered input a hair over a limit.
const INSIDE: f64 = 1e-9;

/// The half-planes, with unit normals, of the G·u a vessel may command into `out`: two per
/// limited input of {G·u : |u_k| ≤ bound_k} (none for an unlimited one), and the yaw-rate
/// governor on the yaw moment u₁ = τ_r when the vessel turns at `yaw_rate` (rad/s).
pub(crate) fn input_planes(
    inputs: &InputSet,
    yaw_rate: f64,
    max_yaw_rate: f64,
    out: &mut Vec<HalfPlane>,
) {
    let Some(inverse) = inputs.input_matrix.try_inverse() else {
        return;
    };
    // Row k of G⁻¹ as a unit normal and its length, found once: a row and its negation have
    // one length, so a limit's two planes and the governor share one root and its divisions
    // (the same numbers as normalising each plane on its own).
    let unit = |k: usize| {
        let row = Vec2::new(inverse[(k, 0)], inverse[(k, 1)]);
        let norm = row.norm();
        (norm > 0.0 && norm.is_finite()).then(|| (row / norm, norm))
    };
    let rows = [unit(0), unit(1)];
    for (k, row) in rows.iter().enumerate() {
        let bound = inputs.bound[k] * (1.0 - INSIDE);
        // |rowᵀw| ≤ bound as rowᵀw ≥ −bound and −rowᵀw ≥ −bound.
        if let (true, Some((normal, norm))) = (bound.is_finite(), row) {
            let offset = -bound / norm;
            out.push(HalfPlane::new(*normal, offset));
            out.push(HalfPlane::new(-normal, offset));
        }
    }
    // sign(r)·τ_r ≤ cap: the full moment below r̄/2, none that turns faster at r̄, and above
    // r̄ a moment against the turn (up to 90 % of the bound, so the set never collapses).
    let cap = (2.0 * (max_yaw_rate - yaw_rate.abs()) / max_yaw_rate).clamp(-0.9, 1.0)
        * inputs.bound[1]
        * (1.0 - INSIDE);
    if let (true, Some((normal, norm))) = (yaw_rate != 0.0 && cap.is_finite(), rows[1]) {
        out.push(HalfPlane::new(normal * -yaw_rate.signum(), -cap / norm));
    }
}

/// `target` scaled down to the edge of `planes` along its own direction when 0 is strictly
/// inside them all (as it is but for a yaw rate above `max_yaw_rate`), else the closest point.
pub(crate) fn along_its_direction(target: Vec2, planes: &[HalfPlane]) -> Vec2 {
    if planes.iter().any(|h| h.offset >= 0.0) {
        return closest_point(target, planes).unwrap_or(target);
    }
    // nᵀ(s·target) ≥ c with c < 0 holds for every s ≤ c / nᵀtarget where nᵀtarget < c.
    let scale = planes
        .iter()
        .filter(|h| h.normal.dot(&target) < h.offset)
        .fold(1.0, |s: f64, h| s.min(h.offset / h.normal.dot(&target)));
    target * scale
}

#[cfg(test)]
mod tests {
    use super::*;
    use petrel_core::Mat2;
    use petrel_core::rng::SplitMix64;

    /// The hard set as each plane normalised on its own, as [`HalfPlane::normalised`] does.
    fn planes_one_by_one(inputs: &InputSet, yaw_rate: f64, max_yaw_rate: f64) -> Vec<HalfPlane> {
        let mut out = Vec::new();
        let Some(inverse) = inputs.input_matrix.try_inverse() else {
            return out;
        };
        let row = |k: usize| Vec2::new(inverse[(k, 0)], inverse[(k, 1)]);
        for k in 0..2 {
            let bound = inputs.bound[k] * (1.0 - INSIDE);
            for sign in [1.0, -1.0] {
                if let Some(p) = HalfPlane::new(row(k) * sign, -bound).normalised() {
                    out.push(p);
                }
            }
        }
        let cap = (2.0 * (max_yaw_rate - yaw_rate.abs()) / max_yaw_rate).clamp(-0.9, 1.0)
            * inputs.bound[1]
            * (1.0 - INSIDE);
        if yaw_rate != 0.0 && cap.is_finite() {
            if let Some(p) = HalfPlane::new(row(1) * -yaw_rate.signum(), -cap).normalised() {
                out.push(p);
            }
        }
        out
    }

    /// A USV's box at the hand point, 0.775 m/s² forward and 1.81 m/s² abeam, headed 3° to
    /// starboard of a nominal that asks for 21 m/s² east.
    #[test]
    fn a_saturated_nominal_keeps_its_direction() {
        let heading = -3f64.to_radians();
        let (c, s) = (heading.cos(), heading.sin());
        let inputs = InputSet {
            input_matrix: Mat2::new(0.0387 * c, -0.181 * s, 0.0387 * s, 0.181 * c),
            bound: Vec2::new(20.0, 10.0),
        };
        let mut planes = Vec::new();
        input_planes(&inputs, 0.0, 1.0, &mut planes);
        let nominal = Vec2::new(21.0, -0.16);
        let w = along_its_direction(nominal, &planes);
        assert!(inputs.contains(w), "{w:?} is deliverable");
        assert!(
            w.perp(&nominal).abs() < 1e-12 * nominal.norm() * w.norm(),
            "{w:?}"
        );
        // On the forward limit: as much of the nominal as the surge force gives.
        let u = inputs.input_for(w).unwrap();
        assert!((u.x - 20.0 * (1.0 - INSIDE)).abs() < 1e-9, "{u:?}");
        // The nearest point instead turns it to port: it keeps the whole 0.94 m/s² of the
        // nominal that lies abeam.
        let nearest = closest_point(nominal, &planes).unwrap();
        let lateral = |w: Vec2| -w.x * s + w.y * c;
        assert!(
            lateral(nearest) > 0.9 && lateral(w) < 0.05,
            "{nearest:?} {w:?}"
        );
        // A nominal inside the set is kept as it is.
        assert_eq!(along_its_direction(w * 0.5, &planes), w * 0.5);
        // Turning faster than the governor allows, 0 is outside: the nearest point.
        planes.clear();
        input_planes(&inputs, 1.2, 1.0, &mut planes);
        assert_eq!(
            along_its_direction(nominal, &planes),
            closest_point(nominal, &planes).unwrap()
        );
    }

    #[test]
    fn shared_normalisation_gives_the_planes_bit_for_bit() {
        let mut rng = SplitMix64::new(11);
        let mut planes = Vec::new();
        for case in 0..2000 {
            let entry = |rng: &mut SplitMix64| rng.uniform(-3.0, 3.0);
            let g = Mat2::new(
                entry(&mut rng),
                entry(&mut rng),
                entry(&mut rng),
                entry(&mut rng),
            );
            // Limited, unlimited and singular cases, turning either way or not at all.
            let bound = |rng: &mut SplitMix64| match case % 5 {
                0 => f64::INFINITY,
                _ => rng.uniform(0.1, 30.0),
            };
            let inputs = InputSet {
                input_matrix: if case % 7 == 0 { Mat2::zeros() } else { g },
                bound: Vec2::new(bound(&mut rng), bound(&mut rng)),
            };
            let yaw_rate = [0.0, rng.uniform(-1.5, 1.5)][case % 2];
            planes.clear();
            input_planes(&inputs, yaw_rate, 0.6, &mut planes);
            let expected = planes_one_by_one(&inputs, yaw_rate, 0.6);
            assert_eq!(planes.len(), expected.len(), "case {case}");
            let bits = |p: &HalfPlane| [p.normal.x, p.normal.y, p.offset].map(f64::to_bits);
            for (got, want) in planes.iter().zip(&expected) {
                assert_eq!(bits(got), bits(want), "case {case}");
            }
        }
    }
}
