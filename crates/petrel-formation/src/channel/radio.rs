//! The radio: `RadioChannel`, its senders' side (broadcast rings of packets) and each
//! link's state (the Gilbert–Elliott chain drawn a run at a time, the jitter of each packet).

use super::{ChannelError, ChannelParams, MAX_IN_FLIGHT, READ_GAP};
use crate::AgentMeasurement;
use crate::stages::{ChannelStats, NeighbourChannel, NeighbourView};
use petrel_core::Vec2;
use petrel_core::rng::{keyed_hash, keyed_uniform, keyed_uniform_after};
use std::sync::{Mutex, MutexGuard, PoisonError};

/// One broadcast: the sender's state and when it was sent.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Packet {
    sent: f64,
    position: Vec2,
    velocity: Vec2,
    heading: f64,
}

impl Packet {
    fn of(t: f64, m: &AgentMeasurement) -> Self {
        Self {
            sent: t,
            position: m.position,
            velocity: m.velocity,
            heading: m.heading,
        }
    }
}

/// What a receiver knows of one sender.
#[derive(Debug, Clone, Copy)]
struct Link {
    sender: usize,
    /// (seed, receiver, sender) hashed once for the loss and the jitter draws; a draw then
    /// hashes in the run's first packet (loss) or the packet (jitter).
    loss_key: u64,
    jitter_key: u64,
    /// The next packet whose fate is not yet known.
    next: u64,
    /// The Gilbert–Elliott chain's state for the packets from `next` up to `flip`.
    bad: bool,
    /// The first packet of the chain's next run (the other state).
    flip: u64,
    /// With jitter, bit b: packet `next − 1 − b` was delivered and is not yet in use (in
    /// flight, or arrived after a newer one). Without, packets are known only once the
    /// latency has let them through, and the newest delivered is in use at once.
    pending: u128,
    /// The newest packet in use, and its number.
    held: Packet,
    held_seq: u64,
    /// The step it was last brought up to date at: a second read in a step has nothing new.
    read_at: u64,
}

/// Draw salts: which random quantity a key is for.
const LOSS: u64 = 1;

const JITTER: u64 = 2;

const START: u64 = 3;

/// The radio channel of a team.
#[derive(Debug)]
pub struct RadioChannel {
    radio: Radio,
    /// Every receiver's side, each behind its own lock: a receiver's links change only when
    /// it reads them, so the step's threads read different receivers at once.
    receivers: Vec<Mutex<Receiver>>,
}

impl Clone for RadioChannel {
    fn clone(&self) -> Self {
        Self {
            radio: self.radio.clone(),
            receivers: (0..self.receivers.len())
                .map(|r| Mutex::new(self.receiver(r).clone()))
                .collect(),
        }
    }
}

/// One receiver's side of the channel: its links and what it has read. Alone on its cache
/// lines, so that threads reading for neighbouring receivers do not slow each other down.
#[derive(Debug, Clone, Default)]
#[repr(align(128))]
struct Receiver {
    /// Its links, sorted by sender.
    links: Vec<Link>,
    /// The index of the link found last: readers go through a receiver's senders in order,
    /// so the next one is usually the one after it.
    last_found: Option<usize>,
    /// The packets of its links and the views it was served.
    stats: ChannelStats,
}

/// The senders' side of the channel, the clock and the counts: all but the links.
#[derive(Debug, Clone)]
struct Radio {
    params: ChannelParams,
    /// ln of the loss chain's probability of staying in its (good, bad) state from one
    /// packet to the next: a run's length is geometric in it.
    ln_stay: [f64; 2],
    /// Between broadcasts (s); the control period when `rate_hz` is 0.
    period: f64,
    /// Packets kept per sender: every one that may still be in flight, and [`READ_GAP`]
    /// more.
    depth: usize,
    /// Slots of the history ring: `depth` rounded up to a power of two, so that a packet's
    /// slot is a mask, not a division.
    ring: usize,
    /// The agents.
    agents: usize,
    /// The last `ring` packets of every sender, slot-major: packet s of sender j at
    /// `(s % ring) · agents + j`. The senders broadcast at one rate, so the packets read
    /// within a step sit together rather than one sender's history apart.
    history: Vec<Packet>,
    /// Each sender's packets sent so far.
    sent: Vec<u64>,
    /// Each sender's packets that the fixed latency has let through by now: packet s may
    /// have arrived only if s < `due[sender]` (the jitter may hold it longer).
    due: Vec<u64>,
    /// When each sender next broadcasts (s).
    next_send: Vec<f64>,
    /// Each agent's first state: known to all before any packet (the mission's plan).
    first: Vec<Packet>,
    /// Each agent's true position now (for the range).
    now_position: Vec<Vec2>,
    now: f64,
    /// Steps so far.
    step: u64,
}

impl RadioChannel {
    /// A channel among `agents` agents stepped every `control_period` seconds.
    ///
    /// # Errors
    /// A parameter out of range, or a window of more than [`MAX_IN_FLIGHT`] packets.
    pub fn new(
        params: ChannelParams,
        agents: usize,
        control_period: f64,
    ) -> Result<Self, ChannelError> {
        params.validate()?;
        if !(control_period > 0.0 && control_period.is_finite()) {
            return Err(ChannelError::Invalid {
                field: "control_period",
                value: control_period,
                expected: "must be positive and finite",
            });
        }
        let period = if params.rate_hz > 0.0 {
            (1.0 / params.rate_hz).max(control_period)
        } else {
            control_period
        };
        let delay = params.latency_s + params.jitter_s;
        // Packets sent within the delay, rounded up, plus the one being sent.
        // In floating point: a huge delay must not overflow the count (the fuzzer's 1e308 s).
        let in_flight = (delay / period * (1.0 + 1e-9)).ceil() + 1.0;
        if in_flight > MAX_IN_FLIGHT as f64 {
            return Err(ChannelError::InFlight {
                delay,
                rate: 1.0 / period,
                packets: in_flight as usize,
            });
        }
        let in_flight = in_flight as usize;
        let depth = in_flight + READ_GAP;
        let ring = depth.next_power_of_two();
        let blank = Packet {
            sent: 0.0,
            position: Vec2::zeros(),
            velocity: Vec2::zeros(),
            heading: 0.0,
        };
        let radio = Radio {
            ln_stay: {
                let (to_bad, to_good) = params.transitions();
                [(1.0 - to_bad).ln(), (1.0 - to_good).ln()]
            },
            params,
            period,
            depth,
            ring,
            agents,
            history: vec![blank; agents * ring],
            sent: vec![0; agents],
            due: vec![1; agents],
            next_send: vec![f64::NAN; agents],
            first: vec![blank; agents],
            now_position: vec![Vec2::zeros(); agents],
            now: f64::NAN,
            step: 0,
        };
        Ok(Self {
            radio,
            receivers: (0..agents).map(|_| Mutex::default()).collect(),
        })
    }

    /// The parameters.
    pub fn params(&self) -> &ChannelParams {
        &self.radio.params
    }

    /// The time between one agent's broadcasts (s).
    pub fn period(&self) -> f64 {
        self.radio.period
    }

    /// Receiver `r`'s side. A thread that panicked while holding it left it between two
    /// whole updates of one link, which the next read completes.
    fn receiver(&self, r: usize) -> MutexGuard<'_, Receiver> {
        self.receivers[r]
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
    }
}

impl Receiver {
    /// The link from `sender`, made on first use by `radio` (the state from the plan, the
    /// chain in its long-run distribution).
    fn link(&mut self, radio: &Radio, receiver: usize, sender: usize) -> usize {
        let next = self.last_found.map_or(0, |k| k + 1);
        if self.links.get(next).is_some_and(|l| l.sender == sender) {
            self.last_found = Some(next);
            return next;
        }
        let k = self.find_or_make(radio, receiver, sender);
        self.last_found = Some(k);
        k
    }

    // Out of line: the link after the last one found is the usual case.
    #[cold]
    fn find_or_make(&mut self, radio: &Radio, receiver: usize, sender: usize) -> usize {
        match self.links.binary_search_by_key(&sender, |l| l.sender) {
            Ok(k) => k,
            Err(k) => {
                self.links.insert(k, radio.new_link(receiver, sender));
                k
            }
        }
    }
}

impl Radio {
    fn slot(&self, sender: usize, seq: u64) -> usize {
        (seq as usize & (self.ring - 1)) * self.agents + sender
    }

    fn packet(&self, sender: usize, seq: u64) -> &Packet {
        &self.history[self.slot(sender, seq)]
    }

    /// When packet `seq` of `sender` arrives, its jitter drawn from `jitter_key`, the hash
    /// of (seed ^ JITTER, receiver, sender).
    fn arrival(&self, jitter_key: u64, sender: usize, seq: u64) -> f64 {
        let p = &self.params;
        let jitter = if p.jitter_s > 0.0 {
            p.jitter_s * keyed_uniform_after(jitter_key, seq)
        } else {
            0.0
        };
        self.packet(sender, seq).sent + p.latency_s + jitter
    }

    /// Whether the packet has arrived by now (within a millionth of a period: rounding of t).
    fn arrived(&self, jitter_key: u64, sender: usize, seq: u64) -> bool {
        self.arrival(jitter_key, sender, seq) <= self.now + 1e-6 * self.period
    }

    fn in_range(&self, a: usize, b: usize) -> bool {
        let r = self.params.range_m;
        r == f64::INFINITY || (self.now_position[a] - self.now_position[b]).norm_squared() <= r * r
    }

    /// A new link from `sender` to `receiver`: the state from the plan, the chain in its
    /// long-run distribution from the oldest packet still kept.
    fn new_link(&self, receiver: usize, sender: usize) -> Link {
        let (r, s) = (receiver as u64, sender as u64);
        let loss_key = keyed_hash(self.params.seed ^ LOSS, &[r, s]);
        let bad = keyed_uniform(self.params.seed ^ START, [r, s, 0]) < self.params.loss;
        let next = self.oldest(sender);
        Link {
            sender,
            loss_key,
            jitter_key: keyed_hash(self.params.seed ^ JITTER, &[r, s]),
            next,
            bad,
            // The chain is memoryless: the rest of the run it is in is as long as a new one.
            flip: next.saturating_add(self.run_length(loss_key, next, bad)),
            pending: 0,
            held: self.first[sender],
            held_seq: 0,
            read_at: u64::MAX,
        }
    }

    /// The length of the loss chain's run that starts at packet `start` in state `bad`:
    /// geometric, 1 + ⌊ln U / ln(stay)⌋ for U uniform in (0, 1].
    fn run_length(&self, loss_key: u64, start: u64, bad: bool) -> u64 {
        let ln_stay = self.ln_stay[usize::from(bad)];
        if ln_stay == 0.0 {
            // A state the chain never leaves (no loss at all).
            return u64::MAX;
        }
        let u = 1.0 - keyed_uniform_after(loss_key, start);
        // ln_stay = −∞ (a state always left) gives 1; `as` saturates a huge quotient.
        ((u.ln() / ln_stay) as u64).saturating_add(1)
    }

    /// Decides the fates of packets `link.next..until`, a run of the loss chain at a time:
    /// none is delivered unless the link is `up`. Counts them, keeps the delivered ones
    /// pending when there is jitter, and returns the newest delivered.
    fn decide(
        &self,
        link: &mut Link,
        until: u64,
        up: bool,
        stats: &mut ChannelStats,
    ) -> Option<u64> {
        let mut newest = None;
        while link.next < until {
            let end = link.flip.min(until);
            let count = end - link.next;
            let delivered = up && !link.bad;
            stats.packets += count;
            if delivered {
                stats.delivered += count;
                newest = Some(end - 1);
            }
            if self.params.jitter_s > 0.0 {
                let ones = if count >= 128 {
                    u128::MAX
                } else {
                    (1u128 << count) - 1
                };
                let shifted = u32::try_from(count)
                    .ok()
                    .and_then(|c| link.pending.checked_shl(c))
                    .unwrap_or(0);
                link.pending = if delivered { shifted | ones } else { shifted };
            }
            link.next = end;
            if end == link.flip {
                link.bad = !link.bad;
                link.flip = end.saturating_add(self.run_length(link.loss_key, end, link.bad));
            }
        }
        newest
    }

    /// Decides the fate of every packet `sender` has sent since the link was last read, and
    /// puts the newest one that has arrived in use.
    fn advance(&self, receiver: usize, link: &mut Link, stats: &mut ChannelStats) {
        let jitter = self.params.jitter_s > 0.0;
        // Without jitter a packet has arrived exactly when the latency has let it through;
        // with it, any packet sent may have.
        let until = if jitter {
            self.sent[link.sender]
        } else {
            self.due[link.sender]
        };
        if link.next < until {
            let up = self.in_range(receiver, link.sender);
            let newest = self.decide(link, until, up, stats);
            // Unread for longer than the history, the newest may be gone.
            let kept = |&seq: &u64| !jitter && seq >= self.oldest(link.sender);
            if let Some(seq) = newest.filter(kept) {
                link.held = *self.packet(link.sender, seq);
                link.held_seq = seq;
            }
        }
        if jitter {
            self.newest_arrived(link);
        }
        link.read_at = self.step;
    }

    /// With jitter: puts in use the newest delivered packet that has arrived, among those
    /// the latency has let through, newest first.
    fn newest_arrived(&self, link: &mut Link) {
        let top = self.due[link.sender];
        if top <= link.held_seq + 1 {
            return;
        }
        let skip = link.next - top;
        let mut candidates = link.pending.checked_shr(skip as u32).unwrap_or(0);
        while candidates != 0 {
            let b = u64::from(candidates.trailing_zeros()) + skip;
            let seq = link.next - 1 - b;
            if seq <= link.held_seq || b >= self.depth as u64 {
                break;
            }
            if self.arrived(link.jitter_key, link.sender, seq) {
                link.held = *self.packet(link.sender, seq);
                link.held_seq = seq;
                // Older packets can no longer be used.
                link.pending &= (1u128 << b) - 1;
                break;
            }
            candidates &= candidates - 1;
        }
    }

    /// The oldest packet of `sender` still in its history (packet 0, the plan, is never in
    /// it).
    fn oldest(&self, sender: usize) -> u64 {
        self.sent[sender].saturating_sub(self.depth as u64).max(1)
    }

    /// Own state as the law uses it with `self_delay`: the newest own packet the latency and
    /// the jitter have let through (none is lost).
    fn own_delayed(&self, agent: usize) -> Packet {
        let key = keyed_hash(self.params.seed ^ JITTER, &[agent as u64, agent as u64]);
        (self.oldest(agent)..self.due[agent])
            .rev()
            .find(|&seq| self.arrived(key, agent, seq))
            .map_or(self.first[agent], |seq| *self.packet(agent, seq))
    }

    fn view_of(&self, sender: usize, held: &Packet) -> NeighbourView {
        let age = (self.now - held.sent).max(0.0);
        let extrapolate = self.params.extrapolate && age > 0.0;
        NeighbourView {
            agent: sender,
            position: if extrapolate {
                held.position + held.velocity * age
            } else {
                held.position
            },
            velocity: held.velocity,
            heading: held.heading,
            age,
            extrapolated: extrapolate,
        }
    }
}

impl Radio {
    /// Every agent's broadcast of the step at `t` (s), if it sends one now.
    fn send(&mut self, t: f64, measurements: &[AgentMeasurement]) {
        let first = self.now.is_nan();
        self.now = t;
        self.step += 1;
        for (j, m) in measurements.iter().enumerate() {
            self.now_position[j] = m.position;
            if first {
                self.first[j] = Packet::of(t, m);
                // Unsynchronised radios: each starts at its own phase of the period.
                let phase = if self.params.rate_hz > 0.0 {
                    keyed_uniform(self.params.seed ^ START, [j as u64, u64::MAX, 1])
                } else {
                    0.0
                };
                self.next_send[j] = t + phase * self.period;
                // Packet 0 is the plan, known to all.
                self.sent[j] = 1;
            }
            // Within a thousandth of a period counts as on time (rounding of t).
            if t >= self.next_send[j] - 1e-3 * self.period {
                let seq = self.sent[j];
                let slot = self.slot(j, seq);
                self.history[slot] = Packet::of(t, m);
                self.sent[j] += 1;
                self.next_send[j] += self.period;
                // A period shorter than the control step still sends one packet a step.
                if self.next_send[j] <= t {
                    self.next_send[j] = t + self.period;
                }
            }
            let tolerance = 1e-6 * self.period;
            while self.due[j] < self.sent[j]
                && self.packet(j, self.due[j]).sent + self.params.latency_s <= t + tolerance
            {
                self.due[j] += 1;
            }
        }
    }
}

impl NeighbourChannel for RadioChannel {
    fn is_ideal(&self) -> bool {
        self.radio.params.is_ideal()
    }

    fn broadcast(&mut self, t: f64, measurements: &[AgentMeasurement]) {
        self.radio.send(t, measurements);
    }

    #[inline]
    fn view(&self, receiver: usize, sender: usize, truth: &AgentMeasurement) -> NeighbourView {
        let radio = &self.radio;
        if receiver == sender {
            let own = if radio.params.self_delay {
                radio.own_delayed(receiver)
            } else {
                Packet::of(radio.now, truth)
            };
            return radio.view_of(sender, &own);
        }
        let mut side = self.receiver(receiver);
        let k = side.link(radio, receiver, sender);
        let Receiver { links, stats, .. } = &mut *side;
        let link = &mut links[k];
        if link.read_at != radio.step {
            radio.advance(receiver, link, stats);
        }
        let view = radio.view_of(sender, &link.held);
        stats.views += 1;
        stats.age_sum += view.age;
        view
    }

    fn linked(&self, receiver: usize, sender: usize) -> bool {
        self.radio.in_range(receiver, sender)
    }

    fn stats(&self) -> Option<ChannelStats> {
        // Summed in receiver order: the same whatever the threads.
        let mut total = ChannelStats::default();
        for r in 0..self.receivers.len() {
            let s = self.receiver(r).stats;
            total.packets += s.packets;
            total.delivered += s.delivered;
            total.views += s.views;
            total.age_sum += s.age_sum;
        }
        Some(total)
    }
}
