//! Fuzzing parse → validate → a one-second run: arbitrary text, random mutations of the
//! paper's scenario, and structured scenarios (every section in the schema's shape, values
//! mostly in their domains, with COLREGs guidance, sensing noise, a traffic ship, obstacles,
//! a radio and a switching graph sometimes added). Nothing may panic; a run either completes or stops with its error.
//! The number of cases is `PETREL_FUZZ_CASES` (default 300 each, for CI); set it to 100000
//! for a long local campaign.

use petrel_sim::record::Detail;
use petrel_sim::{Scenario, Simulation};
use proptest::prelude::*;
use proptest::test_runner::Config;
use std::fmt::Write as _;

fn cases() -> u32 {
    std::env::var("PETREL_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(300)
}

fn paper() -> String {
    std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/paper.toml"
    ))
    .unwrap()
}

/// Parse, validate, and when valid run one second.
fn exercise(text: &str) {
    if let Ok(s) = Scenario::parse(text) {
        let seconds = s.duration().min(100.0 * s.dt());
        let s = s
            .with_duration(seconds)
            .expect("a shorter run of a valid scenario is valid");
        let _ = Simulation::new(&s).record(Detail::Metrics);
    }
}

/// Values that stress a field: out of domain, non-finite, wrong type, huge.
fn value() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        Just("0".to_string()),
        Just("-1.0".to_string()),
        Just("1e308".to_string()),
        Just("1e-308".to_string()),
        Just("\"text\"".to_string()),
        Just("true".to_string()),
        Just("[]".to_string()),
        Just("[1.0, 2.0, 3.0]".to_string()),
        Just("{}".to_string()),
        (-1e6..1e6f64).prop_map(|x| format!("{x:?}")),
        (-3.0..3.0f64).prop_map(|x| format!("{x:?}")),
        (0u64..10_000).prop_map(|x| x.to_string()),
    ]
}

proptest! {
    #![proptest_config(Config { cases: cases(), failure_persistence: None, ..Config::default() })]

    #[test]
    fn arbitrary_text_never_panics(text in "\\PC{0,300}") {
        exercise(&text);
    }

    /// Replace the values of up to three assignments of the paper's file, and maybe drop or
    /// duplicate a line.
    #[test]
    fn mutated_scenarios_never_panic(
        picks in proptest::collection::vec((any::<prop::sample::Index>(), value()), 1..4),
        drop in proptest::option::of(any::<prop::sample::Index>()),
        dup in proptest::option::of(any::<prop::sample::Index>()),
    ) {
        let text = paper();
        let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
        let assignments: Vec<usize> = (0..lines.len()).filter(|&i| lines[i].contains(" = ") && !lines[i].trim_start().starts_with('#')).collect();
        for (at, v) in &picks {
            let i = assignments[at.index(assignments.len())];
            let key = lines[i].split(" = ").next().unwrap_or_default().to_string();
            lines[i] = format!("{key} = {v}");
        }
        if let Some(d) = drop {
            let i = d.index(lines.len());
            lines.remove(i);
        }
        if let Some(d) = dup {
            let i = d.index(lines.len());
            let copy = lines[i].clone();
            lines.insert(i, copy);
        }
        exercise(&lines.join("\n"));
    }
}

/// A number drawn from its domain, one time in 41 one of [`value`]'s stressors instead.
fn number(lo: f64, hi: f64) -> impl Strategy<Value = String> {
    prop_oneof![
        40 => (lo..hi).prop_map(|x| format!("{x:?}")),
        1 => value(),
    ]
}

/// One agent's `[[agents]]` table: a UAV or a USV, with or without limits.
fn agent() -> impl Strategy<Value = String> {
    let usv = (
        (number(-20.0, 20.0), number(-20.0, 20.0)),
        number(-180.0, 180.0),
        (number(-8.0, 8.0), number(-8.0, 8.0)),
        proptest::option::of((number(1.0, 60.0), number(0.5, 20.0))),
    )
        .prop_map(|((x, y), h, (ox, oy), limits)| {
            let limits = limits.map_or(String::new(), |(u, r)| {
                format!("limits = {{ tau_u = {u}, tau_r = {r} }}\n")
            });
            format!(
                "kind = \"usv\"\nposition = [{x}, {y}]\nheading_deg = {h}\noffset = [{ox}, {oy}]\n{limits}"
            )
        });
    let uav = (
        (number(-20.0, 20.0), number(-20.0, 20.0), number(0.0, 15.0)),
        (number(-8.0, 8.0), number(-8.0, 8.0)),
        proptest::option::of((number(10.0, 60.0), number(5.0, 60.0))),
    )
        .prop_map(|((x, y, z), (ox, oy), limits)| {
            let limits = limits.map_or(String::new(), |(t, tilt)| {
                format!("limits = {{ thrust = {t}, tilt_deg = {tilt} }}\n")
            });
            format!("kind = \"uav\"\nposition = [{x}, {y}, {z}]\noffset = [{ox}, {oy}]\n{limits}")
        });
    prop_oneof![3 => usv, 1 => uav]
}

/// The world beyond the team, each part maybe absent: COLREGs guidance, noise on the agents'
/// measurements and on the detection of traffic, a traffic ship, and obstacles (random
/// polygons are often not convex, and agents may start inside one: validation's errors).
fn world() -> impl Strategy<Value = String> {
    let circle =
        ((number(-30.0, 30.0), number(-30.0, 30.0)), number(0.2, 5.0)).prop_map(|((x, y), r)| {
            format!("[[obstacles]]\nkind = \"circle\"\ncenter = [{x}, {y}]\nradius = {r}\n")
        });
    // Regular polygons, convex by construction; one time in 41 vertices of stressors.
    let regular = (
        (-40.0..40.0f64, -40.0..40.0f64),
        0.5..4.0f64,
        3usize..7,
        0.0..1.0f64,
    )
        .prop_map(|((cx, cy), r, sides, turn)| {
            (0..sides)
                .map(|k| {
                    let a = (k as f64 + turn) * std::f64::consts::TAU / sides as f64;
                    format!("[{:?}, {:?}]", cx + r * a.cos(), cy + r * a.sin())
                })
                .collect::<Vec<_>>()
        });
    let stressed = proptest::collection::vec((value(), value()), 0..5).prop_map(|v| {
        v.iter()
            .map(|(x, y)| format!("[{x}, {y}]"))
            .collect::<Vec<_>>()
    });
    let polygon = prop_oneof![40 => regular, 1 => stressed].prop_map(|vertices| {
        format!(
            "[[obstacles]]\nkind = \"polygon\"\nvertices = [{}]\n",
            vertices.join(", ")
        )
    });
    (
        proptest::option::of((number(5.0, 30.0), number(2.0, 5.0))),
        proptest::option::of((
            (number(0.0, 0.2), number(0.0, 0.2), number(0.0, 5.0)),
            proptest::option::of((number(1.0, 40.0), number(0.2, 10.0), number(0.0, 1.0))),
        )),
        proptest::option::of((
            (number(-20.0, 20.0), number(-20.0, 20.0)),
            number(-180.0, 180.0),
            number(0.0, 2.0),
        )),
        proptest::collection::vec(prop_oneof![circle, polygon], 0..3),
        proptest::option::of(radio()),
    )
        .prop_map(|(guidance, sensing, ship, obstacles, radio)| {
            let mut text = radio.unwrap_or_default();
            if let Some((range, safe)) = guidance {
                let _ = write!(
                    text,
                    "[guidance]\nlaw = \"colregs\"\n[guidance.params]\nrange = {range}\nsafe_cpa = {safe}\n"
                );
            }
            if let Some(((p, v, h), detection)) = sensing {
                let _ = write!(
                    text,
                    "[sensing]\nposition_sigma_m = {p}\nvelocity_sigma_m_s = {v}\nheading_sigma_deg = {h}\nseed = 3\n"
                );
                if let Some((range, rate, sigma)) = detection {
                    let _ = write!(
                        text,
                        "[sensing.traffic]\nrange_m = {range}\nrate_hz = {rate}\nposition_sigma_m = {sigma}\n"
                    );
                }
            }
            if let Some(((x, y), heading, speed)) = ship {
                let _ = write!(
                    text,
                    "[[traffic]]\nname = \"Ship\"\nposition = [{x}, {y}]\nheading_deg = {heading}\nspeed = {speed}\n"
                );
            }
            text + &obstacles.concat()
        })
}

/// A `[communication]` section: rate, latency, jitter, loss in bursts or not, range, and the
/// two switches.
fn radio() -> impl Strategy<Value = String> {
    (
        (number(0.0, 50.0), number(0.0, 0.3), number(0.0, 0.1)),
        (number(0.0, 0.6), prop_oneof![Just(0.0), 1.0..8.0f64]),
        proptest::option::of(number(2.0, 40.0)),
        (any::<bool>(), any::<bool>()),
    )
        .prop_map(|((rate, latency, jitter), (loss, burst), range, (extrapolate, own))| {
            let range = range.map_or(String::new(), |r| format!("range_m = {r}\n"));
            format!(
                "[communication]\nrate_hz = {rate}\nlatency_s = {latency}\njitter_s = {jitter}\n\
                 loss = {loss}\nburst = {burst:?}\n{range}extrapolate = {extrapolate}\n\
                 self_delay = {own}\nseed = 2\n"
            )
        })
}

/// A whole scenario in the schema's shape: every section present with its real keys, values
/// mostly in their domains, so that validation and the run, not the TOML parser, are fuzzed.
fn structured() -> impl Strategy<Value = String> {
    (
        proptest::collection::vec(agent(), 1..7),
        proptest::collection::vec((0usize..7, 0usize..7, number(0.1, 3.0)), 0..8),
        proptest::collection::vec(prop_oneof![9 => Just("1.0"), 1 => Just("0.0")], 7),
        (number(0.2, 5.0), (number(-1.0, 1.0), number(-1.0, 1.0))),
        (
            prop_oneof![Just("improved"), Just("classic"), Just("none")],
            number(0.1, 0.6),
        ),
        prop_oneof![
            Just("kind = \"none\"".to_string()),
            Just("kind = \"paper\"".to_string()),
            (number(0.0, 3.0), number(0.0, 1.0)).prop_map(|(u, a)| format!(
                "kind = \"gust\"\nusv_force_rms = {u}\nuav_accel_rms = {a}"
            )),
        ],
        (
            prop_oneof![Just("none"), Just("cbf")],
            number(0.5, 5.0),
            number(0.3, 1.5),
            number(0.0, 4.0),
        ),
        (
            world(),
            proptest::option::of((
                proptest::collection::vec((0usize..7, 0usize..7, number(0.1, 3.0)), 0..8),
                prop_oneof![number(0.0, 2.0).prop_map(Some), Just(None)],
            )),
        ),
    )
        .prop_map(
            |(
                agents,
                links,
                pins,
                (duration, (vx, vy)),
                (law, r1),
                disturbance,
                safety,
                (world, switch),
            )| {
                let n = agents.len();
                // Two distinct agents per link (a self-loop is an error the mutation fuzzer
                // already makes often).
                let links_of = |links: &[(usize, usize, String)]| -> Vec<String> {
                    links
                        .iter()
                        .filter(|_| n > 1)
                        .map(|(i, j, w)| {
                            let (i, j) = (i % n, (i % n + 1 + j % (n - 1)) % n);
                            format!("[{i}, {j}, {w}]")
                        })
                        .collect()
                };
                let links = links_of(&links);
                // Another graph: switched to at a time, or one a Markov chain jumps to.
                let switch = switch.map_or(String::new(), |(links, t)| {
                    let (markov, at) = match t {
                        Some(t) => (String::new(), format!("t_s = {t}\n")),
                        None => (
                            "[graph.markov]\nmean_dwell_s = 0.3\n".to_string(),
                            String::new(),
                        ),
                    };
                    format!(
                        "{markov}[[graph.switch]]\n{at}links = [{}]\n",
                        links_of(&links).join(", ")
                    )
                });
                let (filter, gamma, max_speed, bias) = safety;
                let mut text = format!(
                    "name = \"fuzz\"\n[simulation]\nduration = {duration}\ncontrol_rate = 100.0\n\
                     [leader]\nkind = \"line\"\nstart = [0.0, 0.0]\nvelocity = [{vx}, {vy}]\n\
                     [graph]\nleader = [{}]\nlinks = [{}]\n\
                     [avoidance]\nlaw = \"{law}\"\n[avoidance.params]\nr1 = {r1}\n\
                     [disturbance]\n{disturbance}\n\
                     [safety]\nfilter = \"{filter}\"\n[safety.params]\ngamma = {gamma}\n\
                     max_speed = {max_speed}\nstarboard_bias = {bias}\n",
                    pins[..n].join(", "),
                    links.join(", ")
                );
                for (k, a) in agents.iter().enumerate() {
                    let _ = write!(text, "[[agents]]\nname = \"A{k}\"\n{a}");
                }
                text + &world + &switch
            },
        )
}

proptest! {
    #![proptest_config(Config { cases: cases(), failure_persistence: None, ..Config::default() })]

    /// Structured scenarios: nothing panics, and what validation lets through runs to its end
    /// or stops with its error (one second of it).
    #[test]
    fn structured_scenarios_never_panic(text in structured()) {
        exercise(&text);
    }
}

/// The structured generator reaches validation and the run: a good share of its scenarios
/// are valid (measured: 130 of 300, with guidance, noise, traffic, obstacles, a radio and a
/// switching graph in the mix; 185 without), and every error of the rest names its field. (It found
/// that a number given as an array, `gamma = [1.0]`, was reported at "scenario" rather than
/// at `safety.params.gamma`.)
#[test]
fn structured_scenarios_are_often_valid_and_errors_name_a_field() {
    use proptest::strategy::ValueTree;
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    let strategy = structured();
    let mut valid = 0;
    for _ in 0..300 {
        let text = strategy.new_tree(&mut runner).unwrap().current();
        match Scenario::parse(&text) {
            Ok(_) => valid += 1,
            Err(e) => {
                // Every error found names its field: a path, then where, then what.
                for line in e.to_string().lines() {
                    let path = line.split(" (line").next().unwrap_or_default();
                    assert!(
                        !path.is_empty() && path != "scenario" && line.contains(": "),
                        "an error without its field: {line}\n{text}"
                    );
                }
            }
        }
    }
    eprintln!("{valid} of 300 structured scenarios are valid");
    assert!(
        valid >= 120,
        "only {valid} of 300 structured scenarios are valid"
    );
}
