//! Building the laws, disturbances and plants a validated scenario describes.

use super::schema::{
    AgentFile, AltitudeLaw, AvoidanceLaw, DisturbanceSpec, SafetyFilterKind, UavModel,
};
use super::{AgentConfig, Scenario};
use crate::body::Vehicle;
use crate::body::{Body, FullUav, ReducedUav, UsvHull};
use crate::laws::{Altitude, Avoidance, DisturbanceModel, Observer, Safety};
use petrel_altitude::{AdaptiveFuzzyAltitude, PdAltitude};
use petrel_apf::NoAvoidance;
use petrel_apf::{ClassicApf, ImprovedApf, Rings};
use petrel_core::frames::deg;
use petrel_core::{Vec2, Vec3};
use petrel_formation::InputSet;
use petrel_observer::{Eso, NoObserver};
use petrel_safety::CbfFilter;
use petrel_vehicles::disturbance::NoDisturbance;
use petrel_vehicles::disturbance::{ConstantDisturbance, PaperDisturbance, RandomGust};
use petrel_vehicles::quadrotor::{Quadrotor, ReducedQuadrotor};
use petrel_vehicles::usv::Usv;

impl Scenario {
    /// The avoidance law, built.
    ///
    /// # Panics
    /// Never: the parameters were validated.
    pub fn avoidance(&self) -> Avoidance {
        let p = self.file.avoidance.params;
        match self.file.avoidance.law {
            AvoidanceLaw::Improved => Avoidance::Improved(ImprovedApf::new(p).expect("validated")),
            AvoidanceLaw::Classic => Avoidance::Classic(ClassicApf::new(p).expect("validated")),
            AvoidanceLaw::None => Avoidance::None(NoAvoidance),
        }
    }

    /// The safety filter, built: the CBF filter gets each agent's braking capacity from its
    /// actuator limits (a UAV's at hover, within its thrust and tilt), the COLREGs roles for
    /// the USVs only, and each agent's reach under the collision criterion.
    ///
    /// # Panics
    /// Never: the parameters were validated.
    pub fn safety(&self) -> Safety {
        let spec = &self.file.safety;
        match spec.filter {
            SafetyFilterKind::None => Safety::None,
            SafetyFilterKind::Cbf => {
                let braking = self
                    .agents
                    .iter()
                    .enumerate()
                    .map(|(i, a)| {
                        spec.params.braking(&InputSet {
                            input_matrix: self.initial_body(i).input_matrix(),
                            bound: a.input_bound(),
                        })
                    })
                    .collect();
                // The COLREGs bind vessels; UAVs share every pair by braking capacity.
                let colregs = self.agents.iter().map(|a| !a.is_uav()).collect();
                let reach = self
                    .file
                    .agents
                    .iter()
                    .map(|a| a.reach(spec.collision_criterion, spec.params.collision_distance))
                    .collect();
                Safety::Cbf(
                    CbfFilter::new(spec.params, braking)
                        .and_then(|f| f.with_colregs(colregs))
                        .and_then(|f| f.with_reach(reach))
                        .and_then(|f| {
                            // Obstacles after the ships: points of their boundaries.
                            let radii: Vec<f64> = self
                                .file
                                .traffic
                                .iter()
                                .map(|s| s.radius)
                                .chain(self.file.obstacles.iter().map(|_| 0.0))
                                .collect();
                            f.with_traffic(&radii)
                        })
                        .expect("validated"),
                )
            }
        }
    }

    /// With the CBF filter, its `range` and the range a pair closing at twice the speed cap
    /// needs ([`petrel_safety::CbfFilter::needed_range`], assumption 6 of `docs/safety.md`) when the first
    /// does not exceed the second: the filter cannot then promise a start from safety.
    pub fn short_range(&self) -> Option<(f64, f64)> {
        match self.safety() {
            Safety::Cbf(f) => {
                let (range, needed) = (f.params().range, f.needed_range(self.agents.len()));
                (range <= needed).then_some((range, needed))
            }
            Safety::None => None,
        }
    }

    /// With the CBF filter, the largest drift ‖F‖ (m/s²) assumption 2 of `docs/safety.md`
    /// leaves each agent: (1 − `braking_fraction`)·r_W − √2·`estimate_error`, r_W the
    /// radius of the largest disc inside its deliverable G·u (α_i / `braking_fraction`);
    /// ∞ when both its inputs are unlimited. `None` without the filter.
    pub fn drift_budgets(&self) -> Option<Vec<f64>> {
        let Safety::Cbf(f) = self.safety() else {
            return None;
        };
        let p = f.params();
        let budget = |(i, a): (usize, &AgentConfig)| {
            let bound = a.input_bound();
            if bound.x.is_infinite() && bound.y.is_infinite() {
                return f64::INFINITY;
            }
            let radius = f.braking(i) / p.braking_fraction;
            (1.0 - p.braking_fraction) * radius - std::f64::consts::SQRT_2 * p.estimate_error
        };
        Some(self.agents.iter().enumerate().map(budget).collect())
    }

    /// The rings of the scenario's avoidance parameters, by which the recorder judges every
    /// encounter whatever law acts (with none, the vessels still meet).
    pub fn encounter_rings(&self) -> Rings {
        self.file.avoidance.params.rings()
    }

    /// The range (m) within which a closing pair's encounter begins and its situation is
    /// fixed (`petrel_encounter::hold`): the detection radius r₃, or the safety filter's range
    /// when a filter acts and looks farther, so that the situation is the one before either
    /// acts on it.
    pub fn encounter_watch(&self) -> f64 {
        let r3 = self.encounter_rings().r3;
        match self.file.safety.filter {
            SafetyFilterKind::None => r3,
            SafetyFilterKind::Cbf => r3.max(self.file.safety.params.range),
        }
    }

    /// A fresh observer for one agent.
    ///
    /// # Panics
    /// Never: the gains were validated at this period.
    pub fn observer(&self) -> Observer {
        match self.file.controller.observer.eso_params() {
            Some(p) => Observer::Eso(Eso::new(p, self.dt).expect("validated")),
            None => Observer::None(NoObserver::new(self.dt)),
        }
    }

    /// A fresh altitude law for one UAV.
    ///
    /// # Panics
    /// Never: the parameters were validated.
    pub fn altitude_law(&self) -> Altitude {
        let a = &self.file.altitude;
        match a.law {
            AltitudeLaw::Adaptive => Altitude::Adaptive(
                AdaptiveFuzzyAltitude::new(a.adaptive.clone()).expect("validated"),
            ),
            AltitudeLaw::Pd => Altitude::Pd(PdAltitude::new(a.pd).expect("validated")),
        }
    }

    /// The disturbance acting on agent `index`.
    pub fn disturbance(&self, index: usize) -> DisturbanceModel {
        match self.file.disturbance {
            DisturbanceSpec::None => DisturbanceModel::None(NoDisturbance),
            DisturbanceSpec::Paper { usv_reading } => {
                DisturbanceModel::Paper(PaperDisturbance { usv_reading })
            }
            DisturbanceSpec::Constant {
                usv_force,
                usv_moment,
                uav_accel,
            } => DisturbanceModel::Constant(ConstantDisturbance {
                usv_force: Vec2::from(usv_force),
                usv_moment,
                uav_accel: Vec3::from(uav_accel),
            }),
            DisturbanceSpec::Gust {
                usv_force_rms,
                uav_accel_rms,
                omega_min,
                omega_max,
            } => {
                let seed = self
                    .file
                    .simulation
                    .seed
                    .wrapping_mul(0x9E37_79B9)
                    .wrapping_add(index as u64);
                DisturbanceModel::Gust(Box::new(RandomGust::new(
                    seed,
                    usv_force_rms,
                    uav_accel_rms,
                    omega_min,
                    omega_max,
                )))
            }
        }
    }

    /// Agent `i`'s true plant at t = 0.
    ///
    /// # Panics
    /// Never for an agent of this scenario (its parameters were validated).
    pub(crate) fn initial_body(&self, i: usize) -> Body {
        let uav_model = self.file.simulation.uav_model;
        match &self.agents[i].file {
            AgentFile::Usv {
                position,
                heading_deg,
                surge,
                sway,
                yaw_rate,
                params,
                ..
            } => {
                let model = Usv::new(*params).expect("validated");
                let state = model.state_from_hand_point(
                    &Vec2::from(*position),
                    deg(*heading_deg),
                    *surge,
                    *sway,
                    *yaw_rate,
                );
                Body::Usv(UsvHull::new(model, state))
            }
            AgentFile::Uav {
                position,
                velocity,
                params,
                attitude,
                ..
            } => match uav_model {
                UavModel::Reduced => Body::UavReduced(ReducedUav {
                    model: ReducedQuadrotor::new(*params).expect("validated"),
                    state: nalgebra::Vector6::new(
                        position[0],
                        position[1],
                        position[2],
                        velocity[0],
                        velocity[1],
                        velocity[2],
                    ),
                }),
                UavModel::Full => {
                    let mut state = nalgebra::SVector::<f64, 12>::zeros();
                    state.fixed_rows_mut::<3>(0).copy_from_slice(position);
                    state.fixed_rows_mut::<3>(3).copy_from_slice(velocity);
                    Body::UavFull(FullUav {
                        model: Quadrotor::new(*params, *attitude).expect("validated"),
                        state,
                    })
                }
            },
        }
    }
}
