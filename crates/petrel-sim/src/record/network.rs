//! The communication graph as the recording sees it: switches of the graph and their links,
//! links out of and back in the radio's range, and what the channel carried.

use super::{Detail, Event, EventKind, Recording};
use crate::links::{self, LinkChange, LinkWatch};
use crate::metrics::{CommunicationSummary, SwitchingSummary};
use crate::scenario::Scenario;

/// The communication graph in use at the last sample, how many times it switched, and how
/// many samples each graph was in use.
#[derive(Debug, Clone)]
pub(super) struct GraphLog {
    graph: usize,
    switches: usize,
    samples: Vec<usize>,
    /// The control period (s).
    dt: f64,
}

impl GraphLog {
    pub(super) fn new(scenario: &Scenario) -> Self {
        Self {
            graph: 0,
            switches: 0,
            samples: vec![0; scenario.graphs().len()],
            dt: scenario.dt(),
        }
    }
}

impl Recording {
    /// A switch of the communication graph to `graph`: the links it removed and added, as
    /// events.
    pub(super) fn examine_graph(&mut self, t: f64, scenario: &Scenario, graph: usize) {
        let log = &mut self.graphs;
        log.samples[graph] += 1;
        if graph == log.graph {
            return;
        }
        let (before, after) = (&scenario.graphs()[log.graph], &scenario.graphs()[graph]);
        log.graph = graph;
        log.switches += 1;
        if let Some(watch) = &mut self.links {
            watch.use_graph(after);
        }
        if self.detail != Detail::Full {
            return;
        }
        let (before, after) = (links::pairs(before), links::pairs(after));
        let removed = before.iter().filter(|p| after.binary_search(p).is_err());
        let added = after.iter().filter(|p| before.binary_search(p).is_err());
        let changes = (removed.map(|&p| (EventKind::LinkRemoved, p)))
            .chain(added.map(|&p| (EventKind::LinkAdded, p)));
        for (kind, pair) in changes {
            let r = self.rings.judge(&self.states[pair.0], &self.states[pair.1]);
            self.events.push(Event::new(kind, t, pair, &r, f64::NAN));
        }
    }

    /// How often the communication graph switched, and how long each was in use (`None`
    /// for a fixed graph).
    pub fn switching(&self) -> Option<SwitchingSummary> {
        let log = &self.graphs;
        (log.samples.len() > 1).then(|| SwitchingSummary {
            switches: log.switches,
            time_in_graph_s: log.samples.iter().map(|&k| k as f64 * log.dt).collect(),
        })
    }

    /// The graph's links under the radio's range at `t`, from the positions that
    /// [`StepObserver::observe`] kept: link and leader-reach events.
    pub(super) fn examine_links(&mut self, t: f64) {
        let Some(watch) = &mut self.links else {
            return;
        };
        let (states, rings, events) = (&self.states, &self.rings, &mut self.events);
        let full = self.detail == Detail::Full;
        watch.update(&self.positions, |change| {
            let (kind, pair) = match change {
                LinkChange::Down(i, j) => (EventKind::LinkDown, (i, j)),
                LinkChange::Up(i, j) => (EventKind::LinkUp, (i, j)),
                LinkChange::LeaderLost(i) => (EventKind::LeaderLost, (i, i)),
                LinkChange::LeaderRegained(i) => (EventKind::LeaderRegained, (i, i)),
            };
            if full {
                let r = rings.judge(&states[pair.0], &states[pair.1]);
                events.push(Event::new(kind, t, pair, &r, f64::NAN));
            }
        });
    }

    /// What the channel carried, and how often the graph switched (`None` for the ideal
    /// channel).
    pub fn communication(&self) -> Option<CommunicationSummary> {
        self.channel.map(|c| CommunicationSummary {
            delivered_fraction: c.delivered_fraction(),
            mean_age_s: c.mean_age(),
            packets: c.packets,
            link_changes: self.links.as_ref().map_or(0, LinkWatch::changes),
        })
    }
}
