//! The objective and the constraints of a problem at one design, with their gradients from the
//! hand-derived rates of the criteria ([`HandRates`]): each constraint written `g(x) <= 0` and
//! scaled by its bound, one inequality per member where a least value is kept from below (or a
//! largest from above), else for the active member.

use crate::analysis::{analyze_mesh, analyze_with_state, AnalysisError, Options};
use crate::design::criteria::SensorView;
use crate::design::criterion::{Aggregate, Criterion};
use crate::design::measures::{Measures, Selection};
use crate::design::problem::{Constraint, Problem, Relation, Start};
use crate::design::rates::HandRates;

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
pub(super) fn evaluate_scaled(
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

/// The objective and the constraints of `problem` (objective unscaled) at design `x` of
/// `start`, with gradients if asked: e.g. to check a written tube against the problem, as a
/// start without variables.
pub fn evaluate(problem: &Problem, start: &Start, x: &[f64], gradients: bool) -> Result<Evaluation, AnalysisError> {
    evaluate_scaled(problem, start, x, 1.0, gradients)
}

/// A design the model cannot analyse (e.g. a tube turned into a mechanism by a long trial
/// step), at `x`, refused for `why`: worse than the start `initial` and violating everything,
/// so that the line search steps back.
pub(super) fn refused(initial: &Evaluation, x: Vec<f64>, why: String) -> Evaluation {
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
