//! Traffic ships: non-cooperative vessels the team sees and must keep clear of.

use petrel_apf::Situation;
use petrel_sim::record::{Detail, Recording};
use petrel_sim::{Scenario, ScenarioError, Simulation, Summary};

/// One team vessel on its own route east at 1 m/s (a still leader, its offset moving), 15 m
/// short of the origin, and a traffic ship heading north at 1 m/s, 15 m south of the origin:
/// a crossing on a collision course, the ship on the vessel's starboard side, so the vessel
/// gives way. Limits 30 N and 10 N·m; `filter` is the safety filter, `law` the avoidance.
fn crossing(filter: &str, law: &str) -> (Recording, Summary) {
    let text = format!(
        "name = \"crossing a ship\"\n\
         [simulation]\nduration = 40.0\n\
         [leader]\nkind = \"line\"\nstart = [0.0, 0.0]\nvelocity = [0.0, 0.0]\n\
         [graph]\nleader = [1.0]\nlinks = []\n\
         [avoidance]\nlaw = \"{law}\"\n\
         [disturbance]\nkind = \"none\"\n\
         [safety]\nfilter = \"{filter}\"\n\
         [[agents]]\nkind = \"usv\"\nname = \"USV1\"\nposition = [-15.0, 0.0]\nsurge = 1.0\n\
         offset = [-15.0, 0.0]\noffset_velocity = [1.0, 0.0]\n\
         limits = {{ tau_u = 30.0, tau_r = 10.0 }}\n\
         [[traffic]]\nname = \"Ship\"\nposition = [0.0, -15.0]\nheading_deg = 90.0\nspeed = 1.0\n"
    );
    let scenario = Scenario::parse(&text).unwrap();
    let rec = Simulation::new(&scenario).record(Detail::Full).unwrap();
    let summary = Summary::of(&rec, "crossing", law, 40.0);
    (rec, summary)
}

/// With the improved APF and the filter the vessel keeps clear of the ship (hand point and
/// ship 1 m apart at contact, r₁ + the ship's radius); with neither, it runs into it. The
/// ship never reacts: it is where its course puts it at every sample.
#[test]
fn a_team_vessel_keeps_clear_of_a_traffic_ship_and_without_avoidance_hits_it() {
    let (rec, with) = crossing("cbf", "improved");
    let closest = with.min_distance_m.unwrap();
    eprintln!(
        "with the filter: closest {closest:.3} m, hull clearance {:.3} m",
        with.min_hull_clearance_m.unwrap()
    );
    assert!(
        with.collisions.is_empty() && closest > 1.0,
        "closest {closest} m"
    );
    assert!(with.min_hull_clearance_m.unwrap() > 0.0);
    assert_eq!(
        with.min_distance_pair,
        Some(["USV1".to_string(), "Ship".to_string()])
    );
    let end = rec.len() - 1;
    let ship = rec.traffic_at(end, 0);
    assert!((ship.position.y - (-15.0 + rec.times[end])).abs() < 1e-9);
    let (_, without) = crossing("none", "none");
    let d = without.min_distance_m.unwrap();
    assert!(
        !without.collisions.is_empty() && d < 1.0,
        "twin closest {d} m"
    );
}

/// The ship is in the outputs: its own columns in the time series, the pair's distance and
/// hull clearance, and the COLREGs assessment of the vessel's conduct toward it.
#[test]
fn the_traffic_ship_is_in_the_time_series_and_the_assessment() {
    let (rec, summary) = crossing("cbf", "improved");
    let header = rec.header();
    for column in [
        "Ship_x_m",
        "Ship_heading_rad",
        "d_USV1_Ship_m",
        "hull_clearance_USV1_Ship_m",
    ] {
        assert!(header.iter().any(|h| h == column), "no column {column}");
    }
    let all = rec.assessments();
    assert_eq!(all.len(), 1, "the vessel's conduct only, not the ship's");
    let (own, other, a) = &all[0];
    assert_eq!((rec.name(*own), rec.name(*other)), ("USV1", "Ship"));
    assert_eq!(a.situation, Situation::CrossingGiveWay);
    // The pair's closest footprints fall inside the encounter.
    assert_eq!(a.min_clearance, summary.min_hull_clearance_m);
    eprintln!(
        "verdict: {:?}, first manoeuvre {:?}",
        a.verdict, a.manoeuvre
    );
    assert_eq!(summary.colregs.encounters, 1);
}

#[test]
fn a_bad_traffic_field_is_named() {
    let text = Scenario::PAPER_TOML.to_string()
        + "\n[[traffic]]\nname = \"Ship\"\nposition = [0.0, 0.0]\nspeed = -1.0\nradius = 0.0\n";
    let Err(ScenarioError::Invalid(errors)) = Scenario::parse(&text) else {
        panic!("accepted");
    };
    let paths: Vec<&str> = errors.iter().map(|e| e.path.as_str()).collect();
    assert_eq!(paths, ["traffic[0].speed", "traffic[0].radius"]);
    let named_twice = Scenario::PAPER_TOML.to_string()
        + "\n[[traffic]]\nname = \"USV1\"\nposition = [0.0, 0.0]\nspeed = 1.0\n";
    let Err(ScenarioError::Invalid(errors)) = Scenario::parse(&named_twice) else {
        panic!("accepted");
    };
    assert_eq!(errors[0].path, "traffic[0].name");
}
