//! The paper's Section 4 study from code: one UAV over four USVs, the improved APF on, 80 s.
//! Runs it with and without collision avoidance, prints the summary of each, and checks the
//! numbers the paper's figures show: with avoidance no pair of USVs comes within the
//! collision distance 2r₁ = 1 m and every agent ends within 5 cm of its slot; without it two
//! USVs collide.
//!
//! `cargo run --release -p petrel-sim --example paper_study`

use petrel_sim::record::Detail;
use petrel_sim::scenario::AvoidanceLaw;
use petrel_sim::{Scenario, Simulation, Summary};

fn study(scenario: &Scenario, label: &str) -> Summary {
    let recording = Simulation::new(scenario)
        .record(Detail::Metrics)
        .expect("the paper's study does not diverge");
    let summary = Summary::of(&recording, scenario.name(), label, scenario.duration());
    println!("{label}:");
    println!(
        "  smallest USV distance {:.3} m ({} at {:.2} s), colliding pairs: {}",
        summary.min_distance_m.unwrap_or(f64::NAN),
        summary
            .min_distance_pair
            .as_ref()
            .map_or(String::new(), |p| p.join("–")),
        summary.min_distance_t_s.unwrap_or(f64::NAN),
        summary.collision_pairs
    );
    for (agent, e) in &summary.tracking_error_last10s_m {
        println!("  {agent:5} tracking error over the last 10 s {e:.4} m");
    }
    println!(
        "  altitude error over the last 10 s {:.4} m",
        summary.altitude_error_last10s_m
    );
    summary
}

fn main() {
    let paper = Scenario::paper();
    let with = study(&paper, "improved APF");
    let without = study(
        &paper.clone().with_avoidance(AvoidanceLaw::None),
        "no avoidance",
    );

    let collision = with.collision_distance_m;
    assert!(with.min_distance_m.is_some_and(|d| d > collision));
    assert_eq!(with.collision_pairs, 0);
    assert!(with.tracking_error_last10s_m.values().all(|&e| e < 0.05));
    assert!(with.altitude_error_last10s_m < 0.01);
    assert!(without.min_distance_m.is_some_and(|d| d < collision));
    assert!(without.collision_pairs > 0);
    println!("the paper's numbers hold");
}
