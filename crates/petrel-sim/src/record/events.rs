//! What the event log records: a change of ring or situation, a contact's start and end, a
//! link's coming and going.

use petrel_apf::{Encounter, Ring, Role, Situation, Zone};

/// What an [`Event`] records.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EventKind {
    /// A change of ring or situation in an ordered pair.
    Encounter,
    /// The pair's hulls came to touch (clearance ≤ 0): a contact episode begins.
    HullContact,
    /// The pair's hulls are apart again: the episode ends.
    HullClear,
    /// A USV's hull came to touch an obstacle (the other is the obstacle).
    ObstacleContact,
    /// It is clear of the obstacle again.
    ObstacleClear,
    /// A link of the graph went out of the radio's range (own < other).
    LinkDown,
    /// It is within range again.
    LinkUp,
    /// No path of links within range leads from the leader to own (other = own).
    LeaderLost,
    /// A path leads to it again.
    LeaderRegained,
    /// The graph switched to one without this link (own < other).
    LinkRemoved,
    /// The graph switched to one with this link.
    LinkAdded,
    /// The observer's error F − F̂ left `estimate_error` on an axis (other = own; the value
    /// is the error, m/s²): assumption 3 of `docs/safety.md` broke.
    ObserverErrorBreach,
    /// It is within the bound again.
    ObserverErrorWithin,
    /// The drift ‖F‖ left the budget braking leaves for it (other = own; the value is ‖F‖,
    /// m/s²): assumption 2 broke.
    DriftBreach,
    /// It is within the budget again.
    DriftWithin,
    /// The safety filter could not meet every constraint (other = the pair of its smallest
    /// barrier; the value is that barrier, m/s): assumption 1 broke.
    Infeasible,
    /// Its constraints can all be met again.
    Feasible,
    /// The agent stalled: beyond the slot tolerance, it has made no progress toward its slot
    /// for 5 s (other = own; the value is its distance to the slot, m).
    Stall,
    /// It made progress again, or arrived.
    Progress,
}

impl EventKind {
    /// The name in `events.csv`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Encounter => "encounter",
            Self::HullContact => "hull_contact",
            Self::HullClear => "hull_clear",
            Self::ObstacleContact => "obstacle_contact",
            Self::ObstacleClear => "obstacle_clear",
            Self::LinkDown => "link_down",
            Self::LinkUp => "link_up",
            Self::LeaderLost => "leader_lost",
            Self::LeaderRegained => "leader_regained",
            Self::LinkRemoved => "link_removed",
            Self::LinkAdded => "link_added",
            Self::ObserverErrorBreach => "observer_error_breach",
            Self::ObserverErrorWithin => "observer_error_within",
            Self::DriftBreach => "drift_breach",
            Self::DriftWithin => "drift_within",
            Self::Infeasible => "infeasible",
            Self::Feasible => "feasible",
            Self::Stall => "stall",
            Self::Progress => "progress",
        }
    }
}

/// A change the event log records: of an encounter's ring or situation (an ordered pair of
/// vessels), of hull contact (own < other), of a USV's contact with an obstacle (the other),
/// or of a link of the graph or the leader's reach ([`EventKind`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Event {
    /// What changed.
    pub kind: EventKind,
    /// Time (s).
    pub t: f64,
    /// Own vessel (agent index).
    pub own: usize,
    /// Other vessel (agent index).
    pub other: usize,
    /// Range (m; NaN for an event of one agent alone, which has no pair).
    pub range: f64,
    /// Clearance between the two hulls (m; ≤ 0 when touching).
    pub clearance: f64,
    /// Zone of the other vessel.
    pub zone: Zone,
    /// Ring.
    pub ring: Ring,
    /// Own role.
    pub role: Role,
    /// Named situation.
    pub situation: Situation,
    /// What a broken assumption measured ([`EventKind`] says what; NaN for other events).
    pub value: f64,
}

impl Event {
    /// The event of `kind` with the `encounter` and hull `clearance` (m), for own
    /// vessel `own` and the other `other` at time `t`.
    pub(super) fn new(
        kind: EventKind,
        t: f64,
        (own, other): (usize, usize),
        encounter: &Encounter,
        clearance: f64,
    ) -> Self {
        Self {
            kind,
            t,
            own,
            other,
            range: encounter.geometry.range,
            clearance,
            zone: encounter.zone,
            ring: encounter.ring,
            role: encounter.role,
            situation: encounter.situation,
            value: f64::NAN,
        }
    }
}
