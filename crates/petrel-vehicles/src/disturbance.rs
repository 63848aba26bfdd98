//! Disturbance models.
//!
//! A [`Disturbance`] gives, at time t, the body-frame forces on a USV (w_u, w_v, w_r of (5))
//! and the translational disturbance acceleration on a UAV (Δ_a of (1)/(3)). Models are pure
//! functions of time (and heading), so RK4 can evaluate them at every stage and runs are
//! reproducible. Two models add with a tuple: `(PaperDisturbance::default(), gust)`.

use crate::usv::UsvParams;
use petrel_core::{Vec2, Vec3, rng::SplitMix64};
use std::cell::Cell;

/// An angle as its sine and cosine: a USV's heading ψ (and the full quadrotor's roll, pitch
/// and yaw each). The plant's derivative computes them once and hands them to the
/// disturbance, which turns Earth-frame forces into the hull frame. Two numbers, so that a
/// call passes them in registers, with no angle beside them for the callee to reload.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SinCos {
    /// sin ψ.
    pub sin: f64,
    /// cos ψ.
    pub cos: f64,
}

impl SinCos {
    /// The heading `psi` (rad, counter-clockwise from +x).
    #[inline]
    pub fn new(psi: f64) -> Self {
        let (sin, cos) = psi.sin_cos();
        Self { sin, cos }
    }

    /// The heading turned on by `delta` (rad), by the angle-sum formulas: within 4·10⁻¹⁶ of
    /// `SinCos::new(ψ + δ)` (tested; at most 2.2·10⁻¹⁶, an ulp of 1). The sine and cosine
    /// of a small δ (|δ| ≤ [`TURN_SERIES_MAX`]) come from their Taylor series, whose first
    /// omitted terms lie below 10⁻¹⁷ of them: a few products rather than a `sin_cos`, for
    /// an RK4 stage that turns the hull by a yaw rate times half a step.
    #[inline]
    #[must_use]
    pub fn turned(self, delta: f64) -> Self {
        let by = if delta.abs() <= TURN_SERIES_MAX {
            let d2 = delta * delta;
            Self {
                // Coefficients as constants: a division in the chain costs several products.
                sin: delta + delta * d2 * (-1.0 / 6.0 + d2 * (1.0 / 120.0 + d2 * (-1.0 / 5040.0))),
                cos: 1.0
                    + d2 * (-0.5 + d2 * (1.0 / 24.0 + d2 * (-1.0 / 720.0 + d2 * (1.0 / 40_320.0)))),
            }
        } else {
            Self::new(delta)
        };
        Self {
            sin: self.sin * by.cos + self.cos * by.sin,
            cos: self.cos * by.cos - self.sin * by.sin,
        }
    }
}

/// The largest turn (rad) [`SinCos::turned`] takes by its series: a yaw rate of 6 rad/s
/// over half the paper's 0.01 s step.
pub const TURN_SERIES_MAX: f64 = 1.0 / 32.0;

/// An external disturbance acting on one agent.
pub trait Disturbance {
    /// Body-frame disturbance on a USV with heading `heading`:
    /// `[w_u (N), w_v (N), w_r (N·m)]`.
    fn usv(&self, t: f64, heading: SinCos, params: &UsvParams) -> Vec3 {
        let _ = (t, heading, params);
        Vec3::zeros()
    }

    /// Translational disturbance acceleration Δ_a on a UAV (m/s², Earth frame, z up).
    fn uav(&self, t: f64) -> Vec3 {
        let _ = t;
        Vec3::zeros()
    }
}

/// No disturbance at all.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct NoDisturbance;

impl Disturbance for NoDisturbance {}

impl<A: Disturbance, B: Disturbance> Disturbance for (A, B) {
    fn usv(&self, t: f64, heading: SinCos, params: &UsvParams) -> Vec3 {
        self.0.usv(t, heading, params) + self.1.usv(t, heading, params)
    }

    fn uav(&self, t: f64) -> Vec3 {
        self.0.uav(t) + self.1.uav(t)
    }
}

/// `D` with its UAV acceleration remembered for the last time asked: RK4's two middle stages
/// share a time, and a UAV's disturbance is a function of time alone, so one evaluation serves
/// both (the same value, since the models are pure).
pub(crate) struct LastUav<'a, D: ?Sized> {
    inner: &'a D,
    last: std::cell::Cell<(f64, Vec3)>,
}

impl<'a, D: Disturbance + ?Sized> LastUav<'a, D> {
    pub(crate) fn new(inner: &'a D) -> Self {
        // NaN equals no time, so the first call evaluates.
        Self {
            inner,
            last: std::cell::Cell::new((f64::NAN, Vec3::zeros())),
        }
    }
}

impl<D: Disturbance + ?Sized> Disturbance for LastUav<'_, D> {
    fn usv(&self, t: f64, heading: SinCos, params: &UsvParams) -> Vec3 {
        self.inner.usv(t, heading, params)
    }

    fn uav(&self, t: f64) -> Vec3 {
        let (at, value) = self.last.get();
        // The very same time, so the very same value.
        if at.to_bits() == t.to_bits() {
            return value;
        }
        let value = self.inner.uav(t);
        self.last.set((t, value));
        value
    }
}

/// How an Earth-frame USV disturbance vector `e` acts on the hull.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "snake_case")
)]
pub enum UsvReading {
    /// `e` is a force (N) at the hull centre, rotated into surge/sway; w_r = 0. The default.
    #[default]
    EarthForce,
    /// `e` is an acceleration (m/s²) added at the hand point, the literal reading of
    /// Section 4: w_u = m_u (Rᵀe)_u, w_v = m_v (Rᵀe)_v, w_r = 0, so that w_xy of (9) equals `e`.
    HandPointAcceleration,
}

/// Body-frame forces equivalent to the Earth-frame vector `e` under `reading`, on a hull at
/// `heading`.
pub fn usv_body_forces(e: &Vec2, heading: SinCos, params: &UsvParams, reading: UsvReading) -> Vec3 {
    let (s, c) = (heading.sin, heading.cos);
    let (surge, sway) = (c * e.x + s * e.y, -s * e.x + c * e.y);
    match reading {
        UsvReading::EarthForce => Vec3::new(surge, sway, 0.0),
        UsvReading::HandPointAcceleration => Vec3::new(params.m_u * surge, params.m_v * sway, 0.0),
    }
}

/// The disturbances of the paper's Section 4:
/// Δ_axy = [0.2 cos 0.5t, 0.8 cos t], Δ_az = 0.3 cos 0.2t (m/s²);
/// w_bixy = [1.1 cos 0.5t, −0.2 sin 2t], read as [`UsvReading`] says.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PaperDisturbance {
    /// How the USV signal acts on the hull. Default [`UsvReading::EarthForce`].
    pub usv_reading: UsvReading,
}

impl Disturbance for PaperDisturbance {
    #[inline]
    fn usv(&self, t: f64, heading: SinCos, params: &UsvParams) -> Vec3 {
        let [cos_half, sin_double] =
            USV_WAVES.with(|m| m.at(t, |t| [(0.5 * t).cos(), (2.0 * t).sin()]));
        let e = Vec2::new(1.1 * cos_half, -0.2 * sin_double);
        usv_body_forces(&e, heading, params, self.usv_reading)
    }

    fn uav(&self, t: f64) -> Vec3 {
        let [cos_half, cos_t, cos_fifth] =
            UAV_WAVES.with(|m| m.at(t, |t| [(0.5 * t).cos(), t.cos(), (0.2 * t).cos()]));
        Vec3::new(0.2 * cos_half, 0.8 * cos_t, 0.3 * cos_fifth)
    }
}

// The paper's signals are functions of time alone, and every vessel of a team feels them at
// the same RK4 stage times: each thread remembers them for the last few times, so they are
// computed once per time rather than once per vessel (a thousand hulls called cos and sin
// 8,000 times a step for three distinct times).
thread_local! {
    static USV_WAVES: Recent<2> = const { Recent::new() };
    static UAV_WAVES: Recent<3> = const { Recent::new() };
}

/// Times a [`Recent`] remembers: an RK4 step has three distinct stage times.
const KEPT: usize = 4;

/// The values of a function of time at the last [`KEPT`] times asked for. In cells rather
/// than behind a `RefCell`: a look-up is then loads and compares, with no borrow flag to
/// check and set around it.
struct Recent<const N: usize> {
    times: [Cell<u64>; KEPT],
    values: [Cell<[f64; N]>; KEPT],
    next: Cell<usize>,
}

impl<const N: usize> Recent<N> {
    const fn new() -> Self {
        // NaN times: no finite time matches them.
        Self {
            times: [const { Cell::new(0x7FF8_0000_0000_0000) }; KEPT],
            values: [const { Cell::new([0.0; N]) }; KEPT],
            next: Cell::new(0),
        }
    }

    /// `f(t)`, remembered: the same value as computing it (f depends on t alone).
    fn at(&self, t: f64, f: impl Fn(f64) -> [f64; N]) -> [f64; N] {
        if !t.is_finite() {
            return f(t);
        }
        let key = t.to_bits();
        if let Some(k) = self.times.iter().position(|s| s.get() == key) {
            return self.values[k].get();
        }
        let value = f(t);
        let k = self.next.get();
        self.times[k].set(key);
        self.values[k].set(value);
        self.next.set((k + 1) % KEPT);
        value
    }
}

/// A steady current or wind: a constant Earth-frame force on a USV and a constant acceleration
/// on a UAV.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ConstantDisturbance {
    /// Earth-frame force on a USV's hull centre (N).
    pub usv_force: Vec2,
    /// Yaw moment on a USV (N·m).
    pub usv_moment: f64,
    /// Acceleration on a UAV (m/s², Earth frame).
    pub uav_accel: Vec3,
}

impl Disturbance for ConstantDisturbance {
    fn usv(&self, _t: f64, heading: SinCos, params: &UsvParams) -> Vec3 {
        let mut w = usv_body_forces(&self.usv_force, heading, params, UsvReading::EarthForce);
        w.z = self.usv_moment;
        w
    }

    fn uav(&self, _t: f64) -> Vec3 {
        self.uav_accel
    }
}

/// Number of sinusoids per axis in a [`RandomGust`].
pub const GUST_COMPONENTS: usize = 8;

/// A seeded random gust: on each axis a sum of [`GUST_COMPONENTS`] sinusoids with random
/// frequencies in a band and random phases, scaled so each axis has the requested RMS.
/// Smooth (so its derivative, which bounds the observer error (38), is bounded) and a pure
/// function of time: the same seed gives the same gust on every platform.
#[derive(Debug, Clone, PartialEq)]
pub struct RandomGust {
    /// `[usv x, usv y, uav x, uav y, uav z]` × components: (amplitude, ω rad/s, phase rad).
    axes: [[(f64, f64, f64); GUST_COMPONENTS]; 5],
}

impl RandomGust {
    /// A gust with RMS `usv_force_rms` (N, per Earth axis, on a USV) and `uav_accel_rms`
    /// (m/s², per axis, on a UAV), frequencies uniform in `[omega_min, omega_max]` (rad/s).
    pub fn new(
        seed: u64,
        usv_force_rms: f64,
        uav_accel_rms: f64,
        omega_min: f64,
        omega_max: f64,
    ) -> Self {
        let mut rng = SplitMix64::new(seed);
        // A sum of K unit sinusoids with independent phases has RMS sqrt(K/2).
        let unit = (2.0 / GUST_COMPONENTS as f64).sqrt();
        let rms = [
            usv_force_rms,
            usv_force_rms,
            uav_accel_rms,
            uav_accel_rms,
            uav_accel_rms,
        ];
        let axes = rms.map(|a| {
            [(); GUST_COMPONENTS].map(|()| {
                let omega = rng.uniform(omega_min, omega_max);
                let phase = rng.uniform(0.0, std::f64::consts::TAU);
                (a * unit, omega, phase)
            })
        });
        Self { axes }
    }

    fn axis(&self, k: usize, t: f64) -> f64 {
        self.axes[k]
            .iter()
            .map(|&(a, w, ph)| a * (w * t + ph).sin())
            .sum()
    }
}

impl Disturbance for RandomGust {
    fn usv(&self, t: f64, heading: SinCos, params: &UsvParams) -> Vec3 {
        let e = Vec2::new(self.axis(0, t), self.axis(1, t));
        usv_body_forces(&e, heading, params, UsvReading::EarthForce)
    }

    fn uav(&self, t: f64) -> Vec3 {
        Vec3::new(self.axis(2, t), self.axis(3, t), self.axis(4, t))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// A turned heading is the heading of the turned angle, to within 4·10⁻¹⁶, on both sides
    /// of the series' bound and in every quadrant. The angles are those RK4 hands it: the
    /// stage's angle as a float, and its difference from the step's (a coefficient of the
    /// series a hundredth off misses by 10⁻¹²).
    #[test]
    fn a_turned_heading_is_the_heading_of_the_turned_angle() {
        let mut rng = SplitMix64::new(5);
        let mut worst = 0.0f64;
        for k in 0..200_000 {
            let psi = rng.uniform(-50.0, 50.0);
            let turn = if k % 2 == 0 { TURN_SERIES_MAX } else { 0.2 };
            let stage = psi + rng.uniform(-turn, turn);
            let (turned, exact) = (SinCos::new(psi).turned(stage - psi), SinCos::new(stage));
            worst = worst
                .max((turned.sin - exact.sin).abs())
                .max((turned.cos - exact.cos).abs());
        }
        assert!(worst <= 4e-16, "worst {worst:e}");
        assert_eq!(SinCos::new(0.7).turned(0.0), SinCos::new(0.7));
    }

    #[test]
    fn hand_point_reading_gives_the_signal_at_the_hand_point() {
        let usv = crate::usv::Usv::new(UsvParams::cybership2()).unwrap();
        let d = PaperDisturbance {
            usv_reading: UsvReading::HandPointAcceleration,
        };
        for &(t, psi) in &[(0.3, 0.2), (4.0, -2.0), (11.0, 3.0)] {
            let w = d.usv(t, SinCos::new(psi), usv.params());
            let a = usv.disturbance_xy(psi, &w);
            assert_relative_eq!(a.x, 1.1 * (0.5 * t).cos(), epsilon = 1e-12);
            assert_relative_eq!(a.y, -0.2 * (2.0 * t).sin(), epsilon = 1e-12);
        }
    }

    #[test]
    fn earth_force_reading_preserves_the_force_vector() {
        let p = UsvParams::cybership2();
        let w = PaperDisturbance::default().usv(1.0, SinCos::new(0.7), &p);
        assert_relative_eq!(
            w.xy().norm(),
            Vec2::new(1.1 * 0.5f64.cos(), -0.2 * 2f64.sin()).norm(),
            epsilon = 1e-12
        );
        assert_relative_eq!(w.z, 0.0);
    }

    #[test]
    fn gust_is_seeded_and_has_the_requested_rms() {
        let a = RandomGust::new(7, 2.0, 0.5, 0.1, 2.0);
        let b = RandomGust::new(7, 2.0, 0.5, 0.1, 2.0);
        let c = RandomGust::new(8, 2.0, 0.5, 0.1, 2.0);
        assert_eq!(a, b);
        assert_ne!(a, c);
        let n = 200_000u32;
        let ms: f64 = (0..n)
            .map(|k| a.uav(f64::from(k) * 0.05).x.powi(2))
            .sum::<f64>()
            / f64::from(n);
        assert!((ms.sqrt() - 0.5).abs() < 0.1, "rms {}", ms.sqrt());
    }

    /// The remembered waves are the waves: the paper's signals at many times, in an order that
    /// revisits some and evicts others, equal the formulas bit for bit.
    #[test]
    fn the_paper_signals_are_the_formulas_whatever_was_asked_before() {
        let d = PaperDisturbance::default();
        let p = UsvParams::cybership2();
        let times: [f64; 11] = [
            0.0, 0.005, 0.005, 0.01, 0.0, 7.3, 0.01, 1e6, 0.005, -2.0, 7.3,
        ];
        for (k, &t) in times.iter().cycle().take(60).enumerate() {
            let heading = SinCos::new(0.1 * k as f64);
            let e = Vec2::new(1.1 * (0.5 * t).cos(), -0.2 * (2.0 * t).sin());
            let want = usv_body_forces(&e, heading, &p, UsvReading::EarthForce);
            assert_eq!(d.usv(t, heading, &p), want, "usv at {t}");
            let want = Vec3::new(0.2 * (0.5 * t).cos(), 0.8 * t.cos(), 0.3 * (0.2 * t).cos());
            assert_eq!(d.uav(t), want, "uav at {t}");
        }
        assert!(d.uav(f64::NAN).x.is_nan());
    }

    #[test]
    fn tuples_add() {
        let c = ConstantDisturbance {
            uav_accel: Vec3::new(1.0, 0.0, 0.0),
            ..Default::default()
        };
        let sum = (c, PaperDisturbance::default());
        assert_relative_eq!(sum.uav(0.0).x, 1.2);
    }
}
