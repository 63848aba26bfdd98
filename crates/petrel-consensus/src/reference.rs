//! The analytic reference case: a team of double integrators ẍ_i = −k(e1_i + e2_i) + a_l
//! around a leader, with consensus errors (22)–(23) on a given graph. With exact F̂ the
//! formation law (24) reduces every agent of the unified model (11) to this.

use crate::CommGraph;
use petrel_core::Vec2;

/// The leader's state at time t: position (m), velocity (m/s), acceleration (m/s²).
pub type LeaderFn<'a> = &'a dyn Fn(f64) -> (Vec2, Vec2, Vec2);

/// What a reference run produced.
#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceRun {
    /// Final positions (m).
    pub positions: Vec<Vec2>,
    /// Final velocities (m/s).
    pub velocities: Vec<Vec2>,
    /// max_i ‖x_i − x_l − δ_i‖ at every step (m).
    pub max_error: Vec<f64>,
}

/// Simulates the team with semi-implicit Euler at step `dt` (s) for `t_end` (s). When
/// `feed_forward` is true the leader's acceleration is added (exact tracking of any smooth
/// leader); the paper's law omits it (F_l unknown), which leaves a residual set of size
/// O(|F_l|/k).
#[allow(clippy::too_many_arguments)]
pub fn double_integrator_team(
    graph: &CommGraph,
    offsets: &[Vec2],
    k: f64,
    leader: LeaderFn<'_>,
    start: &[Vec2],
    dt: f64,
    t_end: f64,
    feed_forward: bool,
) -> ReferenceRun {
    let n = graph.len();
    let mut x = start.to_vec();
    let mut v = vec![Vec2::zeros(); n];
    let (mut e1, mut e2) = (vec![Vec2::zeros(); n], vec![Vec2::zeros(); n]);
    let zero_rates = vec![Vec2::zeros(); n];
    let steps = (t_end / dt).round() as usize;
    let mut max_error = Vec::with_capacity(steps);
    for s in 0..steps {
        let t = s as f64 * dt;
        let (xl, vl, al) = leader(t);
        graph.errors(&x, &v, offsets, &zero_rates, (&xl, &vl), &mut e1, &mut e2);
        for i in 0..n {
            let a = -(e1[i] + e2[i]) * k + if feed_forward { al } else { Vec2::zeros() };
            v[i] += a * dt;
            x[i] += v[i] * dt;
        }
        let (xl, _, _) = leader(t + dt);
        max_error.push(
            (0..n)
                .map(|i| (x[i] - xl - offsets[i]).norm())
                .fold(0.0, f64::max),
        );
    }
    ReferenceRun {
        positions: x,
        velocities: v,
        max_error,
    }
}
