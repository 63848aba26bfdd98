//! Static obstacles in the horizontal plane: islands (circles) and piers or banks (convex
//! polygons). What a vessel needs of one is the nearest point of its boundary, the signed
//! distance to it, and the clearance to a hull footprint.

use crate::Vec2;
use crate::footprint::{Footprint, segment_distance};

/// A static obstacle (m).
#[derive(Debug, Clone, PartialEq)]
pub enum Obstacle {
    /// The disc of `radius` about `centre`.
    Circle {
        /// Centre.
        centre: Vec2,
        /// Radius.
        radius: f64,
    },
    /// A convex polygon, vertices counter-clockwise (see [`Obstacle::polygon`]).
    Polygon {
        /// The vertices, counter-clockwise.
        vertices: Vec<Vec2>,
    },
}

/// An obstacle that cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ObstacleError {
    /// A coordinate or the radius is not finite, or the radius is not positive.
    #[error("{field} must be finite{}, got {value}", if *field == "radius" { " and positive" } else { "" })]
    Invalid {
        /// The field ("center", "radius", "vertices").
        field: &'static str,
        /// The value at fault.
        value: f64,
    },
    /// Fewer than three vertices.
    #[error("a polygon needs at least 3 vertices, got {0}")]
    TooFewVertices(usize),
    /// Vertex `index` turns the other way, or repeats: the polygon is not strictly convex.
    #[error("the polygon is not convex at vertex {index} ({x}, {y})")]
    NotConvex {
        /// The vertex (from 0).
        index: usize,
        /// Its x (m).
        x: f64,
        /// Its y (m).
        y: f64,
    },
}

impl ObstacleError {
    /// The field at fault.
    pub fn field(&self) -> &'static str {
        match self {
            Self::Invalid { field, .. } => field,
            Self::TooFewVertices(_) | Self::NotConvex { .. } => "vertices",
        }
    }
}

impl Obstacle {
    /// A circle.
    ///
    /// # Errors
    /// A non-finite centre or a radius that is not positive and finite.
    pub fn circle(centre: Vec2, radius: f64) -> Result<Self, ObstacleError> {
        if let Some(&value) = centre.iter().find(|v| !v.is_finite()) {
            return Err(ObstacleError::Invalid {
                field: "center",
                value,
            });
        }
        if !(radius > 0.0 && radius.is_finite()) {
            return Err(ObstacleError::Invalid {
                field: "radius",
                value: radius,
            });
        }
        Ok(Self::Circle { centre, radius })
    }

    /// A strictly convex polygon from its vertices in either order (kept counter-clockwise).
    ///
    /// # Errors
    /// Fewer than three vertices, a non-finite coordinate, or a vertex where the boundary
    /// turns the other way or does not turn (collinear or repeated vertices).
    pub fn polygon(mut vertices: Vec<Vec2>) -> Result<Self, ObstacleError> {
        if let Some(&value) = vertices.iter().flatten().find(|v| !v.is_finite()) {
            return Err(ObstacleError::Invalid {
                field: "vertices",
                value,
            });
        }
        let n = vertices.len();
        if n < 3 {
            return Err(ObstacleError::TooFewVertices(n));
        }
        let turn = |v: &[Vec2], k: usize| {
            let (a, b, c) = (v[(k + n - 1) % n], v[k], v[(k + 1) % n]);
            (b - a).perp(&(c - b))
        };
        let area: f64 = (0..n)
            .map(|k| vertices[k].perp(&vertices[(k + 1) % n]))
            .sum();
        if area < 0.0 {
            vertices.reverse();
        }
        if let Some(index) = (0..n).find(|&k| turn(&vertices, k) <= 0.0) {
            let original = if area < 0.0 { n - 1 - index } else { index };
            return Err(ObstacleError::NotConvex {
                index: original,
                x: vertices[index].x,
                y: vertices[index].y,
            });
        }
        Ok(Self::Polygon { vertices })
    }

    /// The nearest point of the boundary to `p`, and the signed distance to it (m):
    /// positive outside, negative inside.
    pub fn nearest(&self, p: &Vec2) -> (Vec2, f64) {
        match self {
            Self::Circle { centre, radius } => {
                let r = p - centre;
                let d = r.norm();
                let out = if d > 0.0 { r / d } else { Vec2::x() };
                (centre + out * *radius, d - radius)
            }
            Self::Polygon { vertices } => {
                let n = vertices.len();
                let mut best = (vertices[0], f64::INFINITY);
                let mut inside = true;
                for k in 0..n {
                    let (a, b) = (vertices[k], vertices[(k + 1) % n]);
                    inside &= (b - a).perp(&(p - a)) > 0.0;
                    let ab = b - a;
                    let s = ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0);
                    let q = a + ab * s;
                    let d = (p - q).norm();
                    if d < best.1 {
                        best = (q, d);
                    }
                }
                if inside { (best.0, -best.1) } else { best }
            }
        }
    }

    /// The signed clearance to the footprint `hull` (m): the distance when apart, ≤ 0 exactly
    /// when they overlap or touch (minus the depth of the overlap for a circle; for a polygon,
    /// minus the least distance that separates it from the hull's axis or box, less the
    /// capsule's radius).
    pub fn clearance(&self, hull: &Footprint) -> f64 {
        match self {
            Self::Circle { centre, radius } => hull.clearance(&Footprint::Capsule {
                a: *centre,
                b: *centre,
                radius: *radius,
            }),
            Self::Polygon { vertices } => match *hull {
                Footprint::Capsule { a, b, radius } => {
                    polygon_clearance(vertices, &[a, b]) - radius
                }
                Footprint::Box { centre, axis, half } => {
                    let (u, v) = (axis * half.x, Vec2::new(-axis.y, axis.x) * half.y);
                    let corners = [
                        centre + u + v,
                        centre - u + v,
                        centre - u - v,
                        centre + u - v,
                    ];
                    polygon_clearance(vertices, &corners)
                }
            },
        }
    }
}

/// Signed clearance between the convex polygon `p` and the convex hull of `q` (a segment or
/// a polygon, counter-clockwise): apart, the least distance between their edges; overlapping,
/// minus the shortest push along an edge normal that separates them (separating axes).
fn polygon_clearance(p: &[Vec2], q: &[Vec2]) -> f64 {
    let span = |v: &[Vec2], axis: &Vec2| {
        v.iter()
            .map(|c| c.dot(axis))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
                (lo.min(x), hi.max(x))
            })
    };
    let mut depth = f64::INFINITY;
    for (a, b) in edges(p).chain(edges(q)) {
        let axis = Vec2::new(a.y - b.y, b.x - a.x).normalize();
        let ((lp, hp), (lq, hq)) = (span(p, &axis), span(q, &axis));
        if hp < lq || hq < lp {
            return edges(p)
                .flat_map(|(a, b)| edges(q).map(move |(c, d)| segment_distance(&a, &b, &c, &d)))
                .fold(f64::INFINITY, f64::min);
        }
        // The shortest push along this axis that separates them.
        depth = depth.min((hp - lq).min(hq - lp));
    }
    -depth
}

/// The edges of a closed polygon, or the one edge of a segment.
fn edges(v: &[Vec2]) -> impl Iterator<Item = (Vec2, Vec2)> + '_ {
    let n = v.len();
    (0..if n == 2 { 1 } else { n }).map(move |k| (v[k], v[(k + 1) % n]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn square() -> Obstacle {
        Obstacle::polygon(vec![
            Vec2::new(0.0, 0.0),
            Vec2::new(0.0, 2.0),
            Vec2::new(2.0, 2.0),
            Vec2::new(2.0, 0.0),
        ])
        .unwrap()
    }

    #[test]
    fn nearest_points_of_a_circle_and_a_polygon_inside_and_out() {
        let c = Obstacle::circle(Vec2::new(1.0, 1.0), 2.0).unwrap();
        let (q, d) = c.nearest(&Vec2::new(5.0, 1.0));
        assert_relative_eq!(q, Vec2::new(3.0, 1.0));
        assert_relative_eq!(d, 2.0);
        assert_relative_eq!(c.nearest(&Vec2::new(1.0, 0.5)).1, -1.5);
        // Given clockwise, kept counter-clockwise.
        let s = square();
        let (q, d) = s.nearest(&Vec2::new(3.0, 3.0));
        assert_relative_eq!(q, Vec2::new(2.0, 2.0));
        assert_relative_eq!(d, 2f64.sqrt());
        let (q, d) = s.nearest(&Vec2::new(1.0, 0.5));
        assert_relative_eq!(q, Vec2::new(1.0, 0.0));
        assert_relative_eq!(d, -0.5);
        assert_relative_eq!(s.nearest(&Vec2::new(-1.0, 1.0)).1, 1.0);
    }

    #[test]
    fn clearance_to_hulls_apart_touching_and_overlapping() {
        let s = square();
        // A capsule along x, 0.1 wide, its axis from 3 to 4 at y = 1: 1 m from the side.
        let hull = Footprint::Capsule {
            a: Vec2::new(3.0, 1.0),
            b: Vec2::new(4.0, 1.0),
            radius: 0.05,
        };
        assert_relative_eq!(s.clearance(&hull), 0.95, epsilon = 1e-12);
        // Its end 0.3 m inside the square: overlapping by 0.3 + the radius.
        let inside = Footprint::Capsule {
            a: Vec2::new(1.7, 1.0),
            b: Vec2::new(4.0, 1.0),
            radius: 0.05,
        };
        assert_relative_eq!(s.clearance(&inside), -0.35, epsilon = 1e-12);
        // A box whose side lies on the square's: touching.
        let touching = Footprint::Box {
            centre: Vec2::new(2.5, 1.0),
            axis: Vec2::x(),
            half: Vec2::new(0.5, 0.1),
        };
        assert_relative_eq!(s.clearance(&touching), 0.0, epsilon = 1e-12);
        let c = Obstacle::circle(Vec2::new(0.0, 0.0), 1.0).unwrap();
        assert_relative_eq!(c.clearance(&hull), 10f64.sqrt() - 1.05, epsilon = 1e-12);
    }

    #[test]
    fn bad_obstacles_name_the_field() {
        assert_eq!(
            Obstacle::circle(Vec2::new(0.0, f64::NAN), 1.0)
                .unwrap_err()
                .field(),
            "center"
        );
        assert_eq!(
            Obstacle::circle(Vec2::zeros(), -1.0).unwrap_err().field(),
            "radius"
        );
        assert_eq!(
            Obstacle::polygon(vec![Vec2::zeros(), Vec2::x()]).unwrap_err(),
            ObstacleError::TooFewVertices(2)
        );
        // A dart: vertex 2 turns the wrong way.
        let dart = vec![
            Vec2::new(0.0, 0.0),
            Vec2::new(2.0, 0.0),
            Vec2::new(1.0, 0.5),
            Vec2::new(1.0, 2.0),
        ];
        assert!(matches!(
            Obstacle::polygon(dart).unwrap_err(),
            ObstacleError::NotConvex { index: 2, .. }
        ));
    }

    #[test]
    fn a_point_on_the_boundary_is_at_distance_zero() {
        let s = square();
        assert_relative_eq!(s.nearest(&Vec2::new(2.0, 1.0)).1, 0.0);
        let c = Obstacle::circle(Vec2::zeros(), 1.0).unwrap();
        assert_relative_eq!(c.nearest(&Vec2::new(0.0, -1.0)).1, 0.0);
    }
}
