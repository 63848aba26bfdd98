//! A suite of invalid scenarios: each is refused, without a panic, with an error that names
//! the right field and where it is in the file.

use petrel_sim::{Scenario, ScenarioError};

fn paper() -> String {
    std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/paper.toml"
    ))
    .unwrap()
}

/// The paper's scenario with `edits` applied, and the line the first one wrote: where its
/// replacement first differs from what it replaced (an appended line when it only adds).
struct Edited {
    text: String,
    line: usize,
}

impl Edited {
    /// The error belongs on `line` instead (a relation between fields, a table, a graph).
    fn at(self, line: usize) -> Self {
        Self { line, ..self }
    }
}

fn with(edits: &[(&str, &str)]) -> Edited {
    let mut text = paper();
    let mut line = 0;
    for (k, (from, to)) in edits.iter().enumerate() {
        let at = text
            .find(from)
            .unwrap_or_else(|| panic!("fixture lacks {from:?}"));
        text = text.replacen(from, to, 1);
        if k == 0 {
            // Where the replacement first differs, in the edited text; past a newline it adds.
            let common = from
                .bytes()
                .zip(to.bytes())
                .take_while(|(a, b)| a == b)
                .count();
            let mut pos = at + common;
            if to.as_bytes().get(common) == Some(&b'\n') {
                pos += 1;
            }
            line = text[..pos].matches('\n').count() + 1;
        }
    }
    Edited { text, line }
}

const USV4: &str = "name = \"USV4\"";
const UAV: &str = "name = \"UAV\"";

#[test]
#[allow(clippy::too_many_lines)] // one line per bad input
fn every_bad_input_names_its_field() {
    let usv4 = |extra: &str| format!("{USV4}\n{extra}");
    let uav = |extra: &str| format!("{UAV}\n{extra}");
    let cases: Vec<(Edited, &str, &str)> = vec![
        // (scenario text, expected path, a word the message must contain)
        (
            with(&[("duration = 80.0", "duration = nan")]),
            "simulation.duration",
            "finite",
        ),
        (
            with(&[("duration = 80.0", "duration = -5.0")]),
            "simulation.duration",
            "positive",
        ),
        (
            with(&[("control_rate = 100.0", "control_rate = 0.0")]),
            "simulation.control_rate",
            "positive",
        ),
        (
            with(&[("substeps = 1 ", "substeps = 0 ")]),
            "simulation.substeps",
            "between",
        ),
        (
            with(&[("substeps = 1 ", "substep = 1 ")]),
            "simulation.substep",
            "did you mean `substeps`",
        ),
        (
            with(&[("uav_model = \"reduced\"", "uav_model = \"fully\"")]),
            "simulation.uav_model",
            "unknown variant",
        ),
        (
            with(&[("velocity = [0.5, 0.0]", "velocity = [0.5, inf]")]),
            "leader.velocity",
            "finite",
        ),
        (
            with(&[("kind = \"line\"", "kind = \"lines\"")]),
            "leader.kind",
            "did you mean `line`",
        ),
        (
            with(&[("leader = [0, 0, 0, 0, 1]", "leader = [0, 0, 0, 0, 0]")]),
            "graph.leader",
            "no agent hears",
        ),
        (
            with(&[("leader = [0, 0, 0, 0, 1]", "leader = [0, 0, 0, 1]")]),
            "graph.leader",
            "one entry per agent",
        ),
        (
            with(&[("leader = [0, 0, 0, 0, 1]", "leader = [0, 0, 0, 0, -1]")]),
            "graph.leader[4]",
            "non-negative",
        ),
        (
            with(&[
                ("  [0, 1, 1, 0, 1],", "  [0, 1, 1, 0, -1],"),
                ("  [1, 0, 0, 0, 0],", "  [-1, 0, 0, 0, 0],"),
            ]),
            "graph.adjacency[0][4]",
            "non-negative",
        ),
        (
            with(&[("  [0, 1, 1, 0, 1],", "  [0, 1, 1, 0, 2],")]),
            "graph.adjacency[0][4]",
            "symmetric",
        ),
        (
            with(&[("  [0, 1, 1, 0, 1],", "  [1, 1, 1, 0, 1],")]),
            "graph.adjacency[0][0]",
            "self-loop",
        ),
        (
            with(&[("  [0, 1, 1, 0, 1],", "  [0, 1, 1, 0],")]),
            "graph.adjacency[0]",
            "square",
        ),
        (
            with(&[
                ("  [1, 0, 1, 1, 0],", "  [1, 0, 1, 0, 0],"),
                ("  [0, 1, 0, 0, 0],", "  [0, 0, 0, 0, 0],"),
            ])
            .at(18),
            "graph.adjacency",
            "3 (USV3)",
        ),
        (
            with(&[("gain = 2.0 ", "gain = -2.0 ")]),
            "controller.gain",
            "positive",
        ),
        (
            with(&[("omega_o = 40.0", "omega_o = 250.0")]),
            "controller.observer.omega_o",
            "unstable",
        ),
        (
            with(&[("r1 = 0.5 ", "r1 = -0.5 ")]),
            "avoidance.params.r1",
            "positive",
        ),
        (
            with(&[("r2 = 1.5 ", "r2 = 0.9 ")]),
            "avoidance.params.r2",
            "2*r1 < r2 < r3",
        ),
        (
            with(&[("r3 = 2.0 ", "r3 = 1.4 ")]).at(35),
            "avoidance.params.r2",
            "2*r1 < r2 < r3",
        ),
        (
            with(&[("emergency_gain = 0.3 ", "emergency_gain = -0.3 ")]),
            "avoidance.params.emergency_gain",
            "non-negative",
        ),
        (
            with(&[(
                "starboard_bias_deg = 45.0",
                "starboard_bias_deg = 45.0\ngive_way_turn = \"port\"",
            )]),
            "avoidance.params.give_way_turn",
            "rotated",
        ),
        (
            with(&[("filter = \"none\"", "filter = \"cbff\"")]),
            "safety.filter",
            "did you mean `cbf`",
        ),
        (
            with(&[(
                "filter = \"none\"       # none | cbf\n",
                "filter = \"none\"       # none | cbf\n[safety.params]\ngamma = -2.0\n",
            )])
            .at(89),
            "safety.params.gamma",
            "positive",
        ),
        (
            with(&[(
                "filter = \"none\"       # none | cbf\n",
                "filter = \"none\"       # none | cbf\n[safety.params]\nrange = 1.0\n",
            )])
            .at(89),
            "safety.params.range",
            "must exceed",
        ),
        (
            with(&[("law = \"improved\"", "law = \"imporved\"")]),
            "avoidance.law",
            "did you mean `improved`",
        ),
        (
            with(&[(
                "gravity_feedforward = true",
                "gravity_feedforward = true\nh_min = 2.0",
            )]),
            "altitude.adaptive.h_min",
            "h_min",
        ),
        (
            with(&[(
                "gravity_feedforward = true",
                "gravity_feedforward = true\nsigma = 0.0",
            )]),
            "altitude.adaptive.sigma",
            "positive",
        ),
        (
            with(&[("altitude = 10.0 }", "altitude = nan }")]),
            "altitude.reference",
            "finite",
        ),
        (
            with(&[(
                USV4,
                &usv4("offset_schedule = [[10.0, 0.0, 0.0], [5.0, 1.0, 1.0]]"),
            )]),
            "agents[4].offset_schedule[1]",
            "must increase",
        ),
        (
            with(&[(
                USV4,
                &usv4("offset_velocity = [0.1, 0.0]\noffset_schedule = [[10.0, 0.0, 0.0]]"),
            )])
            .at(84),
            "agents[4].offset_schedule",
            "not both",
        ),
        (
            with(&[(USV4, &usv4("hull = { beam = 2.0 }"))]),
            "agents[4].hull.beam",
            "must not exceed",
        ),
        (
            with(&[(USV4, &usv4("hull = { length = -1.0 }"))]),
            "agents[4].hull.length",
            "positive",
        ),
        (
            with(&[(
                "filter = \"none\"       # none | cbf\n",
                "filter = \"none\"       # none | cbf\ncollision_criterion = \"hulls\"\n",
            )]),
            "safety.collision_criterion",
            "did you mean `hull`",
        ),
        (
            with(&[(
                "filter = \"none\"       # none | cbf\n",
                "filter = \"none\"       # none | cbf\ncollision_criterion = \"hull\"\n\
                 [safety.params]\nrange = 2.0\n",
            )])
            .at(90),
            "safety.params.range",
            "hull reach",
        ),
        (
            with(&[(USV4, &usv4("params = { m_u = -25.8 }"))]),
            "agents[4].params.m_u",
            "positive",
        ),
        (
            with(&[(USV4, &usv4("params = { l = 0.0 }"))]),
            "agents[4].params.l",
            "invertible",
        ),
        (
            with(&[(USV4, &usv4("params = { d_v1 = -36.47 }"))]),
            "agents[4].params.d_v1",
            "non-negative",
        ),
        (
            with(&[(UAV, &uav("params = { m = 0.0 }"))]),
            "agents[0].params.m",
            "positive",
        ),
        (
            with(&[(UAV, &uav("params = { j_x = nan }"))]),
            "agents[0].params.j_x",
            "finite",
        ),
        (
            with(&[("position = [4.0, 4.0]", "position = [4.0, nan]")]),
            "agents[3].position",
            "finite",
        ),
        (
            with(&[(USV4, &usv4("gain = 0.0"))]),
            "agents[4].gain",
            "positive",
        ),
        (
            with(&[(USV4, &usv4("limits = { tau_u = -1.0 }"))]),
            "agents[4].limits.tau_u",
            "positive",
        ),
        (
            with(&[(USV4, &usv4("limits = { thrust = 10.0 }"))]),
            "agents[4].limits.thrust",
            "UAVs only",
        ),
        (
            with(&[(UAV, &uav("limits = { tilt_deg = 95.0 }"))]),
            "agents[0].limits.tilt_deg",
            "below 90",
        ),
        (
            with(&[("name = \"USV3\"", "name = \"USV2\"")]),
            "agents[3].name",
            "duplicate",
        ),
        (
            with(&[(USV4, &usv4("colour = \"red\""))]),
            "agents[4].colour",
            "unknown field",
        ),
        (
            with(&[
                (
                    "kind = \"paper\"",
                    "kind = \"gust\"\nusv_force_rms = -1.0\nuav_accel_rms = 0.1",
                ),
                ("usv_reading = \"earth_force\"", ""),
            ])
            .at(51),
            "disturbance.usv_force_rms",
            "non-negative",
        ),
        (
            with(&[(
                "usv_reading = \"earth_force\"",
                "usv_reading = \"earth_force\"\nstrength = 2.0",
            )]),
            "disturbance.strength",
            "unknown field",
        ),
        (
            with(&[("[simulation]", "[simulation\n")]).at(6),
            "simulation",
            "unclosed table",
        ),
    ];
    assert_eq!(cases.len(), 51);
    let mut failures = Vec::new();
    let mut seen = std::collections::BTreeSet::new();
    for (edited, path, word) in &cases {
        let result = std::panic::catch_unwind(|| Scenario::parse(&edited.text));
        let err = result
            .unwrap_or_else(|_| panic!("parsing panicked for {path}"))
            .expect_err(path);
        let list = match err {
            ScenarioError::Invalid(list) => list,
            ScenarioError::Parse(e) => vec![e],
            ScenarioError::Io { .. } => unreachable!(),
        };
        // The error about this case's field, with its own line and its own message.
        let Some(own) = list.iter().find(|e| e.path == *path) else {
            let paths: Vec<&str> = list.iter().map(|e| e.path.as_str()).collect();
            failures.push(format!("{path}: not among the reported paths {paths:?}"));
            continue;
        };
        if own.line != Some(edited.line) {
            failures.push(format!(
                "{path}: line {:?}, but line {} was edited",
                own.line, edited.line
            ));
        }
        if !own.message.to_lowercase().contains(&word.to_lowercase()) {
            failures.push(format!("{path}: message lacks {word:?}: {}", own.message));
        }
        // No two cases may test the same error.
        if !seen.insert((own.path.clone(), own.message.clone())) {
            failures.push(format!(
                "{path}: the same error as another case: {}",
                own.message
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
