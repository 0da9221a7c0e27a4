//! Gradient-based shape optimization (SLSQP, from the `slsqp` crate) with the hand-derived
//! rates of the criteria ([`super::rates::HandRates`]). The core evaluates and solves;
//! progress output is left to an observer passed in by the caller.
//!
//! Variables are scaled by their [`super::problem::Variable::step`] (to `[0, 1]` over their
//! bounds, or finer for node variables); the objective to `1` at the start;
//! every constraint is written `g(x) <= 0` and scaled by its bound. A constraint that keeps a
//! least value from below (or a largest from above) holds for every member, one smooth
//! inequality each (every curved element's bend radius, every centreline sample); otherwise it
//! applies to the active member.

mod evaluation;
mod methods;
mod optimality;
mod start;

pub use evaluation::{evaluate, ConstraintValue, Evaluation, EQUALITY_TOLERANCE, FEASIBILITY_TOLERANCE};
pub use methods::{Method, MEMORY_LIMIT};
pub use optimality::{
    bounds_reached, kkt_residual, SecondOrder, Side, FIRST_ORDER_TOLERANCE, SADDLE_CURVATURE, SADDLE_GAIN,
    SECOND_ORDER_MAX_VARIABLES,
};

use super::criteria::design_warnings;
use super::problem::Problem;
use crate::analysis::AnalysisError;
use crate::tube::Tube;
use evaluation::{evaluate_scaled, refused};
use std::cell::RefCell;
use std::rc::Rc;

/// The most saddle points a run leaves ([`OptimizationResult::saddles_left`]).
pub const MAX_SADDLES: usize = 3;

/// The outcome of an optimization.
#[derive(Clone, Debug)]
pub struct OptimizationResult {
    /// Which of the problem's starts it ran from (0-based).
    pub start: usize,
    /// The method that ran.
    pub method: Method,
    /// The method's verdict, e.g. `FtolReached`, `RoundoffLimited`, `MaxEvalReached`.
    pub status: String,
    /// The start.
    pub initial: Evaluation,
    /// The final design.
    pub last: Evaluation,
    /// The optimized tube.
    pub tube: Tube<f64>,
    /// Analyses (objective and constraint evaluations share one per design).
    pub evaluations: usize,
    /// Trial designs the model could not analyse (treated as infeasible).
    pub failed: usize,
    /// Wall time of the run (s).
    pub seconds: f64,
    /// The second-order check of the final design ([`SecondOrder`]).
    pub second_order: SecondOrder,
    /// The saddle points the method ended on and left (each a run of the method anew from a
    /// step along the direction of negative curvature).
    pub saddles_left: usize,
    /// What `analyze` warns of on the optimized tube ([`design_warnings`]).
    pub warnings: Vec<String>,
}

/// Why an optimization could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OptimizationError {
    /// The start could not be analysed.
    #[error("the starting tube: {0}")]
    Start(AnalysisError),
    /// The optimization of a start stopped on a bug (a panic in its thread).
    #[error("the optimization stopped on an internal error (a panic); please report it")]
    Panicked,
    /// The method's dense working arrays would not fit in [`MEMORY_LIMIT`].
    #[error(
        "{}'s dense working arrays for {variables} variables and {rows} constraint rows would take {:.1} GB, above the limit of {:.0} GB: use fewer variables (node patterns on a coarser mesh, or on every other node) or fewer constraint rows",
        method.name(),
        *bytes / 1e9,
        MEMORY_LIMIT / 1e9
    )]
    TooLarge {
        /// The method.
        method: Method,
        /// The design variables.
        variables: usize,
        /// The constraint rows (a criterion's members each give one).
        rows: usize,
        /// The memory it would take (bytes).
        bytes: f64,
    },
    /// A design visited by the optimizer could not be analysed.
    #[error("at design {x:?}: {cause}")]
    Design {
        /// The design.
        x: Vec<f64>,
        /// The failure.
        cause: AnalysisError,
    },
}

/// An observer of an optimization: told the start, the evaluation count and each new
/// evaluation (from several threads when the starts run in parallel).
pub type Observer<'a> = &'a (dyn Fn(usize, usize, &Evaluation) + Sync);

/// The runs of one method from the starts of a problem: the results of the starts it could
/// optimize and the starts it could not (by index, with why), each in the order of the starts.
#[derive(Debug)]
pub struct MethodRuns {
    /// The method.
    pub method: Method,
    /// A result per start that ran.
    pub results: Vec<OptimizationResult>,
    /// The starts that could not run (a tube that cannot be analysed, a problem too large).
    pub failed: Vec<(usize, OptimizationError)>,
}

/// Solve `problem` from each of its starts, in parallel on the machine's cores; a start that
/// cannot run does not stop the others.
pub fn optimize_starts(problem: &Problem, method: Method, observe: Observer<'_>) -> MethodRuns {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut runs = MethodRuns { method, results: Vec::new(), failed: Vec::new() };
    let indices: Vec<usize> = (0..problem.starts.len()).collect();
    for batch in indices.chunks(threads) {
        std::thread::scope(|scope| {
            let handles: Vec<_> =
                batch.iter().map(|&k| (k, scope.spawn(move || optimize(problem, k, method, observe)))).collect();
            for (k, handle) in handles {
                match handle.join().unwrap_or(Err(OptimizationError::Panicked)) {
                    Ok(result) => runs.results.push(result),
                    Err(cause) => runs.failed.push((k, cause)),
                }
            }
        });
    }
    runs
}

/// The best of several results of `problem`: the feasible one with the best objective
/// criterion (SI, each start's objective is scaled by its own start), else the least
/// infeasible one.
pub fn best<'a>(problem: &Problem, results: &'a [OptimizationResult]) -> Option<&'a OptimizationResult> {
    let sense = if problem.objective.maximize { -1.0 } else { 1.0 };
    let key = |r: &OptimizationResult| {
        let violation = r.last.worst_violation();
        if violation <= FEASIBILITY_TOLERANCE {
            (0, sense * r.last.objective_value())
        } else {
            (1, violation)
        }
    };
    results.iter().min_by(|a, b| key(a).partial_cmp(&key(b)).unwrap_or(std::cmp::Ordering::Equal))
}

/// Solve `problem` from its start `start`; `observe` sees every new evaluation.
///
/// ```
/// use coriolis::design::optimize::{optimize, Method};
/// use coriolis::design::problem::load_problem;
/// let file = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/optimize_legs.toml");
/// let problem = load_problem(std::path::Path::new(file)).expect("problem");
/// let result = optimize(&problem, 0, Method::Slsqp, &|_, _, _| ()).expect("optimization");
/// // The closed-form optimum: both legs grow to 0.75 m, where the apex meets the box.
/// assert!(result.last.x.iter().all(|leg| (leg - 0.75).abs() < 1e-5));
/// ```
pub fn optimize(
    problem: &Problem,
    start: usize,
    method: Method,
    observe: Observer<'_>,
) -> Result<OptimizationResult, OptimizationError> {
    let started = std::time::Instant::now();
    let gradients = method == Method::Slsqp;
    let origin = &problem.starts[start];
    let x0 = origin.x0();
    let raw = evaluate_scaled(problem, origin, &x0, 1.0, gradients).map_err(OptimizationError::Start)?;
    let (variables, rows) = (x0.len(), raw.constraints.len());
    let bytes = methods::working_bytes(method, variables, rows, raw.constraints.iter().filter(|c| c.equality).count());
    if bytes > MEMORY_LIMIT {
        return Err(OptimizationError::TooLarge { method, variables, rows, bytes });
    }
    // The objective is measured on its start value, or on its natural size where the start
    // value is 0 or rounding (`maximize outlet.y` from 0 divided by the smallest float).
    let natural =
        super::problem::natural_size(problem.objective.criterion, raw.objective, origin.tube.path.mesh().size());
    let scale = raw.objective.abs().max(natural).max(f64::MIN_POSITIVE);
    // `span` is the chain-rule factor dx/dy of the scaled variables y = (x - lower) / step.
    let span: Vec<f64> = origin.variables.iter().map(|v| v.step).collect();
    let to_si = |y: &[f64]| -> Vec<f64> {
        origin.variables.iter().zip(y).map(|(v, &t)| (v.lower + t * v.step).clamp(v.lower, v.upper)).collect()
    };
    let y0: Vec<f64> = origin.variables.iter().zip(&x0).map(|(v, x)| (x - v.lower) / v.step).collect();
    // The start as the method sees it: `to_si(y0)` may differ from `x0` by rounding, and the
    // method's first request (at `y0`) would then be a second analysis of the start, one over
    // `max_evaluations`.
    let initial = evaluate_scaled(problem, origin, &to_si(&y0), scale, gradients).map_err(OptimizationError::Start)?;
    // The last evaluation, shared (each constraint's closure asks for it at the same design).
    let cache: RefCell<Option<Rc<Evaluation>>> = RefCell::new(Some(Rc::new(initial.clone())));
    let count = RefCell::new(1usize);
    // The best feasible design seen: SLSQP may stop with `RoundoffLimited` at a correct optimum
    // and then hands back its start.
    let feasible = |e: &Evaluation| e.worst_violation() <= FEASIBILITY_TOLERANCE;
    let best: RefCell<Option<Evaluation>> = RefCell::new(feasible(&initial).then(|| initial.clone()));
    // The least infeasible design seen, for a run that finds no feasible one.
    let least = RefCell::new(initial.clone());
    observe(start, 1, &initial);
    let failed = RefCell::new(0usize);
    // The analyses done when the method first asked for a non-finite design (its subproblem
    // broke down): such a request is answered without an analysis.
    let diverged: RefCell<Option<usize>> = RefCell::new(None);
    let evaluate = |y: &[f64]| -> Rc<Evaluation> {
        if y.iter().any(|t| !t.is_finite()) {
            diverged.borrow_mut().get_or_insert(*count.borrow());
            return Rc::new(refused(&initial, to_si(y), "a non-finite trial design".to_string()));
        }
        let x = to_si(y);
        if let Some(e) = cache.borrow().as_ref().filter(|e| e.x == x) {
            return Rc::clone(e);
        }
        let e = match evaluate_scaled(problem, origin, &x, scale, gradients) {
            Ok(e) => e,
            Err(why) => {
                *failed.borrow_mut() += 1;
                refused(&initial, x.clone(), why.to_string())
            }
        };
        *count.borrow_mut() += 1;
        observe(start, *count.borrow(), &e);
        if feasible(&e) && best.borrow().as_ref().is_none_or(|b| e.objective < b.objective) {
            *best.borrow_mut() = Some(e.clone());
        }
        if e.worst_violation() < least.borrow().worst_violation() {
            *least.borrow_mut() = e.clone();
        }
        let e = Rc::new(e);
        *cache.borrow_mut() = Some(Rc::clone(&e));
        e
    };
    let bounds: Vec<(f64, f64)> = origin.variables.iter().map(|v| (0.0, (v.upper - v.lower) / v.step)).collect();
    let to_y =
        |x: &[f64]| -> Vec<f64> { origin.variables.iter().zip(x).map(|(v, x)| (x - v.lower) / v.step).collect() };
    // The method runs from the start, and again from next to each saddle point it ends on (a
    // first-order point whose Lagrangian curves down along a free direction: [`SecondOrder`]),
    // at most `MAX_SADDLES` times, within the one budget of analyses.
    let mut from = y0.clone();
    let mut saddles_left = 0;
    let (status, last, second_order) = loop {
        let budget = problem.max_evaluations.saturating_sub(*count.borrow() - 1).max(1);
        let (status, y) = methods::run(method, &evaluate, &span, &from, &bounds, initial.constraints.len(), budget);
        let (status, returned) = match diverged.take() {
            // The iterate is lost: the best (or least infeasible) design seen stands for it.
            Some(analyses) => (
                format!(
                    "{status}, its trial designs non-finite after {analyses} analyses (its subproblem broke down, as \
                     on a violated constraint that the variables do not move)"
                ),
                least.borrow().clone(),
            ),
            None => {
                let x = to_si(&y);
                let returned = evaluate_scaled(problem, origin, &x, scale, gradients)
                    .map_err(|cause| OptimizationError::Design { x, cause })?;
                (status, returned)
            }
        };
        let last = match best.borrow().as_ref() {
            Some(b) if !feasible(&returned) || b.objective < returned.objective => b.clone(),
            // Nothing feasible: the design closest to it, not the method's last iterate.
            None if least.borrow().worst_violation() < returned.worst_violation() => least.borrow().clone(),
            _ => returned,
        };
        // A derivative-free run has no gradients: one more (uncounted) evaluation with them, so
        // that the final design's KKT residual can be checked like that of a gradient-based run;
        // a design with a repeated drive frequency has none, and keeps its values alone.
        let last = if gradients {
            last
        } else {
            match evaluate_scaled(problem, origin, &last.x, scale, true) {
                Ok(with_rates) => with_rates,
                Err(AnalysisError::RepeatedDriveFrequency) => last,
                Err(cause) => return Err(OptimizationError::Design { x: last.x.clone(), cause }),
            }
        };
        let status = match saddles_left {
            0 => status,
            n => format!("{status} (after leaving {n} saddle point(s))"),
        };
        // The probes are analyses too: counted and observed, within the budget.
        let left = |count: &RefCell<usize>| problem.max_evaluations.saturating_sub(*count.borrow());
        let probe = SecondOrder::probe(origin, &last, left(&count), |x| {
            let e = evaluate_scaled(problem, origin, x, scale, true).ok()?;
            *count.borrow_mut() += 1;
            observe(start, *count.borrow(), &e);
            Some(e)
        });
        let SecondOrder::Curvature { direction, .. } = &probe else { break (status, last, probe) };
        if !probe.is_saddle() || saddles_left == MAX_SADDLES {
            break (status, last, probe);
        }
        // A step along the direction of negative curvature, either way (at a saddle the
        // gradient along it vanishes), as long as it gains: the next run starts there.
        let here = to_y(&last.x);
        let step = |t: f64| -> Vec<f64> {
            let x: Vec<f64> = last.x.iter().zip(direction).map(|(x, d)| x + t * d).collect();
            to_y(&to_si(&to_y(&x)))
        };
        let trials = left(&count).min(4);
        let gain = [0.1, -0.1, 0.03, -0.03].into_iter().take(trials).map(step).find(|y| {
            let e = evaluate(y);
            y != &here && feasible(&e) && e.objective < last.objective
        });
        match gain {
            Some(y) => {
                saddles_left += 1;
                from = y;
            }
            None => break (status, last, probe),
        }
    };
    let evaluations = count.into_inner();
    let tube = origin.tube_at(&last.x);
    let warnings = design_warnings(&tube, problem.pressure_mass_flow);
    Ok(OptimizationResult {
        start,
        method,
        status,
        tube,
        warnings,
        initial,
        last,
        evaluations,
        failed: failed.into_inner(),
        seconds: started.elapsed().as_secs_f64(),
        second_order,
        saddles_left,
    })
}
