//! The simulation is open: a user's own avoidance law, observer, safety filter and step
//! observer, written here outside `petrel-sim`, run through `Simulation`.

use petrel_core::Vec2;
use petrel_formation::petrel_apf::{CollisionAvoidance, NoAvoidance, VesselState};
use petrel_formation::petrel_observer::DisturbanceObserver;
use petrel_formation::{SafetyFilter, SafetyInput, SafetyReport};
use petrel_sim::generate::{GenerateSpec, GraphShape, Layout, generate};
use petrel_sim::observe::{Observed, ObserverError};
use petrel_sim::runner::Run;
use petrel_sim::scenario::AvoidanceLaw;
use petrel_sim::{Scenario, Simulation, StepContext, StepObserver};

/// The closest pair of USV hand points over a run, and how many samples were seen.
#[derive(Default)]
struct Closest {
    samples: usize,
    distance: f64,
    limited: usize,
}

impl StepObserver for Closest {
    fn observe(&mut self, s: &StepContext<'_>) -> Observed {
        if self.samples == 0 {
            self.distance = f64::INFINITY;
        }
        self.samples += 1;
        let usvs: Vec<usize> = (0..s.bodies.len())
            .filter(|&i| s.measurements[i].altitude.is_none())
            .collect();
        for (a, &i) in usvs.iter().enumerate() {
            for &j in &usvs[a + 1..] {
                let d = (s.measurements[i].position - s.measurements[j].position).norm();
                self.distance = self.distance.min(d);
            }
        }
        self.limited += s.applied.iter().filter(|a| a.limited).count();
        Ok(())
    }
}

fn run<O, A, H, C, S>(mut sim: Simulation<O, A, H, C, S>) -> Closest
where
    O: DisturbanceObserver,
    A: CollisionAvoidance,
    H: petrel_formation::petrel_altitude::AltitudeController,
    C: petrel_formation::NeighbourChannel,
    S: SafetyFilter,
{
    let mut seen = Closest::default();
    while !sim.finished() {
        sim.step(&mut seen).unwrap();
    }
    seen
}

fn paper(seconds: f64) -> Scenario {
    Scenario::paper().with_duration(seconds).unwrap()
}

/// Radial repulsion inside 2 m, (2 − d)²·k away from each neighbour.
struct Push(f64);

impl CollisionAvoidance for Push {
    fn detection_radius(&self) -> f64 {
        2.0
    }

    fn acceleration(&self, own: &VesselState, neighbours: &[VesselState]) -> Vec2 {
        neighbours.iter().fold(Vec2::zeros(), |a, o| {
            let r = own.position - o.position;
            let d = r.norm().max(1e-6);
            a + r / d * self.0 * (2.0 - d).max(0.0).powi(2)
        })
    }
}

#[test]
fn a_user_avoidance_law_replaces_the_apf() {
    let none = run(Simulation::new(
        &paper(3.0).with_avoidance(AvoidanceLaw::None),
    ));
    let mine = run(Simulation::new(&paper(3.0)).map_controller(|c| c.with_avoidance(Push(40.0))));
    let off = run(Simulation::new(&paper(3.0)).map_controller(|c| c.with_avoidance(NoAvoidance)));
    assert_eq!(mine.samples, 300);
    // Without avoidance USV1 and USV4 collide (0.69 m); the user's law keeps them apart.
    assert!(none.distance < 0.7, "{}", none.distance);
    assert!(mine.distance > 1.0, "closest {}", mine.distance);
    // Swapping in "no avoidance" is exactly the scenario without avoidance.
    assert_eq!(off.distance.to_bits(), none.distance.to_bits());
}

/// An observer that knows nothing (F̂ = 0) and counts its updates.
struct Blind {
    updates: std::sync::Arc<std::sync::atomic::AtomicUsize>,
    position: Vec2,
}

impl DisturbanceObserver for Blind {
    fn reset(&mut self, position: &Vec2, _velocity: &Vec2) {
        self.position = *position;
    }

    fn update(&mut self, position: &Vec2, _applied: &Vec2) {
        self.updates
            .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        self.position = *position;
    }

    fn position(&self) -> Vec2 {
        self.position
    }

    fn velocity(&self) -> Vec2 {
        Vec2::zeros()
    }

    fn lumped(&self) -> Vec2 {
        Vec2::zeros()
    }
}

#[test]
fn a_user_observer_is_fed_once_per_agent_and_step() {
    let updates = std::sync::Arc::new(std::sync::atomic::AtomicUsize::new(0));
    let sim = Simulation::new(&paper(1.0)).map_controller(|c| {
        c.with_observers(|_| Blind {
            updates: updates.clone(),
            position: Vec2::zeros(),
        })
    });
    let agents = sim.bodies().len();
    let seen = run(sim);
    assert_eq!(
        updates.load(std::sync::atomic::Ordering::Relaxed),
        agents * seen.samples
    );
}

/// Scales G·u into the actuators' box, so the plant-side limits never have to act.
struct Saturate;

impl SafetyFilter for Saturate {
    type Scratch = ();

    fn scratch(&self) {}

    fn filter(&self, input: &SafetyInput<'_>, (): &mut ()) -> (Vec2, SafetyReport) {
        let u = input.inputs.input_for(input.nominal).unwrap();
        let scale = (0..2)
            .map(|k| (input.inputs.bound[k] / u[k].abs()).min(1.0))
            .fold(1.0, f64::min);
        // A hair inside the box, so rounding in G⁻¹ cannot push u back over a bound.
        let scale = if scale < 1.0 {
            scale * (1.0 - 1e-9)
        } else {
            1.0
        };
        let g_u = input.nominal * scale;
        assert!(input.inputs.contains(g_u));
        let report = SafetyReport {
            active: scale < 1.0,
            ..SafetyReport::default()
        };
        (g_u, report)
    }
}

#[test]
fn a_user_safety_filter_sees_the_actuators_set() {
    // The paper's surge forces reach 816 N; limit them to 60 N and the yaw moment to 15 N·m.
    let text = Scenario::PAPER_TOML.replace(
        "kind = \"usv\"",
        "kind = \"usv\"\nlimits = { tau_u = 60.0, tau_r = 15.0 }",
    );
    let limited = Scenario::parse(&text).unwrap().with_duration(2.0).unwrap();
    let plain = run(Simulation::new(&limited));
    let filtered =
        run(Simulation::new(&limited).map_controller(|c| c.with_safety_filter(Saturate)));
    assert!(
        plain.limited > 50,
        "the limits act without the filter: {}",
        plain.limited
    );
    // The filter's set is exactly the plant's: what it commands is never clipped.
    assert_eq!(filtered.limited, 0);
}

/// Counts its calls, checks that each settle follows a sample of its own and that the run
/// finishes it once, after its last settle, and fails at sample `fail_at` if given.
#[derive(Default)]
struct Calls {
    observed: usize,
    settled: usize,
    finished: usize,
    fail_at: Option<usize>,
}

impl StepObserver for Calls {
    fn observe(&mut self, _s: &StepContext<'_>) -> Observed {
        assert_eq!(
            self.observed, self.settled,
            "a sample before the last settled"
        );
        assert_eq!(self.finished, 0, "a sample after the finish");
        self.observed += 1;
        if self.fail_at == Some(self.observed) {
            return Err(ObserverError::new("calls", "the disk is full"));
        }
        Ok(())
    }

    fn settle(&mut self) -> Observed {
        assert_eq!(self.settled + 1, self.observed, "a settle without a sample");
        self.settled += 1;
        Ok(())
    }

    fn finish(&mut self) -> Observed {
        assert_eq!(
            self.settled, self.observed,
            "a finish before the last settle"
        );
        self.finished += 1;
        Ok(())
    }
}

/// An observer's error stops the run at its sample, names the observer and the time, and
/// no observer is finished; without the error the same run finishes each observer once.
#[test]
fn a_failing_observer_stops_the_run_and_none_is_finished() {
    let s = paper(1.0);
    let mut failing = Calls {
        fail_at: Some(30),
        ..Calls::default()
    };
    let mut other = Calls::default();
    let err = Simulation::new(&s)
        .run(Run::new().observer(&mut other).observer(&mut failing))
        .unwrap_err();
    assert_eq!(
        err.to_string(),
        "at t = 0.290 s, calls: the disk is full",
        "the 30th sample is at 0.29 s"
    );
    assert_eq!((other.observed, failing.observed), (30, 30));
    assert_eq!((other.finished, failing.finished), (0, 0));
    let (mut a, mut b) = (Calls::default(), Calls::default());
    Simulation::new(&s)
        .run(Run::new().observer(&mut a).observer(&mut b))
        .unwrap();
    assert_eq!((a.observed, a.finished, b.finished), (s.steps(), 1, 1));
}

#[test]
fn an_observer_settles_once_after_each_sample() {
    let s = paper(1.0);
    let mut sim = Simulation::new(&s);
    let mut calls = Calls::default();
    while !sim.finished() {
        sim.step(&mut (&mut calls, Some(()))).unwrap();
    }
    assert_eq!((calls.observed, calls.settled), (s.steps(), s.steps()));
    // Beside a recording on two threads, which settles beside the plants.
    let text = generate(&GenerateSpec {
        duration: 0.5,
        ..GenerateSpec::new(100, 0, Layout::Random, GraphShape::Knn(4), 2)
    })
    .unwrap();
    let fleet = Scenario::parse(&text).unwrap();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let mut calls = Calls::default();
    pool.install(|| {
        let mut sim = Simulation::new(&fleet).with_threads(2);
        assert!(sim.controller().lanes() > 1, "the step is split");
        let mut rec = petrel_sim::Recording::new(&fleet, petrel_sim::record::Detail::Metrics);
        sim.run(Run::new().observer(&mut rec).observer(&mut calls))
            .unwrap();
    });
    assert_eq!(
        (calls.observed, calls.settled),
        (fleet.steps(), fleet.steps())
    );
}
