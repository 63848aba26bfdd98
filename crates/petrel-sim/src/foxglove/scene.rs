//! The scene, transforms and agent states of one frame, as Foxglove's JSON messages.

use crate::body::{Body, Vehicle};
use crate::observe::StepContext;
use petrel_core::Vec2;
use petrel_core::obstacle::Obstacle;
use petrel_formation::AgentKind;
use serde_json::{Value, json};

/// Chords of a ring.
const RING_CHORDS: usize = 24;

/// A scene entity in the world frame with `parts` (its primitives), the others empty.
pub(super) fn entity(stamp: &Value, id: &str, parts: Value) -> Value {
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
pub(super) fn usv_parts(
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
pub(super) fn uav_parts(b: &Body, name: &str, colour: Rgba) -> Value {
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

/// Metres to the millimetre: what a scene needs, in a third of the text.
pub(super) fn mm(x: f64) -> f64 {
    (x * 1e3).round() / 1e3
}

/// An agent's controlled point in 3-D (a UAV at its altitude), to the millimetre.
pub(super) fn point(b: &Body) -> [f64; 3] {
    let p = b.position();
    [mm(p.x), mm(p.y), mm(altitude(b))]
}

/// Simulated seconds as nanoseconds.
pub(super) fn nanos(t: f64) -> u64 {
    (t * 1e9).round() as u64
}

pub(super) fn timestamp(t: f64) -> Value {
    let ns = nanos(t);
    json!({"sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000})
}

/// A pose at `p` turned by `heading` about z.
pub(super) fn pose(p: [f64; 3], heading: f64) -> Value {
    let (s, c) = (0.5 * heading).sin_cos();
    let unit = |x: f64| (x * 1e6).round() / 1e6;
    json!({
        "position": {"x": mm(p[0]), "y": mm(p[1]), "z": mm(p[2])},
        "orientation": {"x": 0.0, "y": 0.0, "z": unit(s), "w": unit(c)},
    })
}

pub(super) fn arrow(p: [f64; 3], heading: f64, length: f64, color: Rgba) -> Value {
    json!({
        "pose": pose(p, heading), "shaft_length": 0.7 * length, "shaft_diameter": 0.05,
        "head_length": 0.3 * length, "head_diameter": 0.15, "color": color.json(),
    })
}

pub(super) fn text(p: [f64; 3], s: &str) -> Value {
    json!({
        "pose": pose(p, 0.0), "billboard": true, "font_size": 14.0, "scale_invariant": true,
        "color": WHITE.json(), "text": s,
    })
}

/// A line primitive of `kind` (0 strip, 1 loop, 2 list) through `points`.
pub(super) fn line(kind: u8, points: &[[f64; 3]], thickness: f64, color: Rgba) -> Value {
    json!({
        "type": kind, "pose": pose([0.0, 0.0, 0.0], 0.0), "thickness": thickness,
        "scale_invariant": false,
        "points": points.iter().map(|p| json!({"x": mm(p[0]), "y": mm(p[1]), "z": mm(p[2])})).collect::<Vec<_>>(),
        "color": color.json(), "colors": [], "indices": [],
    })
}

/// A ring of radius `r` around `centre`, on the water.
pub(super) fn ring(centre: Vec2, r: f64, color: Rgba) -> Value {
    let points: Vec<[f64; 3]> = (0..RING_CHORDS)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / RING_CHORDS as f64;
            [centre.x + r * a.cos(), centre.y + r * a.sin(), 0.02]
        })
        .collect();
    line(1, &points, 0.015, color)
}

/// An obstacle's boundary (a circle by 72 chords).
pub(super) fn outline(obstacle: &Obstacle) -> Vec<[f64; 3]> {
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
pub(super) fn constraint_segments(step: &StepContext<'_>) -> Vec<[f64; 3]> {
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

pub(super) fn frame_transforms(step: &StepContext<'_>, names: &[String]) -> Value {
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

pub(super) fn agent_state(step: &StepContext<'_>, i: usize) -> Value {
    let b = &step.bodies[i];
    let c = &step.commands[i];
    let applied = step.applied[i].xy;
    let error = b.position() - step.leader.position - step.offsets[i];
    let truth = b.lumped(step.t, &step.disturbances[i]);
    let inputs = match b.kind() {
        AgentKind::Usv => json!({"tau_u_n": applied.x, "tau_r_nm": applied.y}),
        AgentKind::Uav => json!({"force_x_n": applied.x, "force_y_n": applied.y,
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

pub(super) fn altitude(b: &Body) -> f64 {
    b.altitude().map_or(0.0, |a| a.z)
}

/// A colour, red, green, blue and opacity in [0, 1].
#[derive(Debug, Clone, Copy)]
pub(super) struct Rgba(f64, f64, f64, f64);

impl Rgba {
    pub(super) fn json(self) -> Value {
        json!({"r": self.0, "g": self.1, "b": self.2, "a": self.3})
    }
}

pub(super) const GREY: Rgba = Rgba(0.6, 0.6, 0.6, 1.0);

pub(super) const RED: Rgba = Rgba(0.9, 0.1, 0.1, 1.0);

pub(super) const SAND: Rgba = Rgba(0.8, 0.7, 0.45, 1.0);

pub(super) const SHIP: Rgba = Rgba(0.35, 0.35, 0.35, 1.0);

pub(super) const WHITE: Rgba = Rgba(1.0, 1.0, 1.0, 1.0);

/// The figures' palette (`petrel-cli`), by agent.
pub(super) fn palette(i: usize) -> Rgba {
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
