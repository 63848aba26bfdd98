//! Time-varying formation offsets δ_i(t) and their rates δ̇_i(t), which the formation law
//! (24)–(26) takes as given: a team that reconfigures, or vessels each on a path of its own
//! around a stationary leader.

use petrel_core::Vec2;

/// How one agent's offset moves.
#[derive(Debug, Clone, PartialEq)]
pub enum OffsetPath {
    /// δ(t) = δ (the paper's).
    Fixed(Vec2),
    /// δ(t) = δ + v·t: a straight path at `velocity` (m/s) from `start` (m).
    Moving {
        /// δ(0) (m).
        start: Vec2,
        /// v (m/s).
        velocity: Vec2,
    },
    /// Through knots (t_k, δ_k) with t strictly increasing from t₀ = 0, δ₀ the agent's
    /// `offset`: between two knots δ moves from one to the next along the smoothstep
    /// s(τ) = 3τ² − 2τ³ (τ the fraction of the interval elapsed), so δ̇ is continuous and zero
    /// at every knot; after the last knot δ holds. Repeat a knot to hold between moves.
    Schedule(Vec<(f64, Vec2)>),
}

impl OffsetPath {
    /// Whether δ changes with time.
    pub fn moves(&self) -> bool {
        !matches!(self, Self::Fixed(_))
    }

    /// δ(t) (m) and δ̇(t) (m/s).
    pub fn at(&self, t: f64) -> (Vec2, Vec2) {
        match self {
            Self::Fixed(offset) => (*offset, Vec2::zeros()),
            Self::Moving { start, velocity } => (start + velocity * t, *velocity),
            Self::Schedule(knots) => {
                // The interval [t_k, t_{k+1}) that holds t; none past the last knot.
                let next = knots.partition_point(|&(tk, _)| tk <= t);
                if next == 0 {
                    return (knots[0].1, Vec2::zeros());
                }
                let Some(&(t1, p1)) = knots.get(next) else {
                    return (knots[knots.len() - 1].1, Vec2::zeros());
                };
                let (t0, p0) = knots[next - 1];
                let span = t1 - t0;
                let tau = (t - t0) / span;
                let s = tau * tau * (3.0 - 2.0 * tau);
                let ds = 6.0 * tau * (1.0 - tau) / span;
                (p0 + (p1 - p0) * s, (p1 - p0) * ds)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn schedule() -> OffsetPath {
        OffsetPath::Schedule(vec![
            (0.0, Vec2::new(0.0, 0.0)),
            (10.0, Vec2::new(0.0, 0.0)),
            (20.0, Vec2::new(4.0, -2.0)),
        ])
    }

    #[test]
    fn a_schedule_holds_moves_smoothly_and_holds_again() {
        let path = schedule();
        assert_eq!(path.at(5.0), (Vec2::zeros(), Vec2::zeros()));
        let (mid, rate) = path.at(15.0);
        assert_relative_eq!(mid, Vec2::new(2.0, -1.0), epsilon = 1e-12);
        // Halfway the smoothstep's slope is 1.5 / span.
        assert_relative_eq!(rate, Vec2::new(0.6, -0.3), epsilon = 1e-12);
        assert_eq!(path.at(25.0), (Vec2::new(4.0, -2.0), Vec2::zeros()));
        assert_relative_eq!(path.at(20.0).0, Vec2::new(4.0, -2.0), epsilon = 1e-12);
    }

    /// δ̇ is the derivative of δ (central differences), and continuous across the knots.
    #[test]
    fn the_rate_is_the_derivative_of_the_offset() {
        let path = schedule();
        for k in 0..=300 {
            let t = f64::from(k) * 0.1 - 2.0;
            let h = 1e-5;
            let fd = (path.at(t + h).0 - path.at(t - h).0) / (2.0 * h);
            assert_relative_eq!(path.at(t).1, fd, epsilon = 1e-6);
        }
        let moving = OffsetPath::Moving {
            start: Vec2::new(1.0, 2.0),
            velocity: Vec2::new(0.5, -0.25),
        };
        assert_eq!(moving.at(4.0), (Vec2::new(3.0, 1.0), Vec2::new(0.5, -0.25)));
    }
}
