//! One run of a campaign: its scenario edited by the run's draws (starts, headings, varied
//! parameters and seeds), run, and summarised.

use super::{Drawn, SweepError, SweepSpec, run_seed};
use crate::Scenario;
use petrel_core::rng::SplitMix64;

/// Sets every field matching `path` in `v` to `x`, creating missing tables on the way (the
/// schema then refuses a misspelt name); returns how many were set. A path element may carry
/// an index (`agents[2]`); after an array, `*` selects every element and `usv` or `uav` the
/// elements of that kind.
pub(super) fn set_path(v: &mut toml::Value, path: &[&str], x: &toml::Value) -> usize {
    let Some((head, rest)) = path.split_first() else {
        *v = x.clone();
        return 1;
    };
    let (key, index) = match head.split_once('[') {
        Some((k, i)) => (k, i.strip_suffix(']').and_then(|i| i.parse::<usize>().ok())),
        None => (*head, None),
    };
    let Some(table) = v.as_table_mut() else {
        return 0;
    };
    let child = table
        .entry(key)
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    match (child, index, rest.first()) {
        (toml::Value::Array(items), Some(i), _) => {
            items.get_mut(i).map_or(0, |c| set_path(c, rest, x))
        }
        (toml::Value::Array(items), None, Some(&select)) => items
            .iter_mut()
            .filter(|c| {
                select == "*" || c.get("kind").and_then(toml::Value::as_str) == Some(select)
            })
            .map(|c| set_path(c, &rest[1..], x))
            .sum(),
        (child, None, None) => {
            *child = x.clone();
            1
        }
        (child @ toml::Value::Table(_), None, _) => set_path(child, rest, x),
        _ => 0,
    }
}

/// Salts of the per-run seeds of `[communication]` and `[sensing]`.
pub(super) const RADIO_SALT: u64 = 0x5241_4449_4f00_0000;

pub(super) const SENSING_SALT: u64 = 0x5345_4e53_4500_0000;

/// `base` with the field at `path` (a [`Vary`](super::Vary) path: dotted, `[i]`, `*`, `usv`/`uav`) set to
/// `value` wherever it matches.
///
/// # Errors
/// The path matches nothing.
pub fn with_field(
    base: &toml::Value,
    path: &str,
    value: &toml::Value,
) -> Result<toml::Value, SweepError> {
    let mut v = base.clone();
    let parts: Vec<&str> = path.split('.').collect();
    if set_path(&mut v, &parts, value) == 0 {
        return Err(SweepError::Vary {
            path: path.to_string(),
            message: "no such field in the scenario".into(),
        });
    }
    Ok(v)
}

/// Why a run's scenario could not be made.
#[derive(Debug, Clone, PartialEq)]
pub enum RunError {
    /// A varied path, or the structure it produced, does not fit the scenario: the whole
    /// campaign is wrong.
    Campaign {
        /// The varied parameter's path.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// The draws made this run's values invalid (e.g. r₂ ≥ r₃): the run is recorded as such.
    Invalid(String),
}

/// The scenario of run `r`: the base text with the run's draws applied.
///
/// # Errors
/// A path that matches nothing or does not fit the schema, or values the draws make invalid.
pub fn run_scenario(
    base: &toml::Value,
    spec: &SweepSpec,
    r: usize,
) -> Result<(Scenario, Vec<Drawn>), RunError> {
    let seed = run_seed(spec.seed, r);
    let mut rng = SplitMix64::new(seed);
    let mut v = base.clone();
    let mut values = Vec::with_capacity(spec.vary.len());
    for vary in &spec.vary {
        let x = vary.sample(&mut rng);
        let value = match &x {
            Drawn::Number(n) => toml::Value::Float(*n),
            Drawn::Choice(name) => toml::Value::String(name.clone()),
        };
        let parts: Vec<&str> = vary.path.split('.').collect();
        if set_path(&mut v, &parts, &value) == 0 {
            return Err(RunError::Campaign {
                path: vary.path.clone(),
                message: "no such field in the scenario".into(),
            });
        }
        values.push(x);
    }
    if let Some(sim) = v.get_mut("simulation").and_then(toml::Value::as_table_mut) {
        sim.insert(
            "seed".into(),
            toml::Value::Integer(i64::try_from(seed >> 1).unwrap_or(i64::MAX)),
        );
    }
    // The radio's losses and the sensors' noise differ per run too, each from its own salt.
    for (section, salt) in [("communication", RADIO_SALT), ("sensing", SENSING_SALT)] {
        if let Some(table) = v.get_mut(section).and_then(toml::Value::as_table_mut) {
            let own = SplitMix64::new(seed ^ salt).next_u64() >> 1;
            table.insert(
                "seed".into(),
                toml::Value::Integer(i64::try_from(own).unwrap_or(i64::MAX)),
            );
        }
    }
    if let Some(agents) = v.get_mut("agents").and_then(toml::Value::as_array_mut) {
        for a in agents {
            let is_usv = a.get("kind").and_then(toml::Value::as_str) == Some("usv");
            if let Some(pos) = a.get_mut("position").and_then(toml::Value::as_array_mut) {
                for c in pos.iter_mut().take(2) {
                    let x = c
                        .as_float()
                        .or_else(|| c.as_integer().map(|i| i as f64))
                        .unwrap_or(0.0);
                    *c = toml::Value::Float(x + rng.uniform(-spec.jitter, spec.jitter));
                }
            }
            if is_usv {
                let h = a
                    .get("heading_deg")
                    .and_then(|h| h.as_float().or_else(|| h.as_integer().map(|i| i as f64)))
                    .unwrap_or(0.0);
                let dh = rng.uniform(-spec.heading_jitter_deg, spec.heading_jitter_deg);
                if let Some(t) = a.as_table_mut() {
                    t.insert("heading_deg".into(), toml::Value::Float(h + dh));
                }
            }
        }
    }
    let file = v
        .try_into()
        .map_err(|e: toml::de::Error| RunError::Campaign {
            path: spec
                .vary
                .iter()
                .map(|v| v.path.as_str())
                .collect::<Vec<_>>()
                .join(", "),
            message: e.to_string(),
        })?;
    let scenario = Scenario::from_file(file).map_err(|e| RunError::Invalid(e.to_string()))?;
    Ok((scenario, values))
}
