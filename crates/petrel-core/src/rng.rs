//! SplitMix64: a small, fast, statistically solid 64-bit generator (Steele, Lea & Flood 2014).
//! Deterministic for a seed on every platform, which seeded disturbance models and Monte Carlo
//! campaigns rely on.

/// A SplitMix64 generator.
#[derive(Debug, Clone)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    /// A generator seeded with `seed`.
    pub fn new(seed: u64) -> Self {
        Self { state: seed }
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A uniform sample in [0, 1) with 53 random bits.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// A uniform sample in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }

    /// A standard normal sample (Box–Muller, from two uniforms; the second normal of the
    /// pair is not kept, so the sequence depends only on how many samples were drawn).
    pub fn normal(&mut self) -> f64 {
        // 1 − u lies in (0, 1]: the logarithm is finite.
        let r = (-2.0 * (1.0 - self.next_f64()).ln()).sqrt();
        r * (std::f64::consts::TAU * self.next_f64()).cos()
    }
}

/// A uniform sample in [0, 1) that depends only on `seed` and the `key` (53 bits of the
/// SplitMix64 finaliser chained over them): a counter-based draw, the same whichever order
/// or however often the keys are asked for.
pub fn keyed_uniform(seed: u64, key: [u64; 3]) -> f64 {
    unit(keyed_hash(seed, &key))
}

/// The hash [`keyed_uniform`] chains over `key` from `seed`; a caller that draws many times
/// with the same leading keys hashes them once:
/// `keyed_uniform(s, [a, b, c]) == keyed_uniform_after(keyed_hash(s, &[a, b]), c)`.
pub fn keyed_hash(seed: u64, key: &[u64]) -> u64 {
    key.iter().fold(seed, |h, &k| {
        SplitMix64::new(h ^ k.wrapping_mul(0xD605_BBB5_8C8A_BE4D)).next_u64()
    })
}

/// [`keyed_uniform`] from the hash of its leading keys ([`keyed_hash`]) and the last key.
#[inline]
pub fn keyed_uniform_after(prefix: u64, last: u64) -> f64 {
    unit(keyed_hash(prefix, &[last]))
}

/// 53 random bits as a uniform sample in [0, 1).
fn unit(h: u64) -> f64 {
    (h >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_draw_after_its_hashed_prefix_is_the_whole_draw() {
        let mut g = SplitMix64::new(3);
        for _ in 0..1000 {
            let (s, a, b, c) = (g.next_u64(), g.next_u64(), g.next_u64(), g.next_u64());
            let whole = keyed_uniform(s, [a, b, c]);
            assert_eq!(
                whole.to_bits(),
                keyed_uniform_after(keyed_hash(s, &[a, b]), c).to_bits()
            );
        }
    }

    /// Mean, variance and the 2σ tail of 200 000 normals, against 0, 1 and 4.55 %.
    #[test]
    fn normal_samples_have_the_standard_moments() {
        let mut g = SplitMix64::new(7);
        let n = 200_000;
        let xs: Vec<f64> = (0..n).map(|_| g.normal()).collect();
        let mean = xs.iter().sum::<f64>() / f64::from(n);
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / f64::from(n);
        let tail = xs.iter().filter(|x| x.abs() > 2.0).count() as f64 / f64::from(n);
        assert!(mean.abs() < 0.01, "mean {mean}");
        assert!((var - 1.0).abs() < 0.01, "variance {var}");
        assert!((tail - 0.0455).abs() < 0.002, "tail {tail}");
    }

    #[test]
    fn deterministic_and_in_range() {
        let mut a = SplitMix64::new(42);
        let mut b = SplitMix64::new(42);
        let mut sum = 0.0;
        for _ in 0..10_000 {
            let x = a.next_f64();
            assert_eq!(x.to_bits(), b.next_f64().to_bits());
            assert!((0.0..1.0).contains(&x));
            sum += x;
        }
        let mean = sum / 10_000.0;
        assert!((mean - 0.5).abs() < 0.02, "mean {mean}");
    }
}
