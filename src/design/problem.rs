//! The optimization problem file (TOML): the starting tube, the design variables with bounds,
//! the objective and the constraints on the design criteria. SI units.
//!
//! ```toml
//! tube = "sultan_hemp_utube.toml"   # relative to this file
//! objective = "maximize z"          # or "minimize CRITERION"; any criterion name
//! pressure_mass_flow = 1.0          # kg/s at which pressure_drop is evaluated
//! constraints = ["omega >= 150", "pressure_drop <= 3 * start", "outlet == start"]
//! [[variable]]
//! name = "segment.0.length"
//! lower = 0.1
//! upper = 0.9
//! ```
//!
//! A constraint is `CRITERION <= BOUND`, `>=` or `==`; the bound is a number, `start` (the
//! criterion's value on the starting tube) or `N * start`; a vector name (`outlet`,
//! `outlet_direction`, `envelope.min`, `envelope.max`, `extent`) stands for its three axes.

use super::criterion::Criterion;
use super::measures::{Measures, Selection};
use crate::analysis::{analyze_with_state, Options};
use crate::input::{load_tube, InputError};

use crate::sensitivity::{Parameter, ParameterError};
use crate::tube::{Tube, LIMITS};
use serde::Deserialize;
use std::path::Path;

/// The objective: a criterion to maximize or minimize.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Objective {
    /// The criterion (its active member if it is a least or largest value).
    pub criterion: Criterion,
    /// Maximize (`true`) or minimize.
    pub maximize: bool,
}

/// A design variable: a section or path parameter with bounds (SI).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Variable {
    /// The parameter.
    pub parameter: Parameter,
    /// Lower bound.
    pub lower: f64,
    /// Upper bound.
    pub upper: f64,
}

/// How a constraint relates a criterion to its bound.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Relation {
    /// `criterion <= bound`.
    AtMost,
    /// `criterion >= bound`.
    AtLeast,
    /// `criterion == bound` (within [`super::optimize::EQUALITY_TOLERANCE`] of `scale`).
    Equal,
}

impl Relation {
    /// `<=`, `>=` or `==`.
    pub fn symbol(&self) -> &'static str {
        match self {
            Relation::AtMost => "<=",
            Relation::AtLeast => ">=",
            Relation::Equal => "==",
        }
    }
}

/// A constraint on a criterion, with the bound resolved to SI.
#[derive(Clone, Debug, PartialEq)]
pub struct Constraint {
    /// The constrained criterion.
    pub criterion: Criterion,
    /// Its relation to the bound.
    pub relation: Relation,
    /// The bound (SI units of the criterion).
    pub bound: f64,
    /// Scale of the constraint's violation: the larger of `|bound|` and a natural size of the
    /// criterion (the tube's size for a position or length, 1 for a ratio, else its value on
    /// the starting tube).
    pub scale: f64,
    /// The constraint as written, with the criterion's name, e.g. `outlet.x == start`.
    pub label: String,
}

/// A complete optimization problem.
#[derive(Clone, Debug, PartialEq)]
pub struct Problem {
    /// The starting tube.
    pub tube: Tube<f64>,
    /// The starting tube's file, as named by the problem file (relative to its folder).
    pub tube_file: std::path::PathBuf,
    /// What to optimize.
    pub objective: Objective,
    /// Design variables.
    pub variables: Vec<Variable>,
    /// Constraints.
    pub constraints: Vec<Constraint>,
    /// Mass flow at which the pressure drop is evaluated (kg/s).
    pub pressure_mass_flow: f64,
    /// Largest number of function evaluations.
    pub max_evaluations: usize,
}

/// A problem with a problem file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ProblemError {
    /// The tube file it names is missing or bad.
    #[error("{file}: tube: {cause}")]
    Tube {
        /// Problem file.
        file: String,
        /// What is wrong with the tube file.
        cause: InputError,
    },
    /// A variable name is bad.
    #[error("{file}: {cause}")]
    Parameter {
        /// Problem file.
        file: String,
        /// The parameter error.
        cause: ParameterError,
    },
    /// Anything else, with the key.
    #[error("{file}: {key}: {message}")]
    Invalid {
        /// Problem file.
        file: String,
        /// The offending key.
        key: String,
        /// What is wrong.
        message: String,
    },
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ProblemFile {
    tube: String,
    #[serde(default = "default_objective")]
    objective: String,
    #[serde(default = "default_evaluations")]
    max_evaluations: usize,
    pressure_mass_flow: Option<f64>,
    variable: Vec<VariableFile>,
    #[serde(default)]
    constraints: Vec<String>,
}

fn default_objective() -> String {
    "maximize z".to_string()
}

fn default_evaluations() -> usize {
    200
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct VariableFile {
    name: String,
    lower: f64,
    upper: f64,
}

/// Largest `max_evaluations` of a problem file.
pub const MAX_EVALUATIONS: usize = 10_000;

/// Number of modes listed for the criteria of a problem.
const LISTED_MODES: usize = 6;

/// The criteria a name stands for: the criterion itself, or the three axes of a vector name
/// (`outlet`, `outlet_direction`, `envelope.min`, `envelope.max`, `extent`).
fn criteria_named(name: &str) -> Result<Vec<Criterion>, String> {
    Criterion::parse(name, LISTED_MODES).map(|c| vec![c]).or_else(|error| {
        ["x", "y", "z"]
            .iter()
            .map(|axis| Criterion::parse(&format!("{name}.{axis}"), LISTED_MODES))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|_| error)
    })
}

/// The bound of a constraint's right-hand side: `NUMBER`, `start` or `NUMBER * start`, where
/// `start` is the criterion's value on the starting tube.
fn bound(text: &str, start: f64) -> Result<f64, String> {
    let number = |t: &str| t.trim().parse::<f64>().ok().filter(|x| x.is_finite());
    let parts: Vec<&str> = text.split('*').map(str::trim).collect();
    match parts.as_slice() {
        ["start"] => Ok(start),
        [factor, "start"] => {
            number(factor).map(|f| f * start).ok_or_else(|| format!("`{factor}` is not a finite number"))
        }
        [value] => number(value).ok_or_else(|| format!("`{value}` is not a finite number, `start` or `N * start`")),
        _ => Err(format!("`{text}`: the bound is a number, `start` or `N * start`")),
    }
}

/// Read and validate a problem file; the tube file is found relative to it.
pub fn load_problem(path: &Path) -> Result<Problem, ProblemError> {
    let file = path.display().to_string();
    let invalid =
        |key: &str, message: String| ProblemError::Invalid { file: file.clone(), key: key.to_string(), message };
    let text = std::fs::read_to_string(path).map_err(|e| invalid("(file)", format!("cannot read: {e}")))?;
    let raw: ProblemFile =
        toml::from_str(&text).map_err(|e| invalid("(syntax)", e.to_string().trim_end().to_string()))?;
    if raw.tube.trim().is_empty() {
        return Err(invalid("tube", "is empty: give the tube file's path, relative to this problem file".to_string()));
    }
    let tube_file = tube_path(path, &raw.tube);
    let tube = load_tube(&tube_file).map_err(|cause| ProblemError::Tube { file: file.clone(), cause })?;
    let objective = match raw.objective.split_once(' ') {
        Some((sense @ ("maximize" | "minimize"), name)) => match Criterion::parse(name.trim(), LISTED_MODES) {
            Ok(criterion) => Objective { criterion, maximize: sense == "maximize" },
            Err(message) => return Err(invalid("objective", message)),
        },
        _ => {
            return Err(invalid(
                "objective",
                format!(
                    "`{}`: write \"maximize CRITERION\" or \"minimize CRITERION\", e.g. \"maximize z\"",
                    raw.objective
                ),
            ))
        }
    };
    if raw.variable.is_empty() {
        return Err(invalid("variable", "the problem needs at least one [[variable]]".to_string()));
    }
    let mut variables = Vec::new();
    for (i, v) in raw.variable.iter().enumerate() {
        let key = format!("variable[{i}]");
        let parameter =
            Parameter::parse(&v.name, &tube).map_err(|cause| ProblemError::Parameter { file: file.clone(), cause })?;
        if let Parameter::NodePosition { .. } | Parameter::NodeRotation { .. } = parameter {
            return Err(invalid(
                &key,
                format!(
                    "`{}`: node parameters cannot be written back as a tube file; use path dimensions and diameters",
                    v.name
                ),
            ));
        }
        if !(v.lower.is_finite() && v.upper.is_finite()) || v.lower >= v.upper {
            return Err(invalid(
                &key,
                format!("bounds must be finite with lower < upper, got {}..{}", v.lower, v.upper),
            ));
        }
        let nominal = parameter.nominal(&tube);
        if nominal < v.lower || nominal > v.upper {
            return Err(invalid(
                &key,
                format!("infeasible start: `{}` = {nominal} is outside {}..{}", v.name, v.lower, v.upper),
            ));
        }
        // The variable alone must not leave the valid range of a tube (every limit is an
        // interval in one variable, so its two bounds decide).
        for (side, bound) in [("lower", v.lower), ("upper", v.upper)] {
            if let Err(e) = parameter.shaped_tube(&tube, bound - nominal).validate() {
                return Err(invalid(
                    &format!("{key}.{side}"),
                    format!("`{}` = {bound} would make an invalid tube: {e}", v.name),
                ));
            }
        }
        variables.push(Variable { parameter, lower: v.lower, upper: v.upper });
    }
    let pressure_mass_flow = LIMITS
        .mass_flow
        .check("pressure_mass_flow", raw.pressure_mass_flow.unwrap_or(tube.fluid.mass_flow))
        .map_err(|e| invalid(&e.key, e.message))?;
    if !(1..=MAX_EVALUATIONS).contains(&raw.max_evaluations) {
        return Err(invalid(
            "max_evaluations",
            format!("must be 1 ..= {MAX_EVALUATIONS} analyses, got {}", raw.max_evaluations),
        ));
    }
    let (start, _) = analyze_with_state(&tube, tube.path.mesh(), &Options::default())
        .map_err(|e| invalid("tube", format!("the starting tube cannot be analysed: {e}")))?;
    let measures = Measures::of(&start, &tube.fluid, pressure_mass_flow);
    let selection = Selection::of(&start);
    let nodes = &start.mesh.nodes;
    let size = nodes.iter().map(|n| (n.position - nodes[0].position).norm()).fold(0.0, f64::max);
    let mut constraints: Vec<Constraint> = Vec::new();
    for (i, line) in raw.constraints.iter().enumerate() {
        let key = format!("constraints[{i}]");
        let found =
            ["<=", ">=", "=="].iter().find_map(|op| line.split_once(op).map(|(l, r)| (*op, l.trim(), r.trim())));
        let Some((op, name, rhs)) = found else {
            return Err(invalid(&key, format!("`{line}`: write \"CRITERION <= BOUND\" (or >=, ==)")));
        };
        let relation = match op {
            "<=" => Relation::AtMost,
            ">=" => Relation::AtLeast,
            _ => Relation::Equal,
        };
        for criterion in criteria_named(name).map_err(|m| invalid(&key, m))? {
            let value = criterion.value(&measures, &selection);
            if !value.is_finite() {
                return Err(invalid(&key, format!("the starting tube has no {} to constrain", criterion.name())));
            }
            let bound = bound(rhs, value).map_err(|m| invalid(&key, m))?;
            let natural = match criterion.unit() {
                "m" => size,
                "1" => 1.0,
                _ => value.abs(),
            };
            let scale = bound.abs().max(natural).max(f64::MIN_POSITIVE);
            let label = format!("{} {op} {rhs}", criterion.name());
            let new = Constraint { criterion, relation, bound, scale, label };
            if let Some(other) = constraints.iter().find(|c| c.criterion == criterion && contradict(c, &new)) {
                return Err(invalid(&key, format!("`{}` contradicts `{}`", new.label, other.label)));
            }
            constraints.push(new);
        }
    }
    Ok(Problem {
        tube,
        tube_file,
        objective,
        variables,
        constraints,
        pressure_mass_flow,
        max_evaluations: raw.max_evaluations,
    })
}

/// The tube file named by a problem file, relative to the problem file's folder.
fn tube_path(problem: &Path, tube: &str) -> std::path::PathBuf {
    problem.parent().unwrap_or(Path::new(".")).join(tube)
}

/// Whether two constraints on the same criterion leave no value that satisfies both.
fn contradict(a: &Constraint, b: &Constraint) -> bool {
    let range = |c: &Constraint| match c.relation {
        Relation::AtMost => (f64::NEG_INFINITY, c.bound),
        Relation::AtLeast => (c.bound, f64::INFINITY),
        Relation::Equal => (c.bound, c.bound),
    };
    let ((lo_a, hi_a), (lo_b, hi_b)) = (range(a), range(b));
    lo_a.max(lo_b) > hi_a.min(hi_b)
}
