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

mod aggregate;
mod perturb;
mod shard;
mod table;
mod vary;

use crate::record::Detail;
use crate::{Simulation, Summary};
use petrel_core::rng::SplitMix64;
use rayon::prelude::*;
use serde::Serialize;
use std::sync::atomic::{AtomicUsize, Ordering};
use table::csv_safe;

pub use aggregate::{Aggregate, Quantiles};
pub use perturb::{RunError, run_scenario, with_field};
pub use shard::{SHARD_COUNT_VARIABLE, Shard, ShardError, ShardSpec};
pub use table::{
    RunRow, RunStatus, header, journal_header, journal_line, parse_journal, parse_runs_csv,
    runs_csv,
};
pub use vary::{Draw, Drawn, Vary};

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

/// The seed of run `r` of a campaign seeded `seed`.
pub fn run_seed(seed: u64, r: usize) -> u64 {
    let mut g = SplitMix64::new(seed ^ (r as u64).wrapping_mul(0xD1B5_4A32_D192_ED03));
    g.next_u64()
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
        arrived: 0,
        arrival_median_s: f64::NAN,
        arrival_latest_s: f64::NAN,
        free_motion_latest_s: f64::NAN,
        stalled_agents: 0,
        observer_error_agents: 0,
        drift_agents: 0,
        infeasible_steps: 0,
        note: String::new(),
    };
    let (scenario, values) = match run_scenario(base, spec, r) {
        Ok(x) => x,
        Err(RunError::Invalid(e) | RunError::Campaign { message: e, .. }) => {
            row.status = RunStatus::Invalid;
            row.note = csv_safe(&e);
            return row;
        }
    };
    row.values = values;
    let rec = match Simulation::new(&scenario).record(Detail::Metrics) {
        Ok(rec) => rec,
        Err(e) => {
            row.status = RunStatus::Diverged;
            row.note = csv_safe(&e.to_string());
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
    row.arrived = s.arrival.arrived;
    row.arrival_median_s = s.arrival.median_s.unwrap_or(f64::NAN);
    row.arrival_latest_s = s.arrival.latest_s.unwrap_or(f64::NAN);
    row.free_motion_latest_s = s.arrival.free_motion_latest_s.unwrap_or(f64::NAN);
    row.stalled_agents = s.arrival.stalled_agents;
    if let Some(a) = &s.assumptions {
        row.observer_error_agents = a.observer_error.agents;
        row.drift_agents = a.drift.agents;
    }
    row.infeasible_steps = s.safety.infeasible_steps;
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
