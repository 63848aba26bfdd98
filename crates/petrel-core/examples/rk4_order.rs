//! The RK4 step every plant uses, on a damped oscillator with a known solution: halving the
//! step divides the error by about 2⁴ = 16, the fourth order of the method. Then two hull
//! footprints and their signed clearance.
//!
//! `cargo run -p petrel-core --example rk4_order`

use nalgebra::Vector2;
use petrel_core::Vec2;
use petrel_core::footprint::Footprint;
use petrel_core::integrate::zoh_advance;

fn main() {
    // x¨ + 2ζω x˙ + ω² x = 0 from x = 1, v = 0; exact: e^{−ζωt}(cos ω_d t + ζω/ω_d sin ω_d t).
    let (omega, zeta, horizon): (f64, f64, f64) = (2.0, 0.1, 5.0);
    let omega_d = omega * (1.0 - zeta * zeta).sqrt();
    let exact = (-zeta * omega * horizon).exp()
        * ((omega_d * horizon).cos() + zeta * omega / omega_d * (omega_d * horizon).sin());
    let f = |_: f64, s: &Vector2<f64>| {
        Vector2::new(s.y, -2.0 * zeta * omega * s.y - omega * omega * s.x)
    };
    let (mut previous, mut ratio): (Option<f64>, f64) = (None, f64::NAN);
    println!("  steps    error at t = {horizon} s   ratio");
    for steps in [25, 50, 100, 200, 400] {
        let x = zoh_advance(f, 0.0, &Vector2::new(1.0, 0.0), horizon, steps);
        let error = (x.x - exact).abs();
        if let Some(p) = previous {
            ratio = p / error;
        }
        println!("{steps:7} {error:18.3e}   {ratio:.2}");
        previous = Some(error);
    }

    assert!(
        (ratio - 16.0).abs() < 1.0,
        "fourth order: the ratio tends to 16"
    );

    // Two 1 m × 0.3 m hulls side by side, 0.5 m apart centre to centre.
    let a = Footprint::capsule(Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0), 1.0, 0.3);
    let b = Footprint::capsule(Vec2::new(0.0, 0.5), Vec2::new(1.0, 0.0), 1.0, 0.3);
    println!(
        "clearance between two parallel capsules: {:.3} m",
        a.clearance(&b)
    );
    assert!((a.clearance(&b) - 0.2).abs() < 1e-12);
}
