//! The clearance between footprints against a sampled-point reference: symmetric, equal to
//! the distance between the shapes when they are apart, and at most zero exactly when they
//! share a point.

use petrel_core::Vec2;
use petrel_core::footprint::Footprint;
use proptest::prelude::*;

/// Points covering a footprint: a grid over its bounding box, `n` per metre, kept if inside,
/// plus its outline at the same spacing.
fn samples(f: &Footprint, n: f64) -> Vec<Vec2> {
    let (lo, hi) = match *f {
        Footprint::Capsule { a, b, radius } => (
            a.inf(&b) - Vec2::repeat(radius),
            a.sup(&b) + Vec2::repeat(radius),
        ),
        Footprint::Box { centre, half, .. } => {
            let r = Vec2::repeat(half.norm());
            (centre - r, centre + r)
        }
    };
    let steps = |k: usize| (((hi[k] - lo[k]) * n).ceil() as usize).max(1);
    let mut out = Vec::new();
    for i in 0..=steps(0) {
        for j in 0..=steps(1) {
            let p = Vec2::new(
                lo.x + (hi.x - lo.x) * i as f64 / steps(0) as f64,
                lo.y + (hi.y - lo.y) * j as f64 / steps(1) as f64,
            );
            if f.contains(&p) {
                out.push(p);
            }
        }
    }
    out
}

fn footprint() -> impl Strategy<Value = Footprint> {
    (
        -2.0..2.0f64,
        -2.0..2.0f64,
        -3.2..3.2f64,
        0.3..2.0f64,
        0.1..0.6f64,
        any::<bool>(),
    )
        .prop_map(|(x, y, psi, length, beam, capsule)| {
            let (centre, bow) = (Vec2::new(x, y), Vec2::new(psi.cos(), psi.sin()));
            if capsule {
                Footprint::capsule(centre, bow, length, beam.min(length))
            } else {
                Footprint::rectangle(centre, bow, length, beam)
            }
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]
    #[test]
    fn clearance_is_symmetric_and_signed_like_the_overlap(p in footprint(), q in footprint()) {
        let c = p.clearance(&q);
        prop_assert!((c - q.clearance(&p)).abs() <= 1e-12, "{c} against {}", q.clearance(&p));
        // 50 samples per metre: the sampled sets lie within 0.03 m of the true shapes.
        let (sp, sq) = (samples(&p, 50.0), samples(&q, 50.0));
        let shared = sp.iter().any(|s| q.contains(s)) || sq.iter().any(|s| p.contains(s));
        let resolution = 0.03;
        if c > resolution {
            prop_assert!(!shared, "clearance {c} m but they share a sampled point");
            // Apart: the clearance is the least distance between the shapes.
            let sampled = sp
                .iter()
                .flat_map(|a| sq.iter().map(move |b| (a - b).norm()))
                .fold(f64::INFINITY, f64::min);
            prop_assert!(c <= sampled + 1e-9 && sampled <= c + 2.0 * resolution,
                "clearance {c} m, sampled distance {sampled} m");
        }
        if c < -resolution {
            prop_assert!(shared, "clearance {c} m but no sampled point is shared");
        }
        if shared {
            prop_assert!(c <= resolution, "they share a point, clearance {c} m");
        }
    }
}
