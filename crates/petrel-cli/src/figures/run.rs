//! The figures of one run: trajectories and altitude, errors, effort, distances and
//! clearances, and the ESO's estimates (the paper's Figs. 4–12).

use super::{Figure, MAX_POINTS, PALETTE, Panel, Series, UAV_COLOUR};
use petrel_core::obstacle::Obstacle;
use petrel_sim::Recording;
use plotters::prelude::*;

fn colour(rec: &Recording, i: usize) -> RGBColor {
    if rec.is_uav[i] {
        UAV_COLOUR
    } else {
        let k = rec.usvs.iter().position(|&u| u == i).unwrap_or(0);
        PALETTE[k % PALETTE.len()]
    }
}

/// Every k-th sample index so a path has at most [`MAX_POINTS`] points (and the last).
fn indices(n: usize) -> Vec<usize> {
    let stride = (n / MAX_POINTS).max(1);
    let mut v: Vec<usize> = (0..n).step_by(stride).collect();
    if n > 0 && v.last() != Some(&(n - 1)) {
        v.push(n - 1);
    }
    v
}

/// Samples `from..` of a time series, thinned to about [`MAX_POINTS`] points by keeping the
/// smallest and largest value of each bucket, so peaks survive the thinning.
fn time_points(rec: &Recording, from: usize, f: impl Fn(usize) -> f64) -> Vec<(f64, f64)> {
    let n = rec.len();
    let bucket = ((n - from.min(n)) / (MAX_POINTS / 2)).max(1);
    let mut out = Vec::with_capacity(MAX_POINTS + 2);
    let mut k = from;
    while k < n {
        let end = (k + bucket).min(n);
        let (lo, hi) = (k..end).fold((k, k), |(lo, hi), j| {
            let v = f(j);
            (
                if v < f(lo) { j } else { lo },
                if v > f(hi) { j } else { hi },
            )
        });
        for j in if lo <= hi { [lo, hi] } else { [hi, lo] } {
            if out.last().is_none_or(|&(t, _)| t < rec.times[j]) {
                out.push((rec.times[j], f(j)));
            }
        }
        k = end;
    }
    out
}

fn series(rec: &Recording, i: usize, from: usize, f: impl Fn(usize) -> f64) -> Series {
    Series {
        name: rec.names[i].clone(),
        colour: colour(rec, i),
        width: 2,
        points: time_points(rec, from, f),
    }
}

fn time_panel(title: &str, y_label: &str, series: Vec<Series>) -> Panel {
    Panel {
        title: title.into(),
        x_label: "time t (s)".into(),
        y_label: y_label.into(),
        series,
        ..Panel::default()
    }
}

/// The figures of one run.
pub(super) fn figures(rec: &Recording, label: &str) -> Vec<Figure> {
    let mut figs = Vec::new();
    trajectory_figure(rec, label, &mut figs);
    error_figures(rec, label, &mut figs);
    effort_figures(rec, label, &mut figs);
    distance_figure(rec, label, &mut figs);
    eso_figure(rec, label, &mut figs);
    figs
}

/// Figs. 4–5: trajectories in the x-y plane, and the UAV's altitude.
fn trajectory_figure(rec: &Recording, label: &str, figs: &mut Vec<Figure>) {
    let n = rec.names.len();
    let all: Vec<usize> = (0..n).collect();
    let mut xy = Panel {
        title: format!("Trajectories in the x-y plane ({label})"),
        x_label: "x (m)".into(),
        y_label: "y (m)".into(),
        equal: true,
        ..Panel::default()
    };
    for &i in &all {
        let pts: Vec<(f64, f64)> = indices(rec.len())
            .into_iter()
            .map(|k| (rec.agent(k, i).position.x, rec.agent(k, i).position.y))
            .collect();
        if let (Some(&s), Some(&e)) = (pts.first(), pts.last()) {
            xy.starts.push((s.0, s.1, colour(rec, i)));
            xy.ends.push((e.0, e.1, colour(rec, i)));
        }
        xy.series.push(Series {
            name: rec.names[i].clone(),
            colour: colour(rec, i),
            width: 2,
            points: pts,
        });
    }
    let leader: Vec<(f64, f64)> = indices(rec.len())
        .into_iter()
        .map(|k| (rec.leader[k].position.x, rec.leader[k].position.y))
        .collect();
    xy.series.push(Series {
        name: "virtual leader".into(),
        colour: RGBColor(150, 150, 150),
        width: 1,
        points: leader,
    });
    // Traffic ships in dark grey, each track ending at its last position.
    for (s, name) in rec.traffic_names.iter().enumerate() {
        let pts: Vec<(f64, f64)> = indices(rec.len())
            .into_iter()
            .map(|k| {
                (
                    rec.traffic_at(k, s).position.x,
                    rec.traffic_at(k, s).position.y,
                )
            })
            .collect();
        let grey = RGBColor(70, 70, 70);
        if let (Some(&a), Some(&e)) = (pts.first(), pts.last()) {
            xy.starts.push((a.0, a.1, grey));
            xy.ends.push((e.0, e.1, grey));
        }
        xy.series.push(Series {
            name: format!("{name} (traffic)"),
            colour: grey,
            width: 2,
            points: pts,
        });
    }
    cpa_segments(rec, &mut xy);
    xy.areas = rec
        .obstacles()
        .map(|(name, obstacle)| (name.to_string(), outline(obstacle)))
        .collect();
    let mut altitude = time_panel("UAV altitude", "altitude z (m)", Vec::new());
    for i in (0..n).filter(|&i| rec.is_uav[i]) {
        altitude
            .series
            .push(series(rec, i, 0, |k| rec.agent(k, i).z));
        let mut r = series(rec, i, 0, |k| rec.agent(k, i).z_ref);
        r.name = format!("{} reference", rec.names[i]);
        r.colour = RGBColor(150, 150, 150);
        r.width = 1;
        altitude.series.push(r);
    }
    // Without UAVs there is no altitude to show.
    let (cols, size, panels) = if altitude.series.is_empty() {
        (1, (1200, 800), vec![xy])
    } else {
        (2, (1600, 700), vec![xy, altitude])
    };
    figs.push(Figure {
        file: "trajectories",
        title: format!("Formation evolution ({label}) — Figs. 4/5"),
        cols,
        size,
        panels,
    });
}

/// An obstacle's boundary as a closed path (a circle by 72 chords).
pub(crate) fn outline(obstacle: &Obstacle) -> Vec<(f64, f64)> {
    match obstacle {
        Obstacle::Circle { centre, radius } => (0..=72)
            .map(|k| {
                let a = f64::from(k) * std::f64::consts::TAU / 72.0;
                (centre.x + radius * a.cos(), centre.y + radius * a.sin())
            })
            .collect(),
        Obstacle::Polygon { vertices } => vertices
            .iter()
            .chain(vertices.first())
            .map(|v| (v.x, v.y))
            .collect(),
    }
}

/// Each encounter's CPA as a segment between the two vessels at its time (one per pair and
/// CPA: the two ordered assessments of a pair share it).
fn cpa_segments(rec: &Recording, panel: &mut Panel) {
    let mut seen: Vec<(usize, usize, usize)> = Vec::new();
    for (own, other, a) in rec.assessments() {
        let k = rec
            .times
            .partition_point(|&t| t < a.cpa_t - 1e-9)
            .min(rec.len() - 1);
        let key = (own.min(other), own.max(other), k);
        if seen.contains(&key) {
            continue;
        }
        seen.push(key);
        let (p, q) = (rec.position(k, own), rec.position(k, other));
        panel.segments.push([(p.x, p.y), (q.x, q.y)]);
    }
    if !panel.segments.is_empty() {
        panel.segments_label = "CPA of each encounter".into();
    }
}

/// Fig. 6: position tracking errors; Fig. 7: velocity errors.
fn error_figures(rec: &Recording, label: &str, figs: &mut Vec<Figure>) {
    let n = rec.names.len();
    let all: Vec<usize> = (0..n).collect();
    for (file, what, unit, pick) in [
        (
            "position_errors",
            "Position tracking error x − x_l − δ",
            "m",
            0usize,
        ),
        ("velocity_errors", "Velocity error ẋ − ẋ_l", "m/s", 1),
    ] {
        let value = |k: usize, i: usize, c: usize| {
            let a = rec.agent(k, i);
            if pick == 0 {
                a.error[c]
            } else {
                a.velocity_error[c]
            }
        };
        let panels = ["x", "y"]
            .iter()
            .enumerate()
            .map(|(c, axis)| {
                time_panel(
                    &format!("{what}, {axis}"),
                    &format!("{axis} error ({unit})"),
                    all.iter()
                        .map(|&i| series(rec, i, 0, |k| value(k, i, c)))
                        .collect(),
                )
            })
            .collect();
        figs.push(Figure {
            file,
            title: format!("{what} ({label}) — Fig. {}", 6 + pick),
            cols: 1,
            size: (1200, 900),
            panels,
        });
    }
}

/// Figs. 8–9: surge force and yaw moment, whole run and after the initial step response.
fn effort_figures(rec: &Recording, label: &str, figs: &mut Vec<Figure>) {
    let first_after = |t: f64| rec.times.partition_point(|&s| s < t);
    let settle = first_after(5.0);
    for (file, what, unit, c, fig) in [
        ("surge_force", "Surge force τ_u", "N", 0usize, 8),
        ("yaw_torque", "Yaw moment τ_r", "N·m", 1, 9),
    ] {
        let lines = |from: usize| {
            rec.usvs
                .iter()
                .map(|&i| series(rec, i, from, |k| rec.agent(k, i).command.input[c]))
                .collect()
        };
        let panels = vec![
            time_panel(
                &format!("{what}, whole run"),
                &format!("{what} ({unit})"),
                lines(0),
            ),
            time_panel(
                &format!("{what}, t ≥ 5 s"),
                &format!("{what} ({unit})"),
                lines(settle),
            ),
        ];
        figs.push(Figure {
            file,
            title: format!("{what} of the USVs ({label}) — Fig. {fig}"),
            cols: 1,
            size: (1200, 900),
            panels,
        });
    }
}

/// Figs. 10–11: pairwise hand-point distances with the collision line 2r₁, and beside them
/// the clearance between the same pairs' hull footprints, with the contact line 0.
fn distance_figure(rec: &Recording, label: &str, figs: &mut Vec<Figure>) {
    let pairs = |value: &dyn Fn(usize, usize) -> f64| {
        rec.pairs
            .iter()
            .enumerate()
            .map(|(p, &(i, j))| Series {
                name: format!("{}–{}", rec.name(i), rec.name(j)),
                colour: PALETTE[p % PALETTE.len()],
                width: 2,
                points: time_points(rec, 0, |k| value(k, p)),
            })
            .collect()
    };
    // The paper's titles when there is no traffic.
    let between = if rec.traffic_names.is_empty() {
        "USVs"
    } else {
        "USVs and traffic ships"
    };
    let mut d = time_panel(
        &format!("Hand-point distance between {between}"),
        "distance (m)",
        pairs(&|k, p| rec.distance(k, p)),
    );
    d.hlines.push((
        rec.collision_distance,
        format!("collision distance 2r₁ = {} m", rec.collision_distance),
    ));
    let hull_title = if rec.traffic_names.is_empty() {
        "Clearance between the USVs' hulls".to_string()
    } else {
        format!("Clearance between the hulls of {between}")
    };
    let mut hulls = time_panel(
        &hull_title,
        "clearance (m)",
        pairs(&|k, p| rec.clearance_at(k, p)),
    );
    hulls.hlines.push((0.0, "hulls touch".into()));
    let mut panels = vec![d, hulls];
    if !rec.obstacle_clearances.is_empty() {
        let u = rec.usvs.len();
        let mut shore = time_panel(
            "Clearance between each USV's hull and the nearest obstacle",
            "clearance (m)",
            (0..u)
                .map(|k| {
                    let i = rec.usvs[k];
                    series(rec, i, 0, |s| rec.obstacle_clearances[s * u + k])
                })
                .collect(),
        );
        shore.hlines.push((0.0, "aground".into()));
        panels.push(shore);
    }
    let height = 550 * u32::try_from(panels.len()).unwrap_or(2);
    figs.push(Figure {
        file: "distances",
        title: format!("Distances between USVs ({label}) — Figs. 10/11"),
        cols: 1,
        size: (1200, height),
        panels,
    });
}

/// Fig. 12: ESO estimates against the true lumped disturbance, per agent and axis.
fn eso_figure(rec: &Recording, label: &str, figs: &mut Vec<Figure>) {
    let n = rec.names.len();
    let all: Vec<usize> = (0..n).collect();
    let mut eso = Vec::new();
    for &i in &all {
        for (c, axis) in ["x", "y"].iter().enumerate() {
            let mut truth = series(rec, i, 0, |k| rec.agent(k, i).lumped[c]);
            truth.name = format!("F_{axis} true");
            truth.colour = RGBColor(120, 120, 120);
            truth.width = 3;
            let mut est = series(rec, i, 0, |k| rec.agent(k, i).command.lumped_estimate[c]);
            est.name = format!("F̂_{axis} ESO");
            est.width = 1;
            eso.push(time_panel(
                &format!("{}: lumped F, {axis}", rec.names[i]),
                &format!("F_{axis} (m/s²)"),
                vec![truth, est],
            ));
        }
    }
    figs.push(Figure {
        file: "eso",
        title: format!("ESO estimates of the lumped dynamics ({label}) — Fig. 12"),
        cols: 2,
        size: (1400, 300 * n as u32 + 60),
        panels: eso,
    });
}
