//! Collision episodes: the start, end and depth of each pair's time in contact.

use super::Collision;
use std::collections::BTreeMap;

/// Collision episodes by pair under one criterion: a pair is inside while its value (a
/// distance or a clearance) is at most a threshold.
#[derive(Debug, Clone, Default, PartialEq)]
pub(super) struct Episodes {
    /// Open episodes by pair, and the last sample time each was seen inside.
    open: BTreeMap<(usize, usize), (Collision, f64)>,
    closed: Vec<Collision>,
}

impl Episodes {
    /// Pair (i, j) at `value` at time `t`, inside at or below `threshold`.
    pub(super) fn sample(
        &mut self,
        t: f64,
        (i, j): (usize, usize),
        (value, threshold): (f64, f64),
        names: &[String],
    ) {
        if value > threshold {
            return;
        }
        let (c, last) = self.open.entry((i, j)).or_insert_with(|| {
            (
                Collision {
                    pair: [names[i].clone(), names[j].clone()],
                    start_s: t,
                    end_s: t,
                    min_distance_m: value,
                    depth_m: 0.0,
                },
                t,
            )
        });
        c.end_s = t;
        *last = t;
        c.min_distance_m = c.min_distance_m.min(value);
        c.depth_m = threshold - c.min_distance_m;
    }

    /// Closes the episodes of pairs not seen inside at time `t`.
    pub(super) fn end_sample(&mut self, t: f64) {
        let ended: Vec<(usize, usize)> = self
            .open
            .iter()
            .filter(|(_, (_, last))| *last < t)
            .map(|(k, _)| *k)
            .collect();
        for k in ended {
            if let Some((c, _)) = self.open.remove(&k) {
                self.closed.push(c);
            }
        }
    }

    /// How many episodes there have been, ended or not.
    pub(super) fn count(&self) -> usize {
        self.open.len() + self.closed.len()
    }

    /// Every episode, in order of start.
    pub(super) fn all(&self) -> Vec<Collision> {
        let mut all: Vec<Collision> = self
            .closed
            .iter()
            .cloned()
            .chain(self.open.values().map(|(c, _)| c.clone()))
            .collect();
        all.sort_by(|a, b| {
            a.start_s
                .total_cmp(&b.start_s)
                .then_with(|| a.pair.cmp(&b.pair))
        });
        all
    }
}
