//! What the small-flow model costs: the estimate of the frequency shift by the centripetal `v^2`
//! term of eq. (8), which section 3.3.1 drops, against the classical result for a straight
//! clamped-clamped pipe (the term is an axial compression `P = k~ Q^2 / (rho~ A~)`, and to first
//! order `d(omega^2) / omega^2 = -P int phi'^2 / (E I beta^4 int phi^2)` with the exact
//! Euler-Bernoulli mode `phi`), its growth as `k~ Q^2`, and the warning at a flow that is not small.

mod common;
use coriolis::analysis::{analyze_mesh, Options};
use coriolis::design::criteria::criteria;
use nalgebra::Vector3;

/// `int_0^L phi'^2 dx / int_0^L phi^2 dx` of the first clamped-clamped Euler-Bernoulli mode
/// `phi = cosh(bx) - cos(bx) - s (sinh(bx) - sin(bx))`, by Simpson's rule.
fn slope_ratio(length: f64) -> f64 {
    let b = 4.730040744862704 / length;
    let s = ((b * length).cosh() - (b * length).cos()) / ((b * length).sinh() - (b * length).sin());
    let phi = |x: f64| (b * x).cosh() - (b * x).cos() - s * ((b * x).sinh() - (b * x).sin());
    let slope = |x: f64| b * ((b * x).sinh() + (b * x).sin() - s * ((b * x).cosh() - (b * x).cos()));
    let simpson = |f: &dyn Fn(f64) -> f64| {
        let n = 4000;
        let h = length / n as f64;
        (0..=n)
            .map(|k| {
                f(k as f64 * h)
                    * if k == 0 || k == n {
                        1.0
                    } else if k % 2 == 1 {
                        4.0
                    } else {
                        2.0
                    }
            })
            .sum::<f64>()
            * h
            / 3.0
    };
    simpson(&|x| slope(x).powi(2)) / simpson(&|x| phi(x).powi(2))
}

#[test]
fn the_straight_tube_shift_is_the_classical_compression_result() {
    let length = 1.0;
    for axial in [coriolis::Axial::Rigid, coriolis::Axial::Flexible] {
        let mut tube = common::straight_tube(length, 64, Vector3::z());
        tube.axial = axial;
        tube.fluid.mass_flow = 2.0;
        let a = analyze_mesh(&tube, tube.path.mesh(), &Options::default()).expect("analysis");
        let section = tube.path.segments[0].section.properties();
        let stiffness = tube.material.youngs_modulus * section.bending_inertia;
        let compression = tube.fluid.profile_factor * 2.0f64.powi(2) / (tube.fluid.density * section.fluid_area);
        let beta = 4.730040744862704 / length;
        let expected = -0.5 * compression * slope_ratio(length) / (stiffness * beta.powi(4));
        // 4e-8 at 64 elements: the mesh's error in the mode's slopes.
        assert!(
            common::relative(a.centrifugal_shift, expected) < 1e-6,
            "{axial:?}: estimate {:e}, classical {expected:e}",
            a.centrifugal_shift
        );
    }
}

#[test]
fn the_shift_grows_as_the_profile_factor_times_the_flow_squared() {
    let mut tube = common::fixture();
    let shift = |tube: &coriolis::Tube<f64>| {
        analyze_mesh(tube, tube.path.mesh(), &Options::default()).expect("analysis").centrifugal_shift
    };
    let base = shift(&tube);
    assert!(base < 0.0 && base.abs() < 1e-10, "at the fixture's 1 g/s: {base:e}");
    tube.fluid.mass_flow *= 10.0;
    tube.fluid.profile_factor = 4.0 / 3.0;
    let grown = shift(&tube);
    assert!(common::relative(grown, base * 100.0 * 4.0 / 3.0) < 1e-9, "{grown:e} against {base:e}");
}

#[test]
fn a_flow_that_is_not_small_is_warned_about() {
    let mut tube = common::fixture();
    let warned = |tube: &coriolis::Tube<f64>| {
        let a = analyze_mesh(tube, tube.path.mesh(), &Options::default()).expect("analysis");
        criteria(tube, &a, tube.fluid.mass_flow).warnings().iter().any(|w| w.contains("v^2 term"))
    };
    assert!(!warned(&tube), "1 g/s is small");
    // The U's estimate is -2.1e-6 at 1 kg/s: above the 1e-3 level from about 22 kg/s.
    tube.fluid.mass_flow = 10.0;
    assert!(!warned(&tube), "10 kg/s: -2.1e-4");
    tube.fluid.mass_flow = 30.0;
    assert!(warned(&tube), "30 kg/s: -1.9e-3");
}
