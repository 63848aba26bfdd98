//! Project automation, run as `cargo xtask <task>`.
//!
//! * `ci [--full]`: everything CI checks, in order: formatting, clippy with warnings denied,
//!   the test suite (which compiles every example), the paper's study as an example program,
//!   each library crate's package (metadata and `cargo package --list`), the benchmarks in
//!   criterion's test mode, the docs with warnings denied, the gold set, the Python package
//!   built and its tests (pytest, after pip installs the pinned `python/requirements.txt`)
//!   and the fast mutants (`--full`: every mutant).
//! * `figures`: the paper's study (`scenarios/paper.toml`) with and without collision
//!   avoidance: full outputs into `out/paper/{with,without}_avoidance/`, and the figures copied
//!   into `docs/figures/` for the README, with the MCAP file of the first
//!   (`docs/figures/paper.mcap`); the README's animations (`petrel animate`, into
//!   `docs/figures/animations/`); and the radio's curves (`petrel curve`) into
//!   `docs/figures/communication/`.
//! * `tidy` (first step of `ci`): the README and ARCHITECTURE.md name every crate and every
//!   `petrel` subcommand; no file points outside the repository; the benches' lint table is
//!   the workspace's; the study figures the README quotes are those of the pinned
//!   `docs/figures/*/summary.json`.
//! * `gold`: runs the gold set, the outputs every refactor keeps byte-identical, and compares
//!   their fingerprints with `xtask/gold.txt` (`--record` writes it; `--quick` leaves out the
//!   1000-USV crowds).
//! * `mutants [--fast]`: breaks the code on purpose, one known way at a time, and checks that
//!   the test meant to catch each break fails (`--fast`: those whose test builds one crate).

mod gold;
mod mutants;
mod tidy;

use std::process::{Command, ExitCode};

fn main() -> ExitCode {
    let flags: Vec<String> = std::env::args().skip(2).collect();
    let flag = |f: &str| flags.iter().any(|a| a == f);
    let result = match std::env::args().nth(1).as_deref() {
        Some("ci") => ci(flag("--full")),
        Some("figures") => figures(),
        Some("tidy") => tidy::run(&root()),
        Some("mutants") => mutants::run(&root(), flag("--fast")),
        Some("gold") => gold::run(&root(), flag("--record"), flag("--quick")),
        _ => {
            eprintln!(
                "usage: cargo xtask <ci [--full] | figures | tidy | mutants [--fast] \
                 | gold [--record] [--quick]>"
            );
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

/// Runs the release `petrel` command with `args`.
fn petrel(args: &[&str]) -> Result<(), String> {
    let mut all = vec!["run", "--release", "--quiet", "-p", "petrel-cli", "--"];
    all.extend_from_slice(args);
    cargo(&all, &[])
}

/// The workspace root.
fn root() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .canonicalize()
        .unwrap_or_else(|_| std::path::PathBuf::from(".."))
}

fn ci(full: bool) -> Result<(), String> {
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
    // The examples compiled with the tests; the paper's study from code checks its numbers.
    cargo(
        &[
            "run",
            "--quiet",
            "-p",
            "petrel-sim",
            "--example",
            "paper_study",
        ],
        &[],
    )?;
    packages(&root())?;
    // Each criterion benchmark runs once, unmeasured: they compile and do not panic.
    cargo(&["test", "-p", "petrel-benches", "--benches"], &[])?;
    cargo(
        &["doc", "--workspace", "--no-deps"],
        &[("RUSTDOCFLAGS", "-D warnings")],
    )?;
    // The outputs are those pinned (the whole gold set: about 20 s once built), and the
    // tests still catch the known breaks.
    gold::run(&root(), false, false)?;
    python(&root())?;
    mutants::run(&root(), !full)
}

/// The Python front: the pinned requirements of `python/requirements.txt` (maturin, numpy,
/// pytest) installed by pip, the package built from `python/` and installed, then its tests,
/// beside the release CLI they compare with.
fn python(root: &std::path::Path) -> Result<(), String> {
    let cli = root.join("target/release/petrel");
    let steps: [&[&str]; 3] = [
        &[
            "-m",
            "pip",
            "install",
            "--quiet",
            "-r",
            "python/requirements.txt",
        ],
        &[
            "-m",
            "pip",
            "install",
            "--quiet",
            "--no-deps",
            "--no-build-isolation",
            "./python",
        ],
        &["-m", "pytest", "--quiet", "python/tests"],
    ];
    for args in steps {
        let line = format!("python3 {}", args.join(" "));
        eprintln!("xtask: running {line}");
        let status = Command::new("python3")
            .args(args)
            .current_dir(root)
            .env("PETREL_CLI", &cli)
            .env("PIP_ROOT_USER_ACTION", "ignore")
            .status()
            .map_err(|e| format!("could not start {line}: {e}"))?;
        if !status.success() {
            return Err(format!("{line} failed ({status})"));
        }
    }
    Ok(())
}

/// Every library crate is ready to publish: it names its repository, README, keywords and
/// categories, and `cargo package --list` ships its README, its sources and nothing from
/// outside it.
fn packages(root: &std::path::Path) -> Result<(), String> {
    let mut problems = Vec::new();
    let dirs = std::fs::read_dir(root.join("crates")).map_err(|e| e.to_string())?;
    let mut names: Vec<String> = dirs
        .filter_map(Result::ok)
        .filter(|d| d.path().join("src/lib.rs").exists())
        .map(|d| d.file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    for name in &names {
        let manifest = std::fs::read_to_string(root.join("crates").join(name).join("Cargo.toml"))
            .map_err(|e| format!("{name}: {e}"))?;
        for key in [
            "repository",
            "readme",
            "keywords",
            "categories",
            "description",
        ] {
            if !manifest.lines().any(|l| l.starts_with(key)) {
                problems.push(format!("crates/{name}/Cargo.toml has no {key}"));
            }
        }
        let out = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
            .args(["package", "--list", "--allow-dirty", "--quiet", "-p", name])
            .current_dir(root)
            .output()
            .map_err(|e| format!("cargo package --list -p {name}: {e}"))?;
        if !out.status.success() {
            problems.push(format!(
                "cargo package --list -p {name} failed: {}",
                String::from_utf8_lossy(&out.stderr)
            ));
            continue;
        }
        let list = String::from_utf8_lossy(&out.stdout);
        for needed in ["README.md", "Cargo.toml", "src/lib.rs"] {
            if !list.lines().any(|l| l == needed) {
                problems.push(format!("the {name} package has no {needed}"));
            }
        }
        if let Some(outside) = list.lines().find(|l| l.starts_with("..")) {
            problems.push(format!(
                "the {name} package takes {outside} from outside it"
            ));
        }
    }
    eprintln!("xtask: {} library crates package", names.len());
    if problems.is_empty() {
        Ok(())
    } else {
        Err(problems.join("\n"))
    }
}

fn figures() -> Result<(), String> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .canonicalize()
        .map_err(|e| e.to_string())?;
    let mcap = root.join("docs/figures/paper.mcap").display().to_string();
    let cases: [(&str, &[&str]); 2] = [
        ("with_avoidance", &["--mcap", &mcap]),
        ("without_avoidance", &["--no-avoidance"]),
    ];
    for (case, extra) in cases {
        let out = root.join("out/paper").join(case);
        let out_str = out.display().to_string();
        let mut args = vec!["run", "scenarios/paper.toml", "--out", &out_str];
        args.extend_from_slice(extra);
        petrel(&args)?;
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
    animations(&root)?;
    communication_curves(&root)
}

/// The README's animations: the paper's study both ways (from the runs above), and the paper's
/// team with realistic actuators kept apart by the safety filter.
fn animations(root: &std::path::Path) -> Result<(), String> {
    let limited = root.join("out/paper_limited").display().to_string();
    petrel(&[
        "run",
        "scenarios/paper_limited.toml",
        "--out",
        &limited,
        "--no-figures",
    ])?;
    let dir = root.join("docs/figures/animations");
    std::fs::create_dir_all(&dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    for (run, gif) in [
        ("out/paper/with_avoidance", "paper_with_avoidance.gif"),
        ("out/paper/without_avoidance", "paper_without_avoidance.gif"),
        ("out/paper_limited", "paper_limited_cbf.gif"),
    ] {
        let run = root.join(run).display().to_string();
        let gif = dir.join(gif).display().to_string();
        petrel(&[
            "animate", &run, "--out", &gif, "--width", "600", "--speed", "8", "--fps", "8",
        ])?;
    }
    Ok(())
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
        petrel(&[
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
        ])?;
    }
    Ok(())
}
