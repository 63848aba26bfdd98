//! Shared set-ups of Petrel's criterion benchmarks (see `benches/`) and of the allocation test.

use petrel_sim::body::Vehicle;
use petrel_sim::{Scenario, Simulation};

/// The paper's scenario (`scenarios/paper.toml`).
///
/// # Panics
/// If the file is missing or invalid.
pub fn paper() -> Scenario {
    Scenario::load(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/paper.toml"),
    )
    .expect("scenarios/paper.toml")
}

/// The paper's study advanced `steps` control steps: a mid-run state with warm observers.
///
/// # Panics
/// If the run fails.
pub fn paper_after(steps: usize) -> Simulation {
    let mut sim = Simulation::new(&paper());
    for _ in 0..steps {
        sim.step(&mut ()).expect("the paper's study runs");
    }
    sim
}

/// What the controller measures of every body of `sim`.
pub fn measurements(sim: &Simulation) -> Vec<petrel_formation::AgentMeasurement> {
    sim.bodies().iter().map(Vehicle::measure).collect()
}

/// A generated fleet of `usvs` USVs (random crossing starts, kNN graph with K = 4), without
/// the safety filter.
///
/// # Panics
/// If generation fails (it does not for `usvs` ≥ 1).
pub fn fleet(usvs: usize, duration: f64) -> Scenario {
    fleet_with(usvs, duration, "")
}

/// [`fleet`] with `extra` appended to its scenario text (a `[communication]` section, say).
///
/// # Panics
/// If generation fails, or `extra` makes the scenario invalid.
pub fn fleet_with(usvs: usize, duration: f64, extra: &str) -> Scenario {
    use petrel_sim::generate::{GenerateSpec, GraphShape, Layout, generate};
    // Judged by hand points: the filter benchmarks measure the paper's criterion. The
    // paper's consensus law, so the step costs stay comparable across releases.
    let spec = GenerateSpec {
        duration,
        criterion: petrel_sim::scenario::CollisionCriterion::HandPoint,
        link_cap: None,
        ..GenerateSpec::new(usvs, 0, Layout::Random, GraphShape::Knn(4), 7)
    };
    // Without the filter, so the step costs stay comparable across releases; the safety
    // benchmarks turn it on.
    Scenario::parse(&(generate(&spec).expect("valid spec") + extra))
        .expect("generated scenarios are valid")
        .with_safety(petrel_sim::scenario::SafetyFilterKind::None)
}

/// Everything one controller step of `sim` needs, frozen at its current time: a copy of the
/// controller, the measurements, the leader, the altitude reference and the output buffer.
pub struct FrozenStep {
    /// The time of the step (s).
    pub t: f64,
    /// The controller (a copy: stepping it does not move the simulation).
    pub controller: petrel_formation::FormationController<
        petrel_sim::laws::Observer,
        petrel_sim::laws::Avoidance,
        petrel_sim::laws::Altitude,
        petrel_sim::laws::Channel,
        petrel_sim::laws::Safety,
    >,
    /// The measurements at the current time.
    pub measurements: Vec<petrel_formation::AgentMeasurement>,
    /// The leader at the current time.
    pub leader: petrel_formation::LeaderState,
    /// The altitude reference at the current time.
    pub reference: petrel_altitude::AltitudeReference,
    /// One command per agent.
    pub out: Vec<petrel_formation::AgentCommand>,
}

impl FrozenStep {
    /// The step of `sim` at its current time.
    pub fn of(sim: &Simulation) -> Self {
        let s = sim.scenario();
        let l = s.leader().at(sim.time());
        let measurements = measurements(sim);
        Self {
            t: sim.time(),
            controller: sim.controller().clone(),
            out: vec![petrel_formation::AgentCommand::default(); measurements.len()],
            measurements,
            leader: petrel_formation::LeaderState {
                position: l.position,
                velocity: l.velocity,
            },
            reference: s.altitude_reference(sim.time()),
        }
    }

    /// One control step (ESO, consensus, avoidance, law, altitude) for every agent.
    ///
    /// # Panics
    /// If the controller fails (it does not on these scenarios).
    pub fn step(&mut self) {
        self.controller
            .step(
                self.t,
                &self.measurements,
                &self.leader,
                &self.reference,
                0.01,
                &mut self.out,
            )
            .expect("controller step");
    }
}
