//! Which of the scenario's communication graphs is in use (`[[graph.switch]]`,
//! `[graph.markov]`): switched at given times, or by a Markov chain that jumps at random
//! times to another graph chosen uniformly (`docs/communication.md`).
//!
//! Graph 0 is `[graph]`; graph k is the k-th `[[graph.switch]]`. Each is connected to the
//! leader (validation), so each satisfies the premise of Theorem 4 on its own.

use petrel_core::rng::keyed_uniform;

/// When the graph in use changes.
#[derive(Debug, Clone, PartialEq)]
pub enum GraphSchedule {
    /// It never does: graph 0 throughout.
    Fixed,
    /// To graph `k` at time `t` (s), for each `(t, k)`, in increasing time.
    Timed(Vec<(f64, usize)>),
    /// At each control step the chain jumps with probability 1 − exp(−dt / mean_dwell_s),
    /// to one of the other `graphs` chosen uniformly, by draws keyed by (seed, step): the
    /// same whichever way the run is stepped.
    Markov {
        /// How many graphs the chain moves among.
        graphs: usize,
        /// The mean time between jumps (s).
        mean_dwell_s: f64,
        /// Seed of the jumps.
        seed: u64,
    },
}

/// A schedule being followed.
#[derive(Debug, Clone)]
pub struct Switcher {
    schedule: GraphSchedule,
    /// The graph in use.
    graph: usize,
    /// The next timed switch.
    next: usize,
    /// The jump probability per step, for the Markov chain.
    jump: f64,
}

/// Draw salts of the Markov chain: whether it jumps, and where to.
const JUMP: u64 = 1;
const TARGET: u64 = 2;

impl Switcher {
    /// Follows `schedule` at control period `dt` (s), from graph 0.
    pub fn new(schedule: GraphSchedule, dt: f64) -> Self {
        let jump = match schedule {
            GraphSchedule::Markov { mean_dwell_s, .. } => -(-dt / mean_dwell_s).exp_m1(),
            _ => 0.0,
        };
        Self {
            schedule,
            graph: 0,
            next: 0,
            jump,
        }
    }

    /// The graph in use.
    pub fn graph(&self) -> usize {
        self.graph
    }

    /// The graph in use at control step `step`, time `t` (s); steps come in order.
    pub fn at(&mut self, step: usize, t: f64) -> usize {
        match &self.schedule {
            GraphSchedule::Fixed => {}
            GraphSchedule::Timed(switches) => {
                // Within a millionth of a second counts as on time (rounding of t).
                while let Some(&(at, graph)) = switches.get(self.next) {
                    if t < at - 1e-6 {
                        break;
                    }
                    self.graph = graph;
                    self.next += 1;
                }
            }
            &GraphSchedule::Markov { graphs, seed, .. } => {
                let key = |salt| keyed_uniform(seed, [step as u64, salt, 0]);
                if step > 0 && key(JUMP) < self.jump {
                    // One of the other graphs: skip the one in use.
                    let k = ((key(TARGET) * (graphs - 1) as f64) as usize).min(graphs - 2);
                    self.graph = if k >= self.graph { k + 1 } else { k };
                }
            }
        }
        self.graph
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn timed_switches_take_effect_at_their_times() {
        let mut s = Switcher::new(GraphSchedule::Timed(vec![(1.0, 2), (2.0, 1)]), 0.1);
        let graphs: Vec<usize> = (0..30).map(|k| s.at(k, k as f64 * 0.1)).collect();
        assert!(graphs[..10].iter().all(|&g| g == 0));
        assert!(graphs[10..20].iter().all(|&g| g == 2));
        assert!(graphs[20..].iter().all(|&g| g == 1));
    }

    /// Over 10⁶ steps the chain's mean dwell is within 3 % of the configured one, it never
    /// "jumps" to the graph in use, and it spends about a third of the time in each of three.
    #[test]
    fn markov_dwell_and_occupancy_match_the_chain() {
        let (dt, mean) = (0.01, 0.5);
        let mut s = Switcher::new(
            GraphSchedule::Markov {
                graphs: 3,
                mean_dwell_s: mean,
                seed: 9,
            },
            dt,
        );
        let (mut jumps, mut time_in) = (0usize, [0usize; 3]);
        let mut previous = s.at(0, 0.0);
        for step in 1..1_000_000 {
            let g = s.at(step, step as f64 * dt);
            if g != previous {
                jumps += 1;
            }
            time_in[g] += 1;
            previous = g;
        }
        let dwell = 1e6 * dt / jumps as f64;
        assert!((dwell / mean - 1.0).abs() < 0.03, "mean dwell {dwell} s");
        for t in time_in {
            assert!((t as f64 / 1e6 - 1.0 / 3.0).abs() < 0.02, "occupancy {t}");
        }
    }
}
