//! Whether a design is a local optimum: the bounds it sits on, its KKT residual (first order) and
//! the curvature of its Lagrangian along its free directions (second order).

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
    e.has_gradients.then(|| stationarity(start, e).2)
}

/// The active set of design `e` (which has gradients), the multipliers of [`kkt_residual`]
/// (one per column of the active set) and the residual itself.
fn stationarity(start: &Start, e: &Evaluation) -> (Active, nalgebra::DVector<f64>, f64) {
    let (g, active) = (scaled_gradient(start, &e.gradient), Active::of(start, e));
    let scale = g.norm().max(1.0);
    if active.columns.ncols() == 0 {
        return (active, nalgebra::DVector::zeros(0), g.norm() / scale);
    }
    let mu = non_negative_least_squares(&active.columns, &(-&g));
    let residual = (&g + &active.columns * &mu).norm() / scale;
    (active, mu, residual)
}

/// `dx/du` of each variable: its bounds' span (`u = (x - lower) / span`, the scaled variables
/// of [`kkt_residual`] and [`SecondOrder`]).
fn spans(start: &Start) -> Vec<f64> {
    start.variables.iter().map(|v| v.upper - v.lower).collect()
}

/// A gradient over the SI variables as one over the scaled variables `u`.
fn scaled_gradient(start: &Start, gradient: &[f64]) -> nalgebra::DVector<f64> {
    nalgebra::DVector::from_iterator(gradient.len(), gradient.iter().zip(spans(start)).map(|(g, s)| g * s))
}

/// The active set of a design in the scaled variables: the gradients of its active
/// constraints (`g > -1e-6`, and both sides of every equality; their indices in `constraints`),
/// then a unit column per bound it sits on, with the sign that pushes back into the box.
struct Active {
    constraints: Vec<usize>,
    columns: nalgebra::DMatrix<f64>,
}

impl Active {
    fn of(start: &Start, e: &Evaluation) -> Self {
        let n = e.x.len();
        let constraints: Vec<usize> = (0..e.constraints.len())
            .filter(|&k| e.constraints[k].equality || e.constraints[k].value > -FEASIBILITY_TOLERANCE)
            .collect();
        let mut columns: Vec<nalgebra::DVector<f64>> =
            constraints.iter().map(|&k| scaled_gradient(start, &e.constraints[k].gradient)).collect();
        for (i, side) in bounds_reached(start, e) {
            // x >= lower is lower - x <= 0.
            let sign = if side == Side::Lower { -1.0 } else { 1.0 };
            columns.push(nalgebra::DVector::from_fn(n, |k, _| if k == i { sign } else { 0.0 }));
        }
        let columns =
            if columns.is_empty() { nalgebra::DMatrix::zeros(n, 0) } else { nalgebra::DMatrix::from_columns(&columns) };
        Active { constraints, columns }
    }

    /// An orthonormal basis (columns) of the free directions: those along which every active
    /// constraint and bound stays at first order.
    fn free_directions(&self) -> nalgebra::DMatrix<f64> {
        let n = self.columns.nrows();
        let mut projector = nalgebra::DMatrix::<f64>::identity(n, n);
        if self.columns.ncols() > 0 {
            let svd = self.columns.clone().svd(true, false);
            let largest = svd.singular_values.max();
            let u = svd.u.expect("asked for");
            for (j, &sigma) in svd.singular_values.iter().enumerate() {
                if sigma > 1e-10 * largest {
                    projector -= u.column(j) * u.column(j).transpose();
                }
            }
        }
        let eigen = projector.symmetric_eigen();
        let kept: Vec<_> =
            (0..n).filter(|&j| eigen.eigenvalues[j] > 0.5).map(|j| eigen.eigenvectors.column(j).into_owned()).collect();
        if kept.is_empty() {
            nalgebra::DMatrix::zeros(n, 0)
        } else {
            nalgebra::DMatrix::from_columns(&kept)
        }
    }
}

/// The KKT residual below which a design counts as a first-order point: a verified local
/// optimum has one near 0 (1.7e-10 on the U's benchmark), a stalled run one near 1 (the reports
/// warn of a run that says it converged above it).
pub const FIRST_ORDER_TOLERANCE: f64 = 1e-2;

/// The largest number of variables whose final design [`SecondOrder::probe`] checks: the check
/// analyses one design per free direction.
pub const SECOND_ORDER_MAX_VARIABLES: usize = 32;

/// Below this least curvature (scaled problem) a design is a saddle point (or a maximum of the
/// minimized objective), where the box lets it step a tenth of the bounds' spans along its
/// direction: that step gains at least [`SADDLE_GAIN`].
pub const SADDLE_CURVATURE: f64 = -1e-3;

/// The least gain (of the objective over its start's magnitude) that a step along the direction
/// of negative curvature, as long as the box allows up to a tenth of the spans, must promise for
/// the design to count as a saddle point: a direction that meets a bound sooner gains less.
pub const SADDLE_GAIN: f64 = 5e-6;

/// The step (in the scaled variables) of the differences of the Lagrangian's gradient.
const PROBE_STEP: f64 = 1e-4;

/// The second-order check of a design: the curvature of the Lagrangian
/// `f + sum_i mu_i g_i` (the multipliers of [`kkt_residual`]) along the free directions of its
/// active set, in the scaled problem (the objective over its start's magnitude, each variable
/// over its bounds' span). A first-order point (KKT residual near 0) is a local minimum where
/// the least curvature is not negative; where it is, as at the symmetric design of a problem
/// whose start is symmetric and whose constraints let it break the symmetry, the design is a
/// saddle point, and the objective improves along `direction`.
#[derive(Clone, Debug, PartialEq)]
pub enum SecondOrder {
    /// Not checked, and why (an infeasible design, too many variables, no derivatives).
    Unchecked(String),
    /// No free direction: the active constraints and bounds fix the design.
    Vertex,
    /// The least eigenvalue of the projected Hessian of the Lagrangian, by differences of its
    /// exact gradient, over `free` directions.
    Curvature {
        /// The least curvature.
        least: f64,
        /// The free directions.
        free: usize,
        /// Its direction (SI change of each variable per unit of the scaled variables).
        direction: Vec<f64>,
        /// How far the box lets the design go along it, the farther way (scaled variables).
        room: f64,
    },
}

impl SecondOrder {
    /// Check design `e` of `start`, whose gradients at a design `x` (SI) `gradient_at` gives
    /// (objective's, then each constraint's; `None` where it cannot be analysed, which leaves
    /// the design unchecked), in at most `budget` analyses (one per free direction).
    pub fn probe(
        start: &Start,
        e: &Evaluation,
        budget: usize,
        mut gradient_at: impl FnMut(&[f64]) -> Option<Evaluation>,
    ) -> SecondOrder {
        let n = e.x.len();
        if !e.has_gradients {
            return SecondOrder::Unchecked("the design has no derivatives".to_string());
        }
        if e.worst_violation() > FEASIBILITY_TOLERANCE {
            return SecondOrder::Unchecked("the design is infeasible".to_string());
        }
        if n > SECOND_ORDER_MAX_VARIABLES {
            return SecondOrder::Unchecked(format!("{n} variables, above {SECOND_ORDER_MAX_VARIABLES}"));
        }
        let (active, mu, kkt) = stationarity(start, e);
        // Away from a first-order point the curvature says nothing of a saddle.
        if kkt > FIRST_ORDER_TOLERANCE {
            return SecondOrder::Unchecked(format!("not a first-order point: KKT residual {kkt:.1e}"));
        }
        // The Lagrangian's gradient (scaled) at an evaluation, with the multipliers at `e`.
        let lagrangian = |at: &Evaluation| {
            let mut g = scaled_gradient(start, &at.gradient);
            for (&k, m) in active.constraints.iter().zip(mu.iter()) {
                g += scaled_gradient(start, &at.constraints[k].gradient) * *m;
            }
            g
        };
        let z = active.free_directions();
        let free = z.ncols();
        if free == 0 {
            return SecondOrder::Vertex;
        }
        if free > budget {
            return SecondOrder::Unchecked(format!(
                "max_evaluations leaves {budget} analyses, and the check needs {free}, one per free direction"
            ));
        }
        let span = spans(start);
        let u: Vec<f64> = (0..n).map(|i| (e.x[i] - start.variables[i].lower) / span[i]).collect();
        let base = lagrangian(e);
        let mut hz = nalgebra::DMatrix::<f64>::zeros(n, free);
        for j in 0..free {
            // Forward, or backward where the step would leave the box.
            let inside = |h: f64| (0..n).all(|i| (0.0..=1.0).contains(&(u[i] + h * z[(i, j)])));
            let h = if inside(PROBE_STEP) { PROBE_STEP } else { -PROBE_STEP };
            let x: Vec<f64> = (0..n).map(|i| e.x[i] + h * z[(i, j)] * span[i]).collect();
            let Some(at) = gradient_at(&x) else {
                return SecondOrder::Unchecked("a design next to it could not be analysed".to_string());
            };
            if at.constraints.len() != e.constraints.len() {
                return SecondOrder::Unchecked("a design next to it has other constraint rows".to_string());
            }
            hz.set_column(j, &((lagrangian(&at) - &base) / h));
        }
        let reduced = z.transpose() * hz;
        let reduced = (&reduced + reduced.transpose()) * 0.5;
        let eigen = reduced.symmetric_eigen();
        let j = eigen.eigenvalues.imin();
        let w = &z * eigen.eigenvectors.column(j);
        // The longest step either way along w that keeps every variable in its box.
        let reach = |sign: f64| {
            (0..n)
                .filter(|&i| w[i] != 0.0)
                .map(|i| if sign * w[i] > 0.0 { (1.0 - u[i]) / (sign * w[i]) } else { u[i] / (-sign * w[i]) })
                .fold(f64::INFINITY, f64::min)
                .max(0.0)
        };
        SecondOrder::Curvature {
            least: eigen.eigenvalues[j],
            free,
            direction: (0..n).map(|i| w[i] * span[i]).collect(),
            room: reach(1.0).max(reach(-1.0)),
        }
    }

    /// The gain (of the scaled objective) that a step along the direction of negative curvature
    /// promises to second order, as far as the box allows up to a tenth of the spans; 0 where
    /// the curvature is not negative or the check was not made.
    pub fn promised_gain(&self) -> f64 {
        match self {
            SecondOrder::Curvature { least, room, .. } if *least < 0.0 => 0.5 * -least * room.min(0.1).powi(2),
            _ => 0.0,
        }
    }

    /// Whether the check found a saddle point: a curvature below [`SADDLE_CURVATURE`] along a
    /// direction that promises at least [`SADDLE_GAIN`] within the box.
    pub fn is_saddle(&self) -> bool {
        matches!(self, SecondOrder::Curvature { least, .. } if *least < SADDLE_CURVATURE)
            && self.promised_gain() >= SADDLE_GAIN
    }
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
