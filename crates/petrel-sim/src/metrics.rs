//! Metrics of a recorded run, written as `summary.json`.

use crate::record::Recording;
use serde::Serialize;
use std::collections::BTreeMap;

/// Length of the final window for tracking and altitude errors (s).
pub const FINAL_WINDOW_S: f64 = 10.0;
/// Observer transient excluded from the ESO error (s).
pub const TRANSIENT_S: f64 = 10.0;

/// A time interval during which a pair was at or inside the collision distance.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Collision {
    /// The two USVs.
    pub pair: [String; 2],
    /// First sample inside (s).
    pub start_s: f64,
    /// Last sample inside (s).
    pub end_s: f64,
    /// Smallest hand-point distance during the event (m).
    pub min_distance_m: f64,
    /// How far inside d_c the pair came: d_c − min distance (m).
    pub depth_m: f64,
}

/// The run's summary.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Scenario name.
    pub scenario: String,
    /// Avoidance law in force.
    pub avoidance: String,
    /// Simulated time (s).
    pub duration_s: f64,
    /// Control steps.
    pub steps: usize,
    /// Collision distance d_c = 2r₁ (m).
    pub collision_distance_m: f64,
    /// Smallest hand-point distance between two USVs (m); null with fewer than two USVs.
    pub min_distance_m: Option<f64>,
    /// The pair at the smallest distance.
    pub min_distance_pair: Option<[String; 2]>,
    /// When it happened (s).
    pub min_distance_t_s: Option<f64>,
    /// Smallest hull-centre distance between two USVs (m).
    pub min_hull_distance_m: Option<f64>,
    /// The pair at the smallest hull-centre distance.
    pub min_hull_distance_pair: Option<[String; 2]>,
    /// Start of the first collision (s), null when none.
    pub first_collision_s: Option<f64>,
    /// Every collision event.
    pub collisions: Vec<Collision>,
    /// Largest ‖x₁ − x_l − δ‖ over the last 10 s, per agent (m).
    pub tracking_error_last10s_m: BTreeMap<String, f64>,
    /// Mean ‖x₁ − x_l − δ‖ over the last 10 s, per agent (m).
    pub tracking_error_last10s_mean_m: BTreeMap<String, f64>,
    /// Largest ‖x₂ − x_l2‖ over the last 10 s, per agent (m/s).
    pub velocity_error_last10s_m_s: BTreeMap<String, f64>,
    /// Largest ‖F − F̂‖ after the 10 s transient, per agent (m/s²).
    pub eso_error_max_m_s2: BTreeMap<String, f64>,
    /// Largest ‖F‖ after the 10 s transient, per agent (m/s²), the scale of the ESO error.
    pub lumped_peak_after_transient_m_s2: BTreeMap<String, f64>,
    /// Largest |τ_u| over the USVs (N).
    pub peak_tau_u_n: f64,
    /// Largest |τ_r| over the USVs (N·m).
    pub peak_tau_r_nm: f64,
    /// RMS τ_u per USV (N).
    pub rms_tau_u_n: BTreeMap<String, f64>,
    /// RMS τ_r per USV (N·m).
    pub rms_tau_r_nm: BTreeMap<String, f64>,
    /// Largest ‖u_a‖ over the UAVs (N).
    pub peak_uav_force_n: f64,
    /// Largest |z − c_p| over the UAVs in the last 10 s (m); 0 without UAVs.
    pub altitude_error_last10s_m: f64,
    /// Number of encounter events logged.
    pub encounter_events: usize,
}

impl Summary {
    /// Computes the metrics of `rec`.
    #[allow(clippy::too_many_lines)] // one metric per field, in the order of the fields
    pub fn of(rec: &Recording, scenario: &str, avoidance: &str, duration: f64) -> Self {
        let n = rec.names.len();
        let window_start = duration - FINAL_WINDOW_S;
        let transient = TRANSIENT_S.min(duration * 0.5);
        let in_window: Vec<usize> = (0..rec.len())
            .filter(|&k| rec.times[k] >= window_start)
            .collect();
        let after_transient: Vec<usize> = (0..rec.len())
            .filter(|&k| rec.times[k] >= transient)
            .collect();
        let max_over =
            |ks: &[usize], f: &dyn Fn(usize) -> f64| ks.iter().map(|&k| f(k)).fold(0.0, f64::max);
        let per_agent = |f: &dyn Fn(usize) -> f64| -> BTreeMap<String, f64> {
            (0..n).map(|i| (rec.names[i].clone(), f(i))).collect()
        };
        let usv_map = |f: &dyn Fn(usize) -> f64| -> BTreeMap<String, f64> {
            rec.usvs
                .iter()
                .map(|&i| (rec.names[i].clone(), f(i)))
                .collect()
        };

        let tracking = per_agent(&|i| max_over(&in_window, &|k| rec.agent(k, i).error.norm()));
        let tracking_mean = per_agent(&|i| {
            let s: f64 = in_window
                .iter()
                .map(|&k| rec.agent(k, i).error.norm())
                .sum();
            s / in_window.len().max(1) as f64
        });
        let velocity =
            per_agent(&|i| max_over(&in_window, &|k| rec.agent(k, i).velocity_error.norm()));
        let eso = per_agent(&|i| {
            max_over(&after_transient, &|k| {
                (rec.agent(k, i).lumped - rec.agent(k, i).command.lumped_estimate).norm()
            })
        });
        let lumped = per_agent(&|i| max_over(&after_transient, &|k| rec.agent(k, i).lumped.norm()));
        let all: Vec<usize> = (0..rec.len()).collect();
        let peak_usv = |c: usize| {
            rec.usvs
                .iter()
                .map(|&i| max_over(&all, &|k| rec.agent(k, i).command.input[c].abs()))
                .fold(0.0, f64::max)
        };
        let rms = |c: usize| {
            usv_map(&|i| {
                let s: f64 = all
                    .iter()
                    .map(|&k| rec.agent(k, i).command.input[c].powi(2))
                    .sum();
                (s / all.len().max(1) as f64).sqrt()
            })
        };
        let uavs: Vec<usize> = (0..n).filter(|&i| rec.is_uav[i]).collect();
        let peak_uav_force_n = uavs
            .iter()
            .map(|&i| {
                max_over(&all, &|k| {
                    let c = &rec.agent(k, i).command;
                    (c.input.norm_squared() + c.vertical * c.vertical).sqrt()
                })
            })
            .fold(0.0, f64::max);
        let altitude_error = uavs
            .iter()
            .map(|&i| {
                max_over(&in_window, &|k| {
                    (rec.agent(k, i).z - rec.agent(k, i).z_ref).abs()
                })
            })
            .fold(0.0, f64::max);

        let pair_names = |p: usize| {
            [
                rec.names[rec.pairs[p].0].clone(),
                rec.names[rec.pairs[p].1].clone(),
            ]
        };
        let closest = |d: &[f64]| -> Option<(f64, usize, usize)> {
            let np = rec.pairs.len();
            let mut best: Option<(f64, usize, usize)> = None;
            for k in 0..rec.len() {
                for p in 0..np {
                    let v = d[k * np + p];
                    if best.is_none_or(|b| v < b.0) {
                        best = Some((v, k, p));
                    }
                }
            }
            best
        };
        let hand = closest(&rec.distances);
        let hull = closest(&rec.centre_distances);
        let collisions = collisions(rec, &pair_names);
        Self {
            scenario: scenario.to_string(),
            avoidance: avoidance.to_string(),
            duration_s: duration,
            steps: rec.len(),
            collision_distance_m: rec.collision_distance,
            min_distance_m: hand.map(|h| h.0),
            min_distance_pair: hand.map(|h| pair_names(h.2)),
            min_distance_t_s: hand.map(|h| rec.times[h.1]),
            min_hull_distance_m: hull.map(|h| h.0),
            min_hull_distance_pair: hull.map(|h| pair_names(h.2)),
            first_collision_s: collisions.iter().map(|c| c.start_s).reduce(f64::min),
            collisions,
            tracking_error_last10s_m: tracking,
            tracking_error_last10s_mean_m: tracking_mean,
            velocity_error_last10s_m_s: velocity,
            eso_error_max_m_s2: eso,
            lumped_peak_after_transient_m_s2: lumped,
            peak_tau_u_n: peak_usv(0),
            peak_tau_r_nm: peak_usv(1),
            rms_tau_u_n: rms(0),
            rms_tau_r_nm: rms(1),
            peak_uav_force_n,
            altitude_error_last10s_m: altitude_error,
            encounter_events: rec.events.len(),
        }
    }
}

/// Intervals with the hand-point distance at or below d_c, per pair, in time order.
fn collisions(rec: &Recording, pair_names: &dyn Fn(usize) -> [String; 2]) -> Vec<Collision> {
    let d_c = rec.collision_distance;
    let mut out = Vec::new();
    for p in 0..rec.pairs.len() {
        let mut open: Option<Collision> = None;
        for k in 0..rec.len() {
            let d = rec.distance(k, p);
            let t = rec.times[k];
            if d <= d_c {
                let c = open.get_or_insert_with(|| Collision {
                    pair: pair_names(p),
                    start_s: t,
                    end_s: t,
                    min_distance_m: d,
                    depth_m: 0.0,
                });
                c.end_s = t;
                c.min_distance_m = c.min_distance_m.min(d);
                c.depth_m = d_c - c.min_distance_m;
            } else if let Some(c) = open.take() {
                out.push(c);
            }
        }
        out.extend(open);
    }
    out.sort_by(|a, b| a.start_s.total_cmp(&b.start_s));
    out
}
