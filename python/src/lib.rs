//! The Python module `coriolis._core`: the command line's computations ([`coriolis::report`])
//! behind five functions that take a tube (a file, a TOML text or its JSON form) or a problem
//! file and return the JSON text of the matching command; `coriolis/__init__.py` turns it into
//! dictionaries with numpy arrays. An error is a `ValueError` with the command line's message.
//! Each computation runs off the Python thread ([`interruptible`]): other Python threads go on
//! meanwhile, and Ctrl-C returns at once and stops the computation.

use coriolis::design::optimize::Method;
use coriolis::design::problem::load_problem;
use coriolis::report::{self, run};
use coriolis::Tube;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{channel, RecvTimeoutError};
use std::sync::Arc;
use std::time::Duration;

/// How often a waiting call looks for a signal (Ctrl-C) from Python.
const SIGNAL_POLL: Duration = Duration::from_millis(50);

/// Set when the Python call waiting for a job was interrupted: the job stops at its next
/// progress report ([`Cancel::check`]).
#[derive(Clone, Default)]
struct Cancel(Arc<AtomicBool>);

/// The payload a cancelled job unwinds with.
struct Cancelled;

impl Cancel {
    /// Stop the job if its call was interrupted: its thread unwinds (no panic message, nothing
    /// written anywhere) and the result nobody waits for is never computed.
    fn check(&self) {
        if self.0.load(Ordering::Relaxed) {
            std::panic::resume_unwind(Box::new(Cancelled));
        }
    }
}

/// Run `job` on a thread of its own while the calling Python thread waits without the GIL,
/// looking for signals: other Python threads run meanwhile, and a KeyboardInterrupt (or any
/// signal handler's exception) is raised at once, the job told to stop at its next progress
/// report ([`Cancel`]; a gradient check or an optimization stops within one parameter or one
/// iteration, a plain analysis runs to its end). A job that panics gives a `RuntimeError`, not
/// a crash.
fn interruptible<T: Send + 'static>(
    py: Python<'_>,
    job: impl FnOnce(Cancel) -> PyResult<T> + Send + 'static,
) -> PyResult<T> {
    let (sender, mut receiver) = channel();
    let cancel = Cancel::default();
    let token = cancel.clone();
    std::thread::spawn(move || {
        let _ = sender.send(job(token));
    });
    loop {
        let (back, received) = py.detach(move || {
            let received = receiver.recv_timeout(SIGNAL_POLL);
            (receiver, received)
        });
        receiver = back;
        match received {
            Ok(result) => return result,
            Err(RecvTimeoutError::Timeout) => {
                if let Err(signal) = py.check_signals() {
                    cancel.0.store(true, Ordering::Relaxed);
                    return Err(signal);
                }
            }
            Err(RecvTimeoutError::Disconnected) => {
                return Err(PyRuntimeError::new_err("the computation stopped without a result (an internal error)"))
            }
        }
    }
}

/// A tube given as `kind` `"path"` (a tube file), `"toml"` (its text) or `"json"` (its JSON form,
/// the tube-file schema as a dictionary), with the label its errors name.
fn tube_of(kind: &str, source: &str) -> PyResult<(Tube<f64>, String)> {
    let fail = |e: String| PyValueError::new_err(e);
    match kind {
        "path" => Ok((coriolis::load_tube(Path::new(source)).map_err(|e| fail(e.to_string()))?, source.to_string())),
        "toml" => Ok((coriolis::parse_tube(source, "<tube>").map_err(|e| fail(e.to_string()))?, "<tube>".to_string())),
        "json" => {
            let value: toml::Value =
                serde_json::from_str(source).map_err(|e| fail(format!("<tube>: not a tube-file dictionary: {e}")))?;
            let text = toml::to_string(&value).map_err(|e| fail(format!("<tube>: {e}")))?;
            Ok((coriolis::parse_tube(&text, "<tube>").map_err(|e| fail(e.to_string()))?, "<tube>".to_string()))
        }
        other => Err(fail(format!("unknown tube kind `{other}`"))),
    }
}

/// The JSON text of a report, refused (like the command line) if it holds a non-finite number.
fn text_of(label: &str, value: &serde_json::Value) -> PyResult<String> {
    if let Some(path) = report::first_null(value) {
        return Err(PyValueError::new_err(format!("{label}: the result holds a non-finite number at {path}")));
    }
    serde_json::to_string(value).map_err(|e| PyValueError::new_err(e.to_string()))
}

/// `modes` in the range the command line accepts.
fn checked_modes(modes: usize) -> PyResult<usize> {
    if (1..=coriolis::analysis::MAX_MODES).contains(&modes) {
        Ok(modes)
    } else {
        Err(PyValueError::new_err(format!("modes: must be 1 ..= {}, got {modes}", coriolis::analysis::MAX_MODES)))
    }
}

/// `pressure_flow` (kg/s) in the range the command line's `--pressure-flow` accepts.
fn checked_pressure_flow(flow: Option<f64>) -> PyResult<Option<f64>> {
    flow.map(|q| coriolis::tube::LIMITS.mass_flow.check("pressure_flow", q))
        .transpose()
        .map_err(|e| PyValueError::new_err(e.to_string()))
}

/// `analyze`: the JSON of `coriolis analyze --json` (with `accuracy` if asked); `pressure_flow`
/// is the flow of the pressure drop (kg/s, `--pressure-flow`).
#[pyfunction]
#[pyo3(signature = (kind, source, modes, pressure_flow, accuracy))]
fn analyze(
    py: Python<'_>,
    kind: String,
    source: String,
    modes: usize,
    pressure_flow: Option<f64>,
    accuracy: bool,
) -> PyResult<String> {
    let (modes, pressure_flow) = (checked_modes(modes)?, checked_pressure_flow(pressure_flow)?);
    interruptible(py, move |cancel| {
        let (tube, label) = tube_of(&kind, &source)?;
        let request = run::AnalyzeRequest { modes, pressure_flow, gradients: false, accuracy };
        let result = run::analyze_report(&tube, &request, &mut |_| cancel.check())
            .map_err(|e| PyValueError::new_err(format!("{label}: analysis failed: {e}")))?;
        text_of(&label, &result.json(Path::new(&label), &tube))
    })
}

/// `gradients`: `{parameters, parameter_units, criteria, criterion_units, jacobian}` with
/// `jacobian[criterion][parameter]` (SI per SI), the values of `analyze --gradients` with
/// `--modes` and `--pressure-flow`.
#[pyfunction]
#[pyo3(signature = (kind, source, params, criteria, modes, pressure_flow))]
fn gradients(
    py: Python<'_>,
    kind: String,
    source: String,
    params: String,
    criteria: String,
    modes: usize,
    pressure_flow: Option<f64>,
) -> PyResult<String> {
    let (modes, pressure_flow) = (checked_modes(modes)?, checked_pressure_flow(pressure_flow)?);
    interruptible(py, move |cancel| {
        let (tube, label) = tube_of(&kind, &source)?;
        let g = run::gradients_report(&tube, &params, &criteria, modes, pressure_flow, &mut |_| cancel.check())
            .map_err(|e| PyValueError::new_err(format!("{label}: gradients failed: {e}")))?;
        let jacobian: Vec<Vec<f64>> =
            (0..g.criteria.len()).map(|c| g.table.iter().map(|row| row[c]).collect()).collect();
        let value = serde_json::json!({
            "parameters": g.parameters.iter().map(|p| p.name()).collect::<Vec<_>>(),
            "parameter_units": g.parameters.iter().map(|p| p.unit()).collect::<Vec<_>>(),
            "criteria": g.criteria.iter().map(|c| c.name()).collect::<Vec<_>>(),
            "criterion_units": g.criteria.iter().map(|c| c.unit()).collect::<Vec<_>>(),
            "jacobian": jacobian,
        });
        text_of(&label, &value)
    })
}

/// `gradcheck`: the JSON of `coriolis gradcheck --json`.
#[pyfunction]
fn gradcheck(py: Python<'_>, kind: String, source: String, params: String, criteria_list: String) -> PyResult<String> {
    interruptible(py, move |cancel| {
        let (tube, label) = tube_of(&kind, &source)?;
        let fail = |e: String| PyValueError::new_err(format!("{label}: gradient check: {e}"));
        let parameters = run::parameters_named(&tube, &params).map_err(|e| fail(e.to_string()))?;
        let criteria = run::criteria_named(&tube, &criteria_list).map_err(fail)?;
        let check =
            coriolis::verification::check::gradient_check(&tube, &parameters, &criteria, &mut |_| cancel.check())
                .map_err(|e| fail(e.to_string()))?;
        run::refuse_absent(&check, &criteria, &criteria_list).map_err(fail)?;
        text_of(&label, &report::gradcheck_json(&check))
    })
}

/// `sweep`: the JSON of `coriolis sweep TUBE --param NAME --json` over `steps` points between
/// the `ends` (factors, or with `absolute` values; a factor not given at its default, as the
/// command line takes it), with `notes` for default ends taken in short of the valid range.
#[pyfunction]
fn sweep(
    py: Python<'_>,
    kind: String,
    source: String,
    param: String,
    ends: (Option<f64>, Option<f64>),
    steps: usize,
    absolute: bool,
) -> PyResult<String> {
    let (from, to) = ends;
    use coriolis::sensitivity::sweep::{factors_or_default, sweep, Span};
    interruptible(py, move |cancel| {
        let (tube, label) = tube_of(&kind, &source)?;
        let fail = |e: String| PyValueError::new_err(format!("{label}: sweep: {e}"));
        let parameter =
            coriolis::sensitivity::Parameter::parse(param.trim(), &tube).map_err(|e| fail(e.to_string()))?;
        let (span, clipped) = match (absolute, from, to) {
            (true, Some(from), Some(to)) => (Span::Values(from, to), Vec::new()),
            (true, ..) => return Err(fail("absolute needs from_ and to, the values at the ends".to_string())),
            (false, ..) => factors_or_default(&tube, &parameter, from, to),
        };
        let swept = sweep(&tube, &parameter, span, steps, &mut |_| cancel.check()).map_err(|e| match e {
            coriolis::sensitivity::sweep::SweepError::ZeroNominal(..) => {
                fail(format!("{e}; sweep its values with absolute=True, from_=A, to=B (in {})", parameter.unit()))
            }
            e => fail(e.to_string()),
        })?;
        let flag = |first: bool| if first { "from_" } else { "to" };
        let notes: Vec<String> = clipped.iter().map(|end| end.describe(flag(end.first), &parameter)).collect();
        text_of(&label, &report::sweep_json(&parameter, &swept, &notes))
    })
}

/// `optimize`: the JSON of `coriolis optimize PROBLEM --json` (`method` `slsqp` or `cobyla`,
/// or both with `compare`), and the optimized tube file's text (the best start's, of the first
/// method).
#[pyfunction]
fn optimize(py: Python<'_>, problem: String, method: String, compare: bool) -> PyResult<(String, String)> {
    let first = match method.as_str() {
        "slsqp" => Method::Slsqp,
        "cobyla" => Method::Cobyla,
        other => return Err(PyValueError::new_err(format!("method: `{other}`: write \"slsqp\" or \"cobyla\""))),
    };
    interruptible(py, move |cancel| {
        let parsed = load_problem(Path::new(&problem)).map_err(|e| PyValueError::new_err(e.to_string()))?;
        let methods = if compare {
            vec![first, if first == Method::Slsqp { Method::Cobyla } else { Method::Slsqp }]
        } else {
            vec![first]
        };
        let runs = run::optimize_report(&parsed, &methods, &|_, _, _| cancel.check())
            .map_err(|e| PyValueError::new_err(format!("{problem}: optimization: {e}")))?;
        let best = coriolis::design::optimize::best(&parsed, &runs[0].results)
            .ok_or_else(|| PyValueError::new_err(format!("{problem}: optimization: no result")))?;
        let tube = report::optimized_tube_file(Path::new(&problem), &parsed, best);
        Ok((text_of(&problem, &report::optimize_runs_json(&parsed, &runs))?, tube))
    })
}

/// The native part of the `coriolis` Python package.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(analyze, m)?)?;
    m.add_function(wrap_pyfunction!(gradients, m)?)?;
    m.add_function(wrap_pyfunction!(gradcheck, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(optimize, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
