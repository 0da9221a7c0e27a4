//! The drive mode found by counting (eqs. 15-16): where the iteration from rest
//! ([`super::gyroscopic::drive_eigenpair`]) fails or ends on another eigenpair, the `J`-th
//! frequency of the flowing tube is bracketed by the gyroscopic Sturm count and its pair
//! polished by full Newton.

use super::gyroscopic::{full_newton, largest, ChainOperators, Eigenpair, ReducedOperators};
use super::ModalError;
use crate::assembly::ChainSystem;
use nalgebra::{Complex, DVector};

type C64 = Complex<f64>;

/// Relative width to which [`counted_drive_eigenpair`] brackets the frequency.
const BRACKET_WIDTH: f64 = 1e-13;

/// Relative offset of the inverse iteration's shift from the bracketed frequency in
/// [`counted_drive_eigenpair`]: it keeps `A(i w)` regular and still damps a mode `d` away (relative)
/// by `offset / d` per solve (1e-5 per solve for two bending planes 1e-6 apart).
const INVERSE_OFFSET: f64 = 1e-11;

/// The eigenpair of the `mode`-th frequency of the flowing tube (eq. 15, `s = i w`), found by
/// counting rather than by following a mode from rest: the frequency is bracketed by the
/// gyroscopic Sturm count ([`ChainSystem::gyroscopic_frequencies_below`], exact for a
/// conservative system) and bisected to `BRACKET_WIDTH`, its eigenvector follows by two solves of
/// inverse iteration from `M phi` (`phi` the real part of `start`, the mode at rest) at a shift
/// `INVERSE_OFFSET` away, normalized to `v^T M v = 1` (eq. 16), and [`full_newton`] polishes the
/// pair. O(n) per count; the fallback where the iteration from rest ends on another eigenpair (a
/// close mode that the flow moves past the drive mode, or a Newton path that wanders between two
/// close modes). `None` if no bracket is found or a count meets a singular pivot.
pub fn counted_drive_eigenpair(
    chain: &ChainSystem<'_, f64>,
    mass_flow: f64,
    mode: usize,
    start: &Eigenpair<f64>,
) -> Option<Result<Eigenpair<f64>, ModalError>> {
    let below = |w: f64| chain.gyroscopic_frequencies_below(w, mass_flow);
    let w0 = start.eigenvalue.im.abs();
    // The first of 200 frequencies from w0 on, each `factor` times the last, whose count is `done`.
    let bracket = |factor: f64, done: &dyn Fn(usize) -> bool| {
        let mut w = w0;
        for _ in 0..200 {
            if done(below(w)?) {
                return Some(w);
            }
            w *= factor;
        }
        None
    };
    let (mut lo, mut hi) = (bracket(0.9, &|n| n < mode)?, bracket(1.1, &|n| n >= mode)?);
    while hi - lo > BRACKET_WIDTH * hi {
        let middle = 0.5 * (lo + hi);
        if below(middle)? >= mode {
            hi = middle;
        } else {
            lo = middle;
        }
    }
    let w = 0.5 * (lo + hi);
    let operators = ChainOperators { chain: *chain, mass_flow, moved: &[], shift: 0.0 };
    let solve = operators.gyroscopic_solver(w * (1.0 + INVERSE_OFFSET))?;
    let mass = |x: &DVector<C64>| {
        let (re, im) = (operators.mass(&x.map(|c| c.re)), operators.mass(&x.map(|c| c.im)));
        re.zip_map(&im, Complex::new)
    };
    let mut v = start.vector.map(|c| Complex::new(c.re, 0.0));
    for _ in 0..2 {
        let scale = largest(v.iter());
        v = solve(&mass(&v.unscale(scale)));
    }
    let norm = v.dot(&mass(&v)).sqrt();
    Some(full_newton(&operators, v.map(|c| c / norm), w))
}
