//! The paper's Section 4 study, end to end: the acceptance criteria of the formation issue.

use petrel_sim::record::Detail;
use petrel_sim::scenario::AvoidanceLaw;
use petrel_sim::{Recording, Scenario, Simulation, Summary};

fn paper() -> Scenario {
    Scenario::load(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/paper.toml"
    )))
    .unwrap()
}

fn run(law: AvoidanceLaw) -> (Recording, Summary) {
    let s = paper().with_avoidance(law);
    let rec = Simulation::new(&s).record(Detail::Full).unwrap();
    let summary = Summary::of(&rec, "paper", "test", s.duration());
    (rec, summary)
}

/// Both runs must track the formation and estimate the lumped dynamics.
fn assert_tracks_and_estimates(s: &Summary, case: &str) {
    for (name, &e) in &s.tracking_error_last10s_m {
        assert!(
            e < 0.05,
            "{case}: {name} tracking error over the last 10 s is {e} m"
        );
    }
    for (name, &e) in &s.eso_error_max_m_s2 {
        let scale = s.lumped_peak_after_transient_m_s2[name];
        assert!(
            e < 0.1 * scale,
            "{case}: {name} ESO error {e} m/s² is not below 10% of the peak |F| {scale}"
        );
    }
    assert!(
        s.altitude_error_last10s_m < 0.05,
        "{case}: altitude error {}",
        s.altitude_error_last10s_m
    );
}

#[test]
fn with_avoidance_no_pair_comes_within_collision_distance() {
    let (rec, s) = run(AvoidanceLaw::Improved);
    assert_eq!(rec.len(), 8000);
    let min = s.min_distance_m.unwrap();
    assert!(
        min > 1.0,
        "closest pair {:?} at {min} m",
        s.min_distance_pair
    );
    assert!(s.collisions.is_empty() && s.first_collision_s.is_none());
    // The README's figures: 1.185 m, USV1–USV3, at 0.84 s.
    assert!(
        (min - 1.185).abs() < 1e-3,
        "closest {min} m, README 1.185 m"
    );
    assert_eq!(
        s.min_distance_pair,
        Some(["USV1".to_string(), "USV3".to_string()])
    );
    assert!((s.min_distance_t_s.unwrap() - 0.84).abs() < 0.01);
    assert_tracks_and_estimates(&s, "with avoidance");
    // The encounters were classified and logged.
    assert!(
        rec.events
            .iter()
            .any(|e| e.ring == petrel_apf::Ring::Emergency)
    );
}

#[test]
fn without_avoidance_usv1_and_usv4_collide_at_0_87_s() {
    let (_, s) = run(AvoidanceLaw::None);
    let first = s.first_collision_s.expect("a collision without avoidance");
    // The README's figures: USV1 and USV4 collide at 0.87 s and come to 0.69 m (0.693 m).
    assert!((first - 0.87).abs() < 0.01, "first collision at {first} s");
    let min = s.min_distance_m.unwrap();
    assert!((min - 0.693).abs() < 1e-3, "closest {min} m, README 0.69 m");
    assert_eq!(
        s.min_distance_pair,
        Some(["USV1".to_string(), "USV4".to_string()])
    );
    assert!(
        s.collisions
            .iter()
            .all(|c| c.depth_m > 0.0 && c.end_s >= c.start_s)
    );
    assert_tracks_and_estimates(&s, "without avoidance");
}

/// Without avoidance USV1's and USV4's hulls (CyberShip II capsules) touch once, from 1.31 s
/// to 1.45 s, 0.034 m deep: the summary counts the episode and the event log opens and closes
/// it; with the APF the hulls stay 0.341 m apart.
#[test]
fn without_avoidance_usv1_and_usv4_hulls_touch_once() {
    use petrel_sim::record::EventKind;
    let (rec, s) = run(AvoidanceLaw::None);
    assert_eq!(s.collision_criterion, "hand_point");
    assert_eq!(s.hull_contact_episodes, 1);
    let clearance = s.min_hull_clearance_m.unwrap();
    assert!((clearance + 0.0336).abs() < 1e-4, "clearance {clearance} m");
    let hull: Vec<_> = rec
        .events
        .iter()
        .filter(|e| e.kind != EventKind::Encounter)
        .map(|e| {
            (
                e.kind,
                rec.names[e.own].as_str(),
                rec.names[e.other].as_str(),
                e.t,
            )
        })
        .collect();
    assert_eq!(hull.len(), 2, "{hull:?}");
    assert_eq!(hull[0].0, EventKind::HullContact);
    assert_eq!(hull[1].0, EventKind::HullClear);
    assert_eq!((hull[0].1, hull[0].2), ("USV1", "USV4"));
    assert!((hull[0].3 - 1.31).abs() < 1e-9 && (hull[1].3 - 1.46).abs() < 1e-9);
    let (_, with) = run(AvoidanceLaw::Improved);
    assert_eq!(with.hull_contact_episodes, 0);
    assert!((with.min_hull_clearance_m.unwrap() - 0.3405).abs() < 1e-4);
}

#[test]
fn the_same_scenario_twice_gives_identical_outputs() {
    let once = || {
        let (rec, s) = run(AvoidanceLaw::Improved);
        let mut csv = Vec::new();
        rec.write_csv(&mut csv).unwrap();
        (csv, serde_json::to_string(&s).unwrap())
    };
    let (a, b) = (once(), once());
    assert!(a.0 == b.0, "timeseries differ");
    assert_eq!(a.1, b.1);
}

#[test]
fn full_uav_model_flies_the_study_too() {
    let s = paper().with_uav_model(petrel_sim::scenario::UavModel::Full);
    let rec = Simulation::new(&s).record(Detail::Full).unwrap();
    let sum = Summary::of(&rec, "paper", "full", 80.0);
    assert!(sum.min_distance_m.unwrap() > 1.0);
    assert!(
        sum.tracking_error_last10s_m["UAV"] < 0.05,
        "{:?}",
        sum.tracking_error_last10s_m
    );
    assert!(sum.altitude_error_last10s_m < 0.05);
}

#[test]
fn csv_header_names_every_column_with_its_unit() {
    let s = paper().with_duration(0.1).unwrap();
    let rec = Simulation::new(&s).record(Detail::Full).unwrap();
    let mut csv = Vec::new();
    rec.write_csv(&mut csv).unwrap();
    let text = String::from_utf8(csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(lines.clone().count(), 10);
    for line in lines {
        assert_eq!(line.split(',').count(), header.len());
    }
    let units = ["_s", "_m", "_m_s", "_rad", "_n", "_nm", "_m_s2"];
    for col in &header {
        assert!(
            units.iter().any(|u| col.ends_with(u)),
            "column {col} has no unit"
        );
    }
    for col in [
        "t_s",
        "UAV_z_m",
        "USV1_tau_u_n",
        "USV4_tau_r_nm",
        "USV2_fhat_x_m_s2",
        "d_USV1_USV4_m",
    ] {
        assert!(header.contains(&col), "missing {col}");
    }
}

/// The COLREGs assessment of the paper's study: every ordered pair closes at once as the
/// formation assembles, so each of the 12 is an encounter from the first sample; manoeuvres
/// count from when the risk of collision arises (a predicted CPA under 2 m). The formation
/// law knows nothing of the rules: both give-way vessels whose CPA falls below 2 m fail Rule
/// 16, one overtaking turn is too small to see, and one stand-on vessel slows after the
/// give-way vessel acted. Four CPAs are near misses (below r₂).
#[test]
fn the_colregs_assessment_of_the_study() {
    let (rec, s) = run(AvoidanceLaw::Improved);
    let all = rec.assessments();
    assert_eq!(all.len(), 12);
    assert_eq!(s.colregs.encounters, 12);
    assert_eq!(s.colregs.compliant, 8);
    assert_eq!(s.colregs.near_misses, 4);
    assert_eq!(s.colregs.collisions, 0);
    let failing: Vec<(&str, &str, &str)> = all
        .iter()
        .filter(|(_, _, a)| !a.verdict.compliant)
        .map(|(i, j, a)| {
            (
                rec.names[*i].as_str(),
                rec.names[*j].as_str(),
                a.verdict.reasons[0].split(':').next().unwrap(),
            )
        })
        .collect();
    assert_eq!(
        failing,
        [
            (
                "USV2",
                "USV3",
                "stand-on manoeuvred before the emergency ring, at 2.5 m, after the give-way vessel acted"
            ),
            ("USV3", "USV1", "did not keep clear"),
            ("USV3", "USV4", "action not readily apparent"),
            ("USV4", "USV1", "did not keep clear"),
        ]
    );
}
