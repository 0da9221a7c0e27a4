//! The two methods on the scaled problem (SLSQP from the `slsqp` crate, COBYLA from `cobyla`),
//! and the memory their dense working arrays take.

use super::evaluation::Evaluation;
use std::rc::Rc;

/// The most memory a method's dense working arrays may take (bytes), SLSQP's with the
/// constraint gradients the evaluations hold: beyond it an optimization is refused up front
/// ([`super::OptimizationError::TooLarge`]) instead of running out of memory (or for hours: SLSQP's
/// least-squares step costs about `n^2 (m + n)` for `n` variables and `m` rows).
pub const MEMORY_LIMIT: f64 = 2e9;

/// The memory (bytes) of SLSQP for `n` variables, `m` constraint rows of which `meq` are
/// equalities: its work array (the length that `slsqp`'s Fortran-derived code demands, with
/// `n1 = n + 1`, `mineq = m - meq + 2 n1`), its `m x n1` constraint matrix, and the `m x n`
/// gradients of a few evaluations held here (the last, the best, the start).
fn slsqp_bytes(n: usize, m: usize, meq: usize) -> f64 {
    let (n, m, meq) = (n as f64, m as f64, meq as f64);
    let n1 = n + 1.0;
    let mineq = m - meq + 2.0 * n1;
    let work = (3.0 * n1 + m) * (n1 + 1.0)
        + (n1 - meq + 1.0) * (mineq + 2.0)
        + 2.0 * mineq
        + (n1 + mineq) * (n1 - meq)
        + 2.0 * meq
        + n1 * n / 2.0
        + 2.0 * m
        + 3.0 * n
        + 4.0 * n1
        + 1.0;
    8.0 * (work + m * n1 + 3.0 * m * n)
}

/// The memory (bytes) of COBYLA for `n` variables and `m` constraint rows: the work array of
/// `cobyla`'s NLopt-derived code, `n (3 n + 2 M + 11) + 4 M + 6` numbers with `M = m + 2 n`
/// (the bounds are constraints too): its simplex, its inverse and every constraint's values
/// at its vertices. (Its sizes are 32-bit integers there, which this limit also keeps from
/// overflowing.)
fn cobyla_bytes(n: usize, m: usize) -> f64 {
    let (n, rows) = (n as f64, (m + 2 * n) as f64);
    8.0 * (n * (3.0 * n + 2.0 * rows + 11.0) + 4.0 * rows + 6.0)
}

/// The optimization method.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// SLSQP (gradient-based) with the hand-derived gradients.
    Slsqp,
    /// COBYLA (derivative-free), for comparison.
    Cobyla,
}

impl Method {
    /// The method's name in reports: `SLSQP`, `COBYLA`.
    pub fn name(&self) -> &'static str {
        match self {
            Method::Slsqp => "SLSQP",
            Method::Cobyla => "COBYLA",
        }
    }
}

/// The memory (bytes) of `method`'s working arrays for `variables` variables and `rows`
/// constraint rows of which `equalities` are equalities.
pub(super) fn working_bytes(method: Method, variables: usize, rows: usize, equalities: usize) -> f64 {
    match method {
        Method::Slsqp => slsqp_bytes(variables, rows, equalities),
        Method::Cobyla => cobyla_bytes(variables, rows),
    }
}

/// Run `method` on the scaled problem from `y0`: minimize the objective of `evaluate(y)` over
/// `y` in `bounds` subject to its `m` constraints `<= 0`, in at most `max_evaluations`
/// evaluations (`span` is the chain-rule factor `dx/dy` of each variable); the method's verdict
/// and its last iterate, also where it stopped short.
pub(super) fn run(
    method: Method,
    evaluate: &dyn Fn(&[f64]) -> Rc<Evaluation>,
    span: &[f64],
    y0: &[f64],
    bounds: &[(f64, f64)],
    m: usize,
    max_evaluations: usize,
) -> (String, Vec<f64>) {
    let objective = |y: &[f64], grad: Option<&mut [f64]>, _: &mut ()| -> f64 {
        let e = evaluate(y);
        if let Some(g) = grad {
            for (i, gi) in g.iter_mut().enumerate() {
                *gi = e.gradient[i] * span[i];
            }
        }
        e.objective
    };
    let constraint = |k: usize| {
        move |y: &[f64], grad: Option<&mut [f64]>, _: &mut ()| -> f64 {
            let e = evaluate(y);
            if let Some(g) = grad {
                for (i, gi) in g.iter_mut().enumerate() {
                    *gi = e.constraints[k].gradient[i] * span[i];
                }
            }
            e.constraints[k].value
        }
    };
    let outcome = match method {
        Method::Slsqp => {
            let closures: Vec<_> = (0..m).map(constraint).collect();
            let cons: Vec<&dyn slsqp::Func<()>> = closures.iter().map(|c| c as &dyn slsqp::Func<()>).collect();
            let tolerances = slsqp::StopTols { ftol_rel: 1e-10, xtol_rel: 1e-10, ..slsqp::StopTols::default() };
            slsqp::minimize(objective, y0, bounds, &cons, (), max_evaluations, Some(tolerances))
                .map(|(status, y, _)| (format!("{status:?}"), y))
                .map_err(|(status, y, _)| (format!("{status:?}"), y))
        }
        Method::Cobyla => {
            // COBYLA wants c(x) >= 0.
            let value = |k: usize| move |y: &[f64], _: &mut ()| -> f64 { -evaluate(y).constraints[k].value };
            let closures: Vec<_> = (0..m).map(value).collect();
            let cons: Vec<&dyn cobyla::Func<()>> = closures.iter().map(|c| c as &dyn cobyla::Func<()>).collect();
            let tolerances = cobyla::StopTols { ftol_rel: 1e-10, xtol_rel: 1e-10, ..cobyla::StopTols::default() };
            let f = |y: &[f64], _: &mut ()| evaluate(y).objective;
            let start = cobyla::RhoBeg::All(0.05);
            cobyla::minimize(f, y0, bounds, &cons, (), max_evaluations, start, Some(tolerances))
                .map(|(status, y, _)| (format!("{status:?}"), y))
                .map_err(|(status, y, _)| (format!("{status:?}"), y))
        }
    };
    match outcome {
        Ok(pair) | Err(pair) => pair,
    }
}
