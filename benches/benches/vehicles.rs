//! One RK4 step of each plant at the paper's control period (0.01 s), a lone vehicle stepping
//! on in time: every step asks the disturbance for three new stage times (in a fleet the
//! vessels share them, and all but the first find them remembered).
#![allow(missing_docs)]

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{SVector, Vector2, Vector6};
use petrel_core::Vec3;
use petrel_vehicles::Plant;
use petrel_vehicles::disturbance::{PaperDisturbance, SinCos};
use petrel_vehicles::quadrotor::{AttitudeGains, Quadrotor, QuadrotorParams, ReducedQuadrotor};
use petrel_vehicles::usv::{PSI, Usv, UsvParams};
use std::hint::black_box;

fn rk4_steps(c: &mut Criterion) {
    let dist = PaperDisturbance::default();
    let usv = Usv::new(UsvParams::cybership2()).unwrap();
    let x = Vector6::new(1.0, 2.0, 0.3, 0.5, 0.05, 0.1);
    let tau = Vector2::new(3.0, 0.2);
    // As the runner steps a hull: from the heading's sine and cosine the last step ended on,
    // computing the new ones (`Usv::advance_from`; `advance` is the same RK4 without them).
    let heading = SinCos::new(x[PSI]);
    c.bench_function("rk4_step/usv", |b| {
        let mut t = 0.0;
        b.iter(|| {
            // Within the paper's 80 s: trigonometry costs more on larger arguments.
            t = (t + 0.01) % 80.0;
            usv.advance_from(heading, black_box(t), black_box(&x), &tau, &dist, 0.01, 1)
        });
    });

    // A fleet: 1000 hulls in different states stepped at the same times, as the runner
    // steps a team (reported per hull: criterion's throughput in elements).
    let fleet: Vec<_> = (0..1000)
        .map(|k| {
            let k = f64::from(k);
            let x = Vector6::new(k, -k, 0.01 * k, 0.5 + 0.001 * k, 0.05, 0.1);
            (x, SinCos::new(x[PSI]))
        })
        .collect();
    let mut group = c.benchmark_group("rk4_step");
    group.throughput(criterion::Throughput::Elements(1000));
    group.bench_function("usv_fleet_1000", |b| {
        let mut t = 0.0;
        b.iter(|| {
            t = (t + 0.01) % 80.0;
            let mut last = (Vector6::zeros(), heading);
            for (x, heading) in &fleet {
                last = usv.advance_from(*heading, black_box(t), x, &tau, &dist, 0.01, 1);
            }
            last
        });
    });
    group.finish();

    let quad = Quadrotor::new(QuadrotorParams::default(), AttitudeGains::default()).unwrap();
    let mut xq = SVector::<f64, 12>::zeros();
    xq[2] = 10.0;
    xq[6] = 0.02;
    let cmd = quad.command_for_force(&Vec3::new(0.3, -0.2, 19.7), 0.0);
    c.bench_function("rk4_step/quadrotor_full", |b| {
        let mut t = 0.0;
        b.iter(|| {
            // Within the paper's 80 s: trigonometry costs more on larger arguments.
            t = (t + 0.01) % 80.0;
            quad.advance(black_box(t), black_box(&xq), &cmd, &dist, 0.01, 1)
        });
    });

    let reduced = ReducedQuadrotor::new(QuadrotorParams::default()).unwrap();
    let xr = Vector6::new(0.0, 0.0, 10.0, 0.1, 0.0, 0.0);
    let u = Vec3::new(0.3, -0.2, 19.7);
    c.bench_function("rk4_step/quadrotor_reduced", |b| {
        let mut t = 0.0;
        b.iter(|| {
            // Within the paper's 80 s: trigonometry costs more on larger arguments.
            t = (t + 0.01) % 80.0;
            reduced.advance(black_box(t), black_box(&xr), &u, &dist, 0.01, 1)
        });
    });
}

criterion_group!(benches, rk4_steps);
criterion_main!(benches);
