//! The optimization problem file (TOML): the starting tube, the design variables with bounds,
//! the objective and the constraints on the design criteria. SI units.
//!
//! ```toml
//! tube = "sultan_hemp_utube.toml"   # relative to this file
//! objective = "maximize z"          # or "minimize CRITERION"; any criterion name
//! pressure_mass_flow = 1.0          # kg/s at which pressure_drop is evaluated
//! design_pressure = 4e6             # Pa, for wall_stress (default: the tube's)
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
//!
//! Instead of `tube`, `starts = ["a.toml", "b.toml"]` lists several starting tubes, each solved
//! on its own; `start` in a bound then means the first one's value, so that all solve the same
//! problem. A variable name may hold `*` for any one part of a name (`node.*.x`: the `x` offset
//! of every free node); `bounds = "position"` makes a node offset's bounds those of the node's
//! coordinate (m), so that `node.*.y` with `lower = 0`, `upper = 0.9` keeps every node in a box.

use super::criterion::Criterion;
use super::measures::{Measures, Selection};
use crate::analysis::{analyze_mesh, Options};
use crate::input::{load_tube, InputError};

use crate::sensitivity::{Dimension, Parameter, ParameterError};
use crate::tube::{shown, Tube, LIMITS};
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

/// A design variable: any shape parameter, with bounds on its value (SI; for a node, on its
/// offset or rotation component).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Variable {
    /// The parameter.
    pub parameter: Parameter,
    /// Lower bound.
    pub lower: f64,
    /// Upper bound.
    pub upper: f64,
    /// The optimizer's unit of the variable: the span of the bounds, or for a node offset the
    /// shorter of its two elements and for a node rotation [`ROTATION_STEP`], if smaller (so
    /// that a first step of the optimizer moves a node by about an element, not across the box).
    pub step: f64,
    /// For `bounds = "position"`: the node's coordinate on the unshaped path (m), which
    /// [`Variable::as_written`] adds to the offset; `None` for bounds on the value itself.
    pub position_origin: Option<f64>,
}

impl Variable {
    /// A value of the variable (its offset, for a node) as its bounds were written: the
    /// node's coordinate (m) for `bounds = "position"`, otherwise the value itself.
    pub fn as_written(&self, value: f64) -> f64 {
        value + self.position_origin.unwrap_or(0.0)
    }

    /// The quantity the bounds were written in: `"position"` (a node's coordinate), `"offset"`
    /// (a node's offset) or `"value"` (any other parameter's value).
    pub fn bounds_kind(&self) -> &'static str {
        match (self.position_origin, self.parameter) {
            (Some(_), _) => "position",
            (None, Parameter::NodePosition { .. }) => "offset",
            (None, _) => "value",
        }
    }
}

/// The optimizer's unit of a node rotation variable (rad).
pub const ROTATION_STEP: f64 = 0.1;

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

/// The smallest angle that scales an angle criterion's objective or violation (rad): a skew
/// or turn bounded by 0 on a tube that has none (rounding, 4e-15 rad) would otherwise count
/// that rounding as a full violation.
pub const ANGLE_SCALE_FLOOR: f64 = 1e-2;

/// The natural size of `criterion` whose value on the starting tube of size `size` (m) is
/// `value`, the least scale of its objective or constraint: the tube's size for a position or
/// length, 1 for a ratio, at least [`ANGLE_SCALE_FLOOR`] for an angle, else its value (an
/// objective or a bound at 0, or at rounding, is then measured on that size, not on itself).
pub fn natural_size(criterion: Criterion, value: f64, size: f64) -> f64 {
    match criterion.unit() {
        "m" => size,
        "1" => 1.0,
        "rad" => value.abs().max(ANGLE_SCALE_FLOOR),
        _ => value.abs(),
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
    /// Scale of the constraint's violation: the larger of `|bound|` and the criterion's
    /// [`natural_size`] on the starting tube.
    pub scale: f64,
    /// The constraint as written, with the criterion's name, e.g. `outlet.x == start`.
    pub label: String,
}

/// One starting tube of a problem, with its variables (a pattern expands on each start's mesh).
#[derive(Clone, Debug, PartialEq)]
pub struct Start {
    /// The starting tube.
    pub tube: Tube<f64>,
    /// The starting tube's file, as named by the problem file (relative to its folder).
    pub tube_file: std::path::PathBuf,
    /// Design variables.
    pub variables: Vec<Variable>,
}

/// A complete optimization problem.
#[derive(Clone, Debug, PartialEq)]
pub struct Problem {
    /// The starting tubes (one, or those of `starts`), the first the reference of `start` bounds.
    pub starts: Vec<Start>,
    /// What to optimize.
    pub objective: Objective,
    /// Constraints.
    pub constraints: Vec<Constraint>,
    /// Mass flow at which the pressure drop is evaluated (kg/s).
    pub pressure_mass_flow: f64,
    /// Largest number of function evaluations.
    pub max_evaluations: usize,
    /// The objective criterion's value on the first start, the reference of `start` bounds and
    /// of the reports' ratios (SI).
    pub reference_objective: f64,
    /// z on the first start (rad s/kg), the reference of the reports' ratios of z.
    pub reference_z: f64,
}

/// A problem with a problem file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ProblemError {
    /// The tube file it names is missing or bad.
    #[error("{file}: {key}: {cause}")]
    Tube {
        /// Problem file.
        file: String,
        /// The key naming the tube file: `tube` or `starts[K]`.
        key: String,
        /// What is wrong with the tube file.
        cause: InputError,
    },
    /// A variable name is bad.
    #[error("{file}: {key}: {cause}")]
    Parameter {
        /// Problem file.
        file: String,
        /// The variable's key (`variable[K].name`, after `starts[J]: ` with several starts).
        key: String,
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
    tube: Option<String>,
    starts: Option<Vec<String>>,
    objective: Option<String>,
    #[serde(default = "default_evaluations")]
    max_evaluations: usize,
    pressure_mass_flow: Option<f64>,
    design_pressure: Option<f64>,
    variable: Vec<VariableFile>,
    #[serde(default)]
    constraints: Vec<String>,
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
    bounds: Option<String>,
}

/// Largest number of starting tubes of a problem file.
pub const MAX_STARTS: usize = 64;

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

/// Read and validate a problem file; the tube files are found relative to it.
pub fn load_problem(path: &Path) -> Result<Problem, ProblemError> {
    let file = path.display().to_string();
    let invalid =
        |key: &str, message: String| ProblemError::Invalid { file: file.clone(), key: key.to_string(), message };
    let text = std::fs::read_to_string(path).map_err(|e| invalid("(file)", format!("cannot read: {e}")))?;
    let raw: ProblemFile = crate::input::from_toml(&text).map_err(|(key, message)| {
        // A tube file given where a problem file belongs: said so, not just its first key.
        let tube_file = crate::input::parse_tube(&text, &file).is_ok();
        let message = match tube_file {
            true => format!(
                "{message}\n(this is a tube file: `optimize` takes a problem file, which names its starting \
                 tube with `tube = \"...\"` and gives `objective`, `constraints` and `[[variable]]`s)"
            ),
            false => message,
        };
        invalid(key.as_deref().unwrap_or("(syntax)"), message)
    })?;
    let named: Vec<(String, &String)> = match (&raw.tube, &raw.starts) {
        (Some(tube), None) => vec![("tube".to_string(), tube)],
        (None, Some(starts)) if !starts.is_empty() && starts.len() <= MAX_STARTS => {
            starts.iter().enumerate().map(|(k, s)| (format!("starts[{k}]"), s)).collect()
        }
        (None, Some(starts)) => {
            return Err(invalid("starts", format!("must list 1 ..= {MAX_STARTS} tube files, got {}", starts.len())))
        }
        (Some(_), Some(_)) => return Err(invalid("starts", "give either `tube` or `starts`, not both".to_string())),
        (None, None) => {
            return Err(invalid(
                "tube",
                "missing: give the starting tube file (or `starts`, a list of them), relative to this problem file"
                    .to_string(),
            ))
        }
    };
    let Some(objective) = &raw.objective else {
        return Err(invalid("objective", "missing: write e.g. objective = \"maximize z\"".to_string()));
    };
    let objective = match objective.split_once(' ') {
        Some((sense @ ("maximize" | "minimize"), name)) => match Criterion::parse(name.trim(), LISTED_MODES) {
            Ok(criterion) => Objective { criterion, maximize: sense == "maximize" },
            Err(message) => return Err(invalid("objective", message)),
        },
        _ => {
            return Err(invalid(
                "objective",
                format!("`{objective}`: write \"maximize CRITERION\" or \"minimize CRITERION\", e.g. \"maximize z\""),
            ))
        }
    };
    if raw.variable.is_empty() {
        return Err(invalid("variable", "the problem needs at least one [[variable]]".to_string()));
    }
    let mut starts = Vec::new();
    let several = named.len() > 1;
    for (key, name) in named {
        if name.trim().is_empty() {
            return Err(invalid(
                &key,
                "is empty: give the tube file's path, relative to this problem file".to_string(),
            ));
        }
        let tube_file = tube_path(path, name);
        let mut tube = load_tube(&tube_file).map_err(|cause| ProblemError::Tube {
            file: file.clone(),
            key: key.clone(),
            cause,
        })?;
        if let Some(pressure) = raw.design_pressure {
            if pressure < 0.0 {
                return Err(invalid(
                    "design_pressure",
                    format!("must be 0 or positive (Pa gauge), got {}", shown(pressure)),
                ));
            }
            tube.fluid.design_pressure =
                LIMITS.design_pressure.check("design_pressure", pressure).map_err(|e| invalid(&e.key, e.message))?;
        }
        let start = if several { format!("{key}: ") } else { String::new() };
        let variables = variables(&raw.variable, &tube, &file, &start)?;
        starts.push(Start { tube, tube_file, variables });
    }
    let tube = &starts[0].tube;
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
    // The first start is the reference of `start` bounds: it must be analysed, and have every
    // criterion the problem names.
    let reference_key = if several { "starts[0]" } else { "tube" };
    let reference = format!("the starting tube {}", starts[0].tube_file.display());
    let reference =
        if several { format!("{reference} (the first start, the reference of `start` bounds)") } else { reference };
    let start = analyze_mesh(tube, tube.path.mesh(), &Options::default())
        .map_err(|e| invalid(reference_key, format!("{reference} cannot be analysed: {e}")))?;
    let measures = Measures::of(&start, &tube.fluid, pressure_mass_flow);
    let selection = Selection::of(&start);
    let goal = objective.criterion;
    if !goal.value(&measures, &selection).is_finite() {
        let (name, why) = (goal.name(), goal.why_absent());
        return Err(invalid("objective", format!("{reference} has no {name} to optimize: {why}")));
    }
    let size = start.mesh.size();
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
                let (name, why) = (criterion.name(), criterion.why_absent());
                return Err(invalid(&key, format!("{reference} has no {name} to constrain: {why}")));
            }
            let bound = bound(rhs, value).map_err(|m| invalid(&key, m))?;
            let scale = bound.abs().max(natural_size(criterion, value, size)).max(f64::MIN_POSITIVE);
            let label = format!("{} {op} {rhs}", criterion.name());
            let new = Constraint { criterion, relation, bound, scale, label };
            if let Some(other) = constraints.iter().find(|c| c.criterion == criterion && contradict(c, &new)) {
                return Err(invalid(&key, format!("`{}` contradicts `{}`", new.label, other.label)));
            }
            constraints.push(new);
        }
    }
    Ok(Problem {
        starts,
        objective,
        constraints,
        pressure_mass_flow,
        max_evaluations: raw.max_evaluations,
        reference_objective: goal.value(&measures, &selection),
        reference_z: start.sensitivity,
    })
}

/// The reminder for an angle bound that reads as degrees: `problem files give angles in rad
/// (15 degrees would be 0.261799 rad)`.
fn in_radians(bound: f64) -> String {
    format!("problem files give angles in rad ({} degrees would be {:.6} rad)", shown(bound), bound.to_radians())
}

impl Problem {
    /// Constraints and variables that are valid but can hardly be meant: a constraint given
    /// twice, an angle bounded beyond a half turn (which it never reaches: degrees written where
    /// problem files take rad), a criterion that is never negative bounded so that every tube, or
    /// none, meets it, an arc's roll bounded beyond a half turn (a roll and the roll a full turn
    /// away are one bend: degrees again).
    pub fn warnings(&self) -> Vec<String> {
        let mut out = Vec::new();
        for (i, c) in self.constraints.iter().enumerate() {
            let same = |d: &Constraint| (d.criterion, d.relation, d.bound) == (c.criterion, c.relation, c.bound);
            if let Some(first) = self.constraints[..i].iter().find(|d| same(d)) {
                let twice = if first.label == c.label { String::new() } else { format!(" (as `{}`)", first.label) };
                out.push(format!("`{}` is given twice{twice}", c.label));
            }
            if c.criterion.unit() == "rad" && c.bound.abs() > std::f64::consts::PI {
                out.push(format!(
                    "`{}`: {} rad is more than a half turn, which {} never reaches: {}",
                    c.label,
                    shown(c.bound),
                    c.criterion.name(),
                    in_radians(c.bound)
                ));
            }
            if c.criterion.nonnegative() {
                let at_least = c.relation == Relation::AtLeast;
                let (every, none) = (at_least && c.bound <= 0.0, !at_least && c.bound < 0.0);
                if every || none {
                    let which = if every { "every" } else { "no" };
                    out.push(format!(
                        "`{}` (a bound of {}) holds for {which} tube: {} is never negative",
                        c.label,
                        shown(c.bound),
                        c.criterion.name()
                    ));
                }
            }
        }
        let rolls = self
            .starts
            .first()
            .into_iter()
            .flat_map(|s| &s.variables)
            .filter(|v| matches!(v.parameter, Parameter::Segment { dimension: Dimension::Roll, .. }));
        for v in rolls {
            if let Some(bound) = [v.lower, v.upper].into_iter().find(|b| b.abs() > std::f64::consts::PI) {
                out.push(format!(
                    "`{}`: a bound of {} rad is more than a half turn, and a roll and the roll a full turn away \
                     are one bend: {}",
                    v.parameter.name(),
                    shown(bound),
                    in_radians(bound)
                ));
            }
        }
        out
    }
}

/// The variables of a problem on one starting tube: patterns expanded, bounds checked.
fn variables(raw: &[VariableFile], tube: &Tube<f64>, file: &str, start: &str) -> Result<Vec<Variable>, ProblemError> {
    let invalid = |key: &str, message: String| ProblemError::Invalid {
        file: file.to_string(),
        key: format!("{start}{key}"),
        message,
    };
    let mesh = tube.path.mesh();
    let mut variables: Vec<(usize, Variable)> = Vec::new();
    for (i, v) in raw.iter().enumerate() {
        let key = format!("variable[{i}]");
        let parameters = if v.name.contains('*') {
            let matching: Vec<Parameter> =
                Parameter::all(tube).into_iter().filter(|p| matches_pattern(&v.name, &p.name())).collect();
            if matching.is_empty() {
                return Err(invalid(&format!("{key}.name"), format!("`{}` matches no parameter of the tube", v.name)));
            }
            matching
        } else {
            vec![Parameter::parse(&v.name, tube).map_err(|cause| ProblemError::Parameter {
                file: file.to_string(),
                key: format!("{start}{key}.name"),
                cause,
            })?]
        };
        if !(v.lower.is_finite() && v.upper.is_finite()) || v.lower >= v.upper {
            return Err(invalid(
                &key,
                format!("bounds must be finite with lower < upper, got {}..{}", shown(v.lower), shown(v.upper)),
            ));
        }
        let of_position = match v.bounds.as_deref() {
            None | Some("offset") => false,
            Some("position") => true,
            Some(other) => {
                return Err(invalid(
                    &format!("{key}.bounds"),
                    format!("`{other}`: write \"offset\" (the default) or \"position\" (node x, y, z only)"),
                ))
            }
        };
        for parameter in parameters {
            let name = parameter.name();
            // A node coordinate's bounds, moved to its offset: position = path position + offset.
            let shift = match parameter {
                Parameter::NodePosition { node, axis } if of_position => {
                    mesh.position(node)[axis] - parameter.nominal(tube)
                }
                _ if of_position => {
                    return Err(invalid(
                        &format!("{key}.bounds"),
                        format!("`{name}`: \"position\" bounds are for node offsets (node.N.x, y, z) only"),
                    ))
                }
                _ => 0.0,
            };
            let (lower, upper) = (v.lower - shift, v.upper - shift);
            if let Some((other, _)) = variables.iter().find(|(_, w)| w.parameter == parameter) {
                return Err(invalid(&key, format!("`{name}` is already a variable (variable[{other}])")));
            }
            let nominal = parameter.single_value(tube).map_err(|cause| ProblemError::Parameter {
                file: file.to_string(),
                key: format!("{start}{key}.name"),
                cause,
            })?;
            if nominal < lower || nominal > upper {
                let unit = parameter.unit();
                // Tube files give angles in degrees, problem bounds in SI (rad).
                let degrees = if unit == "rad" {
                    format!(" ({:.6} deg; bounds are in rad, tube files in degrees)", nominal.to_degrees())
                } else {
                    String::new()
                };
                return Err(invalid(
                    &key,
                    format!(
                        "infeasible start: `{name}` = {} {unit}{degrees} is outside {}..{} {unit}",
                        shown(nominal + shift),
                        shown(v.lower),
                        shown(v.upper)
                    ),
                ));
            }
            // The variable alone must not leave the valid range of a tube (every limit is an
            // interval in one variable, so its two bounds decide).
            for (side, bound) in [("lower", lower), ("upper", upper)] {
                let shaped = parameter.shaped_tube(tube, bound - nominal);
                if let Err(e) = shaped.validate() {
                    // A bound far below the nominal value's rounding reaches the tube as another
                    // number (a length's lower bound 1e-300 as 0): say which.
                    let reached = parameter.nominal(&shaped);
                    let rounded = if reached == bound {
                        String::new()
                    } else {
                        format!(
                            " (in the tube it is {}, the nominal value plus the change, rounded)",
                            shown(reached + shift)
                        )
                    };
                    return Err(invalid(
                        &format!("{key}.{side}"),
                        format!(
                            "`{name}` = {} {}{rounded} would make an invalid tube: {e}",
                            shown(bound + shift),
                            parameter.unit()
                        ),
                    ));
                }
            }
            let span = upper - lower;
            let step = match parameter {
                Parameter::NodePosition { node, .. } => span.min(mesh.shorter_chord_at(node)),
                Parameter::NodeRotation { .. } => span.min(ROTATION_STEP),
                _ => span,
            };
            let position_origin = of_position.then_some(shift);
            variables.push((i, Variable { parameter, lower, upper, step, position_origin }));
        }
    }
    Ok(variables.into_iter().map(|(_, v)| v).collect())
}

/// Whether a parameter name matches a pattern in which `*` stands for any run of characters
/// within one dot-separated part.
fn matches_pattern(pattern: &str, name: &str) -> bool {
    let (pattern, name): (Vec<&str>, Vec<&str>) = (pattern.split('.').collect(), name.split('.').collect());
    pattern.len() == name.len() && pattern.iter().zip(&name).all(|(p, n)| matches_part(p, n))
}

/// Glob match of one part: `*` is any run of characters.
fn matches_part(pattern: &str, text: &str) -> bool {
    match pattern.split_once('*') {
        None => pattern == text,
        Some((head, tail)) => {
            text.starts_with(head)
                && (0..=text.len() - head.len())
                    .any(|k| text.is_char_boundary(head.len() + k) && matches_part(tail, &text[head.len() + k..]))
        }
    }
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
