//! Pre-curved elements converge fast: refining the U-tube mesh 2 and 4 times changes omega and z
//! by less than 0.3 % from the 16-element result.

mod common;
use coriolis::{analyze, Options};

#[test]
fn refining_the_utube_barely_changes_omega_and_z() {
    let coarse = analyze(&common::refined_utube(1), &Options::default()).expect("16 elements");
    for factor in [2, 4] {
        let fine = analyze(&common::refined_utube(factor), &Options::default()).expect("refined");
        let (d_omega, d_z) =
            (common::relative(fine.omega, coarse.omega), common::relative(fine.sensitivity, coarse.sensitivity));
        assert!(d_omega < 3e-3, "x{factor}: omega {} vs {} ({d_omega:e})", fine.omega, coarse.omega);
        assert!(d_z < 3e-3, "x{factor}: z {} vs {} ({d_z:e})", fine.sensitivity, coarse.sensitivity);
    }
}
