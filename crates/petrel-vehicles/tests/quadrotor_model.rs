//! The quadrotor: hover, the inner attitude loop, and the reduced model (3) against the full
//! model (1)–(2).

use approx::assert_relative_eq;
use nalgebra::{SVector, Vector6};
use petrel_core::Vec3;
use petrel_vehicles::Plant;
use petrel_vehicles::disturbance::NoDisturbance;
use petrel_vehicles::quadrotor::{
    AttitudeGains, Quadrotor, QuadrotorParams, ReducedQuadrotor, thrust_direction,
};
use proptest::prelude::*;

fn quad() -> Quadrotor {
    Quadrotor::new(QuadrotorParams::default(), AttitudeGains::default()).unwrap()
}

#[test]
fn level_hover_needs_thrust_m_g() {
    let q = quad();
    let p = *q.params();
    let mut x = SVector::<f64, 12>::zeros();
    x[2] = 10.0;
    let hover = q.command_for_force(&Vec3::new(0.0, 0.0, p.m * p.g), 0.0);
    assert_relative_eq!(hover.thrust, 19.6, epsilon = 1e-12);
    assert_relative_eq!(
        q.derivative(0.0, &x, &hover, &NoDisturbance)[5],
        0.0,
        epsilon = 1e-12
    );
    for k in 0..1000u32 {
        x = q.advance(f64::from(k) * 0.01, &x, &hover, &NoDisturbance, 0.01, 1);
    }
    assert_relative_eq!(x[2], 10.0, epsilon = 1e-9);
    // Any other thrust leaves hover.
    let low = q.command_for_force(&Vec3::new(0.0, 0.0, 0.95 * p.m * p.g), 0.0);
    assert!(q.derivative(0.0, &x, &low, &NoDisturbance)[5] < -0.4);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// From random small initial attitudes and rates, after 1 s the thrust vector R e₃ u_p
    /// equals the commanded force to 1e-3 N.
    #[test]
    fn inner_loop_reaches_the_commanded_force(
        roll in -0.3..0.3f64, pitch in -0.3..0.3f64, yaw in -0.5..0.5f64,
        rates in proptest::array::uniform3(-0.5..0.5f64),
        fx in -3.0..3.0f64, fy in -3.0..3.0f64, fz in 15.0..25.0f64,
    ) {
        let q = quad();
        let mut x = SVector::<f64, 12>::zeros();
        x[2] = 10.0;
        x[6] = roll; x[7] = pitch; x[8] = yaw;
        x[9] = rates[0]; x[10] = rates[1]; x[11] = rates[2];
        let force = Vec3::new(fx, fy, fz);
        let cmd = q.command_for_force(&force, 0.0);
        for k in 0..100u32 {
            x = q.advance(f64::from(k) * 0.01, &x, &cmd, &NoDisturbance, 0.01, 4);
        }
        let achieved = thrust_direction(x[6], x[7], x[8]) * cmd.thrust;
        prop_assert!((achieved - force).norm() < 1e-3, "{achieved} vs {force}");
    }
}

/// A gentle manoeuvre: the same force history (hover plus slow lateral sinusoids of 0.2 N)
/// applied to the reduced model (3) directly and to the full model through the force map and
/// inner loop. The attitude lag (about 2ζ/ω_n = 0.08 s) is the only difference, so positions
/// differ by about lag × speed (speeds stay below 0.7 m/s): within 6 cm over 20 s.
#[test]
fn reduced_and_full_models_agree_on_a_gentle_manoeuvre() {
    let q = quad();
    let p = *q.params();
    let reduced = ReducedQuadrotor::new(p).unwrap();
    let mut full = SVector::<f64, 12>::zeros();
    full[2] = 10.0;
    let mut red = Vector6::new(0.0, 0.0, 10.0, 0.0, 0.0, 0.0);
    let dt = 0.01;
    let mut worst: f64 = 0.0;
    for k in 0..2000u32 {
        let t = f64::from(k) * dt;
        let force = Vec3::new(0.2 * (0.5 * t).sin(), 0.2 * (0.3 * t).sin(), p.m * p.g);
        let cmd = q.command_for_force(&force, 0.0);
        full = q.advance(t, &full, &cmd, &NoDisturbance, dt, 4);
        red = reduced.advance(t, &red, &force, &NoDisturbance, dt, 4);
        let diff = (full.fixed_rows::<3>(0) - red.fixed_rows::<3>(0)).norm();
        worst = worst.max(diff);
    }
    assert!(worst < 0.06, "largest position difference {worst} m");
    assert!(
        red.fixed_rows::<2>(0).norm() > 0.5,
        "the manoeuvre moved the vehicle"
    );
}

#[test]
fn force_map_inverts_the_thrust_direction() {
    let q = quad();
    for &(f, yaw) in &[
        (Vec3::new(1.0, 2.0, 19.0), 0.0),
        (Vec3::new(-3.0, 0.5, 20.0), 1.2),
        (Vec3::new(0.0, -4.0, 15.0), -2.5),
    ] {
        let cmd = q.command_for_force(&f, yaw);
        assert_relative_eq!(
            thrust_direction(cmd.roll, cmd.pitch, cmd.yaw) * cmd.thrust,
            f,
            epsilon = 1e-12
        );
    }
    // A downward command is clamped to the tilt limit instead of flipping.
    let cmd = q.command_for_force(&Vec3::new(5.0, 0.0, -1.0), 0.0);
    assert!(cmd.pitch <= q.gains().max_tilt + 1e-15);
}

/// `advance` evaluates a UAV's disturbance once per distinct stage time; the state it reaches
/// is the plain RK4 of `derivative`: bit for bit for the reduced model, and to rounding for
/// the full one, whose stages turn the step's attitude rather than take its sines anew.
#[test]
fn advance_is_plain_rk4() {
    use petrel_core::integrate::zoh_advance;
    use petrel_vehicles::disturbance::PaperDisturbance;
    let d = PaperDisturbance::default();
    let q = quad();
    let mut x = SVector::<f64, 12>::zeros();
    x[2] = 10.0;
    x[6] = 0.02;
    x[10] = -0.1;
    let cmd = q.command_for_force(&Vec3::new(0.3, -0.2, 19.7), 0.4);
    let r = ReducedQuadrotor::new(QuadrotorParams::default()).unwrap();
    let xr = Vector6::new(0.0, 1.0, 10.0, 0.1, -0.3, 0.0);
    let u = Vec3::new(0.3, -0.2, 19.7);
    for (t, substeps) in [(0.0, 1), (1.37, 1), (12.5, 4)] {
        let plain = zoh_advance(|t, x| q.derivative(t, x, &cmd, &d), t, &x, 0.01, substeps);
        let full = q.advance(t, &x, &cmd, &d, 0.01, substeps);
        for k in 0..12 {
            assert!(
                (full[k] - plain[k]).abs() <= 1e-15 * (1.0 + x[k].abs()),
                "{k}"
            );
        }
        let plain = zoh_advance(|t, x| r.derivative(t, x, &u, &d), t, &xr, 0.01, substeps);
        assert_eq!(r.advance(t, &xr, &u, &d, 0.01, substeps), plain);
    }
}
