//! A pair's situation held from the onset of its encounter to its end.
//!
//! Classified afresh at every instant, an encounter's situation changes as the vessels act on
//! it: two vessels meeting head-on that both turn to starboard soon see each other on the
//! port bow, and the instantaneous classification calls them both stand-on in a crossing.
//! COLREGs assign the duties once, when risk of collision arises, and they hold until the
//! vessels are past and clear (Rule 8(d)). [`HeldSituation`] does the same for one ordered
//! pair: the situation is classified when the pair first closes, and kept while it keeps
//! closing or has been opening for less than [`RELEASE_S`].

use crate::{Role, Situation};

/// How long (s) a pair must open without a break before its encounter ends: past the closest
/// point of approach and clear. Default 2.
pub const RELEASE_S: f64 = 2.0;

impl Situation {
    /// Own duty in the situation: give way (head-on, crossing with the other to starboard,
    /// overtaking) or stand on; none when there is no risk of collision.
    pub fn role(self) -> Option<Role> {
        match self {
            Self::None => None,
            Self::HeadOn | Self::CrossingGiveWay | Self::Overtaking => Some(Role::GiveWay),
            Self::CrossingStandOn | Self::BeingOvertaken => Some(Role::StandOn),
        }
    }
}

/// One ordered pair's situation as held since its encounter began ([`Situation::None`] when
/// there is none).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeldSituation {
    situation: Situation,
    /// How long the pair has been opening without a break (s).
    opening: f64,
}

impl Default for HeldSituation {
    fn default() -> Self {
        Self {
            situation: Situation::None,
            opening: 0.0,
        }
    }
}

impl HeldSituation {
    /// The situation held now.
    pub fn situation(&self) -> Situation {
        self.situation
    }

    /// Advances the pair by `dt` (s): `closing` whether the range shrinks now, and
    /// `classify` the situation at this instant, asked only at an encounter's onset. Returns
    /// the situation held.
    pub fn update(
        &mut self,
        closing: bool,
        dt: f64,
        classify: impl FnOnce() -> Situation,
    ) -> Situation {
        if closing {
            self.opening = 0.0;
            if self.situation == Situation::None {
                self.situation = classify();
            }
        } else if self.situation != Situation::None {
            self.opening += dt;
            if self.opening >= RELEASE_S {
                *self = Self::default();
            }
        }
        self.situation
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_onset_situation_holds_until_the_pair_has_opened_for_the_release_time() {
        let mut held = HeldSituation::default();
        let dt = 0.01;
        assert_eq!(
            held.update(false, dt, || Situation::HeadOn),
            Situation::None
        );
        assert_eq!(
            held.update(true, dt, || Situation::HeadOn),
            Situation::HeadOn
        );
        // Asked again while the encounter lasts, the classification is not consulted.
        for _ in 0..500 {
            assert_eq!(held.update(true, dt, || unreachable!()), Situation::HeadOn);
        }
        // Opening for less than the release time, then closing again: the same encounter.
        for _ in 0..150 {
            held.update(false, dt, || unreachable!());
        }
        assert_eq!(held.update(true, dt, || unreachable!()), Situation::HeadOn);
        let released = (1..1000u16)
            .find(|_| held.update(false, dt, || unreachable!()) == Situation::None)
            .unwrap();
        assert!(
            (f64::from(released) * dt - RELEASE_S).abs() <= dt,
            "{released}"
        );
        // A new encounter is classified anew.
        assert_eq!(
            held.update(true, dt, || Situation::CrossingStandOn),
            Situation::CrossingStandOn
        );
        assert_eq!(held.situation().role(), Some(Role::StandOn));
    }

    #[test]
    fn duties_follow_the_rules() {
        use Situation::*;
        for (s, role) in [
            (None, Option::None),
            (HeadOn, Some(Role::GiveWay)),
            (CrossingGiveWay, Some(Role::GiveWay)),
            (Overtaking, Some(Role::GiveWay)),
            (CrossingStandOn, Some(Role::StandOn)),
            (BeingOvertaken, Some(Role::StandOn)),
        ] {
            assert_eq!(s.role(), role, "{s:?}");
        }
    }
}
