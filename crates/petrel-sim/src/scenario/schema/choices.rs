//! The named choices of a scenario file (the avoidance law, the safety filter, the
//! collision criterion), each with its names for files and the command line.

use serde::Deserialize;

/// `names` as a reader lists them: "a, b or c".
fn one_of(names: &[&str]) -> String {
    match names {
        [] => String::new(),
        [only] => (*only).to_string(),
        [rest @ .., last] => format!("{} or {last}", rest.join(", ")),
    }
}

/// The choice among `all` whose `name` is `s`, or an error naming `what` was unknown and
/// listing the names.
fn parse_named<T: Copy>(
    s: &str,
    all: &[T],
    name: fn(T) -> &'static str,
    what: &str,
) -> Result<T, String> {
    all.iter().copied().find(|&c| name(c) == s).ok_or_else(|| {
        let names: Vec<&str> = all.iter().map(|&c| name(c)).collect();
        format!("unknown {what} {s:?}: expected {}", one_of(&names))
    })
}

/// Which avoidance law the USVs use.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AvoidanceLaw {
    /// The improved, COLREGs-aware APF.
    #[default]
    Improved,
    /// Radial repulsion, no COLREGs.
    Classic,
    /// No avoidance.
    None,
}

impl AvoidanceLaw {
    /// Every law, in the order of the scenario file's comment.
    pub const ALL: [Self; 3] = [Self::Improved, Self::Classic, Self::None];

    /// The name used in scenario files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::Improved => "improved",
            Self::Classic => "classic",
            Self::None => "none",
        }
    }
}

impl std::str::FromStr for AvoidanceLaw {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        parse_named(s, &Self::ALL, Self::name, "avoidance law")
    }
}

/// Which safety filter corrects the USVs' commands.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SafetyFilterKind {
    /// None: the nominal law's command is applied (the paper).
    #[default]
    None,
    /// The control-barrier-function filter of `petrel-safety` (`docs/safety.md`).
    Cbf,
}

impl SafetyFilterKind {
    /// Every filter.
    pub const ALL: [Self; 2] = [Self::None, Self::Cbf];

    /// The name used in scenario files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::None => "none",
            Self::Cbf => "cbf",
        }
    }
}

impl std::str::FromStr for SafetyFilterKind {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        parse_named(s, &Self::ALL, Self::name, "safety filter")
    }
}

/// `safety.collision_criterion`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CollisionCriterion {
    /// Two USVs' hand points within 2r₁ (the paper's).
    #[default]
    HandPoint,
    /// Two USVs' hull footprints touching.
    Hull,
}

impl CollisionCriterion {
    /// Every criterion.
    pub const ALL: [Self; 2] = [Self::HandPoint, Self::Hull];

    /// The name used in files.
    pub fn name(self) -> &'static str {
        match self {
            Self::HandPoint => "hand_point",
            Self::Hull => "hull",
        }
    }
}

impl std::str::FromStr for CollisionCriterion {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        parse_named(s, &Self::ALL, Self::name, "collision criterion")
    }
}
