//! The optimization problem file (TOML): the starting tube, the design variables with bounds,
//! the objective and the constraints on the design criteria. SI units.

use crate::input::{load_tube, InputError};
use crate::sensitivity::{Parameter, ParameterError};
use crate::tube::Tube;
use nalgebra::Vector3;
use serde::Deserialize;
use std::path::Path;

/// What to optimize.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Objective {
    /// Maximize the measurement sensitivity z.
    MaximizeSensitivity,
    /// Maximize the time lag z / omega.
    MaximizeTimeLag,
    /// Minimize the pressure drop at the problem's pressure mass flow.
    MinimizePressureDrop,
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

/// Constraints on the criteria; absent ones do not apply.
#[derive(Clone, Debug, PartialEq)]
pub struct Constraints {
    /// Lowest drive frequency (rad/s).
    pub min_omega: Option<f64>,
    /// Every other listed mode at least this relative distance from the drive frequency.
    pub min_mode_separation: Option<f64>,
    /// Largest pressure drop (Pa) at `pressure_mass_flow` (the file may give it as a factor of
    /// the starting tube's, `max_pressure_drop_factor`).
    pub max_pressure_drop: Option<f64>,
    /// Mass flow of the pressure-drop constraint (kg/s).
    pub pressure_mass_flow: f64,
    /// The centreline inside this box (m): lower corner.
    pub box_min: Option<Vector3<f64>>,
    /// Upper corner (m).
    pub box_max: Option<Vector3<f64>>,
    /// Keep the outlet clamp where it is.
    pub fix_outlet: bool,
    /// Every arc's radius at least this many outer diameters.
    pub min_bend_radius_diameters: Option<f64>,
    /// The smallest clearance at least this many outer diameters (of the first segment).
    pub min_clearance_diameters: Option<f64>,
}

/// A complete optimization problem.
#[derive(Clone, Debug, PartialEq)]
pub struct Problem {
    /// The starting tube.
    pub tube: Tube<f64>,
    /// What to optimize.
    pub objective: Objective,
    /// Design variables.
    pub variables: Vec<Variable>,
    /// Constraints.
    pub constraints: Constraints,
    /// Largest number of SLSQP function evaluations.
    pub max_evaluations: usize,
}

/// A problem with a problem file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ProblemError {
    /// The tube file it names is bad.
    #[error(transparent)]
    Tube(#[from] InputError),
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
    variable: Vec<VariableFile>,
    #[serde(default)]
    constraints: ConstraintsFile,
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

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct ConstraintsFile {
    min_omega: Option<f64>,
    min_mode_separation: Option<f64>,
    max_pressure_drop: Option<f64>,
    max_pressure_drop_factor: Option<f64>,
    pressure_mass_flow: Option<f64>,
    box_min: Option<[f64; 3]>,
    box_max: Option<[f64; 3]>,
    #[serde(default)]
    fix_outlet: bool,
    min_bend_radius_diameters: Option<f64>,
    min_clearance_diameters: Option<f64>,
}

/// Read and validate a problem file; the tube file is found relative to it.
pub fn load_problem(path: &Path) -> Result<Problem, ProblemError> {
    let file = path.display().to_string();
    let invalid =
        |key: &str, message: String| ProblemError::Invalid { file: file.clone(), key: key.to_string(), message };
    let text = std::fs::read_to_string(path).map_err(|e| invalid("(file)", format!("cannot read: {e}")))?;
    let raw: ProblemFile =
        toml::from_str(&text).map_err(|e| invalid("(syntax)", e.to_string().trim_end().to_string()))?;
    let tube = load_tube(&path.parent().unwrap_or(Path::new(".")).join(&raw.tube))?;
    let objective = match raw.objective.as_str() {
        "maximize z" => Objective::MaximizeSensitivity,
        "maximize time_lag" => Objective::MaximizeTimeLag,
        "minimize pressure_drop" => Objective::MinimizePressureDrop,
        other => {
            return Err(invalid(
                "objective",
                format!("`{other}`: use \"maximize z\", \"maximize time_lag\" or \"minimize pressure_drop\""),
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
        if let Parameter::Section { diameter: crate::sensitivity::Diameter::Outer, segment } = parameter {
            let inner = tube.path.segments[segment.unwrap_or(0)].section.inner_diameter;
            if v.lower <= inner {
                return Err(invalid(
                    &key,
                    format!("the outer diameter's lower bound {} must exceed the inner diameter {inner} m", v.lower),
                ));
            }
        }
        variables.push(Variable { parameter, lower: v.lower, upper: v.upper });
    }
    let c = raw.constraints;
    for (key, value) in [
        ("constraints.min_omega", c.min_omega),
        ("constraints.max_pressure_drop", c.max_pressure_drop),
        ("constraints.max_pressure_drop_factor", c.max_pressure_drop_factor),
        ("constraints.pressure_mass_flow", c.pressure_mass_flow),
    ] {
        if value.is_some_and(|x| !(x.is_finite() && x > 0.0)) {
            return Err(invalid(key, "must be a positive number".to_string()));
        }
    }
    if c.min_mode_separation.is_some_and(|x| !(x.is_finite() && (0.0..1.0).contains(&x))) {
        return Err(invalid("constraints.min_mode_separation", "must be a fraction in [0, 1)".to_string()));
    }
    let (box_min, box_max) = (c.box_min.map(Vector3::from), c.box_max.map(Vector3::from));
    if let (Some(lo), Some(hi)) = (box_min, box_max) {
        if (0..3).any(|k| lo[k] >= hi[k]) {
            return Err(invalid(
                "constraints.box_min",
                format!("must lie below box_max on every axis ({lo:?} vs {hi:?})"),
            ));
        }
    }
    if c.max_pressure_drop.is_some() && c.max_pressure_drop_factor.is_some() {
        return Err(invalid(
            "constraints.max_pressure_drop_factor",
            "give max_pressure_drop or the factor, not both".to_string(),
        ));
    }
    let pressure_mass_flow = c.pressure_mass_flow.unwrap_or(tube.fluid.mass_flow);
    // A factor is relative to the starting tube's pressure drop at the same flow.
    let max_pressure_drop = c.max_pressure_drop.or_else(|| {
        c.max_pressure_drop_factor.map(|factor| {
            let mesh = tube.path.mesh();
            let lengths: Vec<f64> = crate::analysis::elements(&mesh, &tube.material, &tube.fluid)
                .iter()
                .map(|e| e.initial_length)
                .collect();
            factor * super::pressure::pressure_drop(&mesh, &lengths, &tube.fluid, pressure_mass_flow).pascal
        })
    });
    let constraints = Constraints {
        min_omega: c.min_omega,
        min_mode_separation: c.min_mode_separation,
        max_pressure_drop,
        pressure_mass_flow,
        box_min,
        box_max,
        fix_outlet: c.fix_outlet,
        min_bend_radius_diameters: c.min_bend_radius_diameters,
        min_clearance_diameters: c.min_clearance_diameters,
    };
    Ok(Problem { tube, objective, variables, constraints, max_evaluations: raw.max_evaluations })
}
