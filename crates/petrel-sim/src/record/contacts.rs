//! Contacts: every pair's hull clearance within reach of touching, each USV hull's clearance
//! to the obstacles, and the start and end of each contact.

use super::pairs::PAIRS_PER_TASK;
use super::{Detail, Event, EventKind, Recording, clearance_between};
use petrel_apf::VesselState;
use petrel_core::Vec2;
use rayon::prelude::*;

impl Recording {
    /// Each USV hull's clearance to each obstacle (numbered from `first_obstacle`): metrics,
    /// the nearest one's time series, and contact events.
    pub(super) fn examine_obstacles(&mut self, t: f64, first_obstacle: usize) {
        let full = self.detail == Detail::Full;
        for i in 0..self.names.len() {
            let Some(footprint) = self.footprints[i] else {
                continue;
            };
            let mut nearest = f64::INFINITY;
            for k in 0..self.obstacles.len() {
                let obstacle = &self.obstacles[k];
                let clearance = obstacle.clearance(&footprint);
                nearest = nearest.min(clearance);
                self.metrics.obstacle(t, i, first_obstacle + k, clearance);
                if !full {
                    continue;
                }
                let touching = self.aground.binary_search(&(i, k));
                let kind = match (clearance <= 0.0, touching) {
                    (true, Err(at)) => {
                        self.aground.insert(at, (i, k));
                        EventKind::ObstacleContact
                    }
                    (false, Ok(at)) => {
                        self.aground.remove(at);
                        EventKind::ObstacleClear
                    }
                    _ => continue,
                };
                // The report of the nearest shore point, as the avoidance law sees it.
                let own = self.states[i];
                let (point, _) = self.obstacles[k].nearest(&own.position);
                let shore = VesselState::new(point, Vec2::zeros(), own.heading);
                let r = self.rings.judge(&own, &shore);
                self.events
                    .push(Event::new(kind, t, (i, first_obstacle + k), &r, clearance));
            }
            if full && !self.obstacles.is_empty() {
                self.obstacle_clearances.push(nearest);
            }
        }
    }

    /// The hull clearance of every pair in `near` for the metrics, and with
    /// [`Detail::Full`] the start and end of each contact for the event log.
    pub(super) fn examine_hulls(&mut self, t: f64) {
        let full = self.detail == Detail::Full;
        self.touching_now.clear();
        let ahead = &mut self.ahead;
        ahead.near_clearances.clear();
        if ahead.parallel {
            let (near, footprints) = (&self.near, &self.footprints);
            let each = (near.par_iter().with_min_len(PAIRS_PER_TASK))
                .map(|&(i, j)| clearance_between(footprints, i, j));
            ahead.near_clearances.par_extend(each);
        }
        for k in 0..self.near.len() {
            let (i, j) = self.near[k];
            let clearance = match self.ahead.near_clearances.get(k) {
                Some(&c) => c,
                None => self.clearance(i, j),
            };
            self.metrics.hulls(t, i, j, clearance);
            if full && clearance <= 0.0 {
                self.touching_now.push((i, j));
                if self.touching.binary_search(&(i, j)).is_err() {
                    self.hull_event(EventKind::HullContact, t, (i, j));
                }
            }
        }
        if full {
            for k in 0..self.touching.len() {
                let pair = self.touching[k];
                if self.touching_now.binary_search(&pair).is_err() {
                    self.hull_event(EventKind::HullClear, t, pair);
                }
            }
            std::mem::swap(&mut self.touching, &mut self.touching_now);
        }
    }

    /// Logs a hull contact event of the pair (i < j) at time `t`.
    pub(super) fn hull_event(&mut self, kind: EventKind, t: f64, (i, j): (usize, usize)) {
        let r = self.rings.judge(&self.states[i], &self.states[j]);
        self.events
            .push(Event::new(kind, t, (i, j), &r, self.clearance(i, j)));
    }
}
