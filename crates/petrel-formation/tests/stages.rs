//! The stages around the nominal law: a channel that reports the truth through the general
//! path gives exactly the ideal channel's commands, and one that reports stale states changes
//! them; the pass-through filter changes nothing.

use petrel_apf::{ApfParams, ImprovedApf};
use petrel_consensus::{CommGraph, GraphKind};
use petrel_core::{Mat2, Vec2};
use petrel_formation::{
    AgentCommand, AgentKind, AgentMeasurement, AgentSpec, FormationController, LeaderState,
    NeighbourChannel, NeighbourView, SafetyFilter, SafetyInput, SafetyReport,
};
use petrel_observer::NoObserver;
use std::sync::atomic::{AtomicUsize, Ordering};

/// The truth, but through the general (non-ideal) path of the controller.
struct Truthful;

impl NeighbourChannel for Truthful {
    fn view(&self, _receiver: usize, sender: usize, truth: &AgentMeasurement) -> NeighbourView {
        NeighbourView::current(sender, truth)
    }
}

/// Every state half a second old, extrapolated backwards at constant velocity.
struct Stale;

impl NeighbourChannel for Stale {
    fn view(&self, receiver: usize, sender: usize, truth: &AgentMeasurement) -> NeighbourView {
        if receiver == sender {
            return NeighbourView::current(sender, truth);
        }
        NeighbourView {
            position: truth.position - truth.velocity * 0.5,
            age: 0.5,
            ..NeighbourView::current(sender, truth)
        }
    }
}

/// Returns the nominal command, but counts its neighbours (it sees them within 3 m).
struct Counting(std::sync::atomic::AtomicUsize);

impl SafetyFilter for Counting {
    type Scratch = ();

    fn scratch(&self) {}

    fn range(&self) -> f64 {
        3.0
    }

    fn filter(&self, input: &SafetyInput<'_>, (): &mut ()) -> (Vec2, SafetyReport) {
        (self.0).fetch_add(input.neighbours.len(), Ordering::Relaxed);
        assert!(input.neighbours.windows(2).all(|w| w[0].agent < w[1].agent));
        (input.nominal, SafetyReport::default())
    }
}

const N: usize = 30;

fn team() -> (
    FormationController<NoObserver, ImprovedApf, petrel_altitude::PdAltitude>,
    Vec<AgentMeasurement>,
) {
    let links: Vec<(usize, usize, f64)> = (0..N).map(|i| (i, (i + 1) % N, 1.0)).collect();
    let mut leader = vec![0.0; N];
    leader[0] = 1.0;
    let graph = CommGraph::from_edges(N, &links, &leader, GraphKind::Undirected).unwrap();
    let specs = (0..N)
        .map(|i| AgentSpec {
            kind: AgentKind::Usv,
            gain: 2.0,
            // Distinct offsets, so a mix-up of whose offset is subtracted shows.
            offset: Vec2::new(i as f64 * 1.7, -(i as f64) * 0.9),
            observer: NoObserver::new(0.01),
            altitude: None,
            input_bound: Vec2::repeat(f64::INFINITY),
        })
        .collect();
    let apf = ImprovedApf::new(ApfParams::default()).unwrap();
    let controller = FormationController::new(graph, specs, apf).unwrap();
    // A crowded patch (about one vessel per 2 m²) moving in many directions.
    let meas = (0..N)
        .map(|i| {
            let a = i as f64 * 2.399;
            AgentMeasurement {
                position: Vec2::new((i % 6) as f64 * 1.4, (i / 6) as f64 * 1.4),
                velocity: Vec2::new(a.cos(), a.sin()) * 0.8,
                heading: a,
                yaw_rate: 0.0,
                input_matrix: Mat2::new(0.04, -0.2, 0.02, 0.18),
                altitude: None,
            }
        })
        .collect();
    (controller, meas)
}

fn commands<O, A, H, C, S>(
    mut c: FormationController<O, A, H, C, S>,
    meas: &[AgentMeasurement],
) -> Vec<AgentCommand>
where
    O: petrel_observer::DisturbanceObserver,
    A: petrel_apf::CollisionAvoidance,
    H: petrel_altitude::AltitudeController,
    C: NeighbourChannel,
    S: SafetyFilter,
{
    let leader = LeaderState {
        position: Vec2::new(3.0, 3.0),
        velocity: Vec2::new(0.5, 0.0),
    };
    let reference = petrel_altitude::Reference::Constant { altitude: 0.0 }.at(0.0);
    let mut out = vec![AgentCommand::default(); meas.len()];
    c.initialise(meas);
    c.compute(0.0, meas, &leader, &reference, 0.01, &mut out)
        .unwrap();
    out
}

#[test]
fn a_truthful_channel_on_the_general_path_gives_the_ideal_commands() {
    let (c, meas) = team();
    let ideal = commands(c.clone(), &meas);
    let general = commands(c.clone().with_channel(Truthful), &meas);
    assert_eq!(ideal, general);
    // The case exercises avoidance and consensus both.
    assert!(ideal.iter().filter(|c| c.avoidance.norm() > 0.0).count() > N / 2);
    let stale = commands(c.with_channel(Stale), &meas);
    for (i, (a, b)) in ideal.iter().zip(&stale).enumerate() {
        assert_ne!(
            a.e1, b.e1,
            "agent {i}: the consensus error ignores the channel"
        );
    }
    assert!(
        ideal
            .iter()
            .zip(&stale)
            .any(|(a, b)| a.avoidance != b.avoidance)
    );
}

#[test]
fn a_filter_that_passes_its_nominal_command_changes_nothing_and_sees_its_range() {
    let (c, meas) = team();
    let plain = commands(c.clone(), &meas);
    let mut filtered = c.with_safety_filter(Counting(AtomicUsize::new(0)));
    let leader = LeaderState {
        position: Vec2::new(3.0, 3.0),
        velocity: Vec2::new(0.5, 0.0),
    };
    let reference = petrel_altitude::Reference::Constant { altitude: 0.0 }.at(0.0);
    let mut out = vec![AgentCommand::default(); N];
    filtered.initialise(&meas);
    filtered
        .compute(0.0, &meas, &leader, &reference, 0.01, &mut out)
        .unwrap();
    assert_eq!(plain, out);
    // Every ordered pair within 3 m, counted by brute force.
    let within = (0..N)
        .flat_map(|i| (0..N).map(move |j| (i, j)))
        .filter(|&(i, j)| i != j && (meas[i].position - meas[j].position).norm() <= 3.0)
        .count();
    assert_eq!(filtered.safety_filter().0.load(Ordering::Relaxed), within);
    // Split over three lanes on rayon's threads: the same commands, every pair seen once.
    let mut threaded = filtered.with_lanes(3);
    threaded.safety_filter().0.store(0, Ordering::Relaxed);
    let mut again = vec![AgentCommand::default(); N];
    threaded
        .compute(0.0, &meas, &leader, &reference, 0.01, &mut again)
        .unwrap();
    assert_eq!(out, again);
    assert_eq!(threaded.safety_filter().0.load(Ordering::Relaxed), within);
}

/// `with_altitude` replaces each UAV's altitude law, and only the vertical command follows it:
/// a PD law twice as stiff doubles the proportional part of u_az and leaves the x-y input.
#[test]
fn a_swapped_altitude_law_sets_the_vertical_command() {
    use petrel_altitude::{AltitudeState, PdAltitude, PdParams};
    let links = [(0, 1, 1.0)];
    let graph = CommGraph::from_edges(2, &links, &[1.0, 0.0], GraphKind::Undirected).unwrap();
    let pd = |kp: f64| {
        PdAltitude::new(PdParams {
            kp,
            ..PdParams::default()
        })
        .unwrap()
    };
    let specs = (0..2)
        .map(|i| AgentSpec {
            kind: AgentKind::Uav,
            gain: 2.0,
            offset: Vec2::new(0.0, 2.0 * f64::from(i)),
            observer: NoObserver::new(0.01),
            altitude: Some(pd(4.0)),
            input_bound: Vec2::repeat(f64::INFINITY),
        })
        .collect();
    let soft = FormationController::new(graph, specs, petrel_apf::NoAvoidance).unwrap();
    let stiff = soft.clone().with_altitude(|_| pd(8.0));
    let meas: Vec<AgentMeasurement> = (0..2)
        .map(|i| AgentMeasurement {
            position: Vec2::new(1.0, 2.0 * f64::from(i)),
            velocity: Vec2::zeros(),
            heading: 0.0,
            yaw_rate: 0.0,
            input_matrix: Mat2::identity() * 0.5,
            // 1 m below the constant reference of 0 m, at rest.
            altitude: Some(AltitudeState { z: -1.0, vz: 0.0 }),
        })
        .collect();
    let (soft, stiff) = (commands(soft, &meas), commands(stiff, &meas));
    let gravity = 2.0 * 9.8;
    for (s, t) in soft.iter().zip(&stiff) {
        assert!(
            (s.vertical - (gravity + 2.0 * 4.0)).abs() < 1e-12,
            "{}",
            s.vertical
        );
        assert!(
            (t.vertical - (gravity + 2.0 * 8.0)).abs() < 1e-12,
            "{}",
            t.vertical
        );
        assert_eq!(s.input, t.input);
    }
}
