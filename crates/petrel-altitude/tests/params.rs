//! Parameter validation and the fuzzy basis.

use petrel_altitude::{
    AdaptiveAltitudeParams, AdaptiveFuzzyAltitude, AltitudeError, FuzzyBasis, Reference,
};
use petrel_core::param::ParamError;

fn err(f: impl FnOnce(&mut AdaptiveAltitudeParams)) -> AltitudeError {
    let mut p = AdaptiveAltitudeParams::default();
    f(&mut p);
    AdaptiveFuzzyAltitude::new(p).unwrap_err()
}

#[test]
fn every_rule_has_its_error() {
    assert_eq!(
        err(|p| p.sigma = -3.0),
        AltitudeError::Param(ParamError::NotPositive {
            field: "sigma",
            value: -3.0
        })
    );
    assert_eq!(
        err(|p| p.k_zeta = 0.0),
        AltitudeError::Param(ParamError::NotPositive {
            field: "k_zeta",
            value: 0.0
        })
    );
    assert!(matches!(
        err(|p| p.l13 = f64::NAN),
        AltitudeError::Param(ParamError::NotPositive { field: "l13", .. })
    ));
    assert_eq!(
        err(|p| p.kappa12_0 = -1.0),
        AltitudeError::Param(ParamError::Negative {
            field: "kappa12_0",
            value: -1.0
        })
    );
    assert_eq!(
        err(|p| p.h_min = 1.2),
        AltitudeError::Bounds {
            h_min: 1.2,
            h_max: 1.0,
            h0: 0.5
        }
    );
    assert_eq!(
        err(|p| p.h0 = 2.0),
        AltitudeError::Bounds {
            h_min: 0.3,
            h_max: 1.0,
            h0: 2.0
        }
    );
    assert_eq!(
        err(|p| p.basis.centres_v.clear()),
        AltitudeError::EmptyBasis
    );
    assert!(err(|p| p.h_min = 1.2).to_string().contains("h_min = 1.2"));
    assert!(
        Reference::SmoothStep {
            from: 0.0,
            to: 1.0,
            start: 0.0,
            duration: 0.0
        }
        .validate()
        .is_err()
    );
    assert!(
        Reference::Constant { altitude: f64::NAN }
            .validate()
            .is_err()
    );
}

#[test]
fn basis_is_normalised_and_norm_matches() {
    let b = FuzzyBasis::default();
    let mut w = vec![0.0; b.len()];
    for &(ep, ev) in &[
        (0.0, 0.0),
        (0.7, -0.2),
        (-3.0, 2.0),
        (40.0, -40.0),
        (1e3, 0.0),
    ] {
        b.basis(ep, ev, &mut w);
        let sum: f64 = w.iter().sum();
        assert!((sum - 1.0).abs() < 1e-12, "sum {sum}");
        let ww: f64 = w.iter().map(|x| x * x).sum();
        let direct = b.norm_squared(ep, ev);
        assert!(
            (ww - direct).abs() < 1e-12 || ep.abs() > 30.0,
            "{ww} vs {direct}"
        );
        assert!((1.0 / 9.0 - 1e-12..=1.0 + 1e-12).contains(&direct));
    }
}

#[test]
fn smooth_step_is_smooth_and_consistent() {
    let r = Reference::SmoothStep {
        from: 10.0,
        to: 12.0,
        start: 5.0,
        duration: 10.0,
    };
    let h = 1e-5;
    for t in [5.5, 8.0, 10.0, 14.0] {
        let (a, b, c) = (r.at(t - h), r.at(t), r.at(t + h));
        assert!(
            ((c.c_p - a.c_p) / (2.0 * h) - b.c_v).abs() < 1e-6,
            "c_v = ċ_p at {t}"
        );
        assert!(
            ((c.c_v - a.c_v) / (2.0 * h) - b.c_v_dot).abs() < 1e-6,
            "c_v_dot at {t}"
        );
    }
    assert!((r.at(0.0).c_p - 10.0).abs() < 1e-15 && (r.at(20.0).c_p - 12.0).abs() < 1e-15);
}
