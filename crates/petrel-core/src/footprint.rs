//! Hull footprints in the horizontal plane and the signed clearance between two of them.
//!
//! A footprint is a capsule (a segment swept by a disc: a slender hull with round ends) or an
//! oriented box (a rectangle). [`Footprint::clearance`] is exact: the distance between the two
//! shapes when they are apart, zero when they touch, and negative when they overlap (minus
//! the depth of the overlap for two boxes and for capsules whose axes do not cross; some
//! negative value otherwise).

use crate::Vec2;

/// A footprint in the x-y plane (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Footprint {
    /// The points within `radius` of the segment from `a` to `b`.
    Capsule {
        /// One end of the axis.
        a: Vec2,
        /// The other end.
        b: Vec2,
        /// Half the width.
        radius: f64,
    },
    /// The rectangle with centre `centre`, half-sides `half` along the unit `axis` and across
    /// it.
    Box {
        /// Centre.
        centre: Vec2,
        /// Unit vector along the first side (a hull's bow).
        axis: Vec2,
        /// Half-length along `axis` and half-width across it.
        half: Vec2,
    },
}

impl Footprint {
    /// The capsule of a hull `length` long and `beam` wide (m), centred at `centre` with its
    /// bow along the unit vector `bow`: an axis of length − beam and a radius of beam / 2.
    pub fn capsule(centre: Vec2, bow: Vec2, length: f64, beam: f64) -> Self {
        let half_axis = bow * (0.5 * (length - beam).max(0.0));
        Self::Capsule {
            a: centre - half_axis,
            b: centre + half_axis,
            radius: 0.5 * beam,
        }
    }

    /// The box of a hull `length` long and `beam` wide (m), centred at `centre` with its bow
    /// along the unit vector `bow`.
    pub fn rectangle(centre: Vec2, bow: Vec2, length: f64, beam: f64) -> Self {
        Self::Box {
            centre,
            axis: bow,
            half: Vec2::new(0.5 * length, 0.5 * beam),
        }
    }

    /// Whether the point `p` is inside or on the footprint.
    pub fn contains(&self, p: &Vec2) -> bool {
        match *self {
            Self::Capsule { a, b, radius } => point_segment_distance(p, &a, &b) <= radius,
            Self::Box { centre, axis, half } => {
                let r = p - centre;
                let across = Vec2::new(-axis.y, axis.x);
                r.dot(&axis).abs() <= half.x && r.dot(&across).abs() <= half.y
            }
        }
    }

    /// The signed clearance to `other` (m): their distance when apart, ≤ 0 exactly when they
    /// overlap or touch. Symmetric.
    pub fn clearance(&self, other: &Self) -> f64 {
        match (*self, *other) {
            (
                Self::Capsule { a, b, radius },
                Self::Capsule {
                    a: c,
                    b: d,
                    radius: r,
                },
            ) => segment_distance(&a, &b, &c, &d) - radius - r,
            (Self::Capsule { a, b, radius }, Self::Box { .. }) => {
                segment_box_distance(&a, &b, other) - radius
            }
            (Self::Box { .. }, Self::Capsule { a, b, radius }) => {
                segment_box_distance(&a, &b, self) - radius
            }
            (Self::Box { .. }, Self::Box { .. }) => box_clearance(self, other),
        }
    }
}

/// Distance from `p` to the segment `a`–`b` (m).
pub fn point_segment_distance(p: &Vec2, a: &Vec2, b: &Vec2) -> f64 {
    let ab = b - a;
    let len2 = ab.norm_squared();
    let s = if len2 > 0.0 {
        ((p - a).dot(&ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + ab * s)).norm()
}

/// The cross product of `b − a` and `c − a`: positive when `c` is to the left of `a`→`b`.
fn orient(a: &Vec2, b: &Vec2, c: &Vec2) -> f64 {
    (b - a).perp(&(c - a))
}

/// Whether the segments `a`–`b` and `c`–`d` have a common point.
fn segments_cross(a: &Vec2, b: &Vec2, c: &Vec2, d: &Vec2) -> bool {
    let (o1, o2) = (orient(a, b, c), orient(a, b, d));
    let (o3, o4) = (orient(c, d, a), orient(c, d, b));
    if o1 * o2 < 0.0 && o3 * o4 < 0.0 {
        return true;
    }
    // Touching or collinear: an end lies on the other segment.
    let on =
        |p: &Vec2, q: &Vec2, r: &Vec2, o: f64| o == 0.0 && point_segment_distance(r, p, q) == 0.0;
    on(a, b, c, o1) || on(a, b, d, o2) || on(c, d, a, o3) || on(c, d, b, o4)
}

/// Distance between the segments `a`–`b` and `c`–`d` (m): zero when they cross, else the
/// least distance from an end of one to the other (in the plane, where the nearest points of
/// two segments that do not cross include an end).
pub fn segment_distance(a: &Vec2, b: &Vec2, c: &Vec2, d: &Vec2) -> f64 {
    if segments_cross(a, b, c, d) {
        return 0.0;
    }
    point_segment_distance(a, c, d)
        .min(point_segment_distance(b, c, d))
        .min(point_segment_distance(c, a, b))
        .min(point_segment_distance(d, a, b))
}

/// A box's four corners, counter-clockwise.
fn corners(centre: &Vec2, axis: &Vec2, half: &Vec2) -> [Vec2; 4] {
    let (u, v) = (axis * half.x, Vec2::new(-axis.y, axis.x) * half.y);
    [
        centre + u + v,
        centre - u + v,
        centre - u - v,
        centre + u - v,
    ]
}

/// Distance from the segment `a`–`b` to a box (m): zero when the segment meets it.
fn segment_box_distance(a: &Vec2, b: &Vec2, rectangle: &Footprint) -> f64 {
    let Footprint::Box { centre, axis, half } = rectangle else {
        unreachable!("a box")
    };
    if rectangle.contains(a) || rectangle.contains(b) {
        return 0.0;
    }
    let k = corners(centre, axis, half);
    (0..4)
        .map(|e| segment_distance(a, b, &k[e], &k[(e + 1) % 4]))
        .fold(f64::INFINITY, f64::min)
}

/// Signed clearance of two boxes: apart, the least distance between their edges; overlapping,
/// minus the least overlap of their projections on the four side normals (the separating
/// axis theorem: for two convex polygons that depth is the overlap's).
fn box_clearance(p: &Footprint, q: &Footprint) -> f64 {
    let corners_of = |f: &Footprint| match f {
        Footprint::Box { centre, axis, half } => corners(centre, axis, half),
        Footprint::Capsule { .. } => unreachable!("boxes only"),
    };
    let (kp, kq) = (corners_of(p), corners_of(q));
    let span = |k: &[Vec2; 4], n: &Vec2| {
        k.iter()
            .map(|c| c.dot(n))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
                (lo.min(x), hi.max(x))
            })
    };
    let mut depth = f64::INFINITY;
    for n in [kp[0] - kp[1], kp[1] - kp[2], kq[0] - kq[1], kq[1] - kq[2]] {
        let n = n.normalize();
        let ((lp, hp), (lq, hq)) = (span(&kp, &n), span(&kq, &n));
        let overlap = hp.min(hq) - lp.max(lq);
        if overlap < 0.0 {
            // Separated: the nearest points lie on two edges.
            let edge = |k: &[Vec2; 4], e: usize| (k[e], k[(e + 1) % 4]);
            return (0..16)
                .map(|m| {
                    let ((a, b), (c, d)) = (edge(&kp, m / 4), edge(&kq, m % 4));
                    segment_distance(&a, &b, &c, &d)
                })
                .fold(f64::INFINITY, f64::min);
        }
        depth = depth.min(overlap);
    }
    -depth
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    const X: Vec2 = Vec2::new(1.0, 0.0);
    const Y: Vec2 = Vec2::new(0.0, 1.0);

    fn capsule(x: f64, y: f64, bow: Vec2) -> Footprint {
        // A CyberShip II hull: 1.255 m by 0.29 m.
        Footprint::capsule(Vec2::new(x, y), bow, 1.255, 0.29)
    }

    fn rectangle(x: f64, y: f64, bow: Vec2) -> Footprint {
        Footprint::rectangle(Vec2::new(x, y), bow, 1.255, 0.29)
    }

    /// Side by side, 1 m between the axes: 1 − 0.29 between the sides.
    #[test]
    fn parallel_hulls() {
        let (p, q) = (capsule(0.0, 0.0, X), capsule(0.3, 1.0, X));
        assert_relative_eq!(p.clearance(&q), 0.71, epsilon = 1e-12);
        let (p, q) = (rectangle(0.0, 0.0, X), rectangle(0.3, 1.0, X));
        assert_relative_eq!(p.clearance(&q), 0.71, epsilon = 1e-12);
    }

    /// One across the other's bow, 2 m ahead of its centre: the bow tip (0.6275 m out) and
    /// the side (0.145 m off the other's axis) leave 2 − 0.6275 − 0.145.
    #[test]
    fn crossing_at_right_angles() {
        let (p, q) = (capsule(0.0, 0.0, X), capsule(2.0, 0.0, Y));
        assert_relative_eq!(p.clearance(&q), 2.0 - 0.6275 - 0.145, epsilon = 1e-12);
        let (p, q) = (rectangle(0.0, 0.0, X), rectangle(2.0, 0.0, Y));
        assert_relative_eq!(p.clearance(&q), 2.0 - 0.6275 - 0.145, epsilon = 1e-12);
    }

    /// The bow tip of one on the other's side: touching, clearance 0.
    #[test]
    fn touching_tip_to_side() {
        let (p, q) = (capsule(0.0, 0.0, X), capsule(0.6275 + 0.145, 0.0, Y));
        assert_relative_eq!(p.clearance(&q), 0.0, epsilon = 1e-12);
        let (p, q) = (rectangle(0.0, 0.0, X), rectangle(0.6275 + 0.145, 0.3, Y));
        assert_relative_eq!(p.clearance(&q), 0.0, epsilon = 1e-12);
    }

    /// Side by side 0.2 m apart between the axes: overlapping by 0.09 m.
    #[test]
    fn overlapping() {
        let (p, q) = (capsule(0.0, 0.0, X), capsule(0.1, 0.2, X));
        assert_relative_eq!(p.clearance(&q), -0.09, epsilon = 1e-12);
        let (p, q) = (rectangle(0.0, 0.0, X), rectangle(0.1, 0.2, X));
        assert_relative_eq!(p.clearance(&q), -0.09, epsilon = 1e-12);
        // A capsule's axis through a box: overlapping by at least the radius.
        let (p, q) = (capsule(0.0, 0.0, X), rectangle(0.5, 0.0, Y));
        assert!(p.clearance(&q) <= -0.145);
    }

    /// Segments that cross, touch at an end, are collinear or degenerate.
    #[test]
    fn segment_cases() {
        let o = Vec2::zeros();
        assert_relative_eq!(
            segment_distance(&o, &X, &Vec2::new(0.5, -1.0), &Vec2::new(0.5, 1.0)),
            0.0
        );
        assert_relative_eq!(segment_distance(&o, &X, &X, &Vec2::new(2.0, 3.0)), 0.0);
        assert_relative_eq!(
            segment_distance(&o, &X, &Vec2::new(2.0, 0.0), &Vec2::new(3.0, 0.0)),
            1.0
        );
        assert_relative_eq!(segment_distance(&o, &o, &Y, &Y), 1.0);
    }
}
