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

mod scene;
mod schemas;

use crate::body::Vehicle;
use crate::observe::{Observed, ObserverError, StepContext, StepObserver};
use crate::scenario::Scenario;
use petrel_core::obstacle::Obstacle;
use petrel_formation::AgentKind;
use scene::{
    GREY, RED, SAND, SHIP, agent_state, arrow, constraint_segments, entity, frame_transforms, line,
    nanos, outline, palette, point, pose, text, timestamp, uav_parts, usv_parts,
};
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
        })
    }

    /// What was written, and the writer: call it after the run has finished the export
    /// ([`StepObserver::finish`] writes the summary section).
    pub fn into_parts(self) -> (ExportSummary, W) {
        let summary = ExportSummary {
            frames: self.frames,
            messages: self.messages,
        };
        (summary, self.writer.into_inner())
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
                Some((hull, _)) if b.kind() == AgentKind::Usv => (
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

impl<W: Write + Seek> StepObserver for McapExport<W> {
    /// One frame at the export rate; a write error stops the run.
    fn observe(&mut self, step: &StepContext<'_>) -> Observed {
        if step.step % self.trail_every == 0 {
            for (trail, b) in self.trails.iter_mut().zip(step.bodies) {
                if trail.len() == self.trail_len {
                    trail.pop_front();
                }
                trail.push_back(point(b));
            }
        }
        if step.step % self.stride != 0 {
            return Ok(());
        }
        self.frame(step).map_err(|e| ObserverError::new("mcap", e))
    }

    /// The summary section that closes the file.
    fn finish(&mut self) -> Observed {
        self.writer
            .finish()
            .map(|_| ())
            .map_err(|e| ObserverError::new("mcap", e))
    }
}
