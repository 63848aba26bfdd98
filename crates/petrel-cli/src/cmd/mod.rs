//! The subcommands, one module each, and the laws the command line sets in place of a
//! scenario's.

use crate::failure::Failure;
use petrel_sim::Scenario;
use petrel_sim::scenario::{AvoidanceLaw, SafetyFilterKind};

pub(crate) mod animate;
pub(crate) mod campaign;
pub(crate) mod check;
pub(crate) mod curve;
pub(crate) mod run;

/// Refuses a scenario whose safety filter's range `petrel check` calls too short (the
/// filter then promises nothing, assumption 6 of `docs/safety.md`), unless `force`; with it,
/// warns.
///
/// # Errors
/// The short range, naming the field, its value and the range needed.
pub(crate) fn admit(scenario: &Scenario, force: bool) -> Result<(), Failure> {
    let Some((range, needed)) = scenario.short_range() else {
        return Ok(());
    };
    let why = format!(
        "safety.params.range = {range} m is too short: a pair closing at twice the speed cap \
         needs more than {needed:.2} m (docs/safety.md, assumption 6)"
    );
    if force {
        say!("warning: {why}; running anyway (--force)");
        Ok(())
    } else {
        Err(Failure::usage(format!(
            "{why}; raise it, or pass --force to run anyway"
        )))
    }
}

/// Laws the command line sets in place of the scenario's.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Overrides {
    /// `--avoidance` / `--no-avoidance`.
    pub avoidance: Option<AvoidanceLaw>,
    /// `--safety`.
    pub safety: Option<SafetyFilterKind>,
    /// `--force`: run even though the filter's range is too short ([`admit`]).
    pub force: bool,
}

impl Overrides {
    /// The scenario with the overrides applied, if [`admit`] admits it.
    ///
    /// # Errors
    /// A safety filter whose range is too short, without `--force`.
    pub(crate) fn apply(self, mut scenario: Scenario) -> Result<Scenario, Failure> {
        if let Some(law) = self.avoidance {
            scenario = scenario.with_avoidance(law);
        }
        if let Some(filter) = self.safety {
            scenario = scenario.with_safety(filter);
        }
        admit(&scenario, self.force)?;
        Ok(scenario)
    }

    /// The overrides as (table, key, value) entries of a scenario file.
    pub(crate) fn entries(self) -> Vec<(&'static str, &'static str, &'static str)> {
        let avoidance = self.avoidance.map(|l| ("avoidance", "law", l.name()));
        let safety = self.safety.map(|f| ("safety", "filter", f.name()));
        avoidance.into_iter().chain(safety).collect()
    }
}
