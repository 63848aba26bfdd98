//! Vehicle models of the UAV–USV team.
//!
//! * [`usv`]: the underactuated 3-DOF surface vessel of eqs. (4)–(6), its hand point (7) with
//!   velocity and acceleration re-derived (the paper's (8)–(9) have typos), the input matrix
//!   G(ψ) and lumped drift f(β) of (9)–(10), and therefore the unified model (11).
//! * [`quadrotor`]: the full quadrotor (1)–(2) flown by an inner attitude loop, the reduced
//!   translational model (3), and the map from a commanded force vector to thrust and attitude.
//! * [`hull`]: a vessel's footprint (capsule or box, length and beam; CyberShip II by
//!   default) and how far it reaches from the hand point.
//! * [`disturbance`]: the [`Disturbance`] trait with the paper's Section 4 signals, a constant
//!   current/wind and a seeded random gust.
//!
//! Every plant implements [`Plant`] (a pure derivative, advanced by RK4 with the input held)
//! and [`UnifiedModel`], the x-y view of eq. (11) that the formation controller sees.
//!
//! ```
//! use petrel_vehicles::{Plant, UnifiedModel, NoDisturbance, usv::{Usv, UsvParams}};
//! use nalgebra::{Vector2, Vector6};
//! let usv = Usv::new(UsvParams::cybership2()).unwrap();
//! let x0 = Vector6::new(0.0, 0.0, 0.0, 0.1, 0.0, 0.0); // x, y, ψ, u, v, r
//! let x1 = usv.advance(0.0, &x0, &Vector2::new(2.0, 0.0), &NoDisturbance, 0.01, 4);
//! assert!(x1[3] > x0[3]); // surge force speeds the hull up
//! assert!((usv.position(&x1).x - 0.5).abs() < 1e-2); // hand point is L = 0.5 m ahead
//! ```
//!
//! More: `cargo run -p petrel-vehicles --example usv_turn`.

pub mod disturbance;
pub mod error;
pub mod hull;
pub mod quadrotor;
pub mod usv;

pub use disturbance::{Disturbance, NoDisturbance};
pub use error::VehicleError;

use nalgebra::SVector;
use petrel_core::{Mat2, Vec2, integrate::zoh_advance};

/// A continuous-time plant `ẋ = f(t, x, u, d)` with an `N`-dimensional state.
pub trait Plant<const N: usize> {
    /// The actuator input, held constant over a control period.
    type Input: Copy;

    /// The state derivative. Pure: the same arguments give the same result.
    fn derivative<D: Disturbance + ?Sized>(
        &self,
        t: f64,
        x: &SVector<f64, N>,
        u: &Self::Input,
        disturbance: &D,
    ) -> SVector<f64, N>;

    /// Advances the state over one control period `period` (s) in `substeps` RK4 steps with
    /// the input `u` held (zero-order hold). RK4's two middle stages share a time, so a UAV's
    /// disturbance, a function of time alone, is evaluated once for both (the same value:
    /// disturbances are pure).
    fn advance<D: Disturbance + ?Sized>(
        &self,
        t: f64,
        x: &SVector<f64, N>,
        u: &Self::Input,
        disturbance: &D,
        period: f64,
        substeps: usize,
    ) -> SVector<f64, N> {
        let disturbance = disturbance::LastUav::new(disturbance);
        zoh_advance(
            |t, x| self.derivative(t, x, u, &disturbance),
            t,
            x,
            period,
            substeps,
        )
    }
}

/// The x-y view of a plant as the unified model (11):
/// ẋ₁ = x₂, ẋ₂ = F + G u with F = F_x + Δ_x the lumped unknown dynamics.
pub trait UnifiedModel<const N: usize>: Plant<N> {
    /// x₁: the controlled point in the x-y plane (m): the hand point of a USV, the UAV's x-y.
    fn position(&self, x: &SVector<f64, N>) -> Vec2;
    /// x₂ = ẋ₁ (m/s).
    fn velocity(&self, x: &SVector<f64, N>) -> Vec2;
    /// G: maps the agent's two x-y inputs to the acceleration of x₁.
    fn input_matrix(&self, x: &SVector<f64, N>) -> Mat2;
    /// The true lumped term F = F_x + Δ_x of (18) at time `t` (m/s²): what an observer should
    /// estimate. Used for recording and tests; a controller never reads it.
    fn lumped<D: Disturbance + ?Sized>(&self, t: f64, x: &SVector<f64, N>, disturbance: &D)
    -> Vec2;
}
