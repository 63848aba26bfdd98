//! What a campaign varies: a parameter drawn per run, from a range or a list of names.

use petrel_core::rng::SplitMix64;

/// A parameter drawn per run: `path` (dotted, with `[i]` indices, and after an array `*` for
/// every element or `usv`/`uav` for the elements of that kind, e.g. `agents.usv.params.m_u`)
/// set to a uniform number in a range, or to one of a list of names (`avoidance.law`).
#[derive(Debug, Clone, PartialEq)]
pub struct Vary {
    /// The field's path.
    pub path: String,
    /// What is drawn.
    pub draw: Draw,
}

/// How a varied parameter is drawn.
#[derive(Debug, Clone, PartialEq)]
pub enum Draw {
    /// Uniformly in [`low`, `high`].
    Uniform {
        /// Lower end.
        low: f64,
        /// Upper end.
        high: f64,
    },
    /// One of these names, each as likely.
    Choice(Vec<String>),
}

/// The value drawn for a varied parameter in one run.
#[derive(Debug, Clone, PartialEq)]
pub enum Drawn {
    /// A number (NaN for a run whose scenario could not be made).
    Number(f64),
    /// A name (empty for a run whose scenario could not be made).
    Choice(String),
}

impl std::fmt::Display for Drawn {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Number(x) => write!(f, "{x}"),
            Self::Choice(s) => f.write_str(s),
        }
    }
}

impl Vary {
    /// The value a run writes before (or without) its draw.
    pub(super) fn placeholder(&self) -> Drawn {
        match self.draw {
            Draw::Uniform { .. } => Drawn::Number(f64::NAN),
            Draw::Choice(_) => Drawn::Choice(String::new()),
        }
    }

    /// One draw, consuming one number of `rng` either way.
    pub(super) fn sample(&self, rng: &mut SplitMix64) -> Drawn {
        match &self.draw {
            Draw::Uniform { low, high } => Drawn::Number(rng.uniform(*low, *high)),
            Draw::Choice(names) => {
                let k = ((rng.next_f64() * names.len() as f64) as usize).min(names.len() - 1);
                Drawn::Choice(names[k].clone())
            }
        }
    }

    /// `text` read back as this parameter's value (`runs.csv`).
    pub(super) fn read(&self, text: &str) -> Option<Drawn> {
        match &self.draw {
            Draw::Uniform { .. } => text.parse().ok().map(Drawn::Number),
            Draw::Choice(names) => (text.is_empty() || names.iter().any(|n| n == text))
                .then(|| Drawn::Choice(text.to_string())),
        }
    }
}

impl std::fmt::Display for Vary {
    /// The form [`FromStr`](std::str::FromStr) reads: `NAME=LOW..HIGH` or `NAME=A,B,…`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.draw {
            Draw::Uniform { low, high } => write!(f, "{}={low:?}..{high:?}", self.path),
            Draw::Choice(names) => write!(f, "{}={}", self.path, names.join(",")),
        }
    }
}

impl serde::Serialize for Vary {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

impl std::str::FromStr for Vary {
    type Err = String;

    /// `NAME=LOW..HIGH` (numbers) or `NAME=A,B,…` (names, at least two).
    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || {
            format!(
                "a varied parameter is NAME=LOW..HIGH or NAME=A,B,... (two names or more), got {s:?}"
            )
        };
        let (path, range) = s.split_once('=').ok_or_else(bad)?;
        let path = path.trim();
        if path.is_empty() {
            return Err(bad());
        }
        let draw = if let Some((lo, hi)) = range.split_once("..") {
            let (low, high): (f64, f64) = (
                lo.trim().parse().map_err(|_| bad())?,
                hi.trim().parse().map_err(|_| bad())?,
            );
            if !(low.is_finite() && high.is_finite() && low <= high) {
                return Err(bad());
            }
            Draw::Uniform { low, high }
        } else {
            let names: Vec<String> = range.split(',').map(|n| n.trim().to_string()).collect();
            let valid = |n: &String| {
                !n.is_empty()
                    && n.chars()
                        .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
            };
            if names.len() < 2 || !names.iter().all(valid) {
                return Err(bad());
            }
            Draw::Choice(names)
        };
        Ok(Self {
            path: path.to_string(),
            draw,
        })
    }
}
