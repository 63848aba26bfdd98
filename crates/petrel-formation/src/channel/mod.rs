//! A radio between the agents, as the neighbour-channel stage: each agent broadcasts its state
//! at a rate, every link loses packets in bursts (a Gilbert–Elliott chain), delivers the rest
//! late (a fixed latency plus uniform jitter) and only while the two are within range. A
//! receiver uses the newest state it has received, held or extrapolated at constant velocity,
//! and knows its age (`docs/communication.md`).
//!
//! The loss chain is drawn a run at a time: each run's length is geometric, keyed by
//! (receiver, sender, the run's first packet) through [`petrel_core::rng::keyed_uniform`],
//! and so are the jitters by packet, so a link's history does not depend on when or how
//! often it is read, and a read costs one draw per run of packets rather than one per packet.
//! Links are kept per receiver, sorted by sender, each receiver's behind a lock of its own so
//! that the step's threads read different receivers at once, and made when first read: a
//! step allocates only when a pair talks for the first time.

mod radio;

pub use radio::RadioChannel;

/// How many packets may be in flight on a link at once: `(latency + jitter) × rate` must
/// stay below it.
pub const MAX_IN_FLIGHT: usize = 120;

/// How many packets apart a link may be read and still tell the same story as one read at
/// every packet: the history keeps this many beyond those in flight. A link left unread for
/// longer decides the same fates, but may have missed a state that arrived and has left
/// the history since; it then holds an older one.
pub const READ_GAP: usize = 8;

/// The channel's parameters. Defaults: the ideal channel.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
pub struct ChannelParams {
    /// Broadcasts per second of each agent (Hz); 0 broadcasts at every control step.
    /// Default 0.
    pub rate_hz: f64,
    /// Fixed delay of every packet (s). Default 0.
    pub latency_s: f64,
    /// Extra delay of each packet, uniform in [0, jitter] (s); packets may then arrive out of
    /// order, and the newest one sent wins. Default 0.
    pub jitter_s: f64,
    /// Long-run fraction of a link's packets lost, in [0, 1). Default 0.
    pub loss: f64,
    /// Mean length of a run of lost packets (packets): a Gilbert–Elliott chain that loses
    /// every packet in its bad state, leaving it with probability 1/burst. 0 makes losses
    /// independent (Bernoulli, whose mean run is 1/(1 − loss)). Default 0.
    pub burst: f64,
    /// Distance beyond which a link carries nothing (m): the graph switches as the vessels
    /// move. Default ∞.
    pub range_m: f64,
    /// Whether a receiver moves a held state on at its velocity over its age. Default false.
    pub extrapolate: bool,
    /// Whether an agent uses its own state at the latency too, as a law computed where the
    /// packets meet would (a ground station), or one that aligns time stamps: the delayed
    /// consensus that the delay margin of `petrel check` is about. Default false: own state
    /// is current.
    pub self_delay: bool,
    /// Seed of the loss and jitter draws. Default 1.
    pub seed: u64,
}

impl Default for ChannelParams {
    fn default() -> Self {
        Self {
            rate_hz: 0.0,
            latency_s: 0.0,
            jitter_s: 0.0,
            loss: 0.0,
            burst: 0.0,
            range_m: f64::INFINITY,
            extrapolate: false,
            self_delay: false,
            seed: 1,
        }
    }
}

/// A channel parameter out of its range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ChannelError {
    /// A parameter outside its range.
    #[error("{field} = {value}: {expected}")]
    Invalid {
        /// The parameter.
        field: &'static str,
        /// Its value.
        value: f64,
        /// What it must be.
        expected: &'static str,
    },
    /// Too many packets in flight for the link's window.
    #[error(
        "latency_s + jitter_s = {delay} s at {rate} packets/s puts {packets} packets in flight, \
         more than {MAX_IN_FLIGHT}: lower rate_hz"
    )]
    InFlight {
        /// latency + jitter (s).
        delay: f64,
        /// Packets per second.
        rate: f64,
        /// Packets in flight.
        packets: usize,
    },
}

impl ChannelError {
    /// The parameter at fault.
    pub fn field(&self) -> &'static str {
        match self {
            Self::Invalid { field, .. } => field,
            Self::InFlight { .. } => "latency_s",
        }
    }
}

impl ChannelParams {
    /// Checks every parameter.
    ///
    /// # Errors
    /// The first one out of range, by name.
    pub fn validate(&self) -> Result<(), ChannelError> {
        let invalid = |field, value, expected| {
            Err(ChannelError::Invalid {
                field,
                value,
                expected,
            })
        };
        for (field, value) in [
            ("rate_hz", self.rate_hz),
            ("latency_s", self.latency_s),
            ("jitter_s", self.jitter_s),
        ] {
            if !(value >= 0.0 && value.is_finite()) {
                return invalid(field, value, "must be finite and not negative");
            }
        }
        if !(0.0..1.0).contains(&self.loss) {
            return invalid("loss", self.loss, "must lie in [0, 1)");
        }
        let shortest = (self.loss / (1.0 - self.loss)).max(1.0);
        if !(self.burst == 0.0 || (self.burst >= shortest && self.burst.is_finite())) {
            return invalid(
                "burst",
                self.burst,
                "must be 0 (independent losses) or at least max(1, loss/(1 − loss)) packets",
            );
        }
        if self.range_m.is_nan() || self.range_m <= 0.0 {
            return invalid("range_m", self.range_m, "must be positive (∞ for no limit)");
        }
        Ok(())
    }

    /// Whether the channel is ideal: every state arrives at once, from any distance.
    pub fn is_ideal(&self) -> bool {
        self.rate_hz == 0.0
            && self.latency_s == 0.0
            && self.jitter_s == 0.0
            && self.loss == 0.0
            && self.range_m == f64::INFINITY
    }

    /// The Gilbert–Elliott chain's probabilities (good → bad, bad → good) per packet.
    fn transitions(&self) -> (f64, f64) {
        if self.burst == 0.0 {
            (self.loss, 1.0 - self.loss)
        } else {
            let leave = 1.0 / self.burst;
            (self.loss * leave / (1.0 - self.loss), leave)
        }
    }
}
