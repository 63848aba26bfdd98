//! Shared set-ups of Petrel's criterion benchmarks (see `benches/`) and of the allocation test.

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
        sim.step(None).expect("the paper's study runs");
    }
    sim
}
