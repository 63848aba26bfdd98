//! The MCAP export read back with the `mcap` crate: its schemas and encodings, one channel
//! per stream, one scene per frame at the export rate, increasing times that match each
//! message's own `timestamp`, and a decoded scene that is the run's own state at its time.

use petrel_sim::foxglove::McapExport;
use petrel_sim::record::Detail;
use petrel_sim::runner::Run;
use petrel_sim::{Recording, Scenario, Simulation};
use serde_json::Value;
use std::collections::BTreeMap;
use std::io::Cursor;

/// The paper's study, 10 s, recorded and exported at 10 Hz into memory.
fn export(scenario: &Scenario) -> (Recording, Vec<u8>) {
    let mut mcap = McapExport::new(Cursor::new(Vec::new()), scenario, 10.0).unwrap();
    let mut rec = Recording::new(scenario, Detail::Full);
    Simulation::new(scenario)
        .run(Run::new().observer(&mut rec).observer(&mut mcap))
        .unwrap();
    let (summary, bytes) = mcap.into_parts();
    assert_eq!(summary.frames, 100);
    (rec, bytes.into_inner())
}

fn messages(bytes: &[u8]) -> Vec<mcap::Message<'_>> {
    mcap::MessageStream::new(bytes)
        .unwrap()
        .collect::<Result<_, _>>()
        .unwrap()
}

fn stamp_ns(v: &Value) -> u64 {
    v["sec"].as_u64().unwrap() * 1_000_000_000 + v["nsec"].as_u64().unwrap()
}

#[test]
fn channels_schemas_counts_and_times() {
    let scenario = Scenario::paper().with_duration(10.0).unwrap();
    let (_, bytes) = export(&scenario);
    let all = messages(&bytes);
    let mut by_topic: BTreeMap<String, Vec<&mcap::Message<'_>>> = BTreeMap::new();
    for m in &all {
        by_topic.entry(m.channel.topic.clone()).or_default().push(m);
    }
    // /scene, /tf and one per agent.
    assert_eq!(
        by_topic.len(),
        2 + scenario.agents().len(),
        "{:?}",
        by_topic.keys()
    );
    for (topic, list) in &by_topic {
        let channel = &list[0].channel;
        assert_eq!(channel.message_encoding, "json", "{topic}");
        let schema = channel.schema.as_ref().unwrap();
        assert_eq!(schema.encoding, "jsonschema", "{topic}");
        let expected = match topic.as_str() {
            "/scene" => "foxglove.SceneUpdate",
            "/tf" => "foxglove.FrameTransforms",
            _ => "petrel.AgentState",
        };
        assert_eq!(schema.name, expected, "{topic}");
        // The schema is JSON, and names itself.
        let s: Value = serde_json::from_slice(&schema.data).unwrap();
        assert_eq!(s["title"], expected);
        // One message per frame: 10 s at 10 Hz.
        assert_eq!(list.len(), 100, "{topic}");
        let mut last = None;
        for m in list {
            assert!(
                last.is_none_or(|t| m.log_time > t),
                "{topic}: times must increase"
            );
            last = Some(m.log_time);
            assert_eq!(m.publish_time, m.log_time);
            let v: Value = serde_json::from_slice(&m.data).unwrap();
            // Every message carries its own timestamp, equal to its log time.
            let own = match topic.as_str() {
                "/scene" => v["entities"][0]["timestamp"].clone(),
                "/tf" => v["transforms"][0]["timestamp"].clone(),
                _ => v["timestamp"].clone(),
            };
            assert_eq!(stamp_ns(&own), m.log_time, "{topic}");
        }
    }
    assert_eq!(by_topic["/scene"][0].log_time, 0);
    assert_eq!(by_topic["/scene"][99].log_time, 9_900_000_000);
}

/// The scene at 5.0 s against the recording's sample at 5.0 s: each USV's hull box at its
/// hull centre turned by its heading, its heading arrow and rings at its hand point (radii
/// r₁, r₂, r₃), the UAV at its altitude; and the agents' plot channel with its tracking error.
#[test]
fn a_decoded_scene_is_the_runs_own_state() {
    let scenario = Scenario::paper().with_duration(10.0).unwrap();
    let (rec, bytes) = export(&scenario);
    let all = messages(&bytes);
    let at = 5_000_000_000;
    let scene = all
        .iter()
        .find(|m| m.channel.topic == "/scene" && m.log_time == at)
        .unwrap();
    let scene: Value = serde_json::from_slice(&scene.data).unwrap();
    let k = rec
        .times
        .iter()
        .position(|&t| (t - 5.0).abs() < 1e-9)
        .unwrap();
    let entities = scene["entities"].as_array().unwrap();
    let entity = |id: &str| entities.iter().find(|e| e["id"] == id).unwrap();
    // Scene coordinates are kept to the millimetre; the plot channels exactly.
    let close = |a: &Value, b: f64| (a.as_f64().unwrap() - b).abs() <= 5e-4;
    let exact = |a: &Value, b: f64| (a.as_f64().unwrap() - b).abs() < 1e-12;
    let p = scenario.avoidance_params();
    for (i, agent) in scenario.agents().iter().enumerate() {
        let s = rec.agent(k, i);
        if agent.is_uav() {
            let sphere =
                &entity(&format!("uav/{}", agent.name()))["spheres"][0]["pose"]["position"];
            assert!(close(&sphere["x"], s.position.x) && close(&sphere["y"], s.position.y));
            assert!(close(&sphere["z"], s.z), "the UAV at its altitude");
            continue;
        }
        let hull = entity(&format!("hull/{}", agent.name()));
        let cube = &hull["cubes"][0];
        assert!(close(&cube["pose"]["position"]["x"], s.centre.x));
        assert!(close(&cube["pose"]["position"]["y"], s.centre.y));
        let q = &cube["pose"]["orientation"];
        let yaw = 2.0 * q["z"].as_f64().unwrap().atan2(q["w"].as_f64().unwrap());
        let wrapped = (yaw - s.heading + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
            - std::f64::consts::PI;
        assert!(wrapped.abs() < 1e-5, "the box turned by the heading");
        let (length, beam) = (agent.hull().unwrap().0.length, agent.hull().unwrap().0.beam);
        assert!(close(&cube["size"]["x"], length) && close(&cube["size"]["y"], beam));
        let arrow = &hull["arrows"][0]["pose"]["position"];
        assert!(close(&arrow["x"], s.position.x) && close(&arrow["y"], s.position.y));
        for (ring, r) in hull["lines"]
            .as_array()
            .unwrap()
            .iter()
            .zip([p.r1, p.r2, p.r3])
        {
            assert_eq!(ring["type"], 1, "a closed loop");
            for point in ring["points"].as_array().unwrap() {
                let d = (point["x"].as_f64().unwrap() - s.position.x)
                    .hypot(point["y"].as_f64().unwrap() - s.position.y);
                assert!((d - r).abs() < 2e-3, "a ring of radius {r}");
            }
        }
        let state = all
            .iter()
            .find(|m| m.channel.topic == format!("/agents/{}", agent.name()) && m.log_time == at)
            .unwrap();
        let state: Value = serde_json::from_slice(&state.data).unwrap();
        assert!(exact(&state["tracking_error_m"], s.error.norm()));
        assert!(exact(&state["inputs"]["tau_u_n"], s.applied.x));
        assert!(exact(&state["lumped_true"]["x"], s.lumped.x));
        assert!(exact(
            &state["lumped_estimate"]["y"],
            s.command.lumped_estimate.y
        ));
    }
    // The trail of the first USV ends where it is now: a point every 0.5 s so far.
    let usv = scenario.agents().iter().position(|a| !a.is_uav()).unwrap();
    let trail = &entity(&format!("trail/{}", scenario.agents()[usv].name()))["lines"][0]["points"];
    let trail = trail.as_array().unwrap();
    assert_eq!(trail.len(), 11);
    let last = trail.last().unwrap();
    assert!(close(&last["x"], rec.agent(k, usv).position.x));
}

#[test]
fn a_bad_rate_is_refused() {
    let scenario = Scenario::paper();
    for rate in [0.0, -1.0, f64::NAN] {
        assert!(McapExport::new(Cursor::new(Vec::new()), &scenario, rate).is_err());
    }
}
