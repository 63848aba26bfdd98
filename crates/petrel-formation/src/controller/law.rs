//! The per-agent law: the nominal command (26) from the consensus errors, the observer and
//! avoidance, slid along obstacles, through the safety filter, then G⁻¹.

use super::obstacles::slide;
use super::search::{Lane, ViewRange};
use crate::stages::{InputSet, SafetyFilter, SafetyInput, SafetyReport};
use crate::types::{AgentCommand, AgentKind, AgentMeasurement, FormationError};
use petrel_apf::CollisionAvoidance;
use petrel_core::Vec2;
use petrel_core::obstacle::Obstacle;
use petrel_observer::DisturbanceObserver;

/// What the law (26) and the safety filter of every agent read in a step: shared by the
/// step's threads.
pub(super) struct LawInputs<'a, O, A, S> {
    pub(super) measurements: &'a [AgentMeasurement],
    pub(super) leader: (&'a Vec2, &'a Vec2),
    pub(super) dt: f64,
    pub(super) kinds: &'a [AgentKind],
    pub(super) gains: &'a [f64],
    pub(super) offsets: &'a [Vec2],
    pub(super) observers: &'a [O],
    pub(super) avoidance: &'a A,
    pub(super) filter: &'a S,
    pub(super) input_bounds: &'a [Vec2],
    pub(super) avoidance_acc: &'a [Vec2],
    pub(super) view_ranges: &'a [ViewRange],
    pub(super) lanes: &'a [Lane],
    pub(super) obstacles: &'a [Obstacle],
    pub(super) first_obstacle: usize,
    pub(super) slide: bool,
}

impl<O: DisturbanceObserver, A: CollisionAvoidance, S: SafetyFilter> LawInputs<'_, O, A, S> {
    /// Agent i's command from its consensus errors `(e1, e2)`: the nominal law (26), slid
    /// along nearby obstacles, through the safety filter, then G⁻¹.
    #[inline]
    pub(super) fn command(
        &self,
        i: usize,
        (e1, e2): (Vec2, Vec2),
        scratch: &mut S::Scratch,
    ) -> Result<AgentCommand, FormationError> {
        let m = &self.measurements[i];
        let avoidance = self.avoidance_acc[i];
        let f_hat = self.observers[i].lumped();
        let mut nominal = -f_hat - (e1 + e2) * self.gains[i] + avoidance;
        if self.slide && self.kinds[i] == AgentKind::Usv && !self.obstacles.is_empty() {
            let range = self.avoidance.detection_radius().max(self.filter.range());
            let tracking = nominal - avoidance;
            nominal += slide(
                self.obstacles,
                range,
                m,
                tracking,
                self.leader.0,
                &self.offsets[i],
            );
        }
        let (wanted, safety) = if S::PASS_THROUGH {
            (nominal, SafetyReport::default())
        } else {
            let ViewRange { lane, start, end } = self.view_ranges[i];
            self.filter.filter(
                &SafetyInput {
                    agent: i,
                    own: m,
                    lumped_estimate: f_hat,
                    nominal,
                    inputs: InputSet {
                        input_matrix: m.input_matrix,
                        bound: self.input_bounds[i],
                    },
                    neighbours: &self.lanes[lane].out.views[start..end],
                    obstacles: if self.kinds[i] == AgentKind::Usv {
                        self.obstacles
                    } else {
                        &[]
                    },
                    first_obstacle: self.first_obstacle,
                    dt: self.dt,
                },
                scratch,
            )
        };
        let det = m.input_matrix.determinant();
        let g_inv = m
            .input_matrix
            .try_inverse()
            .filter(|_| det.abs() > f64::EPSILON)
            .ok_or(FormationError::SingularInput { agent: i, det })?;
        Ok(AgentCommand {
            input: g_inv * wanted,
            vertical: 0.0,
            e1,
            e2,
            lumped_estimate: f_hat,
            avoidance,
            nominal,
            safety,
        })
    }
}
