//! Step 1 of "How to add a vehicle model" (`docs/ARCHITECTURE.md`) from outside the crate: a
//! kind of vehicle written with public items only, implementing `Vehicle`, is measured,
//! commanded, fed back to the observer and advanced exactly as the runner does with a `Body`,
//! and the formation controller (24)–(26) brings a team of them to its slots. The trait's
//! default methods (`measure`, `fault`, `is_sound`) serve it unchanged.

use petrel_consensus::CommGraph;
use petrel_core::{Mat2, Vec2, Vec3};
use petrel_formation::petrel_altitude::{AltitudeReference, PdAltitude};
use petrel_formation::petrel_apf::NoAvoidance;
use petrel_formation::petrel_observer::{Eso, EsoParams};
use petrel_formation::{AgentCommand, AgentKind, AgentSpec, FormationController, LeaderState};
use petrel_sim::body::{BodyInput, Vehicle};
use petrel_sim::laws::DisturbanceModel;
use petrel_vehicles::disturbance::NoDisturbance;

/// A puck on the water: a point mass (kg) pushed by a force in x-y and by a steady current it
/// does not know, `[x, y, vx, vy]`.
#[derive(Debug, Clone)]
struct Puck {
    mass: f64,
    /// The current's push (m/s²).
    push: Vec2,
    state: [f64; 4],
}

impl Puck {
    fn acceleration(&self, input: &BodyInput) -> Vec2 {
        let BodyInput::Usv(force) = input else {
            unreachable!("a puck is given a force")
        };
        self.input_matrix() * force
    }
}

impl Vehicle for Puck {
    fn kind(&self) -> AgentKind {
        AgentKind::Usv
    }

    fn position(&self) -> Vec2 {
        Vec2::new(self.state[0], self.state[1])
    }

    fn velocity(&self) -> Vec2 {
        Vec2::new(self.state[2], self.state[3])
    }

    fn heading(&self) -> f64 {
        self.state[3].atan2(self.state[2])
    }

    fn input_matrix(&self) -> Mat2 {
        Mat2::identity() / self.mass
    }

    fn lumped(&self, _t: f64, _d: &DisturbanceModel) -> Vec2 {
        self.push
    }

    fn input(&self, xy: &Vec2, _vertical: f64) -> BodyInput {
        BodyInput::Usv(*xy)
    }

    fn applied_acceleration(&self, input: &BodyInput) -> Vec2 {
        self.acceleration(input)
    }

    /// Exact for a force held over the period, whatever the substeps.
    fn advance(
        &mut self,
        _t: f64,
        input: &BodyInput,
        _d: &DisturbanceModel,
        period: f64,
        _substeps: usize,
    ) {
        let a = self.acceleration(input) + self.push;
        let (x, v) = (self.position(), self.velocity());
        let x = x + v * period + a * (0.5 * period * period);
        let v = v + a * period;
        self.state = [x.x, x.y, v.x, v.y];
    }

    fn state(&self) -> (&[f64], &'static [&'static str]) {
        (&self.state, &["x", "y", "vx", "vy"])
    }
}

#[test]
fn a_vehicle_written_outside_the_crate_closes_the_formation_loop() {
    let (n, dt) = (5, 0.01);
    let offsets: Vec<Vec2> = (0..n)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / n as f64;
            Vec2::new(a.cos(), a.sin()) * 3.0
        })
        .collect();
    let mut pucks: Vec<Puck> = (0..n)
        .map(|i| Puck {
            mass: 2.0 + i as f64,
            push: Vec2::new(0.2, -0.1 * i as f64),
            state: [0.5 * i as f64, -1.0, 0.0, 0.0],
        })
        .collect();
    let specs = offsets
        .iter()
        .map(|&offset| AgentSpec::<_, PdAltitude> {
            kind: AgentKind::Usv,
            gain: 2.0,
            offset,
            observer: Eso::<2>::new(EsoParams::bandwidth(40.0), dt).unwrap(),
            altitude: None,
            input_bound: Vec2::repeat(f64::INFINITY),
        })
        .collect();
    let mut controller =
        FormationController::new(CommGraph::paper_section4(), specs, NoAvoidance).unwrap();
    let altitude = AltitudeReference {
        c_p: 0.0,
        c_v: 0.0,
        c_v_dot: 0.0,
    };
    let calm = DisturbanceModel::None(NoDisturbance);
    let mut out = vec![AgentCommand::default(); n];
    let mut measurements: Vec<_> = pucks.iter().map(Vehicle::measure).collect();
    controller.initialise(&measurements);
    let mut leader = LeaderState {
        position: Vec2::zeros(),
        velocity: Vec2::new(0.5, 0.0),
    };
    for k in 0..6000u32 {
        let t = f64::from(k) * dt;
        leader.position = leader.velocity * t;
        measurements.clear();
        measurements.extend(pucks.iter().map(Vehicle::measure));
        controller
            .compute(t, &measurements, &leader, &altitude, dt, &mut out)
            .unwrap();
        let inputs: Vec<BodyInput> = (pucks.iter().zip(&out))
            .map(|(p, o)| p.input(&o.input, o.vertical))
            .collect();
        controller.observe(&measurements, |i| pucks[i].applied_acceleration(&inputs[i]));
        for (p, input) in pucks.iter_mut().zip(&inputs) {
            p.advance(t, input, &calm, dt, 4);
        }
    }
    let t = 6000.0 * dt;
    for (i, p) in pucks.iter().enumerate() {
        assert!(p.is_sound() && p.fault().is_none());
        let slot = leader.velocity * t + offsets[i];
        let off = (p.position() - slot).norm();
        assert!(off < 0.01, "puck {i} is {off} m from its slot");
        assert!((p.velocity() - leader.velocity).norm() < 0.01);
        // The observer found the current through the puck's G and its lumped term.
        let found = out[i].lumped_estimate;
        assert!(
            (found - p.lumped(t, &calm)).norm() < 1e-3,
            "puck {i}: {found}"
        );
    }
}

#[test]
fn the_default_checks_name_the_vehicles_own_components() {
    let puck = Puck {
        mass: 1.0,
        push: Vec2::zeros(),
        state: [1.0, 2.0, 0.0, 0.0],
    };
    let m = puck.measure();
    assert_eq!(m.position, Vec2::new(1.0, 2.0));
    assert_eq!((m.yaw_rate, m.altitude), (0.0, None));
    assert_eq!(puck.body_velocity(), None::<Vec3>);
    assert_eq!(puck.centre(), puck.position());
    for (k, name) in ["x", "y", "vx", "vy"].into_iter().enumerate() {
        for bad in [f64::NAN, 2e6, f64::NEG_INFINITY] {
            let mut p = puck.clone();
            p.state[k] = bad;
            assert!(!p.is_sound());
            let (named, value) = p.fault().unwrap();
            assert_eq!(named, name);
            assert_eq!(value.to_bits(), bad.to_bits());
        }
    }
}
