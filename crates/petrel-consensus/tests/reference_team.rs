//! Double integrators on the paper's graph converge to the formation around a moving leader,
//! and the gain check of (43)–(47) bounds their Lyapunov function V₁.

use petrel_consensus::CommGraph;
use petrel_consensus::gains::{check_gains, lyapunov_v1};
use petrel_consensus::reference::double_integrator_team;
use petrel_core::Vec2;

fn paper_offsets() -> Vec<Vec2> {
    let a = 1.5;
    vec![
        Vec2::zeros(),
        Vec2::new(0.0, 3.0 * a),
        Vec2::new(-(3.0f64).sqrt() * a, 0.0),
        Vec2::new((3.0f64).sqrt() * a, 0.0),
        Vec2::new(0.0, a),
    ]
}

fn paper_starts() -> Vec<Vec2> {
    vec![
        Vec2::new(6.0, 2.0),
        Vec2::new(8.0, 0.0),
        Vec2::new(4.0, 0.0),
        Vec2::new(4.0, 4.0),
        Vec2::new(8.0, 4.0),
    ]
}

#[test]
fn team_converges_to_the_formation_around_a_moving_leader() {
    let g = CommGraph::paper_section4();
    let line = |t: f64| {
        (
            Vec2::new(6.0 + 0.5 * t, 2.0),
            Vec2::new(0.5, 0.0),
            Vec2::zeros(),
        )
    };
    let run = double_integrator_team(
        &g,
        &paper_offsets(),
        2.0,
        &line,
        &paper_starts(),
        0.01,
        80.0,
        false,
    );
    let first = run.max_error[0];
    let last = *run.max_error.last().unwrap();
    assert!(first > 1.0, "starts out of formation: {first}");
    assert!(
        last < 1e-3,
        "converged to the formation: final error {last} m"
    );
    // A curving leader (F_l ≠ 0) without feed-forward leaves a small residual set, and with it
    // the error vanishes.
    let curve = |t: f64| {
        (
            Vec2::new(6.0 + 0.5 * t, 2.0 + (0.1 * t).sin()),
            Vec2::new(0.5, 0.1 * (0.1 * t).cos()),
            Vec2::new(0.0, -0.01 * (0.1 * t).sin()),
        )
    };
    let plain = double_integrator_team(
        &g,
        &paper_offsets(),
        2.0,
        &curve,
        &paper_starts(),
        0.01,
        120.0,
        false,
    );
    let ff = double_integrator_team(
        &g,
        &paper_offsets(),
        2.0,
        &curve,
        &paper_starts(),
        0.01,
        120.0,
        true,
    );
    let tail = |r: &[f64]| r[r.len() - 1000..].iter().copied().fold(0.0, f64::max);
    assert!(
        tail(&plain.max_error) < 0.2,
        "residual set {}",
        tail(&plain.max_error)
    );
    assert!(tail(&ff.max_error) < 1e-3 && tail(&ff.max_error) < 0.1 * tail(&plain.max_error));
}

#[test]
fn gain_check_on_the_paper_graph_and_v1_stays_under_47() {
    let g = CommGraph::paper_section4();
    let n = g.len();
    // The default k = 2 (ζ = 0.5, ρ = 1.5) converges (see the test above) but V₁ of (40) does
    // not certify it: Θ_ρ − Ξ has a negative eigenvalue. The certificate needs ρ ≳ 10 here.
    let default = check_gains(&g, &vec![2.0; n], &vec![0.5; n], 0.0).unwrap();
    assert!(
        !default.satisfied && default.lambda_min < -0.1,
        "{default:?}"
    );
    let k = 20.5;
    let check = check_gains(&g, &vec![k; n], &vec![0.5; n], 0.0).unwrap();
    assert!(check.satisfied && check.decay_rate > 0.005, "{check:?}");

    // Along the reference run (F_l = 0, so Δ = 0) V₁ decays at least as fast as (47) says.
    let line = |t: f64| {
        (
            Vec2::new(6.0 + 0.5 * t, 2.0),
            Vec2::new(0.5, 0.0),
            Vec2::zeros(),
        )
    };
    let dt = 0.001;
    let mut x = paper_starts();
    let mut v = vec![Vec2::zeros(); n];
    let offsets = paper_offsets();
    let zero = vec![Vec2::zeros(); n];
    let (mut e1, mut e2) = (vec![Vec2::zeros(); n], vec![Vec2::zeros(); n]);
    let mut v1_0 = None;
    for s in 0..20_000u32 {
        let t = f64::from(s) * dt;
        let (xl, vl, _) = line(t);
        g.errors(&x, &v, &offsets, &zero, (&xl, &vl), &mut e1, &mut e2);
        let xb1: Vec<Vec2> = (0..n).map(|i| x[i] - xl - offsets[i]).collect();
        let xb2: Vec<Vec2> = (0..n).map(|i| v[i] - vl).collect();
        let v1 = lyapunov_v1(&xb1, &xb2, &e1, &e2);
        let v1_0 = *v1_0.get_or_insert(v1);
        // 1e-3 relative slack for the Euler discretisation of the continuous argument.
        assert!(
            v1 <= check.v1_envelope(v1_0, t) * (1.0 + 1e-3) + 1e-12,
            "t = {t}: V1 = {v1}"
        );
        for i in 0..n {
            v[i] += -(e1[i] + e2[i]) * k * dt;
            x[i] += v[i] * dt;
        }
    }
}
