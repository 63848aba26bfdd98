//! `petrel curve`: a metric against one parameter set to given values, a few seeds a point,
//! one line per value of a second parameter (`docs/communication.md` has the radio's).
//!
//! Each point is a small campaign ([`petrel_sim::sweep::sweep`]): runs 0..seeds of the same
//! campaign seed, so every point sees the same start jitter and the same per-run seeds (common
//! random numbers: the curves differ by the parameter, not by the draws). The directory gets
//! `curve.csv` (one row per run), `curve.json` (per point: runs, mean, smallest and largest)
//! and `curve.{png,svg}`.

use crate::failure::failure;
use crate::{Failure, figures, write_atomic};
use petrel_sim::sweep::{self, RunRow, RunStatus, SweepSpec};
use serde::Serialize;
use std::fmt::Write as _;
use std::io::Write;
use std::path::{Path, PathBuf};

/// A parameter and the values it takes: `PATH=V1,V2,…`, each value a TOML literal (`0.25`,
/// `true`, `"cbf"`); `PATH=LOW..HIGH:N` for N evenly spaced numbers.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Axis {
    path: String,
    values: Vec<toml::Value>,
}

impl std::str::FromStr for Axis {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let bad = |why: &str| format!("{s:?}: {why}; give PATH=V1,V2,... or PATH=LOW..HIGH:N");
        let (path, list) = s.split_once('=').ok_or_else(|| bad("no ="))?;
        let path = path.trim().to_string();
        if path.is_empty() {
            return Err(bad("no path"));
        }
        let values = if let Some((range, n)) = list.split_once(':') {
            let (lo, hi) = range.split_once("..").ok_or_else(|| bad("no .."))?;
            let number = |t: &str| t.trim().parse::<f64>().ok().filter(|x| x.is_finite());
            let (lo, hi) = number(lo)
                .zip(number(hi))
                .ok_or_else(|| bad("not numbers"))?;
            let n: usize = n.trim().parse().map_err(|_| bad("N is not a count"))?;
            if n < 2 || lo >= hi {
                return Err(bad("N must be at least 2 and LOW below HIGH"));
            }
            (0..n)
                .map(|k| toml::Value::Float(lo + (hi - lo) * k as f64 / (n - 1) as f64))
                .collect()
        } else {
            list.split(',')
                .map(|v| {
                    toml::from_str::<toml::Table>(&format!("v = {}", v.trim()))
                        .ok()
                        .and_then(|mut t| t.remove("v"))
                        .ok_or_else(|| bad(&format!("{:?} is not a TOML value", v.trim())))
                })
                .collect::<Result<_, _>>()?
        };
        Ok(Self { path, values })
    }
}

/// What a curve plots per run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum Metric {
    /// The largest tracking error over the last 10 s, over all agents (m).
    TrackingError,
    /// The smallest distance between USV hand points (m).
    MinDistance,
}

impl Metric {
    fn of(self, row: &RunRow) -> f64 {
        match self {
            Self::TrackingError => row.tracking_error_max_m,
            Self::MinDistance => row.min_distance_m,
        }
    }

    fn column(self) -> &'static str {
        match self {
            Self::TrackingError => "tracking_error_max_m",
            Self::MinDistance => "min_distance_m",
        }
    }

    /// The y axis: what, and its unit.
    fn label(self) -> &'static str {
        match self {
            Self::TrackingError => "tracking error over the last 10 s, worst agent (m)",
            Self::MinDistance => "smallest USV distance (m)",
        }
    }

    /// The title's name of it.
    fn short(self) -> &'static str {
        match self {
            Self::TrackingError => "Tracking error",
            Self::MinDistance => "Smallest USV distance",
        }
    }
}

/// One point of one line: its runs' metric, over the runs that ran to the end.
#[derive(Debug, Clone, Serialize)]
pub(crate) struct Point {
    /// The line's value of the second parameter (absent without one).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub series: Option<String>,
    /// The parameter's value.
    pub x: f64,
    /// Runs at the point, and those that ran to the end.
    pub runs: usize,
    pub completed: usize,
    /// Mean, smallest and largest metric over the completed runs (NaN → null when none).
    pub mean: f64,
    pub min: f64,
    pub max: f64,
}

/// `petrel curve`'s options.
#[derive(Debug, clap::Args)]
pub(crate) struct CurveArgs {
    /// The scenario file (TOML).
    scenario: PathBuf,
    /// The parameter on the x axis and its values: PATH=V1,V2,... or PATH=LOW..HIGH:N
    /// (N evenly spaced), e.g. communication.loss=0..0.5:6.
    #[arg(long)]
    x: Axis,
    /// A parameter with one line per value, e.g. communication.extrapolate=false,true.
    #[arg(long)]
    series: Option<Axis>,
    /// What is plotted per run.
    #[arg(long, value_enum, default_value = "tracking-error")]
    metric: Metric,
    /// Runs per point, each with its own start jitter and seeds.
    #[arg(long, default_value_t = 5)]
    seeds: usize,
    /// Campaign seed: the same for every point.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Start-position jitter J (m), as for sweep.
    #[arg(long, default_value_t = 0.3)]
    jitter: f64,
    /// USV heading jitter (degrees), as for sweep.
    #[arg(long, default_value_t = 10.0)]
    heading_jitter: f64,
    /// Worker threads (0: every core).
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// Output directory.
    #[arg(long)]
    out: PathBuf,
}

fn text(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// Runs every point and writes the curve's files into `spec.out`.
pub(crate) fn curve(spec: &CurveArgs) -> Result<(), Failure> {
    let (path, out) = (&spec.scenario, &spec.out);
    if spec.seeds == 0 {
        return Err(Failure::usage("--seeds must be at least 1".into()));
    }
    let base_text = std::fs::read_to_string(path)
        .map_err(|e| failure(format!("cannot read {}: {e}", path.display())))?;
    petrel_sim::Scenario::parse(&base_text)?;
    let base: toml::Value =
        toml::from_str(&base_text).map_err(|e| failure(format!("{}: {e}", path.display())))?;
    let x: Vec<f64> = (spec.x.values.iter())
        .map(|v| v.as_float().or_else(|| v.as_integer().map(|i| i as f64)))
        .collect::<Option<_>>()
        .ok_or_else(|| {
            Failure::usage(format!("--x {}: the values must be numbers", spec.x.path))
        })?;
    let lines: Vec<Option<&toml::Value>> = match &spec.series {
        Some(s) => s.values.iter().map(Some).collect(),
        None => vec![None],
    };
    let campaign = SweepSpec {
        runs: spec.seeds,
        seed: spec.seed,
        vary: Vec::new(),
        jitter: spec.jitter,
        heading_jitter_deg: spec.heading_jitter,
    };
    let mut csv = format!(
        "{},{}run,seed,status,{}\n",
        spec.x.path,
        spec.series
            .as_ref()
            .map_or(String::new(), |s| format!("{},", s.path)),
        spec.metric.column()
    );
    let mut points = Vec::new();
    for line in &lines {
        let scenario = match (line, &spec.series) {
            (Some(value), Some(axis)) => sweep::with_field(&base, &axis.path, value)?,
            _ => base.clone(),
        };
        for (value, &xv) in spec.x.values.iter().zip(&x) {
            let point = sweep::with_field(&scenario, &spec.x.path, value)?;
            let point_text = toml::to_string(&point).map_err(|e| failure(e.to_string()))?;
            phase!(
                "{} = {}{}: {} runs",
                spec.x.path,
                text(value),
                line.map_or(String::new(), |l| format!(", {}", text(l))),
                spec.seeds
            );
            let rows = sweep::sweep(&point_text, &campaign, None, spec.threads, &|_, _| {})?;
            // The values are set, not drawn: an invalid run means an invalid value.
            if let Some(r) = rows.iter().find(|r| r.status == RunStatus::Invalid) {
                return Err(Failure::usage(format!(
                    "{} = {}{}: {}",
                    spec.x.path,
                    text(value),
                    line.map_or(String::new(), |l| format!(" with {}", text(l))),
                    r.note
                )));
            }
            let label = line.map(text);
            for r in &rows {
                let _ = writeln!(
                    csv,
                    "{xv},{}{},{},{},{}",
                    label.as_ref().map_or(String::new(), |l| format!("{l},")),
                    r.run,
                    r.seed,
                    r.status.name(),
                    spec.metric.of(r)
                );
            }
            points.push(point_of(label, xv, &rows, spec.metric));
        }
    }
    write_files(out, &csv, &points, spec)
}

fn point_of(series: Option<String>, x: f64, rows: &[RunRow], metric: Metric) -> Point {
    let values: Vec<f64> = rows
        .iter()
        .filter(|r| r.status == RunStatus::Ok)
        .map(|r| metric.of(r))
        .filter(|v| v.is_finite())
        .collect();
    let n = values.len();
    Point {
        series,
        x,
        runs: rows.len(),
        completed: n,
        mean: values.iter().sum::<f64>() / n as f64,
        min: values.iter().copied().fold(f64::NAN, f64::min),
        max: values.iter().copied().fold(f64::NAN, f64::max),
    }
}

fn write_files(out: &Path, csv: &str, points: &[Point], spec: &CurveArgs) -> Result<(), Failure> {
    let io = |e: std::io::Error| failure(format!("cannot write into {}: {e}", out.display()));
    std::fs::create_dir_all(out).map_err(io)?;
    write_atomic(&out.join("curve.csv"), |w| w.write_all(csv.as_bytes()))?;
    let json = serde_json::to_string_pretty(&points).map_err(|e| failure(e.to_string()))?;
    write_atomic(&out.join("curve.json"), |w| w.write_all(json.as_bytes()))?;
    let lines: Vec<(String, Vec<&Point>)> = match &spec.series {
        Some(axis) => axis
            .values
            .iter()
            .map(|v| {
                let name = text(v);
                let own = points
                    .iter()
                    .filter(|p| p.series.as_ref() == Some(&name))
                    .collect();
                (format!("{} = {name}", axis.path), own)
            })
            .collect(),
        None => vec![("mean".into(), points.iter().collect())],
    };
    let title = format!(
        "{} against {}, {} seeds a point",
        spec.metric.short(),
        spec.x.path,
        spec.seeds
    );
    figures::write_curve(out, &title, &spec.x.path, spec.metric.label(), &lines)
        .map_err(failure)?;
    say!("wrote {}", out.display());
    Ok(())
}
