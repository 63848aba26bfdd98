//! A vessel's hull footprint: its shape, length and beam, placed at the hull's centre and
//! heading. The default is CyberShip II, 1.255 m long and 0.29 m wide (`docs/hulls.md`).

use crate::disturbance::SinCos;
use crate::error::VehicleError;
use petrel_core::Vec2;
use petrel_core::footprint::Footprint;
use petrel_core::param::positive;

/// The outline of a hull seen from above.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "snake_case")
)]
pub enum HullShape {
    /// A rectangle with semicircular ends of diameter `beam`: a slender hull. Default.
    #[default]
    Capsule,
    /// A rectangle `length` by `beam`: the hull's bounding box.
    Box,
}

/// A hull's footprint. `Default` is CyberShip II: a capsule 1.255 m by 0.29 m.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
pub struct Hull {
    /// The outline. Default `capsule`.
    pub shape: HullShape,
    /// Length overall (m). Default 1.255.
    pub length: f64,
    /// Beam, the greatest width (m); at most the length. Default 0.29.
    pub beam: f64,
}

impl Default for Hull {
    fn default() -> Self {
        Self {
            shape: HullShape::Capsule,
            length: 1.255,
            beam: 0.29,
        }
    }
}

impl Hull {
    /// Checks the dimensions: positive and finite, the beam at most the length.
    ///
    /// # Errors
    /// The first violated rule, naming the field and its value.
    pub fn validate(&self) -> Result<(), VehicleError> {
        positive(&[("length", self.length), ("beam", self.beam)])?;
        if self.beam > self.length {
            return Err(VehicleError::BeamExceedsLength {
                beam: self.beam,
                length: self.length,
            });
        }
        Ok(())
    }

    /// The footprint of the hull centred at `centre` (m) with heading `heading` (rad, CCW
    /// from +x).
    pub fn footprint(&self, centre: Vec2, heading: f64) -> Footprint {
        self.footprint_at(centre, SinCos::new(heading))
    }

    /// [`Self::footprint`] from the heading's sine and cosine.
    pub fn footprint_at(&self, centre: Vec2, heading: SinCos) -> Footprint {
        let bow = Vec2::new(heading.cos, heading.sin);
        match self.shape {
            HullShape::Capsule => Footprint::capsule(centre, bow, self.length, self.beam),
            HullShape::Box => Footprint::rectangle(centre, bow, self.length, self.beam),
        }
    }

    /// The farthest the footprint reaches from a point on its axis `l` (m) ahead of the
    /// centre, such as the hand point (7): whatever the heading, the hull lies within this
    /// distance of that point (m). |l| + length/2 for a capsule (its far end), and the far
    /// corner for a box.
    pub fn reach(&self, l: f64) -> f64 {
        let along = l.abs() + 0.5 * self.length;
        match self.shape {
            HullShape::Capsule => along,
            HullShape::Box => along.hypot(0.5 * self.beam),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every point of the footprint lies within `reach` of the hand point, and some point is
    /// at that distance (the stern end, or a stern corner).
    #[test]
    fn the_reach_bounds_the_footprint_from_the_hand_point() {
        for shape in [HullShape::Capsule, HullShape::Box] {
            let hull = Hull {
                shape,
                ..Hull::default()
            };
            let (centre, heading, l) = (Vec2::new(1.0, -2.0), 0.7_f64, 0.5);
            let hand = centre + Vec2::new(heading.cos(), heading.sin()) * l;
            let f = hull.footprint(centre, heading);
            let reach = hull.reach(l);
            let mut farthest: f64 = 0.0;
            for i in 0..=200 {
                for j in 0..=200 {
                    let p =
                        centre + Vec2::new(f64::from(i) / 100.0 - 1.0, f64::from(j) / 100.0 - 1.0);
                    if f.contains(&p) {
                        farthest = farthest.max((p - hand).norm());
                    }
                }
            }
            assert!(farthest <= reach + 1e-12, "{shape:?}: {farthest} > {reach}");
            assert!(farthest >= reach - 0.02, "{shape:?}: {farthest} ≪ {reach}");
        }
    }

    #[test]
    fn a_beam_wider_than_the_length_is_refused() {
        let hull = Hull {
            beam: 2.0,
            ..Hull::default()
        };
        assert_eq!(hull.validate().unwrap_err().field(), "beam");
        let hull = Hull {
            length: f64::NAN,
            ..Hull::default()
        };
        assert_eq!(hull.validate().unwrap_err().field(), "length");
    }
}
