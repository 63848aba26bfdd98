//! `cargo xtask mutants [--fast]`: each mutant is one deliberate break of the code (a text
//! edit of one file) and the test that must fail on it. The edit is applied to the work tree,
//! the test run, and the file restored whatever happens. `--fast` runs the subset whose tests
//! build a single crate (`cargo xtask ci` runs it; `ci --full` runs them all).

use std::path::Path;
use std::process::Command;

/// A deliberate break and the test that must catch it.
struct Mutant {
    /// What the break is.
    name: &'static str,
    /// The file edited, from the workspace root.
    file: &'static str,
    /// The text replaced (must occur in the file)…
    from: &'static str,
    /// …by this.
    to: &'static str,
    /// `cargo test` arguments that run the catching test.
    test: &'static [&'static str],
    /// In the fast subset that `cargo xtask ci` always runs: its test builds one crate.
    fast: bool,
}

const MUTANTS: &[Mutant] = &[
    Mutant {
        name: "the grid drops one neighbour of every vessel",
        file: "crates/petrel-formation/src/controller/search.rs",
        from: "                lane.found.sort_unstable_by_key(|&(j, _)| j);\n",
        to: "                lane.found.sort_unstable_by_key(|&(j, _)| j);\n                lane.found.pop();\n",
        test: &["-p", "petrel-formation", "--test", "neighbour_search"],
        fast: true,
    },
    Mutant {
        name: "a type error inside [[agents]] is placed in the first agent",
        file: "crates/petrel-sim/src/locate.rs",
        from: ".position(|e| probe(top, e).is_some_and(|m| m == message))?;",
        to: ".position(|e| probe(top, e).is_some_and(|m| m == message)).map(|_| 0)?;",
        test: &["-p", "petrel-sim", "--test", "error_locations"],
        fast: true,
    },
    Mutant {
        name: "the gain bound takes the largest rho for its lower end",
        file: "crates/petrel-consensus/src/spectral/mod.rs",
        from: "        g_rho(rho_min, mu.lower)\n",
        to: "        g_rho(rho_max, mu.lower)\n",
        test: &["-p", "petrel-consensus", "--test", "spectral"],
        fast: true,
    },
    Mutant {
        name: "the link cap scales the position term but not the velocity term",
        file: "crates/petrel-formation/src/controller/step.rs",
        from: "(own.0 - (own.0 - x) * f, own.1 - (own.1 - v) * f)",
        to: "(own.0 - (own.0 - x) * f, v)",
        test: &["-p", "petrel-sim", "--test", "liveness"],
        fast: false,
    },
    Mutant {
        name: "a vessel's saturated nominal is clipped to the nearest deliverable point",
        file: "crates/petrel-safety/src/filter.rs",
        from: "            along_its_direction(input.nominal, &planes[..hard])\n",
        to: "            closest_point(input.nominal, &planes[..hard]).unwrap_or(input.nominal)\n",
        test: &["-p", "petrel-sim", "--test", "encounters"],
        fast: true,
    },
    Mutant {
        name: "the link cap never binds",
        file: "crates/petrel-formation/src/controller/step.rs",
        from: "if apart <= cap * cap {",
        to: "if apart <= f64::INFINITY {",
        test: &["-p", "petrel-sim", "--test", "liveness"],
        fast: true,
    },
    Mutant {
        name: "a channel's view of agent j is offset by agent i's formation offset",
        file: "crates/petrel-formation/src/controller/step.rs",
        from: "(v.position - offsets[j], v.velocity - offset_rates[j])",
        to: "(v.position - offsets[i], v.velocity - offset_rates[i])",
        test: &["-p", "petrel-formation", "--test", "stages"],
        fast: true,
    },
    Mutant {
        name: "validation reports the line below the field",
        file: "crates/petrel-sim/src/scenario/mod.rs",
        from: "self.line = Some(l);",
        to: "self.line = Some(l + 1);",
        test: &["-p", "petrel-sim", "--test", "bad_inputs"],
        fast: false,
    },
    Mutant {
        name: "the APF's emergency barrier pulls instead of pushing",
        file: "crates/petrel-apf/src/potential.rs",
        from: "let emergency = -barrier_gradient(",
        to: "let emergency = barrier_gradient(",
        test: &["-p", "petrel-apf", "--test", "encounters"],
        fast: true,
    },
    Mutant {
        name: "the ESO's bandwidth gains are (3, 3, 0.5), not (3, 3, 1)",
        file: "crates/petrel-observer/src/eso.rs",
        from: "            alpha3: 1.0,\n",
        to: "            alpha3: 0.5,\n",
        test: &[
            "-p",
            "petrel-sim",
            "--test",
            "paper_claims",
            "--",
            "eso_error",
        ],
        fast: false,
    },
    Mutant {
        name: "the safety filter leaves out the observer's error",
        file: "crates/petrel-safety/src/filter.rs",
        from: "let robust = std::f64::consts::SQRT_2 * p.estimate_error;",
        to: "let robust = 0.0 * p.estimate_error;",
        test: &["-p", "petrel-safety", "--test", "filter"],
        fast: true,
    },
    Mutant {
        name: "the safety filter ignores the COLREGs roles",
        file: "crates/petrel-safety/src/filter.rs",
        from: "|| (self.colregs[input.agent]",
        to: "|| (false && self.colregs[input.agent]",
        test: &["-p", "petrel-sim", "--test", "encounters"],
        fast: false,
    },
    Mutant {
        name: "the safety filter's side preference is port",
        file: "crates/petrel-safety/src/filter.rs",
        from: "Vec2::new(forward.y, -forward.x)",
        to: "Vec2::new(-forward.y, forward.x)",
        test: &["-p", "petrel-sim", "--test", "encounters"],
        fast: false,
    },
    Mutant {
        name: "an output file is written in place, not through a temporary renamed when done",
        file: "crates/petrel-cli/src/output/mod.rs",
        from: "let tmp = path.with_extension(\"partial\");",
        to: "let tmp = path.to_path_buf();",
        test: &["-p", "petrel-cli", "--test", "cli", "--", "killed"],
        fast: false,
    },
    Mutant {
        name: "an interrupt is not noticed between output files",
        file: "crates/petrel-cli/src/failure.rs",
        from: "    if flag.load(Ordering::Relaxed) {\n        Err(Failure {",
        to: "    if false && flag.load(Ordering::Relaxed) {\n        Err(Failure {",
        test: &["-p", "petrel-cli", "--test", "cli", "--", "interrupted"],
        fast: false,
    },
    Mutant {
        name: "the safety filter leaves out barriers that the input set does not satisfy",
        file: "crates/petrel-safety/src/filter.rs",
        from: "<= offset + 1e-9 * offset.abs().max(1.0)",
        to: "<= offset - 0.3",
        test: &["-p", "petrel-safety", "--test", "filter"],
        fast: false,
    },
    Mutant {
        name: "two overlapping boxes report a positive clearance",
        file: "crates/petrel-core/src/footprint.rs",
        from: "    -depth\n}",
        to: "    depth\n}",
        test: &["-p", "petrel-core", "--test", "footprint"],
        fast: true,
    },
    Mutant {
        name: "the safety filter guards hand points whatever the criterion",
        file: "crates/petrel-safety/src/filter.rs",
        from: "reach_own + self.reach[view.agent] + p.margin",
        to: "p.collision_distance + p.margin",
        test: &["-p", "petrel-sim", "--test", "safety", "--", "hulls_apart"],
        fast: false,
    },
    Mutant {
        name: "the formation law is not told how fast the offsets move",
        file: "crates/petrel-sim/src/runner/world.rs",
        from: ".set_offsets(&self.offsets, &self.offset_rates);",
        to: ".set_offsets(&self.offsets, &vec![Vec2::zeros(); self.offsets.len()]);",
        test: &["-p", "petrel-sim", "--test", "formations"],
        fast: false,
    },
    Mutant {
        name: "a UAV sees no other UAV in the safety filter",
        file: "crates/petrel-formation/src/controller/search.rs",
        from: "if gap.norm_squared() <= range * range {",
        to: "if gap.norm_squared() <= 0.0 * range {",
        test: &[
            "-p",
            "petrel-sim",
            "--test",
            "safety",
            "--",
            "the_filter_keeps_uavs",
        ],
        fast: false,
    },
    Mutant {
        name: "the COLREGs guidance turns the route velocity to port",
        file: "crates/petrel-colregs/src/guidance.rs",
        from: "let turned = |turn: f64| rotate(route_velocity, -turn);",
        to: "let turned = |turn: f64| rotate(route_velocity, turn);",
        test: &[
            "-p",
            "petrel-sim",
            "--test",
            "colregs_encounters",
            "against_traffic",
        ],
        fast: false,
    },
    Mutant {
        name: "the guidance drops an alteration as soon as the route is free",
        file: "crates/petrel-colregs/src/guidance.rs",
        from: "        course.retain_threats(closing);\n",
        to: "        course.retain_threats(|_| false);\n",
        test: &[
            "-p",
            "petrel-sim",
            "--test",
            "colregs_encounters",
            "cooperatively",
        ],
        fast: false,
    },
    Mutant {
        name: "a vessel pushed into an obstacle slides away from its slot",
        file: "crates/petrel-formation/src/controller/obstacles.rs",
        from: ".map_or(1.0, f64::signum);",
        to: ".map_or(1.0, |c: f64| -c.signum());",
        test: &["-p", "petrel-sim", "--test", "obstacles", "channel"],
        fast: false,
    },
    Mutant {
        name: "an agent arrives only exactly at its slot",
        file: "crates/petrel-sim/src/metrics/mod.rs",
        from: "if m.arrived.is_none() && m.track_last <= self.slot_tolerance {",
        to: "if m.arrived.is_none() && m.track_last <= 0.0 {",
        test: &["-p", "petrel-sim", "--test", "arrival"],
        fast: false,
    },
    Mutant {
        name: "the free-motion bound forgets the slot tolerance",
        file: "crates/petrel-sim/src/metrics/mod.rs",
        from: "<= m.speed_cap * t + self.slot_tolerance {",
        to: "<= m.speed_cap * t {",
        test: &["-p", "petrel-sim", "--test", "arrival"],
        fast: false,
    },
    Mutant {
        name: "the observer's error is judged against twice its bound",
        file: "crates/petrel-sim/src/metrics/mod.rs",
        from: "if axis > m.estimate_error {",
        to: "if axis > 2.0 * m.estimate_error {",
        test: &["-p", "petrel-sim", "--test", "assumptions"],
        fast: false,
    },
    Mutant {
        name: "the drift is judged against twice its budget",
        file: "crates/petrel-sim/src/metrics/mod.rs",
        from: "if drift > m.drift_budget {",
        to: "if drift > 2.0 * m.drift_budget {",
        test: &["-p", "petrel-sim", "--test", "assumptions"],
        fast: false,
    },
    Mutant {
        name: "a filter range too short is never refused",
        file: "crates/petrel-sim/src/scenario/build.rs",
        from: "(range <= needed).then_some((range, needed))",
        to: "(range < 0.0).then_some((range, needed))",
        test: &["-p", "petrel-cli", "--test", "cli", "a_range"],
        fast: false,
    },
    Mutant {
        name: "a traffic ship turns at half its rate",
        file: "crates/petrel-sim/src/traffic.rs",
        from: "let radius = speed / self.turn_rate_deg_s.to_radians();",
        to: "let radius = speed / (2.0 * self.turn_rate_deg_s.to_radians());",
        test: &["-p", "petrel-sim", "--lib", "traffic"],
        fast: false,
    },
];

/// The mutants whose text is no longer in their file (`tidy` fails on any).
pub fn stale(root: &Path) -> Vec<String> {
    MUTANTS
        .iter()
        .filter(|m| {
            std::fs::read_to_string(root.join(m.file)).map_or(true, |text| !text.contains(m.from))
        })
        .map(|m| format!("mutant \"{}\": its text is no longer in {}", m.name, m.file))
        .collect()
}

/// Runs every mutant, or with `fast` only the fast subset; fails naming each one that no test
/// caught.
pub fn run(root: &Path, fast: bool) -> Result<(), String> {
    let stale = stale(root);
    if !stale.is_empty() {
        return Err(stale.join("\n"));
    }
    let mut survivors = Vec::new();
    for m in MUTANTS.iter().filter(|m| m.fast || !fast) {
        let path = root.join(m.file);
        let original =
            std::fs::read_to_string(&path).map_err(|e| format!("cannot read {}: {e}", m.file))?;
        let restore = Restore {
            path: &path,
            text: &original,
        };
        std::fs::write(&path, original.replacen(m.from, m.to, 1))
            .map_err(|e| format!("cannot write {}: {e}", m.file))?;
        eprintln!("xtask: mutant: {}", m.name);
        let out = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
            .current_dir(root)
            .arg("test")
            .args(m.test)
            .output()
            .map_err(|e| format!("cannot run cargo test: {e}"))?;
        drop(restore);
        // Killed means a test ran and failed; a mutant that does not compile proves nothing.
        let failed = String::from_utf8_lossy(&out.stdout).contains("test result: FAILED");
        if out.status.success() {
            survivors.push(m.name);
            eprintln!("xtask:   SURVIVED (cargo test {})", m.test.join(" "));
        } else if !failed {
            return Err(format!(
                "mutant \"{}\" did not build or its tests did not run:\n{}",
                m.name,
                String::from_utf8_lossy(&out.stderr)
            ));
        } else {
            eprintln!("xtask:   killed by cargo test {}", m.test.join(" "));
        }
    }
    if survivors.is_empty() {
        Ok(())
    } else {
        Err(format!("mutants no test caught: {}", survivors.join("; ")))
    }
}

/// Puts the original text back when dropped, also on an early return.
struct Restore<'a> {
    path: &'a Path,
    text: &'a str,
}

impl Drop for Restore<'_> {
    fn drop(&mut self) {
        let _ = std::fs::write(self.path, self.text);
    }
}
