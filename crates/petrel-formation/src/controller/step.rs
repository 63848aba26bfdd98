//! One control step: the consensus errors (22)–(23) of every agent, its command (26) on the
//! lanes' threads, the altitude law, and the observers' update.

use super::law::LawInputs;
use super::search::Padded;
use super::{FormationController, Views};
use crate::stages::{NeighbourChannel, SafetyFilter};
use crate::types::{AgentCommand, AgentMeasurement, FormationError, LeaderState};
use petrel_altitude::{AltitudeController, AltitudeReference};
use petrel_apf::CollisionAvoidance;
use petrel_core::Vec2;
use petrel_observer::DisturbanceObserver;
use rayon::prelude::*;

impl<O, A, H, C, S> FormationController<O, A, H, C, S>
where
    O: DisturbanceObserver,
    A: CollisionAvoidance,
    H: AltitudeController,
    C: NeighbourChannel,
    S: SafetyFilter,
{
    /// Initialises every observer from the first measurements.
    pub fn initialise(&mut self, measurements: &[AgentMeasurement]) {
        for (o, m) in self.observers.iter_mut().zip(measurements) {
            o.reset(&m.position, &m.velocity);
        }
    }

    /// Computes every agent's command for the sample at time `t` (s) into `out` (the law
    /// (26), then the safety filter), without updating the observers: call
    /// [`Self::observe`] with the input actually applied.
    ///
    /// # Errors
    /// A singular input matrix (the first agent with one).
    ///
    /// # Panics
    /// If `measurements` or `out` does not have one entry per agent, or a UAV's measurement has
    /// no altitude.
    pub fn compute(
        &mut self,
        t: f64,
        measurements: &[AgentMeasurement],
        leader: &LeaderState,
        altitude_reference: &AltitudeReference,
        dt: f64,
        out: &mut [AgentCommand],
    ) -> Result<(), FormationError> {
        let n = self.len();
        assert!(
            measurements.len() == n && out.len() == n,
            "one measurement and command per agent"
        );
        self.channel.broadcast(t, measurements);
        let views = self.views();
        self.avoid(measurements, views);
        self.uav_views(measurements, views);
        let leader = (&leader.position, &leader.velocity);
        let mut scratch = std::mem::take(&mut self.scratch);
        let result = self.commands(measurements, leader, dt, views, &mut scratch, out);
        self.scratch = scratch;
        result?;
        for (i, law) in &mut self.altitude {
            let state = measurements[*i].altitude.unwrap_or_else(|| {
                panic!("agent {i} is a UAV but its measurement has no altitude")
            });
            out[*i].vertical = law.control(&state, altitude_reference, dt);
        }
        Ok(())
    }

    /// Every agent's x-y command into `out`: its consensus errors (22)–(23), from the states
    /// measured or from the channel's views, then [`LawInputs::command`]; on the lanes'
    /// threads when there are several, each lane with its own filter scratch and a contiguous
    /// run of agents.
    fn commands(
        &mut self,
        measurements: &[AgentMeasurement],
        leader: (&Vec2, &Vec2),
        dt: f64,
        views: Views,
        scratch: &mut [Padded<S::Scratch>],
        out: &mut [AgentCommand],
    ) -> Result<(), FormationError> {
        if views == Views::Measured {
            for (i, m) in measurements.iter().enumerate() {
                self.relative[i] = (
                    m.position - self.offsets[i],
                    m.velocity - self.offset_rates[i],
                );
            }
        }
        let law = self.law_inputs(measurements, leader, dt);
        let graph = &self.graphs[self.graph_in_use];
        let (relative, channel) = (&self.relative, &self.channel);
        let (offsets, offset_rates) = (&self.offsets, &self.offset_rates);
        // What agent i knows of agent j through the channel, formation-relative; `None` for a
        // link that is down (it drops out of the sums).
        let heard = |i: usize, j: usize| {
            (i == j || channel.linked(i, j)).then(|| {
                let v = channel.view(i, j, &measurements[j]);
                (v.position - offsets[j], v.velocity - offset_rates[j])
            })
        };
        let cap = self.link_cap;
        let errors = |i| {
            if cap.is_finite() {
                // Neighbour j's state moved toward own so that its offset is at most `cap`.
                let own = if views == Views::Measured {
                    relative[i]
                } else {
                    heard(i, i).expect("agent i knows its own state")
                };
                let capped = |(x, v): (Vec2, Vec2)| {
                    // Compared squared: the root is taken only where the cap binds.
                    let apart = (own.0 - x).norm_squared();
                    if apart <= cap * cap {
                        (x, v)
                    } else {
                        let f = cap / apart.sqrt();
                        (own.0 - (own.0 - x) * f, own.1 - (own.1 - v) * f)
                    }
                };
                // Own state as read once above; each neighbour's through the cap.
                let state = |j: usize| {
                    if j == i {
                        Some(own)
                    } else if views == Views::Measured {
                        Some(capped(relative[j]))
                    } else {
                        heard(i, j).map(capped)
                    }
                };
                graph.error_with(i, state, leader)
            } else if views == Views::Measured {
                graph.error(i, relative, leader)
            } else {
                graph.error_with(i, |j| heard(i, j), leader)
            }
        };
        // Agents `first..` into `run`.
        let run = |first: usize, run: &mut [AgentCommand], scratch: &mut S::Scratch| {
            run.iter_mut().enumerate().try_for_each(|(k, o)| {
                let i = first + k;
                *o = law.command(i, errors(i), scratch)?;
                Ok(())
            })
        };
        if scratch.len() == 1 {
            return run(0, out, &mut scratch[0].0);
        }
        let chunk = self.len().div_ceil(scratch.len());
        // The first failing run holds the first failing agent, as on one thread.
        out.par_chunks_mut(chunk)
            .zip(scratch.par_iter_mut())
            .enumerate()
            .filter_map(|(c, (agents, scratch))| {
                let failed = run(c * chunk, agents, &mut scratch.0);
                failed.err().map(|e| (c, e))
            })
            .min_by_key(|(c, _)| *c)
            .map_or(Ok(()), |(_, e)| Err(e))
    }

    /// What the law of every agent reads this step.
    fn law_inputs<'a>(
        &'a self,
        measurements: &'a [AgentMeasurement],
        leader: (&'a Vec2, &'a Vec2),
        dt: f64,
    ) -> LawInputs<'a, O, A, S> {
        LawInputs {
            measurements,
            leader,
            dt,
            kinds: &self.kinds,
            gains: &self.gains,
            offsets: &self.offsets,
            observers: &self.observers,
            avoidance: &self.avoidance,
            filter: &self.filter,
            input_bounds: &self.input_bounds,
            avoidance_acc: &self.avoidance_acc,
            view_ranges: &self.view_ranges,
            lanes: &self.lanes,
            obstacles: &self.obstacles,
            first_obstacle: self.first_obstacle,
            slide: self.slide,
        }
    }

    /// Advances every observer with the measured positions and the accelerations G·u that
    /// were actually applied over the coming period (on the lanes' threads when there are
    /// several).
    pub fn observe(
        &mut self,
        measurements: &[AgentMeasurement],
        applied: impl Fn(usize) -> Vec2 + Sync,
    ) {
        let update = |(i, (o, m)): (usize, (&mut O, &AgentMeasurement))| {
            o.update(&m.position, &applied(i));
        };
        if self.lanes.len() > 1 {
            // One run of agents per lane: each hand-over to a thread costs a wake-up.
            let run = self.observers.len().div_ceil(self.lanes.len());
            self.observers
                .par_iter_mut()
                .zip(measurements)
                .enumerate()
                .with_min_len(run)
                .for_each(update);
        } else {
            self.observers
                .iter_mut()
                .zip(measurements)
                .enumerate()
                .for_each(update);
        }
    }

    /// [`Self::compute`] then [`Self::observe`] with the commanded inputs (no actuator limits).
    ///
    /// # Errors
    /// A singular input matrix.
    pub fn step(
        &mut self,
        t: f64,
        measurements: &[AgentMeasurement],
        leader: &LeaderState,
        altitude_reference: &AltitudeReference,
        dt: f64,
        out: &mut [AgentCommand],
    ) -> Result<(), FormationError> {
        self.compute(t, measurements, leader, altitude_reference, dt, out)?;
        self.observe(measurements, |i| {
            measurements[i].input_matrix * out[i].input
        });
        Ok(())
    }
}
