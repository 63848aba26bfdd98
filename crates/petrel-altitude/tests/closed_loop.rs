//! The adaptive altitude law on the reduced vertical model of (3),
//! z̈ = u_az/m − d ż/m − g + Δ_az with the paper's Δ_az = 0.3 cos 0.2t.

use nalgebra::Vector2;
use petrel_altitude::{
    AdaptiveAltitudeParams, AdaptiveFuzzyAltitude, AltitudeController, AltitudeState, PdAltitude,
    PdParams, Reference,
};
use petrel_core::integrate::zoh_advance;
use proptest::prelude::*;

const M: f64 = 2.0;
const D: f64 = 0.012;
const G: f64 = 9.8;
const DT: f64 = 0.01;

struct Run {
    /// (t, e_zp) every step.
    errors: Vec<(f64, f64)>,
    /// V_z along the run, for the given ideal constants.
    lyapunov: Vec<f64>,
}

fn fly(
    law: &mut AdaptiveFuzzyAltitude,
    reference: Reference,
    z0: f64,
    t_end: f64,
    ideal: (f64, f64, f64),
) -> Run {
    let mut x = Vector2::new(z0, 0.0);
    let mut errors = Vec::new();
    let mut lyapunov = Vec::new();
    let steps = (t_end / DT).round() as u32;
    for k in 0..steps {
        let t = f64::from(k) * DT;
        let r = reference.at(t);
        let s = AltitudeState { z: x[0], vz: x[1] };
        errors.push((t, s.z - r.c_p));
        lyapunov.push(law.lyapunov(&s, &r, ideal.0, ideal.1, ideal.2));
        let u = law.control(&s, &r, DT);
        x = zoh_advance(
            |t, x| Vector2::new(x[1], u / M - D * x[1] / M - G + 0.3 * (0.2 * t).cos()),
            t,
            &x,
            DT,
            4,
        );
    }
    Run { errors, lyapunov }
}

fn tail(run: &Run, from: f64) -> impl Iterator<Item = f64> + '_ {
    run.errors
        .iter()
        .filter(move |(t, _)| *t >= from)
        .map(|&(_, e)| e)
}

/// The largest |value|, NaN if any value is NaN (so a diverged run can never pass).
fn max_abs(values: impl Iterator<Item = f64>) -> f64 {
    values.fold(0.0_f64, |a, b| {
        if a.is_nan() || b.is_nan() {
            f64::NAN
        } else {
            a.max(b.abs())
        }
    })
}

fn law(f: impl FnOnce(&mut AdaptiveAltitudeParams)) -> AdaptiveFuzzyAltitude {
    let mut p = AdaptiveAltitudeParams::default();
    f(&mut p);
    AdaptiveFuzzyAltitude::new(p).unwrap()
}

const HOLD: Reference = Reference::Constant { altitude: 10.0 };

#[test]
fn paper_law_sags_and_feed_forward_removes_the_sag() {
    let mut plain = law(|p| p.gravity_feedforward = false);
    let mut ff = law(|_| ());
    let ideal = (0.0, 0.0, 0.5);
    let a = fly(&mut plain, HOLD, 10.0, 80.0, ideal);
    let b = fly(&mut ff, HOLD, 10.0, 80.0, ideal);
    let mean = |r: &Run| tail(r, 60.0).sum::<f64>() / tail(r, 60.0).count() as f64;
    let worst = |r: &Run| max_abs(tail(r, 60.0));
    let (sag, ff_mean) = (mean(&a), mean(&b));
    assert!(
        sag < -0.03 && sag > -0.3,
        "the law as printed sags: mean error {sag} m"
    );
    assert!(
        ff_mean.abs() < 0.1 * sag.abs(),
        "feed-forward removes the sag: {ff_mean} vs {sag}"
    );
    assert!(worst(&b) < 0.05, "feed-forward residual {} m", worst(&b));
}

#[test]
fn converges_from_a_1m_offset_to_a_residual_set_that_shrinks_with_varsigma() {
    let ideal = (0.0, 0.0, 0.5);
    let residual = |vs: f64| {
        let mut l = law(|p| {
            p.gravity_feedforward = false;
            p.varsigma1 = vs;
            p.varsigma2 = vs;
        });
        let run = fly(&mut l, HOLD, 9.0, 80.0, ideal);
        max_abs(tail(&run, 60.0))
    };
    // Measured: 0.104, 0.082, 0.061, 0.042 m. (From a 2 m offset, ς = 0.15 makes the sampled
    // loop diverge: the robust gains 1/(2ς²) grow too large for dt = 0.01 s.)
    let sweep: Vec<f64> = [0.3, 0.25, 0.2, 0.15].into_iter().map(residual).collect();
    assert!(sweep[0] < 0.15, "ς = 0.3: residual {} m", sweep[0]);
    for pair in sweep.windows(2) {
        assert!(
            pair[1] < 0.9 * pair[0],
            "the residual set shrinks with ς: {sweep:?}"
        );
    }
}

#[test]
fn tracks_smooth_step_and_ramp_references() {
    for reference in [
        Reference::SmoothStep {
            from: 10.0,
            to: 12.0,
            start: 5.0,
            duration: 10.0,
        },
        Reference::Ramp {
            from: 10.0,
            rate: 0.2,
            start: 5.0,
        },
    ] {
        let mut l = law(|_| ());
        let run = fly(&mut l, reference, 10.0, 40.0, (0.0, 0.0, 0.5));
        let worst = max_abs(run.errors.iter().map(|e| e.1));
        assert!(worst < 0.1, "{reference:?}: worst error {worst} m");
    }
}

/// Along a closed-loop run of the law as printed, V_z of (56) stays below the envelope of
/// (61) through Theorem 1: V_z(t) ≤ V_z(0)e^{−ϑt} + (v_z/ϑ)(1 − e^{−ϑt}).
/// Ideal constants of Part D for this plant: with the normalised basis, θ* = −g·1 (nine
/// entries) reproduces F_az's gravity exactly, so κ₁₁ = 9g²; κ₁₂ = (ε̄₁ + Δ̄_az)² with the
/// drag residual ε̄₁ ≤ d·|ż|max/m ≈ 0.01 and Δ̄_az = 0.3; H_az = 1/m.
#[test]
fn lyapunov_function_stays_below_the_bound_of_61() {
    let mut l = law(|p| p.gravity_feedforward = false);
    let ideal = (9.0 * G * G, (0.01f64 + 0.3).powi(2), 1.0 / M);
    let (rate, drift) = l.decay_and_drift(ideal.0, ideal.1, ideal.2);
    let run = fly(&mut l, HOLD, 8.0, 80.0, ideal);
    let v0 = run.lyapunov[0];
    for (k, &v) in run.lyapunov.iter().enumerate() {
        let t = k as f64 * DT;
        let envelope = v0 * (-rate * t).exp() + drift / rate * (1.0 - (-rate * t).exp());
        assert!(v <= envelope, "t = {t}: V_z = {v} > {envelope}");
    }
    // And it decreased: the estimates moved toward their ideal values.
    assert!(*run.lyapunov.last().unwrap() < v0);
}

#[test]
fn pd_baseline_holds_altitude_with_gravity_compensation() {
    let mut pd = PdAltitude::new(PdParams::default()).unwrap();
    let mut x = Vector2::new(8.0, 0.0);
    for k in 0..4000u32 {
        let t = f64::from(k) * DT;
        let r = HOLD.at(t);
        let u = pd.control(&AltitudeState { z: x[0], vz: x[1] }, &r, DT);
        x = zoh_advance(
            |t, x| Vector2::new(x[1], u / M - D * x[1] / M - G + 0.3 * (0.2 * t).cos()),
            t,
            &x,
            DT,
            4,
        );
    }
    // Δ_az/k_p bounds the steady error: 0.3/4 = 0.075 m.
    assert!((x[0] - 10.0).abs() < 0.08, "z = {}", x[0]);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    /// Projection keeps Ĥ inside [H_min, H_max], and κ̂₁₁, κ̂₁₂ stay non-negative, for any
    /// sequence of states, references and periods.
    #[test]
    fn projection_keeps_the_estimates_in_bounds(
        seq in proptest::collection::vec((-50.0..50.0f64, -20.0..20.0f64, -30.0..30.0f64, 1e-4..0.5f64), 1..200),
        h0 in 0.3..1.0f64,
    ) {
        let mut l = law(|p| p.h0 = h0);
        for (z, vz, c_p, dt) in seq {
            let r = Reference::Constant { altitude: c_p }.at(0.0);
            let u = l.control(&AltitudeState { z, vz }, &r, dt);
            prop_assert!(u.is_finite());
            let (k11, k12, h) = l.estimates();
            prop_assert!((0.3..=1.0).contains(&h), "Ĥ = {h}");
            prop_assert!(k11 >= 0.0 && k12 >= 0.0, "κ̂ = {k11}, {k12}");
        }
    }
}
