//! A control step on several threads allocates nothing either: a counting global allocator,
//! this time counting every thread's allocations (the pool's workers do half the work), sees
//! none over 100 recorded steps of a 600-USV crowd with the safety filter on two threads. One
//! test alone in its binary, so no other test's allocations are counted.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

#[allow(unsafe_code)]
// SAFETY: every call is forwarded unchanged to the system allocator; only a counter is added.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn a_recorded_step_on_two_threads_does_not_allocate() {
    use petrel_sim::generate::{GenerateSpec, GraphShape, Layout, generate};
    use petrel_sim::record::{Detail, Recording};
    let text = generate(&GenerateSpec::new(
        600,
        0,
        Layout::Random,
        GraphShape::Knn(4),
        3,
    ))
    .unwrap();
    let scenario = petrel_sim::Scenario::parse(&text).unwrap();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let during = pool.install(|| {
        let mut sim = petrel_sim::Simulation::new(&scenario).with_threads(2);
        assert!(sim.controller().lanes() > 1, "the step is split");
        let mut rec = Recording::new(&scenario, Detail::Metrics);
        // Warm-up: the lanes' buffers grow to their largest size in the first encounters.
        // As `run` steps: the recording settles beside the plants.
        for _ in 0..100 {
            sim.step(&mut rec).unwrap();
        }
        let before = ALLOCATIONS.load(Ordering::Relaxed);
        for _ in 0..100 {
            sim.step(&mut rec).unwrap();
        }
        ALLOCATIONS.load(Ordering::Relaxed) - before
    });
    assert_eq!(
        during, 0,
        "{during} heap allocations in 100 steps on two threads"
    );
}
