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

use super::criteria::{design_warnings, SensorView};
use super::criterion::{Aggregate, Criterion};
use super::measures::{Measures, Selection};
use super::problem::{Constraint, Problem, Relation, Start};
use super::rates::HandRates;
use crate::analysis::{analyze_mesh, analyze_with_state, AnalysisError, Options};
use crate::tube::Tube;
use std::cell::RefCell;
use std::rc::Rc;

/// Half-width of an equality constraint, relative to its scale (a pair of inequalities).
pub const EQUALITY_TOLERANCE: f64 = 1e-7;
/// Largest scaled constraint value of a design counted as feasible.
pub const FEASIBILITY_TOLERANCE: f64 = 1e-6;

/// One constraint `g <= 0` at a design.
#[derive(Clone, Debug, PartialEq)]
pub struct ConstraintValue {
    /// What it constrains, e.g. `omega >= 150`, `envelope.max.y <= 0.9 [sample 64]`.
    pub name: String,
    /// `g` (scaled; feasible when `<= 0`).
    pub value: f64,
    /// `dg/dx` over the problem's (unscaled, SI) variables.
    pub gradient: Vec<f64>,
    /// Whether it is one side of an equality (then active wherever the design is feasible).
    pub equality: bool,
}

/// Objective, constraints and their gradients at one design.
#[derive(Clone, Debug, PartialEq)]
pub struct Evaluation {
    /// Design variables (SI).
    pub x: Vec<f64>,
    /// Objective to minimize (scaled, `1` or `-1` at the start).
    pub objective: f64,
    /// Its gradient over the SI variables.
    pub gradient: Vec<f64>,
    /// The constraints.
    pub constraints: Vec<ConstraintValue>,
    /// The values of the objective's and the constraints' criteria (SI).
    pub criteria: Vec<(Criterion, f64)>,
    /// Drive frequency (rad/s).
    pub omega: f64,
    /// Measurement sensitivity (rad s/kg).
    pub z: f64,
    /// Pressure drop at the problem's pressure mass flow (Pa).
    pub pressure_drop: f64,
    /// How the sensors see the drive mode.
    pub sensors: SensorView,
    /// Whether `gradient` and the constraints' gradients hold the rates (a derivative-free
    /// evaluation leaves them zero).
    pub has_gradients: bool,
    /// Why the model could not analyse this trial design, if it could not: the other fields are
    /// then the start's, with a penalty objective and constraints, and the design is infeasible.
    pub refused: Option<String>,
}

impl Evaluation {
    /// The objective criterion's value (SI, unscaled).
    pub fn objective_value(&self) -> f64 {
        self.criteria[0].1
    }

    /// The largest constraint value (feasible when `<= 0`); 0 for a problem without constraints,
    /// where nothing is violated; infinite for a design the model refused.
    pub fn worst_violation(&self) -> f64 {
        if self.refused.is_some() {
            return f64::INFINITY;
        }
        self.worst_constraint().map_or(0.0, |c| c.value)
    }

    /// The constraint of the largest value ([`Evaluation::worst_violation`]), if any.
    pub fn worst_constraint(&self) -> Option<&ConstraintValue> {
        self.constraints.iter().reduce(|a, b| if b.value > a.value { b } else { a })
    }
}

impl Start {
    /// The tube at design `x` (SI values of the variables).
    pub fn tube_at(&self, x: &[f64]) -> Tube<f64> {
        self.variables.iter().zip(x).fold(self.tube.clone(), |tube, (v, &value)| {
            let delta = value - v.parameter.nominal(&tube);
            v.parameter.shaped_tube(&tube, delta)
        })
    }

    /// The variables' values on the starting tube (SI).
    pub fn x0(&self) -> Vec<f64> {
        self.variables.iter().map(|v| v.parameter.nominal(&self.tube)).collect()
    }

    /// Why the variables' box holds tubes the model refuses, if it does where the bounds of
    /// several variables meet (each variable alone keeps the tube valid, the problem checks): the
    /// wall at every inner diameter's upper bound and every outer diameter's lower bound. Trial
    /// designs there are refused and counted infeasible.
    pub fn box_warning(&self) -> Option<String> {
        use crate::sensitivity::{Diameter, Parameter};
        if !self.variables.iter().any(|v| matches!(v.parameter, Parameter::Section { .. })) {
            return None;
        }
        let corner: Vec<f64> = self
            .variables
            .iter()
            .map(|v| match v.parameter {
                Parameter::Section { diameter: Diameter::Inner, .. } => v.upper,
                Parameter::Section { diameter: Diameter::Outer, .. } => v.lower,
                _ => v.parameter.nominal(&self.tube),
            })
            .collect();
        let invalid = self.tube_at(&corner).validate().err()?;
        Some(format!(
            "the variables' box holds invalid tubes: with every inner diameter at its upper bound and every outer \
             diameter at its lower bound, {invalid}; trial designs there are refused (counted infeasible)"
        ))
    }

    /// Why a node offset variable's bounds hold tubes the model refuses, if they do: along its
    /// axis, between its bounds (the other variables at their start), the node meets a
    /// neighbour, an element shorter than the smallest length (1e-6 m) that the analysis
    /// refuses. Each bound alone may be valid (the valid offsets of a node are not an interval):
    /// the chord of each of its elements moves linearly with the offset, so its least length
    /// between the bounds is that of the segment between the two bounds' chords.
    pub fn collapse_warning(&self) -> Option<String> {
        use crate::sensitivity::Parameter;
        let collapsed: Vec<String> = self
            .variables
            .iter()
            .filter_map(|v| {
                let Parameter::NodePosition { node, .. } = v.parameter else { return None };
                // The others at their start: the starting tube with this one changed.
                let nominal = v.parameter.nominal(&self.tube);
                let mesh_at = |value: f64| v.parameter.shaped_tube(&self.tube, value - nominal).path.mesh();
                let (low, high) = (mesh_at(v.lower), mesh_at(v.upper));
                let chord = |m: &crate::geometry::Mesh<f64>, e: usize| m.nodes[e + 1].position - m.nodes[e].position;
                // Each of the node's two elements that collapses, where.
                let met: Vec<String> = [node - 1, node]
                    .into_iter()
                    .filter_map(|e| {
                        let (p, d) = (chord(&low, e), chord(&high, e) - chord(&low, e));
                        let s =
                            if d.norm_squared() > 0.0 { (-p.dot(&d) / d.norm_squared()).clamp(0.0, 1.0) } else { 0.0 };
                        let least = (p + d * s).norm();
                        (least < crate::tube::LIMITS.length.min).then(|| {
                            let at = v.as_written(v.lower + s * (v.upper - v.lower));
                            format!("{} {at:.4e} m (element {e})", v.bounds_kind())
                        })
                    })
                    .collect();
                (!met.is_empty()).then(|| format!("`{}` {}", v.parameter.name(), met.join(" and ")))
            })
            .collect();
        let more = match collapsed.len() {
            n if n > 3 => format!(" and {} more", n - 3),
            _ => String::new(),
        };
        (!collapsed.is_empty()).then(|| {
            format!(
                "{} node offset variable(s) can bring an element's two nodes together between their bounds: {}{more}; \
                 trial designs there are refused (counted infeasible): keep each node's bounds short of its neighbours",
                collapsed.len(),
                collapsed[..collapsed.len().min(3)].join(", ")
            )
        })
    }
}

/// A criterion's members at a design, with their gradients over the variables (zero without
/// gradients).
struct Members {
    values: Vec<f64>,
    gradients: Vec<Vec<f64>>,
}

impl Members {
    /// The members of `criterion` on `measures`, with their gradients over the `n` variables
    /// from `table` (`[member][variable]`, [`HandRates::member_rates`]; zero without).
    fn of(
        criterion: &Criterion,
        measures: &Measures<f64>,
        s: &Selection,
        table: Option<Vec<Vec<f64>>>,
        n: usize,
    ) -> Self {
        let values = criterion.members(measures, s);
        let gradients = table.unwrap_or_else(|| vec![vec![0.0; n]; values.len()]);
        Members { values, gradients }
    }
}

/// The inequalities `g <= 0` of one constraint at a design.
fn inequalities(
    c: &Constraint,
    members: &Members,
    selection: &Selection,
    n: usize,
    push: &mut dyn FnMut(ConstraintValue),
) {
    let equality = c.relation == Relation::Equal;
    let mut push =
        |name: String, value: f64, gradient: Vec<f64>| push(ConstraintValue { name, value, gradient, equality });
    let criterion = c.criterion;
    let every = matches!(
        (criterion.aggregate(), c.relation),
        (Aggregate::Min, Relation::AtLeast) | (Aggregate::Max, Relation::AtMost)
    );
    let indices: Vec<usize> =
        if every { (0..members.values.len()).collect() } else { vec![criterion.active(&members.values)] };
    for k in indices {
        let name =
            if every { format!("{} [{}]", c.label, criterion.member_name(k, selection)) } else { c.label.clone() };
        let Some(&value) = members.values.get(k).filter(|v| v.is_finite()) else {
            // A member this design does not have (a straight element's bend radius): satisfied.
            push(name, -1.0, vec![0.0; n]);
            continue;
        };
        let scaled = |sign: f64| {
            (
                sign * (value - c.bound) / c.scale,
                members.gradients[k].iter().map(|d| sign * d / c.scale).collect::<Vec<_>>(),
            )
        };
        match c.relation {
            Relation::AtMost => {
                let (g, grad) = scaled(1.0);
                push(name, g, grad);
            }
            Relation::AtLeast => {
                let (g, grad) = scaled(-1.0);
                push(name, g, grad);
            }
            Relation::Equal => {
                for (sign, side) in [(1.0, "upper"), (-1.0, "lower")] {
                    let (g, grad) = scaled(sign);
                    push(format!("{name} ({side})"), g - EQUALITY_TOLERANCE, grad);
                }
            }
        }
    }
}

/// Evaluate the objective (divided by `objective_scale`) and the constraints at `x`, with
/// their gradients when `gradients` (a derivative-free method asks for values only; its
/// gradients are then zero).
fn evaluate_scaled(
    problem: &Problem,
    start: &Start,
    x: &[f64],
    objective_scale: f64,
    gradients: bool,
) -> Result<Evaluation, AnalysisError> {
    let tube = start.tube_at(x);
    // The rates need the solved state; a derivative-free evaluation takes the fast analysis,
    // which also serves a repeated drive frequency (a straight tube), whose mode has no rates.
    let (analysis, state) = if gradients {
        let (analysis, state) = analyze_with_state(&tube, tube.path.mesh(), &Options::default())?;
        (analysis, Some(state))
    } else {
        (analyze_mesh(&tube, tube.path.mesh(), &Options::default())?, None)
    };
    let flow = problem.pressure_mass_flow;
    let n = x.len();
    let measures = Measures::of(&analysis, &tube.fluid, flow);
    let selection = Selection::of(&analysis);
    // The objective's criterion, then each constraint's.
    let read: Vec<Criterion> =
        std::iter::once(problem.objective.criterion).chain(problem.constraints.iter().map(|c| c.criterion)).collect();
    let mut tables = match &state {
        Some(state) => {
            let parameters: Vec<_> = start.variables.iter().map(|v| v.parameter).collect();
            HandRates::new(&tube, &analysis, state, flow, &read)?.member_rates(&parameters, &read, &selection)
        }
        None => Vec::new(),
    }
    .into_iter();
    let mut members = |c: &Criterion| Members::of(c, &measures, &selection, tables.next(), n);
    let goal = &problem.objective;
    let sense = if goal.maximize { -1.0 } else { 1.0 };
    let objective_members = members(&goal.criterion);
    let active = goal.criterion.active(&objective_members.values);
    let objective = sense * objective_members.values[active] / objective_scale;
    let gradient = objective_members.gradients[active].iter().map(|d| sense * d / objective_scale).collect();
    let mut constraints = Vec::new();
    let mut push = |c: ConstraintValue| constraints.push(c);
    let mut criteria = vec![(goal.criterion, goal.criterion.value(&measures, &selection))];
    for c in &problem.constraints {
        inequalities(c, &members(&c.criterion), &selection, n, &mut push);
        if criteria.iter().all(|(criterion, _)| *criterion != c.criterion) {
            criteria.push((c.criterion, c.criterion.value(&measures, &selection)));
        }
    }
    Ok(Evaluation {
        x: x.to_vec(),
        objective,
        gradient,
        constraints,
        criteria,
        omega: analysis.omega,
        z: analysis.sensitivity,
        pressure_drop: measures.pressure_drop,
        sensors: SensorView::of(&tube, &analysis),
        has_gradients: gradients,
        refused: None,
    })
}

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
    /// What `analyze` warns of on the optimized tube ([`design_warnings`]).
    pub warnings: Vec<String>,
}

/// The most memory a method's dense working arrays may take (bytes), SLSQP's with the
/// constraint gradients the evaluations hold: beyond it an optimization is refused up front
/// ([`OptimizationError::TooLarge`]) instead of running out of memory (or for hours: SLSQP's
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

/// The objective and the constraints of `problem` (objective unscaled) at design `x` of
/// `start`, with gradients if asked: e.g. to check a written tube against the problem, as a
/// start without variables.
pub fn evaluate(problem: &Problem, start: &Start, x: &[f64], gradients: bool) -> Result<Evaluation, AnalysisError> {
    evaluate_scaled(problem, start, x, 1.0, gradients)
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
    let bytes = match method {
        Method::Slsqp => slsqp_bytes(variables, rows, raw.constraints.iter().filter(|c| c.equality).count()),
        Method::Cobyla => cobyla_bytes(variables, rows),
    };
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
        let (evaluate, span) = (&evaluate, &span);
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
    let bounds: Vec<(f64, f64)> = origin.variables.iter().map(|v| (0.0, (v.upper - v.lower) / v.step)).collect();
    let m = initial.constraints.len();
    let outcome = match method {
        Method::Slsqp => {
            let closures: Vec<_> = (0..m).map(constraint).collect();
            let cons: Vec<&dyn slsqp::Func<()>> = closures.iter().map(|c| c as &dyn slsqp::Func<()>).collect();
            let tolerances = slsqp::StopTols { ftol_rel: 1e-10, xtol_rel: 1e-10, ..slsqp::StopTols::default() };
            slsqp::minimize(objective, &y0, &bounds, &cons, (), problem.max_evaluations, Some(tolerances))
                .map(|(status, y, _)| (format!("{status:?}"), y))
                .map_err(|(status, y, _)| (format!("{status:?}"), y))
        }
        Method::Cobyla => {
            // COBYLA wants c(x) >= 0.
            let value = |k: usize| {
                let evaluate = &evaluate;
                move |y: &[f64], _: &mut ()| -> f64 { -evaluate(y).constraints[k].value }
            };
            let closures: Vec<_> = (0..m).map(value).collect();
            let cons: Vec<&dyn cobyla::Func<()>> = closures.iter().map(|c| c as &dyn cobyla::Func<()>).collect();
            let tolerances = cobyla::StopTols { ftol_rel: 1e-10, xtol_rel: 1e-10, ..cobyla::StopTols::default() };
            let f = |y: &[f64], _: &mut ()| evaluate(y).objective;
            let start = cobyla::RhoBeg::All(0.05);
            cobyla::minimize(f, &y0, &bounds, &cons, (), problem.max_evaluations, start, Some(tolerances))
                .map(|(status, y, _)| (format!("{status:?}"), y))
                .map_err(|(status, y, _)| (format!("{status:?}"), y))
        }
    };
    let (status, y) = match outcome {
        Ok(pair) | Err(pair) => pair,
    };
    let (status, returned) = match diverged.into_inner() {
        // The iterate is lost: the best (or least infeasible) design seen stands for it.
        Some(analyses) => (
            format!(
                "{status}, its trial designs non-finite after {analyses} analyses (its subproblem broke down, as on \
                 a violated constraint that the variables do not move)"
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
    let least = least.into_inner();
    let last = match best.into_inner() {
        Some(b) if !feasible(&returned) || b.objective < returned.objective => b,
        // Nothing feasible: the design closest to it, not the method's last iterate.
        None if least.worst_violation() < returned.worst_violation() => least,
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
    })
}

/// A design the model cannot analyse (e.g. a tube turned into a mechanism by a long trial
/// step), at `x`, refused for `why`: worse than the start `initial` and violating everything,
/// so that the line search steps back.
fn refused(initial: &Evaluation, x: Vec<f64>, why: String) -> Evaluation {
    let mut bad = initial.clone();
    bad.x = x;
    bad.refused = Some(why);
    bad.objective = initial.objective.abs() * 1e3 + 1.0;
    bad.gradient.iter_mut().for_each(|g| *g = 0.0);
    for c in &mut bad.constraints {
        c.value = 1.0;
        c.gradient.iter_mut().for_each(|g| *g = 0.0);
    }
    bad
}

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
