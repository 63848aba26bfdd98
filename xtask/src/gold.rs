//! `cargo xtask gold [--record] [--quick]`: the gold set, a pin of every output a refactor must
//! keep byte-identical. Each case runs the release `petrel` on a scenario (a file, a file with
//! edits, or one `petrel generate` writes) and fingerprints every file it writes, figures
//! aside (CI compares those with `docs/figures/`). `--record` writes the fingerprints into
//! `xtask/gold.txt`; without it they are compared with that file, and every file that differs
//! is named. `--quick` leaves out the 1000-USV crowds.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The manifest of fingerprints, from the workspace root.
const MANIFEST: &str = "xtask/gold.txt";

/// Where a case's scenario comes from.
enum Scenario {
    /// A committed scenario file.
    File(&'static str),
    /// A committed file with each `(from, to)` replaced once and text appended.
    Edited {
        base: &'static str,
        replace: &'static [(&'static str, &'static str)],
        append: &'static str,
    },
    /// `petrel generate` with these arguments, then text appended.
    Generated {
        args: &'static [&'static str],
        append: &'static str,
    },
}

/// What is done with the scenario.
enum Action {
    /// `petrel run` with these extra arguments (`--no-figures` is always given).
    Run(&'static [&'static str]),
    /// `petrel check`: its standard output.
    Check,
    /// `petrel sweep` with these arguments.
    Sweep(&'static [&'static str]),
}

struct Case {
    name: &'static str,
    scenario: Scenario,
    action: Action,
    /// Left out by `--quick`.
    large: bool,
}

const RADIO: &str = "\n[communication]\nloss = 0.3\nburst = 3.0\nlatency_s = 0.2\n\
jitter_s = 0.02\nrange_m = 30.0\nextrapolate = true\nseed = 4\n";

const NOISE: &str = "\n[sensing]\nposition_sigma_m = 0.05\nvelocity_sigma_m_s = 0.05\n\
heading_sigma_deg = 1.0\nseed = 11\n";

const TRAFFIC: &str = "\n[[traffic]]\nname = \"Ferry\"\nposition = [-20.0, 0.0]\n\
heading_deg = 0.0\nspeed = 1.0\n\n[[traffic]]\nname = \"Tug\"\nposition = [0.0, -25.0]\n\
heading_deg = 90.0\nspeed = 0.8\nwaypoints = [[0.0, 0.0], [10.0, 20.0]]\n\n[[traffic]]\n\
name = \"Barge\"\nposition = [30.0, 30.0]\nheading_deg = 225.0\nspeed = 0.6\n";

const OBSTACLES: &str = "\n[[obstacles]]\nkind = \"circle\"\nname = \"Island\"\n\
center = [20.0, 2.5]\nradius = 1.2\n\n[[obstacles]]\nkind = \"polygon\"\nname = \"Shoal\"\n\
vertices = [[28.0, 5.0], [40.0, 5.0], [40.0, 8.0], [28.0, 8.0]]\n";

const CROWD_100: &[&str] = &[
    "generate",
    "--usvs",
    "100",
    "--layout",
    "random",
    "--seed",
    "1",
    "--duration",
    "20",
];

const CROWD_1000: &[&str] = &[
    "generate",
    "--usvs",
    "1000",
    "--uavs",
    "2",
    "--layout",
    "random",
    "--seed",
    "1",
    "--duration",
    "60",
];

const CASES: &[Case] = &[
    Case {
        name: "paper",
        scenario: Scenario::File("scenarios/paper.toml"),
        action: Action::Run(&["--mcap", "{out}/paper.mcap"]),
        large: false,
    },
    Case {
        name: "paper_without_avoidance",
        scenario: Scenario::File("scenarios/paper.toml"),
        action: Action::Run(&["--no-avoidance"]),
        large: false,
    },
    Case {
        name: "paper_check",
        scenario: Scenario::File("scenarios/paper.toml"),
        action: Action::Check,
        large: false,
    },
    Case {
        name: "paper_limited_cbf",
        scenario: Scenario::File("scenarios/paper_limited.toml"),
        action: Action::Run(&[]),
        large: false,
    },
    Case {
        name: "paper_limited_cbf_obstacles",
        scenario: Scenario::Edited {
            base: "scenarios/paper_limited.toml",
            replace: &[],
            append: OBSTACLES,
        },
        action: Action::Run(&[]),
        large: false,
    },
    Case {
        name: "paper_full_uav",
        scenario: Scenario::Edited {
            base: "scenarios/paper.toml",
            replace: &[("uav_model = \"reduced\"", "uav_model = \"full\"")],
            append: "",
        },
        action: Action::Run(&[]),
        large: false,
    },
    Case {
        name: "paper_radio",
        scenario: Scenario::Edited {
            base: "scenarios/paper.toml",
            replace: &[],
            append: RADIO,
        },
        action: Action::Run(&[]),
        large: false,
    },
    Case {
        name: "paper_noise",
        scenario: Scenario::Edited {
            base: "scenarios/paper.toml",
            replace: &[],
            append: NOISE,
        },
        action: Action::Run(&[]),
        large: false,
    },
    Case {
        name: "paper_sweep",
        scenario: Scenario::File("scenarios/paper.toml"),
        action: Action::Sweep(&[
            "--runs",
            "16",
            "--seed",
            "7",
            "--jitter",
            "1.0",
            "--heading-jitter",
            "180",
            "--vary",
            "controller.gain=1.5..3",
            "--vary",
            "avoidance.law=improved,classic",
            "--threads",
            "2",
        ]),
        large: false,
    },
    Case {
        name: "crowd100_traffic",
        scenario: Scenario::Generated {
            args: CROWD_100,
            append: TRAFFIC,
        },
        action: Action::Run(&["--threads", "2"]),
        large: false,
    },
    Case {
        name: "crowd100_hand_point_radio",
        scenario: Scenario::Generated {
            args: &[
                "generate",
                "--usvs",
                "100",
                "--layout",
                "ring",
                "--seed",
                "2",
                "--duration",
                "20",
                "--collision-criterion",
                "hand_point",
            ],
            append: RADIO,
        },
        action: Action::Run(&["--threads", "2"]),
        large: false,
    },
    Case {
        name: "crowd1000_apf_alone",
        scenario: Scenario::Generated {
            args: CROWD_1000,
            append: "",
        },
        action: Action::Run(&["--metrics-only", "--threads", "2", "--safety", "none"]),
        large: true,
    },
    Case {
        name: "crowd1000_check",
        scenario: Scenario::Generated {
            args: CROWD_1000,
            append: "",
        },
        action: Action::Check,
        large: true,
    },
    Case {
        name: "crowd1000_1thread",
        scenario: Scenario::Generated {
            args: CROWD_1000,
            append: "",
        },
        action: Action::Run(&["--metrics-only", "--threads", "1"]),
        large: true,
    },
    Case {
        name: "crowd1000_2threads",
        scenario: Scenario::Generated {
            args: CROWD_1000,
            append: "",
        },
        action: Action::Run(&["--metrics-only", "--threads", "2"]),
        large: true,
    },
];

/// Runs the gold set; records the fingerprints or compares them with the manifest.
pub fn run(root: &Path, record: bool, quick: bool) -> Result<(), String> {
    crate::cargo(&["build", "--release", "--quiet", "-p", "petrel-cli"], &[])?;
    let petrel = root.join("target/release/petrel");
    // Paths relative to the root: an output that names its scenario or directory is the same
    // in any checkout.
    let work = Path::new("target/gold");
    let _ = std::fs::remove_dir_all(root.join(work));
    let mut found = BTreeMap::new();
    for case in CASES.iter().filter(|c| !(quick && c.large)) {
        eprintln!("xtask: gold: {}", case.name);
        let dir = work.join(case.name);
        std::fs::create_dir_all(root.join(&dir)).map_err(|e| format!("{}: {e}", dir.display()))?;
        let scenario = scenario(root, &petrel, &case.scenario, &dir)?;
        let out = dir.join("out");
        let out_str = out.display().to_string();
        let scenario_str = scenario.display().to_string();
        let args: Vec<String> = match case.action {
            Action::Run(extra) => ["run", &scenario_str, "--out", &out_str, "--no-figures"]
                .iter()
                .map(ToString::to_string)
                .chain(extra.iter().map(|a| a.replace("{out}", &out_str)))
                .collect(),
            Action::Check => vec!["check".into(), scenario_str.clone()],
            Action::Sweep(extra) => ["sweep", &scenario_str, "--out", &out_str]
                .iter()
                .chain(extra)
                .map(ToString::to_string)
                .collect(),
        };
        let out_abs = root.join(&out);
        if !matches!(case.action, Action::Sweep(_)) {
            std::fs::create_dir_all(&out_abs).map_err(|e| format!("{}: {e}", out.display()))?;
        }
        let stdout = petrel_in(root, &petrel, &args)?;
        if let Action::Check = case.action {
            std::fs::write(out_abs.join("stdout.txt"), stdout).map_err(|e| e.to_string())?;
        }
        for file in files(&out_abs)? {
            let mut bytes = std::fs::read(&file).map_err(|e| format!("{}: {e}", file.display()))?;
            if file.ends_with("runs.journal") {
                // Runs are journalled as they finish, in an order the threads choose.
                let mut lines: Vec<&[u8]> = bytes.split_inclusive(|&b| b == b'\n').collect();
                lines.sort_unstable();
                bytes = lines.concat();
            }
            let rel = file.strip_prefix(&out_abs).map_err(|e| e.to_string())?;
            let key = format!("{}/{}", case.name, rel.display());
            found.insert(key, format!("{:016x} {}", fnv1a(&bytes), bytes.len()));
        }
    }
    let manifest = root.join(MANIFEST);
    if record {
        let mut text = String::from(
            "# cargo xtask gold: FNV-1a 64 fingerprint and size of every output of the gold set\n",
        );
        for (key, print) in &found {
            let _ = writeln!(text, "{print} {key}");
        }
        std::fs::write(&manifest, text).map_err(|e| format!("{MANIFEST}: {e}"))?;
        eprintln!("xtask: gold: {} files recorded in {MANIFEST}", found.len());
        return Ok(());
    }
    let text = std::fs::read_to_string(&manifest).map_err(|e| format!("{MANIFEST}: {e}"))?;
    let mut pinned = BTreeMap::new();
    for line in text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.is_empty())
    {
        let mut parts = line.splitn(3, ' ');
        let (Some(hash), Some(len), Some(key)) = (parts.next(), parts.next(), parts.next()) else {
            return Err(format!("{MANIFEST}: malformed line {line:?}"));
        };
        pinned.insert(key.to_string(), format!("{hash} {len}"));
    }
    let mut problems = Vec::new();
    for (key, print) in &pinned {
        let case = key.split('/').next().unwrap_or_default();
        if quick && CASES.iter().any(|c| c.large && c.name == case) {
            continue;
        }
        match found.get(key) {
            None => problems.push(format!("{key}: not written")),
            Some(p) if p != print => problems.push(format!("{key}: differs ({p}, pinned {print})")),
            Some(_) => {}
        }
    }
    for key in found.keys().filter(|k| !pinned.contains_key(*k)) {
        problems.push(format!("{key}: written but not pinned"));
    }
    if problems.is_empty() {
        eprintln!("xtask: gold: {} files byte-identical", found.len());
        Ok(())
    } else {
        Err(format!(
            "gold set: {} of {} files moved (outputs in target/gold/):\n  {}",
            problems.len(),
            found.len(),
            problems.join("\n  ")
        ))
    }
}

/// Writes the case's scenario into `dir` (relative to the root) and returns its path.
fn scenario(root: &Path, petrel: &Path, source: &Scenario, dir: &Path) -> Result<PathBuf, String> {
    let path = dir.join("scenario.toml");
    let text = match source {
        Scenario::File(file) => return Ok(PathBuf::from(file)),
        Scenario::Edited {
            base,
            replace,
            append,
        } => {
            let mut text =
                std::fs::read_to_string(root.join(base)).map_err(|e| format!("{base}: {e}"))?;
            for (from, to) in *replace {
                if !text.contains(from) {
                    return Err(format!("gold: {base} no longer holds {from:?}"));
                }
                text = text.replacen(from, to, 1);
            }
            text + append
        }
        Scenario::Generated { args, append } => {
            let mut all: Vec<String> = args.iter().map(ToString::to_string).collect();
            all.extend(["--out".into(), path.display().to_string()]);
            petrel_in(root, petrel, &all)?;
            std::fs::read_to_string(root.join(&path))
                .map_err(|e| format!("{}: {e}", path.display()))?
                + append
        }
    };
    std::fs::write(root.join(&path), text).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(path)
}

/// Runs the built `petrel` in the workspace root; returns its standard output.
fn petrel_in(root: &Path, petrel: &Path, args: &[String]) -> Result<Vec<u8>, String> {
    let out = Command::new(petrel)
        .current_dir(root)
        .args(args)
        .output()
        .map_err(|e| format!("cannot start {}: {e}", petrel.display()))?;
    if out.status.success() {
        Ok(out.stdout)
    } else {
        Err(format!(
            "petrel {} failed ({}):\n{}",
            args.join(" "),
            out.status,
            String::from_utf8_lossy(&out.stderr)
        ))
    }
}

/// Every file under `dir`, figures aside, in sorted order.
fn files(dir: &Path) -> Result<Vec<PathBuf>, String> {
    let mut all = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).map_err(|e| format!("{}: {e}", d.display()))? {
            let path = entry.map_err(|e| e.to_string())?.path();
            let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
            if path.is_dir() {
                stack.push(path);
            } else if !matches!(ext, "png" | "svg" | "gif") {
                all.push(path);
            }
        }
    }
    all.sort();
    Ok(all)
}

/// The 64-bit FNV-1a hash: a change detector, not a cryptographic digest.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}
