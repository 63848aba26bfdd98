//! The ESO (19): convergence, the discretisation's stability range, and the bound (38)–(39).

use approx::assert_relative_eq;
use nalgebra::{Matrix3, Vector1};
use petrel_core::Vec2;
use petrel_core::param::ParamError;
use petrel_observer::{DisturbanceObserver, Eso, EsoBound, EsoParams, NoObserver, ObserverError};
use proptest::prelude::*;

/// A double integrator ẍ = F(t) + u(t) driven by a known input held over each period,
/// observed by an ESO at dt. Returns the largest |F − F̂| after `settle` seconds.
fn run_1d(
    omega_o: f64,
    dt: f64,
    t_end: f64,
    settle: f64,
    f: impl Fn(f64) -> f64,
    input: impl Fn(f64) -> f64,
) -> f64 {
    let mut eso = Eso::<1>::new(EsoParams::bandwidth(omega_o), dt).unwrap();
    eso.reset_state(&Vector1::new(0.0), &Vector1::new(0.0));
    // Exact integration of the plant with fine sub-steps.
    let (mut x, mut v) = (0.0, 0.0);
    let sub = 20;
    let mut worst: f64 = 0.0;
    let steps = (t_end / dt).round() as usize;
    for k in 0..steps {
        let t = k as f64 * dt;
        let u = input(t);
        if t >= settle {
            worst = worst.max((eso.estimates().2[0] - f(t)).abs());
        }
        eso.step(&Vector1::new(x), &Vector1::new(u));
        let h = dt / f64::from(sub);
        for j in 0..sub {
            let tj = t + f64::from(j) * h;
            // Semi-implicit midpoint on a smooth F: error far below the observer's.
            let a = f(tj + 0.5 * h) + u;
            x += v * h + 0.5 * a * h * h;
            v += a * h;
        }
    }
    worst
}

#[test]
fn converges_on_a_sinusoid_and_error_falls_as_bandwidth_rises() {
    let (amp, w) = (0.8, 1.3);
    let f = |t: f64| amp * (w * t).sin();
    let input = |t: f64| 0.5 * (0.7 * t).sin();
    let omegas = [10.0, 20.0, 40.0, 80.0];
    let sweep: Vec<f64> = omegas
        .iter()
        .map(|&o| run_1d(o, 0.005, 30.0, 10.0, f, input))
        .collect();
    for pair in sweep.windows(2) {
        assert!(
            pair[1] < 0.6 * pair[0],
            "error did not fall with bandwidth: {sweep:?}"
        );
    }
    // The continuous ESO's error transfer is (F − F̂)/F = s(s² + 3ω_o s + 3ω_o²)/(s + ω_o)³;
    // at each bandwidth the sampled observer's steady error amplitude is within 15% of it.
    for (&o, &err) in omegas.iter().zip(&sweep) {
        let s = nalgebra::Complex::new(0.0, w);
        let h = s * (s * s + s * (3.0 * o) + 3.0 * o * o) / (s + o).powi(3);
        let predicted = amp * h.norm();
        assert!(
            (err / predicted - 1.0).abs() < 0.15,
            "ω_o = {o}: {err} vs continuous {predicted}"
        );
    }
}

#[test]
fn discretisation_stability_range_is_omega_dt_below_two() {
    // Accepted and convergent just below 2, refused at and above 2.
    let dt = 0.01;
    let worst = run_1d(190.0, dt, 20.0, 10.0, |_| 0.3, |_| 0.2);
    assert!(
        worst < 1e-6,
        "ω_o·dt = 1.9 must converge on a constant F, error {worst}"
    );
    for omega in [200.0, 210.0, 400.0] {
        assert!(matches!(
            Eso::<2>::new(EsoParams::bandwidth(omega), dt),
            Err(ObserverError::UnstableDiscretisation { .. })
        ));
    }
    // And the default is well inside: ω_o·dt = 0.4.
    assert!(Eso::<2>::new(EsoParams::default(), dt).is_ok());
}

#[test]
fn unstable_discretisation_really_diverges() {
    // Bypass the constructor's guard by integrating the error recursion directly at ω_o·dt = 2.1.
    let m = EsoParams::bandwidth(210.0).discrete_error_matrix(0.01);
    let mut e = nalgebra::Vector3::new(1e-3, 0.0, 0.0);
    for _ in 0..200 {
        e = m * e;
    }
    assert!(e.norm() > 1.0, "expected divergence, |e| = {}", e.norm());
}

#[test]
fn lyapunov_solution_is_spd_with_tiny_residual() {
    for params in [
        EsoParams::bandwidth(40.0),
        EsoParams {
            alpha1: 6.0,
            alpha2: 11.0,
            alpha3: 6.0,
            epsilon: 0.05,
        },
    ] {
        for q in [
            Matrix3::identity(),
            Matrix3::from_diagonal(&nalgebra::Vector3::new(1.0, 2.0, 5.0)),
        ] {
            let b = EsoBound::new(&params, &q).unwrap();
            assert!(
                b.residual(&params) < 1e-10,
                "residual {}",
                b.residual(&params)
            );
            assert_relative_eq!(b.p, b.p.transpose(), epsilon = 1e-14);
            assert!(b.p_min > 0.0);
        }
    }
}

#[test]
fn invalid_gains_are_refused() {
    let bad = EsoParams {
        alpha1: 1.0,
        alpha2: 1.0,
        alpha3: 2.0,
        epsilon: 0.1,
    };
    assert!(matches!(
        bad.validate(),
        Err(ObserverError::NotHurwitz { .. })
    ));
    let neg = EsoParams {
        epsilon: -0.1,
        ..EsoParams::default()
    };
    assert_eq!(
        neg.validate(),
        Err(ObserverError::Param(ParamError::NotPositive {
            field: "epsilon",
            value: -0.1
        }))
    );
    assert!(matches!(
        Eso::<2>::new(EsoParams::default(), f64::NAN),
        Err(ObserverError::Param(ParamError::NotPositive {
            field: "dt",
            ..
        }))
    ));
    let not_spd = Matrix3::from_diagonal(&nalgebra::Vector3::new(1.0, -1.0, 1.0));
    assert!(matches!(
        EsoBound::new(&EsoParams::default(), &not_spd),
        Err(ObserverError::Lyapunov { .. })
    ));
}

#[test]
fn no_observer_reports_zero_and_differences_position() {
    let mut o = NoObserver::new(0.1);
    o.reset(&Vec2::zeros(), &Vec2::zeros());
    o.update(&Vec2::new(1.0, 0.5), &Vec2::new(3.0, 3.0));
    assert_eq!(o.lumped(), Vec2::zeros());
    assert_relative_eq!(o.velocity(), Vec2::new(10.0, 5.0));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// After the transient, the ESO's error stays inside the crate's ultimate bound (38) for
    /// random bounded smooth disturbances F = Σ aₖ sin(wₖ t + φₖ), with the sampling term of
    /// `EsoBound::sampled` for the known input u = 0.5 sin 0.7t (|u̇| ≤ 0.35).
    /// ω_o = 40 rad/s at dt = 0.01 s (the defaults). The transient is cut at 1 s: 40 observer time constants, after which the
    /// initial error (F̂(0) = 0 against |F(0)| ≤ 3) has decayed by e⁻⁴⁰·poly(40).
    /// |Ḟ| is bounded by Σ|aₖ wₖ|.
    #[test]
    fn error_stays_inside_bound_38(
        comps in proptest::collection::vec((-1.0..1.0f64, 0.1..3.0f64, 0.0..6.3f64), 1..4),
    ) {
        let f = |t: f64| comps.iter().map(|&(a, w, p)| a * (w * t + p).sin()).sum::<f64>();
        let f_dot_max: f64 = comps.iter().map(|&(a, w, _)| (a * w).abs()).sum();
        let bound = EsoBound::new(&EsoParams::default(), &Matrix3::identity()).unwrap();
        let worst = run_1d(40.0, 0.01, 12.0, 1.0, f, |t| 0.5 * (0.7 * t).sin());
        let limit = bound.sampled(f_dot_max, 0.35, 0.01);
        prop_assert!(worst <= limit, "{worst} > bound {limit}");
    }
}

#[test]
fn sampling_offset_is_half_dt_times_the_input_rate() {
    // F = 0: the sampled ESO reports F̂ ≈ ½dt·u̇ (the term `EsoBound::sampled` adds).
    let dt = 0.01;
    let worst = run_1d(40.0, dt, 30.0, 5.0, |_| 0.0, |t| 0.5 * (0.7 * t).sin());
    let predicted = 0.5 * dt * 0.35;
    assert!(
        (worst / predicted - 1.0).abs() < 0.1,
        "{worst} vs {predicted}"
    );
}

#[test]
fn extreme_periods_and_gains_are_refused_not_looped_on() {
    assert!(matches!(
        Eso::<2>::new(EsoParams::default(), 1e308),
        Err(ObserverError::UnstableDiscretisation { .. })
    ));
    let huge = EsoParams {
        alpha1: 1e300,
        alpha2: 1e300,
        alpha3: 1.0,
        epsilon: 1e-300,
    };
    assert!(Eso::<2>::new(huge, 0.01).is_err());
}
