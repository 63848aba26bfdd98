//! A control step allocates nothing: a counting global allocator sees zero allocations over
//! 100 steps of the paper's study (allocation counts are deterministic, so this is a test;
//! timings are not, and live in the benchmarks).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

std::thread_local! {
    // Per thread, so tests running in parallel do not see each other's allocations. A const
    // initialiser keeps the counter itself from allocating.
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

fn count() {
    ALLOCATIONS.with(|c| c.set(c.get() + 1));
}

#[allow(unsafe_code)]
// SAFETY: every call is forwarded unchanged to the system allocator; only a counter is added.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Heap allocations made by 100 calls of `step`.
fn allocations_in(mut step: impl FnMut()) -> usize {
    let before = allocations();
    for _ in 0..100 {
        step();
    }
    allocations() - before
}

/// Heap allocations made by 100 steps of `scenario` recorded with metrics only (the path
/// campaigns take), after `warm_up` steps have let the buffers grow; and the simulation.
fn recorded_allocations(
    scenario: &petrel_sim::Scenario,
    warm_up: usize,
) -> (petrel_sim::Simulation, usize) {
    use petrel_sim::record::{Detail, Recording};
    let mut sim = petrel_sim::Simulation::new(scenario);
    let mut rec = Recording::new(scenario, Detail::Metrics);
    for _ in 0..warm_up {
        sim.step(&mut rec).unwrap();
    }
    let during = allocations_in(|| sim.step(&mut rec).unwrap());
    (sim, during)
}

#[test]
fn a_control_step_of_the_paper_study_does_not_allocate() {
    // Start inside the encounter phase, where the avoidance law is busiest.
    let mut sim = petrel_benches::paper_after(50);
    let during = allocations_in(|| sim.step(&mut ()).unwrap());
    assert_eq!(during, 0, "{during} heap allocations in 100 control steps");
}

#[test]
fn a_control_step_of_a_100_agent_fleet_does_not_allocate() {
    use petrel_sim::generate::{GenerateSpec, GraphShape, Layout, generate};
    let text = generate(&GenerateSpec::new(
        96,
        4,
        Layout::Random,
        GraphShape::Knn(4),
        1,
    ))
    .unwrap();
    let scenario = petrel_sim::Scenario::parse(&text).unwrap();
    assert_eq!(scenario.agents().len(), 100);
    let mut sim = petrel_sim::Simulation::new(&scenario);
    // Warm-up: the neighbour buffers grow to their largest size in the first encounters.
    for _ in 0..50 {
        sim.step(&mut ()).unwrap();
    }
    let during = allocations_in(|| sim.step(&mut ()).unwrap());
    assert_eq!(
        during, 0,
        "{during} heap allocations in 100 control steps of 100 agents"
    );
}

/// The path campaigns take: the step with the metrics recorder attached (`Detail::Metrics`:
/// no time series, every summary metric updated in place), in the paper's study from its
/// encounter phase on, where pairs come and go from r₃ and the event log grows.
#[test]
fn a_recorded_step_keeping_only_metrics_does_not_allocate() {
    let scenario = petrel_benches::paper();
    let (_, during) = recorded_allocations(&scenario, 50);
    assert_eq!(during, 0, "{during} heap allocations in 100 recorded steps");
}

/// The same path in a fleet large enough for the recorder's pair list (above
/// `ALL_PAIRS_MAX` vessels), whose builds in these steps fit the room it was given.
#[test]
fn a_recorded_step_of_a_100_usv_fleet_does_not_allocate() {
    let scenario = petrel_benches::fleet(100, 10.0);
    let (_, during) = recorded_allocations(&scenario, 50);
    assert_eq!(during, 0, "{during} heap allocations in 100 recorded steps");
}

/// The world beyond the team: two vessels on their own routes under COLREGs guidance, a
/// traffic ship, an island and a bank, the filter on, recorded with metrics (hull clearances
/// to the obstacles every sample). Warm-up lets the guidance's and the grid's buffers grow.
#[test]
fn a_guided_step_among_traffic_and_obstacles_does_not_allocate() {
    let text = "[simulation]\nduration = 20.0\n\
        [leader]\nkind = \"line\"\nstart = [0.0, 0.0]\nvelocity = [0.0, 0.0]\n\
        [graph]\nleader = [1.0, 1.0]\nlinks = []\n\
        [safety]\nfilter = \"cbf\"\nparams = { max_speed = 2.0 }\n\
        [guidance]\nlaw = \"colregs\"\n\
        [[agents]]\nkind = \"usv\"\nname = \"A\"\nposition = [-14.0, 0.0]\nsurge = 1.0\n\
        offset = [-14.0, 0.0]\noffset_velocity = [1.0, 0.0]\n\
        [[agents]]\nkind = \"usv\"\nname = \"B\"\nposition = [0.0, -14.0]\nheading_deg = 90.0\n\
        surge = 1.0\noffset = [0.0, -14.0]\noffset_velocity = [0.0, 1.0]\n\
        [[traffic]]\nname = \"Ship\"\nposition = [6.0, 0.3]\nheading_deg = 180.0\nspeed = 0.7\n\
        [[obstacles]]\nkind = \"circle\"\ncenter = [-6.0, 6.0]\nradius = 2.0\n\
        [[obstacles]]\nkind = \"polygon\"\nvertices = [[-12.0, -3.0], [-8.0, -3.0], [-8.0, -5.0]]\n";
    let scenario = petrel_sim::Scenario::parse(text).unwrap();
    let (_, during) = recorded_allocations(&scenario, 50);
    assert_eq!(during, 0, "{during} heap allocations in 100 guided steps");
}

/// The radio and a switching graph: the paper's study with 30 % loss in bursts, latency and
/// jitter, the filter on, and the graph switched to a chain and back inside the 100 steps
/// measured, recorded with metrics. A link allocates when its pair first talks: the warm-up
/// runs through the encounters, where every pair of USVs has met.
#[test]
fn a_step_over_a_lossy_radio_and_a_switching_graph_does_not_allocate() {
    let text = petrel_sim::Scenario::PAPER_TOML.replacen(
        "filter = \"none\"",
        "filter = \"cbf\"",
        1,
    ) + "\n[communication]\nloss = 0.3\nburst = 3.0\nlatency_s = 0.1\njitter_s = 0.05\n\
           rate_hz = 50.0\nextrapolate = true\n\
           [[graph.switch]]\nt_s = 40.2\nlinks = [[4, 0, 1.0], [0, 1, 1.0], [1, 2, 1.0], [2, 3, 1.0]]\n\
           [[graph.switch]]\nt_s = 40.6\nlinks = [[4, 0, 1.0], [0, 1, 1.0], [0, 2, 1.0], [1, 2, 1.0], [1, 3, 1.0]]\n";
    let scenario = petrel_sim::Scenario::parse(&text).unwrap();
    let (sim, during) = recorded_allocations(&scenario, 4000);
    assert_eq!(
        sim.controller().graph_in_use(),
        2,
        "both switches fell in the window"
    );
    assert_eq!(
        during, 0,
        "{during} heap allocations in 100 steps over the radio"
    );
}
