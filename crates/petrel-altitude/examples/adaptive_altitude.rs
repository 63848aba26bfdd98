//! The adaptive altitude law (28)–(33) alone, on a UAV whose mass, drag and gusts it does
//! not know: m·z¨ = u − m·g − c·ż + Δ(t), with m = 2.4 kg where the law's initial estimate
//! Ĥ_az(0) = 1/m assumes 2 kg. It climbs from 0 to 10 m along a quintic step. A PD law with
//! gravity compensation for the nominal 2 kg is the baseline.
//!
//! `cargo run -p petrel-altitude --example adaptive_altitude`

use petrel_altitude::{
    AdaptiveAltitudeParams, AdaptiveFuzzyAltitude, AltitudeController, AltitudeState, PdAltitude,
    PdParams, Reference,
};

/// The true vertical dynamics, integrated finely over one control period.
fn advance(s: &mut AltitudeState, u: f64, t: f64, dt: f64) {
    let (mass, drag, g) = (2.4, 0.3, 9.8);
    let n = 20;
    let h = dt / f64::from(n);
    for k in 0..n {
        let gust = 0.6 * (0.7 * (t + f64::from(k) * h)).sin(); // N
        let a = (u - mass * g - drag * s.vz + gust) / mass;
        s.z += s.vz * h + 0.5 * a * h * h;
        s.vz += a * h;
    }
}

/// The largest |z − c_p| over the last 10 s of a 30 s climb, and the error at the end.
fn fly(law: &mut dyn AltitudeController, name: &str) -> f64 {
    let reference = Reference::SmoothStep {
        from: 0.0,
        to: 10.0,
        start: 1.0,
        duration: 8.0,
    };
    let dt = 0.01;
    let mut s = AltitudeState { z: 0.0, vz: 0.0 };
    let mut worst: f64 = 0.0;
    println!("{name}:");
    for k in 0..3000u32 {
        let t = f64::from(k) * dt;
        let r = reference.at(t);
        let u = law.control(&s, &r, dt);
        if k % 500 == 0 {
            println!(
                "  t = {t:5.1} s  c_p = {:6.3} m  z = {:6.3} m  u = {u:6.2} N",
                r.c_p, s.z
            );
        }
        if t >= 20.0 {
            worst = worst.max((s.z - r.c_p).abs());
        }
        advance(&mut s, u, t, dt);
    }
    println!("  largest altitude error over the last 10 s: {worst:.4} m");
    worst
}

fn main() {
    let mut adaptive =
        AdaptiveFuzzyAltitude::new(AdaptiveAltitudeParams::default()).expect("default gains");
    let adaptive_error = fly(&mut adaptive, "adaptive law (28)-(33)");
    let (kappa11, kappa12, h) = adaptive.estimates();
    println!(
        "  estimates: kappa11 = {kappa11:.3}, kappa12 = {kappa12:.3}, H_az = {h:.4} 1/kg \
         (projected into [0.3, 1.0]; the true 1/m is {:.4})",
        1.0 / 2.4
    );
    let mut pd = PdAltitude::new(PdParams::default()).expect("default gains");
    let pd_error = fly(&mut pd, "PD with gravity compensation for 2 kg");
    assert!(
        adaptive_error < pd_error,
        "the adaptive law tracks more closely"
    );
}
