//! The CBF safety filter alone: six vessels on a circle of radius 4 m swap to the opposite
//! side, each driven straight at its goal by a PD law with accelerations of at most 1 m/s² per
//! axis. Without the filter they meet in the middle; with it every pair keeps the collision
//! distance, and the starboard bias makes them circulate round the centre instead of
//! jamming there.
//!
//! `cargo run -p petrel-safety --example swap`

use petrel_core::{Mat2, Vec2};
use petrel_formation::{AgentMeasurement, InputSet, NeighbourView, SafetyFilter, SafetyInput};
use petrel_safety::{CbfFilter, CbfParams};

/// Runs the swap for 40 s; returns the smallest distance between any two vessels and how
/// many reached their goal (within 0.2 m).
fn swap(filter: Option<&CbfFilter>) -> (f64, usize) {
    let (n, dt, bound) = (6, 0.02, Vec2::new(1.0, 1.0));
    let inputs = InputSet {
        input_matrix: Mat2::identity(),
        bound,
    };
    let start: Vec<Vec2> = (0..n)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / n as f64;
            Vec2::new(a.cos(), a.sin()) * 4.0
        })
        .collect();
    let goal: Vec<Vec2> = start.iter().map(|p| -p).collect();
    let (mut p, mut v) = (start.clone(), vec![Vec2::zeros(); n]);
    let mut closest = f64::INFINITY;
    let mut scratch = filter.map(CbfFilter::scratch);
    let mut views = Vec::with_capacity(n);
    for _ in 0..2000 {
        let mut a = vec![Vec2::zeros(); n];
        for i in 0..n {
            let nominal = ((goal[i] - p[i]) * 0.5 - v[i] * 1.2).map(|c| c.clamp(-1.0, 1.0));
            a[i] = match (filter, scratch.as_mut()) {
                (Some(f), Some(scratch)) => {
                    views.clear();
                    views.extend((0..n).filter(|&j| j != i).map(|j| NeighbourView {
                        agent: j,
                        position: p[j],
                        velocity: v[j],
                        heading: v[j].y.atan2(v[j].x),
                        age: 0.0,
                        extrapolated: false,
                    }));
                    let own = AgentMeasurement {
                        position: p[i],
                        velocity: v[i],
                        heading: v[i].y.atan2(v[i].x),
                        yaw_rate: 0.0,
                        input_matrix: Mat2::identity(),
                        altitude: None,
                    };
                    f.filter(
                        &SafetyInput {
                            agent: i,
                            own: &own,
                            lumped_estimate: Vec2::zeros(),
                            nominal,
                            inputs,
                            neighbours: &views,
                            obstacles: &[],
                            first_obstacle: 0,
                            dt,
                        },
                        scratch,
                    )
                    .0
                }
                _ => nominal,
            };
        }
        for i in 0..n {
            v[i] += a[i] * dt;
            p[i] += v[i] * dt;
        }
        for i in 0..n {
            for j in i + 1..n {
                closest = closest.min((p[i] - p[j]).norm());
            }
        }
    }
    let arrived = (0..n).filter(|&i| (p[i] - goal[i]).norm() < 0.2).count();
    (closest, arrived)
}

fn main() {
    let params = CbfParams::default();
    let inputs = InputSet {
        input_matrix: Mat2::identity(),
        bound: Vec2::new(1.0, 1.0),
    };
    let braking = params.braking(&inputs);
    let filter = CbfFilter::new(params, vec![braking; 6]).expect("default parameters");
    let (alone, arrived_alone) = swap(None);
    let (filtered, arrived) = swap(Some(&filter));
    println!("without the filter: closest pair {alone:.3} m, {arrived_alone} of 6 at their goals");
    println!(
        "with the filter:    closest pair {filtered:.3} m (collision distance {} m), \
         {arrived} of 6 at their goals",
        params.collision_distance
    );
    assert!(alone < params.collision_distance);
    assert!(filtered >= params.collision_distance);
}
