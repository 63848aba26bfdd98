//! `cargo xtask tidy`: checks that keep the documentation true to the code, and every
//! mutant's target text present.

use std::path::{Path, PathBuf};
use std::process::Command;

/// Every check; all failures are reported together.
pub fn run(root: &Path) -> Result<(), String> {
    let mut problems = Vec::new();
    let readme = read(&root.join("README.md"))?;
    let architecture = read(&root.join("docs/ARCHITECTURE.md"))?;
    for name in crates(root)? {
        for (doc, text) in [
            ("README.md", &readme),
            ("docs/ARCHITECTURE.md", &architecture),
        ] {
            if !text.contains(&format!("`{name}`")) && !text.contains(&format!("crates/{name}")) {
                problems.push(format!("{doc} does not name the crate {name}"));
            }
        }
    }
    for sub in subcommands(root)? {
        if !readme.contains(&format!("petrel {sub}")) {
            problems.push(format!("README.md does not show `petrel {sub}`"));
        }
        if !architecture.contains(&format!("`{sub}`")) {
            problems.push(format!(
                "docs/ARCHITECTURE.md does not name the subcommand `{sub}`"
            ));
        }
    }
    problems.extend(paths_outside(root)?);
    problems.extend(bench_lints(root)?);
    problems.extend(quoted_figures(root, &readme)?);
    problems.extend(crate::mutants::stale(root));
    if problems.is_empty() {
        Ok(())
    } else {
        Err(format!(
            "tidy found {} problem(s):\n  {}",
            problems.len(),
            problems.join("\n  ")
        ))
    }
}

fn read(path: &Path) -> Result<String, String> {
    std::fs::read_to_string(path).map_err(|e| format!("cannot read {}: {e}", path.display()))
}

/// The crates under `crates/`.
fn crates(root: &Path) -> Result<Vec<String>, String> {
    let dir = root.join("crates");
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .map_err(|e| format!("cannot read {}: {e}", dir.display()))?
        .filter_map(Result::ok)
        .filter(|e| e.path().join("Cargo.toml").is_file())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    Ok(names)
}

/// The `petrel` subcommands, from its own `--help`.
fn subcommands(root: &Path) -> Result<Vec<String>, String> {
    let out = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
        .current_dir(root)
        .args(["run", "--quiet", "-p", "petrel-cli", "--", "--help"])
        .output()
        .map_err(|e| format!("cannot run petrel --help: {e}"))?;
    if !out.status.success() {
        return Err(format!(
            "petrel --help failed: {}",
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    let help = String::from_utf8_lossy(&out.stdout).into_owned();
    let names: Vec<String> = help
        .lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next())
        .filter(|n| *n != "help")
        .map(ToString::to_string)
        .collect();
    if names.is_empty() {
        return Err(format!("no subcommands in petrel --help:\n{help}"));
    }
    Ok(names)
}

/// Files the repository tracks.
fn tracked(root: &Path) -> Result<Vec<PathBuf>, String> {
    let out = Command::new("git")
        .current_dir(root)
        .args(["ls-files", "-z"])
        .output()
        .map_err(|e| format!("cannot run git ls-files: {e}"))?;
    Ok(String::from_utf8_lossy(&out.stdout)
        .split('\0')
        .filter(|p| !p.is_empty())
        .map(|p| root.join(p))
        .collect())
}

/// References to files outside the repository: the paper's notes and design pages it was
/// built from are not part of it, and a relative Markdown link must land inside it.
fn paths_outside(root: &Path) -> Result<Vec<String>, String> {
    const OUTSIDE: [&str; 4] = ["../shared", "shared/paper", "shared/design", "NOTES"];
    let mut problems = Vec::new();
    for path in tracked(root)? {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .unwrap_or_default();
        if !matches!(ext, "rs" | "md" | "toml" | "sh" | "yml" | "json")
            && !path.ends_with(".ci/run")
        {
            continue;
        }
        let Ok(text) = std::fs::read_to_string(&path) else {
            continue;
        };
        let rel = path
            .strip_prefix(root)
            .unwrap_or(&path)
            .display()
            .to_string();
        if rel == "xtask/src/tidy.rs" {
            continue;
        }
        for (n, line) in text.lines().enumerate() {
            if let Some(bad) = OUTSIDE.iter().find(|b| line.contains(**b)) {
                problems.push(format!(
                    "{rel}:{}: points outside the repository ({bad})",
                    n + 1
                ));
            }
        }
        if ext == "md" {
            problems.extend(markdown_links(root, &path, &rel, &text));
        }
    }
    Ok(problems)
}

/// Relative Markdown link targets that do not exist inside the repository.
fn markdown_links(root: &Path, path: &Path, rel: &str, text: &str) -> Vec<String> {
    let dir = path.parent().unwrap_or(root);
    let mut problems = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let mut rest = line;
        while let Some(at) = rest.find("](") {
            rest = &rest[at + 2..];
            let Some(end) = rest.find(')') else { break };
            let target = rest[..end].split('#').next().unwrap_or_default();
            rest = &rest[end..];
            if target.is_empty() || target.contains("://") || target.starts_with("mailto:") {
                continue;
            }
            let resolved = dir.join(target);
            let inside = resolved.canonicalize().is_ok_and(|p| p.starts_with(root));
            if !inside {
                problems.push(format!(
                    "{rel}:{}: link {target} is missing or outside the repository",
                    n + 1
                ));
            }
        }
    }
    problems
}

/// The benches package cannot inherit the workspace lints (it denies `unsafe_code` instead of
/// forbidding it, for its counting allocator), so its copy must otherwise be the same.
fn bench_lints(root: &Path) -> Result<Vec<String>, String> {
    let parse = |p: &Path| -> Result<toml::Table, String> {
        toml::from_str(&read(p)?).map_err(|e| format!("{}: {e}", p.display()))
    };
    let workspace = parse(&root.join("Cargo.toml"))?;
    let benches = parse(&root.join("benches/Cargo.toml"))?;
    let ws = workspace
        .get("workspace")
        .and_then(|w| w.get("lints"))
        .cloned();
    let bl = benches.get("lints").cloned();
    let (Some(toml::Value::Table(mut ws)), Some(toml::Value::Table(mut bl))) = (ws, bl) else {
        return Ok(vec!["missing [workspace.lints] or benches' [lints]".into()]);
    };
    let mut problems = Vec::new();
    for t in [&mut ws, &mut bl] {
        if let Some(toml::Value::Table(rust)) = t.get_mut("rust") {
            rust.remove("unsafe_code");
        }
    }
    for group in ["rust", "clippy"] {
        if ws.get(group) != bl.get(group) {
            problems.push(format!(
                "benches/Cargo.toml [lints.{group}] differs from the workspace's: {:?} vs {:?}",
                bl.get(group),
                ws.get(group)
            ));
        }
    }
    Ok(problems)
}

/// The README's numbers for the paper's study are those of the pinned summaries (which the
/// CLI tests and `.ci/run` keep equal to what the study produces).
fn quoted_figures(root: &Path, readme: &str) -> Result<Vec<String>, String> {
    let summary = |case: &str| -> Result<serde_json::Value, String> {
        let p = root.join("docs/figures").join(case).join("summary.json");
        serde_json::from_str(&read(&p)?).map_err(|e| format!("{}: {e}", p.display()))
    };
    let (with, without) = (summary("with_avoidance")?, summary("without_avoidance")?);
    let num = |v: &serde_json::Value| v.as_f64().unwrap_or(f64::NAN);
    let worst = |v: &serde_json::Value| {
        v["tracking_error_last10s_m"]
            .as_object()
            .map_or(f64::NAN, |m| m.values().map(num).fold(0.0, f64::max))
    };
    let pair = |v: &serde_json::Value| {
        v.as_array()
            .map(|p| {
                p.iter()
                    .filter_map(|n| n.as_str())
                    .collect::<Vec<_>>()
                    .join("–")
            })
            .unwrap_or_default()
    };
    let collision = &without["collisions"][0];
    let quotes = [
        format!("stay {:.3} m apart", num(&with["min_distance_m"])),
        format!(
            "({} at {:.2} s)",
            pair(&with["min_distance_pair"]),
            num(&with["min_distance_t_s"])
        ),
        format!(
            "{} and {} collide at {:.2} s ({:.2} m)",
            collision["pair"][0].as_str().unwrap_or("?"),
            collision["pair"][1].as_str().unwrap_or("?"),
            num(&without["first_collision_s"]),
            num(&collision["min_distance_m"])
        ),
        format!(
            "within {:.3} m",
            (worst(&with).max(worst(&without)) * 1000.0).ceil() / 1000.0
        ),
    ];
    // The README wraps lines: compare with its text on one line.
    let flat = readme.split_whitespace().collect::<Vec<_>>().join(" ");
    Ok(quotes
        .iter()
        .filter(|q| !flat.contains(q.as_str()))
        .map(|q| format!("README.md does not quote the pinned study figure \"{q}\""))
        .collect())
}
