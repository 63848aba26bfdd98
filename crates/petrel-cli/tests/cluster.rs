//! The job scripts of `docs/cluster.md`, run as the schedulers would run them: every Slurm
//! array task and every Kubernetes index with its variables set, then the merge, whose files
//! must equal one unsharded sweep's byte for byte.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The fenced blocks of `docs/cluster.md` that follow a `<!-- file: NAME -->` line.
fn files() -> BTreeMap<String, String> {
    let page = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/cluster.md"),
    )
    .expect("docs/cluster.md");
    let mut files = BTreeMap::new();
    let mut lines = page.lines();
    while let Some(line) = lines.next() {
        let Some(name) = line
            .strip_prefix("<!-- file: ")
            .and_then(|l| l.strip_suffix(" -->"))
        else {
            continue;
        };
        assert!(
            lines.next().is_some_and(|l| l.starts_with("```")),
            "{name}: no block"
        );
        let body: Vec<&str> = lines.by_ref().take_while(|l| *l != "```").collect();
        files.insert(name.to_string(), body.join("\n") + "\n");
    }
    files
}

/// The shell script in a manifest's `args: - |` block scalar, dedented.
fn container_script(manifest: &str) -> String {
    let lines: Vec<&str> = manifest.lines().collect();
    let start = lines
        .iter()
        .position(|l| l.trim_end().ends_with("- |"))
        .expect("an args block scalar");
    let body: Vec<&str> = lines[start + 1..]
        .iter()
        .take_while(|l| l.trim().is_empty() || indent(l) > indent(lines[start]))
        .copied()
        .collect();
    let margin = indent(body[0]);
    body.iter()
        .map(|l| l.get(margin..).unwrap_or(""))
        .collect::<Vec<_>>()
        .join("\n")
        + "\n"
}

fn indent(line: &str) -> usize {
    line.len() - line.trim_start().len()
}

/// The `env` entries of a manifest: `- name: X` followed by `value: "Y"`.
fn manifest_env(manifest: &str) -> Vec<(String, String)> {
    let lines: Vec<&str> = manifest.lines().map(str::trim).collect();
    lines
        .windows(2)
        .filter_map(|w| {
            let name = w[0].strip_prefix("- name: ")?;
            let value = w[1].strip_prefix("value: ")?;
            let value = value.split('#').next()?.trim().trim_matches('"');
            Some((name.to_string(), value.to_string()))
        })
        .collect()
}

/// The integer after `key: ` in a manifest.
fn manifest_number(manifest: &str, key: &str) -> usize {
    manifest
        .lines()
        .find_map(|l| l.trim().strip_prefix(key)?.trim().parse().ok())
        .unwrap_or_else(|| panic!("no {key} in the manifest"))
}

/// Runs `script` with bash, `petrel` first on its PATH, in `dir`, with `vars`; returns its
/// standard output.
fn run_script(script: &str, dir: &Path, vars: &[(&str, String)]) -> String {
    let bin = Path::new(env!("CARGO_BIN_EXE_petrel")).parent().unwrap();
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let o = Command::new("bash")
        .arg("-c")
        .arg(script)
        .current_dir(dir)
        .env("PATH", path)
        .envs(vars.iter().map(|(k, v)| (*k, v.as_str())))
        .output()
        .expect("run bash");
    assert!(
        o.status.success(),
        "the script failed:\n{script}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("petrel-cluster-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

const RUNS: usize = 8;

/// A short campaign of the paper's study and the files one unsharded sweep of it writes, with
/// the seed and `--vary` the scripts use (which they are checked to contain).
fn reference(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper.toml"),
    )
    .unwrap()
    .replacen("duration = 80.0", "duration = 2.0", 1);
    let scenario = dir.join("paper.toml");
    std::fs::write(&scenario, text).unwrap();
    let out = dir.join("reference");
    let o = Command::new(env!("CARGO_BIN_EXE_petrel"))
        .args([
            "sweep",
            scenario.to_str().unwrap(),
            "--runs",
            &RUNS.to_string(),
        ])
        .args(["--seed", "7", "--vary", "controller.gain=1.5..3", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    out
}

/// The merged campaign equals the reference, file by file.
fn assert_same_campaign(merged: &Path, reference: &Path) {
    for file in ["runs.csv", "aggregate.json", "figures/min_distance.png"] {
        let (a, b) = (merged.join(file), reference.join(file));
        assert!(
            std::fs::read(&a).unwrap() == std::fs::read(&b).unwrap(),
            "{} differs from {}",
            a.display(),
            b.display()
        );
    }
}

#[test]
fn the_slurm_scripts_make_the_campaign_one_sweep_makes() {
    let files = files();
    let (sweep, merge) = (&files["sweep.sbatch"], &files["merge.sbatch"]);
    assert!(files["submit.sh"].contains("--dependency=afterok"));
    assert!(
        sweep.contains("--seed 7 --vary controller.gain=1.5..3") && sweep.contains("--shard auto")
    );
    let dir = scratch("slurm");
    let reference = reference(&dir);
    // The array as its #SBATCH line gives it: --array=MIN-MAX.
    let range = sweep
        .lines()
        .find_map(|l| l.strip_prefix("#SBATCH --array="))
        .expect("an --array line");
    let (min, max) = range.split_once('-').unwrap();
    let (min, max): (usize, usize) = (min.parse().unwrap(), max.parse().unwrap());
    let campaign = dir.join("campaign");
    let task = |id: usize| {
        let vars = [
            ("CAMPAIGN", campaign.display().to_string()),
            ("SCENARIO", dir.join("paper.toml").display().to_string()),
            ("RUNS", RUNS.to_string()),
            ("SLURM_ARRAY_TASK_ID", id.to_string()),
            ("SLURM_ARRAY_TASK_MIN", min.to_string()),
            ("SLURM_ARRAY_TASK_MAX", max.to_string()),
            ("SLURM_ARRAY_TASK_COUNT", (max - min + 1).to_string()),
            ("SLURM_CPUS_PER_TASK", "1".to_string()),
        ];
        run_script(sweep, &dir, &vars)
    };
    for id in min..=max {
        let out = task(id);
        assert!(
            out.contains(&format!("shard {}/{}", id - min, max - min + 1)),
            "{out}"
        );
    }
    // A requeued task resumes its finished shard and changes nothing.
    let shard = campaign.join(format!("shard-{min}"));
    let before = std::fs::read(shard.join("runs.csv")).unwrap();
    let out = task(min);
    assert!(!out.contains("shard 0/"), "the second time resumes: {out}");
    assert_eq!(std::fs::read(shard.join("runs.csv")).unwrap(), before);
    run_script(merge, &dir, &[("CAMPAIGN", campaign.display().to_string())]);
    assert_same_campaign(&campaign.join("merged"), &reference);
    // Merging again skips the merge's own output among the shards.
    run_script(merge, &dir, &[("CAMPAIGN", campaign.display().to_string())]);
    assert_same_campaign(&campaign.join("merged"), &reference);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_kubernetes_jobs_make_the_campaign_one_sweep_makes() {
    let files = files();
    let (sweep, merge) = (&files["sweep-job.yaml"], &files["merge-job.yaml"]);
    assert!(sweep.contains("completionMode: Indexed"));
    let completions = manifest_number(sweep, "completions:");
    let env = manifest_env(sweep);
    let count = env
        .iter()
        .find(|(k, _)| k == "PETREL_SHARD_COUNT")
        .map(|(_, v)| v.clone());
    assert_eq!(
        count,
        Some(completions.to_string()),
        "PETREL_SHARD_COUNT is the completions"
    );
    let script = container_script(sweep);
    assert!(
        script.contains("--seed 7 --vary controller.gain=1.5..3")
            && script.contains("--shard auto")
    );
    let dir = scratch("k8s");
    let reference = reference(&dir);
    let campaign = dir.join("campaign");
    // The manifest's variables, with its paths and run count pointed at the test campaign.
    let test_value = |k: &str, v: &str| match k {
        "CAMPAIGN" => campaign.display().to_string(),
        "SCENARIO" => dir.join("paper.toml").display().to_string(),
        "RUNS" => RUNS.to_string(),
        _ => v.to_string(),
    };
    for index in 0..completions {
        let mut vars: Vec<(&str, String)> = env
            .iter()
            .map(|(k, v)| (k.as_str(), test_value(k, v)))
            .collect();
        vars.push(("JOB_COMPLETION_INDEX", index.to_string()));
        let out = run_script(&script, &dir, &vars);
        assert!(
            out.contains(&format!("shard {index}/{completions}")),
            "{out}"
        );
    }
    let merge_env = manifest_env(merge);
    let vars: Vec<(&str, String)> = merge_env
        .iter()
        .map(|(k, v)| (k.as_str(), test_value(k, v)))
        .collect();
    run_script(&container_script(merge), &dir, &vars);
    assert_same_campaign(&campaign.join("merged"), &reference);
    let _ = std::fs::remove_dir_all(&dir);
}

/// `--shard auto` outside any scheduler names the variables it looked for, with exit 2.
#[test]
fn shard_auto_without_a_scheduler_names_the_variables() {
    let dir = scratch("none");
    let o = Command::new(env!("CARGO_BIN_EXE_petrel"))
        .args(["sweep", "x.toml", "--runs", "4", "--shard", "auto", "--out"])
        .arg(dir.join("out"))
        .env_remove("SLURM_ARRAY_TASK_ID")
        .env_remove("JOB_COMPLETION_INDEX")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("SLURM_ARRAY_TASK_ID") && err.contains("JOB_COMPLETION_INDEX"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
