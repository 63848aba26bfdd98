//! `petrel check`: a scenario validated, and its graph, observer, gain, delay and
//! safety-range analysis printed.

use crate::failure::{Failure, failure};
use petrel_consensus::GraphKind;
use petrel_consensus::spectral::{GainBounds, Interval, Method, Strategy, TOLERANCE, Verdict};
use petrel_sim::laws::Safety;
use petrel_sim::scenario::AgentConfig;
use petrel_sim::{Scenario, Simulation};
use std::path::Path;

/// Eigenvalues `check` lists one by one when it has them all; otherwise it gives the count
/// and the extremes.
pub(crate) const LISTED_EIGENVALUES: usize = 50;

/// How an eigenvalue figure was obtained, for `check`'s output.
pub(crate) fn method_note(m: Method) -> String {
    match m {
        Method::Dense => "dense".into(),
        Method::Sparse => format!(
            "sparse Cholesky + Lanczos or Collatz-Wielandt bounds, certified to relative width {TOLERANCE:.0e}"
        ),
    }
}

/// An interval as one number when it is exact, else its midpoint and both ends.
pub(crate) fn interval(i: Interval) -> String {
    if i.upper <= i.lower {
        format!("{:.4}", i.lower)
    } else {
        format!("{:.6e} in [{:.6e}, {:.6e}]", i.mid(), i.lower, i.upper)
    }
}

/// The consensus cap, when the scenario sets one: the analysis holds within it only.
fn print_link_cap(s: &Scenario) {
    if s.link_cap().is_finite() {
        say!(
            "  links capped at {} m (controller.link_cap): the analysis below holds while every link stays within it (docs/paper-deviations.md)",
            s.link_cap()
        );
    }
}

pub(crate) fn check(path: &Path, exact: bool) -> Result<(), Failure> {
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
    print_link_cap(&s);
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
pub(crate) fn print_delay_margin(kind: GraphKind, k: &[f64], lambda_max: f64) -> Option<f64> {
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
pub(crate) fn print_switching(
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
pub(crate) fn print_communication(s: &Scenario, margin: Option<f64>) {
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
            .map(petrel_sim::body::Vehicle::position)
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
pub(crate) fn print_collision_laws(s: &Scenario) {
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
pub(crate) fn print_gain_condition(k: &[f64], c: &GainBounds, method: Method) {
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
