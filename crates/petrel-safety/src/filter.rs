//! The control-barrier-function filter: for each vessel, the deliverable G·u closest to the
//! nominal law's, subject to one braking-distance barrier per neighbour within range.

use crate::barrier::PairBarrier;
use crate::inputs::{along_its_direction, input_planes, inscribed_radius, least_along};
use crate::qp::{HalfPlane, closest_point, least_violation};
use petrel_core::Vec2;
use petrel_core::param::{self, ParamError};
use petrel_encounter::{Role, role_toward};
use petrel_formation::{InputSet, NeighbourView, SafetyFilter, SafetyInput, SafetyReport};

/// The filter's parameters. Defaults: `docs/safety.md`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
pub struct CbfParams {
    /// The distance no two controlled points may come within (m): the APF's collision
    /// distance 2r₁. Default 1.0.
    pub collision_distance: f64,
    /// Added to `collision_distance` for the barrier's safe distance D (m): covers the
    /// sampled-data hold (‖Δv‖·dt per period) and rounding. Default 0.1.
    pub margin: f64,
    /// Class-K gain γ of ḣ ≥ −γh (1/s): how fast a pair may use up its braking margin.
    /// Default 2.0.
    pub gamma: f64,
    /// Fraction of a vessel's inscribed input acceleration it counts on for braking
    /// (α = fraction × radius; dimensionless, in (0, 1]); the rest is left for the drift F.
    /// Default 0.5.
    pub braking_fraction: f64,
    /// Braking capacity taken when a vessel's inputs are unlimited (m/s²). Default 1.0.
    pub unlimited_braking: f64,
    /// Bound on each axis of the observer's error F − F̂ (m/s²), the ESO bound (38) treated
    /// as a disturbance. Default 0.05.
    pub estimate_error: f64,
    /// Neighbours farther than this are not constrained (m). It must exceed
    /// D + v_close²/(2α), the farthest a pair closing at v_close can be with h < 0: 4.4 m
    /// for two USVs at 20 N and 10 N·m (α = 0.385 m/s², the give-way vessel's own) closing at
    /// twice `max_speed`. Default 5.0.
    pub range: f64,
    /// Yaw rate above which no yaw moment may turn a vessel faster (rad/s); from half of it
    /// the moment allowed in that sense tapers linearly to zero. It keeps the hand point's
    /// drift F (whose centripetal terms u·r and L·r² grow with the yaw rate) within what
    /// `braking_fraction` leaves for it. Default 1.0.
    pub max_yaw_rate: f64,
    /// Speed of the controlled point the filter keeps below (m/s), by ḣ ≥ −γh on
    /// h = max_speed − ‖v‖: the hull's damping, part of the drift F, grows with speed.
    /// Default 0.8.
    pub max_speed: f64,
    /// Where a barrier presses, the nominal G·u is shifted to own starboard by this many times
    /// own braking capacity α before the projection (dimensionless), so a choice between sides
    /// falls to starboard, and the shift keeps its weight against what the agent can deliver
    /// (1.0 m/s² for a USV at 20 N and 10 N·m, 6.3 m/s² for the generated UAVs). Enough that a
    /// give-way vessel pressed by a barrier toward port-astern brakes and turns to starboard
    /// instead (at 1.5 it still turns to port first, `tests/encounters.rs`), and that UAVs
    /// swapping across a circle circulate instead of jamming (`tests/safety.rs`). Default 2.6.
    pub starboard_bias: f64,
    /// Bound on any other vessel's acceleration (m/s²) for a neighbour's state that is
    /// `age` old: its barrier's safe distance grows by the farthest the other may be from
    /// the view, ½·a·age² (plus speed × age when the view is held, not extrapolated), so the
    /// barrier holds on stale states (`docs/communication.md`). A bound to set for the
    /// team's vessels; the default is not derived from a hull. Default 1.5.
    pub max_acceleration: f64,
}

impl Default for CbfParams {
    fn default() -> Self {
        Self {
            collision_distance: 1.0,
            margin: 0.1,
            gamma: 2.0,
            braking_fraction: 0.5,
            unlimited_braking: 1.0,
            estimate_error: 0.05,
            range: 5.0,
            max_yaw_rate: 1.0,
            max_speed: 0.8,
            starboard_bias: 2.6,
            max_acceleration: 1.5,
        }
    }
}

/// A parameter out of its range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SafetyError {
    /// A parameter outside its domain (not finite, not positive, or negative).
    #[error(transparent)]
    Param(#[from] ParamError),
    /// The braking fraction is outside (0, 1].
    #[error("braking_fraction must be in (0, 1], got {value}")]
    BrakingFraction {
        /// Its value.
        value: f64,
    },
    /// A per-agent list of the wrong length.
    #[error("{field}: expected one value per agent ({expected}), got {given}")]
    AgentCount {
        /// The list.
        field: &'static str,
        /// Agents.
        expected: usize,
        /// Flags given.
        given: usize,
    },
    /// The range does not reach beyond the safe distance.
    #[error(
        "range must exceed the safe distance {distance} m (collision_distance, or two reaches, plus margin), got {value}"
    )]
    RangeTooShort {
        /// collision_distance + margin (m).
        distance: f64,
        /// The range (m).
        value: f64,
    },
}

impl SafetyError {
    /// The parameter at fault.
    pub fn field(&self) -> &'static str {
        match self {
            Self::Param(e) => e.field(),
            Self::AgentCount { field, .. } => field,
            Self::BrakingFraction { .. } => "braking_fraction",
            Self::RangeTooShort { .. } => "range",
        }
    }
}

impl CbfParams {
    /// Checks every parameter.
    ///
    /// # Errors
    /// The first one out of range, by name.
    pub fn validate(&self) -> Result<(), SafetyError> {
        param::positive(&[
            ("collision_distance", self.collision_distance),
            ("gamma", self.gamma),
            ("unlimited_braking", self.unlimited_braking),
            ("range", self.range),
            ("max_yaw_rate", self.max_yaw_rate),
            ("max_speed", self.max_speed),
        ])?;
        param::non_negative(&[
            ("margin", self.margin),
            ("estimate_error", self.estimate_error),
            ("starboard_bias", self.starboard_bias),
            ("max_acceleration", self.max_acceleration),
        ])?;
        let f = self.braking_fraction;
        if !(f > 0.0 && f <= 1.0) {
            return Err(SafetyError::BrakingFraction { value: f });
        }
        let distance = self.safe_distance();
        if self.range <= distance {
            return Err(SafetyError::RangeTooShort {
                distance,
                value: self.range,
            });
        }
        Ok(())
    }

    /// The barrier's safe distance D = collision distance + margin (m).
    pub fn safe_distance(&self) -> f64 {
        self.collision_distance + self.margin
    }

    /// The braking capacity α (m/s²) of a vessel whose deliverable G·u is `inputs`:
    /// `braking_fraction` times the radius of the largest disc about 0 inside the set, or
    /// `unlimited_braking` when an input is unlimited.
    pub fn braking(&self, inputs: &InputSet) -> f64 {
        let radius = inscribed_radius(inputs);
        if radius.is_finite() {
            self.braking_fraction * radius
        } else {
            self.unlimited_braking
        }
    }
}

/// How far (m) the other vessel may now be from where `view`, `age` seconds old, puts it:
/// ½·a·age² for accelerations up to `max_acceleration` when the view was extrapolated at
/// its velocity, plus speed × age when it is held. 0 for a current view.
fn stale_spread(view: &NeighbourView, p: &CbfParams) -> f64 {
    if view.age <= 0.0 {
        return 0.0;
    }
    let drift = if view.extrapolated {
        0.0
    } else {
        view.velocity.norm() * view.age
    };
    0.5 * p.max_acceleration * view.age * view.age + drift
}

/// The filter for a team: each vessel's braking capacity, the parameters and a reused
/// constraint buffer.
#[derive(Debug, Clone, PartialEq)]
pub struct CbfFilter {
    params: CbfParams,
    /// α per agent (m/s²); 0 for a neighbour that does not cooperate (own vessel then takes
    /// the whole pair's responsibility).
    braking: Vec<f64>,
    /// Per agent, whether it keeps the COLREGs roles (vessels) or shares every pair by
    /// braking capacity (UAVs).
    colregs: Vec<bool>,
    /// Per agent, the radius about its controlled point that must stay clear (m): a pair's
    /// barrier keeps the two points reach_i + reach_j + margin apart.
    reach: Vec<f64>,
}

/// The working memory of one thread of a [`CbfFilter`]: the half-planes of one agent's QP.
#[derive(Debug, Clone, Default)]
pub struct CbfScratch {
    planes: Vec<HalfPlane>,
    /// The loosened constraints of an infeasible step.
    loosened: Vec<HalfPlane>,
}

impl CbfFilter {
    /// A filter for agents with braking capacities `braking` (m/s², one per agent, indexed
    /// like the controller's agents; see [`CbfParams::braking`]).
    ///
    /// # Errors
    /// An invalid parameter, or a braking capacity that is negative or not finite.
    pub fn new(params: CbfParams, braking: Vec<f64>) -> Result<Self, SafetyError> {
        params.validate()?;
        if let Some(&value) = braking.iter().find(|a| !(**a >= 0.0 && a.is_finite())) {
            return Err(SafetyError::Param(ParamError::Negative {
                field: "braking",
                value,
            }));
        }
        Ok(Self {
            params,
            colregs: vec![true; braking.len()],
            reach: vec![0.5 * params.collision_distance; braking.len()],
            braking,
        })
    }

    /// The filter with per-agent COLREGs flags: `false` for an agent (a UAV) that shares every
    /// pair in proportion to braking capacity instead of by give-way and stand-on roles.
    /// Without this call every agent keeps the roles.
    ///
    /// # Errors
    /// [`SafetyError::AgentCount`] when `colregs` has not one flag per agent.
    pub fn with_colregs(mut self, colregs: Vec<bool>) -> Result<Self, SafetyError> {
        if colregs.len() != self.braking.len() {
            return Err(SafetyError::AgentCount {
                field: "colregs",
                expected: self.braking.len(),
                given: colregs.len(),
            });
        }
        self.colregs = colregs;
        Ok(self)
    }

    /// The filter with per-agent reaches (m): the radius about each agent's controlled point
    /// that must stay clear of any other's, such as how far its hull extends from its hand
    /// point (`petrel_vehicles::hull::Hull::reach`). Without this call every agent reaches
    /// `collision_distance` / 2.
    ///
    /// # Errors
    /// [`SafetyError::AgentCount`] when `reach` has not one value per agent; a reach that is
    /// negative or not finite; [`SafetyError::RangeTooShort`] when two reaches and the margin
    /// exceed the range.
    pub fn with_reach(mut self, reach: Vec<f64>) -> Result<Self, SafetyError> {
        if reach.len() != self.braking.len() {
            return Err(SafetyError::AgentCount {
                field: "reach",
                expected: self.braking.len(),
                given: reach.len(),
            });
        }
        if let Some(&value) = reach.iter().find(|r| !(**r >= 0.0 && r.is_finite())) {
            return Err(SafetyError::Param(ParamError::Negative {
                field: "reach",
                value,
            }));
        }
        let distance = 2.0 * reach.iter().fold(0.0, |m: f64, r| m.max(*r)) + self.params.margin;
        if self.params.range <= distance {
            return Err(SafetyError::RangeTooShort {
                distance,
                value: self.params.range,
            });
        }
        self.reach = reach;
        Ok(self)
    }

    /// The filter with vessels outside the team (traffic ships), numbered after the agents
    /// in the order of `radii`, each the radius (m) of the disc it occupies. They do not
    /// cooperate: α = 0, so every agent takes the whole of each such pair on its own braking.
    ///
    /// # Errors
    /// A radius that is negative or not finite; [`SafetyError::RangeTooShort`] when a radius,
    /// the largest agent's reach and the margin exceed the range.
    pub fn with_traffic(mut self, radii: &[f64]) -> Result<Self, SafetyError> {
        if let Some(&value) = radii.iter().find(|r| !(**r >= 0.0 && r.is_finite())) {
            return Err(SafetyError::Param(ParamError::Negative {
                field: "traffic.radius",
                value,
            }));
        }
        let reach = self.reach.iter().fold(0.0, |m: f64, r| m.max(*r));
        let distance = reach + radii.iter().fold(0.0, |m: f64, r| m.max(*r)) + self.params.margin;
        if self.params.range <= distance {
            return Err(SafetyError::RangeTooShort {
                distance,
                value: self.params.range,
            });
        }
        self.braking.extend(radii.iter().map(|_| 0.0));
        self.colregs.extend(radii.iter().map(|_| false));
        self.reach.extend_from_slice(radii);
        Ok(self)
    }

    /// The parameters.
    pub fn params(&self) -> &CbfParams {
        &self.params
    }

    /// Agent `i`'s braking capacity α (m/s²).
    pub fn braking(&self, i: usize) -> f64 {
        self.braking[i]
    }

    /// The range a pair of agents closing at twice `max_speed` needs (m): the largest
    /// D + (2v̄)²/(2α) over pairs of agents, D their safe distance and α the weaker one's
    /// braking capacity, as it would give way alone (assumption 6 of `docs/safety.md`). The
    /// filter's `range` should exceed it; infinite when an agent cannot brake at all.
    pub fn needed_range(&self, agents: usize) -> f64 {
        let reach = self.reach[..agents].iter().fold(0.0, |m: f64, r| m.max(*r));
        let alpha = self.braking[..agents]
            .iter()
            .fold(f64::INFINITY, |m: f64, a| m.min(*a));
        let closing = 2.0 * self.params.max_speed;
        2.0 * reach + self.params.margin + closing * closing / (2.0 * alpha)
    }
}

impl SafetyFilter for CbfFilter {
    type Scratch = CbfScratch;

    /// At most every other vessel plus the hard set and the speed: sized once, so no step
    /// ever allocates.
    fn scratch(&self) -> CbfScratch {
        let most = self.braking.len() + 8;
        CbfScratch {
            planes: Vec::with_capacity(most),
            loosened: Vec::with_capacity(most),
        }
    }

    fn range(&self) -> f64 {
        self.params.range
    }

    fn filter(&self, input: &SafetyInput<'_>, scratch: &mut CbfScratch) -> (Vec2, SafetyReport) {
        let p = &self.params;
        let own = input.own;
        let alpha_own = self.braking[input.agent];
        let reach_own = self.reach[input.agent];
        let CbfScratch { planes, loosened } = scratch;
        planes.clear();
        // The observer's error per axis moves nᵀa by at most ‖n‖₁ε ≤ √2ε.
        let robust = std::f64::consts::SQRT_2 * p.estimate_error;
        input_planes(&input.inputs, own.yaw_rate, p.max_yaw_rate, planes);
        // The hard constraints: the input set and the yaw-rate governor, never empty.
        let hard = planes.len();
        let mut report = SafetyReport::default();
        let bow = Vec2::new(own.heading.cos(), own.heading.sin());
        let obstacles = input.obstacle_views(self.range());
        for view in input.neighbours.iter().copied().chain(obstacles) {
            let view = &view;
            let alpha_other = self.braking[view.agent];
            // COLREGs roles by the APF's sectors: with the other ahead or to starboard (zones
            // A–C) own gives way and takes the whole pair on its own braking (as against a
            // vessel that does not cooperate); otherwise own stands on and keeps only its
            // share of the pair's joint barrier, a backstop that binds later (Rule 17(b)).
            // An agent without the rules (a UAV) keeps its share of every pair.
            let gives_way = alpha_other == 0.0
                || (self.colregs[input.agent]
                    && role_toward(bow, &(view.position - own.position)) == Role::GiveWay);
            let alpha = if gives_way {
                alpha_own
            } else {
                alpha_own + alpha_other
            };
            let barrier = PairBarrier::new(
                own.position,
                own.velocity,
                view.position,
                view.velocity,
                alpha,
                reach_own + self.reach[view.agent] + p.margin + stale_spread(view, p),
            );
            if barrier.value < report.min_barrier {
                report.min_barrier = barrier.value;
                report.closest = Some(view.agent);
            }
            // Own share of nᵀ(aᵢ − aⱼ) ≥ b (all of it when giving way, else in proportion to
            // braking capacity), on aᵢ = F̂ + w with F̂ off by at most the observer's error.
            let share = if gives_way { 1.0 } else { alpha_own / alpha };
            let offset = share * barrier.required(p.gamma) + robust
                - barrier.normal.dot(&input.lumped_estimate);
            report.constraints += 1;
            // A plane the whole input set satisfies, by a margin above the QP's tolerance,
            // changes no solution: it is left out, which keeps the QPs short in a crowd.
            if least_along(&input.inputs, &barrier.normal) <= offset + 1e-9 * offset.abs().max(1.0)
            {
                planes.push(HalfPlane::new(barrier.normal, offset));
            }
        }
        let barriers = planes.len();
        // ‖v‖ ≤ v̄: d‖v‖/dt = v̂ᵀ(F̂ + w) ≤ γ(v̄ − ‖v‖), with the observer's error. Last, so
        // that it is the first constraint given up.
        let speed = own.velocity.norm();
        if speed > 0.0 {
            let along = own.velocity / speed;
            let offset =
                along.dot(&input.lumped_estimate) + robust - p.gamma * (p.max_speed - speed);
            planes.push(HalfPlane::new(-along, offset));
        }
        // The nominal brought inside the hard set: a saturated nominal lies far outside it, and
        // measured from there the least correction slides along a barrier to whichever side
        // keeps the most of the unattainable command. A vessel's nominal keeps its direction:
        // clipped to the nearest point, a hull a few degrees off the line to its slot asks for
        // that whole error as a lateral acceleration, which cancels the starboard shift below
        // and holds two vessels meeting head-on bow to bow. A UAV's is the nearest point, what
        // its actuators deliver: its roundabout circulates faster so (`docs/safety.md`).
        let nominal = if self.colregs[input.agent] {
            along_its_direction(input.nominal, &planes[..hard])
        } else {
            closest_point(input.nominal, &planes[..hard]).unwrap_or(input.nominal)
        };
        // The speed cap is given up when not all can be met: it guards the drift's size, the
        // barriers guard the separation.
        let mut command = None;
        for end in [planes.len(), barriers] {
            let planes = &planes[..end];
            let Ok(w) = closest_point(nominal, planes) else {
                continue;
            };
            if w == nominal {
                command = Some(w);
                break;
            }
            report.active = true;
            // Where a barrier presses, a choice between sides falls to starboard (−90° from
            // the heading). The same constraints, so feasible again unless rounding says
            // otherwise.
            let pressed = planes[hard..barriers].iter().any(|h| h.slack(&w) <= 1e-9);
            command = Some(if pressed {
                // Starboard of the bow, or for an agent without a bow to steer by (a UAV) of
                // its course, or of the course it wants when it has stopped: the same sense
                // of turn for every agent, a roundabout rather than a stand-off.
                let forward = if self.colregs[input.agent] {
                    bow
                } else if own.velocity.norm() > 1e-3 {
                    own.velocity.normalize()
                } else {
                    nominal.try_normalize(1e-12).unwrap_or_else(Vec2::zeros)
                };
                let starboard = Vec2::new(forward.y, -forward.x) * (p.starboard_bias * alpha_own);
                closest_point(nominal + starboard, planes).unwrap_or(w)
            } else {
                w
            });
            break;
        }
        let command = command.unwrap_or_else(|| {
            report.active = true;
            report.infeasible = true;
            // Every barrier loosened by the least amount that makes them feasible together,
            // and of that set the G·u closest to stopping within one period: the most braking
            // the limits allow. The hard set is a box less at most 90 % of one axis, never
            // empty; 0 stands in should rounding ever claim otherwise.
            let stop = -own.velocity / input.dt - input.lumped_estimate;
            least_violation(stop, &planes[..barriers], hard, loosened)
                .map_or_else(|_| Vec2::zeros(), |(w, _)| w)
        });
        (command, report)
    }
}
