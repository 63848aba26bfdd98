//! Each parameter rule gives its typed error naming the field and the value.

use petrel_core::param::ParamError;
use petrel_vehicles::VehicleError;
use petrel_vehicles::quadrotor::{AttitudeGains, Quadrotor, QuadrotorParams, ReducedQuadrotor};
use petrel_vehicles::usv::{Usv, UsvParams};

fn usv_err(f: impl FnOnce(&mut UsvParams)) -> VehicleError {
    let mut p = UsvParams::cybership2();
    f(&mut p);
    Usv::new(p).unwrap_err()
}

fn quad_err(f: impl FnOnce(&mut QuadrotorParams)) -> VehicleError {
    let mut p = QuadrotorParams::default();
    f(&mut p);
    assert_eq!(
        ReducedQuadrotor::new(p).unwrap_err().to_string(),
        Quadrotor::new(p, AttitudeGains::default())
            .unwrap_err()
            .to_string()
    );
    ReducedQuadrotor::new(p).unwrap_err()
}

#[test]
fn defaults_are_valid() {
    assert!(Usv::new(UsvParams::default()).is_ok());
    assert!(Quadrotor::new(QuadrotorParams::default(), AttitudeGains::default()).is_ok());
}

#[test]
fn usv_negative_mass_is_refused() {
    let e = usv_err(|p| p.m_u = -25.8);
    assert_eq!(
        e,
        VehicleError::Param(ParamError::NotPositive {
            field: "m_u",
            value: -25.8
        })
    );
    assert_eq!(e.to_string(), "m_u must be positive and finite, got -25.8");
}

#[test]
fn usv_zero_yaw_inertia_is_refused() {
    assert_eq!(
        usv_err(|p| p.m_r = 0.0),
        VehicleError::Param(ParamError::NotPositive {
            field: "m_r",
            value: 0.0
        })
    );
}

#[test]
fn usv_nan_is_refused() {
    let e = usv_err(|p| p.m_v = f64::NAN);
    assert!(
        matches!(e, VehicleError::Param(ParamError::NotPositive { field: "m_v", value }) if value.is_nan())
    );
    assert_eq!(
        usv_err(|p| p.l = f64::INFINITY),
        VehicleError::Param(ParamError::NotFinite {
            field: "l",
            value: f64::INFINITY
        })
    );
}

#[test]
fn usv_negative_damping_is_refused() {
    // Table 2's printed sign convention, used literally, is refused with the field named.
    assert_eq!(
        usv_err(|p| p.d_v1 = -36.47),
        VehicleError::Param(ParamError::Negative {
            field: "d_v1",
            value: -36.47
        })
    );
}

#[test]
fn usv_tiny_hand_point_is_refused() {
    let e = usv_err(|p| p.l = 1e-6);
    assert_eq!(
        e,
        VehicleError::HandPointTooSmall {
            value: 1e-6,
            min: 1e-3
        }
    );
    assert!(e.to_string().contains("0.000001"));
    // A negative L (hand point astern) keeps G invertible and is accepted.
    assert!(
        Usv::new(UsvParams {
            l: -0.5,
            ..UsvParams::cybership2()
        })
        .is_ok()
    );
}

#[test]
fn quad_negative_mass_is_refused() {
    assert_eq!(
        quad_err(|p| p.m = -2.0),
        VehicleError::Param(ParamError::NotPositive {
            field: "m",
            value: -2.0
        })
    );
}

#[test]
fn quad_zero_inertia_is_refused() {
    assert_eq!(
        quad_err(|p| p.j_z = 0.0),
        VehicleError::Param(ParamError::NotPositive {
            field: "j_z",
            value: 0.0
        })
    );
}

#[test]
fn quad_negative_drag_is_refused() {
    assert_eq!(
        quad_err(|p| p.drag = -0.1),
        VehicleError::Param(ParamError::Negative {
            field: "drag",
            value: -0.1
        })
    );
}

#[test]
fn quad_non_finite_is_refused() {
    assert!(matches!(
        quad_err(|p| p.rotor_residual_rate = f64::NAN),
        VehicleError::Param(ParamError::NotFinite {
            field: "rotor_residual_rate",
            ..
        })
    ));
    // g must be positive too: an infinite one is out of that domain.
    assert!(matches!(
        quad_err(|p| p.g = f64::NEG_INFINITY),
        VehicleError::Param(ParamError::NotPositive { field: "g", .. })
    ));
}

#[test]
fn attitude_gain_rules() {
    let bad = AttitudeGains {
        omega_n: 0.0,
        ..AttitudeGains::default()
    };
    assert_eq!(
        Quadrotor::new(QuadrotorParams::default(), bad).unwrap_err(),
        VehicleError::Param(ParamError::NotPositive {
            field: "omega_n",
            value: 0.0
        })
    );
}
