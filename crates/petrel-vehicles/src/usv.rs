//! The underactuated 3-DOF surface vessel, eqs. (4)–(10).
//!
//! State layout (`Vector6`): `[x, y, ψ, u, v, r]` — hull-centre position (m, Earth frame),
//! heading (rad, CCW from +x), surge and sway speed (m/s, body frame), yaw rate (rad/s).
//! Input (`Vector2`): `[τ_u, τ_r]` — surge force (N) and yaw moment (N·m). The hull has no
//! sway actuator; the hand point (7) at distance L ahead of the centre makes the x-y position
//! fully actuated, with the invertible input matrix G(ψ) of (10).

use crate::disturbance::SinCos;
use crate::error::VehicleError;
use crate::{Disturbance, Plant, UnifiedModel};
use nalgebra::{Vector2, Vector3, Vector6};
use petrel_core::integrate::rk4_step_from;
use petrel_core::param::{finite, non_negative, positive};
use petrel_core::{Mat2, Vec2};

/// Index of x (m) in the USV state.
pub const X: usize = 0;
/// Index of y (m) in the USV state.
pub const Y: usize = 1;
/// Index of the heading ψ (rad) in the USV state.
pub const PSI: usize = 2;
/// Index of the surge speed u (m/s) in the USV state.
pub const U: usize = 3;
/// Index of the sway speed v (m/s) in the USV state.
pub const V: usize = 4;
/// Index of the yaw rate r (rad/s) in the USV state.
pub const R: usize = 5;

/// The smallest accepted hand-point distance |L| (m): below it G(ψ) is numerically singular.
pub const MIN_HAND_POINT: f64 = 1e-3;

/// Physical parameters of a USV, eqs. (5)–(7). `Default` is [`UsvParams::cybership2`].
///
/// Damping coefficients are positive dissipative magnitudes: Table 2 prints some negative (the
/// hydrodynamic-derivative sign convention), which used literally in (6) destabilises the hull.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
pub struct UsvParams {
    /// Surge inertia m_u (kg). Default 25.8.
    pub m_u: f64,
    /// Sway inertia m_v (kg). Default 33.8.
    pub m_v: f64,
    /// Yaw inertia m_r (kg·m²). Default 2.76.
    pub m_r: f64,
    /// Linear surge damping d_u (kg/s). Default 0.725.
    pub d_u: f64,
    /// Linear sway damping d_v (kg/s). Default 0.89.
    pub d_v: f64,
    /// Linear yaw damping d_r (kg·m²/s). Default 1.9.
    pub d_r: f64,
    /// Quadratic surge damping d_u1 (kg/m), multiplying |u|u. Default 1.33.
    pub d_u1: f64,
    /// Quadratic sway damping d_v1 (kg/m), multiplying |v|v. Default 36.47.
    pub d_v1: f64,
    /// Quadratic yaw damping d_r1 (kg·m²), multiplying |r|r. Default 0.75.
    pub d_r1: f64,
    /// Hand-point distance L ahead of the hull centre (m), eq. (7). Not given in the paper;
    /// default 0.5.
    pub l: f64,
}

impl UsvParams {
    /// CyberShip II as in the paper's Table 2 (damping as magnitudes), L = 0.5 m.
    pub const fn cybership2() -> Self {
        Self {
            m_u: 25.8,
            m_v: 33.8,
            m_r: 2.76,
            d_u: 0.725,
            d_v: 0.89,
            d_r: 1.9,
            d_u1: 1.33,
            d_v1: 36.47,
            d_r1: 0.75,
            l: 0.5,
        }
    }

    /// Checks every field: inertias positive, damping non-negative, |L| ≥ [`MIN_HAND_POINT`],
    /// all finite.
    ///
    /// # Errors
    /// The first violated rule, naming the field and its value.
    pub fn validate(&self) -> Result<(), VehicleError> {
        positive(&[("m_u", self.m_u), ("m_v", self.m_v), ("m_r", self.m_r)])?;
        non_negative(&[
            ("d_u", self.d_u),
            ("d_v", self.d_v),
            ("d_r", self.d_r),
            ("d_u1", self.d_u1),
            ("d_v1", self.d_v1),
            ("d_r1", self.d_r1),
        ])?;
        finite(&[("l", self.l)])?;
        if self.l.abs() < MIN_HAND_POINT {
            return Err(VehicleError::HandPointTooSmall {
                value: self.l,
                min: MIN_HAND_POINT,
            });
        }
        Ok(())
    }
}

impl Default for UsvParams {
    fn default() -> Self {
        Self::cybership2()
    }
}

/// A USV with validated parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Usv {
    p: UsvParams,
    /// `[1/m_u, 1/m_v, 1/m_r]`: the RK4 stages multiply by them rather than divide, a
    /// division costing several products.
    inverse_inertia: Vector3<f64>,
}

impl Usv {
    /// A USV with parameters `p`.
    ///
    /// # Errors
    /// Whatever [`UsvParams::validate`] rejects.
    pub fn new(p: UsvParams) -> Result<Self, VehicleError> {
        p.validate()?;
        Ok(Self {
            p,
            inverse_inertia: Vector3::new(1.0 / p.m_u, 1.0 / p.m_v, 1.0 / p.m_r),
        })
    }

    /// The parameters.
    pub fn params(&self) -> &UsvParams {
        &self.p
    }

    /// The Coriolis and damping accelerations `[f_u, f_v, f_r]` of eq. (6).
    pub fn coriolis_damping(&self, u: f64, v: f64, r: f64) -> Vector3<f64> {
        let p = &self.p;
        self.coriolis_damping_forces(u, v, r)
            .component_div(&Vector3::new(p.m_u, p.m_v, p.m_r))
    }

    /// The Coriolis and damping forces and moment of eq. (6) (N, N, N·m): its accelerations
    /// times the inertias.
    fn coriolis_damping_forces(&self, u: f64, v: f64, r: f64) -> Vector3<f64> {
        let p = &self.p;
        Vector3::new(
            p.m_v * v * r - p.d_u * u - p.d_u1 * u.abs() * u,
            -p.m_u * u * r - p.d_v * v - p.d_v1 * v.abs() * v,
            (p.m_u - p.m_v) * u * v - p.d_r * r - p.d_r1 * r.abs() * r,
        )
    }

    /// The hand point (7): `[x + L cos ψ, y + L sin ψ]` (m).
    pub fn hand_point(&self, x: &Vector6<f64>) -> Vec2 {
        self.hand_point_at(SinCos::new(x[PSI]), x)
    }

    /// [`Self::hand_point`] with the sine and cosine of the state's heading given.
    pub fn hand_point_at(&self, heading: SinCos, x: &Vector6<f64>) -> Vec2 {
        Vec2::new(x[X] + self.p.l * heading.cos, x[Y] + self.p.l * heading.sin)
    }

    /// The hand point (7), its velocity and the input matrix G (10), from one sine and cosine
    /// of ψ: what a measurement of the unified model (11) needs.
    pub fn hand_point_state(&self, x: &Vector6<f64>) -> (Vec2, Vec2, Mat2) {
        self.hand_point_state_at(SinCos::new(x[PSI]), x)
    }

    /// [`Self::hand_point_state`] with the sine and cosine of the state's heading given.
    pub fn hand_point_state_at(&self, heading: SinCos, x: &Vector6<f64>) -> (Vec2, Vec2, Mat2) {
        (
            self.hand_point_at(heading, x),
            self.hand_point_velocity_at(heading, x),
            self.input_matrix_from(heading),
        )
    }

    /// The hull state whose hand point (7) is `p` for the given heading and body velocities.
    pub fn state_from_hand_point(
        &self,
        p: &Vec2,
        psi: f64,
        u: f64,
        v: f64,
        r: f64,
    ) -> Vector6<f64> {
        let (s, c) = psi.sin_cos();
        Vector6::new(p.x - self.p.l * c, p.y - self.p.l * s, psi, u, v, r)
    }

    /// The hand point's velocity, the time derivative of (7) (m/s).
    pub fn hand_point_velocity(&self, x: &Vector6<f64>) -> Vec2 {
        self.hand_point_velocity_at(SinCos::new(x[PSI]), x)
    }

    /// [`Self::hand_point_velocity`] with the sine and cosine of the state's heading given.
    pub fn hand_point_velocity_at(&self, heading: SinCos, x: &Vector6<f64>) -> Vec2 {
        let (s, c) = (heading.sin, heading.cos);
        let (u, v, r, l) = (x[U], x[V], x[R], self.p.l);
        Vec2::new(u * c - (v + l * r) * s, u * s + (v + l * r) * c)
    }

    /// The hand point's acceleration given the state and the body accelerations
    /// `[u̇, v̇, ṙ]`, the second derivative of (7) re-derived (the paper's (8) has a sign typo in
    /// its ÿ line and writes μ_si for u):
    ///
    /// p̈_x = u̇ cos ψ − (v̇ + L ṙ) sin ψ − u r sin ψ − (v r + L r²) cos ψ
    /// p̈_y = u̇ sin ψ + (v̇ + L ṙ) cos ψ + u r cos ψ − (v r + L r²) sin ψ
    pub fn hand_point_acceleration(&self, x: &Vector6<f64>, body_accel: &Vector3<f64>) -> Vec2 {
        self.hand_point_acceleration_at(SinCos::new(x[PSI]), x, body_accel)
    }

    /// [`Self::hand_point_acceleration`] with the heading's sine and cosine given.
    fn hand_point_acceleration_at(
        &self,
        heading: SinCos,
        x: &Vector6<f64>,
        body_accel: &Vector3<f64>,
    ) -> Vec2 {
        let (s, c) = (heading.sin, heading.cos);
        let (u, v, r, l) = (x[U], x[V], x[R], self.p.l);
        let (du, dv, dr) = (body_accel[0], body_accel[1], body_accel[2]);
        let lateral = dv + l * dr;
        let centripetal = v * r + l * r * r;
        Vec2::new(
            du * c - lateral * s - u * r * s - centripetal * c,
            du * s + lateral * c + u * r * c - centripetal * s,
        )
    }

    /// The input matrix of (10): G(ψ) = Ω(ψ)·diag(1/m_u, L/m_r)
    /// = [[cos ψ/m_u, −L sin ψ/m_r], [sin ψ/m_u, L cos ψ/m_r]], det G = L/(m_u m_r).
    pub fn input_matrix_at(&self, psi: f64) -> Mat2 {
        self.input_matrix_from(SinCos::new(psi))
    }

    /// [`Self::input_matrix_at`] from the heading's sine and cosine.
    pub fn input_matrix_from(&self, heading: SinCos) -> Mat2 {
        let (s, c) = (heading.sin, heading.cos);
        let (mu, lr) = (1.0 / self.p.m_u, self.p.l / self.p.m_r);
        Mat2::new(c * mu, -s * lr, s * mu, c * lr)
    }

    /// The drift f(β) of (9): the hand-point acceleration with zero input and no disturbance.
    pub fn drift(&self, x: &Vector6<f64>) -> Vec2 {
        let f = self.coriolis_damping(x[U], x[V], x[R]);
        self.hand_point_acceleration(x, &f)
    }

    /// The hand-point acceleration caused by body-frame disturbance forces
    /// `w = [w_u (N), w_v (N), w_r (N·m)]`: w_xy of (9) with w_v divided by m_v (the paper's m_u
    /// there is a typo).
    pub fn disturbance_xy(&self, psi: f64, w: &Vector3<f64>) -> Vec2 {
        self.disturbance_xy_at(SinCos::new(psi), w)
    }

    /// [`Self::disturbance_xy`] with the heading's sine and cosine given.
    fn disturbance_xy_at(&self, heading: SinCos, w: &Vector3<f64>) -> Vec2 {
        let (s, c) = (heading.sin, heading.cos);
        let p = &self.p;
        let along = w[0] / p.m_u;
        let across = w[1] / p.m_v + p.l * w[2] / p.m_r;
        Vec2::new(along * c - across * s, along * s + across * c)
    }

    /// The true lumped term F of (18) ([`UnifiedModel::lumped`]) with the sine and cosine of
    /// the state's heading given.
    pub fn lumped_at<D: Disturbance + ?Sized>(
        &self,
        heading: SinCos,
        t: f64,
        x: &Vector6<f64>,
        disturbance: &D,
    ) -> Vec2 {
        let w = disturbance.usv(t, heading, &self.p);
        let f = self.coriolis_damping(x[U], x[V], x[R]);
        self.hand_point_acceleration_at(heading, x, &f) + self.disturbance_xy_at(heading, &w)
    }

    /// [`Plant::derivative`], eqs. (4)–(6), with the sine and cosine of the state's heading
    /// given.
    // Inlined: left to the compiler, it is called from `advance_from`, and a step is slower
    // by about a third (`docs/performance.md`).
    #[allow(clippy::inline_always)]
    #[inline(always)]
    pub fn derivative_at<D: Disturbance + ?Sized>(
        &self,
        heading: SinCos,
        t: f64,
        x: &Vector6<f64>,
        tau: &Vector2<f64>,
        disturbance: &D,
    ) -> Vector6<f64> {
        let (s, c) = (heading.sin, heading.cos);
        let (u, v, r) = (x[U], x[V], x[R]);
        let f = self.coriolis_damping_forces(u, v, r);
        let w = disturbance.usv(t, heading, &self.p);
        let m = &self.inverse_inertia;
        Vector6::new(
            u * c - v * s,
            u * s + v * c,
            r,
            (f[0] + tau[0] + w[0]) * m[0],
            (f[1] + w[1]) * m[1],
            (f[2] + tau[1] + w[2]) * m[2],
        )
    }

    /// [`Plant::advance`] from the sine and cosine of `x`'s heading, returning the new state
    /// with those of its own heading. Each RK4 step's first stage starts where the last one
    /// ended, so a runner that keeps the pair (for the measurement (7)–(10), G·u and the
    /// footprint) computes it once a step, not in every use. Bit-identical to `advance`,
    /// and within rounding of RK4 on [`Plant::derivative`] (tested): the stages' headings
    /// are turned ([`SinCos::turned`]) rather than taken anew.
    #[allow(clippy::too_many_arguments)]
    pub fn advance_from<D: Disturbance + ?Sized>(
        &self,
        heading: SinCos,
        t: f64,
        x: &Vector6<f64>,
        tau: &Vector2<f64>,
        disturbance: &D,
        period: f64,
        substeps: usize,
    ) -> (Vector6<f64>, SinCos) {
        let n = substeps.max(1);
        let dt = period / n as f64;
        let (mut state, mut heading) = (*x, heading);
        for k in 0..n {
            let t = t + k as f64 * dt;
            let k1 = self.derivative_at(heading, t, &state, tau, disturbance);
            // A stage's heading is this step's turned by the stage's increment: three
            // `sin_cos` a step fewer. The step's end takes its own, so that the pair the
            // runner keeps is exact and no error builds up over the steps.
            let from = state[PSI];
            // Inlined, the stages' states and results stay in registers; called, each went
            // through memory and was loaded back at another width (a stall per stage).
            state = rk4_step_from(
                #[inline(always)]
                |t, x| self.derivative_at(heading.turned(x[PSI] - from), t, x, tau, disturbance),
                t,
                &state,
                k1,
                dt,
            );
            heading = SinCos::new(state[PSI]);
        }
        (state, heading)
    }

    /// Kinetic energy ½(m_u u² + m_v v² + m_r r²) (J); unforced, it never grows.
    pub fn kinetic_energy(&self, x: &Vector6<f64>) -> f64 {
        0.5 * (self.p.m_u * x[U] * x[U] + self.p.m_v * x[V] * x[V] + self.p.m_r * x[R] * x[R])
    }
}

impl Plant<6> for Usv {
    type Input = Vector2<f64>;

    /// Eqs. (4)–(6) with body-frame disturbances from `disturbance`.
    fn derivative<D: Disturbance + ?Sized>(
        &self,
        t: f64,
        x: &Vector6<f64>,
        tau: &Vector2<f64>,
        disturbance: &D,
    ) -> Vector6<f64> {
        self.derivative_at(SinCos::new(x[PSI]), t, x, tau, disturbance)
    }

    /// [`Self::advance_from`] the state's own heading.
    fn advance<D: Disturbance + ?Sized>(
        &self,
        t: f64,
        x: &Vector6<f64>,
        tau: &Vector2<f64>,
        disturbance: &D,
        period: f64,
        substeps: usize,
    ) -> Vector6<f64> {
        let heading = SinCos::new(x[PSI]);
        let (state, _) = self.advance_from(heading, t, x, tau, disturbance, period, substeps);
        state
    }
}

impl UnifiedModel<6> for Usv {
    fn position(&self, x: &Vector6<f64>) -> Vec2 {
        self.hand_point(x)
    }

    fn velocity(&self, x: &Vector6<f64>) -> Vec2 {
        self.hand_point_velocity(x)
    }

    fn input_matrix(&self, x: &Vector6<f64>) -> Mat2 {
        self.input_matrix_at(x[PSI])
    }

    fn lumped<D: Disturbance + ?Sized>(&self, t: f64, x: &Vector6<f64>, disturbance: &D) -> Vec2 {
        // One sine and cosine of ψ for the drift (9) and the disturbance.
        self.lumped_at(SinCos::new(x[PSI]), t, x, disturbance)
    }
}
