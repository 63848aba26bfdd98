//! Project automation, run as `cargo xtask <task>`.
//!
//! * `ci`: everything CI checks, in order: formatting, clippy with warnings denied, the test
//!   suite, the benchmarks in criterion's test mode, and the docs with warnings denied.
//! * `figures`: the paper's study (`scenarios/paper.toml`) with and without collision
//!   avoidance: full outputs into `out/paper/{with,without}_avoidance/`, and the figures copied
//!   into `docs/figures/` for the README; and the radio's curves (`petrel curve`) into
//!   `docs/figures/communication/`.
//! * `tidy` (first step of `ci`): the README and ARCHITECTURE.md name every crate and every
//!   `petrel` subcommand; no file points outside the repository; the benches' lint table is
//!   the workspace's; the study figures the README quotes are those of the pinned
//!   `docs/figures/*/summary.json`.
//! * `mutants`: breaks the code on purpose, one known way at a time, and checks that the test
//!   meant to catch each break fails (not run by `ci`: every mutant rebuilds a crate).

mod mutants;
mod tidy;

use std::process::{Command, ExitCode};

fn main() -> ExitCode {
    let result = match std::env::args().nth(1).as_deref() {
        Some("ci") => ci(),
        Some("figures") => figures(),
        Some("tidy") => tidy::run(&root()),
        Some("mutants") => mutants::run(&root()),
        _ => {
            eprintln!("usage: cargo xtask <ci|figures|tidy|mutants>");
            return ExitCode::from(2);
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(msg) => {
            eprintln!("xtask: {msg}");
            ExitCode::FAILURE
        }
    }
}

/// Runs `cargo ARGS` with `envs`, failing with the command line if it fails.
fn cargo(args: &[&str], envs: &[(&str, &str)]) -> Result<(), String> {
    let line = format!("cargo {}", args.join(" "));
    eprintln!("xtask: running {line}");
    let status = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
        .args(args)
        .envs(envs.iter().copied())
        .status()
        .map_err(|e| format!("could not start {line}: {e}"))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("{line} failed ({status})"))
    }
}

/// The workspace root.
fn root() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .canonicalize()
        .unwrap_or_else(|_| std::path::PathBuf::from(".."))
}

fn ci() -> Result<(), String> {
    eprintln!("xtask: tidy");
    tidy::run(&root())?;
    cargo(&["fmt", "--all", "--check"], &[])?;
    cargo(
        &[
            "clippy",
            "--workspace",
            "--all-targets",
            "--",
            "-D",
            "warnings",
        ],
        &[],
    )?;
    cargo(&["test", "--workspace"], &[])?;
    // Each criterion benchmark runs once, unmeasured: they compile and do not panic.
    cargo(&["test", "-p", "petrel-benches", "--benches"], &[])?;
    cargo(
        &["doc", "--workspace", "--no-deps"],
        &[("RUSTDOCFLAGS", "-D warnings")],
    )
}

fn figures() -> Result<(), String> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .canonicalize()
        .map_err(|e| e.to_string())?;
    for (case, extra) in [
        ("with_avoidance", None),
        ("without_avoidance", Some("--no-avoidance")),
    ] {
        let out = root.join("out/paper").join(case);
        let out_str = out.display().to_string();
        let mut args = vec![
            "run",
            "--release",
            "--quiet",
            "-p",
            "petrel-cli",
            "--",
            "run",
            "scenarios/paper.toml",
            "--out",
            &out_str,
        ];
        args.extend(extra);
        cargo(&args, &[])?;
        let docs = root.join("docs/figures").join(case);
        std::fs::create_dir_all(&docs)
            .map_err(|e| format!("cannot create {}: {e}", docs.display()))?;
        let figures = out.join("figures");
        let entries = std::fs::read_dir(&figures)
            .map_err(|e| format!("cannot read {}: {e}", figures.display()))?;
        for entry in entries {
            let path = entry.map_err(|e| e.to_string())?.path();
            if let Some(name) = path.file_name() {
                std::fs::copy(&path, docs.join(name))
                    .map_err(|e| format!("cannot copy {}: {e}", path.display()))?;
            }
        }
        let summary = out.join("summary.json");
        std::fs::copy(&summary, docs.join("summary.json"))
            .map_err(|e| format!("cannot copy {}: {e}", summary.display()))?;
        eprintln!("xtask: {case}: figures in {}", docs.display());
    }
    communication_curves(&root)
}

/// The radio's curves for `docs/communication.md`: the paper's team, tracking error against
/// loss and against latency, 5 seeds a point, held and extrapolated states.
fn communication_curves(root: &std::path::Path) -> Result<(), String> {
    for (name, x) in [
        ("loss", "communication.loss=0..0.5:11"),
        ("latency", "communication.latency_s=0..0.5:11"),
    ] {
        let out = root.join("docs/figures/communication").join(name);
        let out = out.display().to_string();
        cargo(
            &[
                "run",
                "--release",
                "--quiet",
                "-p",
                "petrel-cli",
                "--",
                "curve",
                "scenarios/paper.toml",
                "--x",
                x,
                "--series",
                "communication.extrapolate=false,true",
                "--seeds",
                "5",
                "--out",
                &out,
            ],
            &[],
        )?;
    }
    Ok(())
}
