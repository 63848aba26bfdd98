//! Which links of the communication graph a range-limited radio carries
//! (`[communication] range_m`), and which agents the leader's reference still reaches through
//! them: the switching graph, as events.

use crate::scenario::Scenario;
use petrel_consensus::CommGraph;
use petrel_core::Vec2;

/// A change of the switching graph.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LinkChange {
    /// The two agents of a graph link went out of range of each other.
    Down(usize, usize),
    /// They are within range again.
    Up(usize, usize),
    /// No path of links that are up leads from the leader to this agent any more.
    LeaderLost(usize),
    /// A path leads to it again.
    LeaderRegained(usize),
}

/// The graph's links under a communication range.
#[derive(Debug, Clone)]
pub struct LinkWatch {
    range: f64,
    graph: CommGraph,
    /// Every linked pair (i < j) of the graph, and whether it is within range.
    links: Vec<(usize, usize, bool)>,
    /// Whether the leader reaches each agent through links that are up.
    reached: Vec<bool>,
    /// How many link changes so far.
    changes: usize,
    /// Whether every link's state is to be reported at the next update (the first), and
    /// whether the leader's reach is to be judged again (the graph switched).
    started: bool,
    rejudge: bool,
}

impl LinkWatch {
    /// The watch of `scenario`'s graph, `None` when its range is unlimited.
    pub fn of(scenario: &Scenario) -> Option<Self> {
        let range = scenario.communication().range_m;
        if range == f64::INFINITY {
            return None;
        }
        let graph = scenario.graph().clone();
        let links = pairs(&graph)
            .into_iter()
            .map(|(i, j)| (i, j, true))
            .collect();
        let reached = vec![true; graph.len()];
        Some(Self {
            range,
            graph,
            links,
            reached,
            changes: 0,
            started: false,
            rejudge: false,
        })
    }

    /// Watches `graph` from now on (the team switched to it): a link it shares with the
    /// graph before keeps its state, a new one counts as up until the next update judges it.
    pub fn use_graph(&mut self, graph: &CommGraph) {
        let old = std::mem::take(&mut self.links);
        self.links = pairs(graph)
            .into_iter()
            .map(|(i, j)| {
                let up = old
                    .binary_search_by_key(&(i, j), |&(a, b, _)| (a, b))
                    .map_or(true, |k| old[k].2);
                (i, j, up)
            })
            .collect();
        self.graph = graph.clone();
        self.rejudge = true;
    }

    /// How many links went down or came up.
    pub fn changes(&self) -> usize {
        self.changes
    }

    /// The agents the leader does not reach at the last update.
    pub fn cut_off(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.reached.len()).filter(|&i| !self.reached[i])
    }

    /// Updates the links for agents at `positions`, calling `change` for each change (the
    /// first call reports the links down and the agents cut off from the start).
    pub fn update(&mut self, positions: &[Vec2], mut change: impl FnMut(LinkChange)) {
        let r2 = self.range * self.range;
        let mut any = !self.started || self.rejudge;
        self.rejudge = false;
        for (i, j, up) in &mut self.links {
            let now = (positions[*i] - positions[*j]).norm_squared() <= r2;
            if now != *up || (!self.started && !now) {
                *up = now;
                any = true;
                self.changes += 1;
                change(if now {
                    LinkChange::Up(*i, *j)
                } else {
                    LinkChange::Down(*i, *j)
                });
            }
        }
        self.started = true;
        if !any {
            return;
        }
        let reached = reach(&self.graph, &self.links);
        for (i, (&was, &now)) in self.reached.iter().zip(&reached).enumerate() {
            if was != now {
                change(if now {
                    LinkChange::LeaderRegained(i)
                } else {
                    LinkChange::LeaderLost(i)
                });
            }
        }
        self.reached = reached;
    }
}

/// Every linked pair (i < j) of `graph`, in order.
pub fn pairs(graph: &CommGraph) -> Vec<(usize, usize)> {
    let mut pairs: Vec<(usize, usize)> = (0..graph.len())
        .flat_map(|i| graph.neighbours(i).map(move |(j, _)| (i.min(j), i.max(j))))
        .collect();
    pairs.sort_unstable();
    pairs.dedup();
    pairs
}

/// Which agents the leader reaches through the graph's links that are up: agent i hears the
/// leader (b_i > 0), or a neighbour it receives from over a link that is up is reached.
fn reach(graph: &CommGraph, links: &[(usize, usize, bool)]) -> Vec<bool> {
    let up = |i: usize, j: usize| {
        links
            .binary_search_by_key(&(i.min(j), i.max(j)), |&(a, b, _)| (a, b))
            .is_ok_and(|k| links[k].2)
    };
    let mut reached: Vec<bool> = (0..graph.len())
        .map(|i| graph.leader_weight(i) > 0.0)
        .collect();
    loop {
        let mut grew = false;
        for i in 0..graph.len() {
            if !reached[i] && graph.neighbours(i).any(|(j, _)| reached[j] && up(i, j)) {
                reached[i] = true;
                grew = true;
            }
        }
        if !grew {
            return reached;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use petrel_consensus::GraphKind;

    /// A chain 0–1–2 with the leader heard by 0: when 1–2 goes out of range, 2 loses its
    /// path to the leader; when it comes back, 2 regains it.
    #[test]
    fn a_broken_chain_cuts_off_the_far_end() {
        let graph = CommGraph::from_edges(
            3,
            &[(0, 1, 1.0), (1, 2, 1.0)],
            &[1.0, 0.0, 0.0],
            GraphKind::Undirected,
        )
        .unwrap();
        let mut watch = LinkWatch {
            range: 5.0,
            graph,
            links: vec![(0, 1, true), (1, 2, true)],
            reached: vec![true; 3],
            changes: 0,
            started: false,
            rejudge: false,
        };
        let at = |x2: f64| [Vec2::zeros(), Vec2::new(4.0, 0.0), Vec2::new(x2, 0.0)];
        let mut seen = Vec::new();
        for x2 in [8.0, 10.0, 8.5, 8.0] {
            watch.update(&at(x2), |c| seen.push(c));
        }
        assert_eq!(
            seen,
            [
                LinkChange::Down(1, 2),
                LinkChange::LeaderLost(2),
                LinkChange::Up(1, 2),
                LinkChange::LeaderRegained(2)
            ]
        );
        assert_eq!(watch.changes(), 2);
        assert_eq!(watch.cut_off().count(), 0);
    }
}
