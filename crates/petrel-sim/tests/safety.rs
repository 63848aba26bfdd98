//! The CBF safety filter in closed loop: each claim beside its twin, the same generator
//! without the filter, which does collide, so the claim can fail.

use petrel_sim::record::Detail;
use petrel_sim::scenario::{CollisionCriterion, SafetyFilterKind};
use petrel_sim::sweep::{RunStatus, SweepSpec, sweep};
use petrel_sim::{Scenario, Simulation, Summary};

/// The paper's study with |τ_u| ≤ 30 N and |τ_r| ≤ 10 N·m on every USV.
fn limited_paper() -> String {
    let text = Scenario::PAPER_TOML.replace(
        "kind = \"usv\"\n",
        "kind = \"usv\"\nlimits = { tau_u = 30.0, tau_r = 10.0 }\n",
    );
    assert_eq!(text.matches("tau_u = 30.0").count(), 4, "four USVs limited");
    text
}

fn summary(scenario: &Scenario) -> Summary {
    let rec = Simulation::new(scenario).record(Detail::Metrics).unwrap();
    Summary::of(&rec, "limited", "improved", scenario.duration())
}

/// Measured: without the filter USV1 and USV3 come to 0.604 m (2r₁ = 1 m); with it the
/// closest pair stays 1.280 m apart, no step is infeasible, and every agent tracks its slot
/// within 0.034 m over the last 10 s.
#[test]
fn the_filter_keeps_the_limited_paper_study_apart_and_in_formation() {
    let base = Scenario::parse(&limited_paper()).unwrap();
    let without = summary(&base);
    assert!(
        without.min_distance_m.unwrap() < 1.0 && !without.collisions.is_empty(),
        "the twin must collide: {:?}",
        without.min_distance_m
    );
    let with = summary(&base.with_safety(SafetyFilterKind::Cbf));
    let closest = with.min_distance_m.unwrap();
    assert!(closest >= with.collision_distance_m, "closest {closest} m");
    assert!(with.collisions.is_empty());
    assert_eq!(with.safety.filter, "cbf");
    assert_eq!(with.safety.infeasible_steps, 0);
    assert!(with.safety.min_barrier_m_s.unwrap() >= 0.0);
    assert!(with.safety.active_fraction > 0.0, "the filter acted");
    for (agent, e) in &with.tracking_error_last10s_m {
        assert!(
            *e <= 0.05,
            "{agent}: tracking error {e} m over the last 10 s"
        );
    }
}

fn crossing_sweep(filter: &str, runs: usize) -> Vec<petrel_sim::sweep::RunRow> {
    // Random crossing starts: every start moved by up to ±1 m per axis, every heading random,
    // the paper's ω̄ = 0.3 (with which the APF alone lets some of them collide).
    let text = Scenario::PAPER_TOML
        .replacen("duration = 80.0", "duration = 20.0", 1)
        .replacen("filter = \"none\"", &format!("filter = \"{filter}\""), 1);
    assert!(text.contains(&format!("filter = \"{filter}\"")));
    let spec = SweepSpec {
        runs,
        seed: 1,
        vary: Vec::new(),
        jitter: 1.0,
        heading_jitter_deg: 180.0,
    };
    let rows = sweep(&text, &spec, None, 0, &|_, _| {}).unwrap();
    assert!(rows.iter().all(|r| r.status == RunStatus::Ok));
    rows
}

/// Over 300 random 20 s crossing starts the APF alone collides in some runs (measured: 11 of
/// 300 here, and 4.3 % of
/// 1000 80 s runs with `petrel sweep … --jitter 1.0 --heading-jitter 180`); with the filter
/// in none (0 of the same 1000).
#[test]
fn the_filter_prevents_collisions_on_random_crossing_starts_that_collide_without_it() {
    let runs = 300;
    let without = crossing_sweep("none", runs);
    let collided = without.iter().filter(|r| r.collisions > 0).count();
    assert!(collided > 0, "the twin must collide in some run");
    let with = crossing_sweep("cbf", runs);
    let collided_with = with.iter().filter(|r| r.collisions > 0).count();
    let smallest = with
        .iter()
        .map(|r| r.min_distance_m)
        .fold(f64::INFINITY, f64::min);
    assert_eq!(collided_with, 0, "smallest distance {smallest} m");
    eprintln!(
        "{collided} of {runs} runs collide without the filter, none with it (closest {smallest} m)"
    );
}

/// A generated crowd (random crossing starts, default limits 20 N and 10 N·m), with the
/// filter as generated and with it turned off, for `seconds`, judged by hand points.
fn crowd(usvs: usize, seconds: f64) -> (Summary, Summary) {
    crowd_by(usvs, seconds, CollisionCriterion::HandPoint)
}

/// [`crowd`] judged and guarded by `criterion`.
fn crowd_by(usvs: usize, seconds: f64, criterion: CollisionCriterion) -> (Summary, Summary) {
    use petrel_sim::generate::{GenerateSpec, GraphShape, Layout, generate};
    let spec = GenerateSpec {
        duration: seconds,
        criterion,
        ..GenerateSpec::new(usvs, 0, Layout::Random, GraphShape::Knn(4), 1)
    };
    let with = Scenario::parse(&generate(&spec).unwrap()).unwrap();
    assert_eq!(
        with.safety_filter(),
        SafetyFilterKind::Cbf,
        "generated with the filter"
    );
    let without = with.clone().with_safety(SafetyFilterKind::None);
    (summary(&with), summary(&without))
}

fn assert_apart_and_twin_collides(with: &Summary, without: &Summary) {
    assert!(
        without.collision_pairs > 0,
        "the twin must collide: closest {:?} m",
        without.min_distance_m
    );
    assert!(with.collisions.is_empty(), "{:?}", &with.collisions[..1]);
    assert!(with.min_distance_m.unwrap() > with.collision_distance_m);
}

/// `petrel generate --usvs 100 --layout random --seed 1 --collision-criterion hand_point`
/// (with its link cap of 0.3 m), 60 s. Measured: with the filter no collision (closest
/// 1.117 m, 302 infeasible vessel-steps; 1.107 m and 242 with a vessel's saturated nominal
/// clipped to the nearest deliverable point, 13 131 with the paper's consensus law). Both
/// figures are pinned: a change that moves them changes what the filter or the law does,
/// and docs/safety.md must say so.
#[test]
fn a_crowd_of_100_stays_apart_with_the_filter_and_collides_without() {
    let (with, without) = crowd(100, 60.0);
    assert_apart_and_twin_collides(&with, &without);
    let closest = with.min_distance_m.unwrap();
    assert!((closest - 1.117_474).abs() < 1e-6, "closest {closest} m");
    assert_eq!(with.safety.infeasible_steps, 302);
}

/// `petrel generate --usvs 100 --layout random --seed 1` as written, judged by the hulls'
/// footprints and with the filter guarding them (each hull reaching 1.1275 m from its hand
/// point, a 6 m range), 60 s. Measured: with the filter no contact (no pair comes within
/// twice the reach; with the paper's consensus law the closest clearance is 0.584 m);
/// without it contacts overlapping by up to the full beam, 0.29 m.
#[test]
fn a_crowd_of_100_keeps_its_hulls_apart_with_the_filter_and_they_touch_without() {
    let (with, without) = crowd_by(100, 60.0, CollisionCriterion::Hull);
    assert_eq!(with.collision_criterion, "hull");
    assert!(
        without.hull_contact_episodes > 0,
        "the twin must touch: closest clearance {:?} m",
        without.min_hull_clearance_m
    );
    assert_eq!(without.collisions.len(), without.hull_contact_episodes);
    // No clearance at all: no pair came within twice the hulls' reach.
    let clearance = with.min_hull_clearance_m;
    assert_eq!(
        with.hull_contact_episodes, 0,
        "closest clearance {clearance:?} m"
    );
    assert!(with.collisions.is_empty() && clearance.is_none_or(|c| c > 0.0));
}

/// 1000 USVs, the first 20 s (the APF alone collides from 1.7 s on); the whole 60 s is the
/// ignored test below.
#[test]
fn a_crowd_of_1000_stays_apart_with_the_filter_and_collides_without() {
    let (with, without) = crowd(1000, 20.0);
    assert_apart_and_twin_collides(&with, &without);
}

/// 1000 USVs for 60 s (`cargo test --release -- --ignored`, about a minute). Measured: the
/// APF alone 14 784 episodes on 12 381 pairs (closest 0.0005 m); with the filter none
/// (closest 1.076 m).
#[test]
#[ignore = "a minute in release; the CI runs the first 20 s above"]
fn a_crowd_of_1000_stays_apart_for_60_s() {
    let (with, without) = crowd(1000, 60.0);
    assert_apart_and_twin_collides(&with, &without);
}

/// `n` UAVs on a circle of radius `radius` (m) at 10 m, each sent to the antipode, with the
/// generated fleets' limits (thrust 39.2 N, tilt 35°) and the filter `filter`, for 30 s: the
/// smallest 3-D distance between two UAVs over the run (m), and how many end within 0.5 m
/// of their slots.
fn uav_swap(n: usize, radius: f64, filter: &str) -> (f64, usize) {
    use std::fmt::Write as _;
    let mut text = format!(
        "name = \"uav-swap\"\n\
         [simulation]\nduration = 30.0\ncontrol_rate = 100.0\nsubsteps = 1\n\
         [leader]\nkind = \"line\"\nstart = [0.0, 0.0]\nvelocity = [0.0, 0.0]\n\
         [graph]\nleader = [{}]\nlinks = []\n\
         [disturbance]\nkind = \"paper\"\n\
         [safety]\nfilter = \"{filter}\"\n",
        vec!["1.0"; n].join(", ")
    );
    for k in 0..n {
        let a = std::f64::consts::TAU * k as f64 / n as f64;
        let (x, y) = (radius * a.cos(), radius * a.sin());
        let _ = write!(
            text,
            "[[agents]]\nkind = \"uav\"\nname = \"UAV{}\"\nposition = [{x:?}, {y:?}, 10.0]\n\
             offset = [{:?}, {:?}]\nlimits = {{ thrust = 39.2, tilt_deg = 35.0 }}\n",
            k + 1,
            -x,
            -y
        );
    }
    let scenario = Scenario::parse(&text).unwrap();
    let rec = Simulation::new(&scenario).record(Detail::Full).unwrap();
    let last = rec.len() - 1;
    let arrived = (0..n)
        .filter(|&i| rec.agent(last, i).error.norm() <= 0.5)
        .count();
    let mut closest = f64::INFINITY;
    for k in 0..rec.len() {
        for i in 0..n {
            for j in i + 1..n {
                let (a, b) = (rec.agent(k, i), rec.agent(k, j));
                let d = ((a.position - b.position).norm_squared() + (a.z - b.z).powi(2)).sqrt();
                closest = closest.min(d);
            }
        }
    }
    (closest, arrived)
}

/// UAVs at one altitude swapping across a circle meet in its centre. Without the filter they
/// come within 2r₁ = 1 m; with it, within their thrust and tilt, they stay apart and, the
/// starboard shift turning them all one way round, still arrive. Measured: 4 UAVs on a 4 m
/// circle come to 0.011 m without the filter, 1.100 m with it; 6 on a 5 m circle 0.012 m and
/// 1.101 m; all arrive either way.
#[test]
fn the_filter_keeps_uavs_apart_within_thrust_and_tilt() {
    for (n, radius) in [(4, 4.0), (6, 5.0)] {
        let (without, _) = uav_swap(n, radius, "none");
        assert!(
            without < 1.0,
            "{n} UAVs: the twin must collide, closest {without} m"
        );
        let (with, arrived) = uav_swap(n, radius, "cbf");
        assert!(with > 1.0, "{n} UAVs: closest {with} m with the filter");
        assert_eq!(arrived, n, "{n} UAVs: {arrived} at their slots after 30 s");
    }
}
