//! The extended state observer (19) alone: a double integrator pushed by an unknown
//! sinusoidal acceleration F(t) = A·sin(ωt), sampled at 100 Hz. The ESO sees only the
//! position and estimates F; its error is compared with the bound of (38)–(39).
//!
//! `cargo run -p petrel-observer --example eso_signal`

use nalgebra::Matrix3;
use petrel_core::Vec2;
use petrel_observer::{DisturbanceObserver, Eso, EsoBound, EsoParams};

fn main() {
    let (dt, omega_o) = (0.01, 40.0);
    let (amplitude, omega) = (0.8, 1.5); // m/s², rad/s
    let params = EsoParams::bandwidth(omega_o);
    let mut eso = Eso::<2>::new(params, dt).expect("valid gains at this rate");
    eso.reset(&Vec2::zeros(), &Vec2::zeros());

    // The true plant, integrated finely between samples (x¨ = F(t), no input).
    let (mut x, mut v) = (Vec2::zeros(), Vec2::zeros());
    let substeps = 100;
    let mut worst_after_1s: f64 = 0.0;
    println!("   t (s)      F (m/s²)    F̂ (m/s²)   |F − F̂|");
    for k in 0..1000u32 {
        let t = f64::from(k) * dt;
        eso.update(&x, &Vec2::zeros());
        let truth = amplitude * (omega * t).sin();
        let error = (truth - eso.lumped().x).abs();
        if t >= 1.0 {
            worst_after_1s = worst_after_1s.max(error);
        }
        if k % 100 == 0 {
            println!("{t:8.2} {truth:13.4} {:11.4} {error:10.5}", eso.lumped().x);
        }
        let h = dt / f64::from(substeps);
        for s in 0..substeps {
            let a = amplitude * (omega * (t + (f64::from(s) + 0.5) * h)).sin();
            x.x += v.x * h + 0.5 * a * h * h;
            v.x += a * h;
        }
    }

    let bound = EsoBound::new(&params, &Matrix3::identity()).expect("Ā is Hurwitz");
    let f_dot_max = amplitude * omega;
    println!("\nlargest |F − F̂| after 1 s: {worst_after_1s:.5} m/s²");
    println!(
        "bound (38) with Q = I: the paper's radius {:.5}, its ultimate level set {:.5}, \
         sampled at dt = {dt} s {:.5} m/s²",
        bound.radius_38(f_dot_max),
        bound.ultimate(f_dot_max),
        bound.sampled(f_dot_max, 0.0, dt)
    );
    assert!(worst_after_1s <= bound.sampled(f_dot_max, 0.0, dt));
}
