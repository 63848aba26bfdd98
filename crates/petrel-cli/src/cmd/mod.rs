//! The subcommands, one module each, and the laws the command line sets in place of a
//! scenario's.

use petrel_sim::Scenario;
use petrel_sim::scenario::{AvoidanceLaw, SafetyFilterKind};

pub(crate) mod animate;
pub(crate) mod campaign;
pub(crate) mod check;
pub(crate) mod curve;
pub(crate) mod run;

/// Laws the command line sets in place of the scenario's.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Overrides {
    /// `--avoidance` / `--no-avoidance`.
    pub avoidance: Option<AvoidanceLaw>,
    /// `--safety`.
    pub safety: Option<SafetyFilterKind>,
}

impl Overrides {
    /// The scenario with the overrides applied.
    pub(crate) fn apply(self, mut scenario: Scenario) -> Scenario {
        if let Some(law) = self.avoidance {
            scenario = scenario.with_avoidance(law);
        }
        if let Some(filter) = self.safety {
            scenario = scenario.with_safety(filter);
        }
        scenario
    }

    /// The overrides as (table, key, value) entries of a scenario file.
    pub(crate) fn entries(self) -> Vec<(&'static str, &'static str, &'static str)> {
        let avoidance = self.avoidance.map(|l| ("avoidance", "law", l.name()));
        let safety = self.safety.map(|f| ("safety", "filter", f.name()));
        avoidance.into_iter().chain(safety).collect()
    }
}
