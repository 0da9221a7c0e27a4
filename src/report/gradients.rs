//! Gradient reports: the hand-derived gradient table of `analyze --gradients` and the three-way
//! table of `gradcheck`.

use crate::design::ties::Tie;
use crate::design::Criterion;
use crate::sensitivity::Parameter;
use crate::verification::check::{
    CheckRow, GradientCheck, DIFFERENCE_NOISE_MARGIN, DIFFERENCE_TOLERANCE, EXACT_NOISE_MARGIN, EXACT_SCATTER_MARGIN,
    EXACT_TOLERANCE, HAND_ROUNDING_NOTE,
};
use serde_json::{json, Value};
use std::fmt::Write;
use std::path::Path;

/// What a failed row whose two exact rates agree means (the table's note on such rows).
const UNRESOLVED_NOTE: &str = "the differences do not resolve the quantity at the steps tried (smaller \
    ones too, where their rounding allowed): a mode that changes places with a close one within the step (see the nearest \
    mode's distance, or two listed modes close together), a kink, or a quantity that changes over a far \
    shorter scale than the shape; the two independent exact rates are then likely right, but the differences \
    do not confirm them, and the row stays a FAIL";

/// The readable gradient-check table.
pub fn gradcheck_text(file: &Path, check: &GradientCheck) -> String {
    let mut out = format!("Gradient check of {}\n", file.display());
    let _ = writeln!(
        out,
        "(the derivatives of the discretized model on this mesh, exact to rounding; how far the mesh's omega and z \
         are from the converged model's is a separate question: `coriolis analyze --accuracy` estimates it)"
    );
    let _ = writeln!(out, "{:<26} {:>14} {:>10}  unit", "criterion", "value", "rounding");
    for n in &check.nominal {
        let _ = writeln!(out, "{:<26} {:>14.6e} {:>10.1e}  {}", n.quantity, n.value, n.rounding, n.unit);
    }
    if !check.skipped.is_empty() {
        let _ = writeln!(out, "not checked (this tube has none): {}", check.skipped.join(", "));
    }
    if !check.ties.is_empty() {
        let names: Vec<String> = check.ties.iter().map(Tie::describe).collect();
        let _ = writeln!(
            out,
            "checked through the active member, which ties others here (the criterion has a kink: the rates are \
             one side's): {}",
            names.join("; ")
        );
    }
    let _ = writeln!(
        out,
        "tolerances: |hand - dual| <= {EXACT_TOLERANCE:e} relative (or {EXACT_NOISE_MARGIN} x the rounding of an exact \
         derivative, or {EXACT_SCATTER_MARGIN} x the measured scatter of the hand-derived or dual one), |hand or dual - fd| <= {DIFFERENCE_TOLERANCE:e} relative (or {DIFFERENCE_NOISE_MARGIN} x the rounding \
         of the difference); the columns hand/dual, hand/fd and dual/fd are the checked ratios |a - b| / max(|b|, \
         floor), the floor being that allowance (not the plain relative difference where a floor takes over); \
         derivatives in the criterion's unit per SI unit of the parameter; a least or largest value is \
         differentiated through its active member"
    );
    let _ = writeln!(
        out,
        "{:<32} {:<26} {:>17} {:>17} {:>17} {:>10} {:>9} {:>9} {:>9}  verdict",
        "parameter", "criterion", "hand", "dual", "fd", "fd step", "hand/dual", "hand/fd", "dual/fd"
    );
    for r in &check.rows {
        let [hand, dual, fd, step, hand_dual, hand_fd, dual_fd] = numbers(r);
        let _ = writeln!(
            out,
            "{:<32} {:<26} {hand:>17.9e} {dual:>17.9e} {fd:>17.9e} {step:>10.2e} {hand_dual:>9.1e} {hand_fd:>9.1e} {dual_fd:>9.1e}  {}",
            format!("{} ({})", r.parameter, r.unit),
            r.quantity,
            if r.pass { "PASS" } else { "FAIL" }
        );
    }
    let imprecise: Vec<_> = check.rows.iter().filter(|r| r.imprecise).collect();
    if let Some(worst) = imprecise.iter().max_by(|a, b| relative_rounding(a).total_cmp(&relative_rounding(b))) {
        let _ = writeln!(
            out,
            "note: {} row(s) carry a measured rounding of the hand-derived rate above {DIFFERENCE_TOLERANCE:e} of \
             the rate (largest {:.1e} relative: {} {}); they are checked within it, and the hand-derived number is \
             good to about that much: {HAND_ROUNDING_NOTE}",
            imprecise.len(),
            relative_rounding(worst),
            worst.parameter,
            worst.quantity
        );
    }
    let unresolved: Vec<_> = check.rows.iter().filter(|r| !r.pass && r.rel_hand_dual <= EXACT_TOLERANCE).collect();
    if let Some(first) = unresolved.first() {
        let _ = writeln!(
            out,
            "note: {} failed row(s) (first: {} {}) have hand-derived and dual rates that agree and differences \
             that do not: {UNRESOLVED_NOTE}",
            unresolved.len(),
            first.parameter,
            first.quantity
        );
    }
    let failed = check.rows.iter().filter(|r| !r.pass).count();
    // The last line in the form "word: N passed, N failed" that test reports close with.
    let _ = writeln!(out, "gradcheck: {} passed, {failed} failed", check.rows.len() - failed);
    out
}

/// Hand-derived gradients of the criteria over the shape parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct Gradients {
    /// The parameters (rows).
    pub parameters: Vec<Parameter>,
    /// The criteria (columns).
    pub criteria: Vec<Criterion>,
    /// `table[parameter][criterion]`, SI per SI unit of the parameter.
    pub table: Vec<Vec<f64>>,
    /// The criteria whose active member ties others at this design: their rates are one
    /// side's ([`Criterion::tied_members`]).
    pub ties: Vec<Tie>,
}

/// The criteria the readable gradient table shows.
const GRADIENT_COLUMNS: [Criterion; 5] =
    [Criterion::Omega, Criterion::Sensitivity, Criterion::TimeLag, Criterion::PressureDrop, Criterion::Length];

/// The readable gradient table: one row per parameter, the columns of `GRADIENT_COLUMNS`.
pub fn gradients_text(g: &Gradients) -> String {
    let columns: Vec<usize> = GRADIENT_COLUMNS.iter().filter_map(|c| g.criteria.iter().position(|k| k == c)).collect();
    // Rounding noise (a planar tube's out-of-plane rates, ~1e-34) prints as 0; the JSON keeps it.
    let noise: Vec<f64> =
        columns.iter().map(|&j| 1e-12 * g.table.iter().map(|row| row[j].abs()).fold(0.0, f64::max)).collect();
    let mut out = String::from(
        "\nGradients (hand-derived; per m, or per rad for angles and rotations; below 1e-12 of the column's \
         largest shown as 0; --json has every criterion, unrounded)\n",
    );
    let _ = write!(out, "{:<32}", "parameter");
    for &j in &columns {
        let c = g.criteria[j];
        let _ = write!(out, " {:>22}", format!("d {} ({})", c.name(), c.unit()));
    }
    out.push('\n');
    for (p, row) in g.parameters.iter().zip(&g.table) {
        let _ = write!(out, "{:<32}", format!("{} ({})", p.name(), p.unit()));
        for (&j, &floor) in columns.iter().zip(&noise) {
            let value = if row[j].abs() <= floor { 0.0 } else { row[j] };
            let _ = write!(out, " {value:>22.6e}");
        }
        out.push('\n');
    }
    if !g.ties.is_empty() {
        let _ = writeln!(out, "{TIES_NOTE}");
        for tie in &g.ties {
            let _ = writeln!(out, "  {}", tie.describe());
        }
    }
    out
}

/// What the gradients of tied criteria mean (the text report's note above them).
pub const TIES_NOTE: &str = "One-sided gradients (in --json): the active member of each least or largest criterion \
    below ties others at this design, where the criterion has a kink; its gradient is the active member's, the \
    rate to one side only (a problem file's lower bound on a least criterion, or upper bound on a largest, constrains every \
    member, which has none)";

/// The ties of [`Gradients::ties`] as JSON: a list of `{criterion, active_member, tied_members,
/// tied_count}` (the first three tied members named).
pub fn ties_json(ties: &[Tie]) -> Value {
    ties.iter()
        .map(|t| {
            json!({
                "criterion": t.criterion.name(),
                "active_member": t.active,
                "tied_members": t.tied,
                "tied_count": t.tied_count,
            })
        })
        .collect()
}

/// The gradients as JSON: a list of `{parameter, unit, derivatives: {criterion: value},
/// derivative_units: {criterion: unit}}` (a derivative's unit: the criterion's per the
/// parameter's, e.g. `rad/s/m`).
pub fn gradients_json(g: &Gradients) -> Value {
    let rows: Vec<Value> = g
        .parameters
        .iter()
        .zip(&g.table)
        .map(|(p, row)| {
            let derivatives: serde_json::Map<String, Value> =
                g.criteria.iter().zip(row).map(|(c, d)| (c.name(), json!(d))).collect();
            let units: serde_json::Map<String, Value> =
                g.criteria.iter().map(|c| (c.name(), json!(format!("{}/{}", c.unit(), p.unit())))).collect();
            json!({ "parameter": p.name(), "unit": p.unit(), "derivatives": derivatives, "derivative_units": units })
        })
        .collect();
    json!(rows)
}

/// The gradient check as JSON: `{"criteria": [...], "skipped", "rows": [...], "all_pass", "imprecise_rows"}`
/// (each row with its `hand_rounding`, in the derivative's unit, and whether it is `imprecise`).
pub fn gradcheck_json(check: &GradientCheck) -> Value {
    let rows: Vec<Value> = check
        .rows
        .iter()
        .map(|r| {
            json!({
                "parameter": r.parameter,
                "unit": r.unit,
                "quantity": r.quantity,
                "quantity_unit": r.quantity_unit,
                "hand": r.hand,
                "dual": r.dual,
                "fd": r.fd,
                "fd_step": r.fd_step,
                "rel_hand_dual": r.rel_hand_dual,
                "rel_hand_fd": r.rel_hand_fd,
                "rel_dual_fd": r.rel_dual_fd,
                "pass": r.pass,
                "hand_rounding": r.hand_rounding,
                "imprecise": r.imprecise,
            })
        })
        .collect();
    let criteria: Vec<Value> = check
        .nominal
        .iter()
        .map(|n| json!({ "quantity": n.quantity, "unit": n.unit, "value": n.value, "rounding": n.rounding }))
        .collect();
    json!({
        "criteria": criteria,
        "skipped": check.skipped,
        "ties": ties_json(&check.ties),
        "rows": rows,
        "all_pass": check.rows.iter().all(|r| r.pass),
        "imprecise_rows": check.rows.iter().filter(|r| r.imprecise).count(),
    })
}

/// The gradient check's rows as CSV (`gradcheck --csv FILE`), one per parameter and criterion.
pub fn gradcheck_csv(check: &GradientCheck) -> String {
    let mut out = String::from(
        "parameter,parameter_unit,criterion,criterion_unit,hand,dual,fd,fd_step,rel_hand_dual,rel_hand_fd,rel_dual_fd,pass,hand_rounding,imprecise\n",
    );
    for r in &check.rows {
        let values: Vec<String> = numbers(r).iter().map(|x| format!("{x:e}")).collect();
        let _ = writeln!(
            out,
            "{},{},{},{},{},{},{:e},{}",
            r.parameter,
            r.unit,
            r.quantity,
            r.quantity_unit,
            values.join(","),
            r.pass,
            r.hand_rounding,
            r.imprecise
        );
    }
    out
}

/// The measured rounding of a row's hand-derived rate relative to the rate (dual numbers').
fn relative_rounding(r: &CheckRow) -> f64 {
    r.hand_rounding / r.dual.abs()
}

/// A row's numbers in table order: hand, dual, fd, the fd step and the three disagreements.
fn numbers(r: &CheckRow) -> [f64; 7] {
    // `+ 0.0`: a rate of -0 prints as 0.
    [r.hand, r.dual, r.fd, r.fd_step, r.rel_hand_dual, r.rel_hand_fd, r.rel_dual_fd].map(|x| x + 0.0)
}
