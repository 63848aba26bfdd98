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
//! * `petrel curve SCENARIO --x PATH=V1,V2… --out DIR` draws a metric against a parameter.
//! * `petrel animate RUN_DIR --out FILE.gif` animates a finished run.
//!
//! Exit status: 0 on success, 2 on an invalid scenario or command line, 1 when a run fails
//! (divergence, I/O), 130 when interrupted (SIGINT/SIGTERM). Every output file is written to a
//! temporary name and renamed when complete, and an interrupt stops output between files, so
//! an interrupted run leaves complete files or none. Each phase is announced on stderr, one
//! line each: `simulating SCENARIO`, `writing FILE`, `drawing FILE`.

use crate::cli::{Cli, Command};
use crate::cmd::check::check;
use crate::cmd::run::run;
use crate::cmd::{Overrides, animate, campaign, curve};
use crate::failure::Failure;
use crate::output::{Outputs, write_atomic};
use clap::Parser;
use petrel_sim::generate::{GenerateSpec, generate};
use petrel_sim::scenario::AvoidanceLaw;
use petrel_sim::sweep::{Shard, ShardSpec, SweepSpec};
use std::io::Write;
use std::process::ExitCode;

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

mod cli;
mod cmd;
mod failure;
mod figures;
mod output;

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
            force,
        } => run(
            &scenario,
            &out,
            Overrides {
                avoidance: law_override(avoidance, no_avoidance),
                safety,
                force,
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
            link_cap,
            out,
        } => write_generated(
            &GenerateSpec {
                duration,
                usv_limits: (tau_u, tau_r),
                criterion: collision_criterion,
                link_cap: link_cap.0,
                ..GenerateSpec::new(usvs, uavs, layout, graph, seed)
            },
            &out,
        ),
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
            force,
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
                    force,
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
    exit_code(result)
}

/// Success, or the failure's message on stderr and its status.
fn exit_code(result: Result<(), Failure>) -> ExitCode {
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("petrel: {}", f.message);
            ExitCode::from(f.status)
        }
    }
}

/// `petrel generate`: the scenario `spec` describes, written to `out`.
fn write_generated(spec: &GenerateSpec, out: &std::path::Path) -> Result<(), Failure> {
    let text = generate(spec)?;
    write_atomic(out, |w| w.write_all(text.as_bytes()))?;
    say!(
        "wrote {} ({} USVs, {} UAVs)",
        out.display(),
        spec.usvs,
        spec.uavs
    );
    Ok(())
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

/// The avoidance law asked for on the command line, if any (`--no-avoidance` is `none`).
fn law_override(law: Option<AvoidanceLaw>, none: bool) -> Option<AvoidanceLaw> {
    if none { Some(AvoidanceLaw::None) } else { law }
}
