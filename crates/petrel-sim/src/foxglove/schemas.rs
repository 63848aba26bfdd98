//! The JSON schemas of the three message types, with every field the exporter writes.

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
