//! Whether a design is a local optimum: the bounds it sits on and its KKT residual.

use super::evaluation::{Evaluation, FEASIBILITY_TOLERANCE};
use crate::design::problem::Start;

/// Which bound of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// The lower bound.
    Lower,
    /// The upper bound.
    Upper,
}

/// The bounds design `e` sits on (within `1e-6` of the bound's span): each variable's index
/// and side.
pub fn bounds_reached(start: &Start, e: &Evaluation) -> Vec<(usize, Side)> {
    let mut out = Vec::new();
    for (i, v) in start.variables.iter().enumerate() {
        let near = |bound: f64| (e.x[i] - bound).abs() <= FEASIBILITY_TOLERANCE * (v.upper - v.lower);
        out.extend(near(v.lower).then_some((i, Side::Lower)));
        out.extend(near(v.upper).then_some((i, Side::Upper)));
    }
    out
}

/// KKT residual of a design: `min |grad f + sum_i mu_i grad g_i| / max(|grad f|, 1)` over
/// multipliers `mu_i >= 0` of the active constraints (`g > -1e-6`, and both sides of every
/// equality) and of the bounds the design sits on (within `1e-6` of the bound's span, the same
/// tolerance in the scaled variables; with the sign that pushes back into the box), in the
/// scaled problem (the objective over its start's magnitude, each variable over its bounds'
/// span): near 0 at a local optimum, constrained or not; `min(|grad f|, 1)` with nothing active.
/// Relative to the gradient where that is at least the objective's start value per span, and
/// absolute below, so that an interior optimum, where the gradient vanishes, reads near 0, not
/// as the noise of a vanishing ratio. The non-negative least squares is solved exactly by
/// Lawson and Hanson's active-set method. `None` without gradients (a final design with a
/// repeated drive frequency, whose mode has no rates).
pub fn kkt_residual(start: &Start, e: &Evaluation) -> Option<f64> {
    if !e.has_gradients {
        return None;
    }
    let n = e.x.len();
    let span: Vec<f64> = start.variables.iter().map(|v| v.upper - v.lower).collect();
    let mut columns: Vec<Vec<f64>> = e
        .constraints
        .iter()
        .filter(|c| c.equality || c.value > -FEASIBILITY_TOLERANCE)
        .map(|c| (0..n).map(|i| c.gradient[i] * span[i]).collect())
        .collect();
    for (i, side) in bounds_reached(start, e) {
        // x >= lower is lower - x <= 0.
        let sign = if side == Side::Lower { -1.0 } else { 1.0 };
        columns.push((0..n).map(|k| if k == i { sign } else { 0.0 }).collect());
    }
    let g = nalgebra::DVector::from_fn(n, |i, _| e.gradient[i] * span[i]);
    let scale = g.norm().max(1.0);
    if columns.is_empty() {
        return Some(g.norm() / scale);
    }
    let a = nalgebra::DMatrix::from_fn(n, columns.len(), |i, j| columns[j][i]);
    let mu = non_negative_least_squares(&a, &(-&g));
    Some((&g + a * mu).norm() / scale)
}

/// `argmin |A x - b|` over `x >= 0`: Lawson and Hanson's active-set method ("Solving Least
/// Squares Problems", 1974, ch. 23), each passive set's least squares by SVD; finite, at most
/// `3 m` outer steps here for `m` columns.
fn non_negative_least_squares(a: &nalgebra::DMatrix<f64>, b: &nalgebra::DVector<f64>) -> nalgebra::DVector<f64> {
    let m = a.ncols();
    let tolerance = 1e-12 * a.norm().max(f64::MIN_POSITIVE) * b.norm().max(f64::MIN_POSITIVE);
    let mut x = nalgebra::DVector::<f64>::zeros(m);
    let mut passive = vec![false; m];
    // The least squares on the passive columns, zero elsewhere.
    let solve = |passive: &[bool]| {
        let columns: Vec<usize> = (0..m).filter(|&j| passive[j]).collect();
        let sub = nalgebra::DMatrix::from_fn(a.nrows(), columns.len(), |i, k| a[(i, columns[k])]);
        let z = sub.svd(true, true).solve(b, 1e-14).unwrap_or_else(|_| nalgebra::DVector::zeros(columns.len()));
        let mut full = nalgebra::DVector::<f64>::zeros(m);
        for (k, &j) in columns.iter().enumerate() {
            full[j] = z[k];
        }
        full
    };
    for _ in 0..3 * m.max(1) {
        let w = a.transpose() * (b - a * &x);
        let Some(j) = (0..m).filter(|&j| !passive[j] && w[j] > tolerance).max_by(|&p, &q| w[p].total_cmp(&w[q])) else {
            break;
        };
        passive[j] = true;
        // Each pass drops at least one passive column, so at most `m` passes.
        for _ in 0..=m {
            let z = solve(&passive);
            if (0..m).all(|i| !passive[i] || z[i] > 0.0) {
                x = z;
                break;
            }
            // Step from x towards z until a passive entry reaches zero, and drop it.
            let alpha = (0..m)
                .filter(|&i| passive[i] && z[i] <= 0.0)
                .map(|i| x[i] / (x[i] - z[i]))
                .fold(f64::INFINITY, f64::min);
            x += (z - &x) * alpha;
            for i in 0..m {
                if passive[i] && x[i] <= 1e-15 * x.amax().max(f64::MIN_POSITIVE) {
                    passive[i] = false;
                    x[i] = 0.0;
                }
            }
        }
    }
    x
}
