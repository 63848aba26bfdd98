//! `petrel sweep` and `petrel merge`: campaign files.
//!
//! A campaign directory holds `sweep.json` (the campaign: scenario, runs, seed, draws; and
//! the shard, for a shard), `runs.csv` (one row per run, in run order), `aggregate.json`
//! (collision rate, quantiles) and `figures/` (histograms). Merging shards recomputes the
//! last three from the union of the rows, so it writes exactly what one unsharded sweep writes.

use crate::{Failure, Overrides, failure, figures, write_atomic};
use petrel_sim::Scenario;
use petrel_sim::sweep::{self, Aggregate, RunRow, Shard, SweepSpec};
use serde::Serialize;
use std::io::Write;
use std::path::{Path, PathBuf};

/// `sweep.json`.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
struct Manifest {
    scenario: String,
    avoidance: String,
    /// The safety filter (absent in campaigns written before it existed: none).
    #[serde(default = "no_filter")]
    safety: String,
    runs: usize,
    seed: u64,
    /// Each varied parameter as given on the command line (`NAME=LOW..HIGH`, `NAME=A,B`).
    vary: Vec<String>,
    jitter: f64,
    heading_jitter_deg: f64,
    #[serde(skip_serializing_if = "Option::is_none", default)]
    shard: Option<String>,
}

fn no_filter() -> String {
    "none".into()
}

impl Manifest {
    fn spec(&self) -> Result<SweepSpec, String> {
        Ok(SweepSpec {
            runs: self.runs,
            seed: self.seed,
            vary: self
                .vary
                .iter()
                .map(|v| v.parse())
                .collect::<Result<_, _>>()?,
            jitter: self.jitter,
            heading_jitter_deg: self.heading_jitter_deg,
        })
    }
}

pub(crate) fn sweep(
    path: &Path,
    spec: &SweepSpec,
    shard: Option<Shard>,
    threads: usize,
    overrides: Overrides,
    out: &Path,
) -> Result<(), Failure> {
    // Validate the base scenario first: a bad file is the user's error (status 2).
    let scenario = overrides.apply(Scenario::load(path)?);
    let mut text = std::fs::read_to_string(path)
        .map_err(|e| failure(format!("cannot read {}: {e}", path.display())))?;
    let entries = overrides.entries();
    if !entries.is_empty() {
        // Override the laws in the text so every run's scenario carries them.
        let mut v: toml::Value = toml::from_str(&text).map_err(|e| failure(e.to_string()))?;
        if let Some(t) = v.as_table_mut() {
            for (table, key, value) in entries {
                let section = t
                    .entry(table)
                    .or_insert_with(|| toml::Value::Table(toml::Table::new()));
                if let Some(a) = section.as_table_mut() {
                    a.insert(key.into(), toml::Value::String(value.into()));
                }
            }
        }
        text = toml::to_string(&v).map_err(|e| failure(e.to_string()))?;
    }
    let bar = indicatif::ProgressBar::new(spec.runs as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} runs [{bar:40}] {pos}/{len} ({elapsed}, eta {eta})",
        )
        .map_err(|e| failure(e.to_string()))?
        .progress_chars("=> "),
    );
    let rows = sweep::sweep(&text, spec, shard, threads, &|done, total| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    })?;
    bar.finish_and_clear();
    let manifest = Manifest {
        scenario: if scenario.name().is_empty() {
            path.display().to_string()
        } else {
            scenario.name().to_string()
        },
        avoidance: scenario.avoidance_law().name().into(),
        safety: scenario.safety_filter().name().into(),
        runs: spec.runs,
        seed: spec.seed,
        vary: spec.vary.iter().map(ToString::to_string).collect(),
        jitter: spec.jitter,
        heading_jitter_deg: spec.heading_jitter_deg,
        shard: shard.map(|s| format!("{}/{}", s.index, s.count)),
    };
    write_campaign(&manifest, &rows, out)
}

/// Writes every campaign file for `rows`.
fn write_campaign(manifest: &Manifest, rows: &[RunRow], out: &Path) -> Result<(), Failure> {
    std::fs::create_dir_all(out)
        .map_err(|e| failure(format!("cannot create {}: {e}", out.display())))?;
    let spec = manifest.spec().map_err(failure)?;
    let manifest_json = pretty(manifest)?;
    write_atomic(&out.join("sweep.json"), |w| writeln!(w, "{manifest_json}"))?;
    write_atomic(&out.join("runs.csv"), |w| {
        w.write_all(sweep::runs_csv(&spec.vary, rows).as_bytes())
    })?;
    let aggregate = Aggregate::of(rows);
    let aggregate_json = pretty(&aggregate)?;
    write_atomic(&out.join("aggregate.json"), |w| {
        writeln!(w, "{aggregate_json}")
    })?;
    figures::write_histograms(rows, &out.join("figures")).map_err(failure)?;
    say!(
        "{} runs: {} ok, {} invalid, {} diverged; collision rate {}; min distance median {} m; wrote {}",
        aggregate.runs,
        aggregate.ok,
        aggregate.invalid,
        aggregate.diverged,
        aggregate
            .collision_rate
            .map_or_else(|| "—".into(), |r| format!("{:.1}%", 100.0 * r)),
        aggregate
            .min_distance_m
            .p50
            .map_or_else(|| "—".into(), |d| format!("{d:.3}")),
        out.display()
    );
    Ok(())
}

fn pretty<T: Serialize>(v: &T) -> Result<String, Failure> {
    serde_json::to_string_pretty(v).map_err(|e| failure(e.to_string()))
}

pub(crate) fn merge(dirs: &[PathBuf], out: &Path) -> Result<(), Failure> {
    let mut manifest: Option<Manifest> = None;
    let mut rows: Vec<RunRow> = Vec::new();
    for dir in dirs {
        let read = |name: &str| {
            std::fs::read_to_string(dir.join(name)).map_err(|e| Failure {
                status: 2,
                message: format!("cannot read {}: {e}", dir.join(name).display()),
            })
        };
        let mut m: Manifest = serde_json::from_str(&read("sweep.json")?).map_err(|e| Failure {
            status: 2,
            message: format!("{}: {e}", dir.join("sweep.json").display()),
        })?;
        m.shard = None;
        if let Some(first) = &manifest {
            if *first != m {
                return Err(Failure {
                    status: 2,
                    message: format!("{} belongs to another campaign", dir.display()),
                });
            }
        }
        let in_dir = |e: &dyn std::fmt::Display| Failure {
            status: 2,
            message: format!("{}: {e}", dir.display()),
        };
        let spec = m.spec().map_err(|e| in_dir(&e))?;
        let part = sweep::parse_runs_csv(&read("runs.csv")?, &spec.vary).map_err(|e| in_dir(&e))?;
        rows.extend(part);
        manifest = Some(m);
    }
    let manifest = manifest.ok_or_else(|| Failure {
        status: 2,
        message: "nothing to merge".into(),
    })?;
    rows.sort_by_key(|r| r.run);
    for (k, r) in rows.iter().enumerate() {
        if r.run != k {
            let what = if r.run < k {
                format!("run {} appears twice", r.run)
            } else {
                format!("run {k} is missing")
            };
            return Err(Failure {
                status: 2,
                message: format!(
                    "the shards do not make one campaign of {} runs: {what}",
                    manifest.runs
                ),
            });
        }
    }
    if rows.len() != manifest.runs {
        return Err(Failure {
            status: 2,
            message: format!(
                "the shards hold {} of the campaign's {} runs",
                rows.len(),
                manifest.runs
            ),
        });
    }
    write_campaign(&manifest, &rows, out)
}
