//! The paper's stability claims as property tests on random scenarios.

use petrel_consensus::gains::{check_gains, lyapunov_v1};
use petrel_core::Vec2;
use petrel_observer::{EsoBound, EsoParams};
use petrel_sim::record::{Detail, Recording};
use petrel_sim::sweep::{SweepSpec, Vary, sweep};
use petrel_sim::{Scenario, Simulation};
use petrel_vehicles::usv::{Usv, UsvParams};
use proptest::prelude::*;

fn paper_text() -> String {
    std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/paper.toml"
    ))
    .unwrap()
}

fn edit(text: &str, edits: &[(&str, &str)]) -> String {
    let mut t = text.to_string();
    for (from, to) in edits {
        assert!(t.contains(from), "fixture lacks {from:?}");
        t = t.replacen(from, to, 1);
    }
    t
}

fn record(text: &str) -> (Scenario, Recording) {
    let s = Scenario::parse(text).unwrap();
    let rec = Simulation::new(&s).record(Detail::Full).unwrap();
    (s, rec)
}

/// The acceleration G·u the plant received at sample k (m/s²).
fn applied_accel(rec: &Recording, k: usize, i: usize) -> Vec2 {
    let a = rec.agent(k, i);
    if rec.is_uav[i] {
        a.applied / 2.0
    } else {
        Usv::new(UsvParams::cybership2())
            .unwrap()
            .input_matrix_at(a.heading)
            * a.applied
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(12))]

    /// (a) The ESO bound (38) in closed loop: under random seeded gusts, after a 2 s transient,
    /// every agent's |F − F̂| per axis stays inside `EsoBound::sampled`, with |Ḟ| and |d(Gu)/dt|
    /// measured along the run (central differences of the recorded signals).
    #[test]
    fn eso_error_stays_inside_bound_38(seed in 0u64..1000, usv_rms in 0.0..3.0f64, uav_rms in 0.0..0.8f64, band in 0.2..2.0f64) {
        let gust = format!("kind = \"gust\"\nusv_force_rms = {usv_rms}\nuav_accel_rms = {uav_rms}\nomega_max = {band}");
        let text = edit(&paper_text(), &[
            ("duration = 80.0", "duration = 20.0"),
            ("[simulation]", &format!("[simulation]\nseed = {seed}")),
            ("kind = \"paper\"", &gust),
            ("usv_reading = \"earth_force\"", ""),
        ]);
        let (s, rec) = record(&text);
        let bound = EsoBound::new(&EsoParams::bandwidth(40.0), &nalgebra::Matrix3::identity()).unwrap();
        let dt = s.dt();
        let start = (2.0 / dt) as usize;
        for i in 0..rec.names.len() {
            for axis in 0..2 {
                let f = |k: usize| rec.agent(k, i).lumped[axis];
                let g = |k: usize| applied_accel(&rec, k, i)[axis];
                let rate = |h: &dyn Fn(usize) -> f64| (start..rec.len() - 1).map(|k| ((h(k + 1) - h(k - 1)) / (2.0 * dt)).abs()).fold(0.0, f64::max);
                let (f_rate, g_rate) = (rate(&f), rate(&g));
                let limit = bound.sampled(f_rate, g_rate, dt);
                let worst = (start..rec.len()).map(|k| (f(k) - rec.agent(k, i).command.lumped_estimate[axis]).abs()).fold(0.0, f64::max);
                prop_assert!(worst <= limit, "{} axis {axis}: |F - F^| = {worst} > bound {limit}", rec.names[i]);
                // The rigorous bound is about 13 times the real error at omega_o = 40: only a
                // badly broken observer fails it. The tight figure: for the bandwidth gains
                // (3, 3, 1) a ramp in F leaves F^ behind by 3 |F'| / omega_o, plus Euler's
                // offset of the sampled observer. Wrong gains fail it.
                let tight = 1.3 * (3.0 * f_rate / 40.0 + 0.5 * dt * (f_rate + g_rate));
                prop_assert!(worst <= tight, "{} axis {axis}: |F - F^| = {worst} > tight {tight} (rigorous {limit})", rec.names[i]);
            }
        }
    }
}

/// The paper's team with gains that satisfy the condition of (43)–(46) with room to spare,
/// no avoidance (the proof sets the APF term to zero), and starts jittered by ±1 m. Every
/// agent hears the leader and k = 8: the decay rate is then 0.068 1/s, against 0.005 1/s
/// for the paper's graph at k = 16, so over 50 s the envelope falls by e^{−3.4} and the test
/// checks a decay, not only that V₁ does not rise.
fn stiff_team(r: usize) -> (Scenario, Recording) {
    let text = edit(
        &paper_text(),
        &[
            ("duration = 80.0", "duration = 50.0"),
            ("gain = 2.0 ", "gain = 8.0 "),
            ("leader = [0, 0, 0, 0, 1]", "leader = [1, 1, 1, 1, 1]"),
            ("law = \"improved\"", "law = \"none\""),
        ],
    );
    let base: toml::Value = toml::from_str(&text).unwrap();
    let spec = SweepSpec {
        runs: 1,
        seed: 99,
        vary: vec![],
        jitter: 1.0,
        heading_jitter_deg: 30.0,
    };
    let (s, _) = petrel_sim::sweep::run_scenario(&base, &spec, r).unwrap();
    let rec = Simulation::new(&s).record(Detail::Full).unwrap();
    (s, rec)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(8))]

    /// (b) V₁ of (40) is ultimately bounded as (47) says. The ESO residual ε = F − F̂ plays the
    /// role of the unknown leader acceleration in (43) (the leader itself moves straight), so
    /// Δ = Σ α_i²/(4ζ_i) with α_i = max‖ε_i‖ after a 2 s observer transient t₁ (the ESO
    /// test's) and the Young constants ζ_i = k_i/4 of `petrel check`; then for t ≥ t₁
    /// V₁(t) ≤ V₁(t₁)e^{−𝔖(t−t₁)} + (Δ/𝔖)(1 − e^{−𝔖(t−t₁)}). Over 24 starts the envelope
    /// at T came to at most 0.047 V₁(t₁) (0.22 with ζ = 1 and t₁ = 1 s).
    #[test]
    fn v1_stays_under_the_envelope_of_47(r in 0usize..1_000_000) {
        let (s, rec) = stiff_team(r);
        let n = rec.names.len();
        let k: Vec<f64> = s.agents().iter().map(petrel_sim::scenario::AgentConfig::gain).collect();
        let zeta: Vec<f64> = k.iter().map(|k| k / 4.0).collect();
        let t1 = (2.0 / s.dt()) as usize;
        let alpha: Vec<f64> = (0..n)
            .map(|i| (t1..rec.len()).map(|k| (rec.agent(k, i).lumped - rec.agent(k, i).command.lumped_estimate).norm()).fold(0.0, f64::max))
            .collect();
        let check = check_gains(s.graph(), &k, &zeta, 0.0).unwrap();
        prop_assert!(check.satisfied && check.decay_rate > 0.0, "{check:?}");
        let delta: f64 = alpha.iter().zip(&zeta).map(|(a, z)| a * a / (4.0 * z)).sum();
        let v1 = |kk: usize| {
            let xb1: Vec<Vec2> = (0..n).map(|i| rec.agent(kk, i).error).collect();
            let xb2: Vec<Vec2> = (0..n).map(|i| rec.agent(kk, i).velocity_error).collect();
            let e1: Vec<Vec2> = (0..n).map(|i| rec.agent(kk, i).command.e1).collect();
            let e2: Vec<Vec2> = (0..n).map(|i| rec.agent(kk, i).command.e2).collect();
            lyapunov_v1(&xb1, &xb2, &e1, &e2)
        };
        let v0 = v1(t1);
        let rate = check.decay_rate;
        for kk in (t1..rec.len()).step_by(10) {
            let t = (kk - t1) as f64 * s.dt();
            let envelope = v0 * (-rate * t).exp() + delta / rate * (1.0 - (-rate * t).exp());
            prop_assert!(v1(kk) <= envelope * (1.0 + 1e-9), "t = {}: V1 = {} > {envelope}", rec.times[kk], v1(kk));
        }
        // The envelope itself decays over the run (rate × T ≥ 3), and V1 with it.
        let horizon = (rec.len() - 1 - t1) as f64 * s.dt();
        prop_assert!(rate * horizon >= 3.0, "rate {rate} over {horizon} s");
        let end = v0 * (-rate * horizon).exp() + delta / rate * (1.0 - (-rate * horizon).exp());
        prop_assert!(end < 0.2 * v0, "envelope at T {end} against V1(t1) {v0}");
        prop_assert!(v1(rec.len() - 1) < 0.1 * v0);
    }
}

fn crossings(law: &str, runs: usize) -> Vec<petrel_sim::sweep::RunRow> {
    crossings_with_gain(law, runs, 3.0)
}

/// `runs` random crossing starts of 20 s with emergency barrier gain ω̄ = `gain`.
fn crossings_with_gain(law: &str, runs: usize, gain: f64) -> Vec<petrel_sim::sweep::RunRow> {
    // Random crossing starts: every start moved by up to ±1 m per axis, every heading random.
    let text = edit(
        &paper_text(),
        &[
            ("duration = 80.0", "duration = 20.0"),
            ("law = \"improved\"", &format!("law = \"{law}\"")),
        ],
    );
    let spec = SweepSpec {
        runs,
        seed: 2026,
        // Part C asks for a barrier gain "large enough": ω̄ = 3 on the emergency barrier.
        vary: vec![
            format!("avoidance.params.emergency_gain={gain}..{gain}")
                .parse::<Vary>()
                .unwrap(),
        ],
        jitter: 1.0,
        heading_jitter_deg: 180.0,
    };
    sweep(&text, &spec, None, 0, &|_, _| {}).unwrap()
}

/// (c) With avoidance and unlimited actuation no pair comes within 2r₁ over 200 random
/// crossing starts; (d) without avoidance the same starts do collide, so (c) can fail.
/// Measured with this seed: smallest distance with avoidance 1.038 m. (Over 80 s runs with
/// the paper's ω̄ = 0.3, such starts collide in 3.5% of runs, and 95% without avoidance.)
#[test]
fn avoidance_prevents_collisions_on_random_crossing_starts_and_its_absence_does_not() {
    let with = crossings("improved", 200);
    assert!(
        with.iter()
            .all(|r| r.status == petrel_sim::sweep::RunStatus::Ok)
    );
    let smallest = with
        .iter()
        .map(|r| r.min_distance_m)
        .fold(f64::INFINITY, f64::min);
    let collided = with.iter().filter(|r| r.collisions > 0).count();
    assert_eq!(collided, 0, "smallest distance {smallest} m");
    // Pinned to the millimetre: a change to the law or the sweep that moves it says so.
    assert!(
        (smallest - 1.038).abs() < 1e-3,
        "smallest distance {smallest} m, pinned 1.038 m"
    );
    let without = crossings("none", 200);
    let collided = without.iter().filter(|r| r.collisions > 0).count();
    assert!(
        collided >= 100,
        "only {collided} of 200 runs collided without avoidance"
    );
}

/// The twin of the claim above: the same 200 starts with the paper's ω̄ = 0.3 do collide, so
/// ω̄ = 3 is what keeps them apart. Measured: 8 of 200 collide, closest 0.929 m.
#[test]
fn the_papers_barrier_gain_lets_the_same_crossing_starts_collide() {
    let rows = crossings_with_gain("improved", 200, 0.3);
    let collided = rows.iter().filter(|r| r.collisions > 0).count();
    let smallest = rows
        .iter()
        .map(|r| r.min_distance_m)
        .fold(f64::INFINITY, f64::min);
    assert!(
        collided > 0 && smallest < 1.0,
        "{collided} of 200 collided, smallest {smallest} m"
    );
}
