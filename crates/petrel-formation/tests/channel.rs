//! The radio channel against its own parameters: the delivered fraction and burst lengths
//! of the loss chain, latency and jitter, extrapolation, range, and that a link's history
//! does not depend on how often it is read.

use petrel_core::{Mat2, Vec2};
use petrel_formation::{AgentMeasurement, ChannelParams, NeighbourChannel, RadioChannel};

const DT: f64 = 0.01;

fn agent(position: Vec2, velocity: Vec2) -> AgentMeasurement {
    AgentMeasurement {
        position,
        velocity,
        heading: 0.0,
        yaw_rate: 0.0,
        input_matrix: Mat2::identity(),
        altitude: None,
    }
}

/// Two agents, agent 1 moving at 1 m/s along x from the origin, agent 0 still at `gap`.
fn pair(t: f64, gap: f64) -> [AgentMeasurement; 2] {
    [
        agent(Vec2::new(gap, 0.0), Vec2::zeros()),
        agent(Vec2::new(t, 0.0), Vec2::new(1.0, 0.0)),
    ]
}

/// Agent 0's view of agent 1 at each of `steps` control steps: (age, x).
fn ages(params: ChannelParams, steps: usize) -> Vec<(f64, f64)> {
    let mut channel = RadioChannel::new(params, 2, DT).unwrap();
    (0..steps)
        .map(|k| {
            let t = k as f64 * DT;
            let m = pair(t, 1.0);
            channel.broadcast(t, &m);
            let v = channel.view(0, 1, &m[1]);
            (v.age, v.position.x)
        })
        .collect()
}

/// Lengths of the runs of steps whose newest packet was lost (latency 0: a delivered packet
/// is seen at age 0).
fn loss_runs(views: &[(f64, f64)]) -> Vec<usize> {
    let mut runs = Vec::new();
    let mut run = 0;
    for &(age, _) in &views[1..] {
        if age > 1e-9 {
            run += 1;
        } else if run > 0 {
            runs.push(run);
            run = 0;
        }
    }
    runs
}

#[test]
fn the_delivered_fraction_is_one_minus_the_loss() {
    for (loss, burst) in [(0.1, 0.0), (0.3, 0.0), (0.5, 0.0), (0.3, 5.0), (0.1, 2.0)] {
        let params = ChannelParams {
            loss,
            burst,
            seed: 11,
            ..ChannelParams::default()
        };
        let mut channel = RadioChannel::new(params, 2, DT).unwrap();
        for k in 0..100_000 {
            let t = f64::from(k) * DT;
            let m = pair(t, 1.0);
            channel.broadcast(t, &m);
            channel.view(0, 1, &m[1]);
        }
        let delivered = channel.stats().unwrap().delivered_fraction();
        assert!(
            (delivered - (1.0 - loss)).abs() <= 0.02,
            "loss {loss}, burst {burst}: delivered {delivered}"
        );
    }
}

#[test]
fn loss_bursts_have_the_configured_mean_length() {
    for (loss, burst, expected) in [
        (0.3, 4.0, 4.0),
        (0.2, 10.0, 10.0),
        // Independent losses: runs are geometric with mean 1/(1 − loss).
        (0.3, 0.0, 1.0 / 0.7),
    ] {
        let params = ChannelParams {
            loss,
            burst,
            seed: 5,
            ..ChannelParams::default()
        };
        let runs = loss_runs(&ages(params, 200_000));
        let mean = runs.iter().sum::<usize>() as f64 / runs.len() as f64;
        assert!(
            (mean - expected).abs() <= 0.1 * expected,
            "loss {loss}, burst {burst}: mean run {mean} over {} runs",
            runs.len()
        );
    }
}

#[test]
fn a_late_packet_is_the_senders_state_when_it_was_sent() {
    let params = ChannelParams {
        latency_s: 0.2,
        ..ChannelParams::default()
    };
    let views = ages(params, 300);
    // Before any packet arrives the receiver knows the plan: the state at t = 0.
    assert!(
        (views[10].0 - 0.1).abs() < 1e-12 && views[10].1 == 0.0,
        "{:?}",
        views[10]
    );
    for (k, &(age, x)) in views.iter().enumerate().skip(20) {
        let t = k as f64 * DT;
        assert!((age - 0.2).abs() < 1e-9, "step {k}: age {age}");
        assert!((x - (t - 0.2)).abs() < 1e-9, "step {k}: x {x}");
    }
}

#[test]
fn jitter_spreads_the_age_and_the_newest_sent_wins() {
    let params = ChannelParams {
        latency_s: 0.1,
        jitter_s: 0.05,
        seed: 3,
        ..ChannelParams::default()
    };
    let views = ages(params, 2000);
    let (lo, hi) = views[100..]
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(lo, hi), &(a, _)| {
            (lo.min(a), hi.max(a))
        });
    assert!(
        lo >= 0.1 - 1e-9 && hi <= 0.15 + DT + 1e-9,
        "ages in [{lo}, {hi}]"
    );
    assert!(hi - lo > 0.03, "jitter spreads the ages: [{lo}, {hi}]");
    // The state in use never goes back in time.
    assert!(views.windows(2).all(|w| w[1].1 >= w[0].1));
}

#[test]
fn extrapolation_at_constant_velocity_is_exact_for_a_constant_velocity() {
    let params = ChannelParams {
        latency_s: 0.3,
        loss: 0.4,
        burst: 3.0,
        extrapolate: true,
        ..ChannelParams::default()
    };
    for (k, &(age, x)) in ages(params, 1000).iter().enumerate() {
        let t = k as f64 * DT;
        assert!(age >= 0.0);
        assert!((x - t).abs() < 1e-9, "step {k}: x {x} at t {t}");
    }
}

#[test]
fn out_of_range_the_link_is_down_and_the_state_ages() {
    let params = ChannelParams {
        range_m: 5.0,
        ..ChannelParams::default()
    };
    let mut channel = RadioChannel::new(params, 2, DT).unwrap();
    let mut last = (0.0, true);
    for k in 0..1000 {
        let t = f64::from(k) * DT;
        // Agent 1 runs away from agent 0 at the origin: out of range after 5 s.
        let m = pair(t, 0.0);
        channel.broadcast(t, &m);
        let v = channel.view(0, 1, &m[1]);
        last = (v.age, channel.linked(0, 1));
    }
    // Seen last at 5 s, when it was 5 m away.
    assert!((last.0 - (9.99 - 5.0)).abs() < 1e-6, "age {}", last.0);
    assert!(!last.1);
}

#[test]
fn a_link_read_now_and_then_tells_the_same_story() {
    // With jitter (every packet's fate is drawn as it is sent) and without (only once the
    // latency has let it through), the loss chain a run at a time either way.
    for jitter_s in [0.04, 0.0] {
        let params = ChannelParams {
            latency_s: 0.05,
            jitter_s,
            loss: 0.3,
            burst: 3.0,
            seed: 9,
            ..ChannelParams::default()
        };
        let every = ages(params, 3000);
        for gap in [2, 4, 7] {
            let mut channel = RadioChannel::new(params, 2, DT).unwrap();
            for (k, seen) in every.iter().enumerate() {
                let t = k as f64 * DT;
                let m = pair(t, 1.0);
                channel.broadcast(t, &m);
                if k % gap == 0 {
                    let v = channel.view(0, 1, &m[1]);
                    assert_eq!((v.age, v.position.x), *seen, "jitter {jitter_s}, step {k}");
                }
            }
        }
    }
}

#[test]
fn own_state_is_current_unless_self_delayed() {
    for (self_delay, age) in [(false, 0.0), (true, 0.2)] {
        let params = ChannelParams {
            latency_s: 0.2,
            self_delay,
            ..ChannelParams::default()
        };
        let mut channel = RadioChannel::new(params, 2, DT).unwrap();
        let mut seen = 0.0;
        for k in 0..100 {
            let t = f64::from(k) * DT;
            let m = pair(t, 1.0);
            channel.broadcast(t, &m);
            seen = channel.view(1, 1, &m[1]).age;
        }
        assert!(
            (seen - age).abs() < 1e-9,
            "self_delay {self_delay}: age {seen}"
        );
    }
}

#[test]
fn bad_parameters_name_their_field() {
    let cases = [
        (
            ChannelParams {
                loss: 1.0,
                ..ChannelParams::default()
            },
            "loss",
        ),
        (
            ChannelParams {
                loss: -0.1,
                ..ChannelParams::default()
            },
            "loss",
        ),
        (
            ChannelParams {
                latency_s: f64::NAN,
                ..ChannelParams::default()
            },
            "latency_s",
        ),
        (
            ChannelParams {
                jitter_s: -1.0,
                ..ChannelParams::default()
            },
            "jitter_s",
        ),
        // Finite but so long that counting the packets in flight overflowed (found by the
        // fuzzer): refused as too many in flight.
        (
            ChannelParams {
                jitter_s: 1e308,
                ..ChannelParams::default()
            },
            "latency_s",
        ),
        (
            ChannelParams {
                rate_hz: f64::INFINITY,
                ..ChannelParams::default()
            },
            "rate_hz",
        ),
        (
            ChannelParams {
                range_m: 0.0,
                ..ChannelParams::default()
            },
            "range_m",
        ),
        // A mean burst of 0.5 packets is shorter than one.
        (
            ChannelParams {
                loss: 0.2,
                burst: 0.5,
                ..ChannelParams::default()
            },
            "burst",
        ),
        // At 60 % loss a burst must average 1.5 packets at least.
        (
            ChannelParams {
                loss: 0.6,
                burst: 1.2,
                ..ChannelParams::default()
            },
            "burst",
        ),
        // 2 s at 100 packets/s is 200 in flight.
        (
            ChannelParams {
                latency_s: 2.0,
                ..ChannelParams::default()
            },
            "latency_s",
        ),
    ];
    for (params, field) in cases {
        let e = RadioChannel::new(params, 2, DT).unwrap_err();
        assert_eq!(e.field(), field, "{e}");
        assert!(e.to_string().contains(field), "{e}");
    }
}
