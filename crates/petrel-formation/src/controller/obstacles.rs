//! The slide along an obstacle's boundary that keeps a vessel whose slot lies behind one
//! from stalling. The avoidance law and the safety filter take the obstacles as an input of
//! their own.

use crate::types::AgentMeasurement;
use petrel_core::Vec2;
use petrel_core::obstacle::Obstacle;

/// A direction within about 6° of the boundary's normal does not pick a side to slide to.
const SLIDE_DEGENERATE: f64 = 0.1;

/// For a USV at `m` whose law without avoidance asks for `tracking` (G·u), the part of it
/// that pushes into a nearby obstacle, turned along the obstacle's boundary: added to the
/// nominal, a vessel whose slot lies behind an obstacle slides around it instead of
/// stalling where the push and the repulsion balance (the local minimum of potential
/// fields). It slides toward its slot (the leader's position plus `offset`); when the
/// slot is straight behind the obstacle, toward the leader; when that too is straight
/// behind, to starboard. The turned part grows from nothing at `range` (the avoidance law's
/// or the filter's, the larger) to all of it at half of it (`docs/safety.md`).
pub(super) fn slide(
    obstacles: &[Obstacle],
    range: f64,
    m: &AgentMeasurement,
    tracking: Vec2,
    leader: &Vec2,
    offset: &Vec2,
) -> Vec2 {
    let mut out = Vec2::zeros();
    for obstacle in obstacles {
        let (point, distance) = obstacle.nearest(&m.position);
        if distance >= range {
            continue;
        }
        // Outward normal (inside, the nearest boundary point is outward).
        let normal = if distance > 0.0 {
            (m.position - point) / distance
        } else {
            (point - m.position) / (-distance).max(f64::MIN_POSITIVE)
        };
        let push = -normal.dot(&tracking);
        if push <= 0.0 {
            continue;
        }
        let tangent = Vec2::new(-normal.y, normal.x);
        let starboard = Vec2::new(m.heading.sin(), -m.heading.cos());
        let side = [leader + offset - m.position, leader - m.position, starboard]
            .into_iter()
            .map(|toward| tangent.dot(&toward) / toward.norm().max(f64::MIN_POSITIVE))
            .find(|c| c.abs() > SLIDE_DEGENERATE)
            .map_or(1.0, f64::signum);
        let weight = (2.0 * (range - distance) / range).min(1.0);
        out += tangent * (side * push * weight);
    }
    out
}
