//! Figures of a recorded run, as PNG and SVG, reproducing the paper's Figs. 4–12.

use petrel_core::obstacle::Obstacle;
use petrel_sim::Recording;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// The figure font, DejaVu Sans (Bitstream Vera licence, `assets/LICENSE-DejaVu.txt`),
/// compiled into the binary so figures need no system font on any OS. `PETREL_FONT` names
/// another TTF file to use instead.
pub const EMBEDDED_FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// Colour of the UAV's lines.
pub(crate) const UAV_COLOUR: RGBColor = RGBColor(20, 20, 20);
/// USV colours, in agent order.
pub(crate) const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];
/// At most this many points per plotted series (the CSV keeps every sample).
const MAX_POINTS: usize = 2000;

/// Registers the figure font once: the file `PETREL_FONT` names, else [`EMBEDDED_FONT`].
/// Plotters draws text only with a registered font here.
///
/// # Errors
/// When `PETREL_FONT` names a file that cannot be read or parsed; the message names the file.
pub fn register_font() -> Result<(), String> {
    static DONE: std::sync::OnceLock<Result<(), String>> = std::sync::OnceLock::new();
    DONE.get_or_init(|| {
        let (bytes, origin): (&'static [u8], String) = match std::env::var_os("PETREL_FONT") {
            Some(path) => {
                let path = PathBuf::from(path);
                let bytes = std::fs::read(&path).map_err(|e| {
                    format!(
                        "cannot read the figure font PETREL_FONT={}: {e}",
                        path.display()
                    )
                })?;
                (
                    Box::leak(bytes.into_boxed_slice()),
                    format!("PETREL_FONT={}", path.display()),
                )
            }
            None => (EMBEDDED_FONT, "the embedded DejaVu Sans".into()),
        };
        plotters::style::register_font("sans-serif", FontStyle::Normal, bytes)
            .map_err(|_| format!("{origin} is not a usable TTF font"))
    })
    .clone()
}

struct Series {
    name: String,
    colour: RGBColor,
    width: u32,
    points: Vec<(f64, f64)>,
}

#[derive(Default)]
struct Panel {
    title: String,
    x_label: String,
    y_label: String,
    series: Vec<Series>,
    /// Horizontal reference lines (value, label).
    hlines: Vec<(f64, String)>,
    /// Start (circle) and end (cross) markers: (x, y, colour).
    starts: Vec<(f64, f64, RGBColor)>,
    ends: Vec<(f64, f64, RGBColor)>,
    /// Filled outlines (obstacles), with their names.
    areas: Vec<(String, Vec<(f64, f64)>)>,
    /// Segments under one legend entry (the CPA of each encounter).
    segments: Vec<[(f64, f64); 2]>,
    segments_label: String,
    /// Same scale on both axes (trajectories).
    equal: bool,
    /// The legend in the upper left corner rather than the upper right.
    legend_left: bool,
}

struct Figure {
    file: &'static str,
    title: String,
    cols: usize,
    size: (u32, u32),
    panels: Vec<Panel>,
}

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
fn figures(rec: &Recording, label: &str) -> Vec<Figure> {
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

/// Writes every figure of `rec` into `dir` as `NAME.png` and `NAME.svg`, each through a
/// temporary file renamed when complete, stopping before the next figure once `stop` is set.
/// Returns the files written.
///
/// # Errors
/// Font, drawing or I/O failures, naming the file.
pub fn write_all(
    rec: &Recording,
    dir: &Path,
    label: &str,
    stop: &std::sync::atomic::AtomicBool,
) -> Result<Vec<PathBuf>, String> {
    register_font()?;
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let mut written = Vec::new();
    for fig in figures(rec, label) {
        if stop.load(std::sync::atomic::Ordering::Relaxed) {
            break;
        }
        written.extend(write_figure(&fig, dir)?);
    }
    Ok(written)
}

/// Draws `fig` as `FILE.png` and `FILE.svg` in `dir`, each through a temporary file renamed
/// when complete; returns the two paths.
fn write_figure(fig: &Figure, dir: &Path) -> Result<Vec<PathBuf>, String> {
    let mut written = Vec::with_capacity(2);
    for ext in ["png", "svg"] {
        let final_path = dir.join(format!("{}.{ext}", fig.file));
        let tmp = dir.join(format!(".{}.partial.{ext}", fig.file));
        phase!("drawing {}", final_path.display());
        let result = if ext == "png" {
            draw(&BitMapBackend::new(&tmp, fig.size).into_drawing_area(), fig)
        } else {
            draw(&SVGBackend::new(&tmp, fig.size).into_drawing_area(), fig)
        };
        result.map_err(|e| format!("drawing {}: {e}", final_path.display()))?;
        std::fs::rename(&tmp, &final_path)
            .map_err(|e| format!("cannot write {}: {e}", final_path.display()))?;
        written.push(final_path);
    }
    Ok(written)
}

fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, fig: &Figure) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |err: DrawingAreaErrorKind<DB::ErrorType>| err.to_string();
    root.fill(&WHITE).map_err(e)?;
    let root = root.titled(&fig.title, ("sans-serif", 26)).map_err(e)?;
    let rows = fig.panels.len().div_ceil(fig.cols);
    let areas = root.split_evenly((rows, fig.cols));
    for (panel, area) in fig.panels.iter().zip(areas.iter()) {
        draw_panel(area, panel).map_err(e)?;
    }
    root.present().map_err(e)
}

fn bounds(panel: &Panel) -> ((f64, f64), (f64, f64)) {
    let mut x = (f64::INFINITY, f64::NEG_INFINITY);
    let mut y = (f64::INFINITY, f64::NEG_INFINITY);
    let outlines = panel.areas.iter().flat_map(|(_, points)| points);
    for &(a, b) in panel.series.iter().flat_map(|s| &s.points).chain(outlines) {
        if a.is_finite() && b.is_finite() {
            x = (x.0.min(a), x.1.max(a));
            y = (y.0.min(b), y.1.max(b));
        }
    }
    for (v, _) in &panel.hlines {
        y = (y.0.min(*v), y.1.max(*v));
    }
    if !x.0.is_finite() {
        return ((0.0, 1.0), (0.0, 1.0));
    }
    let pad = |(lo, hi): (f64, f64), frac: f64| {
        let span = (hi - lo).max(1e-9);
        (lo - frac * span, hi + frac * span)
    };
    let (mut x, mut y) = (pad(x, 0.02), pad(y, 0.08));
    if panel.equal {
        // Grow the shorter span so one metre is the same length on both axes (roughly: the
        // panels are wider than tall by the figure's aspect).
        let (sx, sy) = (x.1 - x.0, (y.1 - y.0) * 1.6);
        if sx > sy {
            let grow = (sx - sy) / 1.6 / 2.0;
            y = (y.0 - grow, y.1 + grow);
        } else {
            let grow = (sy - sx) / 2.0;
            x = (x.0 - grow, x.1 + grow);
        }
    }
    (x, y)
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let ((x0, x1), (y0, y1)) = bounds(panel);
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str())
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()?;
    // Obstacles first, under the tracks, in sand with a dark outline; one legend entry.
    let (sand, shore) = (RGBColor(230, 210, 160), RGBColor(120, 90, 40));
    for (k, (_, points)) in panel.areas.iter().enumerate() {
        chart.draw_series(std::iter::once(Polygon::new(points.clone(), sand.filled())))?;
        let line = chart.draw_series(LineSeries::new(
            points.iter().copied(),
            shore.stroke_width(2),
        ))?;
        if k == 0 {
            line.label("obstacles")
                .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 20, y + 5)], sand.filled()));
        }
    }
    for (v, label) in &panel.hlines {
        let red = RGBColor(200, 0, 0);
        chart
            .draw_series(LineSeries::new([(x0, *v), (x1, *v)], red.stroke_width(2)))?
            .label(label.as_str())
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], red.stroke_width(2)));
    }
    for s in &panel.series {
        let c = s.colour;
        let w = s.width;
        let line =
            chart.draw_series(LineSeries::new(s.points.iter().copied(), c.stroke_width(w)))?;
        // A series without a name has no legend entry.
        if !s.name.is_empty() {
            line.label(s.name.as_str()).legend(move |(x, y)| {
                PathElement::new([(x, y), (x + 20, y)], c.stroke_width(w.max(2)))
            });
        }
    }
    if !panel.segments.is_empty() {
        // Magenta, apart from the palette and the red reference lines.
        let magenta = RGBColor(210, 0, 210);
        chart
            .draw_series(
                panel
                    .segments
                    .iter()
                    .map(|&[a, b]| PathElement::new([a, b], magenta.stroke_width(2))),
            )?
            .label(panel.segments_label.as_str())
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], magenta.stroke_width(2)));
        chart.draw_series(
            panel
                .segments
                .iter()
                .flatten()
                .map(|&(x, y)| Circle::new((x, y), 3, magenta.filled())),
        )?;
    }
    chart.draw_series(
        panel
            .starts
            .iter()
            .map(|&(x, y, c)| Circle::new((x, y), 5, c.filled())),
    )?;
    chart.draw_series(
        panel
            .ends
            .iter()
            .map(|&(x, y, c)| Cross::new((x, y), 6, c.stroke_width(2))),
    )?;
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(180, 180, 180))
        .label_font(("sans-serif", 14))
        .position(if panel.legend_left {
            SeriesLabelPosition::UpperLeft
        } else {
            SeriesLabelPosition::UpperRight
        })
        .draw()?;
    Ok(())
}

/// A curve (`petrel curve`): for each line, its mean against x, thick, and the smallest and
/// largest run at each point, thin, in a lighter shade of it. Written as `curve.{png,svg}` in `dir`.
///
/// # Errors
/// Font, drawing or I/O failures, naming the file.
pub fn write_curve(
    dir: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    lines: &[(String, Vec<&crate::curve::Point>)],
) -> Result<(), String> {
    register_font()?;
    let mut panel = Panel {
        title: String::new(),
        x_label: x_label.to_string(),
        y_label: y_label.to_string(),
        legend_left: true,
        ..Panel::default()
    };
    for (k, (name, points)) in lines.iter().enumerate() {
        let colour = PALETTE[k % PALETTE.len()];
        // Halfway to white.
        let half = |c: u8| c.midpoint(u8::MAX);
        let lighter = RGBColor(half(colour.0), half(colour.1), half(colour.2));
        let finite = |f: fn(&crate::curve::Point) -> f64| -> Vec<(f64, f64)> {
            points
                .iter()
                .map(|p| (p.x, f(p)))
                .filter(|(_, y)| y.is_finite())
                .collect()
        };
        panel.series.push(Series {
            name: format!("{name} (mean; thin: smallest and largest run)"),
            colour,
            width: 3,
            points: finite(|p| p.mean),
        });
        for f in [(|p| p.min) as fn(&crate::curve::Point) -> f64, |p| p.max] {
            panel.series.push(Series {
                name: String::new(),
                colour: lighter,
                width: 1,
                points: finite(f),
            });
        }
    }
    let fig = Figure {
        file: "curve",
        title: title.to_string(),
        cols: 1,
        size: (1100, 700),
        panels: vec![panel],
    };
    write_figure(&fig, dir)?;
    Ok(())
}

/// Histograms of a campaign: the smallest USV distance and the largest tracking error per
/// run, as `min_distance.{png,svg}` and `tracking_error.{png,svg}` in `dir`.
///
/// # Errors
/// Font, drawing or I/O failures, naming the file.
pub fn write_histograms(rows: &[petrel_sim::sweep::RunRow], dir: &Path) -> Result<(), String> {
    register_font()?;
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let ok: Vec<&petrel_sim::sweep::RunRow> = rows
        .iter()
        .filter(|r| r.status == petrel_sim::sweep::RunStatus::Ok)
        .collect();
    let hist = |file: &'static str,
                title: &str,
                x_label: &str,
                values: Vec<f64>,
                line: Option<(f64, String)>|
     -> Result<(), String> {
        let values: Vec<f64> = values.into_iter().filter(|v| v.is_finite()).collect();
        let (lo, hi) = values
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        let (lo, hi) = if values.is_empty() {
            (0.0, 1.0)
        } else if hi > lo {
            (lo, hi)
        } else {
            (lo - 0.5, hi + 0.5)
        };
        let bins = 30usize;
        let width = (hi - lo) / bins as f64;
        let mut counts = vec![0usize; bins];
        for v in &values {
            counts[(((v - lo) / width) as usize).min(bins - 1)] += 1;
        }
        let fig = Histogram {
            title: format!("{title} ({} runs)", values.len()),
            x_label: x_label.to_string(),
            lo,
            width,
            counts,
            line,
        };
        for ext in ["png", "svg"] {
            let final_path = dir.join(format!("{file}.{ext}"));
            let tmp = dir.join(format!(".{file}.partial.{ext}"));
            let result = if ext == "png" {
                draw_histogram(
                    &BitMapBackend::new(&tmp, (1000, 600)).into_drawing_area(),
                    &fig,
                )
            } else {
                draw_histogram(
                    &SVGBackend::new(&tmp, (1000, 600)).into_drawing_area(),
                    &fig,
                )
            };
            result.map_err(|e| format!("drawing {}: {e}", final_path.display()))?;
            std::fs::rename(&tmp, &final_path)
                .map_err(|e| format!("cannot write {}: {e}", final_path.display()))?;
        }
        Ok(())
    };
    hist(
        "min_distance",
        "Smallest USV distance per run",
        "smallest hand-point distance (m)",
        ok.iter().map(|r| r.min_distance_m).collect(),
        Some((1.0, "collision distance 2r₁".into())),
    )?;
    hist(
        "tracking_error",
        "Largest tracking error over the last 10 s per run",
        "tracking error (m)",
        ok.iter().map(|r| r.tracking_error_max_m).collect(),
        None,
    )
}

struct Histogram {
    title: String,
    x_label: String,
    lo: f64,
    width: f64,
    counts: Vec<usize>,
    line: Option<(f64, String)>,
}

fn draw_histogram<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    h: &Histogram,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |err: DrawingAreaErrorKind<DB::ErrorType>| err.to_string();
    root.fill(&WHITE).map_err(e)?;
    let top = h.counts.iter().copied().max().unwrap_or(1).max(1) as f64 * 1.1;
    let hi = h.lo + h.width * h.counts.len() as f64;
    let (x0, x1) = match &h.line {
        Some((v, _)) => (h.lo.min(*v) - h.width, hi.max(*v) + h.width),
        None => (h.lo - h.width, hi + h.width),
    };
    let mut chart = ChartBuilder::on(root)
        .caption(&h.title, ("sans-serif", 22))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..x1, 0.0..top)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc(h.x_label.as_str())
        .y_desc("runs")
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16))
        .draw()
        .map_err(e)?;
    let blue = RGBColor(31, 119, 180);
    chart
        .draw_series(h.counts.iter().enumerate().map(|(k, &c)| {
            let a = h.lo + h.width * k as f64;
            Rectangle::new([(a, 0.0), (a + h.width, c as f64)], blue.mix(0.7).filled())
        }))
        .map_err(e)?;
    if let Some((v, label)) = &h.line {
        let red = RGBColor(200, 0, 0);
        chart
            .draw_series(LineSeries::new([(*v, 0.0), (*v, top)], red.stroke_width(2)))
            .map_err(e)?
            .label(label.as_str())
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], red.stroke_width(2)));
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .label_font(("sans-serif", 14))
            .draw()
            .map_err(e)?;
    }
    root.present().map_err(e)
}
