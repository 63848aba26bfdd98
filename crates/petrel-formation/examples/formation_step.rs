//! The formation controller (24)–(26) on its own, driving five double integrators
//! (G = I in (11)) on the paper's graph after a leader moving at 0.5 m/s. Each agent is pushed
//! by an unknown constant acceleration that its ESO estimates and the law cancels. The team
//! starts bunched at the origin and settles into a pentagon around the leader.
//!
//! `cargo run -p petrel-formation --example formation_step`

use petrel_core::{Mat2, Vec2};
use petrel_formation::petrel_altitude::{AltitudeReference, PdAltitude};
use petrel_formation::petrel_apf::NoAvoidance;
use petrel_formation::petrel_consensus::CommGraph;
use petrel_formation::petrel_observer::{Eso, EsoParams};
use petrel_formation::{
    AgentCommand, AgentKind, AgentMeasurement, AgentSpec, FormationController, LeaderState,
};

fn main() {
    let (n, dt) = (5, 0.01);
    let offsets: Vec<Vec2> = (0..n)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / n as f64;
            Vec2::new(a.cos(), a.sin()) * 2.0
        })
        .collect();
    let specs = offsets
        .iter()
        .map(|&offset| AgentSpec::<_, PdAltitude> {
            kind: AgentKind::Usv,
            gain: 2.0,
            offset,
            observer: Eso::<2>::new(EsoParams::bandwidth(40.0), dt).expect("valid gains"),
            altitude: None,
            input_bound: Vec2::repeat(f64::INFINITY),
        })
        .collect();
    let mut controller = FormationController::new(CommGraph::paper_section4(), specs, NoAvoidance)
        .expect("one spec per graph node");
    // Unknown to the controller: a constant push on each agent (m/s²).
    let push: Vec<Vec2> = (0..n).map(|i| Vec2::new(0.3, -0.2 * i as f64)).collect();
    let mut measurements: Vec<AgentMeasurement> = (0..n)
        .map(|i| AgentMeasurement {
            position: Vec2::new(0.1 * i as f64, 0.0),
            velocity: Vec2::zeros(),
            heading: 0.0,
            yaw_rate: 0.0,
            input_matrix: Mat2::identity(),
            altitude: None,
        })
        .collect();
    controller.initialise(&measurements);
    let mut out = vec![AgentCommand::default(); n];
    let altitude = AltitudeReference {
        c_p: 0.0,
        c_v: 0.0,
        c_v_dot: 0.0,
    };
    let mut worst = 0.0;
    for k in 0..6000u32 {
        let t = f64::from(k) * dt;
        let leader = LeaderState {
            position: Vec2::new(0.5 * t, 0.0),
            velocity: Vec2::new(0.5, 0.0),
        };
        controller
            .step(t, &measurements, &leader, &altitude, dt, &mut out)
            .expect("G = I is invertible");
        worst = 0.0;
        for (i, m) in measurements.iter_mut().enumerate() {
            let slot = leader.position + offsets[i];
            worst = f64::max(worst, (m.position - slot).norm());
            let a = out[i].input + push[i]; // G·u + F
            m.position += m.velocity * dt + a * (0.5 * dt * dt);
            m.velocity += a * dt;
        }
        if k % 1000 == 0 {
            println!(
                "t = {t:5.1} s  worst distance from a slot {worst:.4} m  agent 4: F̂ = ({:.3}, {:.3}) m/s²",
                out[4].lumped_estimate.x, out[4].lumped_estimate.y
            );
        }
    }
    println!("after 60 s every agent is within {worst:.4} m of its slot");
    assert!(worst < 0.01);
    assert!(
        (out[4].lumped_estimate - push[4]).norm() < 1e-3,
        "the ESO found the push"
    );
}
