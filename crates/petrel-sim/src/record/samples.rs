//! Every agent's sample at a step, with its footprint and what it adds to the metrics.

use super::{Detail, Recording};
use crate::body::Body;
use crate::body::Vehicle;
use crate::metrics::AgentAcc;
use crate::observe::StepContext;
use crate::sample::AgentSample;
use petrel_apf::VesselState;
use petrel_core::footprint::Footprint;
use petrel_core::{Vec2, Vec3};
use petrel_formation::AgentMeasurement;
use petrel_vehicles::hull::Hull;
use rayon::prelude::*;

impl Recording {
    /// Every agent's sample at this step (into `ahead.samples` when the run keeps them) and
    /// footprint (into the first `footprints`), and what each sample adds to its agent's
    /// metrics (on the step's threads when there are several: read back on another thread,
    /// the samples cost more than the metrics).
    pub(super) fn sample_agents(&mut self, step: &StepContext<'_>) {
        /// An agent's index, sample, metrics, footprint and hull, body, and state with the
        /// measurement it is taken from.
        type Agent<'a> = (
            usize,
            (
                (
                    (
                        (&'a mut AgentSample, &'a mut AgentAcc),
                        (&'a mut Option<Footprint>, &'a Option<Hull>),
                    ),
                    &'a Body,
                ),
                (&'a mut VesselState, &'a AgentMeasurement),
            ),
        );
        let StepContext {
            t,
            leader,
            altitude_reference: altitude,
            bodies,
            measurements,
            disturbances,
            commands,
            offsets,
            applied,
            ..
        } = *step;
        let is_uav = &self.is_uav;
        let keep = self.detail == Detail::Full;
        let (rules, metrics) = self.metrics.agents_mut();
        let sample = |(i, ((((s, m), (f, hull)), b), (state, measured))): Agent<'_>| {
            let (z, vz) = b.altitude().map_or((0.0, 0.0), |a| (a.z, a.vz));
            let AgentMeasurement {
                position,
                velocity,
                heading,
                ..
            } = *measured;
            *state = VesselState::new(position, velocity, heading);
            // The calls first, so that the sample is built in place rather than aside and
            // copied. Built on the stack, it is stored only when the run keeps its samples.
            // The footprint is made here too, while the body is in cache. The true lumped
            // term is taken only where it is read: by a kept sample, or by the metrics after
            // the observer's transient (`docs/performance.md`).
            let lumped = if keep || rules.reads_lumped(t) {
                b.lumped(t, &disturbances[i])
            } else {
                Vec2::zeros()
            };
            let centre = b.centre();
            let body_velocity = b.body_velocity().unwrap_or_else(Vec3::zeros);
            let built = AgentSample {
                position,
                velocity,
                heading,
                body_velocity,
                z,
                vz,
                z_ref: if is_uav[i] { altitude.c_p } else { 0.0 },
                error: position - leader.position - offsets[i],
                velocity_error: velocity - leader.velocity,
                command: commands[i],
                applied: applied[i].xy,
                applied_vertical: applied[i].vertical,
                limited: applied[i].limited,
                lumped,
                centre,
            };
            rules.add(m, t, is_uav[i], &built);
            if keep {
                *s = built;
            }
            *f = hull.map(|h| h.footprint_at(centre, b.heading_sin_cos()));
        };
        self.footprints.resize(bodies.len(), None);
        let (samples, footprints, hulls, states) = (
            &mut self.ahead.samples,
            &mut self.footprints[..bodies.len()],
            &self.hulls,
            &mut self.states,
        );
        if self.ahead.parallel {
            let run = bodies.len().div_ceil(step.lanes);
            let outlines = footprints.par_iter_mut().zip(hulls);
            let agents = (samples.par_iter_mut().zip(metrics).zip(outlines))
                .zip(bodies)
                .zip(states.par_iter_mut().zip(measurements));
            agents.enumerate().with_min_len(run).for_each(sample);
        } else {
            let outlines = footprints.iter_mut().zip(hulls);
            let agents = (samples.iter_mut().zip(metrics).zip(outlines))
                .zip(bodies)
                .zip(states.iter_mut().zip(measurements));
            agents.enumerate().for_each(sample);
        }
    }
}
