//! The adaptive fuzzy altitude law (28)–(33) and the PD baseline.

use crate::{AltitudeController, AltitudeError, AltitudeReference, AltitudeState};
use petrel_core::param::{finite, non_negative, positive};

/// Normalised Gaussian fuzzy basis ω₁ over (e_zp, e_zv): one membership per pair of centres,
/// μ_k = exp(−½((e_zp − c_p)² + (e_zv − c_v)²)/w²), ω_k = μ_k / Σμ.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
pub struct FuzzyBasis {
    /// Centres on the altitude-error axis (m). Default {−1, 0, 1}.
    pub centres_p: Vec<f64>,
    /// Centres on the speed-error axis (m/s). Default {−1, 0, 1}.
    pub centres_v: Vec<f64>,
    /// Width w of every Gaussian (in the units of each axis). Default 1.
    pub width: f64,
}

impl Default for FuzzyBasis {
    fn default() -> Self {
        Self {
            centres_p: vec![-1.0, 0.0, 1.0],
            centres_v: vec![-1.0, 0.0, 1.0],
            width: 1.0,
        }
    }
}

impl FuzzyBasis {
    /// The number of basis functions.
    pub fn len(&self) -> usize {
        self.centres_p.len() * self.centres_v.len()
    }

    /// Whether the basis is empty (never, once validated).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The Gaussian exponents −½((e_p − c_p)² + (e_v − c_v)²)/w².
    fn exponents(&self, e_p: f64, e_v: f64) -> impl Iterator<Item = f64> + '_ {
        let k = -0.5 / (self.width * self.width);
        self.centres_p.iter().flat_map(move |cp| {
            self.centres_v
                .iter()
                .map(move |cv| k * ((e_p - cp).powi(2) + (e_v - cv).powi(2)))
        })
    }

    /// Memberships scaled by e^{−max exponent}: normalisation cancels the scale, and far from
    /// every centre nothing underflows.
    fn memberships(&self, e_p: f64, e_v: f64) -> impl Iterator<Item = f64> + '_ {
        let top = self.exponents(e_p, e_v).fold(f64::NEG_INFINITY, f64::max);
        self.exponents(e_p, e_v).map(move |a| (a - top).exp())
    }

    /// Writes ω₁ into `out` (length [`Self::len`]).
    ///
    /// # Panics
    /// If `out` has the wrong length.
    pub fn basis(&self, e_p: f64, e_v: f64, out: &mut [f64]) {
        assert_eq!(out.len(), self.len(), "fuzzy basis: output length");
        for (o, m) in out.iter_mut().zip(self.memberships(e_p, e_v)) {
            *o = m;
        }
        let sum: f64 = out.iter().sum();
        for o in out.iter_mut() {
            *o /= sum;
        }
    }

    /// ω₁ᵀω₁ without allocating: Σμ²/(Σμ)², in [1/len, 1].
    pub fn norm_squared(&self, e_p: f64, e_v: f64) -> f64 {
        let (s, s2) = self
            .memberships(e_p, e_v)
            .fold((0.0, 0.0), |(s, s2), m| (s + m, s2 + m * m));
        s2 / (s * s)
    }
}

/// Parameters of [`AdaptiveFuzzyAltitude`]. The paper gives none of their values; `Default`
/// is the working set recorded in `docs/paper-deviations.md`.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
pub struct AdaptiveAltitudeParams {
    /// σ of (30) (1/s). Default 3.
    pub sigma: f64,
    /// k_ζ of the virtual control ζ = −k_ζ e_zp (1/s). Default 1.5.
    pub k_zeta: f64,
    /// ς₁ of (30)–(31) (m/s² scale). Default 0.3.
    pub varsigma1: f64,
    /// ς₂ of (30), (32). Default 0.3.
    pub varsigma2: f64,
    /// l₁₁ of (31). Default 2.
    pub l11: f64,
    /// k₁₁ of (31) (leakage). Default 0.02.
    pub k11: f64,
    /// l₁₂ of (32). Default 2.
    pub l12: f64,
    /// k₁₂ of (32) (leakage). Default 0.02.
    pub k12: f64,
    /// l₁₃ of (33). Default 0.05.
    pub l13: f64,
    /// k₁₃ of (33) (leakage). Default 0.02.
    pub k13: f64,
    /// Lower projection bound H_min of Ĥ_az (1/kg). Default 0.3.
    pub h_min: f64,
    /// Upper projection bound H_max (1/kg). Default 1.0.
    pub h_max: f64,
    /// Ĥ_az(0) (1/kg). Default 0.5 (= 1/m_a).
    pub h0: f64,
    /// κ̂₁₁(0). Default 0.5.
    pub kappa11_0: f64,
    /// κ̂₁₂(0). Default 0.5.
    pub kappa12_0: f64,
    /// Gravity g (m/s²) used by the feed-forward. Default 9.8.
    pub g: f64,
    /// Add g inside the bracket of (30) (u_az = Ĥ⁻¹(… + g)). Default true: (30) has no gravity
    /// term, so as written the error-driven robust terms must carry g and the UAV sags about
    /// 0.1 m; gravity is known, so the default feeds it forward and leaves the adaptive terms
    /// the genuinely unknown drag and Δ_az. `false` is the law exactly as printed.
    pub gravity_feedforward: bool,
    /// The fuzzy basis ω₁.
    pub basis: FuzzyBasis,
}

impl Default for AdaptiveAltitudeParams {
    fn default() -> Self {
        Self {
            sigma: 3.0,
            k_zeta: 1.5,
            varsigma1: 0.3,
            varsigma2: 0.3,
            l11: 2.0,
            k11: 0.02,
            l12: 2.0,
            k12: 0.02,
            l13: 0.05,
            k13: 0.02,
            h_min: 0.3,
            h_max: 1.0,
            h0: 0.5,
            kappa11_0: 0.5,
            kappa12_0: 0.5,
            g: 9.8,
            gravity_feedforward: true,
            basis: FuzzyBasis::default(),
        }
    }
}

impl AdaptiveAltitudeParams {
    /// Checks every field: gains positive and finite, initial estimates non-negative,
    /// 0 < H_min < H_max with Ĥ(0) between them, a non-empty basis of finite centres.
    ///
    /// # Errors
    /// The first violated rule, naming the field and its value.
    pub fn validate(&self) -> Result<(), AltitudeError> {
        positive(&[
            ("sigma", self.sigma),
            ("k_zeta", self.k_zeta),
            ("varsigma1", self.varsigma1),
            ("varsigma2", self.varsigma2),
            ("l11", self.l11),
            ("k11", self.k11),
            ("l12", self.l12),
            ("k12", self.k12),
            ("l13", self.l13),
            ("k13", self.k13),
            ("g", self.g),
            ("basis.width", self.basis.width),
        ])?;
        non_negative(&[("kappa11_0", self.kappa11_0), ("kappa12_0", self.kappa12_0)])?;
        let (h_min, h_max, h0) = (self.h_min, self.h_max, self.h0);
        // Comparisons with NaN are false, so non-finite bounds fail here too.
        let ordered =
            0.0 < h_min && h_min < h_max && h_max.is_finite() && (h_min..=h_max).contains(&h0);
        if !ordered {
            return Err(AltitudeError::Bounds { h_min, h_max, h0 });
        }
        if self.basis.is_empty() {
            return Err(AltitudeError::EmptyBasis);
        }
        let centres = self.basis.centres_p.iter().chain(&self.basis.centres_v);
        for &value in centres {
            finite(&[("basis centre", value)])?;
        }
        Ok(())
    }
}

/// The adaptive fuzzy altitude law of Section 3.2:
///
/// ```text
/// e_zp = p_az − c_p (28),  e_zv = v_az − c_v (29),  ζ = −k_ζ e_zp,  e_ζ = e_zv − ζ (54)
/// u_az = Ĥ⁻¹(−σe_ζ − e_ζκ̂₁₁ω₁ᵀω₁/(2ς₁²) − e_ζκ̂₁₂/(2ς₂²) + ċ_v − k_ζ e_zv [+ g])   (30)
/// κ̂₁₁' = l₁₁(−k₁₁κ̂₁₁ + e_ζ²ω₁ᵀω₁/(2ς₁²))   (31)
/// κ̂₁₂' = l₁₂(−k₁₂κ̂₁₂ + e_ζ²/(2ς₂²))        (32)
/// Ĥ'   = Proj_[H_min, H_max]{ l₁₃(−k₁₃Ĥ + e_ζ u_az) }   (33)
/// ```
///
/// **Integration.** The adaptive states advance once per control period dt with the control
/// just computed: κ̂ by semi-implicit Euler (leakage implicit, driving term explicit), which
/// keeps them non-negative for any dt; Ĥ by explicit Euler followed by clamping to the bounds,
/// the discrete form of the projection (33).
#[derive(Debug, Clone, PartialEq)]
pub struct AdaptiveFuzzyAltitude {
    p: AdaptiveAltitudeParams,
    kappa11: f64,
    kappa12: f64,
    h: f64,
}

impl AdaptiveFuzzyAltitude {
    /// The law with parameters `p`, its estimates at their initial values.
    ///
    /// # Errors
    /// Whatever [`AdaptiveAltitudeParams::validate`] rejects.
    pub fn new(p: AdaptiveAltitudeParams) -> Result<Self, AltitudeError> {
        p.validate()?;
        Ok(Self {
            kappa11: p.kappa11_0,
            kappa12: p.kappa12_0,
            h: p.h0,
            p,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &AdaptiveAltitudeParams {
        &self.p
    }

    /// The estimates (κ̂₁₁, κ̂₁₂, Ĥ_az).
    pub fn estimates(&self) -> (f64, f64, f64) {
        (self.kappa11, self.kappa12, self.h)
    }

    /// e_ζ = e_zv + k_ζ e_zp of (54).
    pub fn e_zeta(&self, state: &AltitudeState, r: &AltitudeReference) -> f64 {
        (state.vz - r.c_v) + self.p.k_zeta * (state.z - r.c_p)
    }

    /// V_z of (56) given the ideal constants κ₁₁, κ₁₂ and H_az of Part D:
    /// ½e_zp² + ½e_ζ² + κ̃₁₁²/(2l₁₁) + κ̃₁₂²/(2l₁₂) + H̃²/(2l₁₃), with κ̃ = κ − κ̂, H̃ = H − Ĥ.
    pub fn lyapunov(
        &self,
        state: &AltitudeState,
        r: &AltitudeReference,
        kappa11: f64,
        kappa12: f64,
        h: f64,
    ) -> f64 {
        let p = &self.p;
        let e_p = state.z - r.c_p;
        let e_z = self.e_zeta(state, r);
        0.5 * e_p * e_p
            + 0.5 * e_z * e_z
            + (kappa11 - self.kappa11).powi(2) / (2.0 * p.l11)
            + (kappa12 - self.kappa12).powi(2) / (2.0 * p.l12)
            + (h - self.h).powi(2) / (2.0 * p.l13)
    }

    /// ϑ_z = min{2k_ζ, 2σ, l₁₁k₁₁, l₁₂k₁₂, l₁₃k₁₃} and v_z of (60) for ideal constants
    /// κ₁₁, κ₁₂, H_az: V̇_z ≤ −ϑ_z V_z + v_z (61).
    pub fn decay_and_drift(&self, kappa11: f64, kappa12: f64, h: f64) -> (f64, f64) {
        let p = &self.p;
        let rate = [
            2.0 * p.k_zeta,
            2.0 * p.sigma,
            p.l11 * p.k11,
            p.l12 * p.k12,
            p.l13 * p.k13,
        ]
        .into_iter()
        .fold(f64::INFINITY, f64::min);
        let drift = 0.5 * (p.k11 * kappa11 * kappa11 + p.k12 * kappa12 * kappa12 + p.k13 * h * h)
            + 0.5 * (p.varsigma1 * p.varsigma1 + p.varsigma2 * p.varsigma2);
        (rate, drift)
    }
}

impl AltitudeController for AdaptiveFuzzyAltitude {
    fn control(&mut self, state: &AltitudeState, r: &AltitudeReference, dt: f64) -> f64 {
        let p = &self.p;
        let e_p = state.z - r.c_p;
        let e_v = state.vz - r.c_v;
        let e_z = e_v + p.k_zeta * e_p;
        let ww = p.basis.norm_squared(e_p, e_v);
        let (s1, s2) = (
            2.0 * p.varsigma1 * p.varsigma1,
            2.0 * p.varsigma2 * p.varsigma2,
        );
        let ff = if p.gravity_feedforward { p.g } else { 0.0 };
        let bracket = -p.sigma * e_z - e_z * self.kappa11 * ww / s1 - e_z * self.kappa12 / s2
            + r.c_v_dot
            - p.k_zeta * e_v
            + ff;
        let u = bracket / self.h;
        // Adaptive laws (31)–(33), advanced over dt.
        self.kappa11 =
            (self.kappa11 + dt * p.l11 * e_z * e_z * ww / s1) / (1.0 + dt * p.l11 * p.k11);
        self.kappa12 = (self.kappa12 + dt * p.l12 * e_z * e_z / s2) / (1.0 + dt * p.l12 * p.k12);
        let f = p.l13 * (-p.k13 * self.h + e_z * u);
        let at_upper = self.h >= p.h_max && f >= 0.0;
        let at_lower = self.h <= p.h_min && f <= 0.0;
        if !(at_upper || at_lower) {
            self.h = (self.h + dt * f).clamp(p.h_min, p.h_max);
        }
        u
    }
}

/// Gains of [`PdAltitude`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
pub struct PdParams {
    /// Nominal mass (kg). Default 2.
    pub mass: f64,
    /// Gravity (m/s²). Default 9.8.
    pub g: f64,
    /// Proportional gain (1/s²). Default 4.
    pub kp: f64,
    /// Derivative gain (1/s). Default 4 (critically damped with kp = 4).
    pub kd: f64,
}

impl Default for PdParams {
    fn default() -> Self {
        Self {
            mass: 2.0,
            g: 9.8,
            kp: 4.0,
            kd: 4.0,
        }
    }
}

/// The baseline: u_az = m(g + ċ_v − k_p e_zp − k_d e_zv).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PdAltitude {
    p: PdParams,
}

impl PdAltitude {
    /// The PD law.
    ///
    /// # Errors
    /// A gain, mass or gravity that is not positive and finite.
    pub fn new(p: PdParams) -> Result<Self, AltitudeError> {
        positive(&[("mass", p.mass), ("g", p.g), ("kp", p.kp), ("kd", p.kd)])?;
        Ok(Self { p })
    }
}

impl AltitudeController for PdAltitude {
    fn control(&mut self, state: &AltitudeState, r: &AltitudeReference, _dt: f64) -> f64 {
        let p = &self.p;
        p.mass * (p.g + r.c_v_dot - p.kp * (state.z - r.c_p) - p.kd * (state.vz - r.c_v))
    }
}
