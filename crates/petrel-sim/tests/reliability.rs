//! Numerical guards and actuator limits.

use petrel_sim::record::Detail;
use petrel_sim::{Scenario, SimError, Simulation, Summary};

fn paper_with(edits: &[(&str, &str)]) -> Scenario {
    let mut text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/paper.toml"
    ))
    .unwrap();
    for (from, to) in edits {
        assert!(text.contains(from), "fixture lacks {from:?}");
        text = text.replacen(from, to, 1);
    }
    Scenario::parse(&text).unwrap()
}

fn run(s: &Scenario) -> Result<Summary, SimError> {
    let rec = Simulation::new(s).record(Detail::Metrics)?;
    Ok(Summary::of(&rec, "t", "t", s.duration()))
}

#[test]
fn an_unstable_gain_set_stops_with_the_documented_error() {
    // k·λ_max(L+B)·dt ≈ 1e4 · 4.36 · 0.01: the sampled loop is violently unstable.
    let s = paper_with(&[("gain = 2.0 ", "gain = 1.0e4 ")]);
    let err = run(&s).unwrap_err();
    let SimError::Diverged {
        t,
        agent,
        quantity,
        value,
    } = &err
    else {
        panic!("expected divergence, got {err}")
    };
    assert!(*t > 0.0 && *t < 10.0, "stopped at {t}");
    assert!(s.agents().iter().any(|a| a.name() == agent));
    assert!(!quantity.is_empty() && (!value.is_finite() || value.abs() > 1e6));
    let msg = err.to_string();
    assert!(
        msg.starts_with("simulation diverged at t = ")
            && msg.contains(&format!("agent {agent} has {quantity}")),
        "{msg}"
    );
}

#[test]
fn vessels_starting_inside_the_prohibited_ring_are_handled_and_reported() {
    // USV3 starts 0.4 m from USV4 (inside d_c = 1 m), another pair exactly at d_c.
    let s = paper_with(&[
        ("position = [4.0, 4.0]", "position = [7.6, 4.0]"),
        ("position = [4.0, 0.0]", "position = [7.0, 0.0]"),
    ]);
    let summary = run(&s).expect("no NaN, no panic");
    let pair = |a: &str, b: &str| {
        summary
            .collisions
            .iter()
            .find(|c| c.pair == [a.to_string(), b.to_string()])
            .unwrap_or_else(|| panic!("no {a}-{b} collision in {:?}", summary.collisions))
    };
    let deep = pair("USV3", "USV4");
    assert!(
        deep.start_s.abs() < 1e-12,
        "reported from the first sample: {deep:?}"
    );
    assert!(
        deep.depth_m >= 0.6 - 1e-9 && deep.min_distance_m <= 0.4 + 1e-9,
        "{deep:?}"
    );
    let touching = pair("USV1", "USV2");
    assert!(
        touching.start_s.abs() < 1e-12,
        "a pair exactly at d_c counts: {touching:?}"
    );
    assert!(
        summary
            .tracking_error_last10s_m
            .values()
            .all(|e| e.is_finite() && *e < 0.05),
        "{:?}",
        summary.tracking_error_last10s_m
    );
}

#[test]
fn actuator_limits_are_applied_recorded_and_fed_to_the_observer() {
    let limits_usv = "limits = { tau_u = 60.0, tau_r = 15.0 }";
    let s = paper_with(&[
        ("name = \"USV1\"", &format!("name = \"USV1\"\n{limits_usv}")),
        ("name = \"USV2\"", &format!("name = \"USV2\"\n{limits_usv}")),
        ("name = \"USV3\"", &format!("name = \"USV3\"\n{limits_usv}")),
        ("name = \"USV4\"", &format!("name = \"USV4\"\n{limits_usv}")),
        (
            "name = \"UAV\"",
            "name = \"UAV\"\nlimits = { thrust = 26.0, tilt_deg = 25.0 }",
        ),
    ]);
    let rec = Simulation::new(&s).record(Detail::Full).unwrap();
    let summary = Summary::of(&rec, "t", "t", 80.0);
    assert!(
        summary.peak_tau_u_n <= 60.0 + 1e-9 && summary.peak_tau_r_nm <= 15.0 + 1e-9,
        "{summary:?}"
    );
    assert!(summary.peak_uav_force_n <= 26.0 + 1e-9);
    for name in ["UAV", "USV1", "USV3"] {
        assert!(
            summary.saturated_fraction[name] > 0.0,
            "{name} never saturated"
        );
    }
    // Commanded and applied inputs differ while saturated, and the CSV has both.
    let i = 1;
    let k = (0..rec.len()).find(|&k| rec.agent(k, i).limited).unwrap();
    assert!(rec.agent(k, i).command.input != rec.agent(k, i).applied);
    let mut csv = Vec::new();
    rec.write_csv(&mut csv).unwrap();
    let header = String::from_utf8(csv)
        .unwrap()
        .lines()
        .next()
        .unwrap()
        .to_string();
    assert!(header.contains("USV1_tau_u_applied_n") && header.contains("UAV_uz_applied_n"));
    // Fed the applied input, the observer still converges once saturation ends, and the team
    // still reaches its formation.
    for (name, &e) in &summary.eso_error_max_m_s2 {
        assert!(
            e < 0.1 * summary.lumped_peak_after_transient_m_s2[name].max(0.1),
            "{name}: ESO error {e}"
        );
    }
    assert!(
        summary.tracking_error_last10s_m.values().all(|&e| e < 0.05),
        "{:?}",
        summary.tracking_error_last10s_m
    );
}
