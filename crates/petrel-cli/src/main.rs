//! `petrel`: run and check formation-control scenarios.
//!
//! * `petrel run SCENARIO --out DIR [--avoidance improved|classic|none] [--safety none|cbf]`
//!   writes `timeseries.csv`, `events.csv`, `encounters.csv`,
//!   `summary.json` and `figures/*.png|svg` into DIR and prints a summary table.
//! * `petrel check SCENARIO [--exact]` validates a scenario and prints the graph summary (L + B
//!   eigenvalues, Theorem 4), the ESO bound and the formation gain check.
//!
//! * `petrel generate --usvs N …` writes a scenario for a large team.
//! * `petrel sweep SCENARIO --runs N …` runs a Monte Carlo campaign; `petrel merge` combines
//!   shards.
//!
//! Exit status: 0 on success, 2 on an invalid scenario or command line, 1 when a run fails
//! (divergence, I/O), 130 when interrupted (SIGINT/SIGTERM). Every output file is written to a
//! temporary name and renamed when complete, and an interrupt stops output between files, so
//! an interrupted run leaves complete files or none. Each phase is announced on stderr, one
//! line each: `simulating SCENARIO`, `writing FILE`, `drawing FILE`.

/// `println!` that ignores a closed stdout (`petrel check … | head` must not panic).
macro_rules! say {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($t)*);
    }};
}

/// One line on stderr per phase of a run (`simulating …`, `writing …`, `drawing …`), so whoever
/// interrupts it knows what was under way; a closed stderr is ignored.
macro_rules! phase {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($t)*);
    }};
}

mod animate;
mod campaign;
mod curve;
mod figures;

use clap::{Parser, Subcommand};
use petrel_consensus::GraphKind;
use petrel_consensus::spectral::{GainBounds, Interval, Method, Strategy, TOLERANCE, Verdict};
use petrel_sim::generate::{GenerateError, GenerateSpec, GraphShape, Layout, generate};
use petrel_sim::laws::Safety;
use petrel_sim::record::Detail;
use petrel_sim::scenario::{AgentConfig, AvoidanceLaw, CollisionCriterion, SafetyFilterKind};
use petrel_sim::sweep::{Shard, ShardSpec, SweepError, SweepSpec, Vary};
use petrel_sim::{Recording, Scenario, ScenarioError, SimError, Simulation, Summary};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

#[derive(Parser)]
#[command(
    name = "petrel",
    version,
    about = "Formation control of UAV–USV teams with COLREGs-aware collision avoidance"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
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
            "shard_count", "avoidance", "no_avoidance", "safety", "out",
        ])]
        resume: Option<PathBuf>,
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

/// A failure and its exit status.
pub(crate) struct Failure {
    status: u8,
    message: String,
}

impl From<ScenarioError> for Failure {
    fn from(e: ScenarioError) -> Self {
        let message = match &e {
            ScenarioError::Invalid(list) => format!(
                "invalid scenario ({} error{}):\n  {}",
                list.len(),
                if list.len() == 1 { "" } else { "s" },
                e.to_string().replace('\n', "\n  ")
            ),
            _ => format!("invalid scenario: {e}"),
        };
        Self { status: 2, message }
    }
}

/// Exit statuses, in one place: 2 for what the user gave (a scenario, a campaign, a spec),
/// 1 for a run that failed, 130 for an interrupt.
impl From<SimError> for Failure {
    fn from(e: SimError) -> Self {
        match e {
            SimError::Interrupted { .. } => Self {
                status: 130,
                message: format!("{e}; nothing written"),
            },
            other => failure(other.to_string()),
        }
    }
}

impl From<SweepError> for Failure {
    fn from(e: SweepError) -> Self {
        let status = match e {
            SweepError::ThreadPool(_) => 1,
            _ => 2,
        };
        Self {
            status,
            message: e.to_string(),
        }
    }
}

impl From<GenerateError> for Failure {
    fn from(e: GenerateError) -> Self {
        Self {
            status: 2,
            message: e.to_string(),
        }
    }
}

pub(crate) fn failure(message: String) -> Failure {
    Failure { status: 1, message }
}

impl Failure {
    /// A mistake in what the user gave (exit status 2).
    pub(crate) fn usage(message: String) -> Self {
        Self { status: 2, message }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run {
            scenario,
            out,
            avoidance,
            no_avoidance,
            safety,
            no_figures,
            metrics_only,
            mcap,
            mcap_rate,
            threads,
        } => run(
            &scenario,
            &out,
            Overrides {
                avoidance: law_override(avoidance, no_avoidance),
                safety,
            },
            &Outputs {
                figures: !(no_figures || metrics_only),
                metrics_only,
                mcap: mcap.map(|path| (path, mcap_rate)),
            },
            threads,
        ),
        Command::Check { scenario, exact } => check(&scenario, exact),
        Command::Generate {
            usvs,
            uavs,
            layout,
            graph,
            seed,
            duration,
            tau_u,
            tau_r,
            collision_criterion,
            out,
        } => {
            let mut spec = GenerateSpec::new(usvs, uavs, layout, graph, seed);
            spec.duration = duration;
            spec.usv_limits = (tau_u, tau_r);
            spec.criterion = collision_criterion;
            generate(&spec).map_err(Failure::from).and_then(|text| {
                write_atomic(&out, |w| w.write_all(text.as_bytes()))?;
                say!("wrote {} ({} USVs, {} UAVs)", out.display(), usvs, uavs);
                Ok(())
            })
        }
        Command::Sweep {
            scenario,
            runs,
            seed,
            vary,
            jitter,
            heading_jitter,
            shard,
            shard_count,
            threads,
            avoidance,
            no_avoidance,
            safety,
            out,
            resume,
        } => match (resume, scenario, runs, out) {
            (Some(dir), ..) => campaign::resume(&dir, threads),
            (None, Some(scenario), Some(runs), Some(out)) => {
                let spec = SweepSpec {
                    runs,
                    seed,
                    vary,
                    jitter,
                    heading_jitter_deg: heading_jitter,
                };
                let overrides = Overrides {
                    avoidance: law_override(avoidance, no_avoidance),
                    safety,
                };
                resolve_shard(shard, shard_count).and_then(|shard| {
                    campaign::sweep(&scenario, &spec, shard, threads, overrides, &out)
                })
            }
            // clap requires all three without --resume.
            _ => Err(Failure::usage(
                "sweep needs SCENARIO, --runs and --out".into(),
            )),
        },
        Command::Curve(args) => curve::curve(&args),
        Command::Animate(args) => animate::animate(&args).map(|frames| {
            say!("wrote {} ({frames} frames)", args.out_path().display());
        }),
        Command::Merge { dirs, out } => campaign::merge(&dirs, &out),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("petrel: {}", f.message);
            ExitCode::from(f.status)
        }
    }
}

/// The shard `--shard` names, read from the job scheduler's environment for `auto` (with
/// `--shard-count`), and said.
fn resolve_shard(shard: Option<ShardSpec>, count: Option<usize>) -> Result<Option<Shard>, Failure> {
    let shard = match shard {
        None => return Ok(None),
        Some(ShardSpec::Given(shard)) => shard,
        Some(ShardSpec::Auto) => Shard::from_scheduler(|name| std::env::var(name).ok(), count)
            .map_err(|e| Failure::usage(e.to_string()))?,
    };
    say!("shard {}/{}", shard.index, shard.count);
    Ok(Some(shard))
}

/// Set by SIGINT/SIGTERM: the run stops at its next progress report, and output stops before
/// the next file, so every file written is complete.
fn interrupt_flag() -> Result<Arc<AtomicBool>, Failure> {
    let flag = Arc::new(AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(signal, Arc::clone(&flag))
            .map_err(|e| failure(format!("cannot handle signals: {e}")))?;
    }
    Ok(flag)
}

/// Fails with status 130 when an interrupt arrived.
fn check_interrupt(flag: &AtomicBool, out: &Path) -> Result<(), Failure> {
    if flag.load(Ordering::Relaxed) {
        Err(Failure {
            status: 130,
            message: format!("interrupted; every file in {} is complete", out.display()),
        })
    } else {
        Ok(())
    }
}

/// The avoidance law asked for on the command line, if any (`--no-avoidance` is `none`).
fn law_override(law: Option<AvoidanceLaw>, none: bool) -> Option<AvoidanceLaw> {
    if none { Some(AvoidanceLaw::None) } else { law }
}

/// Laws the command line sets in place of the scenario's.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Overrides {
    /// `--avoidance` / `--no-avoidance`.
    pub avoidance: Option<AvoidanceLaw>,
    /// `--safety`.
    pub safety: Option<SafetyFilterKind>,
}

impl Overrides {
    /// The scenario with the overrides applied.
    pub(crate) fn apply(self, mut scenario: Scenario) -> Scenario {
        if let Some(law) = self.avoidance {
            scenario = scenario.with_avoidance(law);
        }
        if let Some(filter) = self.safety {
            scenario = scenario.with_safety(filter);
        }
        scenario
    }

    /// The overrides as (table, key, value) entries of a scenario file.
    pub(crate) fn entries(self) -> Vec<(&'static str, &'static str, &'static str)> {
        let avoidance = self.avoidance.map(|l| ("avoidance", "law", l.name()));
        let safety = self.safety.map(|f| ("safety", "filter", f.name()));
        avoidance.into_iter().chain(safety).collect()
    }
}

/// What `run` writes besides the summary and the events.
struct Outputs {
    figures: bool,
    /// No time series (and so no figures).
    metrics_only: bool,
    /// An MCAP file and its frame rate (Hz).
    mcap: Option<(PathBuf, f64)>,
}

type McapFile = petrel_sim::foxglove::McapExport<std::io::BufWriter<std::fs::File>>;

/// The MCAP exporter writing to `path`'s temporary file (renamed by [`finish_mcap`]).
fn start_mcap(path: &Path, scenario: &Scenario, rate: f64) -> Result<McapFile, Failure> {
    let io = |e: std::io::Error| failure(format!("cannot write {}: {e}", path.display()));
    let partial = path.with_extension("partial");
    let file = std::fs::File::create(&partial).map_err(io)?;
    let w = std::io::BufWriter::new(file);
    petrel_sim::foxglove::McapExport::new(w, scenario, rate).map_err(|e| {
        let _ = std::fs::remove_file(&partial);
        match e {
            petrel_sim::foxglove::ExportError::Rate(_) => {
                Failure::usage(format!("--mcap-rate: {e}"))
            }
            petrel_sim::foxglove::ExportError::Mcap(_) => {
                failure(format!("{}: {e}", path.display()))
            }
        }
    })
}

/// Completes the MCAP file: the summary section, then the rename.
fn finish_mcap(export: McapFile, path: &Path) -> Result<(), Failure> {
    let io = |e: String| failure(format!("cannot write {}: {e}", path.display()));
    phase!("writing {}", path.display());
    let (summary, w) = export.finish().map_err(|e| io(e.to_string()))?;
    w.into_inner()
        .map_err(|e| io(e.into_error().to_string()))?
        .sync_all()
        .map_err(|e| io(e.to_string()))?;
    std::fs::rename(path.with_extension("partial"), path).map_err(|e| io(e.to_string()))?;
    say!(
        "  wrote {} ({} frames, {} messages)",
        path.display(),
        summary.frames,
        summary.messages
    );
    Ok(())
}

fn run(
    path: &Path,
    out: &Path,
    overrides: Overrides,
    outputs: &Outputs,
    threads: usize,
) -> Result<(), Failure> {
    let stop = interrupt_flag()?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| failure(format!("cannot start {threads} threads: {e}")))?;
    let scenario = overrides.apply(Scenario::load(path)?);
    let law = scenario.avoidance_law().name();
    let bar = indicatif::ProgressBar::new(100);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} simulating [{bar:40}] {pos}% ({elapsed})",
        )
        .map_err(|e| failure(e.to_string()))?
        .progress_chars("=> "),
    );
    let mut export = match &outputs.mcap {
        Some((file, rate)) => Some(start_mcap(file, &scenario, *rate)?),
        None => None,
    };
    let started = std::time::Instant::now();
    phase!("simulating {}", path.display());
    let detail = if outputs.metrics_only {
        Detail::Metrics
    } else {
        Detail::Full
    };
    // On one of the pool's threads, so that the step's parallel parts share the work with
    // it rather than wake it.
    let rec = pool
        .install(|| {
            Simulation::new(&scenario)
                .with_threads(pool.current_num_threads())
                .run_recorded_with(
                    detail,
                    &mut export,
                    |f| {
                        // Short runs finish before a bar would help; draw it only after a moment.
                        if started.elapsed().as_millis() > 300 {
                            bar.set_position((f * 100.0) as u64);
                        }
                    },
                    &stop,
                )
        })
        .map_err(Failure::from);
    bar.finish_and_clear();
    let rec = match rec {
        Ok(rec) => rec,
        Err(e) => {
            // No half-written MCAP file is left behind.
            if let Some((file, _)) = &outputs.mcap {
                drop(export);
                let _ = std::fs::remove_file(file.with_extension("partial"));
            }
            return Err(e);
        }
    };
    let name = if scenario.name().is_empty() {
        path.display().to_string()
    } else {
        scenario.name().to_string()
    };
    let summary = Summary::of(&rec, &name, law, scenario.duration());
    std::fs::create_dir_all(out)
        .map_err(|e| failure(format!("cannot create {}: {e}", out.display())))?;
    check_interrupt(&stop, out)?;
    if let (Some(export), Some((file, _))) = (export, &outputs.mcap) {
        finish_mcap(export, file)?;
    }
    if !outputs.metrics_only {
        write_atomic(&out.join("timeseries.csv"), |w| rec.write_csv(w))?;
        check_interrupt(&stop, out)?;
    }
    write_atomic(&out.join("events.csv"), |w| rec.write_events_csv(w))?;
    check_interrupt(&stop, out)?;
    write_atomic(&out.join("encounters.csv"), |w| rec.write_encounters_csv(w))?;
    check_interrupt(&stop, out)?;
    let json = serde_json::to_string_pretty(&summary).map_err(|e| failure(e.to_string()))?;
    write_atomic(&out.join("summary.json"), |w| writeln!(w, "{json}"))?;
    check_interrupt(&stop, out)?;
    // The scenario file beside its outputs, for `petrel animate` (the summary names any
    // law the command line overrode).
    let text = std::fs::read_to_string(path)
        .map_err(|e| failure(format!("cannot read {}: {e}", path.display())))?;
    write_atomic(&out.join("scenario.toml"), |w| w.write_all(text.as_bytes()))?;
    check_interrupt(&stop, out)?;
    let label = if law == "none" {
        "without collision avoidance".to_string()
    } else {
        format!("with {law} collision avoidance")
    };
    if outputs.figures {
        figures::write_all(&rec, &out.join("figures"), &label, &stop).map_err(failure)?;
        check_interrupt(&stop, out)?;
    }
    print_table(&summary, &rec, out);
    Ok(())
}

/// Writes through a temporary file in the same directory, renamed when complete, so a reader
/// never sees a half-written file.
fn write_atomic(
    path: &Path,
    body: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> std::io::Result<()>,
) -> Result<(), Failure> {
    let tmp = path.with_extension("partial");
    let io = |e: std::io::Error| failure(format!("cannot write {}: {e}", path.display()));
    let file = std::fs::File::create(&tmp).map_err(io)?;
    phase!("writing {}", path.display());
    let mut w = std::io::BufWriter::new(file);
    body(&mut w).map_err(io)?;
    w.into_inner()
        .map_err(|e| io(e.into_error()))?
        .sync_all()
        .map_err(io)?;
    std::fs::rename(&tmp, path).map_err(io)
}

/// The run table's lines on the radio, the switching graph and a team that did not settle.
fn print_communication_lines(s: &Summary) {
    if let Some(w) = &s.switching {
        let times: Vec<String> = w
            .time_in_graph_s
            .iter()
            .map(|t| format!("{t:.1}"))
            .collect();
        say!(
            "  graph switches         {}, time in each graph [{}] s",
            w.switches,
            times.join(", ")
        );
    }
    if let Some(c) = &s.communication {
        say!(
            "  communication          {:.1} % of {} packets delivered, states {:.3} s old on \
             average, {} link changes",
            100.0 * c.delivered_fraction,
            c.packets,
            c.mean_age_s,
            c.link_changes
        );
    }
    if let Some(u) = &s.unsettled {
        say!(
            "  warning: the tracking error did not settle: {}'s swung by {:.3} m over the last \
             10 s (the team oscillates or diverges)",
            u.agent,
            u.swing_m
        );
    }
}

fn print_table(s: &Summary, rec: &Recording, out: &Path) {
    let opt = |v: Option<f64>, unit: &str| {
        v.map_or_else(|| "—".to_string(), |v| format!("{v:.3} {unit}"))
    };
    say!(
        "{} — avoidance: {}, {} s, {} steps",
        s.scenario,
        s.avoidance,
        s.duration_s,
        s.steps
    );
    let pair = s.min_distance_pair.as_ref().map_or_else(String::new, |p| {
        format!(
            " ({}–{} at {:.2} s)",
            p[0],
            p[1],
            s.min_distance_t_s.unwrap_or(0.0)
        )
    });
    say!(
        "  min USV distance       {}{pair}",
        opt(s.min_distance_m, "m")
    );
    let hull_pair = s
        .min_hull_clearance_pair
        .as_ref()
        .map_or_else(String::new, |p| {
            format!(
                " ({}–{} at {:.2} s)",
                p[0],
                p[1],
                s.min_hull_clearance_t_s.unwrap_or(0.0)
            )
        });
    say!(
        "  min hull clearance     {}{hull_pair}",
        opt(s.min_hull_clearance_m, "m")
    );
    if let (Some(c), Some([usv, obstacle]), Some(t)) = (
        s.min_obstacle_clearance_m,
        &s.min_obstacle_clearance_pair,
        s.min_obstacle_clearance_t_s,
    ) {
        say!(
            "  min obstacle clearance {c:.3} m ({usv}–{obstacle} at {t:.2} s), {} contacts",
            s.obstacle_contacts.len()
        );
    }
    print_communication_lines(s);
    let criterion = if s.collision_criterion == "hull" {
        "hulls touching".to_string()
    } else {
        format!("d ≤ {} m", s.collision_distance_m)
    };
    say!(
        "  collisions ({criterion})  {}{}",
        s.collisions.len(),
        s.first_collision_s
            .map_or_else(String::new, |t| format!(", first at {t:.2} s"))
    );
    say!(
        "  peak τ_u / τ_r         {:.1} N / {:.1} N·m",
        s.peak_tau_u_n,
        s.peak_tau_r_nm
    );
    say!(
        "  altitude error, last 10 s  {:.4} m",
        s.altitude_error_last10s_m
    );
    say!(
        "  {:<8} {:>18} {:>20}",
        "agent",
        "track err 10 s (m)",
        "ESO err >10 s (m/s²)"
    );
    let names = listed_agents(s, rec);
    for name in &names {
        say!(
            "  {:<8} {:>18.4} {:>20.4}",
            name,
            s.tracking_error_last10s_m[*name],
            s.eso_error_max_m_s2[*name]
        );
    }
    if rec.names.len() > names.len() {
        say!(
            "  … the {} worst trackers of {}; every agent is in summary.json",
            names.len(),
            rec.names.len()
        );
    }
    say!("  wrote {}", out.display());
}

/// Agents listed by `run`; larger teams list their worst trackers.
const LISTED_AGENTS: usize = 20;

/// The agents `run` lists: all of a team of up to [`LISTED_AGENTS`], else its worst trackers
/// (summary.json has every agent), ties in agent order.
fn listed_agents<'a>(s: &Summary, rec: &'a Recording) -> Vec<&'a String> {
    if rec.names.len() <= LISTED_AGENTS {
        return rec.names.iter().collect();
    }
    // Each agent's error looked up once, not by name at every comparison of the sort (a
    // 10 000-agent run spent 280 M instructions there).
    let mut worst: Vec<(f64, &String)> = (rec.names.iter())
        .map(|n| (s.tracking_error_last10s_m[n], n))
        .collect();
    worst.sort_by(|a, b| b.0.total_cmp(&a.0));
    worst.truncate(LISTED_AGENTS);
    worst.into_iter().map(|(_, n)| n).collect()
}

/// Eigenvalues `check` lists one by one when it has them all; otherwise it gives the count
/// and the extremes.
const LISTED_EIGENVALUES: usize = 50;

/// How an eigenvalue figure was obtained, for `check`'s output.
fn method_note(m: Method) -> String {
    match m {
        Method::Dense => "dense".into(),
        Method::Sparse => format!(
            "sparse Cholesky + Lanczos or Collatz-Wielandt bounds, certified to relative width {TOLERANCE:.0e}"
        ),
    }
}

/// An interval as one number when it is exact, else its midpoint and both ends.
fn interval(i: Interval) -> String {
    if i.upper <= i.lower {
        format!("{:.4}", i.lower)
    } else {
        format!("{:.6e} in [{:.6e}, {:.6e}]", i.mid(), i.lower, i.upper)
    }
}

fn check(path: &Path, exact: bool) -> Result<(), Failure> {
    let s = Scenario::load(path)?;
    say!(
        "{}: valid",
        if s.name().is_empty() {
            path.display().to_string()
        } else {
            s.name().to_string()
        }
    );
    say!(
        "  {} agents ({} UAV, {} USV), {} s at {} Hz ({} steps, {} RK4 sub-steps)",
        s.agents().len(),
        s.agents().iter().filter(|a| a.is_uav()).count(),
        s.agents().iter().filter(|a| !a.is_uav()).count(),
        s.duration(),
        s.control_rate(),
        s.steps(),
        s.substeps()
    );
    let g = s.graph();
    let k: Vec<f64> = s.agents().iter().map(AgentConfig::gain).collect();
    let zeta: Vec<f64> = k.iter().map(|k| k / 4.0).collect();
    let strategy = if exact {
        Strategy::Exact
    } else {
        Strategy::Auto
    };
    let analysis = g
        .analyse(strategy, Some((&k, &zeta)))
        .map_err(|e| failure(e.to_string()))?;
    let e = &analysis.extremes;
    say!("graph: {:?}, {} links", g.kind(), g.link_count());
    let part = if g.kind() == GraphKind::Directed {
        "real parts of "
    } else {
        ""
    };
    match (&e.all, e.method) {
        (Some(all), _) if all.len() <= LISTED_EIGENVALUES => say!(
            "  {part}eigenvalues of L + B (dense): [{}]",
            all.iter()
                .map(|l| format!("{l:.4}"))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        _ => say!(
            "  {} {part}eigenvalues of L + B ({}): smallest {}, largest {}",
            e.count,
            method_note(e.method),
            interval(e.min),
            interval(e.max)
        ),
    }
    say!(
        "  Theorem 4: L + B {} (smallest eigenvalue {})",
        match analysis.theorem4 {
            Verdict::Holds if g.kind() == GraphKind::Directed =>
                "has every eigenvalue in the right half-plane",
            Verdict::Holds => "is positive definite",
            Verdict::Fails => "is NOT positive definite",
            Verdict::Undecided => "is undecided at this tolerance (try --exact)",
        },
        interval(e.min)
    );
    let margin = print_delay_margin(g.kind(), &k, e.max.upper);
    let margin = print_switching(&s, &k, strategy, margin)?;
    print_communication(&s, margin);
    if let Some(p) = s.eso_params() {
        let b = petrel_observer::EsoBound::new(&p, &nalgebra::Matrix3::identity())
            .map_err(|e| failure(e.to_string()))?;
        say!(
            "observer: ESO, epsilon = {:.4} s (omega_o = {:.1} rad/s), omega_o*dt = {:.3}",
            p.epsilon,
            1.0 / p.epsilon,
            s.dt() / p.epsilon
        );
        say!(
            "  Lyapunov (39) with Q = I: residual {:.1e}, P eigenvalues [{:.4}, {:.4}]",
            b.residual(&p),
            b.p_min,
            b.p_max
        );
        say!(
            "  bound (38): |F - F^| <= {:.4} x max|dF/dt| (paper's radius {:.4} x max|dF/dt|)",
            b.ultimate(1.0),
            b.radius_38(1.0)
        );
    } else {
        say!("observer: none (F^ = 0)");
    }
    if let Some(c) = &analysis.gains {
        print_gain_condition(&k, c, e.method);
    }
    print_collision_laws(&s);
    Ok(())
}

/// `check`'s line on the delay margin of the consensus part, for gains `k` and the largest
/// eigenvalue `lambda_max` of L + B (`docs/paper-deviations.md`); the margin (s) when computed.
fn print_delay_margin(kind: GraphKind, k: &[f64], lambda_max: f64) -> Option<f64> {
    if kind == GraphKind::Undirected {
        // The largest mode k·λ bounds the margin from below (exact for equal gains).
        let mu = k.iter().copied().fold(0.0, f64::max) * lambda_max;
        let margin = petrel_consensus::delay::delay_margin(mu);
        say!(
            "  delay margin: errors (22)-(23) up to {margin:.4} s old keep the team stable \
             (k_max * lambda_max = {mu:.4} 1/s^2, oscillating at {:.3} rad/s beyond)",
            petrel_consensus::delay::crossover(mu)
        );
        Some(margin)
    } else {
        say!("  delay margin: not computed for directed graphs");
        None
    }
}

/// `check`'s lines on the graphs the team switches to (`[[graph.switch]]`), each with its
/// Theorem 4 verdict and delay margin, for gains `k`; the smallest margin of all the graphs,
/// `margin` being `[graph]`'s.
fn print_switching(
    s: &Scenario,
    k: &[f64],
    strategy: Strategy,
    mut margin: Option<f64>,
) -> Result<Option<f64>, Failure> {
    let schedule = s.graph_schedule();
    match &schedule {
        petrel_sim::switching::GraphSchedule::Fixed => return Ok(margin),
        petrel_sim::switching::GraphSchedule::Timed(_) => {
            say!("switching: {} graphs at given times", s.graphs().len());
        }
        petrel_sim::switching::GraphSchedule::Markov { mean_dwell_s, .. } => say!(
            "switching: a Markov chain among {} graphs, {mean_dwell_s} s between jumps on average",
            s.graphs().len()
        ),
    }
    let times = match schedule {
        petrel_sim::switching::GraphSchedule::Timed(t) => t,
        _ => Vec::new(),
    };
    for (n, g) in s.graphs().iter().enumerate().skip(1) {
        let analysis = g
            .analyse(strategy, None)
            .map_err(|e| failure(e.to_string()))?;
        let e = &analysis.extremes;
        let when = times
            .iter()
            .find(|&&(_, graph)| graph == n)
            .map_or(String::new(), |(t, _)| format!(" from t = {t} s"));
        let mode_margin = (g.kind() == GraphKind::Undirected).then(|| {
            let mu = k.iter().copied().fold(0.0, f64::max) * e.max.upper;
            petrel_consensus::delay::delay_margin(mu)
        });
        say!(
            "  graph.switch[{}]{when}: {} links, L + B {} (smallest eigenvalue {}){}",
            n - 1,
            g.link_count(),
            match analysis.theorem4 {
                Verdict::Holds => "satisfies Theorem 4",
                Verdict::Fails => "does NOT satisfy Theorem 4",
                Verdict::Undecided => "is undecided at this tolerance (try --exact)",
            },
            interval(e.min),
            mode_margin.map_or(String::new(), |m| format!(", delay margin {m:.4} s"))
        );
        // Every graph has `[graph]`'s direction: both margins or neither.
        margin = margin.zip(mode_margin).map(|(a, b)| a.min(b));
    }
    Ok(margin)
}

/// `check`'s lines on the radio (`docs/communication.md`): its parameters, and warnings when
/// its worst age exceeds the delay `margin` or its range leaves agents cut off at t = 0.
fn print_communication(s: &Scenario, margin: Option<f64>) {
    let c = s.communication();
    if c.is_ideal() {
        say!("communication: ideal");
        return;
    }
    let channel = petrel_formation::RadioChannel::new(*c, s.agents().len(), s.dt())
        .expect("validated scenario");
    say!(
        "communication: {:.1} packets/s, latency {} s + jitter {} s, loss {}{}, range {} m, {}, \
         own state {}",
        1.0 / channel.period(),
        c.latency_s,
        c.jitter_s,
        c.loss,
        if c.burst > 0.0 {
            format!(" in bursts of {} packets", c.burst)
        } else {
            String::new()
        },
        c.range_m,
        if c.extrapolate {
            "extrapolated"
        } else {
            "held"
        },
        if c.self_delay { "delayed" } else { "current" }
    );
    // The age of a state in use when no packet is lost: the latency, the jitter and up to a
    // broadcast period.
    let age = c.latency_s + c.jitter_s + channel.period();
    if let Some(margin) = margin.filter(|m| age > *m) {
        say!(
            "  warning: states up to {age:.4} s old exceed the delay margin {margin:.4} s; \
             it is exact when own state is delayed too (self_delay), and conservative when \
             it is current"
        );
    }
    if let Some(mut watch) = petrel_sim::links::LinkWatch::of(s) {
        let sim = Simulation::new(s);
        let positions: Vec<_> = sim
            .bodies()
            .iter()
            .map(petrel_sim::body::Body::position)
            .collect();
        watch.update(&positions, |_| {});
        let cut: Vec<&str> = watch.cut_off().map(|i| s.agents()[i].name()).collect();
        if !cut.is_empty() {
            say!(
                "  warning: at t = 0 the graph within {} m leaves {} without a path to the \
                 leader: {}",
                c.range_m,
                cut.len(),
                cut.join(", ")
            );
        }
    }
}

/// `check`'s lines on the avoidance law and, with the CBF filter, whether its range sees every
/// pair in time.
fn print_collision_laws(s: &Scenario) {
    let a = s.avoidance_params();
    say!(
        "avoidance: {:?}, collision distance 2r1 = {} m, r2 = {} m, r3 = {} m",
        s.avoidance_law(),
        a.collision_distance(),
        a.r2,
        a.r3
    );
    if let Safety::Cbf(f) = s.safety() {
        let (range, needed) = (f.params().range, f.needed_range(s.agents().len()));
        say!(
            "safety: cbf, collision criterion {}, range {range} m; a pair closing at twice the \
             speed cap needs more than {needed:.2} m: {}",
            s.collision_criterion().name(),
            if range > needed {
                "ok"
            } else {
                "TOO SHORT (docs/safety.md, assumption 6)"
            }
        );
    }
}

/// `check`'s lines on the gain condition of (43)–(46).
fn print_gain_condition(k: &[f64], c: &GainBounds, method: Method) {
    let (lo, hi) = (
        k.iter().copied().fold(f64::INFINITY, f64::min),
        k.iter().copied().fold(0.0, f64::max),
    );
    if hi <= lo {
        say!("formation gain k = {lo} for every agent, Young constants zeta = k/4");
    } else {
        say!(
            "formation gains k in [{lo}, {hi}] over {} agents, Young constants zeta = k/4",
            k.len()
        );
    }
    say!(
        "  condition of (43)-(46): lambda_min(Theta_rho - Xi) = {} -> {}",
        interval(c.lambda_min),
        match c.verdict {
            Verdict::Holds => format!("satisfied, V1 decays at rate >= {:.4} 1/s", c.decay_rate),
            Verdict::Fails =>
                "not satisfied: (47) gives no guarantee (the loop may still converge)".into(),
            Verdict::Undecided => "undecided at this tolerance (try --exact)".into(),
        }
    );
    if method == Method::Sparse {
        say!(
            "  (bounds from the extremes of L + B and rho = k - zeta in [{:.4}, {:.4}]; with uniform rho meeting the condition only lambda_min(L + B)'s interval widens them)",
            c.rho.0,
            c.rho.1
        );
    }
}
