//! Graph consensus for the formation protocol (Section 2.2 and Part B of the paper).
//!
//! * [`CommGraph`]: adjacency weights A = (a_ij) (agent i hears agent j) and leader weights
//!   B = diag(b_i), stored as compressed rows so consensus costs O(agents + edges). Built only
//!   through checks: square, finite, non-negative, zero diagonal, symmetric when undirected,
//!   and every agent reachable from the virtual leader.
//! * [`CommGraph::laplacian`], [`CommGraph::l_plus_b`], [`CommGraph::spectrum`] (faer) and
//!   [`CommGraph::theorem4`]: L = D − A, L̃ = L + B and Theorem 4's verdict.
//! * [`CommGraph::errors`]: the consensus errors (22)–(23), with formation offsets δ_i that
//!   may vary in time.
//! * [`gains`]: P of (40), the gain condition of (43)–(46) and the bound (47).
//! * [`spectral`]: what `check` reports for large teams — λ_min and λ_max of L̃ and the gain
//!   condition as certified intervals from the sparse structure, with the dense path as oracle.
//! * [`reference`](mod@reference): a double-integrator team, the analytic reference case.
//!
//! ```
//! use petrel_consensus::CommGraph;
//! let g = CommGraph::paper_section4();
//! let verdict = g.theorem4().unwrap();
//! assert!(verdict.positive_definite);
//! assert!((verdict.min_eigenvalue - 0.100).abs() < 0.005);
//! ```
//!
//! More: `cargo run -p petrel-consensus --example theorem4`.

pub mod delay;
pub mod gains;
mod graph;
pub mod reference;
pub mod spectral;

pub use graph::{CommGraph, GraphKind, Spectrum, Theorem4};

/// A communication graph that the formation protocol cannot use.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GraphError {
    /// No agents.
    #[error("the graph has no agents")]
    Empty,
    /// A row of the adjacency matrix has the wrong length.
    #[error("adjacency must be square: row {row} has {len} entries, expected {expected}")]
    NotSquare {
        /// The row.
        row: usize,
        /// Its length.
        len: usize,
        /// The number of agents.
        expected: usize,
    },
    /// The leader weights do not match the number of agents.
    #[error("leader weights must have one entry per agent: got {got}, expected {expected}")]
    LeaderLength {
        /// Entries given.
        got: usize,
        /// The number of agents.
        expected: usize,
    },
    /// An edge names an agent that does not exist.
    #[error("edge ({i}, {j}) names an agent outside 0..{n}")]
    EdgeOutOfRange {
        /// Receiving agent.
        i: usize,
        /// Sending agent.
        j: usize,
        /// The number of agents.
        n: usize,
    },
    /// A weight is NaN or infinite.
    #[error("weight a[{i}][{j}] must be finite, got {value}")]
    NonFinite {
        /// Row.
        i: usize,
        /// Column.
        j: usize,
        /// The value.
        value: f64,
    },
    /// A weight is negative.
    #[error("weight a[{i}][{j}] must be non-negative, got {value}")]
    Negative {
        /// Row.
        i: usize,
        /// Column.
        j: usize,
        /// The value.
        value: f64,
    },
    /// A leader weight is negative or not finite.
    #[error("leader weight b[{i}] must be finite and non-negative, got {value}")]
    BadLeaderWeight {
        /// The agent.
        i: usize,
        /// The value.
        value: f64,
    },
    /// A non-zero diagonal entry.
    #[error("agent {i} has a self-loop: a[{i}][{i}] = {value}, must be 0")]
    SelfLoop {
        /// The agent.
        i: usize,
        /// The value.
        value: f64,
    },
    /// An undirected graph whose weights are not symmetric.
    #[error("undirected graph must be symmetric: a[{i}][{j}] = {a_ij} but a[{j}][{i}] = {a_ji}")]
    Asymmetric {
        /// Row.
        i: usize,
        /// Column.
        j: usize,
        /// a_ij.
        a_ij: f64,
        /// a_ji.
        a_ji: f64,
    },
    /// No agent hears the leader.
    #[error("no agent hears the virtual leader: every leader weight b_i is 0")]
    NoLeaderLink,
    /// Agents that no path from the leader reaches.
    #[error(
        "the leader reaches nobody among agents {agents:?}: no path of links leads from the leader to them"
    )]
    Unreachable {
        /// The unreachable agents, in increasing order.
        agents: Vec<usize>,
    },
    /// Gains given for the wrong number of agents, or not positive.
    #[error("{what}: {detail}")]
    Gains {
        /// Which input.
        what: &'static str,
        /// What is wrong.
        detail: String,
    },
    /// The eigenvalue solver failed.
    #[error("eigenvalue computation failed: {0}")]
    Eigen(String),
}
