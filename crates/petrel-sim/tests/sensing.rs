//! Noisy measurements (`[sensing]`): the controller, its observers and the guidance see them,
//! the outputs the truth. No noise is the paper's run to the byte; noise is seeded, and the
//! ESO's error grows with it while the formation still holds.

use petrel_sim::record::Detail;
use petrel_sim::{Scenario, ScenarioError, Simulation, Summary};

fn summary(extra: &str) -> Summary {
    let scenario = Scenario::parse(&(Scenario::PAPER_TOML.to_string() + extra)).unwrap();
    let rec = Simulation::new(&scenario)
        .run_recorded(Detail::Metrics, |_| {})
        .unwrap();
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
