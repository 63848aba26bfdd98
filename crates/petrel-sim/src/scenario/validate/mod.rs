//! Validation of a parsed scenario file, and the positions of parse errors in its text.

mod graph;
mod parse;

use super::schema::{AgentFile, DisturbanceSpec, ScenarioFile};
use super::{AgentConfig, FieldError, Scenario, ScenarioError};
use crate::leader::Leader;
use graph::build_graphs;
pub(super) use parse::parse_error;
use petrel_altitude::PdAltitude;
use petrel_consensus::GraphError;
use petrel_observer::Eso;

/// Validates a parsed file: every value in its domain, the leader, the graph and the agents
/// built. All the errors found are returned together.
pub(super) fn validate(file: ScenarioFile) -> Result<Scenario, ScenarioError> {
    let mut errs = Errors::default();
    let sim = &file.simulation;
    errs.positive("simulation.duration", sim.duration);
    errs.positive("simulation.control_rate", sim.control_rate);
    errs.positive("simulation.slot_tolerance", sim.slot_tolerance);
    if !(1..=1000).contains(&sim.substeps) {
        errs.push(
            "simulation.substeps",
            format!("must be between 1 and 1000, got {}", sim.substeps),
        );
    }
    let dt = 1.0 / sim.control_rate;
    let steps = (sim.duration / dt).round();
    if steps > 1e8 {
        errs.push(
            "simulation.duration",
            format!("{steps} control steps is more than 1e8"),
        );
    }
    let leader = Leader::new(file.leader.clone())
        .map_err(|(f, m)| errs.push(&format!("leader.{f}"), m))
        .ok();

    validate_controller(&file, dt, &mut errs);
    if let Err(e) = file.avoidance.params.validate() {
        errs.push(&format!("avoidance.params.{}", e.field()), e.to_string());
    }
    validate_safety(&file, &mut errs);
    if let Err(e) = file.colregs.validate() {
        errs.push(&format!("colregs.{}", e.field()), e.to_string());
    }
    validate_sensing(&file, &mut errs);
    if dt.is_finite() && dt > 0.0 {
        let channel = petrel_formation::RadioChannel::new(file.communication, 1, dt);
        if let Err(e) = channel {
            errs.push(&format!("communication.{}", e.field()), e.to_string());
        }
    }
    if let Err(e) = file.guidance.params.validate() {
        errs.push(&format!("guidance.params.{}", e.field()), e.to_string());
    }
    if let Err(e) = file.altitude.reference.validate() {
        errs.push("altitude.reference", e.to_string());
    }
    if let Err(e) = file.altitude.adaptive.validate() {
        errs.push(&format!("altitude.adaptive.{}", e.field()), e.to_string());
    }
    if let Err(e) = PdAltitude::new(file.altitude.pd) {
        errs.push(&format!("altitude.pd.{}", e.field()), e.to_string());
    }
    validate_disturbance(&file.disturbance, &mut errs);

    if file.agents.is_empty() {
        errs.push("agents", "at least one agent is needed".into());
    }
    let mut seen = std::collections::HashSet::new();
    for (i, a) in file.agents.iter().enumerate() {
        if !seen.insert(a.name()) {
            errs.push(
                &format!("agents[{i}].name"),
                format!("duplicate name {:?}", a.name()),
            );
        }
    }
    for (k, ship) in file.traffic.iter().enumerate() {
        if !seen.insert(ship.name.as_str()) {
            errs.push(
                &format!("traffic[{k}].name"),
                format!("duplicate name {:?}", ship.name),
            );
        }
        for (field, message) in ship.problems() {
            errs.push(&format!("traffic[{k}].{field}"), message);
        }
    }
    validate_obstacles(&file, &mut seen, &mut errs);
    let agents: Vec<AgentConfig> = file
        .agents
        .iter()
        .enumerate()
        .map(|(i, a)| validate_agent(i, a, &file, &mut errs))
        .collect();
    let graphs = build_graphs(&file, &mut errs);
    match (errs.0.is_empty(), leader, graphs) {
        (true, Some(leader), Some(graphs)) => Ok(Scenario {
            file,
            dt,
            steps: steps as usize,
            leader,
            graphs,
            agents,
        }),
        _ => Err(ScenarioError::Invalid(errs.0)),
    }
}

/// Checks agent `i` and returns it with its gain resolved.
fn validate_agent(i: usize, a: &AgentFile, file: &ScenarioFile, errs: &mut Errors) -> AgentConfig {
    let at = |f: &str| format!("agents[{i}].{f}");
    if a.name().is_empty() {
        errs.push(&at("name"), "must not be empty".into());
    }
    errs.finite(&at("offset"), &[a.offset().x, a.offset().y]);
    validate_offset_path(a, &at, errs);
    let gain = a.gain().unwrap_or(file.controller.gain);
    if a.gain().is_some() {
        errs.positive(&at("gain"), gain);
    }
    let limits = a.limits();
    for (field, value, applies) in [
        ("tau_u", limits.tau_u, !a.is_uav()),
        ("tau_r", limits.tau_r, !a.is_uav()),
        ("thrust", limits.thrust, a.is_uav()),
        ("tilt_deg", limits.tilt_deg, a.is_uav()),
    ] {
        if let Some(v) = value {
            let path = at(&format!("limits.{field}"));
            if !applies {
                errs.push(
                    &path,
                    format!(
                        "applies to {} only",
                        if a.is_uav() { "USVs" } else { "UAVs" }
                    ),
                );
            } else if !(v.is_finite() && v > 0.0) || (field == "tilt_deg" && v >= 90.0) {
                errs.push(
                    &path,
                    format!(
                        "must be positive and finite{}, got {v}",
                        if field == "tilt_deg" {
                            " and below 90"
                        } else {
                            ""
                        }
                    ),
                );
            }
        }
    }
    match a {
        AgentFile::Uav {
            position,
            velocity,
            params,
            attitude,
            ..
        } => {
            errs.finite(&at("position"), position);
            errs.finite(&at("velocity"), velocity);
            if let Err(e) = params.validate() {
                errs.push(&at(&format!("params.{}", e.field())), e.to_string());
            }
            if let Err(e) = attitude.validate() {
                errs.push(&at(&format!("attitude.{}", e.field())), e.to_string());
            }
        }
        AgentFile::Usv {
            position,
            heading_deg,
            surge,
            sway,
            yaw_rate,
            params,
            hull,
            ..
        } => {
            errs.finite(&at("position"), position);
            for (f, v) in [
                ("heading_deg", heading_deg),
                ("surge", surge),
                ("sway", sway),
                ("yaw_rate", yaw_rate),
            ] {
                errs.finite(&at(f), &[*v]);
            }
            if let Err(e) = params.validate() {
                errs.push(&at(&format!("params.{}", e.field())), e.to_string());
            }
            if let Err(e) = hull.validate() {
                errs.push(&at(&format!("hull.{}", e.field())), e.to_string());
            }
        }
    }
    AgentConfig {
        name: a.name().to_string(),
        file: a.clone(),
        gain,
    }
}

/// `[controller]`: the gain, the link cap and the observer.
fn validate_controller(file: &ScenarioFile, dt: f64, errs: &mut Errors) {
    errs.positive("controller.gain", file.controller.gain);
    if let Some(cap) = file.controller.link_cap {
        errs.positive("controller.link_cap", cap);
    }
    // The observer's stability depends on dt: checked only when the rate itself is valid.
    let dt_valid = dt.is_finite() && dt > 0.0;
    if let (Some(p), true) = (file.controller.observer.eso_params(), dt_valid) {
        if let Err(e) = Eso::<2>::new(p, dt) {
            errs.push(&format!("controller.observer.{}", e.field()), e.to_string());
        }
    }
}

/// The safety filter's parameters, and a range that sees every pair before it can touch.
fn validate_safety(file: &ScenarioFile, errs: &mut Errors) {
    if let Err(e) = file.safety.params.validate() {
        errs.push(&format!("safety.params.{}", e.field()), e.to_string());
    } else {
        // The filter must see a pair before its hulls can touch.
        let safety = &file.safety;
        let reach = file
            .agents
            .iter()
            .map(|a| a.reach(safety.collision_criterion, safety.params.collision_distance))
            .filter(|r| r.is_finite())
            .fold(0.0, f64::max);
        let ship = file
            .traffic
            .iter()
            .map(|s| s.radius)
            .filter(|r| r.is_finite())
            .fold(0.0, f64::max);
        let distance = reach.max(ship) + reach + safety.params.margin;
        if safety.params.range <= distance {
            errs.push(
                "safety.params.range",
                format!(
                    "range must exceed the largest hull reach, plus the larger of it and \
                     the largest traffic radius, plus the margin, {distance} m, got {}",
                    safety.params.range
                ),
            );
        }
    }
}

/// A moving offset: finite, one way of moving at most, and knots whose times increase from
/// above 0.
fn validate_offset_path(a: &AgentFile, at: &dyn Fn(&str) -> String, errs: &mut Errors) {
    let (AgentFile::Uav {
        offset_velocity,
        offset_schedule,
        ..
    }
    | AgentFile::Usv {
        offset_velocity,
        offset_schedule,
        ..
    }) = a;
    if let Some(v) = offset_velocity {
        errs.finite(&at("offset_velocity"), v);
        if offset_schedule.is_some() {
            errs.push(
                &at("offset_schedule"),
                "give offset_velocity or offset_schedule, not both".into(),
            );
        }
    }
    let Some(knots) = offset_schedule else {
        return;
    };
    if knots.is_empty() {
        errs.push(&at("offset_schedule"), "must have at least one knot".into());
    }
    let mut last = 0.0;
    for (k, knot) in knots.iter().enumerate() {
        let path = at(&format!("offset_schedule[{k}]"));
        errs.finite(&path, knot);
        let t = knot[0];
        if t.is_finite() && t <= last {
            errs.push(
                &path,
                format!("knot times must increase from above 0: t = {t} s after {last} s"),
            );
        }
        last = t;
    }
}

/// The graph error's message, with agent indices followed by their names.
fn name_agents(e: &GraphError, agents: &[AgentFile]) -> String {
    match e {
        GraphError::Unreachable { agents: idx } => {
            let names: Vec<String> = idx
                .iter()
                .map(|&i| format!("{i} ({})", agents[i].name()))
                .collect();
            format!(
                "the leader reaches nobody among agents {}: no path of links leads from the leader to them",
                names.join(", ")
            )
        }
        other => other.to_string(),
    }
}

fn validate_disturbance(d: &DisturbanceSpec, errs: &mut Errors) {
    match d {
        DisturbanceSpec::None | DisturbanceSpec::Paper { .. } => {}
        DisturbanceSpec::Constant {
            usv_force,
            usv_moment,
            uav_accel,
        } => {
            errs.finite("disturbance.usv_force", usv_force);
            errs.finite("disturbance.usv_moment", &[*usv_moment]);
            errs.finite("disturbance.uav_accel", uav_accel);
        }
        DisturbanceSpec::Gust {
            usv_force_rms,
            uav_accel_rms,
            omega_min,
            omega_max,
        } => {
            for (f, v) in [
                ("usv_force_rms", usv_force_rms),
                ("uav_accel_rms", uav_accel_rms),
            ] {
                if !(v.is_finite() && *v >= 0.0) {
                    errs.push(
                        &format!("disturbance.{f}"),
                        format!("must be non-negative and finite, got {v}"),
                    );
                }
            }
            errs.positive("disturbance.omega_min", *omega_min);
            errs.positive("disturbance.omega_max", *omega_max);
            if omega_min > omega_max {
                errs.push(
                    "disturbance.omega_max",
                    format!("must be >= omega_min = {omega_min}, got {omega_max}"),
                );
            }
        }
    }
}

/// Collected field errors.
#[derive(Default)]
struct Errors(Vec<FieldError>);

impl Errors {
    fn push(&mut self, path: &str, message: String) {
        self.0.push(FieldError::new(path, message));
    }

    fn positive(&mut self, path: &str, v: f64) {
        if !(v.is_finite() && v > 0.0) {
            self.push(path, format!("must be positive and finite, got {v}"));
        }
    }

    fn finite(&mut self, path: &str, v: &[f64]) {
        if let Some(x) = v.iter().find(|x| !x.is_finite()) {
            self.push(path, format!("must be finite, got {x}"));
        }
    }
}

/// Each obstacle built (its field named when it cannot be), named uniquely, and clear of
/// every agent's start.
fn validate_obstacles<'a>(
    file: &'a ScenarioFile,
    seen: &mut std::collections::HashSet<&'a str>,
    errs: &mut Errors,
) {
    for (k, spec) in file.obstacles.iter().enumerate() {
        let given = spec.given_name();
        if !given.is_empty() && !seen.insert(given) {
            errs.push(
                &format!("obstacles[{k}].name"),
                format!("duplicate name {given:?}"),
            );
        }
        match spec.build() {
            Err(e) => errs.push(&format!("obstacles[{k}].{}", e.field()), e.to_string()),
            Ok(obstacle) => {
                for a in file.agents.iter().filter(|a| !a.is_uav()) {
                    let p = a.start_xy();
                    if !p.iter().all(|v| v.is_finite()) {
                        continue;
                    }
                    let (_, d) = obstacle.nearest(&petrel_core::Vec2::new(p[0], p[1]));
                    if d <= 0.0 {
                        errs.push(
                            &format!("obstacles[{k}]"),
                            format!(
                                "agent {:?} starts inside it, at ({}, {})",
                                a.name(),
                                p[0],
                                p[1]
                            ),
                        );
                    }
                }
            }
        }
    }
}

/// Every σ of `[sensing]` non-negative and finite, a detection's range and rate positive.
fn validate_sensing(file: &ScenarioFile, errs: &mut Errors) {
    let d = &file.sensing.traffic;
    for (field, value) in [
        ("traffic.range_m", d.range_m),
        ("traffic.rate_hz", d.rate_hz),
    ] {
        if let Some(value) = value.filter(|v| !(*v > 0.0 && v.is_finite())) {
            errs.push(
                &format!("sensing.{field}"),
                format!("must be positive and finite, got {value}"),
            );
        }
    }
    for (field, value) in [
        ("position_sigma_m", file.sensing.position_sigma_m),
        ("velocity_sigma_m_s", file.sensing.velocity_sigma_m_s),
        ("heading_sigma_deg", file.sensing.heading_sigma_deg),
        ("traffic.position_sigma_m", d.position_sigma_m),
        ("traffic.velocity_sigma_m_s", d.velocity_sigma_m_s),
    ] {
        if !(value >= 0.0 && value.is_finite()) {
            errs.push(
                &format!("sensing.{field}"),
                format!("must be non-negative and finite, got {value}"),
            );
        }
    }
}
