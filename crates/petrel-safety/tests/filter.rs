//! The filter's command on random states: always deliverable and finite, and where the
//! constraints can be met, meeting every one of them.

use petrel_core::frames::relative_bearing;
use petrel_core::{Mat2, Vec2};
use petrel_encounter::{Role, Zone};
use petrel_formation::{AgentMeasurement, InputSet, NeighbourView, SafetyFilter, SafetyInput};
use petrel_safety::{CbfFilter, CbfParams, PairBarrier};
use proptest::prelude::*;

/// G(ψ) of a CyberShip II hand point (m_u = 25.8 kg, m_r = 2.76 kg·m², L = 0.5 m).
fn input_matrix(psi: f64) -> Mat2 {
    let (s, c) = psi.sin_cos();
    let (mu, lr) = (1.0 / 25.8, 0.5 / 2.76);
    Mat2::new(c * mu, -s * lr, s * mu, c * lr)
}

fn v2() -> impl Strategy<Value = Vec2> {
    (-1.0..1.0f64, -1.0..1.0f64).prop_map(|(x, y)| Vec2::new(x, y))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]
    #[test]
    fn the_command_is_deliverable_and_meets_the_barriers_when_it_can(
        psi in -3.2..3.2f64,
        yaw_rate in -2.0..2.0f64,
        velocity in v2(),
        lumped in v2(),
        nominal in (-5.0..5.0f64, -5.0..5.0f64),
        limits in (5.0..40.0f64, 2.0..15.0f64),
        others in prop::collection::vec((-6.0..6.0f64, -6.0..6.0f64, v2()), 0..6),
    ) {
        let g = input_matrix(psi);
        let own = AgentMeasurement {
            position: Vec2::zeros(),
            velocity,
            heading: psi,
            yaw_rate,
            input_matrix: g,
            altitude: None,
        };
        let inputs = InputSet { input_matrix: g, bound: Vec2::new(limits.0, limits.1) };
        let params = CbfParams::default();
        let alpha = params.braking(&inputs);
        let neighbours: Vec<NeighbourView> = others
            .iter()
            .enumerate()
            .map(|(k, &(x, y, v))| NeighbourView {
                agent: k + 1,
                position: Vec2::new(x, y),
                velocity: v,
                heading: 0.0,
                age: 0.0,
                extrapolated: false,
            })
            .collect();
        let filter = CbfFilter::new(params, vec![alpha; others.len() + 1]).unwrap();
        let (w, report) = filter.filter(&SafetyInput {
            agent: 0,
            own: &own,
            lumped_estimate: lumped,
            nominal: Vec2::new(nominal.0, nominal.1),
            inputs,
            neighbours: &neighbours,
            obstacles: &[],
            first_obstacle: 0,
            dt: 0.01,
        }, &mut filter.scratch());
        prop_assert!(w.iter().all(|x| x.is_finite()));
        prop_assert!(inputs.contains(w), "{w:?} is not deliverable");
        prop_assert_eq!(report.constraints as usize, neighbours.len());
        if !report.infeasible {
            // ḣ ≥ −γh for own share, with the worst observer error against it.
            let robust = std::f64::consts::SQRT_2 * params.estimate_error;
            for n in &neighbours {
                // A give-way vessel (the other in zones A–C) takes the whole pair on its own
                // braking; a stand-on vessel half of the joint barrier (equal capacities).
                let bearing = relative_bearing(psi, &(n.position - own.position));
                let gives_way = Zone::of(bearing).role() == Role::GiveWay;
                let (pair_alpha, share) = if gives_way { (alpha, 1.0) } else { (2.0 * alpha, 0.5) };
                let b = PairBarrier::new(
                    own.position, own.velocity, n.position, n.velocity, pair_alpha,
                    params.safe_distance(),
                );
                let need = share * b.required(params.gamma) + robust;
                prop_assert!(b.normal.dot(&(lumped + w)) >= need - 1e-9);
            }
        }
    }
}
