//! The commands' computations, shared by the command line and the Python module: what
//! `analyze` and `optimize` compute for a tube or a problem, before it is printed, and the
//! parameter and criterion lists that `gradcheck` and the gradients take.

use super::gradients::Gradients;
use crate::analysis::{analyze_mesh, analyze_with_state, Analysis, AnalysisError, Options};
use crate::design::criteria::criteria_under;
use crate::design::measures::Measures;
use crate::design::optimize::{self, Method, MethodRuns, Observer, OptimizationError};
use crate::design::problem::Problem;
use crate::design::rates::HandRates;
use crate::design::ties::Tie;
use crate::design::{Criteria, Criterion, Selection};
use crate::sensitivity::{Parameter, ParameterError};
use crate::tube::{Invalid, Tube, LIMITS};
use crate::verification::accuracy::{accuracy, Accuracy, AccuracyError};
use crate::verification::check::listed_modes;
use crate::verification::check::GradientCheck;

/// What `analyze` computes beyond omega, z and the criteria.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AnalyzeRequest {
    /// How many of the lowest modes to list.
    pub modes: usize,
    /// Mass flow of the pressure drop (kg/s); the tube's `fluid.mass_flow` if `None`.
    pub pressure_flow: Option<f64>,
    /// The hand-derived gradient of every criterion to every parameter.
    pub gradients: bool,
    /// The discretization error estimate.
    pub accuracy: bool,
}

impl Default for AnalyzeRequest {
    fn default() -> Self {
        AnalyzeRequest { modes: Options::default().mode_count, pressure_flow: None, gradients: false, accuracy: false }
    }
}

/// Why a command's computation failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RunError {
    /// A value given with the request is out of range.
    #[error(transparent)]
    Invalid(#[from] Invalid),
    /// The analysis failed.
    #[error(transparent)]
    Analysis(#[from] AnalysisError),
    /// A parameter name is bad.
    #[error(transparent)]
    Parameter(#[from] ParameterError),
    /// A criterion name is bad.
    #[error("{0}")]
    Criterion(String),
    /// An optimization failed.
    #[error("starting from {start}: {cause}")]
    Optimization {
        /// The start's tube file.
        start: String,
        /// What went wrong.
        cause: OptimizationError,
    },
}

/// Everything `analyze` reports on a tube.
#[derive(Clone, Debug)]
pub struct AnalyzeReport {
    /// The analysis.
    pub analysis: Analysis,
    /// The design criteria, the pressure drop at the requested flow.
    pub criteria: Criteria,
    /// Every criterion's gradient, if requested.
    pub gradients: Option<Gradients>,
    /// The discretization error estimate, if requested; the reason it could not be made (a
    /// refined mesh's analysis failed) is reported beside the analysis, which holds.
    pub accuracy: Option<Result<Accuracy, AccuracyError>>,
}

/// The mass flow of the pressure drop (kg/s): `given` (`--pressure-flow`) in the range a tube
/// file accepts, or the tube's.
fn checked_flow(tube: &Tube<f64>, given: Option<f64>) -> Result<f64, RunError> {
    Ok(match given {
        Some(flow) => LIMITS.mass_flow.check("--pressure-flow", flow)?,
        None => tube.fluid.mass_flow,
    })
}

/// Run `analyze` on `tube`; `progress` is told the gradients' parameters done, after each
/// parameter or a node's six.
pub fn analyze_report(
    tube: &Tube<f64>,
    request: &AnalyzeRequest,
    progress: crate::Progress<'_>,
) -> Result<AnalyzeReport, RunError> {
    let flow = checked_flow(tube, request.pressure_flow)?;
    let options = Options { mode_count: request.modes };
    let (analysis, selection, gradients) = if request.gradients {
        // Every criterion the report lists, to every parameter.
        let (analysis, selection, gradients) =
            solved_gradients(tube, &options, Parameter::all(tube), None, flow, progress)?;
        (analysis, selection, Some(gradients))
    } else {
        let analysis = analyze_mesh(tube, tube.path.mesh(), &options)?;
        let selection = Selection::of(&analysis);
        (analysis, selection, None)
    };
    let criteria = criteria_under(tube, &analysis, &selection, flow);
    let accuracy = request.accuracy.then(|| accuracy(tube));
    Ok(AnalyzeReport { analysis, criteria, gradients, accuracy })
}

/// The analysis, its [`Selection`] and the hand-derived gradient of `criteria` (every criterion
/// of the listed modes if `None`) over `parameters`, the pressure drop at `flow` (kg/s).
fn solved_gradients(
    tube: &Tube<f64>,
    options: &Options,
    parameters: Vec<Parameter>,
    criteria: Option<Vec<Criterion>>,
    flow: f64,
    progress: crate::Progress<'_>,
) -> Result<(Analysis, Selection, Gradients), RunError> {
    // The gradients need the solved state (elements, transfer functions, eigenpairs).
    let (analysis, state) = analyze_with_state(tube, tube.path.mesh(), options)?;
    let selection = Selection::of(&analysis);
    // Only the criteria the tube has (a finite value): every one of them for `None`, and a named
    // one it lacks is refused, as the gradient check refuses it.
    let measures = Measures::of(&analysis, &tube.fluid, flow);
    let present = |c: &Criterion| c.value(&measures, &selection).is_finite();
    let criteria = match criteria {
        None => Criterion::all(analysis.modes.len()).into_iter().filter(present).collect(),
        Some(named) => match lacking(named.iter().filter(|c| !present(c))) {
            Some(message) => return Err(RunError::Criterion(message)),
            None => named,
        },
    };
    let rates = HandRates::new(tube, &analysis, &state, flow, &criteria)?;
    let table = rates.criteria(&parameters, &criteria, &selection, progress);
    let ties = Tie::of(&criteria, &measures, &selection);
    Ok((analysis, selection, Gradients { parameters, criteria, table, ties }))
}

/// The hand-derived gradients of the named criteria over the named parameters (lists or
/// `all`; `all` criteria are those of `analyze --gradients`) with `modes` listed modes, the
/// pressure drop at `pressure_flow` (kg/s; the tube's mass flow if `None`), as
/// `analyze --gradients --modes --pressure-flow` computes them.
pub fn gradients_report(
    tube: &Tube<f64>,
    parameters: &str,
    criteria: &str,
    modes: usize,
    pressure_flow: Option<f64>,
    progress: crate::Progress<'_>,
) -> Result<Gradients, RunError> {
    let options = Options { mode_count: modes };
    let parameters = parameters_named(tube, parameters)?;
    let criteria = if criteria.trim() == "all" {
        None
    } else {
        Some(criteria_listed(criteria, modes.max(tube.drive_mode)).map_err(RunError::Criterion)?)
    };
    let flow = checked_flow(tube, pressure_flow)?;
    Ok(solved_gradients(tube, &options, parameters, criteria, flow, progress)?.2)
}

/// The parameters named by a comma-separated list, or every parameter for `all`.
pub fn parameters_named(tube: &Tube<f64>, list: &str) -> Result<Vec<Parameter>, ParameterError> {
    if list.trim() == "all" {
        return Ok(Parameter::all(tube));
    }
    let parameters: Vec<Parameter> =
        list.split(',').map(|name| Parameter::parse(name.trim(), tube)).collect::<Result<_, _>>()?;
    match first_repeated(&parameters) {
        Some(p) => Err(ParameterError { name: p.name(), message: "is named twice".to_string() }),
        None => Ok(parameters),
    }
}

/// The first item of `items` that an earlier one equals.
fn first_repeated<T: PartialEq>(items: &[T]) -> Option<&T> {
    items.iter().enumerate().find(|(i, x)| items[..*i].contains(x)).map(|(_, x)| x)
}

/// Refuse the criteria named one by one in `list` that the gradient check `check` of `criteria`
/// left out because the tube lacks them (with the reason); `all`, every criterion of any tube,
/// leaves them out without a word.
pub fn refuse_absent(check: &GradientCheck, criteria: &[Criterion], list: &str) -> Result<(), String> {
    if list.trim() == "all" {
        return Ok(());
    }
    lacking(criteria.iter().filter(|c| check.skipped.contains(&c.name()))).map_or(Ok(()), Err)
}

/// `this tube has no NAME (why), ...` for the criteria `absent`, if there are any.
fn lacking<'a>(absent: impl Iterator<Item = &'a Criterion>) -> Option<String> {
    let names: Vec<String> = absent.map(|c| format!("{} ({})", c.name(), c.why_absent())).collect();
    (!names.is_empty()).then(|| format!("this tube has no {}", names.join(", ")))
}

/// The criteria named by a comma-separated list, or every criterion for `all` (the modes of a
/// gradient check listed).
pub fn criteria_named(tube: &Tube<f64>, list: &str) -> Result<Vec<Criterion>, String> {
    criteria_listed(list, listed_modes(tube))
}

/// The criteria named by a comma-separated list, or every criterion for `all`, with `modes`
/// listed modes (`mode.J.omega` for J up to it).
fn criteria_listed(list: &str, modes: usize) -> Result<Vec<Criterion>, String> {
    if list.trim() == "all" {
        return Ok(Criterion::all(modes));
    }
    let criteria: Vec<Criterion> =
        list.split(',').map(|name| Criterion::parse(name.trim(), modes)).collect::<Result<_, _>>()?;
    match first_repeated(&criteria) {
        Some(c) => Err(format!("`{}` is named twice", c.name())),
        None => Ok(criteria),
    }
}

/// Run `optimize`: every start of `problem` with each of `methods`, the runs per method. A
/// start that cannot run is reported in its method's runs ([`MethodRuns::failed`]); only a
/// method that could run from no start is an error (the first start's failure).
pub fn optimize_report(
    problem: &Problem,
    methods: &[Method],
    observe: Observer<'_>,
) -> Result<Vec<MethodRuns>, RunError> {
    methods
        .iter()
        .map(|&method| {
            let mut runs = optimize::optimize_starts(problem, method, observe);
            if runs.results.is_empty() {
                if let Some((k, cause)) = runs.failed.drain(..).next() {
                    return Err(RunError::Optimization {
                        start: problem.starts[k].tube_file.display().to_string(),
                        cause,
                    });
                }
            }
            Ok(runs)
        })
        .collect()
}
