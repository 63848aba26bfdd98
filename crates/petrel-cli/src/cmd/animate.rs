//! `petrel animate`: an animated top view of a finished run, as a GIF (plotters' GIF
//! backend), from the run's directory: `scenario.toml` for the hulls, rings, obstacles and
//! ships, `timeseries.csv` for where everything was. Each frame shows the obstacles, every
//! agent's trail so far, each USV's hull turned by its heading with its rings r₁, r₂, r₃ round
//! the hand point, the UAVs, the traffic ships, the leader and a clock.

use crate::failure::failure;
use crate::{Failure, figures};
use petrel_core::Vec2;
use petrel_core::obstacle::Obstacle;
use petrel_sim::Scenario;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// `petrel animate`'s options.
#[derive(Debug, clap::Args)]
pub(crate) struct AnimateArgs {
    /// A run's output directory (`petrel run --out DIR`, without `--metrics-only`).
    run_dir: PathBuf,
    /// The GIF to write.
    #[arg(long)]
    out: PathBuf,
    /// Frames per second of the animation.
    #[arg(long, default_value_t = 10.0)]
    fps: f64,
    /// Simulated seconds per second of animation.
    #[arg(long, default_value_t = 4.0)]
    speed: f64,
    /// Width of a frame (pixels); the height follows the region the run covers, at the
    /// same scale on both axes.
    #[arg(long, default_value_t = 720)]
    width: u32,
}

impl AnimateArgs {
    /// The GIF written.
    pub(crate) fn out_path(&self) -> &Path {
        &self.out
    }
}

/// The columns of one moving thing in `timeseries.csv`.
struct Track {
    name: String,
    colour: RGBColor,
    x: usize,
    y: usize,
    heading: usize,
    /// A USV's hull: length, beam (m) and the hand point's distance ahead of the centre (m).
    hull: Option<(f64, f64, f64)>,
    /// A traffic ship's radius (m).
    ship: Option<f64>,
}

/// The run's time series: a header and the rows.
struct Series {
    rows: Vec<Vec<f64>>,
    time: usize,
    leader: (usize, usize),
}

fn read_series(path: &Path) -> Result<(Vec<String>, Series), Failure> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        Failure::usage(format!(
            "cannot read {}: {e} (animate needs a run written without --metrics-only)",
            path.display()
        ))
    })?;
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .ok_or_else(|| Failure::usage(format!("{} is empty", path.display())))?
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .enumerate()
        .map(|(k, line)| {
            let row: Vec<f64> = line
                .split(',')
                .map(|v| v.parse().unwrap_or(f64::NAN))
                .collect();
            if row.len() == header.len() {
                Ok(row)
            } else {
                Err(Failure::usage(format!(
                    "{} line {}: {} values under a header of {}",
                    path.display(),
                    k + 2,
                    row.len(),
                    header.len()
                )))
            }
        })
        .collect::<Result<Vec<_>, _>>()?;
    let column = |name: &str| column(&header, name);
    let series = Series {
        time: column("t_s")?,
        leader: (column("leader_x_m")?, column("leader_y_m")?),
        rows,
    };
    if series.rows.is_empty() {
        return Err(Failure::usage(format!("{} has no samples", path.display())));
    }
    Ok((header, series))
}

/// The index of `timeseries.csv`'s column `name`.
fn column(header: &[String], name: &str) -> Result<usize, Failure> {
    header
        .iter()
        .position(|h| h == name)
        .ok_or_else(|| Failure::usage(format!("timeseries.csv has no column {name}")))
}

/// Every agent and traffic ship, and its columns.
fn tracks(scenario: &Scenario, header: &[String]) -> Result<Vec<Track>, Failure> {
    let column = |name: &str| column(header, name);
    let mut out = Vec::new();
    let mut usv = 0;
    for a in scenario.agents() {
        let n = a.name();
        let colour = if a.is_uav() {
            figures::UAV_COLOUR
        } else {
            usv += 1;
            figures::PALETTE[(usv - 1) % figures::PALETTE.len()]
        };
        out.push(Track {
            name: n.to_string(),
            colour,
            x: column(&format!("{n}_x_m"))?,
            y: column(&format!("{n}_y_m"))?,
            heading: column(&format!("{n}_heading_rad"))?,
            hull: a.hull().map(|(h, l)| (h.length, h.beam, l)),
            ship: None,
        });
    }
    for ship in scenario.traffic() {
        let n = &ship.name;
        out.push(Track {
            name: n.clone(),
            colour: RGBColor(90, 90, 90),
            x: column(&format!("{n}_x_m"))?,
            y: column(&format!("{n}_y_m"))?,
            heading: column(&format!("{n}_heading_rad"))?,
            hull: None,
            ship: Some(ship.radius),
        });
    }
    Ok(out)
}

/// Writes the animation; returns the number of frames.
pub(crate) fn animate(args: &AnimateArgs) -> Result<usize, Failure> {
    if !(args.fps > 0.0 && args.fps.is_finite() && args.fps <= 100.0) {
        return Err(Failure::usage(format!(
            "--fps must lie in (0, 100], got {}",
            args.fps
        )));
    }
    if !(args.speed > 0.0 && args.speed.is_finite()) {
        return Err(Failure::usage(format!(
            "--speed must be positive and finite, got {}",
            args.speed
        )));
    }
    if !(64..=4096).contains(&args.width) {
        return Err(Failure::usage(format!(
            "--width must lie in [64, 4096] pixels, got {}",
            args.width
        )));
    }
    let scenario = Scenario::load(&args.run_dir.join("scenario.toml"))?;
    let (header, series) = read_series(&args.run_dir.join("timeseries.csv"))?;
    let tracks = tracks(&scenario, &header)?;
    let obstacles: Vec<Obstacle> = scenario.obstacles().into_iter().map(|(_, o)| o).collect();
    let p = scenario.avoidance_params();
    let rings = [p.r1, p.r2, p.r3];
    let (lo, hi) = extent(&series, &tracks, &obstacles, p.r3);
    let (width, height, bounds) = frame_size(args.width, lo, hi);
    // The sample shown in each frame: the last one at or before the frame's time.
    let times: Vec<f64> = series.rows.iter().map(|r| r[series.time]).collect();
    let end = *times.last().unwrap_or(&0.0);
    let step = args.speed / args.fps;
    let frames = (end / step).floor() as usize + 1;
    figures::register_font().map_err(failure)?;
    let delay = (100.0 / args.fps).round() as u32 * 10;
    let tmp = args.out.with_extension("partial.gif");
    let io = |e: String| failure(format!("cannot write {}: {e}", args.out.display()));
    {
        let root = BitMapBackend::gif(&tmp, (width, height), delay)
            .map_err(|e| io(e.to_string()))?
            .into_drawing_area();
        let mut k = 0;
        for f in 0..frames {
            let t = f as f64 * step;
            while k + 1 < times.len() && times[k + 1] <= t + 1e-9 {
                k += 1;
            }
            let frame = Frame {
                series: &series,
                tracks: &tracks,
                obstacles: &obstacles,
                rings,
                k,
                title: scenario.name(),
            };
            draw_frame(&root, &frame, bounds).map_err(|e| io(e.to_string()))?;
            root.present().map_err(|e| io(e.to_string()))?;
        }
    }
    std::fs::rename(&tmp, &args.out).map_err(|e| io(e.to_string()))?;
    Ok(frames)
}

/// The corners (m) of the region that holds every trajectory, obstacle and ring.
fn extent(series: &Series, tracks: &[Track], obstacles: &[Obstacle], r3: f64) -> (Vec2, Vec2) {
    let (mut lo, mut hi) = (Vec2::repeat(f64::INFINITY), Vec2::repeat(f64::NEG_INFINITY));
    let mut add = |p: Vec2, r: f64| {
        if p.iter().all(|c| c.is_finite()) {
            lo = lo.inf(&(p - Vec2::repeat(r)));
            hi = hi.sup(&(p + Vec2::repeat(r)));
        }
    };
    for row in &series.rows {
        add(Vec2::new(row[series.leader.0], row[series.leader.1]), 0.5);
        for t in tracks {
            add(Vec2::new(row[t.x], row[t.y]), t.ship.unwrap_or(r3));
        }
    }
    for o in obstacles {
        match o {
            Obstacle::Circle { centre, radius } => add(*centre, *radius),
            Obstacle::Polygon { vertices } => vertices.iter().for_each(|v| add(*v, 0.0)),
        }
    }
    (lo, hi)
}

/// The frame's size (pixels) for `width`, its height from the region's shape (between 0.4
/// and 1.5 widths, plus the caption and axes), and the region grown on its short side so
/// both axes have one scale: (x range, y range) in metres.
fn frame_size(width: u32, lo: Vec2, hi: Vec2) -> (u32, u32, Bounds) {
    let margin = 1.0;
    let (lo, hi) = (lo - Vec2::repeat(margin), hi + Vec2::repeat(margin));
    let span = (hi - lo).sup(&Vec2::repeat(2.0));
    // The plot area: the frame less the axes (44 px) and the caption (40 px).
    let plot_w = f64::from(width) - 52.0;
    let plot_h = (plot_w * span.y / span.x).clamp(0.4 * plot_w, 1.5 * plot_w);
    let height = (plot_h + 76.0).round() as u32;
    let scale = (span.x / plot_w).max(span.y / plot_h);
    let centre = (lo + hi) / 2.0;
    let (hx, hy) = (scale * plot_w / 2.0, scale * plot_h / 2.0);
    (
        width,
        height,
        (
            (centre.x - hx, centre.x + hx),
            (centre.y - hy, centre.y + hy),
        ),
    )
}

/// A frame's (x range, y range) in metres.
type Bounds = ((f64, f64), (f64, f64));

/// One frame's inputs: everything up to sample `k`.
struct Frame<'a> {
    series: &'a Series,
    tracks: &'a [Track],
    obstacles: &'a [Obstacle],
    rings: [f64; 3],
    k: usize,
    title: &'a str,
}

fn draw_frame<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    frame: &Frame<'_>,
    ((x0, x1), (y0, y1)): Bounds,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let row = &frame.series.rows[frame.k];
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(root)
        .caption(
            format!("{}   t = {:5.1} s", frame.title, row[frame.series.time]),
            ("sans-serif", 18),
        )
        .margin(8)
        .x_label_area_size(28)
        .y_label_area_size(36)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc("x (m)")
        .y_desc("y (m)")
        .label_style(("sans-serif", 11))
        .light_line_style(WHITE)
        .bold_line_style(RGBColor(235, 235, 235))
        .draw()?;
    let sand = RGBColor(230, 210, 160);
    for o in frame.obstacles {
        chart.draw_series(std::iter::once(Polygon::new(
            figures::outline(o),
            sand.filled(),
        )))?;
    }
    // Trails: every sample so far, thinned to at most 400 points.
    let stride = (frame.k / 400).max(1);
    for t in frame.tracks {
        let trail = (0..=frame.k)
            .step_by(stride)
            .chain(std::iter::once(frame.k))
            .map(|j| (frame.series.rows[j][t.x], frame.series.rows[j][t.y]));
        chart.draw_series(LineSeries::new(trail, t.colour.mix(0.5).stroke_width(1)))?;
    }
    let (lx, ly) = frame.series.leader;
    chart.draw_series(std::iter::once(Cross::new(
        (row[lx], row[ly]),
        5,
        BLACK.stroke_width(2),
    )))?;
    for t in frame.tracks {
        let p = Vec2::new(row[t.x], row[t.y]);
        let heading = row[t.heading];
        let bow = Vec2::new(heading.cos(), heading.sin());
        let side = Vec2::new(-bow.y, bow.x);
        let at = |v: Vec2| (v.x, v.y);
        if let Some((length, beam, l)) = t.hull {
            // Rings as paths: a circle's radius is in metres, not pixels.
            for (r, shade) in frame.rings.iter().zip([0.9, 0.6, 0.35]) {
                let ring = (0..=36).map(|k| {
                    let a = std::f64::consts::TAU * f64::from(k) / 36.0;
                    at(p + Vec2::new(a.cos(), a.sin()) * *r)
                });
                chart.draw_series(LineSeries::new(ring, t.colour.mix(shade)))?;
            }
            let c = p - bow * l;
            let corners = [
                c + bow * (length / 2.0) + side * (beam / 2.0),
                c + bow * (length / 2.0) - side * (beam / 2.0),
                c - bow * (length / 2.0) - side * (beam / 2.0),
                c - bow * (length / 2.0) + side * (beam / 2.0),
            ];
            chart.draw_series(std::iter::once(Polygon::new(
                corners.iter().map(|v| at(*v)).collect::<Vec<_>>(),
                t.colour.filled(),
            )))?;
            chart.draw_series(std::iter::once(PathElement::new(
                vec![at(p), at(p + bow * 0.6)],
                BLACK.stroke_width(2),
            )))?;
        } else if let Some(radius) = t.ship {
            let outline = (0..=36).map(|k| {
                let a = std::f64::consts::TAU * f64::from(k) / 36.0;
                at(p + Vec2::new(a.cos(), a.sin()) * radius)
            });
            chart.draw_series(std::iter::once(Polygon::new(
                outline.collect::<Vec<_>>(),
                t.colour.mix(0.6).filled(),
            )))?;
            chart.draw_series(std::iter::once(PathElement::new(
                vec![at(p), at(p + bow * (radius + 0.5))],
                BLACK.stroke_width(2),
            )))?;
        } else {
            chart.draw_series(std::iter::once(TriangleMarker::new(
                at(p),
                7,
                t.colour.filled(),
            )))?;
        }
        chart.draw_series(std::iter::once(Text::new(
            t.name.clone(),
            at(p + Vec2::new(0.3, 0.3)),
            ("sans-serif", 12),
        )))?;
    }
    Ok(())
}
