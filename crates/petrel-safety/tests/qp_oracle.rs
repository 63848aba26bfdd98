//! The exact QP solver against a general interior-point solver (Clarabel) on random problems.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus,
};
use petrel_core::Vec2;
use petrel_core::rng::SplitMix64;
use petrel_safety::{HalfPlane, closest_point};

/// min ½‖x − t‖² s.t. nₖᵀx ≥ cₖ as Clarabel's ½xᵀPx + qᵀx, Ax + s = b, s ≥ 0 with
/// P = I, q = −t, A = −N, b = −c. `None` when Clarabel finds it infeasible.
fn oracle(target: Vec2, planes: &[HalfPlane]) -> Option<Vec2> {
    let p = CscMatrix::from(&[[1.0, 0.0], [0.0, 1.0]]);
    let q = [-target.x, -target.y];
    let rows: Vec<[f64; 2]> = planes.iter().map(|h| [-h.normal.x, -h.normal.y]).collect();
    let a = CscMatrix::from(&rows);
    let b: Vec<f64> = planes.iter().map(|h| -h.offset).collect();
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(1e-12)
        .tol_gap_rel(1e-12)
        .tol_feas(1e-12)
        .build()
        .unwrap();
    let cones = [NonnegativeConeT(planes.len())];
    let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings).unwrap();
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            Some(Vec2::new(solver.solution.x[0], solver.solution.x[1]))
        }
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => None,
        other => panic!("oracle failed: {other:?}"),
    }
}

/// A problem like the filter's: a box of input planes (a rotated, sheared parallelogram
/// containing 0) and 0–8 barrier half-planes, some of which cut the box away entirely.
fn problem(rng: &mut SplitMix64) -> (Vec2, Vec<HalfPlane>) {
    let mut u = |lo: f64, hi: f64| lo + (hi - lo) * rng.next_f64();
    let mut planes = Vec::new();
    let (theta, shear) = (u(-3.2, 3.2), u(-0.8, 0.8));
    for k in 0..2 {
        let angle = theta + f64::from(k) * (std::f64::consts::FRAC_PI_2 + shear);
        let n = Vec2::new(angle.cos(), angle.sin());
        let bound = u(0.2, 3.0);
        planes.push(HalfPlane::new(n, -bound));
        planes.push(HalfPlane::new(-n, -bound));
    }
    let barriers = (u(0.0, 9.0)) as usize;
    for _ in 0..barriers {
        let angle = u(-3.2, 3.2);
        planes.push(HalfPlane::new(
            Vec2::new(angle.cos(), angle.sin()),
            u(-3.0, 1.5),
        ));
    }
    let target = Vec2::new(u(-5.0, 5.0), u(-5.0, 5.0));
    (target, planes)
}

#[test]
fn the_exact_solver_matches_clarabel_on_ten_thousand_random_problems() {
    let mut rng = SplitMix64::new(0x5afe);
    let (mut solved, mut infeasible) = (0, 0);
    for case in 0..10_000 {
        let (target, planes) = problem(&mut rng);
        let ours = closest_point(target, &planes);
        match (ours, oracle(target, &planes)) {
            (Ok(x), Some(y)) => {
                assert!(
                    (x - y).norm() <= 1e-6,
                    "case {case}: ours {x:?}, clarabel {y:?}, target {target:?}, {planes:?}"
                );
                // Ours is feasible to rounding, not just close to Clarabel's.
                for p in &planes {
                    assert!(p.slack(&x) >= -1e-9, "case {case}: violates {p:?}");
                }
                solved += 1;
            }
            (Err(_), None) => infeasible += 1,
            (ours, theirs) => {
                panic!("case {case}: ours {ours:?}, clarabel {theirs:?}, {target:?}, {planes:?}")
            }
        }
    }
    // Both kinds of problem were tested in numbers.
    assert!(
        solved > 3000 && infeasible > 1000,
        "{solved} solved, {infeasible} infeasible"
    );
}
