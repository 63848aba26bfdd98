//! A run as an MCAP file that Foxglove opens directly (`docs/foxglove.md`): a step observer
//! that writes, at an export rate,
//!
//! * `/scene`, `foxglove.SceneUpdate`: each USV's hull as an oriented box with a heading arrow
//!   and its rings r₁, r₂, r₃; each UAV as a sphere at its altitude over a line to the water;
//!   trails; the leader; traffic ships; obstacles; and a line for each active constraint of
//!   the safety filter, from the vessel to the neighbour that binds it;
//! * `/tf`, `foxglove.FrameTransforms`: `world` to each agent's frame (its controlled point,
//!   turned by its heading), so the 3D panel has a frame to display in;
//! * `/agents/NAME`, `petrel.AgentState`: per agent, for the Plot panel, the tracking error,
//!   the inputs after the limits, F̂ against the true F, and the smallest barrier value.
//!
//! Every message is JSON with a JSON schema, and carries its own `timestamp` (the 3D panel
//! places objects by it); log and publish times are the simulated time. Scene coordinates
//! are rounded to the millimetre and trails keep a point every 0.5 s for 30 s, which keeps a
//! frame of the paper's study near 10 kB. The exporter is only
//! attached when asked for, so a run without it pays nothing.

use crate::body::Body;
use crate::observe::{StepContext, StepObserver};
use crate::scenario::Scenario;
use petrel_core::Vec2;
use petrel_core::obstacle::Obstacle;
use serde_json::{Value, json};
use std::collections::{BTreeMap, VecDeque};
use std::io::{Seek, Write};

/// Why an export failed.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// The MCAP writer failed (I/O).
    #[error("writing the MCAP file: {0}")]
    Mcap(#[from] mcap::McapError),
    /// An export rate that is not positive and finite.
    #[error("the MCAP export rate must be positive and finite, got {0} Hz")]
    Rate(f64),
}

/// What an export wrote.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ExportSummary {
    /// Frames written: one scene, one set of transforms and one state per agent each.
    pub frames: usize,
    /// Messages written in all.
    pub messages: usize,
}

/// A trail keeps a point every this many seconds…
const TRAIL_SPACING_S: f64 = 0.5;
/// …for this long (s).
const TRAIL_SPAN_S: f64 = 30.0;
/// Chords of a ring.
const RING_CHORDS: usize = 24;

/// The exporter: a [`StepObserver`] writing to `W`.
pub struct McapExport<W: Write + Seek> {
    writer: mcap::Writer<W>,
    scene: u16,
    tf: u16,
    agents: Vec<u16>,
    names: Vec<String>,
    /// Export every `stride` control steps.
    stride: usize,
    rings: [f64; 3],
    /// Each agent's past positions, a point every [`TRAIL_SPACING_S`]; the scene adds the
    /// current one.
    trails: Vec<VecDeque<[f64; 3]>>,
    /// Control steps between trail points, and points a trail keeps.
    trail_every: usize,
    trail_len: usize,
    obstacles: Vec<(String, Obstacle)>,
    sequence: u32,
    frames: usize,
    messages: usize,
    /// The first write error: a step observer cannot return one, so it waits for `finish`.
    failed: Option<mcap::McapError>,
}

impl<W: Write + Seek> McapExport<W> {
    /// An exporter of `scenario`'s run into `w` at `rate_hz` frames per second of simulated
    /// time (at most the control rate), writing the schemas and channels now.
    ///
    /// # Errors
    /// A bad rate, or a write error.
    pub fn new(w: W, scenario: &Scenario, rate_hz: f64) -> Result<Self, ExportError> {
        if !(rate_hz > 0.0 && rate_hz.is_finite()) {
            return Err(ExportError::Rate(rate_hz));
        }
        let stride = ((1.0 / rate_hz / scenario.dt()).round() as usize).max(1);
        let options = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            // One thread: the same bytes on any machine (`docs/figures/paper.mcap` is pinned).
            .compression_threads(0)
            .profile("")
            .library(concat!("petrel-sim ", env!("CARGO_PKG_VERSION")));
        let mut writer = options.create(w)?;
        let none = BTreeMap::new();
        let json_schema = |writer: &mut mcap::Writer<W>, name: &str, schema: Value| {
            writer.add_schema(name, "jsonschema", schema.to_string().as_bytes())
        };
        let scene_schema =
            json_schema(&mut writer, "foxglove.SceneUpdate", schemas::scene_update())?;
        let tf_schema = json_schema(
            &mut writer,
            "foxglove.FrameTransforms",
            schemas::frame_transforms(),
        )?;
        let agent_schema = json_schema(&mut writer, "petrel.AgentState", schemas::agent_state())?;
        let scene = writer.add_channel(scene_schema, "/scene", "json", &none)?;
        let tf = writer.add_channel(tf_schema, "/tf", "json", &none)?;
        let names: Vec<String> = scenario
            .agents()
            .iter()
            .map(|a| a.name().to_string())
            .collect();
        let agents = names
            .iter()
            .map(|name| writer.add_channel(agent_schema, &format!("/agents/{name}"), "json", &none))
            .collect::<Result<_, _>>()?;
        let p = scenario.avoidance_params();
        let trail_every = ((TRAIL_SPACING_S / scenario.dt()).round() as usize).max(1);
        let trail_len = (TRAIL_SPAN_S / TRAIL_SPACING_S) as usize;
        Ok(Self {
            writer,
            scene,
            tf,
            agents,
            trails: vec![VecDeque::with_capacity(trail_len); names.len()],
            names,
            stride,
            trail_every,
            trail_len,
            rings: [p.r1, p.r2, p.r3],
            obstacles: scenario.obstacles(),
            sequence: 0,
            frames: 0,
            messages: 0,
            failed: None,
        })
    }

    /// Writes the summary section; returns what was written and the writer, or the first
    /// error.
    ///
    /// # Errors
    /// A write error, now or during the run.
    pub fn finish(mut self) -> Result<(ExportSummary, W), ExportError> {
        if let Some(e) = self.failed.take() {
            return Err(e.into());
        }
        self.writer.finish()?;
        let summary = ExportSummary {
            frames: self.frames,
            messages: self.messages,
        };
        Ok((summary, self.writer.into_inner()))
    }

    fn write(&mut self, channel: u16, t: f64, message: &Value) -> Result<(), mcap::McapError> {
        let time = nanos(t);
        self.sequence += 1;
        self.messages += 1;
        self.writer.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id: channel,
                sequence: self.sequence,
                log_time: time,
                publish_time: time,
            },
            message.to_string().as_bytes(),
        )
    }

    fn frame(&mut self, step: &StepContext<'_>) -> Result<(), mcap::McapError> {
        let t = step.t;
        let scene = self.scene_update(step);
        self.write(self.scene, t, &scene)?;
        let tf = frame_transforms(step, &self.names);
        self.write(self.tf, t, &tf)?;
        for i in 0..self.names.len() {
            let state = agent_state(step, i);
            self.write(self.agents[i], t, &state)?;
        }
        self.frames += 1;
        Ok(())
    }

    /// The whole scene at this step: every entity, each replacing the one of the same id.
    fn scene_update(&self, step: &StepContext<'_>) -> Value {
        let stamp = timestamp(step.t);
        let mut entities = Vec::new();
        for (i, b) in step.bodies.iter().enumerate() {
            let name = &self.names[i];
            let (id, parts) = match step.scenario.agents()[i].hull() {
                Some((hull, _)) if matches!(b, Body::Usv { .. }) => (
                    format!("hull/{name}"),
                    usv_parts(b, hull.length, hull.beam, &self.rings, name, palette(i)),
                ),
                _ => (format!("uav/{name}"), uav_parts(b, name, palette(i))),
            };
            entities.push(entity(&stamp, &id, parts));
            let mut trail: Vec<[f64; 3]> = self.trails[i].iter().copied().collect();
            if trail.last() != Some(&point(b)) {
                trail.push(point(b));
            }
            let parts = json!({"lines": [line(0, &trail, 0.03, palette(i))]});
            entities.push(entity(&stamp, &format!("trail/{name}"), parts));
        }
        let l = step.leader.position;
        let leader = json!({
            "spheres": [{"pose": pose([l.x, l.y, 0.05], 0.0),
                         "size": {"x": 0.3, "y": 0.3, "z": 0.1}, "color": GREY.json()}],
            "texts": [text([l.x, l.y, 0.4], "leader")],
        });
        entities.push(entity(&stamp, "leader", leader));
        for (ship, spec) in step.traffic.iter().zip(step.scenario.traffic()) {
            let (p, d) = (ship.position, 2.0 * spec.radius);
            let parts = json!({
                "cylinders": [{"pose": pose([p.x, p.y, 0.1], ship.heading),
                               "size": {"x": d, "y": d, "z": 0.2},
                               "bottom_scale": 1.0, "top_scale": 1.0, "color": SHIP.json()}],
                "arrows": [arrow([p.x, p.y, 0.25], ship.heading, spec.radius + 0.5, SHIP)],
                "texts": [text([p.x, p.y, 0.6], &spec.name)],
            });
            entities.push(entity(&stamp, &format!("traffic/{}", spec.name), parts));
        }
        for (name, obstacle) in &self.obstacles {
            let parts = json!({"lines": [line(1, &outline(obstacle), 0.05, SAND)]});
            entities.push(entity(&stamp, &format!("obstacle/{name}"), parts));
        }
        let parts = json!({"lines": [line(2, &constraint_segments(step), 0.05, RED)]});
        entities.push(entity(&stamp, "constraints", parts));
        json!({"deletions": [], "entities": entities})
    }
}

/// A scene entity in the world frame with `parts` (its primitives), the others empty.
fn entity(stamp: &Value, id: &str, parts: Value) -> Value {
    let mut e = json!({
        "timestamp": stamp, "frame_id": "world", "id": id,
        "lifetime": {"sec": 0, "nsec": 0}, "frame_locked": false, "metadata": [],
        "arrows": [], "cubes": [], "spheres": [], "cylinders": [], "lines": [],
        "triangles": [], "texts": [], "models": [],
    });
    if let (Some(e), Value::Object(parts)) = (e.as_object_mut(), parts) {
        e.extend(parts);
    }
    e
}

/// A USV: its hull box at the hull centre, turned by the heading; a heading arrow and the
/// rings at the hand point; its name.
fn usv_parts(
    b: &Body,
    length: f64,
    beam: f64,
    rings: &[f64; 3],
    name: &str,
    colour: Rgba,
) -> Value {
    let (p, c, heading) = (b.position(), b.centre(), b.heading());
    json!({
        "cubes": [{
            "pose": pose([c.x, c.y, 0.1], heading),
            "size": {"x": length, "y": beam, "z": 0.2},
            "color": colour.json(),
        }],
        "arrows": [arrow([p.x, p.y, 0.25], heading, 0.6, colour)],
        "texts": [text([p.x, p.y, 0.6], name)],
        "lines": rings.iter().map(|&r| ring(p, r, colour)).collect::<Vec<_>>(),
    })
}

/// A UAV: a sphere at its altitude over a line to the water, and its name.
fn uav_parts(b: &Body, name: &str, colour: Rgba) -> Value {
    let [x, y, z] = point(b);
    json!({
        "spheres": [{
            "pose": pose([x, y, z], b.heading()),
            "size": {"x": 0.5, "y": 0.5, "z": 0.2},
            "color": colour.json(),
        }],
        "lines": [line(0, &[[x, y, z], [x, y, 0.0]], 0.02, GREY)],
        "texts": [text([x, y, z + 0.5], name)],
    })
}

impl<W: Write + Seek> StepObserver for McapExport<W> {
    fn observe(&mut self, step: &StepContext<'_>) {
        if step.step % self.trail_every == 0 {
            for (trail, b) in self.trails.iter_mut().zip(step.bodies) {
                if trail.len() == self.trail_len {
                    trail.pop_front();
                }
                trail.push_back(point(b));
            }
        }
        if self.failed.is_some() || step.step % self.stride != 0 {
            return;
        }
        if let Err(e) = self.frame(step) {
            self.failed = Some(e);
        }
    }
}

/// Metres to the millimetre: what a scene needs, in a third of the text.
fn mm(x: f64) -> f64 {
    (x * 1e3).round() / 1e3
}

/// An agent's controlled point in 3-D (a UAV at its altitude), to the millimetre.
fn point(b: &Body) -> [f64; 3] {
    let p = b.position();
    [mm(p.x), mm(p.y), mm(altitude(b))]
}

/// Simulated seconds as nanoseconds.
fn nanos(t: f64) -> u64 {
    (t * 1e9).round() as u64
}

fn timestamp(t: f64) -> Value {
    let ns = nanos(t);
    json!({"sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000})
}

/// A pose at `p` turned by `heading` about z.
fn pose(p: [f64; 3], heading: f64) -> Value {
    let (s, c) = (0.5 * heading).sin_cos();
    let unit = |x: f64| (x * 1e6).round() / 1e6;
    json!({
        "position": {"x": mm(p[0]), "y": mm(p[1]), "z": mm(p[2])},
        "orientation": {"x": 0.0, "y": 0.0, "z": unit(s), "w": unit(c)},
    })
}

fn arrow(p: [f64; 3], heading: f64, length: f64, color: Rgba) -> Value {
    json!({
        "pose": pose(p, heading), "shaft_length": 0.7 * length, "shaft_diameter": 0.05,
        "head_length": 0.3 * length, "head_diameter": 0.15, "color": color.json(),
    })
}

fn text(p: [f64; 3], s: &str) -> Value {
    json!({
        "pose": pose(p, 0.0), "billboard": true, "font_size": 14.0, "scale_invariant": true,
        "color": WHITE.json(), "text": s,
    })
}

/// A line primitive of `kind` (0 strip, 1 loop, 2 list) through `points`.
fn line(kind: u8, points: &[[f64; 3]], thickness: f64, color: Rgba) -> Value {
    json!({
        "type": kind, "pose": pose([0.0, 0.0, 0.0], 0.0), "thickness": thickness,
        "scale_invariant": false,
        "points": points.iter().map(|p| json!({"x": mm(p[0]), "y": mm(p[1]), "z": mm(p[2])})).collect::<Vec<_>>(),
        "color": color.json(), "colors": [], "indices": [],
    })
}

/// A ring of radius `r` around `centre`, on the water.
fn ring(centre: Vec2, r: f64, color: Rgba) -> Value {
    let points: Vec<[f64; 3]> = (0..RING_CHORDS)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / RING_CHORDS as f64;
            [centre.x + r * a.cos(), centre.y + r * a.sin(), 0.02]
        })
        .collect();
    line(1, &points, 0.015, color)
}

/// An obstacle's boundary (a circle by 72 chords).
fn outline(obstacle: &Obstacle) -> Vec<[f64; 3]> {
    match obstacle {
        Obstacle::Circle { centre, radius } => (0..72)
            .map(|k| {
                let a = std::f64::consts::TAU * f64::from(k) / 72.0;
                [
                    centre.x + radius * a.cos(),
                    centre.y + radius * a.sin(),
                    0.05,
                ]
            })
            .collect(),
        Obstacle::Polygon { vertices } => vertices.iter().map(|v| [v.x, v.y, 0.05]).collect(),
    }
}

/// For each agent whose filter acted, a segment to the vessel that binds it (an agent or a
/// traffic ship; an obstacle's constraint has no vessel to point at).
fn constraint_segments(step: &StepContext<'_>) -> Vec<[f64; 3]> {
    let n = step.bodies.len();
    let mut points = Vec::new();
    for (i, c) in step.commands.iter().enumerate() {
        let Some(j) = c.safety.closest.filter(|_| c.safety.active) else {
            continue;
        };
        let other = if j < n {
            Some(step.bodies[j].position())
        } else {
            step.traffic.get(j - n).map(|s| s.position)
        };
        if let Some(q) = other {
            let p = step.bodies[i].position();
            points.extend([[p.x, p.y, 0.3], [q.x, q.y, 0.3]]);
        }
    }
    points
}

fn frame_transforms(step: &StepContext<'_>, names: &[String]) -> Value {
    let stamp = timestamp(step.t);
    let transforms: Vec<Value> = step
        .bodies
        .iter()
        .zip(names)
        .map(|(b, name)| {
            let p = b.position();
            let pose = pose([p.x, p.y, altitude(b)], b.heading());
            json!({
                "timestamp": stamp, "parent_frame_id": "world", "child_frame_id": name,
                "translation": pose["position"], "rotation": pose["orientation"],
            })
        })
        .collect();
    json!({"transforms": transforms})
}

fn agent_state(step: &StepContext<'_>, i: usize) -> Value {
    let b = &step.bodies[i];
    let c = &step.commands[i];
    let applied = step.applied[i].xy;
    let error = b.position() - step.leader.position - step.offsets[i];
    let truth = b.lumped(step.t, &step.disturbances[i]);
    let inputs = match b {
        Body::Usv { .. } => json!({"tau_u_n": applied.x, "tau_r_nm": applied.y}),
        _ => json!({"force_x_n": applied.x, "force_y_n": applied.y,
                    "thrust_n": step.applied[i].vertical}),
    };
    let mut state = json!({
        "timestamp": timestamp(step.t),
        "tracking_error_m": error.norm(),
        "inputs": inputs,
        "limited": step.applied[i].limited,
        "lumped_estimate": {"x": c.lumped_estimate.x, "y": c.lumped_estimate.y},
        "lumped_true": {"x": truth.x, "y": truth.y},
        "safety_active": c.safety.active,
    });
    if c.safety.min_barrier.is_finite() {
        state["min_barrier"] = json!(c.safety.min_barrier);
    }
    state
}

fn altitude(b: &Body) -> f64 {
    b.altitude().map_or(0.0, |a| a.z)
}

/// A colour, red, green, blue and opacity in [0, 1].
#[derive(Debug, Clone, Copy)]
struct Rgba(f64, f64, f64, f64);

impl Rgba {
    fn json(self) -> Value {
        json!({"r": self.0, "g": self.1, "b": self.2, "a": self.3})
    }
}

const GREY: Rgba = Rgba(0.6, 0.6, 0.6, 1.0);
const RED: Rgba = Rgba(0.9, 0.1, 0.1, 1.0);
const SAND: Rgba = Rgba(0.8, 0.7, 0.45, 1.0);
const SHIP: Rgba = Rgba(0.35, 0.35, 0.35, 1.0);
const WHITE: Rgba = Rgba(1.0, 1.0, 1.0, 1.0);

/// The figures' palette (`petrel-cli`), by agent.
fn palette(i: usize) -> Rgba {
    const COLOURS: [(u8, u8, u8); 8] = [
        (31, 119, 180),
        (255, 127, 14),
        (44, 160, 44),
        (214, 39, 40),
        (148, 103, 189),
        (140, 86, 75),
        (227, 119, 194),
        (127, 127, 127),
    ];
    let (r, g, b) = COLOURS[i % COLOURS.len()];
    Rgba(
        f64::from(r) / 255.0,
        f64::from(g) / 255.0,
        f64::from(b) / 255.0,
        1.0,
    )
}

/// The JSON schemas of the three message types, with every field the exporter writes.
mod schemas {
    use serde_json::{Value, json};

    fn number() -> Value {
        json!({"type": "number"})
    }

    fn object(fields: &[(&str, Value)]) -> Value {
        let properties: serde_json::Map<String, Value> = fields
            .iter()
            .map(|(k, v)| ((*k).to_string(), v.clone()))
            .collect();
        json!({"type": "object", "properties": properties})
    }

    fn array(items: &Value) -> Value {
        json!({"type": "array", "items": items})
    }

    fn time() -> Value {
        let mut t = object(&[
            ("sec", json!({"type": "integer", "minimum": 0})),
            (
                "nsec",
                json!({"type": "integer", "minimum": 0, "maximum": 999_999_999}),
            ),
        ]);
        t["title"] = json!("time");
        t
    }

    fn vector3() -> Value {
        object(&[("x", number()), ("y", number()), ("z", number())])
    }

    fn quaternion() -> Value {
        object(&[
            ("x", number()),
            ("y", number()),
            ("z", number()),
            ("w", number()),
        ])
    }

    fn pose() -> Value {
        object(&[("position", vector3()), ("orientation", quaternion())])
    }

    fn color() -> Value {
        object(&[
            ("r", number()),
            ("g", number()),
            ("b", number()),
            ("a", number()),
        ])
    }

    fn boolean() -> Value {
        json!({"type": "boolean"})
    }

    fn string() -> Value {
        json!({"type": "string"})
    }

    fn entity() -> Value {
        let shape = || object(&[("pose", pose()), ("size", vector3()), ("color", color())]);
        let cylinder = object(&[
            ("pose", pose()),
            ("size", vector3()),
            ("bottom_scale", number()),
            ("top_scale", number()),
            ("color", color()),
        ]);
        let arrow = object(&[
            ("pose", pose()),
            ("shaft_length", number()),
            ("shaft_diameter", number()),
            ("head_length", number()),
            ("head_diameter", number()),
            ("color", color()),
        ]);
        let line = object(&[
            (
                "type",
                json!({"type": "integer", "description": "0 strip, 1 loop, 2 list"}),
            ),
            ("pose", pose()),
            ("thickness", number()),
            ("scale_invariant", boolean()),
            ("points", array(&vector3())),
            ("color", color()),
            ("colors", array(&color())),
            ("indices", array(&json!({"type": "integer", "minimum": 0}))),
        ]);
        let text = object(&[
            ("pose", pose()),
            ("billboard", boolean()),
            ("font_size", number()),
            ("scale_invariant", boolean()),
            ("color", color()),
            ("text", string()),
        ]);
        object(&[
            ("timestamp", time()),
            ("frame_id", string()),
            ("id", string()),
            ("lifetime", time()),
            ("frame_locked", boolean()),
            (
                "metadata",
                array(&object(&[("key", string()), ("value", string())])),
            ),
            ("arrows", array(&arrow)),
            ("cubes", array(&shape())),
            ("spheres", array(&shape())),
            ("cylinders", array(&cylinder)),
            ("lines", array(&line)),
            ("triangles", array(&json!({"type": "object"}))),
            ("texts", array(&text)),
            ("models", array(&json!({"type": "object"}))),
        ])
    }

    pub(super) fn scene_update() -> Value {
        let deletion = object(&[
            ("timestamp", time()),
            (
                "type",
                json!({"type": "integer", "description": "0 matching id, 1 all"}),
            ),
            ("id", string()),
        ]);
        let mut s = object(&[
            ("deletions", array(&deletion)),
            ("entities", array(&entity())),
        ]);
        s["title"] = json!("foxglove.SceneUpdate");
        s
    }

    pub(super) fn frame_transforms() -> Value {
        let transform = object(&[
            ("timestamp", time()),
            ("parent_frame_id", string()),
            ("child_frame_id", string()),
            ("translation", vector3()),
            ("rotation", quaternion()),
        ]);
        let mut s = object(&[("transforms", array(&transform))]);
        s["title"] = json!("foxglove.FrameTransforms");
        s
    }

    pub(super) fn agent_state() -> Value {
        let xy = || object(&[("x", number()), ("y", number())]);
        let mut s = object(&[
            ("timestamp", time()),
            ("tracking_error_m", number()),
            (
                "inputs",
                object(&[
                    ("tau_u_n", number()),
                    ("tau_r_nm", number()),
                    ("force_x_n", number()),
                    ("force_y_n", number()),
                    ("thrust_n", number()),
                ]),
            ),
            ("limited", boolean()),
            ("lumped_estimate", xy()),
            ("lumped_true", xy()),
            ("safety_active", boolean()),
            ("min_barrier", number()),
        ]);
        s["title"] = json!("petrel.AgentState");
        s["description"] = json!(
            "One agent of a Petrel run: tracking error ‖x₁ − x_l − δ‖ (m), the inputs after \
             the actuator limits (a USV's τ_u in N and τ_r in N·m, a UAV's force in N), the \
             observer's F̂ and the true F (m/s²), and the safety filter's smallest barrier \
             value (absent when it considered no constraint)"
        );
        s
    }
}
