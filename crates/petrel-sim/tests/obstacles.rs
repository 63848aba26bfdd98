//! Static obstacles: a formation whose leader's line runs over an island, and one whose
//! slots lie inside the banks of a channel two vessels wide. With the improved APF and the
//! safety filter, under limits of 30 N and 10 N·m, no hull touches an obstacle and every
//! vessel keeps making progress; without avoidance the hulls run into them, and without
//! sliding along the boundary the vessels stall at the channel's mouth (the potential field's
//! local minimum). Bad obstacles are named field by field.

use petrel_sim::record::{Detail, Recording};
use petrel_sim::{Scenario, ScenarioError, Simulation, Summary};

const LIMITS: &str = "limits = { tau_u = 30.0, tau_r = 10.0 }";

/// The improved APF and the filter, guarding hand points (the paper's criterion) or hulls;
/// no avoidance at all.
const FULL: (&str, &str, &str) = ("improved", "cbf", "hand_point");
const FULL_HULL: (&str, &str, &str) = ("improved", "cbf", "hull");
const NOTHING: (&str, &str, &str) = ("none", "none", "hand_point");

/// USVs at `slots` (offsets, m) behind a leader east at 0.5 m/s from the origin, on a chain
/// graph, with `law` and `filter` guarding `criterion`, for `duration` s, among `obstacles`
/// (TOML).
fn formation(
    slots: &[[f64; 2]],
    (law, filter, criterion): (&str, &str, &str),
    duration: f64,
    obstacles: &str,
) -> String {
    let mut text = format!(
        "[simulation]\nduration = {duration:?}\n\
         [leader]\nkind = \"line\"\nstart = [0.0, 0.0]\nvelocity = [0.5, 0.0]\n\
         [graph]\nleader = [{}]\nlinks = [{}]\n\
         [avoidance]\nlaw = \"{law}\"\n[disturbance]\nkind = \"none\"\n\
         [safety]\nfilter = \"{filter}\"\ncollision_criterion = \"{criterion}\"\n\
         params = {{ range = 6.0 }}\n",
        vec!["1.0"; slots.len()].join(", "),
        (1..slots.len())
            .map(|k| format!("[{}, {k}, 1.0]", k - 1))
            .collect::<Vec<_>>()
            .join(", "),
    );
    for (k, [x, y]) in slots.iter().enumerate() {
        let agent = format!(
            "[[agents]]\nkind = \"usv\"\nname = \"USV{}\"\nposition = [{x:?}, {y:?}]\n\
             surge = 0.5\noffset = [{x:?}, {y:?}]\n{LIMITS}\n",
            k + 1
        );
        text.push_str(&agent);
    }
    text + obstacles
}

/// An island of radius 1.5 m at (15, 0.2): the middle vessel's slot runs over it.
const ISLAND: &str =
    "[[obstacles]]\nkind = \"circle\"\nname = \"Island\"\ncenter = [15.0, 0.2]\nradius = 1.5\n";
const ABREAST: [[f64; 2]; 3] = [[0.0, 3.0], [0.0, 0.0], [0.0, -3.0]];

/// Banks from x = 8 to 40 m, 4 m apart: two lanes for hand points kept 1 m apart and 0.5 m
/// from a bank (under the hull criterion the filter's disc of a hull's reach, 1.13 m, leaves
/// room for one). The slots, 2.5 m either side of the leader, lie inside the banks.
const CHANNEL: &str = "[[obstacles]]\nkind = \"polygon\"\nname = \"North bank\"\n\
     vertices = [[8.0, 2.0], [40.0, 2.0], [40.0, 5.0], [8.0, 5.0]]\n\
     [[obstacles]]\nkind = \"polygon\"\nname = \"South bank\"\n\
     vertices = [[8.0, -2.0], [8.0, -5.0], [40.0, -5.0], [40.0, -2.0]]\n";
const WIDE: [[f64; 2]; 2] = [[0.0, 2.5], [0.0, -2.5]];

fn run(text: &str, slide: bool) -> (Recording, Summary) {
    let scenario = Scenario::parse(text).unwrap();
    let rec = Simulation::new(&scenario)
        .map_controller(|c| c.with_obstacle_slide(slide))
        .record(Detail::Full)
        .unwrap();
    let summary = Summary::of(&rec, "obstacles", "improved", scenario.duration());
    (rec, summary)
}

/// The least distance (m) any USV moves, start to end, over any `window` s: a stalled
/// vessel, or one that rocks in place, moves next to nothing.
fn least_progress(rec: &Recording, window: f64) -> f64 {
    let dt = rec.times[1] - rec.times[0];
    let lag = (window / dt).round() as usize;
    (0..rec.names.len())
        .flat_map(|i| {
            (lag..rec.len())
                .map(move |k| (rec.agent(k, i).position - rec.agent(k - lag, i).position).norm())
        })
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn a_formation_passes_an_island_without_contact_and_without_it_runs_aground() {
    let text = formation(&ABREAST, FULL_HULL, 60.0, ISLAND);
    let (rec, summary) = run(&text, true);
    let clearance = summary.min_obstacle_clearance_m.unwrap();
    let progress = least_progress(&rec, 20.0);
    eprintln!(
        "island: clearance {clearance:.3} m ({:?}), least progress in 20 s {progress:.2} m, \
         final errors {:?}",
        summary.min_obstacle_clearance_pair, summary.final_tracking_error_m
    );
    assert!(clearance > 0.0 && summary.obstacle_contacts.is_empty());
    assert!(summary.collisions.is_empty(), "{:?}", summary.collisions);
    assert!(progress > 2.0, "a vessel stalled: {progress} m in 20 s");
    // Past the island, every vessel is back in its slot.
    assert_eq!(summary.agents_at_slot, 3);
    // The time series carries each hull's clearance to the nearest obstacle.
    assert!(
        rec.header()
            .iter()
            .any(|h| h == "obstacle_clearance_USV2_m")
    );
    let least = rec
        .obstacle_clearances
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    assert!((least - clearance).abs() < 1e-12, "{least} vs {clearance}");
    let (aground, twin) = run(&formation(&ABREAST, NOTHING, 60.0, ISLAND), true);
    assert_eq!(
        twin.obstacle_contacts.len(),
        1,
        "{:?}",
        twin.obstacle_contacts
    );
    assert_eq!(twin.obstacle_contacts[0].pair, ["USV2", "Island"]);
    assert!(twin.min_obstacle_clearance_m.unwrap() < -1.0);
    // The event log has the contact's start and end, at the episode's times.
    let mut log = Vec::new();
    aground.write_events_csv(&mut log).unwrap();
    let log = String::from_utf8(log).unwrap();
    let rows: Vec<&str> = log.lines().filter(|l| l.contains("obstacle_")).collect();
    assert_eq!(rows.len(), 2, "{rows:?}");
    let episode = &twin.obstacle_contacts[0];
    assert!(rows[0].starts_with(&format!(
        "{},obstacle_contact,USV2,Island,",
        episode.start_s
    )));
    assert!(
        rows[1].contains(",obstacle_clear,USV2,Island,"),
        "{}",
        rows[1]
    );
}

#[test]
fn a_formation_wider_than_a_channel_squeezes_through_and_keeps_moving() {
    let text = formation(&WIDE, FULL, 100.0, CHANNEL);
    let (rec, summary) = run(&text, true);
    let clearance = summary.min_obstacle_clearance_m.unwrap();
    let progress = least_progress(&rec, 20.0);
    eprintln!(
        "channel: clearance {clearance:.3} m ({:?}), hulls {:.3} m apart, least progress in \
         20 s {progress:.2} m",
        summary.min_obstacle_clearance_pair,
        summary.min_hull_clearance_m.unwrap()
    );
    assert!(
        clearance > 0.0 && summary.collisions.is_empty(),
        "{summary:?}"
    );
    assert!(progress > 2.0, "a vessel stalled: {progress} m in 20 s");
    assert_eq!(summary.agents_at_slot, 2);
    // The twins: without avoidance both hulls run through the banks; without sliding the
    // vessels stall at the mouth, where the push into the bank and the repulsion balance.
    let (_, aground) = run(&formation(&WIDE, NOTHING, 100.0, CHANNEL), true);
    assert_eq!(aground.obstacle_contacts.len(), 2);
    let (stuck, _) = run(&text, false);
    let stalled = least_progress(&stuck, 20.0);
    eprintln!("without sliding: least progress in 20 s {stalled:.3} m");
    assert!(stalled < 0.5, "without sliding: {stalled} m in 20 s");
}

#[test]
fn bad_obstacles_are_named() {
    let bad = formation(
        &ABREAST,
        FULL,
        10.0,
        "[[obstacles]]\nkind = \"circle\"\ncenter = [15.0, 0.0]\nradius = -1.0\n\
         [[obstacles]]\nkind = \"polygon\"\nvertices = [[0.0, 0.0], [2.0, 0.0], [1.0, 0.5], [1.0, 2.0]]\n\
         [[obstacles]]\nkind = \"circle\"\ncenter = [0.0, 3.0]\nradius = 1.0\n",
    );
    let Err(ScenarioError::Invalid(errors)) = Scenario::parse(&bad) else {
        panic!("accepted");
    };
    let found: Vec<(&str, &str)> = errors
        .iter()
        .map(|e| (e.path.as_str(), e.message.as_str()))
        .collect();
    assert_eq!(found.len(), 3, "{found:?}");
    assert_eq!(found[0].0, "obstacles[0].radius");
    assert_eq!(found[1].0, "obstacles[1].vertices");
    assert!(
        found[1].1.contains("not convex at vertex 2"),
        "{}",
        found[1].1
    );
    assert_eq!(found[2].0, "obstacles[2]");
    assert!(
        found[2].1.contains("\"USV1\" starts inside"),
        "{}",
        found[2].1
    );
    let unknown = formation(
        &ABREAST,
        FULL,
        10.0,
        "[[obstacles]]\nkind = \"square\"\ncenter = [15.0, 0.0]\n",
    );
    let error = Scenario::parse(&unknown).unwrap_err().to_string();
    assert!(error.contains("square"), "{error}");
}
