//! Random two-vessel crossings under random actuator limits and gusts: with the CBF filter no
//! pair comes within 2r₁ at any sample; the same generator without it does collide.

use petrel_sim::record::Detail;
use petrel_sim::{Scenario, Simulation, Summary};
use proptest::strategy::{Strategy, ValueTree};
use proptest::test_runner::TestRunner;
use std::fmt::Write as _;

/// One crossing: each vessel starts on the other's side of the leader's track and must cross
/// it to reach its slot, 2.5 m either side of the leader.
#[derive(Debug, Clone, Copy)]
struct Crossing {
    /// Starts [x, y] (m): A south of the track, B north, so at least 4 m apart and at rest
    /// (0.1 m/s surge): h ≥ 0 at the start.
    starts: [[f64; 2]; 2],
    /// Initial headings (degrees).
    headings: [f64; 2],
    /// |τ_u| (N) and |τ_r| (N·m) of each vessel.
    limits: [(f64, f64); 2],
    /// RMS gust force per axis (N): up to 2 N, 0.08 m/s² on the 25.8 kg hull, so the
    /// observer's error stays within the filter's 0.05 m/s² allowance for most of the run.
    gust: f64,
    /// Leader speed along +x (m/s).
    leader_speed: f64,
    seed: u64,
}

fn crossing() -> impl Strategy<Value = Crossing> {
    let start = |south: bool| {
        (-4.0..4.0f64, 2.0..6.0f64).prop_map(move |(x, y)| [x, if south { -y } else { y }])
    };
    let limits = || (10.0..40.0f64, 3.0..15.0f64);
    (
        (start(true), start(false)),
        (-180.0..180.0f64, -180.0..180.0f64),
        (limits(), limits()),
        0.0..2.0f64,
        0.0..0.5f64,
        0..1000u64,
    )
        .prop_map(
            |((a, b), (ha, hb), (la, lb), gust, leader_speed, seed)| Crossing {
                starts: [a, b],
                headings: [ha, hb],
                limits: [la, lb],
                gust,
                leader_speed,
                seed,
            },
        )
}

impl Crossing {
    fn scenario(&self, filter: &str) -> Scenario {
        let mut text = format!(
            "name = \"crossing\"\n\
             [simulation]\nduration = 20.0\ncontrol_rate = 100.0\nsubsteps = 1\nseed = {}\n\
             [leader]\nkind = \"line\"\nstart = [0.0, 0.0]\nvelocity = [{:?}, 0.0]\n\
             [graph]\nleader = [1.0, 1.0]\nlinks = [[0, 1, 1.0]]\n\
             [disturbance]\nkind = \"gust\"\nusv_force_rms = {:?}\nuav_accel_rms = 0.0\n\
             [safety]\nfilter = \"{filter}\"\n",
            self.seed, self.leader_speed, self.gust
        );
        for (k, offset) in [2.5, -2.5].into_iter().enumerate() {
            let ([x, y], h, (tu, tr)) = (self.starts[k], self.headings[k], self.limits[k]);
            let _ = write!(
                text,
                "[[agents]]\nkind = \"usv\"\nname = \"{}\"\nposition = [{x:?}, {y:?}]\n\
                 heading_deg = {h:?}\noffset = [0.0, {offset:?}]\n\
                 limits = {{ tau_u = {tu:?}, tau_r = {tr:?} }}\n",
                ["A", "B"][k]
            );
        }
        Scenario::parse(&text).unwrap()
    }

    fn run(&self, filter: &str) -> Summary {
        let s = self.scenario(filter);
        let rec = Simulation::new(&s)
            .record(Detail::Metrics)
            .unwrap_or_else(|e| panic!("{self:?}: {e}"));
        Summary::of(&rec, "crossing", "improved", s.duration())
    }
}

/// 500 crossings from one deterministic generator. Measured: without the filter (the APF
/// alone) 225 of 500 collide, closest 0.017 m; with it none, closest 1.184 m.
#[test]
fn random_crossings_stay_apart_with_the_filter_and_some_collide_without() {
    let mut runner = TestRunner::deterministic();
    let strategy = crossing();
    let cases: Vec<Crossing> = (0..500)
        .map(|_| strategy.new_tree(&mut runner).unwrap().current())
        .collect();
    let mut collided_without = 0;
    let mut closest_without = f64::INFINITY;
    let mut closest_with = f64::INFINITY;
    for case in &cases {
        let with = case.run("cbf");
        let d = with.min_distance_m.unwrap();
        assert!(
            d > with.collision_distance_m,
            "{case:?}: {d} m with the filter"
        );
        closest_with = closest_with.min(d);
        let without = case.run("none");
        collided_without += usize::from(!without.collisions.is_empty());
        closest_without = closest_without.min(without.min_distance_m.unwrap());
    }
    eprintln!(
        "without the filter {collided_without} of 500 collide (closest {closest_without} m); \
         with it none (closest {closest_with} m)"
    );
    assert!(
        collided_without > 0,
        "the twin must collide: closest {closest_without} m"
    );
}
