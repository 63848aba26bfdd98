//! Bad scenarios are refused with errors that name the field.

use petrel_sim::{Scenario, ScenarioError};

fn paper_text() -> String {
    std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/paper.toml"
    ))
    .unwrap()
}

/// The error paths of `text`, or the parse message.
fn errors(text: &str) -> Vec<String> {
    match Scenario::parse(text) {
        Ok(_) => vec![],
        Err(ScenarioError::Invalid(list)) => list.iter().map(|e| e.path.clone()).collect(),
        Err(e) => vec![e.to_string()],
    }
}

fn with(from: &str, to: &str) -> String {
    let text = paper_text();
    assert!(text.contains(from), "fixture lacks {from:?}");
    text.replacen(from, to, 1)
}

#[test]
fn the_paper_scenario_is_valid() {
    assert_eq!(errors(&paper_text()), Vec::<String>::new());
}

#[test]
fn field_errors_name_their_path() {
    let cases = [
        (
            with("duration = 80.0", "duration = -1.0"),
            "simulation.duration",
        ),
        (
            with("control_rate = 100.0", "control_rate = 0.0"),
            "simulation.control_rate",
        ),
        (with("r2 = 1.5", "r2 = 0.8"), "avoidance.params.r2"),
        (
            with("omega_o = 40.0", "omega_o = 400.0"),
            "controller.observer.omega_o",
        ),
        (
            with("position = [4.0, 4.0]", "position = [4.0, nan]"),
            "agents[3].position",
        ),
        (
            with(
                "name = \"USV4\"",
                "name = \"USV4\"\nparams = { m_u = -25.8 }",
            ),
            "agents[4].params.m_u",
        ),
        (
            with("leader = [0, 0, 0, 0, 1]", "leader = [0, 0, 0, 0, 0]"),
            "graph.leader",
        ),
        (
            with(
                "gravity_feedforward = true",
                "gravity_feedforward = true\nh_min = 2.0",
            ),
            "altitude.adaptive.h_min",
        ),
    ];
    for (text, path) in cases {
        assert_eq!(
            errors(&text),
            vec![path.to_string()],
            "expected an error at {path}"
        );
    }
}

#[test]
fn every_error_is_reported_not_just_the_first() {
    let text = with("duration = 80.0", "duration = -1.0").replacen("r2 = 1.5", "r2 = 0.8", 1);
    assert_eq!(
        errors(&text),
        vec![
            "simulation.duration".to_string(),
            "avoidance.params.r2".to_string()
        ]
    );
}

#[test]
fn an_unreachable_agent_is_named() {
    // Cut USV3 (agent 3) off: its only link is to USV1 (agent 1).
    let text = with(
        "  [0, 1, 1, 0, 1],\n  [1, 0, 1, 1, 0],",
        "  [0, 1, 1, 0, 1],\n  [1, 0, 1, 0, 0],",
    )
    .replacen("  [0, 1, 0, 0, 0],", "  [0, 0, 0, 0, 0],", 1);
    let err = Scenario::parse(&text).unwrap_err().to_string();
    assert!(
        err.contains("graph.adjacency") && err.contains("3 (USV3)"),
        "{err}"
    );
}

#[test]
fn unknown_fields_and_wrong_types_are_parse_errors_with_a_line() {
    let err = Scenario::parse(&with("substeps = 1", "substeps = 1\nsubstep = 3")).unwrap_err();
    let msg = err.to_string();
    assert!(
        matches!(err, ScenarioError::Parse(_)) && msg.contains("substep") && msg.contains("line"),
        "{msg}"
    );
    let msg = Scenario::parse(&with("duration = 80.0", "duration = \"long\""))
        .unwrap_err()
        .to_string();
    assert!(msg.contains("duration") || msg.contains("line"), "{msg}");
}
