//! The plants' advance over a control period, in runs of plants on the step's threads, and
//! the pool's helpers kept awake through a run.

use super::Simulation;
use crate::body::{Body, BodyInput, Vehicle};
use crate::laws::DisturbanceModel;
use petrel_formation::petrel_altitude::AltitudeController;
use petrel_formation::petrel_apf::CollisionAvoidance;
use petrel_formation::petrel_observer::DisturbanceObserver;
use petrel_formation::{AgentMeasurement, NeighbourChannel, SafetyFilter};
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};

impl<O, A, H, C, S> Simulation<O, A, H, C, S>
where
    O: DisturbanceObserver,
    A: CollisionAvoidance,
    H: AltitudeController,
    C: NeighbourChannel,
    S: SafetyFilter,
{
    /// Advances every plant from `t` over one control period with its input held, and
    /// measures it for the next step: on the step's threads when there are several, in runs
    /// of plants (each hand-over to a thread costs). Whether some state has become
    /// non-finite or runaway ([`Vehicle::is_sound`]): checked here, on the thread that has it in
    /// cache.
    pub(super) fn advance_plants(&mut self, t: f64) -> bool {
        self.plants(t).advance()
    }

    /// The plants' part of the simulation, for their advance from `t`.
    pub(super) fn plants(&mut self, t: f64) -> Plants<'_> {
        Plants {
            bodies: &mut self.bodies,
            measurements: &mut self.measurements,
            inputs: &self.inputs,
            disturbances: &self.disturbances,
            t,
            dt: self.scenario.dt(),
            substeps: self.scenario.substeps(),
            lanes: self.controller.lanes(),
        }
    }

    /// How many of the pool's other threads a run keeps awake: all of them when the step is
    /// split (it has four lanes a thread, not one), none otherwise.
    pub(super) fn helpers(&self) -> usize {
        if self.controller.lanes() > 1 {
            rayon::current_num_threads() - 1
        } else {
            0
        }
    }
}

/// What the plants' advance over a control period touches: borrowed apart from the rest of
/// the simulation, so that an observer may settle beside it.
pub(super) struct Plants<'a> {
    bodies: &'a mut [Body],
    measurements: &'a mut [AgentMeasurement],
    inputs: &'a [BodyInput],
    disturbances: &'a [DisturbanceModel],
    /// The period's start, the control period (s) and the RK4 steps within it.
    t: f64,
    dt: f64,
    substeps: usize,
    /// The step's threads.
    lanes: usize,
}

impl Plants<'_> {
    /// [`Simulation::advance_plants`].
    pub(super) fn advance(self) -> bool {
        let Self {
            t, dt, substeps, ..
        } = self;
        let advance = |(((b, m), input), d): (((&mut Body, &mut AgentMeasurement), _), _)| {
            b.advance(t, input, d, dt, substeps);
            *m = b.measure();
            !b.is_sound()
        };
        if self.lanes > 1 {
            // Eight runs a thread rather than one: an observer settling beside the advance
            // may hold one of the threads for a while, and the other takes up its runs.
            let run = self.bodies.len().div_ceil(8 * self.lanes);
            // Not `any`, which would leave the plants after a faulty one unstepped.
            (self.bodies.par_iter_mut().zip(self.measurements))
                .zip(self.inputs)
                .zip(self.disturbances)
                .with_min_len(run)
                .map(advance)
                .reduce(|| false, |a, b| a | b)
        } else {
            (self.bodies.iter_mut().zip(self.measurements))
                .zip(self.inputs)
                .zip(self.disturbances)
                .fold(false, |faulty, plant| advance(plant) | faulty)
        }
    }
}

/// Runs `f` with `helpers` other threads of the current rayon pool kept awake: each runs a
/// job that takes whatever work the pool has, spinning in between, until `f` returns. A
/// parallel part of a step is a few hundred microseconds, and waking a sleeping thread for
/// each costs about as much (`docs/performance.md`).
pub(super) fn with_helpers_awake<R>(helpers: usize, f: impl FnOnce() -> R) -> R {
    /// Tells the helpers to stop, also when `f` panics (the scope waits for them).
    struct Done<'a>(&'a AtomicBool);
    impl Drop for Done<'_> {
        fn drop(&mut self) {
            self.0.store(true, Ordering::Release);
        }
    }
    if helpers == 0 {
        return f();
    }
    let done = AtomicBool::new(false);
    let leader = rayon::current_thread_index();
    rayon::in_place_scope(|scope| {
        for _ in 0..helpers {
            scope.spawn(|_| {
                // On the leader's own thread it would wait for itself: leave at once.
                if leader.is_some() && rayon::current_thread_index() == leader {
                    return;
                }
                while !done.load(Ordering::Acquire) {
                    if rayon::yield_now() != Some(rayon::Yield::Executed) {
                        std::hint::spin_loop();
                    }
                }
            });
        }
        let _done = Done(&done);
        f()
    })
}
