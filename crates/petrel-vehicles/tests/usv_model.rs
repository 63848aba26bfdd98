//! The USV model against analytic answers and finite differences of the hand point (7).

use approx::assert_relative_eq;
use nalgebra::{Vector2, Vector3, Vector6};
use petrel_vehicles::disturbance::{NoDisturbance, PaperDisturbance};
use petrel_vehicles::usv::{PSI, U, Usv, UsvParams, V};
use petrel_vehicles::{Plant, UnifiedModel};
use proptest::prelude::*;

fn usv() -> Usv {
    Usv::new(UsvParams::cybership2()).unwrap()
}

#[test]
fn constant_surge_force_reaches_the_analytic_steady_speed() {
    let usv = usv();
    let p = usv.params();
    for tau in [0.5, 2.0, 5.0] {
        // Root of d_u u + d_u1 u² = τ_u.
        let expected = (-p.d_u + (p.d_u * p.d_u + 4.0 * p.d_u1 * tau).sqrt()) / (2.0 * p.d_u1);
        let mut x = Vector6::new(0.0, 0.0, 0.4, 0.0, 0.0, 0.0);
        for k in 0..30_000u32 {
            x = usv.advance(
                f64::from(k) * 0.01,
                &x,
                &Vector2::new(tau, 0.0),
                &NoDisturbance,
                0.01,
                1,
            );
        }
        assert!(
            (x[U] - expected).abs() < 1e-6,
            "tau {tau}: u {} vs {expected}",
            x[U]
        );
        assert!(
            x[V].abs() < 1e-12 && (x[PSI] - 0.4).abs() < 1e-15,
            "straight run stays straight"
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Unforced and undisturbed, the Coriolis terms of (6) do no work and damping dissipates:
    /// the kinetic energy never grows along an RK4 trajectory (up to rounding, 1e-12 relative).
    #[test]
    fn unforced_hull_energy_never_grows(u in -3.0..3.0f64, v in -1.0..1.0f64, r in -2.0..2.0f64) {
        let usv = usv();
        let mut x = Vector6::new(0.0, 0.0, 0.0, u, v, r);
        let mut energy = usv.kinetic_energy(&x);
        let scale = energy.max(1e-9);
        for k in 0..2_000u32 {
            x = usv.advance(f64::from(k) * 0.01, &x, &Vector2::zeros(), &NoDisturbance, 0.01, 1);
            let next = usv.kinetic_energy(&x);
            prop_assert!(next <= energy + 1e-12 * scale, "step {k}: {next} > {energy}");
            energy = next;
        }
    }

    /// The hand point's velocity and acceleration equal central finite differences of (7)
    /// along a random forced, disturbed trajectory. Step h = 1e-4 s: the O(h²) truncation
    /// error is ~1e-8, so the tolerance is 1e-6 (velocity) and 1e-5 (acceleration, which also
    /// carries rounding of order ε/h²).
    #[test]
    fn hand_point_derivatives_match_finite_differences(
        psi in -3.0..3.0f64, u in -1.0..2.0f64, v in -0.5..0.5f64, r in -1.0..1.0f64,
        tau_u in -5.0..5.0f64, tau_r in -1.0..1.0f64, t0 in 0.0..20.0f64,
    ) {
        let usv = usv();
        let dist = PaperDisturbance::default();
        let tau = Vector2::new(tau_u, tau_r);
        let x0 = Vector6::new(1.0, -2.0, psi, u, v, r);
        let h = 1e-4;
        // Fine RK4 steps make the trajectory essentially exact at ±h, ±2h.
        let at = |dt: f64| usv.advance(t0, &x0, &tau, &dist, dt, 4);
        let (xm, xp) = (at(-h), at(h));
        let fd_vel = (usv.hand_point(&xp) - usv.hand_point(&xm)) / (2.0 * h);
        let fd_acc = (usv.hand_point(&xp) - 2.0 * usv.hand_point(&x0) + usv.hand_point(&xm)) / (h * h);
        let vel = usv.hand_point_velocity(&x0);
        let xdot = usv.derivative(t0, &x0, &tau, &dist);
        let acc = usv.hand_point_acceleration(&x0, &Vector3::new(xdot[3], xdot[4], xdot[5]));
        prop_assert!((vel - fd_vel).norm() < 1e-6, "vel {vel} vs {fd_vel}");
        prop_assert!((acc - fd_acc).norm() < 1e-5, "acc {acc} vs {fd_acc}");
        // And the unified model (11) gives the same acceleration: p̈ = F + G u.
        let unified = usv.lumped(t0, &x0, &dist) + usv.input_matrix(&x0) * tau;
        prop_assert!((unified - acc).norm() < 1e-12);
    }
}

#[test]
fn input_matrix_determinant_is_l_over_mu_mr() {
    let usv = usv();
    let p = usv.params();
    for psi in [-2.0, 0.0, 0.3, 2.9] {
        assert_relative_eq!(
            usv.input_matrix_at(psi).determinant(),
            p.l / (p.m_u * p.m_r),
            epsilon = 1e-15
        );
    }
}

#[test]
fn hand_point_inverse_round_trips() {
    let usv = usv();
    let p = Vector2::new(8.0, 0.0);
    let x = usv.state_from_hand_point(&p, 0.7, 0.1, 0.0, 0.0);
    assert_relative_eq!(usv.hand_point(&x), p, epsilon = 1e-14);
}

/// `advance` starts each RK4 step from the heading the last one ended on and turns it for
/// the stages; the state it reaches is the plain RK4 of `derivative` (a `sin_cos` at every
/// stage) to rounding, and the heading it hands back is that of the new state, bit for bit.
/// The `_at` forms equal the plain ones.
#[test]
fn advance_is_plain_rk4_to_rounding() {
    use petrel_core::integrate::zoh_advance;
    use petrel_vehicles::disturbance::SinCos;
    let (usv, d) = (usv(), PaperDisturbance::default());
    let x = Vector6::new(1.0, -2.0, 2.9, 0.7, -0.1, 0.3);
    let tau = Vector2::new(4.0, -1.5);
    for (t, substeps) in [(0.0, 1), (1.37, 1), (12.5, 4)] {
        let plain = zoh_advance(|t, x| usv.derivative(t, x, &tau, &d), t, &x, 0.01, substeps);
        let (state, heading) =
            usv.advance_from(SinCos::new(x[PSI]), t, &x, &tau, &d, 0.01, substeps);
        assert_eq!(usv.advance(t, &x, &tau, &d, 0.01, substeps), state);
        assert_eq!(heading, SinCos::new(state[PSI]));
        // The step moves each component by up to 10⁻²; rounding is 10⁻¹⁶ of the state.
        for k in 0..6 {
            assert!(
                (state[k] - plain[k]).abs() <= 1e-15 * (1.0 + x[k].abs()),
                "{k}"
            );
        }
        assert_eq!(
            usv.lumped_at(heading, t, &state, &d),
            usv.lumped(t, &state, &d)
        );
        assert_eq!(
            usv.hand_point_state_at(heading, &state),
            (
                usv.position(&state),
                usv.velocity(&state),
                usv.input_matrix(&state)
            )
        );
    }
}
