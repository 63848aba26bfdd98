//! `[[obstacles]]`: static islands (circles) and piers or banks (convex polygons). The team's
//! avoidance law and safety filter see the nearest point of each
//! (`FormationController::set_obstacles`); the recorder judges each USV's hull against them.

use petrel_core::Vec2;
use petrel_core::obstacle::{Obstacle, ObstacleError};
use serde::Deserialize;

/// One `[[obstacles]]` entry.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ObstacleSpec {
    /// `kind = "circle"`: an island.
    Circle {
        /// Display name (unique). Default `Obstacle<k>`, k from 1.
        #[serde(default)]
        name: String,
        /// Centre [x, y] (m).
        center: [f64; 2],
        /// Radius (m).
        radius: f64,
    },
    /// `kind = "polygon"`: a convex polygon, vertices [[x, y], …] (m) in either order.
    Polygon {
        /// Display name (unique). Default `Obstacle<k>`.
        #[serde(default)]
        name: String,
        /// The vertices (m).
        vertices: Vec<[f64; 2]>,
    },
}

impl ObstacleSpec {
    /// The name given, if any.
    pub fn given_name(&self) -> &str {
        match self {
            Self::Circle { name, .. } | Self::Polygon { name, .. } => name,
        }
    }

    /// The obstacle.
    ///
    /// # Errors
    /// A bad centre, radius or vertex, naming the field.
    pub fn build(&self) -> Result<Obstacle, ObstacleError> {
        match self {
            Self::Circle { center, radius, .. } => {
                Obstacle::circle(Vec2::new(center[0], center[1]), *radius)
            }
            Self::Polygon { vertices, .. } => {
                Obstacle::polygon(vertices.iter().map(|v| Vec2::new(v[0], v[1])).collect())
            }
        }
    }
}

/// The display name of obstacle `k` (from 0).
pub fn name(spec: &ObstacleSpec, k: usize) -> String {
    match spec.given_name() {
        "" => format!("Obstacle{}", k + 1),
        given => given.to_string(),
    }
}
