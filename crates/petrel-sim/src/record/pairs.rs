//! The vessel pairs a sample examines: all of them in a small fleet, those within r₃, within
//! the encounter watch or within reach of touching in a large one (through the pair list);
//! their distances for the metrics, the situation each pair holds, and their ring and
//! situation changes for the event log.

use super::{ALL_PAIRS_MAX, Detail, Event, EventKind, Recording};
use petrel_apf::encounter::classify_sighting;
use petrel_apf::{HeldSituation, PairList, Ring, Sighting, Situation};
use petrel_core::Vec2;
use rayon::prelude::*;

/// The pair list's margin, as a fraction of the range it finds pairs within: the list is
/// rebuilt once a vessel has moved half of it, so a wider skin rebuilds less often and checks
/// more pairs between builds.
const PAIR_SKIN: f64 = 0.25;

/// The fewest pairs one thread takes at a time: a COLREGs report costs a few hundred
/// nanoseconds, so 32 of them outweigh handing them to another thread, and a crowd's few
/// hundred pairs in r₃ still spread over the threads.
pub(super) const PAIRS_PER_TASK: usize = 32;

/// The recorder's pair list for vessels of collision radius `half` (m) within `range` (m) of
/// each other, with room for as many pairs as fit within its reach with no two closer than
/// 2·`half` (as `Recording::new` counts them), never more than there are pairs; none for a
/// small fleet, which has no list.
pub(super) fn pair_list(range: f64, half: f64, vessels: usize) -> PairList {
    let reach = range * (1.0 + PAIR_SKIN);
    let around = (((reach + half) / half).powi(2) as usize).saturating_sub(1);
    let room = if vessels <= ALL_PAIRS_MAX {
        0
    } else {
        around.min(vessels).saturating_mul(vessels) / 2
    };
    PairList::new(range, PAIR_SKIN * range).with_room(room)
}

impl Recording {
    /// Into `seen`, every ordered vessel pair within r₃ (all pairs for small fleets), into
    /// `watched` every ordered pair within `watch`, and into `near`, every pair (i < j)
    /// within `hull_range` (all pairs for small fleets), each sorted. Whether the fleet is
    /// small.
    pub(super) fn find_pairs(&mut self) -> bool {
        let (r3, hull_range, watch) = (self.rings.r3, self.hull_range, self.watch);
        let small = self.vessels.len() <= ALL_PAIRS_MAX;
        let states = &self.states;
        self.seen.clear();
        self.near.clear();
        self.watched.clear();
        if small {
            for &i in &self.vessels {
                for &j in &self.vessels {
                    if i != j {
                        self.seen.push((i, j));
                        if (states[j].position - states[i].position).norm() <= watch {
                            self.watched.push((i, j));
                        }
                    }
                    if i < j {
                        self.near.push((i, j));
                    }
                }
            }
        } else {
            let vessels = &self.vessels;
            self.pair_list
                .update(vessels.iter().map(|&i| states[i].position));
            // Each pair once, from its lower index (`vessels` is in index order): the
            // distance is symmetric to the bit, and both lists are sorted afterwards.
            for &(a, b) in self.pair_list.candidates() {
                let (i, j) = (vessels[a], vessels[b]);
                let d = (states[j].position - states[i].position).norm();
                if d <= r3 {
                    self.seen.push((i, j));
                    self.seen.push((j, i));
                }
                if d <= watch {
                    self.watched.push((i, j));
                    self.watched.push((j, i));
                }
                if d <= hull_range {
                    self.near.push((i, j));
                }
            }
            // No two pairs are equal, so the sorts' order is the one order, on any thread.
            if self.ahead.parallel {
                self.seen.par_sort_unstable();
                self.near.par_sort_unstable();
                self.watched.par_sort_unstable();
            } else {
                self.seen.sort_unstable();
                self.near.sort_unstable();
                self.watched.sort_unstable();
            }
        }
        small
    }

    /// Every ordered vessel pair (USVs and traffic) within r₃ (all pairs for small fleets): distances for the
    /// metrics, and ring or situation changes for the event log. A pair that leaves r₃ is
    /// logged once as safe. Then the hulls of the pairs within reach of touching.
    pub(super) fn examine_pairs(&mut self, t: f64) {
        let small = self.find_pairs();
        self.examine_hulls(t);
        self.hold_situations();
        // `last` and `seen` are both sorted by pair: walked together, the pairs of `last`
        // passed over are those out of `seen`.
        let mut old = 0;
        self.next_last.clear();
        self.gone.clear();
        for k in 0..self.seen.len() {
            let (i, j) = self.seen[k];
            while self.last.get(old).is_some_and(|e| e.0 < (i, j)) {
                self.pass_over(small, old);
                old += 1;
            }
            let before = match self.last.get(old) {
                Some(&(pair, was)) if pair == (i, j) => {
                    old += 1;
                    Some(was)
                }
                _ => None,
            };
            let (own, other) = (&self.states[i], &self.states[j]);
            if i < j {
                let d = (own.position - other.position).norm();
                self.metrics.pair(t, i, j, d, self.radii[i] + self.radii[j]);
            }
            let ring = self.rings.ring((own.position - other.position).norm());
            let now = (ring, self.held_situation((i, j)));
            // Pairs that come into view already safe are not news.
            if before != Some(now) && !(before.is_none() && ring == Ring::Safe) {
                self.encounter_event(t, (i, j));
            }
            if ring != Ring::Safe {
                self.next_last.push(((i, j), now));
            }
        }
        for k in old..self.last.len() {
            self.pass_over(small, k);
        }
        std::mem::swap(&mut self.last, &mut self.next_last);
        // Pairs tracked before but out of range now have left the detection radius (none
        // when every pair is examined).
        for k in 0..self.gone.len() {
            self.encounter_event(t, self.gone[k]);
        }
        self.metrics.end_sample();
    }

    /// The pair `last[k]`, which this sample did not see: with every pair examined (`small`)
    /// it stays as it was; otherwise it has left r₃.
    pub(super) fn pass_over(&mut self, small: bool, k: usize) {
        if small {
            self.next_last.push(self.last[k]);
        } else {
            self.gone.push(self.last[k].0);
        }
    }

    /// Every pair in `watched` one sample on: a pair that closes begins an encounter, whose
    /// situation is classified then and held until it has opened for
    /// [`petrel_apf::hold::RELEASE_S`]; a pair out of `watch` holds none.
    fn hold_situations(&mut self) {
        let mut old = 0;
        self.next_held.clear();
        for &(i, j) in &self.watched {
            while self.held.get(old).is_some_and(|e| e.0 < (i, j)) {
                old += 1;
            }
            let mut held = match self.held.get(old) {
                Some(&(pair, held)) if pair == (i, j) => held,
                _ => HeldSituation::default(),
            };
            let (own, other) = (&self.states[i], &self.states[j]);
            // Closing: (vᵢ − vⱼ)·(pⱼ − pᵢ) > 0, the sign of the sighting's closing speed
            // without its root (the sighting itself for coincident points).
            let los = other.position - own.position;
            let closing = if los == Vec2::zeros() {
                Sighting::new(own, other).closing_speed > 0.0
            } else {
                (own.velocity - other.velocity).dot(&los) > 0.0
            };
            let situation = held.update(closing, self.dt, || {
                classify_sighting(own.heading, other.heading, &Sighting::new(own, other))
            });
            if situation != Situation::None {
                self.next_held.push(((i, j), held));
            }
        }
        std::mem::swap(&mut self.held, &mut self.next_held);
    }

    /// The situation the ordered pair `pair` holds.
    fn held_situation(&self, pair: (usize, usize)) -> Situation {
        self.held
            .binary_search_by_key(&pair, |e| e.0)
            .map_or(Situation::None, |k| self.held[k].1.situation())
    }

    /// Counts an encounter event of the ordered pair at time `t`, and keeps it with
    /// [`Detail::Full`], with the pair's whole report (only then is it needed), its
    /// situation and duty those it holds.
    pub(super) fn encounter_event(&mut self, t: f64, (i, j): (usize, usize)) {
        self.event_count += 1;
        if self.detail == Detail::Full {
            let mut r = self.rings.judge(&self.states[i], &self.states[j]);
            r.situation = self.held_situation((i, j));
            r.role = r.situation.role().unwrap_or(r.role);
            let clearance = self.clearance(i, j);
            self.events
                .push(Event::new(EventKind::Encounter, t, (i, j), &r, clearance));
        }
    }
}
