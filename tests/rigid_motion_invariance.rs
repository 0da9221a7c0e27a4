//! Units and invariance: moving or turning the whole tube (and its sensor axis) leaves omega and
//! z unchanged.

mod common;
use coriolis::{analyze, Options};
use nalgebra::{Rotation3, Vector3};
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]
    #[test]
    fn rigid_motion_leaves_omega_and_z_unchanged(
        axis in prop::array::uniform3(-1.0f64..1.0).prop_filter("non-zero axis", |a| a.iter().map(|x| x * x).sum::<f64>() > 1e-2),
        angle in -3.1f64..3.1,
        shift in prop::array::uniform3(-10.0f64..10.0),
    ) {
        let base = common::fixture();
        let reference = analyze(&base, &Options::default()).expect("fixture");
        let rotation = Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(Vector3::from(axis)), angle);
        let mut moved = base.clone();
        moved.path.start = rotation * base.path.start + Vector3::from(shift);
        moved.path.direction = rotation * base.path.direction;
        moved.path.normal = rotation * base.path.normal;
        moved.sensors.direction = rotation * base.sensors.direction;
        let a = analyze(&moved, &Options::default()).expect("moved tube");
        prop_assert!(common::relative(a.omega, reference.omega) < 1e-9, "omega {} vs {}", a.omega, reference.omega);
        prop_assert!(common::relative(a.sensitivity, reference.sensitivity) < 1e-9, "z {} vs {}", a.sensitivity, reference.sensitivity);
    }
}
