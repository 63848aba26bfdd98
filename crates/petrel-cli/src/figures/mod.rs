//! Figures of a recorded run, as PNG and SVG, reproducing the paper's Figs. 4–12.

mod campaign;
mod run;

use petrel_sim::Recording;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

pub(crate) use campaign::{write_curve, write_histograms};
use run::figures;
pub(crate) use run::outline;

/// The figure font, DejaVu Sans (Bitstream Vera licence, `assets/LICENSE-DejaVu.txt`),
/// compiled into the binary so figures need no system font on any OS. `PETREL_FONT` names
/// another TTF file to use instead.
pub const EMBEDDED_FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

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
