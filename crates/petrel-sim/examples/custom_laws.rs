//! Your own avoidance law and your own safety filter, plugged into the formation controller
//! of the paper's study: a linear spring that pushes vessels apart inside 2.5 m, and a filter
//! that removes any commanded acceleration toward a neighbour that is closer than 2 m and
//! closing. Each is a small trait ([`CollisionAvoidance`], [`SafetyFilter`]); the simulation
//! takes them through `map_controller`. Without either the paper's USVs collide.
//!
//! `cargo run --release -p petrel-sim --example custom_laws`

use petrel_core::Vec2;
use petrel_formation::petrel_apf::{CollisionAvoidance, NoAvoidance, VesselState};
use petrel_formation::{SafetyFilter, SafetyInput, SafetyReport};
use petrel_sim::record::Detail;
use petrel_sim::scenario::AvoidanceLaw;
use petrel_sim::{Recording, Scenario, Simulation, Summary};

/// a = Σ gain·(radius − d)·(p_i − p_j)/d over the neighbours within `radius`.
struct Spring {
    radius: f64,
    gain: f64,
}

impl CollisionAvoidance for Spring {
    fn detection_radius(&self) -> f64 {
        self.radius
    }

    fn acceleration(&self, own: &VesselState, neighbours: &[VesselState]) -> Vec2 {
        neighbours.iter().fold(Vec2::zeros(), |a, other| {
            let away = own.position - other.position;
            let d = away.norm();
            if d >= self.radius || d == 0.0 {
                a
            } else {
                a + away * (self.gain * (self.radius - d) / d)
            }
        })
    }
}

/// Within `radius` of a neighbour it is closing on, the part of the commanded G·u toward
/// that neighbour is removed and a braking term `brake`·(closing speed) is added.
struct NoCloser {
    radius: f64,
    brake: f64,
}

impl SafetyFilter for NoCloser {
    type Scratch = ();

    fn scratch(&self) {}

    fn range(&self) -> f64 {
        self.radius
    }

    fn filter(&self, input: &SafetyInput<'_>, (): &mut ()) -> (Vec2, SafetyReport) {
        let mut command = input.nominal;
        let mut report = SafetyReport::default();
        for n in input.neighbours {
            let toward = n.position - input.own.position;
            let d = toward.norm();
            let closing = (input.own.velocity - n.velocity).dot(&toward) / d.max(1e-9);
            report.constraints += 1;
            let barrier = d - self.radius;
            if barrier < report.min_barrier {
                (report.min_barrier, report.closest) = (barrier, Some(n.agent));
            }
            if d < self.radius && closing > 0.0 {
                let unit = toward / d;
                let push = command.dot(&unit).max(0.0);
                command -= unit * (push + self.brake * closing);
                report.active = true;
            }
        }
        (command, report)
    }
}

/// The smallest USV distance and the colliding pairs of a finished run.
fn report(label: &str, rec: &Recording, scenario: &Scenario) -> Summary {
    let summary = Summary::of(rec, scenario.name(), label, scenario.duration());
    println!(
        "{label:28} smallest USV distance {:.3} m, colliding pairs {}, worst tracking error \
         over the last 10 s {:.3} m",
        summary.min_distance_m.unwrap_or(f64::NAN),
        summary.collision_pairs,
        summary
            .tracking_error_last10s_m
            .values()
            .copied()
            .fold(0.0, f64::max)
    );
    summary
}

fn main() {
    // The paper's study with its own avoidance law off: the laws below replace it.
    let paper = Scenario::paper().with_avoidance(AvoidanceLaw::None);
    let spring = || Spring {
        radius: 2.5,
        gain: 10.0,
    };
    let filter = || NoCloser {
        radius: 2.0,
        brake: 2.0,
    };
    let neither = Simulation::new(&paper)
        .map_controller(|c| c.with_avoidance(NoAvoidance))
        .record(Detail::Metrics)
        .expect("no divergence");
    let neither = report("neither", &neither, &paper);
    let with_spring = Simulation::new(&paper)
        .map_controller(|c| c.with_avoidance(spring()))
        .record(Detail::Metrics)
        .expect("no divergence");
    let with_spring = report("the spring", &with_spring, &paper);
    let with_filter = Simulation::new(&paper)
        .map_controller(|c| c.with_avoidance(NoAvoidance).with_safety_filter(filter()))
        .record(Detail::Metrics)
        .expect("no divergence");
    let with_filter = report("the filter", &with_filter, &paper);
    let both = Simulation::new(&paper)
        .map_controller(|c| c.with_avoidance(spring()).with_safety_filter(filter()))
        .record(Detail::Metrics)
        .expect("no divergence");
    let both = report("the spring and the filter", &both, &paper);
    assert!(neither.collision_pairs > 0);
    for s in [&with_spring, &with_filter, &both] {
        assert_eq!(s.collision_pairs, 0);
    }
}
