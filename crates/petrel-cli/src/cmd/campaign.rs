//! `petrel sweep` and `petrel merge`: campaign files.
//!
//! A campaign directory holds `sweep.json` (the campaign: scenario, runs, seed, draws; and
//! the shard, for a shard) and `scenario.toml` (the base scenario), both written first;
//! `runs.journal` (a line per run as it finishes, flushed to disk: what `--resume` continues
//! from); and, when the campaign is done, `runs.csv` (one row per run, in run order),
//! `aggregate.json` (collision rate, quantiles) and `figures/` (histograms). Merging shards recomputes the
//! last three from the union of the rows, so it writes exactly what one unsharded sweep writes.

use crate::failure::failure;
use crate::{Failure, Overrides, figures, write_atomic};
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
    let scenario = overrides.apply(Scenario::load(path)?)?;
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
    // The campaign first, so that a killed sweep can be resumed from its directory alone.
    std::fs::create_dir_all(out)
        .map_err(|e| failure(format!("cannot create {}: {e}", out.display())))?;
    write_atomic(&out.join(SCENARIO), |w| w.write_all(text.as_bytes()))?;
    let manifest_json = pretty(&manifest)?;
    write_atomic(&out.join("sweep.json"), |w| writeln!(w, "{manifest_json}"))?;
    let journal = Journal::start(out, spec, &[])?;
    let rows = run_campaign(
        &text,
        spec,
        &sweep::shard_runs(spec, shard),
        threads,
        &journal,
    )?;
    write_campaign(&manifest, &rows, out)
}

/// The base scenario of a campaign, as its runs read it (after `--avoidance`, `--safety`).
const SCENARIO: &str = "scenario.toml";
/// The campaign's journal: a line per finished run ([`sweep::journal_line`]).
const JOURNAL: &str = "runs.journal";

/// `petrel sweep --resume OUT`: continues a campaign killed before it finished, from its
/// directory: the runs its journal holds are kept, the rest (and any line a kill cut or a
/// fault corrupted) run again, and the files come out as an uninterrupted sweep writes them.
pub(crate) fn resume(out: &Path, threads: usize) -> Result<(), Failure> {
    let usage = |e: &dyn std::fmt::Display| Failure::usage(format!("{}: {e}", out.display()));
    let read = |name: &str| {
        std::fs::read_to_string(out.join(name)).map_err(|e| {
            Failure::usage(format!(
                "cannot resume {}: cannot read {name}: {e}",
                out.display()
            ))
        })
    };
    let manifest: Manifest = serde_json::from_str(&read("sweep.json")?).map_err(|e| usage(&e))?;
    let spec = manifest.spec().map_err(|e| usage(&e))?;
    let shard = manifest
        .shard
        .as_deref()
        .map(str::parse::<Shard>)
        .transpose()
        .map_err(|e| usage(&e))?;
    let text = read(SCENARIO)?;
    let journal_text = read(JOURNAL).unwrap_or_default();
    let (mut rows, dropped) = if journal_text.is_empty() {
        (Vec::new(), 0)
    } else {
        sweep::parse_journal(&journal_text, &spec.vary)
            .map_err(|_| usage(&"runs.journal belongs to another campaign"))?
    };
    let campaign = sweep::shard_runs(&spec, shard);
    rows.retain(|r| campaign.binary_search(&r.run).is_ok());
    let have: std::collections::BTreeSet<usize> = rows.iter().map(|r| r.run).collect();
    let todo: Vec<usize> = campaign
        .iter()
        .copied()
        .filter(|r| !have.contains(r))
        .collect();
    say!(
        "resuming {}: {} of {} runs done{}, {} to run",
        out.display(),
        have.len(),
        campaign.len(),
        if dropped > 0 {
            format!(" ({dropped} cut or corrupted line(s) dropped)")
        } else {
            String::new()
        },
        todo.len()
    );
    // The journal again from its whole lines, so that new lines do not follow a cut one.
    let journal = Journal::start(out, &spec, &rows)?;
    rows.extend(run_campaign(&text, &spec, &todo, threads, &journal)?);
    rows.sort_by_key(|r| r.run);
    write_campaign(&manifest, &rows, out)
}

/// Runs `runs` with a progress bar, each row made durable in the journal as its run ends.
fn run_campaign(
    text: &str,
    spec: &SweepSpec,
    runs: &[usize],
    threads: usize,
    journal: &Journal,
) -> Result<Vec<RunRow>, Failure> {
    let bar = indicatif::ProgressBar::new(runs.len() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} runs [{bar:40}] {pos}/{len} ({elapsed}, eta {eta})",
        )
        .map_err(|e| failure(e.to_string()))?
        .progress_chars("=> "),
    );
    let rows = sweep::sweep_runs(text, spec, runs, threads, &|row| {
        journal.append(row);
        bar.inc(1);
    });
    bar.finish_and_clear();
    journal.check()?;
    Ok(rows?)
}

/// The journal file, shared by the worker threads.
struct Journal {
    path: PathBuf,
    file: std::sync::Mutex<std::fs::File>,
    /// The first write error: the workers cannot return one.
    failed: std::sync::Mutex<Option<std::io::Error>>,
}

impl Journal {
    /// A journal holding `rows` (written whole, then renamed into place), open to append.
    fn start(out: &Path, spec: &SweepSpec, rows: &[RunRow]) -> Result<Self, Failure> {
        let path = out.join(JOURNAL);
        let mut text = sweep::journal_header(&spec.vary);
        for r in rows {
            text.push_str(&sweep::journal_line(r));
        }
        write_atomic(&path, |w| w.write_all(text.as_bytes()))?;
        let file = std::fs::OpenOptions::new()
            .append(true)
            .open(&path)
            .map_err(|e| failure(format!("cannot open {}: {e}", path.display())))?;
        Ok(Self {
            path,
            file: std::sync::Mutex::new(file),
            failed: std::sync::Mutex::new(None),
        })
    }

    /// Appends a finished run's line and puts it on disk before the next.
    fn append(&self, row: &RunRow) {
        let line = sweep::journal_line(row);
        let mut file = self
            .file
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        if let Err(e) = file
            .write_all(line.as_bytes())
            .and_then(|()| file.sync_data())
        {
            let mut failed = self
                .failed
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner);
            failed.get_or_insert(e);
        }
    }

    /// The first write error, if any.
    fn check(&self) -> Result<(), Failure> {
        let failed = self
            .failed
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        match &*failed {
            Some(e) => Err(failure(format!(
                "cannot write {}: {e}",
                self.path.display()
            ))),
            None => Ok(()),
        }
    }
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
    let broke = |f: fn(&RunRow) -> usize| rows.iter().filter(|r| f(r) > 0).count();
    let (observer, drift, infeasible) = (
        broke(|r| r.observer_error_agents),
        broke(|r| r.drift_agents),
        broke(|r| r.infeasible_steps),
    );
    if observer + drift + infeasible > 0 {
        say!(
            "warning: the safety filter's assumptions broke (docs/safety.md): the observer's \
             error in {observer} runs, the drift budget in {drift}, feasibility in \
             {infeasible} (runs.csv has the counts)"
        );
    }
    Ok(())
}

/// Run indices as a reader wants them: "run 3", "runs 0, 4–7 and 9", the first 20 ranges
/// and then how many more.
fn run_list(runs: &[usize]) -> String {
    let mut ranges: Vec<(usize, usize)> = Vec::new();
    for &r in runs {
        match ranges.last_mut() {
            Some((_, end)) if *end + 1 == r => *end = r,
            _ => ranges.push((r, r)),
        }
    }
    let shown: Vec<String> = ranges
        .iter()
        .take(20)
        .map(|&(a, b)| {
            if a == b {
                a.to_string()
            } else {
                format!("{a}–{b}")
            }
        })
        .collect();
    let more = if ranges.len() > 20 {
        format!(
            " and {} more",
            runs.len() - ranges[..20].iter().map(|(a, b)| b - a + 1).sum::<usize>()
        )
    } else {
        String::new()
    };
    let noun = if runs.len() == 1 { "run" } else { "runs" };
    format!("{noun} {}{more}", shown.join(", "))
}

fn pretty<T: Serialize>(v: &T) -> Result<String, Failure> {
    serde_json::to_string_pretty(v).map_err(|e| failure(e.to_string()))
}

/// The shard directories `args` name: a directory with a `sweep.json` is one; any other
/// directory holds them (its subdirectories with a `sweep.json`); an argument whose last
/// component has `*` or `?` is a glob of directories. `out` is never one of them, so a merge
/// into a directory beside the shards can be run again.
fn shard_dirs(args: &[PathBuf], out: &Path) -> Result<Vec<PathBuf>, Failure> {
    let is_shard = |d: &Path| d.join("sweep.json").is_file();
    let is_out = |d: &Path| match (d.canonicalize(), out.canonicalize()) {
        (Ok(d), Ok(out)) => d == out,
        _ => false,
    };
    let mut dirs = Vec::new();
    for arg in args {
        let name = arg.file_name().and_then(|n| n.to_str()).unwrap_or_default();
        let found: Vec<PathBuf> = if name.contains(['*', '?']) {
            let parent = arg.parent().filter(|p| !p.as_os_str().is_empty());
            subdirectories(parent.unwrap_or(Path::new(".")))?
                .into_iter()
                .filter(|d| {
                    d.file_name()
                        .and_then(|n| n.to_str())
                        .is_some_and(|n| matches_glob(name, n))
                })
                .collect()
        } else if is_shard(arg) || !arg.is_dir() {
            // Not a directory at all: reading its sweep.json names it.
            vec![arg.clone()]
        } else {
            subdirectories(arg)?
                .into_iter()
                .filter(|d| is_shard(d))
                .collect()
        };
        let found: Vec<PathBuf> = found.into_iter().filter(|d| !is_out(d)).collect();
        if found.is_empty() {
            return Err(Failure::usage(format!(
                "{}: no shard directories (none holds a sweep.json)",
                arg.display()
            )));
        }
        dirs.extend(found);
    }
    Ok(dirs)
}

/// The subdirectories of `dir`, by name.
fn subdirectories(dir: &Path) -> Result<Vec<PathBuf>, Failure> {
    let entries = std::fs::read_dir(dir)
        .map_err(|e| Failure::usage(format!("cannot read {}: {e}", dir.display())))?;
    let mut dirs: Vec<PathBuf> = entries
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.is_dir())
        .collect();
    dirs.sort();
    Ok(dirs)
}

/// Whether `name` matches `pattern`, where `*` stands for any run of characters and `?` for
/// one.
fn matches_glob(pattern: &str, name: &str) -> bool {
    let (p, n): (Vec<char>, Vec<char>) = (pattern.chars().collect(), name.chars().collect());
    // The last `*` seen and where in `name` it was tried: on a mismatch it takes one more.
    let (mut i, mut j, mut star) = (0, 0, None);
    while j < n.len() {
        if i < p.len() && (p[i] == '?' || p[i] == n[j]) {
            (i, j) = (i + 1, j + 1);
        } else if i < p.len() && p[i] == '*' {
            star = Some((i, j));
            i += 1;
        } else if let Some((si, sj)) = star {
            star = Some((si, sj + 1));
            (i, j) = (si + 1, sj + 1);
        } else {
            return false;
        }
    }
    p[i..].iter().all(|&c| c == '*')
}

pub(crate) fn merge(dirs: &[PathBuf], out: &Path) -> Result<(), Failure> {
    let mut manifest: Option<Manifest> = None;
    let mut rows: Vec<RunRow> = Vec::new();
    for dir in &shard_dirs(dirs, out)? {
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
    let mut count = vec![0usize; manifest.runs];
    let mut problems = Vec::new();
    for r in &rows {
        match count.get_mut(r.run) {
            Some(c) => *c += 1,
            None => problems.push(format!("run {} is not in it", r.run)),
        }
    }
    let named = |what: &str, runs: Vec<usize>| {
        (!runs.is_empty()).then(|| format!("{} {what}", run_list(&runs)))
    };
    problems.extend(named(
        "missing",
        (0..manifest.runs).filter(|&k| count[k] == 0).collect(),
    ));
    problems.extend(named(
        "in more than one shard",
        (0..manifest.runs).filter(|&k| count[k] > 1).collect(),
    ));
    if !problems.is_empty() {
        return Err(Failure {
            status: 2,
            message: format!(
                "the shards do not make one campaign of {} runs: {}",
                manifest.runs,
                problems.join("; ")
            ),
        });
    }
    write_campaign(&manifest, &rows, out)
}

#[cfg(test)]
mod tests {
    use super::matches_glob;

    #[test]
    fn globs_match_runs_and_single_characters() {
        for (pattern, name, expected) in [
            ("shard-*", "shard-0", true),
            ("shard-*", "shard-", true),
            ("shard-*", "merged", false),
            ("shard-?", "shard-12", false),
            ("shard-??", "shard-12", true),
            ("*-*-x", "a-b-c-x", true),
            ("*x", "abc", false),
            ("s*d*", "shard", true),
        ] {
            assert_eq!(matches_glob(pattern, name), expected, "{pattern} ~ {name}");
        }
    }
}
