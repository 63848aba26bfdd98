//! A campaign's statistics over its rows: quantiles and rates.

use super::{RunRow, RunStatus};
use serde::Serialize;

/// Quantiles of a sample.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Quantiles {
    /// Number of finite values.
    pub count: usize,
    /// Smallest.
    pub min: Option<f64>,
    /// 5th percentile.
    pub p05: Option<f64>,
    /// 25th.
    pub p25: Option<f64>,
    /// Median.
    pub p50: Option<f64>,
    /// 75th.
    pub p75: Option<f64>,
    /// 95th.
    pub p95: Option<f64>,
    /// Largest.
    pub max: Option<f64>,
}

impl Quantiles {
    /// Quantiles (nearest rank) of the finite values.
    pub fn of(values: impl Iterator<Item = f64>) -> Self {
        let mut v: Vec<f64> = values.filter(|x| x.is_finite()).collect();
        v.sort_by(f64::total_cmp);
        let q = |p: f64| {
            (!v.is_empty())
                .then(|| v[((p * (v.len() - 1) as f64).round() as usize).min(v.len() - 1)])
        };
        Self {
            count: v.len(),
            min: q(0.0),
            p05: q(0.05),
            p25: q(0.25),
            p50: q(0.5),
            p75: q(0.75),
            p95: q(0.95),
            max: q(1.0),
        }
    }
}

/// `aggregate.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Aggregate {
    /// Runs in the rows.
    pub runs: usize,
    /// Runs that completed.
    pub ok: usize,
    /// Runs whose scenario the draws made invalid.
    pub invalid: usize,
    /// Runs that diverged.
    pub diverged: usize,
    /// Completed runs with at least one collision.
    pub collided: usize,
    /// collided / ok.
    pub collision_rate: Option<f64>,
    /// Smallest USV distance per run (m).
    pub min_distance_m: Quantiles,
    /// Largest tracking error over the last 10 s per run (m).
    pub tracking_error_max_m: Quantiles,
    /// Largest ESO error per run (m/s²).
    pub eso_error_max_m_s2: Quantiles,
    /// Encounters the COLREGs assessment judged, over the completed runs.
    pub encounters: usize,
    /// compliant / encounters over the completed runs.
    pub compliance_rate: Option<f64>,
    /// Near misses over the completed runs.
    pub near_misses: usize,
}

impl Aggregate {
    /// The statistics of `rows`.
    pub fn of(rows: &[RunRow]) -> Self {
        let ok: Vec<&RunRow> = rows.iter().filter(|r| r.status == RunStatus::Ok).collect();
        let collided = ok.iter().filter(|r| r.collisions > 0).count();
        let encounters = ok.iter().map(|r| r.encounters).sum();
        Self {
            runs: rows.len(),
            ok: ok.len(),
            invalid: rows
                .iter()
                .filter(|r| r.status == RunStatus::Invalid)
                .count(),
            diverged: rows
                .iter()
                .filter(|r| r.status == RunStatus::Diverged)
                .count(),
            collided,
            collision_rate: (!ok.is_empty()).then(|| collided as f64 / ok.len() as f64),
            min_distance_m: Quantiles::of(ok.iter().map(|r| r.min_distance_m)),
            tracking_error_max_m: Quantiles::of(ok.iter().map(|r| r.tracking_error_max_m)),
            eso_error_max_m_s2: Quantiles::of(ok.iter().map(|r| r.eso_error_max_m_s2)),
            encounters,
            compliance_rate: (encounters > 0)
                .then(|| ok.iter().map(|r| r.compliant).sum::<usize>() as f64 / encounters as f64),
            near_misses: ok.iter().map(|r| r.near_misses).sum(),
        }
    }
}
