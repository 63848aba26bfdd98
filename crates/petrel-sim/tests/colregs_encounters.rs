//! The canonical encounter set: one team vessel on its own route east at 1 m/s meets ships
//! on fixed courses, 10–20 m apart at the start — head-on, crossing from starboard and from
//! port, overtaking and being overtaken, and five situations of three and four ships. With
//! the COLREGs guidance, the improved APF and the safety filter, under limits of 30 N and
//! 10 N·m, no encounter collides and every give-way vessel's first manoeuvre complies; the
//! same set without avoidance collides every time, and without the guidance every give-way
//! action is late. Run once more cooperatively (every ship a team vessel on its own moving
//! offset), the give-way duties are kept on every side. `docs/colregs.md` tabulates the laws.

use petrel_colregs::Duty;
use petrel_sim::record::{Detail, Recording};
use petrel_sim::{Scenario, Simulation, Summary};

/// A ship of the set: name, start (m), heading (degrees CCW from +x), speed (m/s).
#[derive(Debug, Clone, Copy)]
struct Ship(&'static str, [f64; 2], f64, f64);

const HEAD_ON: Ship = Ship("HeadOn", [6.0, 0.3], 180.0, 0.7);
const STARBOARD: Ship = Ship("Starboard", [0.0, -14.0], 90.0, 1.0);
const PORT: Ship = Ship("Port", [0.0, 14.0], -90.0, 1.0);
/// A crossing from port that meets own route 4 m past the starboard ship's.
const PORT_LATER: Ship = Ship("Port", [4.0, 18.0], -90.0, 1.0);
const SLOW: Ship = Ship("Slow", [-4.0, 0.3], 0.0, 0.3);
const FAST: Ship = Ship("Fast", [-24.0, 0.3], 0.0, 1.5);
/// Head-on on a line 1.5 m off the slow ship's, so the two ships pass clear of each other.
const HEAD_ON_WIDE: Ship = Ship("HeadOn", [6.0, 1.2], 180.0, 0.7);
const SLOW_LOW: Ship = Ship("Slow", [-4.0, -0.3], 0.0, 0.3);

/// The set: a name and its ships.
const SET: [(&str, &[Ship]); 10] = [
    ("head-on", &[HEAD_ON]),
    ("crossing from starboard", &[STARBOARD]),
    ("crossing from port", &[PORT]),
    ("overtaking", &[SLOW]),
    ("being overtaken", &[FAST]),
    ("starboard crossing and head-on", &[STARBOARD, HEAD_ON]),
    ("crossings from both sides", &[STARBOARD, PORT_LATER]),
    ("overtaking with a ship head-on", &[SLOW_LOW, HEAD_ON_WIDE]),
    ("four ships", &[STARBOARD, PORT_LATER, HEAD_ON]),
    ("overtaken while giving way", &[FAST, STARBOARD]),
];

/// How the ships take part.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Ships {
    /// Traffic: kinematic, they never react.
    Traffic,
    /// Team vessels, each on its own route (a moving offset), with the same laws as USV1.
    Cooperative,
}

/// The laws of a run: avoidance law, safety filter, guidance.
#[derive(Debug, Clone, Copy)]
struct Laws(&'static str, &'static str, &'static str);

const FULL: Laws = Laws("improved", "cbf", "colregs");
const WITHOUT_GUIDANCE: Laws = Laws("improved", "cbf", "none");
const NOTHING: Laws = Laws("none", "none", "none");

const LIMITS: &str = "limits = { tau_u = 30.0, tau_r = 10.0 }";

fn vessel(name: &str, start: [f64; 2], heading_deg: f64, speed: f64) -> String {
    let (s, c) = heading_deg.to_radians().sin_cos();
    format!(
        "[[agents]]\nkind = \"usv\"\nname = \"{name}\"\nposition = [{x:?}, {y:?}]\n\
         heading_deg = {heading_deg:?}\nsurge = {speed:?}\noffset = [{x:?}, {y:?}]\n\
         offset_velocity = [{vx:?}, {vy:?}]\n{LIMITS}\n",
        x = start[0],
        y = start[1],
        vx = speed * c,
        vy = speed * s,
    )
}

/// The scenario text: USV1 from (−14, 0) east at 1 m/s, a still leader, no links.
fn scenario(ships: &[Ship], as_: Ships, Laws(law, filter, guidance): Laws) -> String {
    let team = if as_ == Ships::Cooperative {
        ships.len() + 1
    } else {
        1
    };
    let mut text = format!(
        "[simulation]\nduration = 40.0\n\
         [leader]\nkind = \"line\"\nstart = [0.0, 0.0]\nvelocity = [0.0, 0.0]\n\
         [graph]\nleader = [{}]\nlinks = []\n\
         [avoidance]\nlaw = \"{law}\"\n[disturbance]\nkind = \"none\"\n\
         [safety]\nfilter = \"{filter}\"\nparams = {{ max_speed = 2.0 }}\n\
         [guidance]\nlaw = \"{guidance}\"\n",
        vec!["1.0"; team].join(", ")
    );
    text += &vessel("USV1", [-14.0, 0.0], 0.0, 1.0);
    for &Ship(name, start, heading, speed) in ships {
        let entry = match as_ {
            Ships::Cooperative => vessel(name, start, heading, speed),
            Ships::Traffic => format!(
                "[[traffic]]\nname = \"{name}\"\nposition = [{:?}, {:?}]\n\
                 heading_deg = {heading:?}\nspeed = {speed:?}\n",
                start[0], start[1]
            ),
        };
        text.push_str(&entry);
    }
    text
}

fn run(ships: &[Ship], as_: Ships, laws: Laws) -> (Recording, Summary) {
    let scenario = Scenario::parse(&scenario(ships, as_, laws)).unwrap();
    let rec = Simulation::new(&scenario).record(Detail::Full).unwrap();
    let summary = Summary::of(&rec, "encounter", laws.0, 40.0);
    (rec, summary)
}

/// Collisions of a team vessel (with a ship or another team vessel): the ships of one set
/// never meet each other.
fn team_collisions(summary: &Summary, team: &[&str]) -> usize {
    summary
        .collisions
        .iter()
        .filter(|c| c.pair.iter().any(|v| team.contains(&v.as_str())))
        .count()
}

/// The give-way encounters whose verdict fails, as "own → other: reasons".
fn give_way_failures(rec: &Recording) -> Vec<String> {
    rec.assessments()
        .iter()
        .filter(|(_, _, a)| a.duty() == Some(Duty::GiveWay) && !a.verdict.compliant)
        .map(|(own, other, a)| {
            format!(
                "{} → {}: {}",
                rec.name(*own),
                rec.name(*other),
                a.verdict.reasons.join("; ")
            )
        })
        .collect()
}

#[test]
fn against_traffic_no_encounter_collides_and_every_give_way_manoeuvre_complies() {
    for (name, ships) in SET {
        let (rec, summary) = run(ships, Ships::Traffic, FULL);
        let give_way = rec
            .assessments()
            .iter()
            .filter(|(_, _, a)| a.duty() == Some(Duty::GiveWay))
            .count();
        eprintln!(
            "{name}: closest {:.3} m ({:?}), {give_way} give-way encounters",
            summary.min_distance_m.unwrap(),
            summary.min_distance_pair
        );
        assert_eq!(team_collisions(&summary, &["USV1"]), 0, "{name}");
        assert!(summary.min_hull_clearance_m.unwrap() > 0.0, "{name}");
        // Every set but the two where USV1 only stands on has a give-way duty to judge.
        let stands_on_only = ["crossing from port", "being overtaken"].contains(&name);
        assert_eq!(give_way == 0, stands_on_only, "{name}");
        assert_eq!(give_way_failures(&rec), Vec::<String>::new(), "{name}");
    }
}

/// The twins: the same generator collides without avoidance, and with the avoidance law and
/// the filter alone (no guidance) it keeps clear but gives way late.
#[test]
fn without_avoidance_every_encounter_collides_and_without_guidance_give_way_is_late() {
    for (name, ships) in SET {
        let (_, summary) = run(ships, Ships::Traffic, NOTHING);
        assert!(team_collisions(&summary, &["USV1"]) > 0, "{name}");
    }
    for (name, ships) in &SET[..2] {
        let (rec, summary) = run(ships, Ships::Traffic, WITHOUT_GUIDANCE);
        assert_eq!(team_collisions(&summary, &["USV1"]), 0, "{name}");
        let failures = give_way_failures(&rec);
        assert!(
            !failures.is_empty() && failures.iter().all(|f| f.contains("action late")),
            "{name}: {failures:?}"
        );
    }
}

#[test]
fn cooperatively_no_encounter_collides_and_every_give_way_duty_is_kept() {
    for (name, ships) in SET {
        let (rec, summary) = run(ships, Ships::Cooperative, FULL);
        let team: Vec<&str> = std::iter::once("USV1")
            .chain(ships.iter().map(|s| s.0))
            .collect();
        eprintln!(
            "{name} (cooperative): closest {:.3} m ({:?})",
            summary.min_distance_m.unwrap(),
            summary.min_distance_pair
        );
        assert_eq!(team_collisions(&summary, &team), 0, "{name}");
        assert_eq!(give_way_failures(&rec), Vec::<String>::new(), "{name}");
    }
}

/// The table of `docs/colregs.md`: every law on the set against traffic. Run with
/// `cargo test -p petrel-sim --test colregs_encounters -- --ignored --nocapture`.
#[test]
#[ignore = "prints the documentation's table"]
fn table() {
    println!(
        "| encounter | guidance | APF | filter | closest to USV1 (m) | USV1 collided | give-way compliant | stand-on compliant |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for (name, ships) in SET {
        for laws in [
            FULL,
            WITHOUT_GUIDANCE,
            Laws("classic", "none", "none"),
            Laws("improved", "none", "none"),
            NOTHING,
        ] {
            let (rec, summary) = run(ships, Ships::Traffic, laws);
            let count = |duty: Duty| {
                let of: Vec<bool> = rec
                    .assessments()
                    .iter()
                    .filter(|(_, _, a)| a.duty() == Some(duty))
                    .map(|(_, _, a)| a.verdict.compliant)
                    .collect();
                if of.is_empty() {
                    "–".to_string()
                } else {
                    format!("{}/{}", of.iter().filter(|&&c| c).count(), of.len())
                }
            };
            let closest = rec
                .assessments()
                .iter()
                .map(|(_, _, a)| a.cpa)
                .fold(f64::INFINITY, f64::min);
            println!(
                "| {name} | {} | {} | {} | {closest:.3} | {} | {} | {} |",
                laws.2,
                laws.0,
                laws.1,
                if team_collisions(&summary, &["USV1"]) > 0 {
                    "yes"
                } else {
                    "no"
                },
                count(Duty::GiveWay),
                count(Duty::StandOn),
            );
        }
    }
}

#[test]
fn a_bad_guidance_field_is_named() {
    let text = scenario(&[STARBOARD], Ships::Traffic, FULL)
        + "[guidance.params]\nsafe_cpa = -1.0\nstand_on_tcpa_s = 30.0\n";
    let Err(petrel_sim::ScenarioError::Invalid(errors)) = Scenario::parse(&text) else {
        panic!("accepted");
    };
    let paths: Vec<&str> = errors.iter().map(|e| e.path.as_str()).collect();
    assert_eq!(paths, ["guidance.params.safe_cpa"], "{errors:?}");
    let text = scenario(
        &[STARBOARD],
        Ships::Traffic,
        Laws("improved", "cbf", "colregz"),
    );
    let Err(error) = Scenario::parse(&text) else {
        panic!("accepted");
    };
    assert!(error.to_string().contains("colregz"), "{error}");
}
