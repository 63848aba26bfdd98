//! The world around the team at a step: the traffic ships as the team detects them, the
//! offsets on their paths and the guidance that turns them, and the noise on what each agent
//! measures of itself.

use super::Simulation;
use crate::scenario::Scenario;
use petrel_core::rng::SplitMix64;
use petrel_core::{Mat2, Vec2};
use petrel_formation::petrel_altitude::AltitudeController;
use petrel_formation::petrel_apf::{CollisionAvoidance, VesselState};
use petrel_formation::petrel_observer::DisturbanceObserver;
use petrel_formation::{
    AgentMeasurement, LeaderState, NeighbourChannel, NeighbourView, SafetyFilter,
};

/// The team's shared picture of the traffic ships (`[sensing.traffic]`): every `period` a
/// ship within `range` of some agent (a USV, or a UAV overhead) is detected, with noise; in
/// between each detection is extrapolated at its detected velocity and ages. A ship out of
/// every agent's range is lost.
#[derive(Debug, Clone)]
pub(super) struct Radar {
    rng: SplitMix64,
    range: f64,
    /// Between refreshes (s); 0 refreshes every step.
    period: f64,
    /// σ of position (m) and velocity (m/s).
    sigma: (f64, f64),
    next: f64,
    /// Each ship's last detection and its time.
    last: Vec<Option<(VesselState, f64)>>,
}

impl Radar {
    /// The scenario's radar, when its detection of the traffic is not perfect.
    pub(super) fn of(scenario: &Scenario) -> Option<Self> {
        let sensing = scenario.sensing();
        let detection = sensing.traffic;
        detection.imperfect().then(|| Self {
            // Its own stream, so the agents' noise does not depend on the traffic.
            rng: SplitMix64::new(sensing.seed ^ 0x5241_4441_5200_0000),
            range: detection.range_m.unwrap_or(f64::INFINITY),
            period: detection.rate_hz.map_or(0.0, |r| 1.0 / r),
            sigma: (detection.position_sigma_m, detection.velocity_sigma_m_s),
            next: 0.0,
            last: vec![None; scenario.traffic().len()],
        })
    }

    /// Into `views`, the ships (`truth`, numbered from `first`) as the team sees them at `t`,
    /// from the positions of `agents`, which carry the sensors.
    pub(super) fn detect(
        &mut self,
        t: f64,
        truth: &[VesselState],
        agents: &[AgentMeasurement],
        first: usize,
        views: &mut Vec<NeighbourView>,
    ) {
        let due = t + 1e-9 >= self.next;
        if due {
            self.next += self.period;
        }
        for (k, ship) in truth.iter().enumerate() {
            let in_range = agents
                .iter()
                .any(|m| (m.position - ship.position).norm() <= self.range);
            if !in_range {
                self.last[k] = None;
                continue;
            }
            if due {
                let (p, v) = self.sigma;
                let noise =
                    |rng: &mut SplitMix64, s: f64| Vec2::new(rng.normal(), rng.normal()) * s;
                let position = ship.position + noise(&mut self.rng, p);
                let velocity = ship.velocity + noise(&mut self.rng, v);
                let heading = velocity.y.atan2(velocity.x);
                self.last[k] = Some((VesselState::new(position, velocity, heading), t));
            }
            if let Some((d, at)) = self.last[k] {
                views.push(NeighbourView {
                    agent: first + k,
                    position: d.position + d.velocity * (t - at),
                    velocity: d.velocity,
                    heading: d.heading,
                    age: t - at,
                    extrapolated: true,
                });
            }
        }
    }
}

/// Seeded Gaussian noise on measurements (`[sensing]`), drawn in agent order, five normals
/// per agent and step whatever the σ, so a run is a pure function of its scenario.
#[derive(Debug, Clone)]
pub(super) struct Sensor {
    rng: SplitMix64,
    /// σ of position (m), velocity (m/s) and heading (rad).
    sigma: (f64, f64, f64),
}

impl Sensor {
    /// The scenario's noise on the agents' own measurements, when it asks for any.
    pub(super) fn of(scenario: &Scenario) -> Option<Self> {
        let sensing = scenario.sensing();
        sensing.noisy().then(|| Self {
            rng: SplitMix64::new(sensing.seed),
            sigma: (
                sensing.position_sigma_m,
                sensing.velocity_sigma_m_s,
                sensing.heading_sigma_deg.to_radians(),
            ),
        })
    }

    /// What an agent senses of its true state `truth`. A USV's input matrix G(ψ) turns with
    /// the heading it believes, as the law would compute it from the compass.
    pub(super) fn sense(&mut self, truth: &AgentMeasurement, usv: bool) -> AgentMeasurement {
        let (p, v, h) = self.sigma;
        let mut m = *truth;
        m.position += Vec2::new(self.rng.normal(), self.rng.normal()) * p;
        m.velocity += Vec2::new(self.rng.normal(), self.rng.normal()) * v;
        let error = self.rng.normal() * h;
        m.heading += error;
        if usv {
            let (sin, cos) = error.sin_cos();
            m.input_matrix = Mat2::new(cos, -sin, sin, cos) * m.input_matrix;
        }
        m
    }
}

impl<O, A, H, C, S> Simulation<O, A, H, C, S>
where
    O: DisturbanceObserver,
    A: CollisionAvoidance,
    H: AltitudeController,
    C: NeighbourChannel,
    S: SafetyFilter,
{
    /// What moves by itself at time `t`: the traffic ships and the offsets on their paths,
    /// turned by the guidance where it steers a USV off its route; handed to the controller
    /// before it computes.
    pub(super) fn move_world(&mut self, t: f64, leader: &LeaderState) {
        let s = &self.scenario;
        if !s.traffic().is_empty() {
            let n = self.bodies.len();
            self.traffic.clear();
            self.traffic
                .extend(s.traffic().iter().map(|ship| ship.at(t)));
            self.traffic_views.clear();
            if let Some(radar) = &mut self.radar {
                radar.detect(
                    t,
                    &self.traffic,
                    &self.measurements,
                    n,
                    &mut self.traffic_views,
                );
            } else {
                self.traffic_views
                    .extend(self.traffic.iter().enumerate().map(|(k, v)| NeighbourView {
                        agent: n + k,
                        position: v.position,
                        velocity: v.velocity,
                        heading: v.heading,
                        age: 0.0,
                        extrapolated: false,
                    }));
            }
            self.controller.set_traffic(&self.traffic_views);
        }
        if self.offset_paths.is_empty() {
            return;
        }
        for (k, path) in self.offset_paths.iter().enumerate() {
            (self.offsets[k], self.offset_rates[k]) = path.at(t);
        }
        if let Some(g) = &mut self.guidance {
            let vessel = |m: &AgentMeasurement| VesselState::new(m.position, m.velocity, m.heading);
            let seen = sensed_or_true(self.sensor.as_ref(), &self.sensed, &self.measurements);
            let usvs = seen
                .iter()
                .enumerate()
                .filter(|(i, _)| !s.agents()[*i].is_uav())
                .map(|(i, m)| (i, vessel(m)));
            // The ships as the team sees them.
            let ships = self.traffic_views.iter().map(|v| (v.agent, v.vessel()));
            g.grid
                .rebuild(usvs.clone().chain(ships), |(_, v)| v.position);
            for (i, own) in usvs {
                g.nearby.clear();
                g.grid.for_each_candidate(&own.position, |&(j, v)| {
                    if j != i {
                        g.nearby.push((j, v));
                    }
                });
                let route_velocity = leader.velocity + self.offset_rates[i];
                g.law
                    .steer(&mut g.courses[i], &own, route_velocity, &g.nearby, s.dt());
                self.offsets[i] += g.courses[i].detour;
                self.offset_rates[i] += g.courses[i].rate;
            }
        }
        self.controller
            .set_offsets(&self.offsets, &self.offset_rates);
    }
}

/// What the agents measured this step: the sensed measurements when there is a sensor, else
/// the true ones.
pub(super) fn sensed_or_true<'a>(
    sensor: Option<&Sensor>,
    sensed: &'a [AgentMeasurement],
    truth: &'a [AgentMeasurement],
) -> &'a [AgentMeasurement] {
    if sensor.is_some() { sensed } else { truth }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The sensed errors have the configured σ on every component, and the USV's G turns
    /// with the heading error.
    #[test]
    fn the_sensor_adds_noise_of_the_configured_sigma() {
        let truth = AgentMeasurement {
            position: Vec2::new(1.0, 2.0),
            velocity: Vec2::new(0.5, 0.0),
            heading: 0.3,
            yaw_rate: 0.0,
            input_matrix: Mat2::new(0.04, -0.1, 0.01, 0.5),
            altitude: None,
        };
        let mut sensor = Sensor {
            rng: SplitMix64::new(3),
            sigma: (0.2, 0.05, 0.02),
        };
        let n = 20_000;
        let mut sq = [0.0; 5];
        for _ in 0..n {
            let m = sensor.sense(&truth, true);
            let e = [
                m.position.x - 1.0,
                m.position.y - 2.0,
                m.velocity.x - 0.5,
                m.velocity.y,
                m.heading - 0.3,
            ];
            for (s, e) in sq.iter_mut().zip(e) {
                *s += e * e;
            }
            let (sin, cos) = (m.heading - 0.3).sin_cos();
            let turned = Mat2::new(cos, -sin, sin, cos) * truth.input_matrix;
            assert!((m.input_matrix - turned).norm() < 1e-15);
        }
        for (k, sigma) in [0.2, 0.2, 0.05, 0.05, 0.02].into_iter().enumerate() {
            let measured = (sq[k] / f64::from(n)).sqrt();
            assert!(
                (measured / sigma - 1.0).abs() < 0.03,
                "component {k}: σ {measured} against {sigma}"
            );
        }
    }
}
