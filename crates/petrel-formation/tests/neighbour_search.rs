//! The grid neighbour search gives the same avoidance forces as testing every pair.

use petrel_altitude::PdAltitude;
use petrel_apf::{ApfParams, ImprovedApf};
use petrel_consensus::{CommGraph, GraphKind};
use petrel_core::{Mat2, Vec2};
use petrel_formation::{
    AgentCommand, AgentKind, AgentMeasurement, AgentSpec, FormationController, LeaderState,
    NeighbourSearch,
};
use petrel_observer::NoObserver;
use proptest::prelude::*;

fn controller(
    n: usize,
    search: NeighbourSearch,
) -> FormationController<NoObserver, ImprovedApf, PdAltitude> {
    let links: Vec<(usize, usize, f64)> = (1..n).map(|i| (i - 1, i, 1.0)).collect();
    let mut leader = vec![0.0; n];
    leader[0] = 1.0;
    let graph = CommGraph::from_edges(n, &links, &leader, GraphKind::Undirected).unwrap();
    let specs = (0..n)
        .map(|_| AgentSpec {
            kind: AgentKind::Usv,
            gain: 2.0,
            offset: Vec2::zeros(),
            observer: NoObserver::new(0.01),
            altitude: None,
            input_bound: Vec2::repeat(f64::INFINITY),
        })
        .collect();
    FormationController::new(
        graph,
        specs,
        ImprovedApf::new(ApfParams::default()).unwrap(),
    )
    .unwrap()
    .with_neighbour_search(search)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Random dense fleets larger than `SMALL_TEAM` (smaller ones test all pairs whatever the
    /// search, so they would compare all pairs with themselves): every agent's avoidance
    /// acceleration and input agree bit for bit, since both searches visit neighbours in index
    /// order.
    #[test]
    fn grid_forces_equal_all_pairs(
        fleet in proptest::collection::vec((-8.0..8.0f64, -8.0..8.0f64, -1.0..1.0f64, -1.0..1.0f64, -3.2..3.2f64), petrel_formation::SMALL_TEAM + 1..120),
    ) {
        let n = fleet.len();
        let meas: Vec<AgentMeasurement> = fleet
            .iter()
            .map(|&(x, y, vx, vy, h)| AgentMeasurement {
                position: Vec2::new(x, y),
                velocity: Vec2::new(vx, vy),
                heading: h,
                yaw_rate: 0.0,
                input_matrix: Mat2::new(0.04, -0.2, 0.02, 0.18),
                altitude: None,
            })
            .collect();
        let leader = LeaderState { position: Vec2::zeros(), velocity: Vec2::new(0.5, 0.0) };
        let reference = petrel_altitude::Reference::Constant { altitude: 0.0 }.at(0.0);
        let mut out = [vec![AgentCommand::default(); n], vec![AgentCommand::default(); n]];
        for (k, search) in [NeighbourSearch::Grid, NeighbourSearch::AllPairs].into_iter().enumerate() {
            let mut c = controller(n, search);
            c.initialise(&meas);
            c.compute(0.0, &meas, &leader, &reference, 0.01, &mut out[k]).unwrap();
        }
        for (i, (g, a)) in out[0].iter().zip(&out[1]).enumerate() {
            prop_assert_eq!(g.avoidance, a.avoidance, "agent {}", i);
            prop_assert_eq!(g.input, a.input, "agent {}", i);
        }
    }
}
