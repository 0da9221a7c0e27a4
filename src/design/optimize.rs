//! Gradient-based shape optimization (SLSQP, from the `slsqp` crate) with the hand-derived
//! derivatives of z and omega and the rates of the design criteria. The core evaluates and
//! solves; progress output is left to an observer passed in by the caller.
//!
//! Variables are scaled to `[0, 1]` over their bounds; the objective to `1` at the start;
//! every constraint is written `g(x) <= 0` and scaled to order one.

use super::criteria::SAMPLES_PER_ELEMENT;
use super::criteria::{centreline, clearance_pair};
use super::pressure::pressure_drop;
use super::problem::{Objective, Problem};
use super::rates::{criteria_rate, CriteriaRate};
use crate::analysis::{analyze_mesh, AnalysisError, Options};
use crate::geometry::euler::rotation_matrix;
use crate::geometry::SegmentShape;
use crate::sensitivity::hand::HandSensitivity;
use crate::sensitivity::{Diameter, Dimension, Parameter};
use crate::tube::Tube;
use nalgebra::Vector3;
use std::cell::RefCell;

/// Relative tolerance of the outlet-position constraint (a pair of inequalities).
pub const OUTLET_TOLERANCE: f64 = 1e-7;
/// Largest scaled constraint value of a design counted as feasible.
pub const FEASIBILITY_TOLERANCE: f64 = 1e-6;

/// One constraint `g <= 0` at a design.
#[derive(Clone, Debug, PartialEq)]
pub struct ConstraintValue {
    /// What it constrains, e.g. `min_omega`, `box_max.y`.
    pub name: String,
    /// `g` (scaled; feasible when `<= 0`).
    pub value: f64,
    /// `dg/dx` over the problem's (unscaled, SI) variables.
    pub gradient: Vec<f64>,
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
    /// Drive frequency (rad/s).
    pub omega: f64,
    /// Measurement sensitivity (rad s/kg).
    pub z: f64,
    /// Pressure drop at the problem's pressure mass flow (Pa).
    pub pressure_drop: f64,
}

impl Evaluation {
    /// The largest constraint value (feasible when `<= 0`).
    pub fn worst_violation(&self) -> f64 {
        self.constraints.iter().map(|c| c.value).fold(f64::NEG_INFINITY, f64::max)
    }
}

/// The tube at design `x` (SI values of the variables).
pub fn tube_at(problem: &Problem, x: &[f64]) -> Tube<f64> {
    problem.variables.iter().zip(x).fold(problem.tube.clone(), |tube, (v, &value)| {
        let delta = value - v.parameter.nominal(&tube);
        v.parameter.shaped_tube(&tube, delta)
    })
}

/// Reference values of the start, for scaling.
struct Scales {
    objective: f64,
    outlet: Vector3<f64>,
    outlet_tangent: Vector3<f64>,
    size: f64,
}

/// Evaluate the objective and constraints at `x`, with their gradients when `gradients` (a
/// derivative-free method asks for values only; its gradients are then zero).
fn evaluate_scaled(
    problem: &Problem,
    x: &[f64],
    scales: &Scales,
    gradients: bool,
) -> Result<Evaluation, AnalysisError> {
    let tube = tube_at(problem, x);
    let (analysis, state) = analyze_mesh(&tube, tube.path.mesh(), &Options::default())?;
    let flow = problem.constraints.pressure_mass_flow;
    let n = x.len();
    let (mut d_omega, mut d_z, mut rates) = (Vec::with_capacity(n), Vec::with_capacity(n), Vec::with_capacity(n));
    if gradients {
        let hand = HandSensitivity::new(&tube, &analysis, &state, analysis.phase_difference.signum());
        for v in &problem.variables {
            let (w, z) = hand.derivative(&v.parameter);
            d_omega.push(w);
            d_z.push(z);
            rates.push(criteria_rate(&tube, &analysis, &state, &v.parameter, flow));
        }
    } else {
        let zero = CriteriaRate {
            centreline_length: 0.0,
            pressure_drop: 0.0,
            mode_frequencies: vec![0.0; analysis.modes.len()],
            outlet: Vector3::zeros(),
            outlet_tangent: Vector3::zeros(),
            samples: vec![Vector3::zeros(); 1 + SAMPLES_PER_ELEMENT * analysis.element_lengths.len()],
        };
        (d_omega, d_z, rates) = (vec![0.0; n], vec![0.0; n], vec![zero; n]);
    }
    let (omega, z) = (analysis.omega, analysis.sensitivity);
    let drop = pressure_drop(&analysis.mesh, &analysis.element_lengths, &tube.fluid, flow).pascal;
    let (objective, gradient): (f64, Vec<f64>) = match problem.objective {
        Objective::MaximizeSensitivity => (-z / scales.objective, d_z.iter().map(|d| -d / scales.objective).collect()),
        Objective::MaximizeTimeLag => (
            -z / omega / scales.objective,
            (0..n).map(|i| -(d_z[i] * omega - z * d_omega[i]) / (omega * omega) / scales.objective).collect(),
        ),
        Objective::MinimizePressureDrop => {
            (drop / scales.objective, rates.iter().map(|r| r.pressure_drop / scales.objective).collect())
        }
    };
    let c = &problem.constraints;
    let mut constraints = Vec::new();
    let mut push =
        |name: String, value: f64, gradient: Vec<f64>| constraints.push(ConstraintValue { name, value, gradient });
    if let Some(min) = c.min_omega {
        push("min_omega".into(), 1.0 - omega / min, d_omega.iter().map(|d| -d / min).collect());
    }
    if let Some(separation) = c.min_mode_separation {
        let drive = analysis.drive_mode - 1;
        let w = &state.undamped.omegas;
        for j in (0..analysis.modes.len()).filter(|&j| j != drive) {
            // r = omega_j / omega_d kept outside [1 - s, 1 + s] on the side it starts on.
            let ratio = w[j] / w[drive];
            let d_ratio: Vec<f64> = rates
                .iter()
                .map(|r| (r.mode_frequencies[j] * w[drive] - w[j] * r.mode_frequencies[drive]) / (w[drive] * w[drive]))
                .collect();
            if j > drive {
                push(
                    format!("mode_separation.{}", j + 1),
                    1.0 + separation - ratio,
                    d_ratio.iter().map(|d| -d).collect(),
                );
            } else {
                push(format!("mode_separation.{}", j + 1), ratio - (1.0 - separation), d_ratio);
            }
        }
    }
    if let Some(max) = c.max_pressure_drop {
        push("max_pressure_drop".into(), drop / max - 1.0, rates.iter().map(|r| r.pressure_drop / max).collect());
    }
    let samples = centreline(&analysis.mesh, &analysis.element_lengths);
    for (bound, sign, label) in [(c.box_max, 1.0, "box_max"), (c.box_min, -1.0, "box_min")] {
        let Some(bound) = bound else { continue };
        for axis in 0..3 {
            // The extreme sample along the axis, and its rate.
            let (index, _) = samples
                .iter()
                .enumerate()
                .map(|(i, (_, p))| (i, sign * p[axis]))
                .fold((0, f64::NEG_INFINITY), |best, item| if item.1 > best.1 { item } else { best });
            let value = sign * (samples[index].1[axis] - bound[axis]) / scales.size;
            let grad = rates.iter().map(|r| sign * r.samples[index][axis] / scales.size).collect();
            push(format!("{label}.{}", ["x", "y", "z"][axis]), value, grad);
        }
    }
    // d(D_k)/dx and d(R_k)/dx of each segment, straight from the variables.
    let section_rate = |segment: usize, v: &Parameter| match *v {
        Parameter::Section { diameter: Diameter::Outer, segment: only } => {
            only.is_none_or(|k| k == segment) as u8 as f64
        }
        _ => 0.0,
    };
    if let Some(m) = c.min_bend_radius_diameters {
        for (k, s) in tube.path.segments.iter().enumerate() {
            if let SegmentShape::Arc { radius, .. } = s.shape {
                let d = s.section.outer_diameter;
                let grad = problem
                    .variables
                    .iter()
                    .map(|v| {
                        let d_radius = (v.parameter == Parameter::Segment { segment: k, dimension: Dimension::Radius })
                            as u8 as f64;
                        -d_radius / (m * d) + radius * section_rate(k, &v.parameter) / (m * d * d)
                    })
                    .collect();
                push(format!("bend_radius.{k}"), 1.0 - radius / (m * d), grad);
            }
        }
    }
    if let Some(m) = c.min_clearance_diameters {
        if let Some((i, j, gap)) = clearance_pair(&samples) {
            let d = tube.path.segments[0].section.outer_diameter;
            let unit = (samples[i].1 - samples[j].1) / gap;
            let grad = problem
                .variables
                .iter()
                .zip(&rates)
                .map(|(v, r)| {
                    -unit.dot(&(r.samples[i] - r.samples[j])) / (m * d)
                        + gap * section_rate(0, &v.parameter) / (m * d * d)
                })
                .collect();
            push("clearance".into(), 1.0 - gap / (m * d), grad);
        } else {
            // No part of the tube comes back towards itself: satisfied (the count stays fixed).
            push("clearance".into(), -1.0, vec![0.0; n]);
        }
    }
    if c.fix_outlet {
        // The outlet clamp keeps its position and its direction (tangent e_1).
        let last = &analysis.mesh.nodes[analysis.mesh.nodes.len() - 1];
        let tangent = rotation_matrix(&last.euler).column(0).into_owned();
        for axis in 0..3 {
            for sign in [1.0, -1.0] {
                let suffix = format!("{}{}", ["x", "y", "z"][axis], if sign > 0.0 { "+" } else { "-" });
                let value = sign * (last.position[axis] - scales.outlet[axis]) / scales.size - OUTLET_TOLERANCE;
                let grad = rates.iter().map(|r| sign * r.outlet[axis] / scales.size).collect();
                push(format!("outlet.{suffix}"), value, grad);
                let value = sign * (tangent[axis] - scales.outlet_tangent[axis]) - OUTLET_TOLERANCE;
                let grad = rates.iter().map(|r| sign * r.outlet_tangent[axis]).collect();
                push(format!("outlet_direction.{suffix}"), value, grad);
            }
        }
    }
    Ok(Evaluation { x: x.to_vec(), objective, gradient, constraints, omega, z, pressure_drop: drop })
}

/// The outcome of an optimization.
#[derive(Clone, Debug)]
pub struct OptimizationResult {
    /// SLSQP's verdict, e.g. `FtolReached`, `RoundoffLimited`.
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
}

/// Why an optimization could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OptimizationError {
    /// The start could not be analysed.
    #[error("the starting tube: {0}")]
    Start(AnalysisError),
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

/// Solve `problem` from its starting tube; `observe` sees every new evaluation.
pub fn optimize(
    problem: &Problem,
    method: Method,
    observe: &dyn Fn(usize, &Evaluation),
) -> Result<OptimizationResult, OptimizationError> {
    let gradients = method == Method::Slsqp;
    let x0: Vec<f64> = problem.variables.iter().map(|v| v.parameter.nominal(&problem.tube)).collect();
    let start_nodes = problem.tube.path.mesh().nodes;
    let size = start_nodes.iter().map(|n| (n.position - start_nodes[0].position).norm()).fold(0.0, f64::max);
    let outlet = &start_nodes[start_nodes.len() - 1];
    let unit = Scales {
        objective: 1.0,
        outlet: outlet.position,
        outlet_tangent: rotation_matrix(&outlet.euler).column(0).into_owned(),
        size,
    };
    let raw = evaluate_scaled(problem, &x0, &unit, gradients).map_err(OptimizationError::Start)?;
    let reference = match problem.objective {
        Objective::MaximizeSensitivity => raw.z,
        Objective::MaximizeTimeLag => raw.z / raw.omega,
        Objective::MinimizePressureDrop => raw.pressure_drop,
    };
    let scales = Scales { objective: reference.abs().max(f64::MIN_POSITIVE), ..unit };
    let initial = evaluate_scaled(problem, &x0, &scales, gradients).map_err(OptimizationError::Start)?;
    let span: Vec<f64> = problem.variables.iter().map(|v| v.upper - v.lower).collect();
    let to_si = |y: &[f64]| -> Vec<f64> {
        problem.variables.iter().zip(y).map(|(v, &t)| v.lower + t * (v.upper - v.lower)).collect()
    };
    let cache: RefCell<Option<Evaluation>> = RefCell::new(Some(initial.clone()));
    let count = RefCell::new(1usize);
    // The best feasible design seen: SLSQP may stop with `RoundoffLimited` at a correct optimum
    // and then hands back its start.
    let feasible = |e: &Evaluation| e.worst_violation() <= FEASIBILITY_TOLERANCE;
    let best: RefCell<Option<Evaluation>> = RefCell::new(feasible(&initial).then(|| initial.clone()));
    observe(1, &initial);
    let failed = RefCell::new(0usize);
    let evaluate = |y: &[f64]| -> Evaluation {
        let x = to_si(y);
        if let Some(e) = cache.borrow().as_ref().filter(|e| e.x == x) {
            return e.clone();
        }
        let e = match evaluate_scaled(problem, &x, &scales, gradients) {
            Ok(e) => e,
            Err(_) => {
                // A design the model cannot analyse (e.g. a tube turned into a mechanism by a
                // long trial step): worse than the start and violating everything, so that the
                // line search steps back.
                *failed.borrow_mut() += 1;
                let mut bad = initial.clone();
                bad.x = x.clone();
                bad.objective = initial.objective.abs() * 1e3 + 1.0;
                bad.gradient.iter_mut().for_each(|g| *g = 0.0);
                for c in &mut bad.constraints {
                    c.value = 1.0;
                    c.gradient.iter_mut().for_each(|g| *g = 0.0);
                }
                bad
            }
        };
        *count.borrow_mut() += 1;
        observe(*count.borrow(), &e);
        if feasible(&e) && best.borrow().as_ref().is_none_or(|b| e.objective < b.objective) {
            *best.borrow_mut() = Some(e.clone());
        }
        *cache.borrow_mut() = Some(e.clone());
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
    let y0: Vec<f64> = problem.variables.iter().zip(&x0).map(|(v, x)| (x - v.lower) / (v.upper - v.lower)).collect();
    let bounds = vec![(0.0, 1.0); y0.len()];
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
    let returned = to_si(&y);
    let returned = evaluate_scaled(problem, &returned, &scales, gradients)
        .map_err(|cause| OptimizationError::Design { x: returned, cause })?;
    let last = match best.into_inner() {
        Some(b) if !feasible(&returned) || b.objective < returned.objective => b,
        _ => returned,
    };
    let evaluations = count.into_inner();
    Ok(OptimizationResult {
        status,
        tube: tube_at(problem, &last.x),
        initial,
        last,
        evaluations,
        failed: failed.into_inner(),
    })
}

/// KKT residual of a design: `min |grad f + sum_i mu_i grad g_i| / |grad f|` over multipliers
/// `mu_i >= 0` of the active constraints (`g > -1e-6`; an equality is a pair of them) and of the
/// bounds the design sits on (with the sign that pushes back into the box), in the scaled
/// variables: near 0 at a local optimum, 1 with nothing active. The non-negative least squares is
/// solved by projected gradient iterations (the problems are small). Needs the gradients, i.e.
/// an SLSQP evaluation.
pub fn kkt_residual(problem: &Problem, e: &Evaluation) -> f64 {
    let n = e.x.len();
    let span: Vec<f64> = problem.variables.iter().map(|v| v.upper - v.lower).collect();
    let mut columns: Vec<Vec<f64>> = e
        .constraints
        .iter()
        .filter(|c| c.value > -FEASIBILITY_TOLERANCE)
        .map(|c| (0..n).map(|i| c.gradient[i] * span[i]).collect())
        .collect();
    for (i, v) in problem.variables.iter().enumerate() {
        let unit = |sign: f64| (0..n).map(|k| if k == i { sign } else { 0.0 }).collect::<Vec<f64>>();
        if (e.x[i] - v.lower).abs() <= 1e-9 * span[i] {
            columns.push(unit(-1.0)); // x >= lower, i.e. lower - x <= 0
        }
        if (e.x[i] - v.upper).abs() <= 1e-9 * span[i] {
            columns.push(unit(1.0));
        }
    }
    let g = nalgebra::DVector::from_fn(n, |i, _| e.gradient[i] * span[i]);
    if columns.is_empty() {
        return 1.0;
    }
    let a = nalgebra::DMatrix::from_fn(n, columns.len(), |i, j| columns[j][i]);
    let step = 1.0 / (a.transpose() * &a).norm().max(f64::MIN_POSITIVE);
    let mut mu = nalgebra::DVector::<f64>::zeros(columns.len());
    for _ in 0..20_000 {
        let residual = &g + &a * &mu;
        mu = (&mu - a.transpose() * residual * step).map(|m| m.max(0.0));
    }
    (&g + a * mu).norm() / g.norm().max(f64::MIN_POSITIVE)
}
