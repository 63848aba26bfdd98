//! The `petrel` binary: outputs, exit statuses and reproducibility.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn petrel(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_petrel"))
        .args(args)
        .output()
        .expect("run petrel")
}

fn paper() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper.toml")
}

/// The paper's scenario with the first `from` replaced by `to`, written to `path`.
fn paper_with(path: &Path, from: &str, to: &str) -> PathBuf {
    let text = std::fs::read_to_string(paper()).unwrap();
    assert!(text.contains(from), "the paper's scenario has no {from:?}");
    std::fs::write(path, text.replacen(from, to, 1)).unwrap();
    path.to_path_buf()
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("petrel-cli-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// Runs `petrel` with no figure font configured: `PETREL_FONT` unset and every font lookup
/// a library might try (`HOME`, `XDG_DATA_HOME`, `XDG_DATA_DIRS`) pointed at an empty directory.
fn petrel_without_fonts(args: &[&str], empty: &Path) -> Output {
    std::fs::create_dir_all(empty).unwrap();
    Command::new(env!("CARGO_BIN_EXE_petrel"))
        .args(args)
        .env_remove("PETREL_FONT")
        .env("HOME", empty)
        .env("XDG_DATA_HOME", empty)
        .env("XDG_DATA_DIRS", empty)
        .output()
        .expect("run petrel")
}

#[test]
fn run_writes_data_summary_and_figures() {
    let out = scratch("run");
    let empty = scratch("no-fonts");
    let o = petrel_without_fonts(
        &[
            "run",
            paper().to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        &empty,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let table = String::from_utf8_lossy(&o.stdout);
    assert!(
        table.contains("min USV distance") && table.contains("USV4"),
        "{table}"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    for key in [
        "min_distance_m",
        "min_distance_pair",
        "first_collision_s",
        "collisions",
        "tracking_error_last10s_m",
        "eso_error_max_m_s2",
        "peak_tau_u_n",
        "peak_tau_r_nm",
        "altitude_error_last10s_m",
    ] {
        assert!(summary.get(key).is_some(), "summary.json lacks {key}");
    }
    assert!(summary["first_collision_s"].is_null());
    assert!(summary["min_distance_m"].as_f64().unwrap() > 1.0);
    assert_pinned(&out.join("summary.json"), "with_avoidance");
    for fig in [
        "trajectories",
        "position_errors",
        "velocity_errors",
        "surge_force",
        "yaw_torque",
        "distances",
        "eso",
    ] {
        for ext in ["png", "svg"] {
            let f = out.join("figures").join(format!("{fig}.{ext}"));
            assert!(
                std::fs::metadata(&f).is_ok_and(|m| m.len() > 10_000),
                "{} missing or empty",
                f.display()
            );
            // The README's figures are these, byte for byte: the embedded font draws exactly
            // what the system's DejaVu Sans drew, and no refactor moves a pixel unnoticed.
            let golden = Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("../../docs/figures/with_avoidance")
                .join(format!("{fig}.{ext}"));
            assert!(
                std::fs::read(&f).unwrap() == std::fs::read(&golden).unwrap(),
                "{} differs from {}",
                f.display(),
                golden.display()
            );
        }
    }
    let leftovers: Vec<_> = walk(&out)
        .into_iter()
        .filter(|p| p.to_string_lossy().contains("partial"))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
    let _ = std::fs::remove_dir_all(&out);
    let _ = std::fs::remove_dir_all(&empty);
}

#[test]
fn a_missing_petrel_font_is_an_error_naming_the_file() {
    let out = scratch("bad-font");
    let missing = scratch("font-dir").join("NoSuchFont.ttf");
    let o = Command::new(env!("CARGO_BIN_EXE_petrel"))
        .args([
            "run",
            paper().to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .env("PETREL_FONT", &missing)
        .output()
        .expect("run petrel");
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("PETREL_FONT") && err.contains("NoSuchFont.ttf"),
        "{err}"
    );
}

/// The paper study's summary is byte for byte the one pinned in `docs/figures/CASE/`, whose
/// numbers the README quotes (`cargo xtask tidy` checks the quotes).
fn assert_pinned(summary: &Path, case: &str) {
    let pinned = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../docs/figures")
        .join(case)
        .join("summary.json");
    assert!(
        std::fs::read(summary).unwrap() == std::fs::read(&pinned).unwrap(),
        "{} differs from the pinned {}: run `cargo xtask figures` and say why in the commit",
        summary.display(),
        pinned.display()
    );
}

fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            out.extend(walk(&p));
        } else {
            out.push(p);
        }
    }
    out
}

#[test]
fn no_avoidance_collides_and_two_runs_are_byte_identical() {
    let (a, b) = (scratch("a"), scratch("b"));
    for dir in [&a, &b] {
        let o = petrel(&[
            "run",
            paper().to_str().unwrap(),
            "--out",
            dir.to_str().unwrap(),
            "--no-avoidance",
            "--no-figures",
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    for file in ["summary.json", "timeseries.csv", "events.csv"] {
        let (x, y) = (
            std::fs::read(a.join(file)).unwrap(),
            std::fs::read(b.join(file)).unwrap(),
        );
        assert!(x == y, "{file} differs between two runs");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(a.join("summary.json")).unwrap()).unwrap();
    assert!(summary["first_collision_s"].as_f64().unwrap() < 5.0);
    assert_eq!(summary["avoidance"], "none");
    assert_pinned(&a.join("summary.json"), "without_avoidance");
    let _ = std::fs::remove_dir_all(&a);
    let _ = std::fs::remove_dir_all(&b);
}

#[test]
fn check_prints_the_analysis() {
    let o = petrel(&["check", paper().to_str().unwrap()]);
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    for needle in [
        "eigenvalues of L + B",
        "0.1004",
        "Theorem 4: L + B is positive definite",
        "bound (38)",
        "condition of (43)-(46)",
    ] {
        assert!(text.contains(needle), "missing {needle:?} in\n{text}");
    }
}

#[test]
fn invalid_scenarios_exit_2_with_the_field_named() {
    let dir = scratch("bad");
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(paper()).unwrap();
    for (from, to, field) in [
        ("duration = 80.0", "duration = nan", "simulation.duration"),
        ("r3 = 2.0", "r3 = 1.2", "avoidance.params.r2"),
        ("substeps = 1", "substeps = 1\nsubstepz = 1", "substepz"),
    ] {
        let bad = dir.join("bad.toml");
        std::fs::write(&bad, text.replacen(from, to, 1)).unwrap();
        for cmd in ["check", "run"] {
            let o = petrel(
                &[cmd, bad.to_str().unwrap(), "--out", dir.to_str().unwrap()]
                    [..if cmd == "check" { 2 } else { 4 }],
            );
            assert_eq!(o.status.code(), Some(2), "{cmd} on {field}");
            let err = String::from_utf8_lossy(&o.stderr);
            assert!(
                err.contains(field),
                "{cmd}: error does not name {field}: {err}"
            );
            assert!(!err.contains("panicked"), "{err}");
        }
    }
    let missing = petrel(&["check", "/nonexistent/scenario.toml"]);
    assert_eq!(missing.status.code(), Some(2));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn generate_then_run_a_large_team() {
    let dir = scratch("gen");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("fleet.toml");
    let o = petrel(&[
        "generate",
        "--usvs",
        "40",
        "--uavs",
        "2",
        "--layout",
        "ring",
        "--graph",
        "geometric:4",
        "--seed",
        "3",
        "--duration",
        "5",
        "--out",
        file.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let check = petrel(&["check", file.to_str().unwrap()]);
    assert!(check.status.success());
    // A generated scenario guards hulls with a range that sees every pair in time.
    let text = String::from_utf8_lossy(&check.stdout);
    assert!(
        text.contains("safety: cbf, collision criterion hull, range 6 m") && text.contains(": ok"),
        "{text}"
    );
    let o = petrel(&[
        "run",
        file.to_str().unwrap(),
        "--out",
        dir.join("run").to_str().unwrap(),
        "--no-figures",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // Metrics only: the same summary, no time series.
    let o = petrel(&[
        "run",
        file.to_str().unwrap(),
        "--out",
        dir.join("metrics").to_str().unwrap(),
        "--metrics-only",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("the 20 worst trackers of 42"), "{stdout}");
    let summary = |d: &str| std::fs::read_to_string(dir.join(d).join("summary.json")).unwrap();
    assert_eq!(summary("run"), summary("metrics"));
    assert!(!dir.join("metrics/timeseries.csv").exists());
    assert!(!dir.join("metrics/figures").exists());
    let bad = petrel(&["generate", "--usvs", "0", "--out", file.to_str().unwrap()]);
    assert_eq!(bad.status.code(), Some(2));
    let _ = std::fs::remove_dir_all(&dir);
}

/// A 1,000-USV crowd (random starts, the safety filter on) and two UAVs, stepped on one, two
/// and three threads: the same `summary.json` and `events.csv`, byte for byte.
#[test]
fn a_large_team_gives_the_same_bytes_on_any_number_of_threads() {
    let dir = scratch("threads");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("fleet.toml");
    let o = petrel(&[
        "generate",
        "--usvs",
        "1000",
        "--uavs",
        "2",
        "--layout",
        "random",
        "--seed",
        "7",
        "--duration",
        "1",
        "--out",
        file.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let run = |threads: &str| {
        let out = dir.join(format!("t{threads}"));
        let o = petrel(&[
            "run",
            file.to_str().unwrap(),
            "--metrics-only",
            "--threads",
            threads,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let read = |f: &str| std::fs::read(out.join(f)).unwrap();
        (read("summary.json"), read("events.csv"))
    };
    let one = run("1");
    // The crowd is busy: the filter acts, so the bytes depend on every lane's neighbours.
    let summary = String::from_utf8_lossy(&one.0);
    assert!(summary.contains("\"filter\": \"cbf\""), "{summary}");
    assert!(!summary.contains("\"active_fraction\": 0.0"), "{summary}");
    for threads in ["2", "3"] {
        let many = run(threads);
        assert!(one.0 == many.0, "summary.json differs on {threads} threads");
        assert!(one.1 == many.1, "events.csv differs on {threads} threads");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// `merge` of the three shards of a 7-run campaign refuses two of them, naming the runs the
/// third holds, and all three with one repeated, naming the runs it repeats.
fn merge_refuses_gaps_and_overlaps(dir: &Path, shards: &[PathBuf]) {
    // Two shards of three are not a campaign.
    let o = petrel(&[
        "merge",
        shards[0].to_str().unwrap(),
        shards[1].to_str().unwrap(),
        "--out",
        dir.join("partial").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    // Shard 2 of 3 holds runs 2 and 5 of the 7.
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.contains("runs 2, 5 missing"), "{stderr}");
    // A shard given twice overlaps itself.
    let o = petrel(&[
        "merge",
        shards[0].to_str().unwrap(),
        shards[1].to_str().unwrap(),
        shards[2].to_str().unwrap(),
        shards[1].to_str().unwrap(),
        "--out",
        dir.join("overlap").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("runs 1, 4 in more than one shard"),
        "{stderr}"
    );
}

#[test]
fn merging_three_shards_writes_exactly_what_one_sweep_writes() {
    let dir = scratch("sweep");
    std::fs::create_dir_all(&dir).unwrap();
    let short = paper_with(&dir.join("short.toml"), "duration = 80.0", "duration = 4.0");
    let sweep = |extra: &[&str], out: &str| {
        let mut args = vec![
            "sweep",
            short.to_str().unwrap(),
            "--runs",
            "7",
            "--seed",
            "11",
            "--vary",
            "controller.gain=1.5..2.5",
            "--vary",
            "avoidance.law=improved,classic",
            "--out",
        ];
        let out = dir.join(out);
        let out_str = out.to_str().unwrap().to_string();
        args.push(&out_str);
        args.extend_from_slice(extra);
        let o = petrel(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        out
    };
    let whole = sweep(&[], "whole");
    // The categorical parameter is a column of names.
    let runs = std::fs::read_to_string(whole.join("runs.csv")).unwrap();
    assert!(
        runs.lines().next().unwrap().contains("avoidance.law"),
        "{runs}"
    );
    assert!(
        runs.contains(",improved,") && runs.contains(",classic,"),
        "{runs}"
    );
    // The COLREGs assessment per run and over the campaign.
    assert!(
        runs.lines()
            .next()
            .unwrap()
            .contains("compliant_encounters,near_misses")
    );
    let aggregate: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(whole.join("aggregate.json")).unwrap())
            .unwrap();
    assert!(aggregate["encounters"].as_u64().unwrap() > 0, "{aggregate}");
    let rate = aggregate["compliance_rate"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&rate), "{aggregate}");
    assert!(aggregate["near_misses"].as_u64().is_some());
    let shards: Vec<PathBuf> = (0..3)
        .map(|i| {
            sweep(
                &["--shard", &format!("{i}/3"), "--threads", "1"],
                &format!("shard{i}"),
            )
        })
        .collect();
    let merged = dir.join("merged");
    let mut args = vec!["merge".to_string()];
    args.extend(shards.iter().map(|p| p.to_str().unwrap().to_string()));
    args.extend(["--out".to_string(), merged.to_str().unwrap().to_string()]);
    let o = petrel(&args.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in [
        "sweep.json",
        "runs.csv",
        "aggregate.json",
        "figures/min_distance.png",
        "figures/min_distance.svg",
        "figures/tracking_error.svg",
    ] {
        assert!(
            std::fs::read(whole.join(f)).unwrap() == std::fs::read(merged.join(f)).unwrap(),
            "{f} differs after merging"
        );
    }
    merge_refuses_gaps_and_overlaps(&dir, &shards);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Runs `petrel run scenario --out out` and sends it `signal` (`INT` or `KILL`) as soon as a
/// line of its stderr starts with `marker` (the phase lines: `simulating`, `writing`,
/// `drawing`). Returns its exit status and whether the marker appeared.
fn signal_at(
    scenario: &Path,
    out: &Path,
    marker: &str,
    signal: &str,
) -> (std::process::ExitStatus, bool) {
    use std::io::BufRead as _;
    let mut child = Command::new(env!("CARGO_BIN_EXE_petrel"))
        .args([
            "run",
            scenario.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let stderr = std::io::BufReader::new(child.stderr.take().unwrap());
    let mut seen = false;
    // Read to the end whatever happens, so the child never blocks on a full pipe.
    for line in stderr.lines().map_while(Result::ok) {
        if !seen && line.starts_with(marker) {
            seen = true;
            let sent = Command::new("kill")
                .args([&format!("-{signal}"), &child.id().to_string()])
                .status()
                .unwrap();
            assert!(sent.success(), "kill -{signal} failed");
        }
    }
    (child.wait().unwrap(), seen)
}

/// The number of comma-separated fields of a CSV line, commas inside quotes not counted.
fn csv_fields(line: &str) -> usize {
    let mut quoted = false;
    1 + line
        .chars()
        .filter(|&c| {
            if c == '"' {
                quoted = !quoted;
            }
            c == ',' && !quoted
        })
        .count()
}

/// Checks that every file under `out` is complete, by decoding it: `summary.json` parses,
/// each CSV has a header and rows of the header's width ending in a newline (`timeseries.csv`
/// with all `steps` rows, every field a number), each PNG decodes to its full image, each SVG
/// closes. Temporary files (`partial` in the name) fail the check unless `temporaries` allows
/// them. Returns the number of complete files.
fn assert_complete(out: &Path, steps: usize, temporaries: bool) -> usize {
    let mut complete = 0;
    let files = if out.exists() { walk(out) } else { Vec::new() };
    for file in files {
        let name = file.to_string_lossy().to_string();
        if name.contains("partial") {
            assert!(temporaries, "temporary file left: {name}");
            continue;
        }
        let ext = file.extension().map(|e| e.to_string_lossy().to_lowercase());
        match ext.as_deref() {
            Some("json") => {
                let text = std::fs::read_to_string(&file).unwrap();
                serde_json::from_str::<serde_json::Value>(&text)
                    .unwrap_or_else(|e| panic!("{name} does not parse: {e}"));
            }
            Some("csv") => {
                let text = std::fs::read_to_string(&file).unwrap();
                assert!(text.ends_with('\n'), "{name} does not end with a newline");
                let mut lines = text.lines();
                let width = csv_fields(lines.next().expect("a header"));
                let mut rows = 0;
                for (k, line) in lines.enumerate() {
                    assert_eq!(csv_fields(line), width, "{name}: row {} is cut", k + 1);
                    rows += 1;
                }
                if name.ends_with("timeseries.csv") {
                    assert_eq!(rows, steps, "{name} has {rows} of {steps} rows");
                    let last = text.lines().last().unwrap();
                    for field in last.split(',') {
                        assert!(
                            field.parse::<f64>().is_ok(),
                            "{name}: last row has {field:?}"
                        );
                    }
                }
            }
            Some("png") => {
                let decoder = png::Decoder::new(std::fs::File::open(&file).unwrap());
                let mut reader = decoder
                    .read_info()
                    .unwrap_or_else(|e| panic!("{name} has no PNG header: {e}"));
                let mut pixels = vec![0; reader.output_buffer_size()];
                let frame = reader
                    .next_frame(&mut pixels)
                    .unwrap_or_else(|e| panic!("{name} does not decode: {e}"));
                assert!(frame.width > 0 && frame.height > 0, "{name} is empty");
                reader
                    .finish()
                    .unwrap_or_else(|e| panic!("{name} is cut after its image: {e}"));
            }
            Some("svg") => {
                let text = std::fs::read_to_string(&file).unwrap();
                assert!(text.trim_end().ends_with("</svg>"), "{name} is cut");
            }
            Some("toml") => {
                let text = std::fs::read_to_string(&file).unwrap();
                text.parse::<toml::Table>()
                    .unwrap_or_else(|e| panic!("{name} does not parse: {e}"));
            }
            _ => panic!("unexpected file {name}"),
        }
        complete += 1;
    }
    complete
}

/// A scenario in `dir` whose run lasts long enough in each phase to be signalled in it: 24 USVs
/// and a UAV for 120 s (12 000 steps, a 150 MB time series).
fn long_scenario(dir: &Path) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let scenario = dir.join("long.toml");
    let o = petrel(&[
        "generate",
        "--usvs",
        "24",
        "--uavs",
        "1",
        "--duration",
        "120",
        "--out",
        scenario.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    scenario
}

/// Interrupts `petrel run` (SIGINT) in each phase, as its phase line appears: while
/// simulating, when writing the first file, when drawing the first figure. Each run must exit
/// 130 and leave only complete files: none when stopped simulating, some in the later two.
#[test]
fn an_interrupted_run_leaves_complete_files() {
    let dir = scratch("sigint");
    let scenario = long_scenario(&dir);
    let steps = 12_000;
    for (marker, at_least) in [("simulating", 0), ("writing", 1), ("drawing", 4)] {
        let out = dir.join(marker);
        let (status, seen) = signal_at(&scenario, &out, marker, "INT");
        assert!(seen, "no {marker:?} line on stderr");
        assert_eq!(status.code(), Some(130), "interrupted while {marker}");
        let complete = assert_complete(&out, steps, false);
        assert!(
            complete >= at_least,
            "interrupted while {marker}: {complete} files, expected at least {at_least}"
        );
        match marker {
            "simulating" => assert!(!out.exists(), "an interrupted simulation wrote {out:?}"),
            "drawing" => assert!(out.join("figures").exists(), "no figure was drawn"),
            _ => {}
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Kills `petrel run` (SIGKILL, which it cannot handle) while it writes the time series and
/// while it draws: a file may be left under its temporary name, but none under its own name
/// unless complete. The kill while writing lands mid-file: its temporary is there, and
/// `timeseries.csv` is not.
#[test]
fn a_killed_run_leaves_no_truncated_file_under_its_own_name() {
    let dir = scratch("sigkill");
    let scenario = long_scenario(&dir);
    let steps = 12_000;
    for marker in ["writing", "drawing"] {
        let out = dir.join(marker);
        let (status, seen) = signal_at(&scenario, &out, marker, "KILL");
        assert!(seen, "no {marker:?} line on stderr");
        assert_eq!(status.code(), None, "killed while {marker}: {status}");
        assert_complete(&out, steps, true);
        if marker == "writing" {
            assert!(
                out.join("timeseries.partial").exists() && !out.join("timeseries.csv").exists(),
                "the kill did not land inside the time series' write"
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_diverging_run_exits_1_and_writes_nothing() {
    let dir = scratch("diverge");
    std::fs::create_dir_all(&dir).unwrap();
    let bad = paper_with(&dir.join("unstable.toml"), "gain = 2.0 ", "gain = 1.0e4 ");
    let out = dir.join("out");
    let o = petrel(&["run", bad.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("simulation diverged at t = ") && err.contains("agent "),
        "{err}"
    );
    assert!(!out.join("summary.json").exists() && !out.join("timeseries.csv").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn check_of_a_10000_agent_team_reports_extremes_and_verdicts() {
    let dir = scratch("check-10k");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("g10k.toml");
    let o = petrel(&[
        "generate",
        "--usvs",
        "10000",
        "--layout",
        "random",
        "--seed",
        "1",
        "--duration",
        "2",
        "--out",
        file.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = petrel(&["check", file.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    for needle in [
        "10000 agents",
        "10000 eigenvalues of L + B (sparse",
        "certified to relative width 1e-6",
        "Theorem 4: L + B is positive definite",
        "condition of (43)-(46)",
        // Every generated agent hears the leader: L + B ≥ B = I, so the condition holds.
        "-> satisfied",
    ] {
        assert!(text.contains(needle), "missing {needle:?} in\n{text}");
    }
    // Readable: a dozen lines, no list of ten thousand numbers.
    assert!(text.lines().count() < 20 && text.len() < 3000, "{text}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn check_exact_lists_the_dense_spectrum_within_the_sparse_bounds() {
    let dir = scratch("check-exact");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("g40.toml");
    let o = petrel(&[
        "generate",
        "--usvs",
        "40",
        "--layout",
        "ring",
        "--seed",
        "3",
        "--out",
        file.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let eigen_line = |args: &[&str]| {
        let o = petrel(args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let text = String::from_utf8_lossy(&o.stdout).into_owned();
        text.lines()
            .find(|l| l.contains("eigenvalues of L + B"))
            .unwrap_or_else(|| panic!("no eigenvalue line in\n{text}"))
            .to_string()
    };
    let sparse = eigen_line(&["check", file.to_str().unwrap()]);
    let exact = eigen_line(&["check", file.to_str().unwrap(), "--exact"]);
    assert!(
        sparse.contains("40 eigenvalues of L + B (sparse"),
        "{sparse}"
    );
    assert!(exact.contains("(dense)"), "{exact}");
    // The dense list's extremes lie inside the sparse intervals.
    let list: Vec<f64> = exact[exact.find('[').unwrap() + 1..exact.rfind(']').unwrap()]
        .split(", ")
        .map(|x| x.parse().unwrap())
        .collect();
    assert_eq!(list.len(), 40);
    let bounds: Vec<f64> = sparse
        .split(['[', ']', ','])
        .filter_map(|x| x.trim().parse().ok())
        .collect();
    assert_eq!(bounds.len(), 4, "{sparse}");
    let tol = 5e-5; // the dense list is printed to 4 decimals
    assert!(
        bounds[0] - tol <= list[0] && list[0] <= bounds[1] + tol,
        "{sparse} vs {exact}"
    );
    assert!(
        bounds[2] - tol <= list[39] && list[39] <= bounds[3] + tol,
        "{sparse} vs {exact}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn avoidance_is_chosen_by_name_and_no_avoidance_is_its_shorthand() {
    let run = |name: &str, law: &[&str]| {
        let dir = scratch(name);
        let mut args = vec![
            "run",
            paper().to_str().unwrap().to_owned().leak(),
            "--out",
            dir.to_str().unwrap().to_owned().leak(),
            "--no-figures",
        ];
        args.extend_from_slice(law);
        let o = petrel(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let summary = std::fs::read_to_string(dir.join("summary.json")).unwrap();
        let _ = std::fs::remove_dir_all(&dir);
        summary
    };
    let none = run("law-none", &["--avoidance", "none"]);
    assert_eq!(none, run("law-short", &["--no-avoidance"]));
    let classic = run("law-classic", &["--avoidance", "classic"]);
    let classic: serde_json::Value = serde_json::from_str(&classic).unwrap();
    let none: serde_json::Value = serde_json::from_str(&none).unwrap();
    assert_eq!(classic["avoidance"], "classic");
    assert_eq!(none["avoidance"], "none");
    // Without avoidance one pair collides, in one episode.
    assert_eq!(none["collision_pairs"], 1);
    assert_eq!(none["collisions"].as_array().unwrap().len(), 1);
    let bad = petrel(&[
        "run",
        paper().to_str().unwrap(),
        "--out",
        "/tmp",
        "--avoidance",
        "apf",
    ]);
    assert_eq!(bad.status.code(), Some(2));
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(err.contains("expected improved, classic or none"), "{err}");
}

#[test]
fn one_error_is_one_error() {
    let dir = scratch("one-error");
    std::fs::create_dir_all(&dir).unwrap();
    let bad = paper_with(&dir.join("bad.toml"), "duration = 80.0", "duration = -3.0");
    let o = petrel(&["check", bad.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("invalid scenario (1 error):"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_time_series_has_each_hulls_surge_sway_and_yaw_rate() {
    let dir = scratch("body-rates");
    let o = petrel(&[
        "run",
        paper().to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
        "--no-figures",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let first: Vec<f64> = lines
        .next()
        .unwrap()
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    for usv in ["USV1", "USV2", "USV3", "USV4"] {
        for col in ["surge_m_s", "sway_m_s", "yaw_rate_rad_s"] {
            let name = format!("{usv}_{col}");
            let k = header
                .iter()
                .position(|h| *h == name)
                .unwrap_or_else(|| panic!("no {name}"));
            // The scenario starts every hull at surge 0.1 m/s, no sway, no yaw rate.
            let expected = if col == "surge_m_s" { 0.1 } else { 0.0 };
            assert!((first[k] - expected).abs() < 1e-12, "{name} = {}", first[k]);
        }
    }
    assert!(!header.iter().any(|h| h.starts_with("UAV_surge")));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_jitter_help_says_it_is_plus_or_minus() {
    let o = petrel(&["sweep", "--help"]);
    let help = String::from_utf8_lossy(&o.stdout);
    assert!(help.contains("[−J, +J]"), "{help}");
    assert!(help.contains("avoidance.law=improved,classic"), "{help}");
}

/// `petrel curve`: one row per run in `curve.csv`, one point per value and line in
/// `curve.json`, and the figure. Every point runs the same seeds, so a point at no loss is
/// the same whether or not states are extrapolated; the held line grows with the latency, the
/// extrapolated one far less. Bad axes are usage errors.
#[test]
fn curve_writes_a_point_per_value_and_line() {
    let dir = scratch("curve");
    std::fs::create_dir_all(&dir).unwrap();
    let scenario = paper();
    let out = dir.join("out");
    let o = petrel(&[
        "curve",
        scenario.to_str().unwrap(),
        "--x",
        "communication.latency_s=0..0.2:3",
        "--series",
        "communication.extrapolate=false,true",
        "--seeds",
        "3",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(out.join("curve.csv")).unwrap();
    assert_eq!(
        csv.lines().next().unwrap(),
        "communication.latency_s,communication.extrapolate,run,seed,status,tracking_error_max_m"
    );
    assert_eq!(csv.lines().count(), 1 + 3 * 2 * 3, "{csv}");
    let points: Vec<serde_json::Value> =
        serde_json::from_str(&std::fs::read_to_string(out.join("curve.json")).unwrap()).unwrap();
    assert_eq!(points.len(), 6);
    let mean = |k: usize| points[k]["mean"].as_f64().unwrap();
    assert_eq!(points[0]["x"], 0.0);
    assert_eq!(points[3]["series"], "true");
    assert!(
        (mean(0) - mean(3)).abs() < 1e-12,
        "no latency: extrapolation changes nothing"
    );
    assert!(
        mean(2) > 10.0 * mean(0),
        "held states 0.2 s old: {points:?}"
    );
    assert!(mean(5) < 0.1 * mean(2), "extrapolated: {points:?}");
    assert!(out.join("curve.png").exists() && out.join("curve.svg").exists());
    for bad in [
        "communication.loss",
        "communication.loss=0..0.4:1",
        "nosuch.field=1,2",
        "communication.loss=0,2",
    ] {
        let o = petrel(&[
            "curve",
            scenario.to_str().unwrap(),
            "--x",
            bad,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(
            o.status.code(),
            Some(2),
            "{bad}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// `petrel run --mcap` writes an MCAP file beside the run (its contents are checked in
/// `petrel-sim`'s `tests/foxglove.rs`), and `petrel animate` makes a GIF of the run with the
/// requested number of frames and width, whose first and last frames differ.
#[test]
fn run_exports_mcap_and_animate_writes_a_gif() {
    let dir = scratch("animate");
    std::fs::create_dir_all(&dir).unwrap();
    let short = paper_with(
        &dir.join("short.toml"),
        "duration = 80.0",
        "duration = 10.0",
    );
    let (run, mcap) = (dir.join("run"), dir.join("run.mcap"));
    let o = petrel(&[
        "run",
        short.to_str().unwrap(),
        "--out",
        run.to_str().unwrap(),
        "--no-figures",
        "--mcap",
        mcap.to_str().unwrap(),
        "--mcap-rate",
        "5",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let bytes = std::fs::read(&mcap).unwrap();
    assert_eq!(&bytes[..8], b"\x89MCAP0\r\n", "the MCAP magic");
    assert!(String::from_utf8_lossy(&o.stdout).contains("50 frames"));
    assert!(!mcap.with_extension("partial").exists());
    assert!(run.join("scenario.toml").exists());
    let bad = dir.join("bad.mcap");
    let o = petrel(&[
        "run",
        short.to_str().unwrap(),
        "--out",
        run.to_str().unwrap(),
        "--mcap",
        bad.to_str().unwrap(),
        "--mcap-rate",
        "0",
    ]);
    assert_eq!(o.status.code(), Some(2), "a bad rate is the user's error");
    assert!(!bad.exists() && !bad.with_extension("partial").exists());

    let gif = dir.join("run.gif");
    let o = petrel(&[
        "animate",
        run.to_str().unwrap(),
        "--out",
        gif.to_str().unwrap(),
        "--fps",
        "5",
        "--speed",
        "2",
        "--width",
        "320",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::RGBA);
    let mut decoder = options
        .read_info(std::fs::File::open(&gif).unwrap())
        .unwrap();
    assert_eq!(decoder.width(), 320);
    let mut frames = Vec::new();
    while let Some(frame) = decoder.read_next_frame().unwrap() {
        frames.push(frame.buffer.to_vec());
    }
    // 10 s at 2 s of run per second of animation and 5 frames a second: t = 0, 0.4, …, 9.6.
    assert_eq!(frames.len(), 25);
    assert!(frames[0] != frames[24], "the first and last frames differ");
    for bad in [["--fps", "0"], ["--speed", "-1"], ["--width", "10"]] {
        let o = petrel(&[
            "animate",
            run.to_str().unwrap(),
            "--out",
            gif.to_str().unwrap(),
            bad[0],
            bad[1],
        ]);
        assert_eq!(o.status.code(), Some(2), "{bad:?}");
    }
    let o = petrel(&[
        "animate",
        dir.to_str().unwrap(),
        "--out",
        gif.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "not a run directory");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The campaign of the resume tests: 16 runs of 3 s of the paper's study, on two threads.
fn resumable_sweep(scenario: &Path, out: &Path) -> std::process::Child {
    Command::new(env!("CARGO_BIN_EXE_petrel"))
        .args([
            "sweep",
            scenario.to_str().unwrap(),
            "--runs",
            "16",
            "--seed",
            "5",
            "--vary",
            "controller.gain=1.5..2.5",
            "--threads",
            "2",
            "--out",
            out.to_str().unwrap(),
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap()
}

/// The files a finished campaign must have byte for byte as an uninterrupted one has them.
const CAMPAIGN_FILES: [&str; 7] = [
    "sweep.json",
    "runs.csv",
    "aggregate.json",
    "figures/min_distance.png",
    "figures/min_distance.svg",
    "figures/tracking_error.png",
    "figures/tracking_error.svg",
];

fn journal_runs(out: &Path) -> usize {
    std::fs::read_to_string(out.join("runs.journal"))
        .map_or(0, |t| t.lines().count().saturating_sub(1))
}

/// SIGKILL a sweep at three moments spread over its run (then its resumes), and resume it
/// each time: the final files are those of an uninterrupted sweep, byte for byte, and at
/// least one kill landed mid-campaign.
#[test]
fn a_sweep_killed_three_times_resumes_to_the_same_files() {
    let dir = scratch("resume");
    std::fs::create_dir_all(&dir).unwrap();
    let short = paper_with(&dir.join("short.toml"), "duration = 80.0", "duration = 3.0");
    let whole = dir.join("whole");
    let started = std::time::Instant::now();
    assert!(resumable_sweep(&short, &whole).wait().unwrap().success());
    let full = started.elapsed();
    let killed = dir.join("killed");
    let mut mid_campaign = 0;
    // Seeded moments, as fractions of an uninterrupted sweep's time.
    for (k, fraction) in [0.35, 0.3, 0.5].into_iter().enumerate() {
        // Killed before it wrote its campaign, a sweep has nothing to resume: start again.
        let mut child = if k == 0 || !killed.join("sweep.json").exists() {
            resumable_sweep(&short, &killed)
        } else {
            Command::new(env!("CARGO_BIN_EXE_petrel"))
                .args([
                    "sweep",
                    "--resume",
                    killed.to_str().unwrap(),
                    "--threads",
                    "2",
                ])
                .stdout(std::process::Stdio::null())
                .stderr(std::process::Stdio::null())
                .spawn()
                .unwrap()
        };
        std::thread::sleep(full.mul_f64(fraction));
        let _ = child.kill(); // SIGKILL
        let _ = child.wait();
        let done = journal_runs(&killed);
        if (1..16).contains(&done) && !killed.join("runs.csv").exists() {
            mid_campaign += 1;
        }
    }
    assert!(
        mid_campaign > 0,
        "no kill landed mid-campaign (the sweep took {full:?})"
    );
    let o = petrel(&["sweep", "--resume", killed.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("resuming"));
    for f in CAMPAIGN_FILES {
        assert!(
            std::fs::read(whole.join(f)).unwrap() == std::fs::read(killed.join(f)).unwrap(),
            "{f} differs after the kills and resumes"
        );
    }
    assert_eq!(journal_runs(&killed), 16, "each run once in the journal");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A journal whose last line a kill cut and one of whose lines was corrupted: both runs are
/// run again, the files come out as before, and a directory that is no campaign is refused.
#[test]
fn a_cut_or_corrupted_journal_line_is_run_again() {
    let dir = scratch("journal");
    std::fs::create_dir_all(&dir).unwrap();
    let short = paper_with(&dir.join("short.toml"), "duration = 80.0", "duration = 2.0");
    let out = dir.join("campaign");
    assert!(resumable_sweep(&short, &out).wait().unwrap().success());
    let before: Vec<Vec<u8>> = CAMPAIGN_FILES
        .iter()
        .map(|f| std::fs::read(out.join(f)).unwrap())
        .collect();
    let journal = std::fs::read_to_string(out.join("runs.journal")).unwrap();
    let mut lines: Vec<String> = journal.lines().map(str::to_string).collect();
    // Corrupt a digit of the third run's line, and cut the last line short.
    lines[3] = lines[3].replacen('1', "7", 1);
    let last = lines.pop().unwrap();
    let cut = format!("{}\n{}", lines.join("\n"), &last[..last.len() / 2]);
    std::fs::write(out.join("runs.journal"), cut).unwrap();
    for f in ["runs.csv", "aggregate.json"] {
        std::fs::remove_file(out.join(f)).unwrap();
    }
    let o = petrel(&["sweep", "--resume", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("14 of 16 runs done (2 cut or corrupted line(s) dropped), 2 to run"),
        "{stdout}"
    );
    for (f, b) in CAMPAIGN_FILES.iter().zip(&before) {
        assert!(std::fs::read(out.join(f)).unwrap() == *b, "{f} differs");
    }
    let o = petrel(&["sweep", "--resume", dir.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "not a campaign directory");
    assert!(String::from_utf8_lossy(&o.stderr).contains("sweep.json"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// A filter range that `check` calls too short is refused by `run` and `sweep` with exit 2,
/// naming the field, its value and the range needed; `--force` runs it with a warning.
#[test]
fn a_range_check_calls_too_short_is_refused_unless_forced() {
    let dir = scratch("short-range");
    std::fs::create_dir_all(&dir).unwrap();
    let limited = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper_limited.toml");
    let text = std::fs::read_to_string(limited).unwrap();
    let short = dir.join("short.toml");
    let edited = text
        .replacen(
            "filter = \"cbf\"",
            "filter = \"cbf\"\nparams = { range = 2.0 }",
            1,
        )
        .replacen("duration = 80.0", "duration = 0.5", 1);
    std::fs::write(&short, edited).unwrap();
    let (s, out) = (short.to_str().unwrap(), dir.join("out"));
    let out = out.to_str().unwrap();
    let check = String::from_utf8_lossy(&petrel(&["check", s]).stdout).into_owned();
    assert!(check.contains("TOO SHORT"), "{check}");
    for args in [
        vec!["run", s, "--out", out, "--no-figures"],
        vec!["sweep", s, "--runs", "2", "--out", out],
    ] {
        let o = petrel(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains("safety.params.range = 2 m") && err.contains("--force"),
            "{err}"
        );
        assert!(err.contains("needs more than 3.30 m"), "{err}");
        let mut forced = args.clone();
        forced.push("--force");
        let o = petrel(&forced);
        assert!(
            o.status.success(),
            "{forced:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(String::from_utf8_lossy(&o.stdout).contains("warning: safety.params.range"));
    }
    let _ = std::fs::remove_dir_all(&dir);
}
