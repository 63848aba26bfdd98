//! Noisy measurements (`[sensing]`): the controller, its observers and the guidance see them,
//! the outputs the truth. No noise is the paper's run to the byte; noise is seeded, and the
//! ESO's error grows with it while the formation still holds.

use petrel_sim::record::Detail;
use petrel_sim::{Scenario, ScenarioError, Simulation, Summary};

fn summary(extra: &str) -> Summary {
    let scenario = Scenario::parse(&(Scenario::PAPER_TOML.to_string() + extra)).unwrap();
    let rec = Simulation::new(&scenario).record(Detail::Metrics).unwrap();
    Summary::of(&rec, "paper", "improved", scenario.duration())
}

const NOISE: &str = "\n[sensing]\nposition_sigma_m = 0.05\nvelocity_sigma_m_s = 0.05\n\
                     heading_sigma_deg = 1.0\nseed = 11\n";

fn json(s: &Summary) -> String {
    serde_json::to_string(s).unwrap()
}

#[test]
fn no_noise_is_the_paper_and_noise_is_seeded() {
    let ideal = summary("");
    assert_eq!(json(&summary("\n[sensing]\nseed = 5\n")), json(&ideal));
    let noisy = summary(NOISE);
    assert_eq!(
        json(&summary(NOISE)),
        json(&noisy),
        "the same seed, the same run"
    );
    let other = summary(&NOISE.replace("seed = 11", "seed = 12"));
    assert_ne!(json(&other), json(&noisy));
    assert_ne!(json(&noisy), json(&ideal));
}

/// With GNSS-like noise (5 cm, 5 cm/s, 1°) the ESO, differentiating noisy positions, is
/// worse by far, and the formation still holds its slots to within a few noise widths.
#[test]
fn the_observer_sees_the_noise_and_the_formation_holds() {
    let ideal = summary("");
    let noisy = summary(NOISE);
    for (agent, &e) in &noisy.eso_error_max_m_s2 {
        let clean = ideal.eso_error_max_m_s2[agent];
        eprintln!(
            "{agent}: ESO error {clean:.3} → {e:.3} m/s², tracking {:.3} → {:.3} m",
            ideal.tracking_error_last10s_m[agent], noisy.tracking_error_last10s_m[agent]
        );
        assert!(e > 2.0 * clean, "{agent}: {clean} → {e}");
    }
    for (agent, &e) in &noisy.tracking_error_last10s_m {
        assert!(e < 0.5, "{agent}: {e} m");
        assert!(e > ideal.tracking_error_last10s_m[agent], "{agent}");
    }
    assert!(noisy.collisions.is_empty());
}

#[test]
fn a_negative_sigma_is_named() {
    let text = Scenario::PAPER_TOML.to_string()
        + "\n[sensing]\nposition_sigma_m = -0.1\nheading_sigma_deg = nan\n";
    let Err(ScenarioError::Invalid(errors)) = Scenario::parse(&text) else {
        panic!("accepted");
    };
    let paths: Vec<&str> = errors.iter().map(|e| e.path.as_str()).collect();
    assert_eq!(
        paths,
        ["sensing.position_sigma_m", "sensing.heading_sigma_deg"]
    );
}

/// USV1 on its own route east at 1 m/s, with the COLREGs guidance, the APF and the filter,
/// and a ship crossing from starboard (`tests/colregs_encounters.rs`), seen through
/// `detection` (a `[sensing.traffic]` table).
fn crossing(detection: &str) -> (petrel_sim::record::Recording, Summary) {
    let text = format!(
        "[simulation]\nduration = 40.0\n\
         [leader]\nkind = \"line\"\nstart = [0.0, 0.0]\nvelocity = [0.0, 0.0]\n\
         [graph]\nleader = [1.0]\nlinks = []\n[disturbance]\nkind = \"none\"\n\
         [safety]\nfilter = \"cbf\"\nparams = {{ max_speed = 2.0 }}\n\
         [guidance]\nlaw = \"colregs\"\n[sensing.traffic]\n{detection}\n\
         [[agents]]\nkind = \"usv\"\nname = \"USV1\"\nposition = [-14.0, 0.0]\nsurge = 1.0\n\
         offset = [-14.0, 0.0]\noffset_velocity = [1.0, 0.0]\n\
         limits = {{ tau_u = 30.0, tau_r = 10.0 }}\n\
         [[traffic]]\nname = \"Ship\"\nposition = [0.0, -14.0]\nheading_deg = 90.0\nspeed = 1.0\n"
    );
    let scenario = Scenario::parse(&text).unwrap();
    let rec = Simulation::new(&scenario).record(Detail::Full).unwrap();
    let summary = Summary::of(&rec, "crossing", "improved", 40.0);
    (rec, summary)
}

/// A radar at 1 Hz with 0.3 m and 0.1 m/s of noise still lets the give-way vessel act early;
/// one that sees only 6 m makes it late. The filter keeps both clear.
#[test]
fn the_give_way_vessel_acts_on_what_it_detects() {
    let verdict = |rec: &petrel_sim::record::Recording| {
        let all = rec.assessments();
        assert_eq!(all.len(), 1);
        all[0].2.verdict.clone()
    };
    let (rec, s) = crossing("rate_hz = 1.0\nposition_sigma_m = 0.3\nvelocity_sigma_m_s = 0.1");
    eprintln!(
        "radar at 1 Hz: closest {:.3} m, {:?}",
        s.min_distance_m.unwrap(),
        verdict(&rec)
    );
    assert!(s.collisions.is_empty());
    assert!(verdict(&rec).compliant, "{:?}", verdict(&rec));
    let (rec, s) = crossing("range_m = 6.0");
    let late = verdict(&rec);
    eprintln!(
        "range 6 m: closest {:.3} m, {late:?}",
        s.min_distance_m.unwrap()
    );
    assert!(s.collisions.is_empty());
    assert!(
        !late.compliant && late.reasons.iter().any(|r| r.contains("late")),
        "{late:?}"
    );
}

#[test]
fn a_bad_detection_is_named() {
    let text = Scenario::PAPER_TOML.to_string()
        + "\n[sensing.traffic]\nrange_m = 0.0\nrate_hz = -1.0\nposition_sigma_m = -0.1\n";
    let Err(ScenarioError::Invalid(errors)) = Scenario::parse(&text) else {
        panic!("accepted");
    };
    let paths: Vec<&str> = errors.iter().map(|e| e.path.as_str()).collect();
    assert_eq!(
        paths,
        [
            "sensing.traffic.range_m",
            "sensing.traffic.rate_hz",
            "sensing.traffic.position_sigma_m"
        ]
    );
}
