//! The controller on a team of unified-model agents ẍ = F_i + G_i u with unknown constant F_i
//! and non-symmetric G_i: with the ESO, the team converges to the formation like the ideal
//! double-integrator reference of `petrel-consensus`.

use petrel_altitude::{PdAltitude, PdParams};
use petrel_apf::NoAvoidance;
use petrel_consensus::CommGraph;
use petrel_core::{Mat2, Vec2};
use petrel_formation::{
    AgentCommand, AgentKind, AgentMeasurement, AgentSpec, FormationController, LeaderState,
};
use petrel_observer::{Eso, EsoParams};

#[test]
fn eso_team_on_the_paper_graph_converges_despite_unknown_dynamics() {
    let graph = CommGraph::paper_section4();
    let n = graph.len();
    let dt = 0.01;
    let offsets: Vec<Vec2> = (0..n)
        .map(|i| Vec2::new(i as f64, -(i as f64) * 0.5))
        .collect();
    // Non-symmetric, invertible input matrices and constant unknown accelerations.
    let g: Vec<Mat2> = (0..n)
        .map(|i| Mat2::new(0.04 + 0.01 * i as f64, -0.1, 0.02, 0.18 - 0.02 * i as f64))
        .collect();
    let f: Vec<Vec2> = (0..n)
        .map(|i| Vec2::new(0.3 - 0.1 * i as f64, 0.2 * i as f64 - 0.4))
        .collect();
    let specs = (0..n)
        .map(|i| AgentSpec {
            kind: AgentKind::Usv,
            gain: 2.0,
            offset: offsets[i],
            observer: Eso::<2>::new(EsoParams::default(), dt).unwrap(),
            altitude: None::<PdAltitude>,
            input_bound: Vec2::repeat(f64::INFINITY),
        })
        .collect();
    let mut ctl = FormationController::new(graph, specs, NoAvoidance).unwrap();
    let mut x: Vec<Vec2> = (0..n).map(|i| Vec2::new(2.0 * i as f64, 1.0)).collect();
    let mut v = vec![Vec2::zeros(); n];
    let meas = |x: &[Vec2], v: &[Vec2]| -> Vec<AgentMeasurement> {
        (0..n)
            .map(|i| AgentMeasurement {
                position: x[i],
                velocity: v[i],
                heading: 0.0,
                yaw_rate: 0.0,
                input_matrix: g[i],
                altitude: None,
            })
            .collect()
    };
    ctl.initialise(&meas(&x, &v));
    let mut out = vec![AgentCommand::default(); n];
    let reference = petrel_altitude::Reference::Constant { altitude: 0.0 }.at(0.0);
    let mut worst_last = 0.0f64;
    let steps = 8000;
    for k in 0..steps {
        let t = f64::from(k) * dt;
        let leader = LeaderState {
            position: Vec2::new(6.0 + 0.5 * t, 2.0),
            velocity: Vec2::new(0.5, 0.0),
        };
        let m = meas(&x, &v);
        ctl.step(t, &m, &leader, &reference, dt, &mut out).unwrap();
        for i in 0..n {
            let a = f[i] + g[i] * out[i].input;
            x[i] += v[i] * dt + a * (0.5 * dt * dt);
            v[i] += a * dt;
        }
        if k > steps - 1000 {
            let xl = Vec2::new(6.0 + 0.5 * (t + dt), 2.0);
            for i in 0..n {
                worst_last = worst_last.max((x[i] - xl - offsets[i]).norm());
            }
        }
    }
    assert!(
        worst_last < 5e-3,
        "formation error over the last 10 s: {worst_last} m"
    );
    for (i, fi) in f.iter().enumerate() {
        let est = ctl.observer(i).estimates().2;
        assert!((est - fi).norm() < 1e-3, "agent {i}: F̂ {est} vs F {fi}");
    }
}

#[test]
fn construction_is_validated() {
    let graph = CommGraph::paper_section4();
    let spec = |kind, gain: f64, altitude: Option<PdAltitude>| AgentSpec {
        kind,
        gain,
        offset: Vec2::zeros(),
        observer: Eso::<2>::new(EsoParams::default(), 0.01).unwrap(),
        altitude,
        input_bound: Vec2::repeat(f64::INFINITY),
    };
    let pd = PdAltitude::new(PdParams::default()).unwrap();
    let mk = |specs| {
        FormationController::new(graph.clone(), specs, NoAvoidance)
            .map(|_| ())
            .unwrap_err()
    };
    assert!(matches!(
        mk(vec![spec(AgentKind::Usv, 2.0, None)]),
        petrel_formation::FormationError::AgentCount { graph: 5, given: 1 }
    ));
    let mut five: Vec<_> = (0..5).map(|_| spec(AgentKind::Usv, 2.0, None)).collect();
    five[2].gain = -1.0;
    assert!(matches!(
        mk(five),
        petrel_formation::FormationError::Gain { agent: 2, .. }
    ));
    let mut five: Vec<_> = (0..5)
        .map(|_| spec(AgentKind::Usv, 2.0, Some(pd)))
        .collect();
    five[0] = spec(AgentKind::Uav, 2.0, None);
    assert!(matches!(
        mk(five),
        petrel_formation::FormationError::MissingAltitude { agent: 0 }
    ));
}
