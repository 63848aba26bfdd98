//! The figures of a campaign: a metric against a parameter (`petrel curve`) and the
//! histograms of a sweep.

use super::{Figure, PALETTE, Panel, Series, register_font, write_figure};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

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
    lines: &[(String, Vec<&crate::cmd::curve::Point>)],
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
        let finite = |f: fn(&crate::cmd::curve::Point) -> f64| -> Vec<(f64, f64)> {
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
        for f in [(|p| p.min) as fn(&crate::cmd::curve::Point) -> f64, |p| {
            p.max
        }] {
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

pub(super) struct Histogram {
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
