//! The safety filter's assumptions as events: where each agent's observer error, drift or
//! feasibility breaks (`docs/safety.md`, "When 'no collision' is guaranteed") and where it
//! holds again; and where an agent stalls short of its slot and where it moves on.

use super::Recording;
use super::events::{Event, EventKind};
use petrel_formation::AgentCommand;

/// Each assumption's events: where it breaks, and where it holds again.
const KINDS: [(EventKind, EventKind); 4] = [
    (
        EventKind::ObserverErrorBreach,
        EventKind::ObserverErrorWithin,
    ),
    (EventKind::DriftBreach, EventKind::DriftWithin),
    (EventKind::Infeasible, EventKind::Feasible),
    (EventKind::Stall, EventKind::Progress),
];

impl Recording {
    /// Logs each change of agent i's assumptions at the sample at `t` (s) ([`Detail::Full`]
    /// only): the observer's error and the drift as the metrics judged them, whether the
    /// filter met every constraint in `commands[i]`, and whether the agent is stalled.
    ///
    /// [`Detail::Full`]: super::Detail::Full
    pub(super) fn examine_assumptions(&mut self, t: f64, commands: &[AgentCommand]) {
        for (i, c) in commands.iter().enumerate() {
            let [observer, drift] = self.metrics.breaching(i);
            let infeasible = c
                .safety
                .infeasible
                .then(|| (c.safety.closest.unwrap_or(i), c.safety.min_barrier));
            let now = [
                observer.map(|v| (i, v)),
                drift.map(|v| (i, v)),
                infeasible,
                self.metrics.stalled(i).map(|v| (i, v)),
            ];
            for (k, (&(broke, held), state)) in KINDS.iter().zip(now).enumerate() {
                if state.is_some() == self.broken[i][k] {
                    continue;
                }
                self.broken[i][k] = state.is_some();
                let (other, value) = state.unwrap_or((i, f64::NAN));
                // The pair's geometry when the other is a vessel; own alone for an obstacle.
                let seen = if other < self.states.len() { other } else { i };
                let r = self.rings.judge(&self.states[i], &self.states[seen]);
                let kind = if state.is_some() { broke } else { held };
                let mut event = Event::new(kind, t, (i, other), &r, f64::NAN);
                event.value = value;
                if seen == i {
                    // No pair to judge: `events.csv` leaves its geometry empty.
                    event.range = f64::NAN;
                }
                self.events.push(event);
            }
        }
    }
}
