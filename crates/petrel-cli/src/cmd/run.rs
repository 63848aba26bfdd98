//! `petrel run`: a scenario simulated, its files written and its summary printed.

use crate::cmd::Overrides;
use crate::failure::{Failure, check_interrupt, failure, interrupt_flag};
use crate::figures;
use crate::output::{Export, Outputs, exports, write_atomic};
use petrel_sim::record::Detail;
use petrel_sim::runner::Run;
use petrel_sim::{Recording, Scenario, Simulation, Summary};
use std::io::Write;
use std::path::Path;

pub(crate) fn run(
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
    let scenario = overrides.apply(Scenario::load(path)?)?;
    let law = scenario.avoidance_law().name();
    let bar = indicatif::ProgressBar::new(100);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} simulating [{bar:40}] {pos}% ({elapsed})",
        )
        .map_err(|e| failure(e.to_string()))?
        .progress_chars("=> "),
    );
    let mut exports = exports(outputs, &scenario)?;
    let started = std::time::Instant::now();
    phase!("simulating {}", path.display());
    let detail = if outputs.metrics_only {
        Detail::Metrics
    } else {
        Detail::Full
    };
    let mut rec = Recording::new(&scenario, detail);
    // On one of the pool's threads, so that the step's parallel parts share the work with
    // it rather than wake it.
    let run = pool.install(|| {
        let mut run = Run::new()
            .observer(&mut rec)
            .progress(|f| {
                // Short runs finish before a bar would help; draw it only after a moment.
                if started.elapsed().as_millis() > 300 {
                    bar.set_position((f * 100.0) as u64);
                }
            })
            .interrupt(&stop);
        for export in &mut exports {
            run = run.observer(export);
        }
        Simulation::new(&scenario)
            .with_threads(pool.current_num_threads())
            .run(run)
    });
    bar.finish_and_clear();
    if let Err(e) = run {
        // No half-written export is left behind.
        exports.into_iter().for_each(Export::abandon);
        return Err(e.into());
    }
    let name = if scenario.name().is_empty() {
        path.display().to_string()
    } else {
        scenario.name().to_string()
    };
    let summary = Summary::of(&rec, &name, law, scenario.duration());
    std::fs::create_dir_all(out)
        .map_err(|e| failure(format!("cannot create {}: {e}", out.display())))?;
    check_interrupt(&stop, out)?;
    for export in exports {
        export.complete()?;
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

/// The run table's lines on the radio, the switching graph and a team that did not settle.
pub(crate) fn print_communication_lines(s: &Summary) {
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

/// The run table's warnings on the filter's assumptions (`docs/safety.md`) that broke.
fn print_assumptions(s: &Summary) {
    let Some(a) = &s.assumptions else {
        return;
    };
    let agents = s.final_tracking_error_m.len();
    for (number, what, breach) in [
        (
            3,
            "the observer's error F − F̂ exceeded its bound",
            &a.observer_error,
        ),
        (
            2,
            "the drift ‖F‖ exceeded what braking leaves for it",
            &a.drift,
        ),
    ] {
        if let Some(w) = &breach.worst {
            say!(
                "  warning: assumption {number} broke: {what} for {} of {agents} agents ({} \
                 samples; worst {} at {:.2} s, {:.3} m/s² against {:.3})",
                breach.agents,
                breach.samples,
                w.agent,
                w.t_s,
                w.value_m_s2,
                w.bound_m_s2
            );
        }
    }
    if s.safety.infeasible_steps > 0 {
        say!(
            "  warning: assumption 1 broke: the filter's constraints could not all be met at \
             {} vessel-steps",
            s.safety.infeasible_steps
        );
    }
}

/// The run table's line on arrival: how many reached their slots and when, beside the
/// free-motion bound.
fn print_arrival(s: &Summary) {
    let a = &s.arrival;
    let time = |t: Option<f64>| t.map_or_else(|| "—".to_string(), |t| format!("{t:.1} s"));
    let bound = if a.free_motion_s.is_empty() {
        String::new()
    } else {
        format!(
            "; free-motion bound median {}, latest {}",
            time(a.free_motion_median_s),
            time(a.free_motion_latest_s)
        )
    };
    say!(
        "  arrived (≤ {} m)       {} of {}, median {}, latest {}{bound}",
        a.slot_tolerance_m,
        a.arrived,
        a.agents,
        time(a.median_s),
        time(a.latest_s)
    );
    if a.stalls > 0 {
        say!(
            "  stalled               {} of {} ({} episodes of no progress over 5 s; longest {})",
            a.stalled_agents,
            a.agents,
            a.stalls,
            time(a.longest_stall_s)
        );
    }
}

pub(crate) fn print_table(s: &Summary, rec: &Recording, out: &Path) {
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
    print_arrival(s);
    print_assumptions(s);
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
pub(crate) const LISTED_AGENTS: usize = 20;

/// The agents `run` lists: all of a team of up to [`LISTED_AGENTS`], else its worst trackers
/// (summary.json has every agent), ties in agent order.
pub(crate) fn listed_agents<'a>(s: &Summary, rec: &'a Recording) -> Vec<&'a String> {
    if rec.names.len() <= LISTED_AGENTS {
        return rec.names.iter().collect();
    }
    // Each agent's error looked up once, not by name at every comparison of the sort.
    let mut worst: Vec<(f64, &String)> = (rec.names.iter())
        .map(|n| (s.tracking_error_last10s_m[n], n))
        .collect();
    worst.sort_by(|a, b| b.0.total_cmp(&a.0));
    worst.truncate(LISTED_AGENTS);
    worst.into_iter().map(|(_, n)| n).collect()
}
