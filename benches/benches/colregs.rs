//! COLREGs guidance: one vessel's step among eight others, and a whole run of four ships
//! meeting a team vessel with the guidance, the APF and the filter.
#![allow(missing_docs)]

use criterion::{Criterion, criterion_group, criterion_main};
use petrel_apf::VesselState;
use petrel_colregs::{Course, Guidance, GuidanceParams};
use petrel_core::Vec2;
use petrel_sim::{Scenario, Simulation};
use std::hint::black_box;

/// Own vessel east at 1 m/s among eight ships on a ring 12 m out, each heading through the
/// origin: several are in conflict, so the guidance searches its turns.
fn steer(c: &mut Criterion) {
    let guidance = Guidance::new(GuidanceParams::default()).unwrap();
    let own = VesselState::new(Vec2::zeros(), Vec2::new(1.0, 0.0), 0.0);
    let others: Vec<(usize, VesselState)> = (0..8)
        .map(|k| {
            let a = f64::from(k) * std::f64::consts::TAU / 8.0 + 0.2;
            let p = Vec2::new(a.cos(), a.sin()) * 12.0;
            let heading = a + std::f64::consts::PI;
            (
                k as usize + 1,
                VesselState::new(p, Vec2::new(heading.cos(), heading.sin()) * 0.8, heading),
            )
        })
        .collect();
    c.bench_function("guidance/steer_8_vessels", |b| {
        b.iter(|| {
            let mut course = Course::default();
            black_box(guidance.steer(
                &mut course,
                black_box(&own),
                Vec2::new(1.0, 0.0),
                black_box(&others),
                0.01,
            ))
        });
    });
}

/// `tests/colregs_encounters.rs`'s "four ships" against traffic, 40 s at 100 Hz.
fn four_ships(c: &mut Criterion) {
    let text = "[simulation]\nduration = 40.0\n\
        [leader]\nkind = \"line\"\nstart = [0.0, 0.0]\nvelocity = [0.0, 0.0]\n\
        [graph]\nleader = [1.0]\nlinks = []\n\
        [avoidance]\nlaw = \"improved\"\n[disturbance]\nkind = \"none\"\n\
        [safety]\nfilter = \"cbf\"\nparams = { max_speed = 2.0 }\n\
        [guidance]\nlaw = \"colregs\"\n\
        [[agents]]\nkind = \"usv\"\nname = \"USV1\"\nposition = [-14.0, 0.0]\nsurge = 1.0\n\
        offset = [-14.0, 0.0]\noffset_velocity = [1.0, 0.0]\n\
        limits = { tau_u = 30.0, tau_r = 10.0 }\n\
        [[traffic]]\nname = \"Starboard\"\nposition = [0.0, -14.0]\nheading_deg = 90.0\nspeed = 1.0\n\
        [[traffic]]\nname = \"Port\"\nposition = [4.0, 18.0]\nheading_deg = -90.0\nspeed = 1.0\n\
        [[traffic]]\nname = \"HeadOn\"\nposition = [6.0, 0.3]\nheading_deg = 180.0\nspeed = 0.7\n";
    let scenario = Scenario::parse(text).unwrap();
    c.bench_function("scenario/four_ships_guided_40s", |b| {
        b.iter(|| {
            let mut sim = Simulation::new(&scenario);
            sim.run(petrel_sim::runner::Run::new()).unwrap();
            black_box(sim.time())
        });
    });
}

criterion_group!(benches, steer, four_ships);
criterion_main!(benches);
