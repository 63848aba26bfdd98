//! The command line: every subcommand and its options, as clap reads them.

use clap::{Parser, Subcommand};

use crate::cmd::{animate, curve};
use petrel_sim::generate::{GraphShape, Layout};
use petrel_sim::scenario::{AvoidanceLaw, CollisionCriterion, SafetyFilterKind};
use petrel_sim::sweep::{ShardSpec, Vary};
use std::path::PathBuf;

#[derive(Parser)]
#[command(
    name = "petrel",
    version,
    about = "Formation control of UAV–USV teams with COLREGs-aware collision avoidance"
)]
pub(crate) struct Cli {
    #[command(subcommand)]
    pub(crate) command: Command,
}

#[derive(Subcommand)]
pub(crate) enum Command {
    /// Simulate a scenario and write its data, summary and figures.
    Run {
        /// The scenario file (TOML).
        scenario: PathBuf,
        /// Output directory (created if missing).
        #[arg(long)]
        out: PathBuf,
        /// The USVs' avoidance law, overriding the scenario's: improved, classic or none.
        #[arg(long, value_name = "LAW")]
        avoidance: Option<AvoidanceLaw>,
        /// Short for `--avoidance none` (the paper's Fig. 5 case).
        #[arg(long, conflicts_with = "avoidance")]
        no_avoidance: bool,
        /// The safety filter (USVs and UAVs), overriding the scenario's: none or cbf.
        #[arg(long, value_name = "FILTER")]
        safety: Option<SafetyFilterKind>,
        /// Skip the figures.
        #[arg(long)]
        no_figures: bool,
        /// Keep no time series (memory O(agents), for large teams): write summary.json and
        /// events.csv only, no timeseries.csv and no figures.
        #[arg(long)]
        metrics_only: bool,
        /// Also write the run as an MCAP file that Foxglove opens (docs/foxglove.md).
        #[arg(long, value_name = "FILE")]
        mcap: Option<PathBuf>,
        /// Frames per second of simulated time in the MCAP file (at most the control rate).
        #[arg(long, default_value_t = 10.0, value_name = "HZ")]
        mcap_rate: f64,
        /// Threads of a step (0: every core); teams under 64 agents step on one. The output
        /// is the same on any number.
        #[arg(long, default_value_t = 0)]
        threads: usize,
        /// Run even though the safety filter's range is shorter than its team needs (what
        /// `check` calls TOO SHORT): the filter then guarantees nothing.
        #[arg(long)]
        force: bool,
    },
    /// Validate a scenario and print its graph, observer and gain analysis.
    Check {
        /// The scenario file (TOML).
        scenario: PathBuf,
        /// Compute the whole spectrum and the gain matrix densely, at any team size (O(N³));
        /// by default teams above 32 agents get certified bounds from the sparse structure.
        #[arg(long)]
        exact: bool,
    },
    /// Write a scenario for a large team: lattice formation, crossing starts, a connected graph.
    Generate {
        /// Number of USVs.
        #[arg(long)]
        usvs: usize,
        /// Number of UAVs.
        #[arg(long, default_value_t = 0)]
        uavs: usize,
        /// Start layout: lattice, ring or random.
        #[arg(long, default_value = "lattice")]
        layout: Layout,
        /// Graph: knn:K, ring or geometric:R.
        #[arg(long, default_value = "knn:4")]
        graph: GraphShape,
        /// Random seed.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Simulated time (s).
        #[arg(long, default_value_t = 60.0)]
        duration: f64,
        /// Every USV's surge force limit |τ_u| (N).
        #[arg(long, default_value_t = 20.0)]
        tau_u: f64,
        /// Every USV's yaw moment limit |τ_r| (N·m).
        #[arg(long, default_value_t = 10.0)]
        tau_r: f64,
        /// What counts as a collision: hull (the footprints touching) or hand_point (the
        /// paper's 2r₁ between hand points).
        #[arg(long, default_value = "hull")]
        collision_criterion: CollisionCriterion,
        /// The consensus terms' cap `controller.link_cap` (m), or `none` for the paper's law:
        /// a neighbour held far from its slot pulls with at most this offset
        /// (`docs/safety.md`, "Time to formation").
        #[arg(long, default_value = "0.3")]
        link_cap: LinkCap,
        /// Output scenario file.
        #[arg(long)]
        out: PathBuf,
    },
    /// Run a Monte Carlo campaign of randomised runs of a scenario, in parallel.
    Sweep {
        /// The scenario file (TOML).
        #[arg(required_unless_present = "resume")]
        scenario: Option<PathBuf>,
        /// Number of runs in the whole campaign.
        #[arg(long, required_unless_present = "resume")]
        runs: Option<usize>,
        /// Campaign seed.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Draw a parameter per run: NAME=LOW..HIGH, uniformly (controller.gain=1..3,
        /// agents.usv.params.m_u=20..30), or NAME=A,B,..., one of the names
        /// (avoidance.law=improved,classic). Repeatable.
        #[arg(long)]
        vary: Vec<Vary>,
        /// Start-position jitter J (m): each start coordinate moves by a uniform draw in
        /// [−J, +J].
        #[arg(long, default_value_t = 0.3)]
        jitter: f64,
        /// USV heading jitter (degrees): each start heading turns by a uniform draw in ±this.
        #[arg(long, default_value_t = 10.0)]
        heading_jitter: f64,
        /// Run only shard I of N (runs r with r mod N = I), or `auto`: this task's shard from
        /// the job scheduler (a Slurm array's SLURM_ARRAY_TASK_ID, a Kubernetes Indexed Job's
        /// JOB_COMPLETION_INDEX; docs/cluster.md).
        #[arg(long, value_name = "I/N|auto")]
        shard: Option<ShardSpec>,
        /// The number of shards for `--shard auto` in a Kubernetes Indexed Job (its
        /// completions; or set PETREL_SHARD_COUNT).
        #[arg(long, value_name = "N")]
        shard_count: Option<usize>,
        /// Worker threads (0: every core).
        #[arg(long, default_value_t = 0)]
        threads: usize,
        /// The USVs' avoidance law in every run, overriding the scenario's: improved, classic
        /// or none.
        #[arg(long, value_name = "LAW")]
        avoidance: Option<AvoidanceLaw>,
        /// Short for `--avoidance none`.
        #[arg(long, conflicts_with = "avoidance")]
        no_avoidance: bool,
        /// The safety filter (USVs and UAVs) in every run, overriding the scenario's: none or cbf.
        #[arg(long, value_name = "FILTER")]
        safety: Option<SafetyFilterKind>,
        /// Output directory: written as runs finish, so a killed sweep can be resumed.
        #[arg(long, required_unless_present = "resume")]
        out: Option<PathBuf>,
        /// Continue the killed sweep (or shard) in this directory: its campaign, from its
        /// files; the runs already done are kept.
        #[arg(long, value_name = "OUT", conflicts_with_all = [
            "scenario", "runs", "seed", "vary", "jitter", "heading_jitter", "shard",
            "shard_count", "avoidance", "no_avoidance", "safety", "out", "force",
        ])]
        resume: Option<PathBuf>,
        /// Sweep even though the safety filter's range is shorter than the base scenario's
        /// team needs (what `check` calls TOO SHORT).
        #[arg(long)]
        force: bool,
    },
    /// Plot a metric against a parameter set to given values, a few seeded runs a point, one
    /// line per value of a second parameter (the radio's curves: `docs/communication.md`).
    Curve(curve::CurveArgs),
    /// Animate a finished run as a GIF: a top view with hulls, headings, rings, trails,
    /// traffic, obstacles and a clock.
    Animate(animate::AnimateArgs),
    /// Combine the outputs of sharded sweeps into the files one unsharded sweep writes.
    Merge {
        /// Shard output directories, directories holding them (each subdirectory with a
        /// sweep.json is a shard), or globs of them ("out/shard-*").
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
    },
}

/// `--link-cap`: a positive length (m), or `none`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkCap(pub Option<f64>);

impl std::str::FromStr for LinkCap {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        if s == "none" {
            return Ok(Self(None));
        }
        s.parse::<f64>()
            .ok()
            .filter(|c| c.is_finite() && *c > 0.0)
            .map(|c| Self(Some(c)))
            .ok_or_else(|| format!("expected a positive length in metres or `none`, got {s:?}"))
    }
}
