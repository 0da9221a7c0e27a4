//! The `sweep` report: omega, z and their slopes along one parameter (table, CSV, JSON).

use super::analysis::decimal;
use crate::sensitivity::sweep::Sweep;
use crate::sensitivity::Parameter;
use serde_json::{json, Value};
use std::fmt::Write;
use std::path::Path;

fn slope(x: Option<f64>) -> String {
    x.map_or_else(String::new, |v| format!("{v:e}"))
}

/// The sweep as CSV (SI units; the slopes are empty at the ends and next to a failed point,
/// which has no row: [`sweep_json`] and the table name the failures; the factor is empty in a
/// sweep by values of a parameter whose nominal value is 0).
pub fn sweep_csv(parameter: &Parameter, sweep: &Sweep) -> String {
    let unit = parameter.unit();
    let mut out = format!(
        "factor,value_{unit},omega_rad_s,d_omega_rad_s_per_{unit},d_omega_difference_rad_s_per_{unit},z_rad_s_per_kg,\
         dz_rad_s_per_kg_per_{unit},dz_difference_rad_s_per_kg_per_{unit}\n"
    );
    for p in &sweep.points {
        let _ = writeln!(
            out,
            "{},{:e},{:e},{},{},{:e},{},{}",
            p.factor.map_or_else(String::new, |f| f.to_string()),
            p.value,
            p.omega,
            slope(p.d_omega),
            slope(p.d_omega_difference),
            p.z,
            slope(p.d_z),
            slope(p.d_z_difference)
        );
    }
    out
}

/// The readable sweep table, a failed point in its place with the cause.
pub fn sweep_text(file: &Path, parameter: &Parameter, sweep: &Sweep) -> String {
    let unit = parameter.unit();
    let mut out = format!("Sweep of {} ({unit}) on {}\n", parameter.name(), file.display());
    let _ = writeln!(
        out,
        "{:>10} {:>13} {:>12} {:>14} {:>14} {:>13} {:>14} {:>14}",
        "factor", "value", "omega", "domega/dp", "difference", "z", "dz/dp", "difference"
    );
    let _ = writeln!(
        out,
        "{:>10} {:>13} {:>12} {:>14} {:>14} {:>13} {:>14} {:>14}",
        "",
        unit,
        "rad/s",
        format!("rad/s/{unit}"),
        format!("rad/s/{unit}"),
        "rad s/kg",
        format!("rad s/kg/{unit}"),
        format!("rad s/kg/{unit}")
    );
    let factor = |f: Option<f64>| f.map_or_else(|| "-".to_string(), |f| decimal(f, 4));
    let rate = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{v:.6e}"));
    let mut rows: Vec<(f64, String)> = sweep
        .failures
        .iter()
        .map(|f| (f.value, format!("{:>10} {:>13.6e}  not analysed: {}", factor(f.factor), f.value, f.cause)))
        .collect();
    for p in &sweep.points {
        let row = format!(
            "{:>10} {:>13.6e} {:>12.4} {:>14} {:>14} {:>13.6e} {:>14} {:>14}",
            factor(p.factor),
            p.value,
            p.omega,
            rate(p.d_omega),
            rate(p.d_omega_difference),
            p.z,
            rate(p.d_z),
            rate(p.d_z_difference)
        );
        rows.push((p.value, row));
    }
    rows.sort_by(|a, b| a.0.total_cmp(&b.0));
    for (_, row) in rows {
        let _ = writeln!(out, "{row}");
    }
    out
}

/// The sweep as JSON: the points, with `units` naming the unit of each of their keys, and the
/// `failures` (factor, value, cause) of the points whose analysis failed; `factor` is left out
/// in a sweep by values of a parameter whose nominal value is 0; `notes`, what the command said
/// of its range (default ends taken in short of the valid range).
pub fn sweep_json(parameter: &Parameter, sweep: &Sweep, notes: &[String]) -> Value {
    let rows: Vec<Value> = sweep
        .points
        .iter()
        .map(|p| {
            let mut row = json!({
                "value": p.value,
                "omega_rad_s": p.omega,
                "sensitivity_rad_s_per_kg": p.z,
            });
            // No rates where the drive frequency is repeated: left out.
            if let (Some(d_omega), Some(d_z)) = (p.d_omega, p.d_z) {
                row["d_omega"] = json!(d_omega);
                row["d_sensitivity"] = json!(d_z);
            }
            if let Some(factor) = p.factor {
                row["factor"] = json!(factor);
            }
            // The difference slopes exist between neighbours only: left out at the ends.
            if let (Some(d_omega), Some(d_z)) = (p.d_omega_difference, p.d_z_difference) {
                row["d_omega_difference"] = json!(d_omega);
                row["d_sensitivity_difference"] = json!(d_z);
            }
            row
        })
        .collect();
    let unit = parameter.unit();
    let units = json!({
        "value": unit,
        "omega_rad_s": "rad/s",
        "d_omega": format!("rad/s/{unit}"),
        "d_omega_difference": format!("rad/s/{unit}"),
        "sensitivity_rad_s_per_kg": "rad s/kg",
        "d_sensitivity": format!("rad s/kg/{unit}"),
        "d_sensitivity_difference": format!("rad s/kg/{unit}"),
    });
    let failures: Vec<Value> = sweep
        .failures
        .iter()
        .map(|f| {
            let mut row = json!({ "value": f.value, "cause": f.cause.to_string() });
            if let Some(factor) = f.factor {
                row["factor"] = json!(factor);
            }
            row
        })
        .collect();
    json!({
        "parameter": parameter.name(),
        "unit": unit,
        "units": units,
        "points": rows,
        "failures": failures,
        "notes": notes,
    })
}
