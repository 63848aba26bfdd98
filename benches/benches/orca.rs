//! A peer for crowds, side by side: N vessels on a circle swap to the antipodal points, once
//! with ORCA (`dodgy_2d`, a port of RVO2: ideal holonomic disc agents whose velocity changes
//! at once) and once with Petrel (CyberShip II hulls under 20 N and 10 N·m, the formation law
//! to a static leader, the improved APF and the CBF filter). Both keep the same separation
//! (discs of radius 0.5 m: 2r₁ = 1 m) and the same top speed (0.8 m/s, the filter's cap).
//!
//! Before timing, each crowd is run to the end once and its outcome printed: pairs that came
//! within 1 m, the smallest distance, and the time by which every agent is within 0.5 m of
//! its goal. `cargo bench` runs 100 agents; criterion's test mode (the CI) 12, for 60 s.
#![allow(missing_docs)]

use criterion::{Criterion, criterion_group, criterion_main};
use dodgy_2d::{Agent, AvoidanceOptions};
use petrel_apf::NeighbourGrid;
use petrel_benches::{FrozenStep, measurements};
use petrel_core::Vec2;
use petrel_sim::{Scenario, Simulation};
use std::borrow::Cow;
use std::hint::black_box;

/// Distance between neighbouring starts on the circle (m): beyond the APF's r₃ = 2 m.
const SPACING: f64 = 3.0;
/// Disc radius (m): two agents touch at 1 m, Petrel's collision distance 2r₁.
const RADIUS: f64 = 0.5;
/// Top speed of both (m/s).
const MAX_SPEED: f64 = 0.8;
/// An agent this close to its goal has arrived (m).
const ARRIVED: f64 = 0.5;
/// ORCA's period (s): RVO2's circle uses 0.25 s; the hulls run at 100 Hz.
const ORCA_DT: f64 = 0.05;
/// ORCA's neighbour range (m) and time horizon (s), as Petrel's filter range and RVO2's.
const ORCA_RANGE: f64 = 10.0;
const ORCA_HORIZON: f32 = 10.0;

/// Agents, how long to run (s) and the time of the timed step (s), by mode.
fn size() -> (usize, f64, f64) {
    if std::env::args().any(|a| a == "--bench") {
        (100, 400.0, 40.0)
    } else {
        (12, 60.0, 5.0)
    }
}

fn starts(n: usize) -> Vec<Vec2> {
    let radius = n as f64 * SPACING / std::f64::consts::TAU;
    (0..n)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / n as f64;
            Vec2::new(a.cos(), a.sin()) * radius
        })
        .collect()
}

/// What a run of the swap came to.
#[derive(Debug, Default)]
struct Outcome {
    /// Pairs that came within 2 × `RADIUS`.
    pairs_in_contact: usize,
    smallest: f64,
    /// When every agent was first within `ARRIVED` of its goal (s).
    finished: Option<f64>,
}

/// Tracks contact, the smallest distance and arrival over a run.
struct Judge {
    goals: Vec<Vec2>,
    touched: std::collections::BTreeSet<(usize, usize)>,
    outcome: Outcome,
}

impl Judge {
    fn new(goals: Vec<Vec2>) -> Self {
        Self {
            goals,
            touched: std::collections::BTreeSet::new(),
            outcome: Outcome {
                smallest: f64::INFINITY,
                ..Outcome::default()
            },
        }
    }

    fn sample(&mut self, t: f64, positions: &[Vec2]) {
        let n = positions.len();
        for i in 0..n {
            for j in i + 1..n {
                let d = (positions[i] - positions[j]).norm();
                self.outcome.smallest = self.outcome.smallest.min(d);
                if d < 2.0 * RADIUS {
                    self.touched.insert((i, j));
                }
            }
        }
        let arrived = positions
            .iter()
            .zip(&self.goals)
            .all(|(p, g)| (p - g).norm() <= ARRIVED);
        if arrived && self.outcome.finished.is_none() {
            self.outcome.finished = Some(t);
        }
    }

    fn done(mut self) -> Outcome {
        self.outcome.pairs_in_contact = self.touched.len();
        self.outcome
    }
}

/// The ORCA crowd: positions, velocities and goals of ideal agents.
struct Orca {
    agents: Vec<Agent>,
    goals: Vec<Vec2>,
    grid: NeighbourGrid<usize>,
    next: Vec<dodgy_2d::Vec2>,
}

impl Orca {
    fn new(n: usize) -> Self {
        let starts = starts(n);
        Self {
            agents: starts
                .iter()
                .map(|p| Agent {
                    position: dodgy_2d::Vec2::new(p.x as f32, p.y as f32),
                    velocity: dodgy_2d::Vec2::ZERO,
                    radius: RADIUS as f32,
                    avoidance_responsibility: 1.0,
                })
                .collect(),
            goals: starts.iter().map(|p| -p).collect(),
            grid: NeighbourGrid::new(ORCA_RANGE),
            next: vec![dodgy_2d::Vec2::ZERO; n],
        }
    }

    fn positions(&self) -> Vec<Vec2> {
        self.agents
            .iter()
            .map(|a| Vec2::new(f64::from(a.position.x), f64::from(a.position.y)))
            .collect()
    }

    /// One period: every agent's avoiding velocity toward its goal, then all move.
    fn step(&mut self) {
        let options = AvoidanceOptions {
            obstacle_margin: 0.0,
            time_horizon: ORCA_HORIZON,
            obstacle_time_horizon: ORCA_HORIZON,
        };
        let at = |a: &Agent| Vec2::new(f64::from(a.position.x), f64::from(a.position.y));
        let agents = &self.agents;
        self.grid.rebuild(0..agents.len(), |&i| at(&agents[i]));
        let mut near: Vec<Cow<'_, Agent>> = Vec::new();
        for (i, a) in agents.iter().enumerate() {
            near.clear();
            self.grid.for_each_candidate(&at(a), |&j| {
                if j != i && (at(&agents[j]) - at(a)).norm() <= ORCA_RANGE {
                    near.push(Cow::Borrowed(&agents[j]));
                }
            });
            let to_goal = self.goals[i] - at(a);
            // Full speed toward the goal, slowing so as to stop on it.
            let wanted =
                to_goal * (MAX_SPEED / to_goal.norm().max(MAX_SPEED * ORCA_DT)).min(1.0 / ORCA_DT);
            let preferred = dodgy_2d::Vec2::new(wanted.x as f32, wanted.y as f32);
            self.next[i] = a.compute_avoiding_velocity(
                &near,
                &[],
                preferred,
                MAX_SPEED as f32,
                ORCA_DT as f32,
                &options,
            );
        }
        for (a, v) in self.agents.iter_mut().zip(&self.next) {
            a.velocity = *v;
            a.position += *v * ORCA_DT as f32;
        }
    }
}

fn run_orca(n: usize, seconds: f64) -> Outcome {
    let mut orca = Orca::new(n);
    let mut judge = Judge::new(orca.goals.clone());
    let steps = (seconds / ORCA_DT).round() as usize;
    for k in 1..=steps {
        orca.step();
        judge.sample(k as f64 * ORCA_DT, &orca.positions());
    }
    judge.done()
}

/// The swap as a Petrel scenario: a static leader at the centre that every vessel hears, no
/// links (each steers for its own slot, as ORCA's agents for their goals), each slot the
/// antipode of its start, every vessel heading for the centre.
fn petrel_swap(n: usize, seconds: f64) -> Scenario {
    use std::fmt::Write as _;
    let mut text = format!(
        "name = \"circle-swap-{n}\"\n\
         [simulation]\nduration = {seconds:?}\ncontrol_rate = 100.0\nsubsteps = 1\n\
         [leader]\nkind = \"line\"\nstart = [0.0, 0.0]\nvelocity = [0.0, 0.0]\n\
         [graph]\nleader = [{}]\nlinks = []\n\
         [disturbance]\nkind = \"none\"\n\
         [safety]\nfilter = \"cbf\"\n[safety.params]\nmax_speed = {MAX_SPEED:?}\n",
        vec!["1.0"; n].join(", ")
    );
    for (k, p) in starts(n).iter().enumerate() {
        let heading = (-p.y).atan2(-p.x).to_degrees();
        let _ = write!(
            text,
            "[[agents]]\nkind = \"usv\"\nname = \"USV{}\"\nposition = [{:?}, {:?}]\n\
             heading_deg = {heading:?}\noffset = [{:?}, {:?}]\n\
             limits = {{ tau_u = 20.0, tau_r = 10.0 }}\n",
            k + 1,
            p.x,
            p.y,
            -p.x,
            -p.y
        );
    }
    Scenario::parse(&text).expect("a valid swap")
}

fn run_petrel(n: usize, seconds: f64) -> Outcome {
    let scenario = petrel_swap(n, seconds);
    let mut sim = Simulation::new(&scenario);
    let mut judge = Judge::new(starts(n).iter().map(|p| -p).collect());
    for k in 1..=scenario.steps() {
        sim.step(&mut ()).expect("the swap runs");
        let positions: Vec<Vec2> = measurements(&sim).iter().map(|m| m.position).collect();
        judge.sample(k as f64 * 0.01, &positions);
    }
    judge.done()
}

fn report(name: &str, o: &Outcome) {
    eprintln!(
        "{name}: {} pairs within 1 m, smallest distance {:.3} m, all within {ARRIVED} m of \
         their goals {}",
        o.pairs_in_contact,
        o.smallest,
        o.finished
            .map_or_else(|| "never".to_string(), |t| format!("at {t:.1} s")),
    );
}

fn circle_swap(c: &mut Criterion) {
    let (n, seconds, timed_at) = size();
    report(&format!("orca/circle_{n}"), &run_orca(n, seconds));
    report(&format!("petrel/circle_{n}"), &run_petrel(n, seconds));

    let mut orca = Orca::new(n);
    for _ in 0..(timed_at / ORCA_DT).round() as usize {
        orca.step();
    }
    let mut sim = Simulation::new(&petrel_swap(n, timed_at + 1.0));
    for _ in 0..(timed_at * 100.0).round() as usize {
        sim.step(&mut ()).expect("the swap runs");
    }
    let mut frozen = FrozenStep::of(&sim);
    frozen.step();
    let constraints: u32 = frozen.out.iter().map(|o| o.safety.constraints).sum();
    eprintln!(
        "petrel_{n}_cbf_step at {timed_at} s: {:.2} neighbours within the filter's range per vessel",
        f64::from(constraints) / n as f64
    );
    let mut group = c.benchmark_group("circle_swap");
    group.bench_function(format!("orca_{n}_step"), |b| {
        b.iter_batched_ref(
            || Orca {
                agents: orca.agents.clone(),
                goals: orca.goals.clone(),
                grid: NeighbourGrid::new(ORCA_RANGE),
                next: orca.next.clone(),
            },
            |o| {
                o.step();
                black_box(o.agents[0].velocity)
            },
            criterion::BatchSize::SmallInput,
        );
    });
    group.bench_function(format!("petrel_{n}_cbf_step"), |b| {
        b.iter(|| {
            frozen.step();
            black_box(frozen.out[0].input)
        });
    });
    group.finish();
}

criterion_group!(benches, circle_swap);
criterion_main!(benches);
