//! The quadrotor UAV: the full model (1)–(2), the reduced translational model (3), the map from
//! a commanded force vector u_a to thrust and attitude, and an inner attitude loop.
//!
//! Full state layout (`SVector<f64, 12>`): `[p_x, p_y, p_z, ṗ_x, ṗ_y, ṗ_z, φ, θ, ψ, φ̇, θ̇, ψ̇]`
//! (m, m/s, rad, rad/s; z up). Reduced state layout (`Vector6`): `[p, ṗ]`.

use crate::disturbance::{LastUav, SinCos};
use crate::error::VehicleError;
use crate::{Disturbance, Plant, UnifiedModel};
use nalgebra::{SVector, Vector6};
use petrel_core::integrate::rk4_step;
use petrel_core::param::{finite, non_negative, positive};
use petrel_core::{Mat2, Vec2, Vec3, frames::wrap_pi};

/// Physical parameters of a quadrotor, eqs. (1)–(3). `Default` is the paper's Table 1.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
pub struct QuadrotorParams {
    /// Mass m_a (kg). Default 2.
    pub m: f64,
    /// Gravitational acceleration g_a (m/s²). Default 9.8.
    pub g: f64,
    /// Moment of inertia J_ax (kg·m²). Default 1.5.
    pub j_x: f64,
    /// Moment of inertia J_ay (kg·m²). Default 1.5.
    pub j_y: f64,
    /// Moment of inertia J_az (kg·m²). Default 1.5.
    pub j_z: f64,
    /// Rotor inertia J_ar (kg·m²) of the gyroscopic term in (2). Not given; default 0.
    pub j_r: f64,
    /// Residual rotor speed d̄̇_a (rad/s) of the gyroscopic term in (2). Not given; default 0.
    pub rotor_residual_rate: f64,
    /// Translational drag d_ax = d_ay = d_az (N·s/m). Default 0.012.
    pub drag: f64,
    /// Rotational drag d_aφ = d_aθ = d_aψ (N·m·s/rad). Default 0.012.
    pub rot_drag: f64,
}

impl Default for QuadrotorParams {
    fn default() -> Self {
        Self {
            m: 2.0,
            g: 9.8,
            j_x: 1.5,
            j_y: 1.5,
            j_z: 1.5,
            j_r: 0.0,
            rotor_residual_rate: 0.0,
            drag: 0.012,
            rot_drag: 0.012,
        }
    }
}

impl QuadrotorParams {
    /// Checks every field: mass, gravity and inertias positive, drags and rotor inertia
    /// non-negative, all finite.
    ///
    /// # Errors
    /// The first violated rule, naming the field and its value.
    pub fn validate(&self) -> Result<(), VehicleError> {
        positive(&[
            ("m", self.m),
            ("g", self.g),
            ("j_x", self.j_x),
            ("j_y", self.j_y),
            ("j_z", self.j_z),
        ])?;
        non_negative(&[
            ("j_r", self.j_r),
            ("drag", self.drag),
            ("rot_drag", self.rot_drag),
        ])?;
        Ok(finite(&[(
            "rotor_residual_rate",
            self.rotor_residual_rate,
        )])?)
    }
}

/// Thrust and attitude set-point for the inner loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttitudeCommand {
    /// Collective thrust u_p (N), ≥ 0.
    pub thrust: f64,
    /// Desired roll φ_d (rad).
    pub roll: f64,
    /// Desired pitch θ_d (rad).
    pub pitch: f64,
    /// Desired yaw ψ_d (rad).
    pub yaw: f64,
}

/// The thrust direction R(φ, θ, ψ)·e₃ of the ZYX rotation: the factors of u_p/m_a in (1).
///
/// The paper prints the y-component as sin φ cos ψ + cos φ sin θ sin ψ; the ZYX rotation gives
/// cos φ sin θ sin ψ − sin φ cos ψ, which is what is used (see docs/paper-deviations.md).
pub fn thrust_direction(roll: f64, pitch: f64, yaw: f64) -> Vec3 {
    thrust_direction_of(&[SinCos::new(roll), SinCos::new(pitch), SinCos::new(yaw)])
}

/// [`thrust_direction`] from the sines and cosines of roll, pitch and yaw.
fn thrust_direction_of([roll, pitch, yaw]: &[SinCos; 3]) -> Vec3 {
    let (sf, cf) = (roll.sin, roll.cos);
    let (st, ct) = (pitch.sin, pitch.cos);
    let (sp, cp) = (yaw.sin, yaw.cos);
    Vec3::new(cf * st * cp + sf * sp, cf * st * sp - sf * cp, cf * ct)
}

/// Inverts the relation after (3): the thrust and roll/pitch that produce the force vector
/// `u_a` (N, Earth frame) at yaw `yaw`: u_p = ‖u_a‖, φ = asin((u_x sin ψ − u_y cos ψ)/u_p),
/// θ = atan2(u_x cos ψ + u_y sin ψ, u_z). Roll and pitch are clamped to ±`max_tilt` (rad),
/// which also keeps a downward command (u_z ≤ 0) from flipping the vehicle.
pub fn force_to_attitude(u_a: &Vec3, yaw: f64, max_tilt: f64) -> AttitudeCommand {
    let thrust = u_a.norm();
    if thrust <= f64::EPSILON {
        return AttitudeCommand {
            thrust: 0.0,
            roll: 0.0,
            pitch: 0.0,
            yaw,
        };
    }
    let (sp, cp) = yaw.sin_cos();
    let roll = ((u_a.x * sp - u_a.y * cp) / thrust).clamp(-1.0, 1.0).asin();
    let pitch = (u_a.x * cp + u_a.y * sp).atan2(u_a.z);
    AttitudeCommand {
        thrust,
        roll: roll.clamp(-max_tilt, max_tilt),
        pitch: pitch.clamp(-max_tilt, max_tilt),
        yaw,
    }
}

/// Gains of the inner attitude loop.
///
/// Design: feedback linearisation of (2) — the gyroscopic, cross-coupling and drag terms are
/// cancelled — followed by a critically damped PD per axis, so each angle obeys
/// ë = −ω_n² e − 2ζω_n ė. The loop is evaluated at every RK4 stage (a fast autopilot), so it
/// is continuous-time whatever the outer control rate.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
pub struct AttitudeGains {
    /// Natural frequency ω_n of each attitude axis (rad/s). Default 25.
    pub omega_n: f64,
    /// Damping ratio ζ. Default 1 (critical).
    pub zeta: f64,
    /// Largest roll or pitch set-point (rad). Default 0.6 (about 34°).
    pub max_tilt: f64,
}

impl Default for AttitudeGains {
    fn default() -> Self {
        Self {
            omega_n: 25.0,
            zeta: 1.0,
            max_tilt: 0.6,
        }
    }
}

impl AttitudeGains {
    /// Checks that every gain is positive and finite.
    ///
    /// # Errors
    /// The first violated rule, naming the field and its value.
    pub fn validate(&self) -> Result<(), VehicleError> {
        Ok(positive(&[
            ("omega_n", self.omega_n),
            ("zeta", self.zeta),
            ("max_tilt", self.max_tilt),
        ])?)
    }
}

/// The full quadrotor (1)–(2) with the inner attitude loop closed: its input is an
/// [`AttitudeCommand`] (thrust and attitude set-point), held over a control period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quadrotor {
    p: QuadrotorParams,
    gains: AttitudeGains,
    /// `[1/j_x, 1/j_y, 1/j_z]` and 1/m: the RK4 stages multiply by them rather than divide,
    /// a division costing several products.
    inverse_inertia: Vec3,
    inverse_mass: f64,
}

impl Quadrotor {
    /// A flown quadrotor.
    ///
    /// # Errors
    /// Whatever [`QuadrotorParams::validate`] or [`AttitudeGains::validate`] rejects.
    pub fn new(p: QuadrotorParams, gains: AttitudeGains) -> Result<Self, VehicleError> {
        p.validate()?;
        gains.validate()?;
        Ok(Self {
            p,
            gains,
            inverse_inertia: Vec3::new(1.0 / p.j_x, 1.0 / p.j_y, 1.0 / p.j_z),
            inverse_mass: 1.0 / p.m,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &QuadrotorParams {
        &self.p
    }

    /// The inner-loop gains.
    pub fn gains(&self) -> &AttitudeGains {
        &self.gains
    }

    /// The set-point that produces force `u_a` (N) at yaw `yaw` (rad), clamped to the tilt limit.
    pub fn command_for_force(&self, u_a: &Vec3, yaw: f64) -> AttitudeCommand {
        force_to_attitude(u_a, yaw, self.gains.max_tilt)
    }

    /// The gyroscopic/cross-coupling and drag part of (2), per unit inertia (rad/s²).
    fn attitude_drift(&self, x: &SVector<f64, 12>) -> Vec3 {
        let p = &self.p;
        let (dphi, dth, dpsi) = (x[9], x[10], x[11]);
        let omega_r = p.rotor_residual_rate;
        // The torques of (2), then per unit inertia.
        Vec3::new(
            dth * dpsi * (p.j_y - p.j_z) - p.j_r * dth * omega_r - p.rot_drag * dphi,
            dphi * dpsi * (p.j_z - p.j_x) - p.j_r * dphi * omega_r - p.rot_drag * dth,
            dphi * dth * (p.j_x - p.j_y) - p.rot_drag * dpsi,
        )
        .component_mul(&self.inverse_inertia)
    }

    fn torques_given_drift(
        &self,
        x: &SVector<f64, 12>,
        cmd: &AttitudeCommand,
        drift: &Vec3,
    ) -> Vec3 {
        let (kp, kd) = (
            self.gains.omega_n.powi(2),
            2.0 * self.gains.zeta * self.gains.omega_n,
        );
        let yaw_error = x[8] - cmd.yaw;
        // Wrapping is needed only past ±π; skipping it otherwise saves a division.
        let yaw_error = if yaw_error.abs() > std::f64::consts::PI {
            wrap_pi(yaw_error)
        } else {
            yaw_error
        };
        let err = Vec3::new(x[6] - cmd.roll, x[7] - cmd.pitch, yaw_error);
        let rate = Vec3::new(x[9], x[10], x[11]);
        let wanted = -err * kp - rate * kd - drift;
        wanted.component_mul(&Vec3::new(self.p.j_x, self.p.j_y, self.p.j_z))
    }

    /// (1)–(2) for `thrust` (N) along `direction` (R·e₃ at x's attitude).
    fn derivative_given_drift(
        &self,
        t: f64,
        x: &SVector<f64, 12>,
        (thrust, direction): (f64, &Vec3),
        torques: &Vec3,
        drift: &Vec3,
        disturbance: &(impl Disturbance + ?Sized),
    ) -> SVector<f64, 12> {
        let p = &self.p;
        let vel = Vec3::new(x[3], x[4], x[5]);
        let acc = direction * (thrust * self.inverse_mass)
            - vel * (p.drag * self.inverse_mass)
            - Vec3::z() * p.g
            + disturbance.uav(t);
        let ang = drift + torques.component_mul(&self.inverse_inertia);
        let mut dx = SVector::<f64, 12>::zeros();
        dx.fixed_rows_mut::<3>(0).copy_from(&vel);
        dx.fixed_rows_mut::<3>(3).copy_from(&acc);
        dx.fixed_rows_mut::<3>(6).copy_from(&x.fixed_rows::<3>(9));
        dx.fixed_rows_mut::<3>(9).copy_from(&ang);
        dx
    }
}

impl Plant<12> for Quadrotor {
    type Input = AttitudeCommand;

    /// Eqs. (1)–(2) with the inner attitude loop evaluated at this stage.
    fn derivative<D: Disturbance + ?Sized>(
        &self,
        t: f64,
        x: &SVector<f64, 12>,
        cmd: &AttitudeCommand,
        disturbance: &D,
    ) -> SVector<f64, 12> {
        let angles = [SinCos::new(x[6]), SinCos::new(x[7]), SinCos::new(x[8])];
        self.derivative_at(&angles, t, x, cmd, disturbance)
    }

    /// RK4 as [`Plant::advance`] says, each stage's roll, pitch and yaw the step's turned by
    /// the stage's increments ([`SinCos::turned`]): three `sin_cos` a step, not twelve.
    fn advance<D: Disturbance + ?Sized>(
        &self,
        t: f64,
        x: &SVector<f64, 12>,
        cmd: &AttitudeCommand,
        disturbance: &D,
        period: f64,
        substeps: usize,
    ) -> SVector<f64, 12> {
        let disturbance = LastUav::new(disturbance);
        let n = substeps.max(1);
        let dt = period / n as f64;
        let mut state = *x;
        for k in 0..n {
            let from = [state[6], state[7], state[8]];
            let base = from.map(SinCos::new);
            let stage = |t, x: &SVector<f64, 12>| {
                let angles = [0, 1, 2].map(|a| base[a].turned(x[6 + a] - from[a]));
                self.derivative_at(&angles, t, x, cmd, &disturbance)
            };
            state = rk4_step(stage, t + k as f64 * dt, &state, dt);
        }
        state
    }
}

impl Quadrotor {
    /// [`Plant::derivative`] with x's roll, pitch and yaw as `angles`.
    #[inline]
    fn derivative_at(
        &self,
        angles: &[SinCos; 3],
        t: f64,
        x: &SVector<f64, 12>,
        cmd: &AttitudeCommand,
        disturbance: &(impl Disturbance + ?Sized),
    ) -> SVector<f64, 12> {
        let drift = self.attitude_drift(x);
        let torques = self.torques_given_drift(x, cmd, &drift);
        let direction = thrust_direction_of(angles);
        self.derivative_given_drift(
            t,
            x,
            (cmd.thrust, &direction),
            &torques,
            &drift,
            disturbance,
        )
    }
}

impl UnifiedModel<12> for Quadrotor {
    fn position(&self, x: &SVector<f64, 12>) -> Vec2 {
        Vec2::new(x[0], x[1])
    }

    fn velocity(&self, x: &SVector<f64, 12>) -> Vec2 {
        Vec2::new(x[3], x[4])
    }

    fn input_matrix(&self, _x: &SVector<f64, 12>) -> Mat2 {
        Mat2::identity() / self.p.m
    }

    fn lumped<D: Disturbance + ?Sized>(
        &self,
        t: f64,
        x: &SVector<f64, 12>,
        disturbance: &D,
    ) -> Vec2 {
        horizontal_lumped(&self.p, &Vec2::new(x[3], x[4]), &disturbance.uav(t))
    }
}

/// The reduced translational model (3): p̈ = u_a/m_a + f_a + Δ_a with
/// f_a = [−d ṗ_x/m, −d ṗ_y/m, −d ṗ_z/m − g]. Input: the force vector u_a (N).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReducedQuadrotor {
    p: QuadrotorParams,
}

impl ReducedQuadrotor {
    /// A reduced quadrotor model.
    ///
    /// # Errors
    /// Whatever [`QuadrotorParams::validate`] rejects.
    pub fn new(p: QuadrotorParams) -> Result<Self, VehicleError> {
        p.validate()?;
        Ok(Self { p })
    }

    /// The parameters.
    pub fn params(&self) -> &QuadrotorParams {
        &self.p
    }
}

impl Plant<6> for ReducedQuadrotor {
    type Input = Vec3;

    fn derivative<D: Disturbance + ?Sized>(
        &self,
        t: f64,
        x: &Vector6<f64>,
        u_a: &Vec3,
        disturbance: &D,
    ) -> Vector6<f64> {
        let p = &self.p;
        let vel = Vec3::new(x[3], x[4], x[5]);
        let acc = u_a / p.m - vel * (p.drag / p.m) - Vec3::z() * p.g + disturbance.uav(t);
        Vector6::new(vel.x, vel.y, vel.z, acc.x, acc.y, acc.z)
    }
}

impl UnifiedModel<6> for ReducedQuadrotor {
    fn position(&self, x: &Vector6<f64>) -> Vec2 {
        Vec2::new(x[0], x[1])
    }

    fn velocity(&self, x: &Vector6<f64>) -> Vec2 {
        Vec2::new(x[3], x[4])
    }

    fn input_matrix(&self, _x: &Vector6<f64>) -> Mat2 {
        Mat2::identity() / self.p.m
    }

    fn lumped<D: Disturbance + ?Sized>(&self, t: f64, x: &Vector6<f64>, disturbance: &D) -> Vec2 {
        horizontal_lumped(&self.p, &Vec2::new(x[3], x[4]), &disturbance.uav(t))
    }
}

/// F_axy + Δ_axy of (11): horizontal drag plus disturbance (m/s²).
fn horizontal_lumped(p: &QuadrotorParams, vel_xy: &Vec2, delta: &Vec3) -> Vec2 {
    -vel_xy * (p.drag / p.m) + delta.xy()
}
