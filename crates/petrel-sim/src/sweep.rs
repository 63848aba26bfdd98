//! Monte Carlo campaigns: many runs of one scenario with randomised starts, disturbances and
//! parameters, in parallel, shardable across machines, with the same results for any thread
//! count and any sharding.
//!
//! Run r of a campaign with seed S draws everything from its own generator, seeded from
//! (S, r) alone: the starting hand points (uniform within ±`jitter` m) and USV headings
//! (±`heading_jitter_deg`), every varied parameter (uniform in its range), and the
//! scenario's `simulation.seed` (so seeded gusts differ per run), and the seeds of
//! `[communication]` and `[sensing]` when the file has them. A run's row therefore does
//! not depend on which thread or shard computed it, and the aggregate is computed from the
//! rows in run order.

use crate::record::Detail;
use crate::{Scenario, Simulation, Summary};
use petrel_core::rng::SplitMix64;
use rayon::prelude::*;
use serde::Serialize;
use std::fmt::Write as _;
use std::sync::atomic::{AtomicUsize, Ordering};

/// A parameter drawn per run: `path` (dotted, with `[i]` indices, and after an array `*` for
/// every element or `usv`/`uav` for the elements of that kind, e.g. `agents.usv.params.m_u`)
/// set to a uniform number in a range, or to one of a list of names (`avoidance.law`).
#[derive(Debug, Clone, PartialEq)]
pub struct Vary {
    /// The field's path.
    pub path: String,
    /// What is drawn.
    pub draw: Draw,
}

/// How a varied parameter is drawn.
#[derive(Debug, Clone, PartialEq)]
pub enum Draw {
    /// Uniformly in [`low`, `high`].
    Uniform {
        /// Lower end.
        low: f64,
        /// Upper end.
        high: f64,
    },
    /// One of these names, each as likely.
    Choice(Vec<String>),
}

/// The value drawn for a varied parameter in one run.
#[derive(Debug, Clone, PartialEq)]
pub enum Drawn {
    /// A number (NaN for a run whose scenario could not be made).
    Number(f64),
    /// A name (empty for a run whose scenario could not be made).
    Choice(String),
}

impl std::fmt::Display for Drawn {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Number(x) => write!(f, "{x}"),
            Self::Choice(s) => f.write_str(s),
        }
    }
}

impl Vary {
    /// The value a run writes before (or without) its draw.
    fn placeholder(&self) -> Drawn {
        match self.draw {
            Draw::Uniform { .. } => Drawn::Number(f64::NAN),
            Draw::Choice(_) => Drawn::Choice(String::new()),
        }
    }

    /// One draw, consuming one number of `rng` either way.
    fn sample(&self, rng: &mut SplitMix64) -> Drawn {
        match &self.draw {
            Draw::Uniform { low, high } => Drawn::Number(rng.uniform(*low, *high)),
            Draw::Choice(names) => {
                let k = ((rng.next_f64() * names.len() as f64) as usize).min(names.len() - 1);
                Drawn::Choice(names[k].clone())
            }
        }
    }

    /// `text` read back as this parameter's value (`runs.csv`).
    fn read(&self, text: &str) -> Option<Drawn> {
        match &self.draw {
            Draw::Uniform { .. } => text.parse().ok().map(Drawn::Number),
            Draw::Choice(names) => (text.is_empty() || names.iter().any(|n| n == text))
                .then(|| Drawn::Choice(text.to_string())),
        }
    }
}

impl std::fmt::Display for Vary {
    /// The form [`FromStr`](std::str::FromStr) reads: `NAME=LOW..HIGH` or `NAME=A,B,…`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.draw {
            Draw::Uniform { low, high } => write!(f, "{}={low:?}..{high:?}", self.path),
            Draw::Choice(names) => write!(f, "{}={}", self.path, names.join(",")),
        }
    }
}

impl serde::Serialize for Vary {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

impl std::str::FromStr for Vary {
    type Err = String;

    /// `NAME=LOW..HIGH` (numbers) or `NAME=A,B,…` (names, at least two).
    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || {
            format!(
                "a varied parameter is NAME=LOW..HIGH or NAME=A,B,... (two names or more), got {s:?}"
            )
        };
        let (path, range) = s.split_once('=').ok_or_else(bad)?;
        let path = path.trim();
        if path.is_empty() {
            return Err(bad());
        }
        let draw = if let Some((lo, hi)) = range.split_once("..") {
            let (low, high): (f64, f64) = (
                lo.trim().parse().map_err(|_| bad())?,
                hi.trim().parse().map_err(|_| bad())?,
            );
            if !(low.is_finite() && high.is_finite() && low <= high) {
                return Err(bad());
            }
            Draw::Uniform { low, high }
        } else {
            let names: Vec<String> = range.split(',').map(|n| n.trim().to_string()).collect();
            let valid = |n: &String| {
                !n.is_empty()
                    && n.chars()
                        .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
            };
            if names.len() < 2 || !names.iter().all(valid) {
                return Err(bad());
            }
            Draw::Choice(names)
        };
        Ok(Self {
            path: path.to_string(),
            draw,
        })
    }
}

/// A campaign.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepSpec {
    /// Number of runs in the whole campaign.
    pub runs: usize,
    /// Campaign seed.
    pub seed: u64,
    /// Parameters drawn per run.
    pub vary: Vec<Vary>,
    /// Start-position jitter (m), uniform per axis.
    pub jitter: f64,
    /// USV heading jitter (degrees), uniform.
    pub heading_jitter_deg: f64,
}

/// Which runs this process computes: run r belongs to shard r mod count.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// This shard (0-based).
    pub index: usize,
    /// Number of shards.
    pub count: usize,
}

impl std::str::FromStr for Shard {
    type Err = String;

    /// `I/N` with 0 ≤ I < N.
    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || format!("a shard is I/N with 0 <= I < N, got {s:?}");
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let (index, count): (usize, usize) =
            (i.parse().map_err(|_| bad())?, n.parse().map_err(|_| bad())?);
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Self { index, count })
    }
}

/// Where a shard comes from: given as `I/N`, or `auto`, read from the job scheduler's
/// environment ([`Shard::from_scheduler`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ShardSpec {
    /// This shard.
    Given(Shard),
    /// The scheduler's task index and count.
    Auto,
}

impl std::str::FromStr for ShardSpec {
    type Err = String;

    /// `auto`, or `I/N` with 0 ≤ I < N.
    fn from_str(s: &str) -> Result<Self, String> {
        if s == "auto" {
            return Ok(Self::Auto);
        }
        s.parse()
            .map(Self::Given)
            .map_err(|e| format!("{e}, or auto"))
    }
}

/// Kubernetes gives an Indexed Job's pods their index but not the completion count: the
/// manifest sets it in this variable (or `--shard-count` gives it).
pub const SHARD_COUNT_VARIABLE: &str = "PETREL_SHARD_COUNT";

/// Why the scheduler's environment gave no shard.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ShardError {
    /// Neither scheduler's variables are set.
    #[error(
        "--shard auto found no job scheduler: it reads SLURM_ARRAY_TASK_ID (a Slurm job \
         array) or JOB_COMPLETION_INDEX (a Kubernetes Indexed Job), and neither is set"
    )]
    NoScheduler,
    /// A variable that is not a count or an index.
    #[error("{name} = {value:?} is not a whole number")]
    NotANumber {
        /// The variable.
        name: &'static str,
        /// Its value.
        value: String,
    },
    /// A Slurm array whose size is unknown.
    #[error(
        "SLURM_ARRAY_TASK_ID is set but the array's size is not: it reads \
         SLURM_ARRAY_TASK_COUNT, or SLURM_ARRAY_TASK_MIN and SLURM_ARRAY_TASK_MAX"
    )]
    NoSlurmCount,
    /// A Kubernetes index without a count.
    #[error(
        "JOB_COMPLETION_INDEX is set but not the number of shards: give --shard-count N or \
         set {SHARD_COUNT_VARIABLE} (the Job's completions)"
    )]
    NoIndexedCount,
    /// A task the shards cannot number: outside the array, or off its step.
    #[error("{source_} gives task {task}, which is not one of {count} shards: {why}")]
    NotAShard {
        /// Which scheduler.
        source_: &'static str,
        /// The task's index as the scheduler gave it.
        task: usize,
        /// The number of shards.
        count: usize,
        /// What is wrong.
        why: String,
    },
    /// `--shard-count` disagrees with the scheduler's own count.
    #[error("--shard-count {given} but the Slurm array has {array} tasks")]
    CountMismatch {
        /// The flag's count.
        given: usize,
        /// The array's.
        array: usize,
    },
}

impl Shard {
    /// The shard of this task of a job array, from the scheduler's variables (`var` reads
    /// one; `count` is `--shard-count`):
    /// - Slurm: `SLURM_ARRAY_TASK_ID`, numbered from `SLURM_ARRAY_TASK_MIN` (default 0) in
    ///   steps of `SLURM_ARRAY_TASK_STEP` (default 1), of `SLURM_ARRAY_TASK_COUNT` tasks, or
    ///   (MAX − MIN)/STEP + 1 without it;
    /// - Kubernetes Indexed Jobs: `JOB_COMPLETION_INDEX`, of `count` or
    ///   [`SHARD_COUNT_VARIABLE`] shards.
    ///
    /// # Errors
    /// No scheduler's variables, a value that is no number, a count missing, or a task
    /// that is not one of the shards, each naming the variables.
    pub fn from_scheduler(
        var: impl Fn(&str) -> Option<String>,
        count: Option<usize>,
    ) -> Result<Self, ShardError> {
        let number = |name: &'static str| -> Result<Option<usize>, ShardError> {
            var(name)
                .map(|v| {
                    v.trim().parse().map_err(|_| ShardError::NotANumber {
                        name,
                        value: v.clone(),
                    })
                })
                .transpose()
        };
        let shard = |source_, task: usize, index: Option<usize>, count: usize| match index {
            Some(index) if index < count => Ok(Self { index, count }),
            _ => Err(ShardError::NotAShard {
                source_,
                task,
                count,
                why: if count == 0 {
                    "there are no shards".into()
                } else {
                    "number the array's tasks 0 to N − 1 (or MIN to MAX in one step)".into()
                },
            }),
        };
        if let Some(task) = number("SLURM_ARRAY_TASK_ID")? {
            let min = number("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
            let step = number("SLURM_ARRAY_TASK_STEP")?.unwrap_or(1).max(1);
            let array = match (
                number("SLURM_ARRAY_TASK_COUNT")?,
                number("SLURM_ARRAY_TASK_MAX")?,
            ) {
                (Some(n), _) => n,
                (None, Some(max)) if max >= min => (max - min) / step + 1,
                _ => return Err(ShardError::NoSlurmCount),
            };
            if let Some(given) = count.filter(|&c| c != array) {
                return Err(ShardError::CountMismatch { given, array });
            }
            let index = task
                .checked_sub(min)
                .filter(|off| off % step == 0)
                .map(|off| off / step);
            return shard("Slurm", task, index, array);
        }
        if let Some(task) = number("JOB_COMPLETION_INDEX")? {
            let count = match count {
                Some(c) => c,
                None => number(SHARD_COUNT_VARIABLE)?.ok_or(ShardError::NoIndexedCount)?,
            };
            return shard("Kubernetes", task, Some(task), count);
        }
        Err(ShardError::NoScheduler)
    }
}

/// One run's outcome.
#[derive(Debug, Clone, PartialEq)]
pub struct RunRow {
    /// Run index in the campaign.
    pub run: usize,
    /// The run's seed.
    pub seed: u64,
    /// How the run ended.
    pub status: RunStatus,
    /// The drawn value of each `vary`, in order.
    pub values: Vec<Drawn>,
    /// Smallest USV hand-point distance (m), NaN when unknown.
    pub min_distance_m: f64,
    /// Number of collision events.
    pub collisions: usize,
    /// First collision (s), NaN when none.
    pub first_collision_s: f64,
    /// Largest tracking error over the last 10 s, over all agents (m).
    pub tracking_error_max_m: f64,
    /// Largest ESO error after the transient, over all agents (m/s²).
    pub eso_error_max_m_s2: f64,
    /// Peak |τ_u| (N).
    pub peak_tau_u_n: f64,
    /// Peak |τ_r| (N·m).
    pub peak_tau_r_nm: f64,
    /// Altitude error over the last 10 s (m).
    pub altitude_error_m: f64,
    /// Encounters the COLREGs assessment judged (`docs/colregs.md`).
    pub encounters: usize,
    /// Those in which the vessel complied.
    pub compliant: usize,
    /// Those with a near miss.
    pub near_misses: usize,
    /// Why a run failed (commas removed), empty when it did not.
    pub note: String,
}

/// How a run of a campaign ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunStatus {
    /// It ran to the end.
    Ok,
    /// Its draws made the scenario invalid (e.g. r₂ ≥ r₃).
    Invalid,
    /// It diverged.
    Diverged,
}

impl RunStatus {
    /// The name written in `runs.csv`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Ok => "ok",
            Self::Invalid => "invalid",
            Self::Diverged => "diverged",
        }
    }
}

impl std::fmt::Display for RunStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for RunStatus {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        [Self::Ok, Self::Invalid, Self::Diverged]
            .into_iter()
            .find(|r| r.name() == s)
            .ok_or_else(|| format!("unknown run status {s:?}: expected ok, invalid or diverged"))
    }
}

/// Why a campaign cannot run, or its files cannot be read back.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// The base scenario text is not TOML.
    #[error("the base scenario is not valid TOML: {0}")]
    Toml(#[from] toml::de::Error),
    /// A varied parameter names no field of the scenario, or makes it unreadable.
    #[error("varied parameter {path}: {message}")]
    Vary {
        /// The parameter's path.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// The worker threads could not be started.
    #[error("cannot start the worker threads: {0}")]
    ThreadPool(#[from] rayon::ThreadPoolBuildError),
    /// A `runs.csv` whose header does not fit the campaign.
    #[error("runs.csv header does not match the campaign (sweep.json)")]
    Header,
    /// A malformed `runs.csv` row.
    #[error("runs.csv line {line}: {message}")]
    Row {
        /// 1-based line.
        line: usize,
        /// What is wrong.
        message: String,
    },
}

/// Fixed columns of `runs.csv` before and after the varied parameters.
const HEAD: [&str; 3] = ["run", "seed", "status"];
const TAIL: [&str; 12] = [
    "min_distance_m",
    "collisions",
    "first_collision_s",
    "tracking_error_max_m",
    "eso_error_max_m_s2",
    "peak_tau_u_n",
    "peak_tau_r_nm",
    "altitude_error_m",
    "encounters",
    "compliant_encounters",
    "near_misses",
    "note",
];

/// The seed of run `r` of a campaign seeded `seed`.
pub fn run_seed(seed: u64, r: usize) -> u64 {
    let mut g = SplitMix64::new(seed ^ (r as u64).wrapping_mul(0xD1B5_4A32_D192_ED03));
    g.next_u64()
}

/// Sets every field matching `path` in `v` to `x`, creating missing tables on the way (the
/// schema then refuses a misspelt name); returns how many were set. A path element may carry
/// an index (`agents[2]`); after an array, `*` selects every element and `usv` or `uav` the
/// elements of that kind.
fn set_path(v: &mut toml::Value, path: &[&str], x: &toml::Value) -> usize {
    let Some((head, rest)) = path.split_first() else {
        *v = x.clone();
        return 1;
    };
    let (key, index) = match head.split_once('[') {
        Some((k, i)) => (k, i.strip_suffix(']').and_then(|i| i.parse::<usize>().ok())),
        None => (*head, None),
    };
    let Some(table) = v.as_table_mut() else {
        return 0;
    };
    let child = table
        .entry(key)
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    match (child, index, rest.first()) {
        (toml::Value::Array(items), Some(i), _) => {
            items.get_mut(i).map_or(0, |c| set_path(c, rest, x))
        }
        (toml::Value::Array(items), None, Some(&select)) => items
            .iter_mut()
            .filter(|c| {
                select == "*" || c.get("kind").and_then(toml::Value::as_str) == Some(select)
            })
            .map(|c| set_path(c, &rest[1..], x))
            .sum(),
        (child, None, None) => {
            *child = x.clone();
            1
        }
        (child @ toml::Value::Table(_), None, _) => set_path(child, rest, x),
        _ => 0,
    }
}

/// Salts of the per-run seeds of `[communication]` and `[sensing]`.
const RADIO_SALT: u64 = 0x5241_4449_4f00_0000;
const SENSING_SALT: u64 = 0x5345_4e53_4500_0000;

/// `base` with the field at `path` (a [`Vary`] path: dotted, `[i]`, `*`, `usv`/`uav`) set to
/// `value` wherever it matches.
///
/// # Errors
/// The path matches nothing.
pub fn with_field(
    base: &toml::Value,
    path: &str,
    value: &toml::Value,
) -> Result<toml::Value, SweepError> {
    let mut v = base.clone();
    let parts: Vec<&str> = path.split('.').collect();
    if set_path(&mut v, &parts, value) == 0 {
        return Err(SweepError::Vary {
            path: path.to_string(),
            message: "no such field in the scenario".into(),
        });
    }
    Ok(v)
}

/// Why a run's scenario could not be made.
#[derive(Debug, Clone, PartialEq)]
pub enum RunError {
    /// A varied path, or the structure it produced, does not fit the scenario: the whole
    /// campaign is wrong.
    Campaign {
        /// The varied parameter's path.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// The draws made this run's values invalid (e.g. r₂ ≥ r₃): the run is recorded as such.
    Invalid(String),
}

/// The scenario of run `r`: the base text with the run's draws applied.
///
/// # Errors
/// A path that matches nothing or does not fit the schema, or values the draws make invalid.
pub fn run_scenario(
    base: &toml::Value,
    spec: &SweepSpec,
    r: usize,
) -> Result<(Scenario, Vec<Drawn>), RunError> {
    let seed = run_seed(spec.seed, r);
    let mut rng = SplitMix64::new(seed);
    let mut v = base.clone();
    let mut values = Vec::with_capacity(spec.vary.len());
    for vary in &spec.vary {
        let x = vary.sample(&mut rng);
        let value = match &x {
            Drawn::Number(n) => toml::Value::Float(*n),
            Drawn::Choice(name) => toml::Value::String(name.clone()),
        };
        let parts: Vec<&str> = vary.path.split('.').collect();
        if set_path(&mut v, &parts, &value) == 0 {
            return Err(RunError::Campaign {
                path: vary.path.clone(),
                message: "no such field in the scenario".into(),
            });
        }
        values.push(x);
    }
    if let Some(sim) = v.get_mut("simulation").and_then(toml::Value::as_table_mut) {
        sim.insert(
            "seed".into(),
            toml::Value::Integer(i64::try_from(seed >> 1).unwrap_or(i64::MAX)),
        );
    }
    // The radio's losses and the sensors' noise differ per run too, each from its own salt.
    for (section, salt) in [("communication", RADIO_SALT), ("sensing", SENSING_SALT)] {
        if let Some(table) = v.get_mut(section).and_then(toml::Value::as_table_mut) {
            let own = SplitMix64::new(seed ^ salt).next_u64() >> 1;
            table.insert(
                "seed".into(),
                toml::Value::Integer(i64::try_from(own).unwrap_or(i64::MAX)),
            );
        }
    }
    if let Some(agents) = v.get_mut("agents").and_then(toml::Value::as_array_mut) {
        for a in agents {
            let is_usv = a.get("kind").and_then(toml::Value::as_str) == Some("usv");
            if let Some(pos) = a.get_mut("position").and_then(toml::Value::as_array_mut) {
                for c in pos.iter_mut().take(2) {
                    let x = c
                        .as_float()
                        .or_else(|| c.as_integer().map(|i| i as f64))
                        .unwrap_or(0.0);
                    *c = toml::Value::Float(x + rng.uniform(-spec.jitter, spec.jitter));
                }
            }
            if is_usv {
                let h = a
                    .get("heading_deg")
                    .and_then(|h| h.as_float().or_else(|| h.as_integer().map(|i| i as f64)))
                    .unwrap_or(0.0);
                let dh = rng.uniform(-spec.heading_jitter_deg, spec.heading_jitter_deg);
                if let Some(t) = a.as_table_mut() {
                    t.insert("heading_deg".into(), toml::Value::Float(h + dh));
                }
            }
        }
    }
    let file = v
        .try_into()
        .map_err(|e: toml::de::Error| RunError::Campaign {
            path: spec
                .vary
                .iter()
                .map(|v| v.path.as_str())
                .collect::<Vec<_>>()
                .join(", "),
            message: e.to_string(),
        })?;
    let scenario = Scenario::from_file(file).map_err(|e| RunError::Invalid(e.to_string()))?;
    Ok((scenario, values))
}

fn clean(s: &str) -> String {
    s.chars()
        .map(|c| {
            if matches!(c, ',' | '"' | '\n' | '\r') {
                ' '
            } else {
                c
            }
        })
        .collect()
}

fn one_run(base: &toml::Value, spec: &SweepSpec, r: usize) -> RunRow {
    let seed = run_seed(spec.seed, r);
    let mut row = RunRow {
        run: r,
        seed,
        status: RunStatus::Ok,
        values: spec.vary.iter().map(Vary::placeholder).collect(),
        min_distance_m: f64::NAN,
        collisions: 0,
        first_collision_s: f64::NAN,
        tracking_error_max_m: f64::NAN,
        eso_error_max_m_s2: f64::NAN,
        peak_tau_u_n: f64::NAN,
        peak_tau_r_nm: f64::NAN,
        altitude_error_m: f64::NAN,
        encounters: 0,
        compliant: 0,
        near_misses: 0,
        note: String::new(),
    };
    let (scenario, values) = match run_scenario(base, spec, r) {
        Ok(x) => x,
        Err(RunError::Invalid(e) | RunError::Campaign { message: e, .. }) => {
            row.status = RunStatus::Invalid;
            row.note = clean(&e);
            return row;
        }
    };
    row.values = values;
    let rec = match Simulation::new(&scenario).run_recorded(Detail::Metrics, |_| {}) {
        Ok(rec) => rec,
        Err(e) => {
            row.status = RunStatus::Diverged;
            row.note = clean(&e.to_string());
            return row;
        }
    };
    let s = Summary::of(&rec, "", "", scenario.duration());
    let max = |m: &std::collections::BTreeMap<String, f64>| m.values().copied().fold(0.0, f64::max);
    row.min_distance_m = s.min_distance_m.unwrap_or(f64::NAN);
    row.collisions = s.collisions.len();
    row.first_collision_s = s.first_collision_s.unwrap_or(f64::NAN);
    row.tracking_error_max_m = max(&s.tracking_error_last10s_m);
    row.eso_error_max_m_s2 = max(&s.eso_error_max_m_s2);
    row.peak_tau_u_n = s.peak_tau_u_n;
    row.peak_tau_r_nm = s.peak_tau_r_nm;
    row.altitude_error_m = s.altitude_error_last10s_m;
    row.encounters = s.colregs.encounters;
    row.compliant = s.colregs.compliant;
    row.near_misses = s.colregs.near_misses;
    row
}

/// Runs the campaign's runs that belong to `shard` on `threads` threads (0: all cores),
/// calling `progress(done, total)` as runs finish. Rows come back in run order.
///
/// # Errors
/// A scenario text that is not TOML, a varied path that matches nothing (checked on run 0
/// so the whole campaign fails early), or worker threads that cannot start.
pub fn sweep(
    base_text: &str,
    spec: &SweepSpec,
    shard: Option<Shard>,
    threads: usize,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<RunRow>, SweepError> {
    let runs = shard_runs(spec, shard);
    let done = AtomicUsize::new(0);
    let total = runs.len();
    sweep_runs(base_text, spec, &runs, threads, &|_| {
        progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
    })
}

/// The runs of the campaign that belong to `shard` (all of them without one), in order.
pub fn shard_runs(spec: &SweepSpec, shard: Option<Shard>) -> Vec<usize> {
    let shard = shard.unwrap_or(Shard { index: 0, count: 1 });
    (0..spec.runs)
        .filter(|r| r % shard.count == shard.index)
        .collect()
}

/// Runs the campaign's runs `runs` on `threads` threads (0: all cores), calling `finished`
/// with each row as its run ends (on the worker thread that ran it: a journal can make it
/// durable at once). Rows come back in the order of `runs`.
///
/// # Errors
/// As [`sweep`].
pub fn sweep_runs(
    base_text: &str,
    spec: &SweepSpec,
    runs: &[usize],
    threads: usize,
    finished: &(dyn Fn(&RunRow) + Sync),
) -> Result<Vec<RunRow>, SweepError> {
    let base: toml::Value = toml::from_str(base_text)?;
    if let Err(RunError::Campaign { path, message }) = run_scenario(&base, spec, 0) {
        return Err(SweepError::Vary { path, message });
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()?;
    Ok(pool.install(|| {
        runs.par_iter()
            .map(|&r| {
                let row = one_run(&base, spec, r);
                finished(&row);
                row
            })
            .collect()
    }))
}

/// The header of `runs.csv` for `vary`.
pub fn header(vary: &[Vary]) -> Vec<String> {
    HEAD.iter()
        .map(ToString::to_string)
        .chain(vary.iter().map(|v| v.path.clone()))
        .chain(TAIL.iter().map(ToString::to_string))
        .collect()
}

/// `runs.csv`: the header, then one row per run, in run order.
pub fn runs_csv(vary: &[Vary], rows: &[RunRow]) -> String {
    let mut s = header(vary).join(",");
    s.push('\n');
    for r in rows {
        s.push_str(&row_csv(r));
        s.push('\n');
    }
    s
}

/// One row of `runs.csv`, without its newline.
fn row_csv(r: &RunRow) -> String {
    let mut s = format!("{},{},{}", r.run, r.seed, r.status);
    for v in &r.values {
        let _ = write!(s, ",{v}");
    }
    let _ = write!(
        s,
        ",{},{},{},{},{},{},{},{},{},{},{},{}",
        r.min_distance_m,
        r.collisions,
        r.first_collision_s,
        r.tracking_error_max_m,
        r.eso_error_max_m_s2,
        r.peak_tau_u_n,
        r.peak_tau_r_nm,
        r.altitude_error_m,
        r.encounters,
        r.compliant,
        r.near_misses,
        r.note
    );
    s
}

/// Parses `runs.csv` back (for `petrel merge`).
///
/// # Errors
/// A header that does not match `vary`, or a malformed row (its line number).
pub fn parse_runs_csv(text: &str, vary: &[Vary]) -> Result<Vec<RunRow>, SweepError> {
    let mut lines = text.lines();
    let want = header(vary).join(",");
    if lines.next() != Some(want.as_str()) {
        return Err(SweepError::Header);
    }
    lines
        .enumerate()
        .map(|(n, line)| {
            parse_row(line, vary).map_err(|message| SweepError::Row {
                line: n + 2,
                message,
            })
        })
        .collect()
}

/// One row of `runs.csv`.
fn parse_row(line: &str, vary: &[Vary]) -> Result<RunRow, String> {
    let f: Vec<&str> = line.split(',').collect();
    let k = vary.len();
    if f.len() != HEAD.len() + k + TAIL.len() {
        return Err("wrong number of fields".into());
    }
    let num = |s: &str| s.parse::<f64>().map_err(|_| format!("not a number: {s}"));
    let int = |s: &str| s.parse::<usize>().map_err(|_| format!("not a count: {s}"));
    let t = HEAD.len() + k;
    Ok(RunRow {
        run: int(f[0])?,
        seed: f[1].parse().map_err(|_| "bad seed".to_string())?,
        status: f[2].parse()?,
        values: vary
            .iter()
            .zip(&f[3..t])
            .map(|(v, s)| {
                v.read(s)
                    .ok_or_else(|| format!("not a value of {}: {s}", v.path))
            })
            .collect::<Result<_, _>>()?,
        min_distance_m: num(f[t])?,
        collisions: int(f[t + 1])?,
        first_collision_s: num(f[t + 2])?,
        tracking_error_max_m: num(f[t + 3])?,
        eso_error_max_m_s2: num(f[t + 4])?,
        peak_tau_u_n: num(f[t + 5])?,
        peak_tau_r_nm: num(f[t + 6])?,
        altitude_error_m: num(f[t + 7])?,
        encounters: int(f[t + 8])?,
        compliant: int(f[t + 9])?,
        near_misses: int(f[t + 10])?,
        note: f[t + 11].to_string(),
    })
}

/// The journal of a campaign under way (`runs.journal`): the `runs.csv` header and a check
/// column, then one line per finished run, in the order the runs finished. Appended and
/// flushed run by run, it is what `petrel sweep --resume` continues from.
pub fn journal_header(vary: &[Vary]) -> String {
    format!("{},check\n", header(vary).join(","))
}

/// A run's journal line: its `runs.csv` row and the row's FNV-1a hash, with the newline.
pub fn journal_line(row: &RunRow) -> String {
    let text = row_csv(row);
    format!("{text},{:016x}\n", fnv1a(text.as_bytes()))
}

/// The runs a journal holds, each once, and how many of its lines were not whole (a line cut
/// by a kill, a corrupted or repeated one), which are left to be run again.
///
/// # Errors
/// A header that does not match `vary`: the journal of another campaign.
pub fn parse_journal(text: &str, vary: &[Vary]) -> Result<(Vec<RunRow>, usize), SweepError> {
    let Some(rest) = text.strip_prefix(&journal_header(vary)) else {
        return Err(SweepError::Header);
    };
    let (mut rows, mut dropped) = (Vec::<RunRow>::new(), 0);
    let mut seen = std::collections::BTreeSet::new();
    // A line counts only with its newline: the last one may have been cut mid-write.
    for line in rest.split_inclusive('\n') {
        let whole = line
            .strip_suffix('\n')
            .and_then(|l| l.rsplit_once(','))
            .filter(|(text, check)| *check == format!("{:016x}", fnv1a(text.as_bytes())))
            .and_then(|(text, _)| parse_row(text, vary).ok())
            .filter(|row| seen.insert(row.run));
        match whole {
            Some(row) => rows.push(row),
            None => dropped += 1,
        }
    }
    Ok((rows, dropped))
}

/// The 64-bit FNV-1a hash: a check that a journal line is the one written.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// Quantiles of a sample.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Quantiles {
    /// Number of finite values.
    pub count: usize,
    /// Smallest.
    pub min: Option<f64>,
    /// 5th percentile.
    pub p05: Option<f64>,
    /// 25th.
    pub p25: Option<f64>,
    /// Median.
    pub p50: Option<f64>,
    /// 75th.
    pub p75: Option<f64>,
    /// 95th.
    pub p95: Option<f64>,
    /// Largest.
    pub max: Option<f64>,
}

impl Quantiles {
    /// Quantiles (nearest rank) of the finite values.
    pub fn of(values: impl Iterator<Item = f64>) -> Self {
        let mut v: Vec<f64> = values.filter(|x| x.is_finite()).collect();
        v.sort_by(f64::total_cmp);
        let q = |p: f64| {
            (!v.is_empty())
                .then(|| v[((p * (v.len() - 1) as f64).round() as usize).min(v.len() - 1)])
        };
        Self {
            count: v.len(),
            min: q(0.0),
            p05: q(0.05),
            p25: q(0.25),
            p50: q(0.5),
            p75: q(0.75),
            p95: q(0.95),
            max: q(1.0),
        }
    }
}

/// `aggregate.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Aggregate {
    /// Runs in the rows.
    pub runs: usize,
    /// Runs that completed.
    pub ok: usize,
    /// Runs whose scenario the draws made invalid.
    pub invalid: usize,
    /// Runs that diverged.
    pub diverged: usize,
    /// Completed runs with at least one collision.
    pub collided: usize,
    /// collided / ok.
    pub collision_rate: Option<f64>,
    /// Smallest USV distance per run (m).
    pub min_distance_m: Quantiles,
    /// Largest tracking error over the last 10 s per run (m).
    pub tracking_error_max_m: Quantiles,
    /// Largest ESO error per run (m/s²).
    pub eso_error_max_m_s2: Quantiles,
    /// Encounters the COLREGs assessment judged, over the completed runs.
    pub encounters: usize,
    /// compliant / encounters over the completed runs.
    pub compliance_rate: Option<f64>,
    /// Near misses over the completed runs.
    pub near_misses: usize,
}

impl Aggregate {
    /// The statistics of `rows`.
    pub fn of(rows: &[RunRow]) -> Self {
        let ok: Vec<&RunRow> = rows.iter().filter(|r| r.status == RunStatus::Ok).collect();
        let collided = ok.iter().filter(|r| r.collisions > 0).count();
        let encounters = ok.iter().map(|r| r.encounters).sum();
        Self {
            runs: rows.len(),
            ok: ok.len(),
            invalid: rows
                .iter()
                .filter(|r| r.status == RunStatus::Invalid)
                .count(),
            diverged: rows
                .iter()
                .filter(|r| r.status == RunStatus::Diverged)
                .count(),
            collided,
            collision_rate: (!ok.is_empty()).then(|| collided as f64 / ok.len() as f64),
            min_distance_m: Quantiles::of(ok.iter().map(|r| r.min_distance_m)),
            tracking_error_max_m: Quantiles::of(ok.iter().map(|r| r.tracking_error_max_m)),
            eso_error_max_m_s2: Quantiles::of(ok.iter().map(|r| r.eso_error_max_m_s2)),
            encounters,
            compliance_rate: (encounters > 0)
                .then(|| ok.iter().map(|r| r.compliant).sum::<usize>() as f64 / encounters as f64),
            near_misses: ok.iter().map(|r| r.near_misses).sum(),
        }
    }
}
