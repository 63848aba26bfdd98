//! Shared foundations of Petrel.
//!
//! * [`Vec2`], [`Vec3`], [`Mat2`]: the fixed-size `nalgebra` types every law uses.
//! * [`frames`]: the one place where nautical bearings (clockwise from the bow, degrees at the
//!   file boundary) meet mathematical angles (counter-clockwise from +x, radians inside).
//! * [`footprint`]: hull footprints (capsules, boxes) and the signed clearance between two.
//! * [`obstacle`]: static obstacles (circles, convex polygons): the nearest boundary point and
//!   the clearance to a footprint.
//! * [`integrate`]: a fixed-step classical Runge–Kutta (RK4) step over fixed-size state vectors.
//! * [`rng`]: a tiny deterministic generator (SplitMix64) so seeded models do not pull in a
//!   random-number crate.
//!
//! ```
//! use nalgebra::Vector2;
//! use petrel_core::integrate::zoh_advance;
//! // ẋ = v, v̇ = −x from (1, 0): after π/2 s the state is (0, −1).
//! let x = zoh_advance(|_, s| Vector2::new(s.y, -s.x), 0.0, &Vector2::new(1.0, 0.0),
//!                     std::f64::consts::FRAC_PI_2, 100);
//! assert!((x - Vector2::new(0.0, -1.0)).norm() < 1e-8);
//! ```
//!
//! More: `cargo run -p petrel-core --example rk4_order`.
//!
//! # Units and frames
//! SI units throughout: m, s, kg, N, N·m, rad. The Earth-fixed frame is x-y in the horizontal
//! plane with z up (the UAV's altitude). Headings ψ are measured counter-clockwise from +x.

pub mod footprint;
pub mod frames;
pub mod integrate;
pub mod obstacle;
pub mod param;
pub mod rng;

/// A 2-vector of `f64` (positions and velocities in the x-y plane).
pub type Vec2 = nalgebra::Vector2<f64>;
/// A 3-vector of `f64`.
pub type Vec3 = nalgebra::Vector3<f64>;
/// A 2×2 matrix of `f64` (the input matrix G of the unified model (11)).
pub type Mat2 = nalgebra::Matrix2<f64>;
