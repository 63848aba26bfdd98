//! The scenario's graphs: the adjacency, links or switched graphs it gives, built and
//! checked, each error placed at its entry.

use super::{Errors, name_agents};
use crate::scenario::schema::{GraphSpec, ScenarioFile};
use petrel_consensus::{CommGraph, GraphError, GraphKind};

/// The communication graphs: `[graph]`, then each `[[graph.switch]]`, with the schedule's
/// times or the Markov chain checked.
pub(super) fn build_graphs(file: &ScenarioFile, errs: &mut Errors) -> Option<Vec<CommGraph>> {
    let g = &file.graph;
    let mut graphs = vec![build_graph(file, GraphForm::of(g), "graph", errs)];
    for (k, mode) in g.switch.iter().enumerate() {
        let at = format!("graph.switch[{k}]");
        let form = GraphForm {
            adjacency: mode.adjacency.as_ref(),
            links: mode.links.as_ref(),
            leader: mode.leader.as_ref().unwrap_or(&g.leader),
            directed: g.directed,
        };
        graphs.push(build_graph(file, form, &at, errs));
        match (mode.t_s, &g.markov) {
            (Some(t), None) => {
                let previous = g.switch[..k].iter().rev().find_map(|m| m.t_s);
                if !(t.is_finite() && t >= 0.0) {
                    errs.push(
                        &format!("{at}.t_s"),
                        format!("must be finite and not negative, got {t}"),
                    );
                } else if previous.is_some_and(|p| t <= p) {
                    errs.push(
                        &format!("{at}.t_s"),
                        format!("must come after the switch before it, got {t}"),
                    );
                }
            }
            (None, None) => errs.push(
                &format!("{at}.t_s"),
                "is missing: give the time of the switch, or a [graph.markov] chain".into(),
            ),
            (Some(t), Some(_)) => errs.push(
                &format!("{at}.t_s"),
                format!(
                    "= {t}, but under [graph.markov] the chain decides when the graph switches"
                ),
            ),
            (None, Some(_)) => {}
        }
    }
    if let Some(m) = &g.markov {
        errs.positive("graph.markov.mean_dwell_s", m.mean_dwell_s);
        if g.switch.is_empty() {
            errs.push(
                "graph.markov",
                "needs at least one [[graph.switch]] graph to jump to".into(),
            );
        }
    }
    graphs.into_iter().collect()
}

/// One graph as a file gives it.
#[derive(Debug, Clone, Copy)]
pub(super) struct GraphForm<'a> {
    adjacency: Option<&'a Vec<Vec<f64>>>,
    links: Option<&'a Vec<(usize, usize, f64)>>,
    leader: &'a Vec<f64>,
    directed: bool,
}

impl<'a> GraphForm<'a> {
    fn of(g: &'a GraphSpec) -> Self {
        Self {
            adjacency: g.adjacency.as_ref(),
            links: g.links.as_ref(),
            leader: &g.leader,
            directed: g.directed,
        }
    }
}

/// A communication graph from whichever form the file uses, its errors under `at`.
pub(super) fn build_graph(
    file: &ScenarioFile,
    g: GraphForm<'_>,
    at: &str,
    errs: &mut Errors,
) -> Option<CommGraph> {
    let kind = if g.directed {
        GraphKind::Directed
    } else {
        GraphKind::Undirected
    };
    let n = file.agents.len();
    let built = match (g.adjacency, g.links) {
        (Some(rows), None) => {
            if rows.len() != n {
                errs.push(
                    &format!("{at}.adjacency"),
                    format!("has {} rows but there are {n} agents", rows.len()),
                );
                return None;
            }
            CommGraph::from_rows(rows, g.leader, kind)
        }
        (None, Some(links)) => CommGraph::from_edges(n, links, g.leader, kind),
        (Some(_), Some(_)) => {
            errs.push(at, "give either adjacency or links, not both".into());
            return None;
        }
        (None, None) => {
            errs.push(
                at,
                "needs adjacency (dense rows) or links ([i, j, weight] triples)".into(),
            );
            return None;
        }
    };
    built
        .map_err(|e| errs.push(&graph_error_path(g, at, &e), name_agents(&e, &file.agents)))
        .ok()
}

/// The path of the entry a graph error is about: the weight `a[i][j]` as the file writes it
/// (`graph.adjacency[i][j]`, or the first `graph.links[k]` that gives it), the row, the leader
/// weight, or the whole graph when no one entry is at fault.
pub(super) fn graph_error_path(g: GraphForm<'_>, at: &str, e: &GraphError) -> String {
    let entry = |i: usize, j: usize| match g.links {
        Some(links) => links
            .iter()
            .position(|&(a, b, _)| (a, b) == (i, j))
            .or_else(|| links.iter().position(|&(a, b, _)| (a, b) == (j, i)))
            .map_or_else(|| format!("{at}.links"), |k| format!("{at}.links[{k}]")),
        None => format!("{at}.adjacency[{i}][{j}]"),
    };
    let whole = if g.links.is_some() {
        format!("{at}.links")
    } else {
        format!("{at}.adjacency")
    };
    match *e {
        GraphError::NonFinite { i, j, .. }
        | GraphError::Negative { i, j, .. }
        | GraphError::Asymmetric { i, j, .. }
        | GraphError::EdgeOutOfRange { i, j, .. } => entry(i, j),
        GraphError::SelfLoop { i, .. } => entry(i, i),
        GraphError::NotSquare { row, .. } if g.links.is_none() => format!("{at}.adjacency[{row}]"),
        GraphError::BadLeaderWeight { i, .. } => format!("{at}.leader[{i}]"),
        GraphError::LeaderLength { .. } | GraphError::NoLeaderLink => format!("{at}.leader"),
        _ => whole,
    }
}
