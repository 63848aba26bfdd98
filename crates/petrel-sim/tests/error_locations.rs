//! Every parse error names its exact place: the path down to the array element, with the
//! line and column of the offending value — inside `[[agents]]` and `[leader]`, whose tagged
//! tables serde reads as a whole, too.

use petrel_sim::{Scenario, ScenarioError};

/// The paper's scenario with the `nth` (1-based) occurrence of `from` replaced by `to`.
fn edited(from: &str, to: &str, nth: usize) -> String {
    let text = Scenario::PAPER_TOML;
    let at = text
        .match_indices(from)
        .nth(nth - 1)
        .unwrap_or_else(|| panic!("{from:?} occurs fewer than {nth} times"))
        .0;
    format!("{}{to}{}", &text[..at], &text[at + from.len()..])
}

fn first_error(text: &str) -> (String, usize, usize, String) {
    let list = match Scenario::parse(text).unwrap_err() {
        ScenarioError::Parse(e) => vec![e],
        ScenarioError::Invalid(list) => list,
        other @ ScenarioError::Io { .. } => panic!("unexpected error {other}"),
    };
    let e = &list[0];
    (
        e.path.clone(),
        e.line.unwrap(),
        e.column.unwrap(),
        e.message.clone(),
    )
}

/// (what, from, to, occurrence, path, line, column).
#[rustfmt::skip]
const CASES: [(&str, &str, &str, usize, &str, usize, usize); 15] = [
    ("a string in USV3's position", "position = [4.0, 4.0]", "position = [4.0, \"q\"]", 1, "agents[3].position[1]", 77, 18),
    ("a boolean in USV4's offset", "offset = [0.0, 1.5]", "offset = [0.0, true]", 1, "agents[4].offset[1]", 84, 16),
    ("a USV position of length 3", "position = [8.0, 4.0]", "position = [8.0, 4.0, 1.0]", 1, "agents[4].position", 83, 12),
    ("a number as USV2's name", "name = \"USV2\"", "name = 7", 1, "agents[2].name", 70, 8),
    ("an integer in the UAV's position", "position = [6.0, 2.0, 10.0]", "position = [6.0, 2.0, \"up\"]", 1, "agents[0].position[2]", 59, 23),
    ("an unknown agent kind", "kind = \"usv\"", "kind = \"usb\"", 2, "agents[2].kind", 69, 8),
    ("a misspelt field in USV1", "name = \"USV1\"", "name = \"USV1\"\nheading = 5.0", 1, "agents[1].heading", 65, 1),
    ("a missing position in USV2", "position = [4.0, 0.0]\n", "", 1, "agents[2]", 68, 1),
    ("a nested parameter table of USV1", "name = \"USV1\"", "name = \"USV1\"\nparams = { m_u = \"heavy\" }", 1, "agents[1].params.m_u", 65, 18),
    ("a string in a line leader's velocity", "velocity = [0.5, 0.0]", "velocity = [0.5, \"fast\"]", 1, "leader.velocity[1]", 15, 18),
    ("a sinusoid leader without its amplitude", "kind = \"line\"", "kind = \"sinusoid\"\nomega = 0.1", 1, "leader", 12, 2),
    ("a waypoint leader with a bad point", "kind = \"line\"\nstart = [6.0, 2.0]    # m\nvelocity = [0.5, 0.0] # m/s", "kind = \"waypoints\"\npoints = [[0.0, 0.0], [1.0, \"x\"]]\nspeed = 0.5", 1, "leader.points[1][1]", 14, 29),
    ("an unknown leader kind", "kind = \"line\"", "kind = \"spiral\"", 1, "leader.kind", 13, 8),
    ("a string in the adjacency", "  [0, 1, 0, 0, 0],", "  [0, \"1\", 0, 0, 0],", 1, "graph.adjacency[3][1]", 22, 7),
    ("a string in the observer table", "omega_o = 40.0", "omega_o = \"fast\"", 1, "controller.observer.omega_o", 29, 38),
];

#[test]
fn errors_name_their_exact_path_line_and_column() {
    let cases = CASES;
    let mut failures = Vec::new();
    for (what, from, to, nth, path, line, column) in cases {
        let (p, l, c, m) = first_error(&edited(from, to, nth));
        if (p.as_str(), l, c) != (path, line, column) {
            failures.push(format!("{what}: got {p} (line {l}, column {c}): {m}; expected {path} (line {line}, column {column})"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn graph_links_name_the_link() {
    let text = edited(
        "adjacency = [\n  [0, 1, 1, 0, 1],\n  [1, 0, 1, 1, 0],\n  [1, 1, 0, 0, 0],\n  [0, 1, 0, 0, 0],\n  [1, 0, 0, 0, 0],\n]",
        "links = [[0, 1, 1.0], [0, 2, 1.0], [0, \"four\", 1.0], [1, 2, 1.0], [1, 3, 1.0]]",
        1,
    );
    let (p, l, c, _) = first_error(&text);
    assert_eq!((p.as_str(), l, c), ("graph.links[2][1]", 18, 40));
}

#[test]
fn a_misspelt_name_suggests_the_field_it_begins() {
    let text = edited("name = \"USV1\"", "name = \"USV1\"\nheading = 5.0", 1);
    let (_, _, _, message) = first_error(&text);
    assert!(message.contains("did you mean `heading_deg`?"), "{message}");
}
