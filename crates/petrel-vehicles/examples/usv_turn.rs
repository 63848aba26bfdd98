//! The 3-DOF USV (4)–(6) under a constant surge force and yaw moment: it speeds up and turns
//! in a circle. Prints its pose, its hand point (7) a distance L ahead of the centre, and the
//! unified model's input matrix G (11) that maps (τ_u, τ_r) to the hand point's acceleration;
//! checks that G·τ plus the drift term equals the hand point's acceleration by finite
//! differences.
//!
//! `cargo run -p petrel-vehicles --example usv_turn`

use nalgebra::{Vector2, Vector6};
use petrel_vehicles::usv::{Usv, UsvParams};
use petrel_vehicles::{NoDisturbance, Plant, UnifiedModel};

fn main() {
    let usv = Usv::new(UsvParams::cybership2()).expect("CyberShip II parameters are valid");
    let tau = Vector2::new(2.0, 0.15); // τ_u (N), τ_r (N·m)
    let dt = 0.01;
    let mut x = Vector6::zeros(); // x, y, ψ, u, v, r
    println!("   t (s)   x (m)   y (m)  ψ (deg)  u (m/s)  hand point (m)");
    for k in 0..=2000u32 {
        if k % 250 == 0 {
            let p = usv.position(&x);
            println!(
                "{:8.1} {:7.3} {:7.3} {:8.1} {:8.3}  ({:.3}, {:.3})",
                f64::from(k) * dt,
                x[0],
                x[1],
                x[2].to_degrees(),
                x[3],
                p.x,
                p.y
            );
        }
        x = usv.advance(f64::from(k) * dt, &x, &tau, &NoDisturbance, dt, 4);
    }
    let g = usv.input_matrix(&x);
    println!("G at the end (11):\n{g:.4}");

    // The hand point's acceleration three ways: G·τ + drift against a central difference of
    // its velocity over a short step either side.
    let h = 1e-4;
    let ahead = usv.advance(0.0, &x, &tau, &NoDisturbance, h, 1);
    let behind = usv.advance(0.0, &x, &tau, &NoDisturbance, -h, 1);
    let measured = (usv.velocity(&ahead) - usv.velocity(&behind)) / (2.0 * h);
    let model = g * tau + usv.drift(&x);
    println!(
        "hand-point acceleration: model ({:.5}, {:.5}), finite differences ({:.5}, {:.5}) m/s²",
        model.x, model.y, measured.x, measured.y
    );
    assert!((model - measured).norm() < 1e-5);
}
