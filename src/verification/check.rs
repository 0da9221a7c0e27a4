//! The gradient check: for each parameter and each criterion (omega, z and the design criteria
//! of [`crate::design::criterion`]), the hand-derived, the dual and the central-difference
//! derivative, their relative disagreements and a verdict.

use crate::analysis::{analyze_mesh_converged, analyze_with_state, Analysis, AnalysisError, Options};
use crate::design::rates::{dual_measures, HandRates};
use crate::design::ties::Tie;
use crate::design::{Criterion, Measures, Selection};
use crate::sensitivity::finite_difference::{central_difference, step, RELATIVE_STEP};
use crate::sensitivity::parameter::{Diameter, Parameter};
use crate::tube::Tube;

/// Largest relative disagreement of the two exact derivatives (hand and dual): both are exact,
/// so they differ only by rounding through the eigen solves.
pub const EXACT_TOLERANCE: f64 = 1e-7;
/// Largest relative disagreement of an exact derivative with the central difference, whose
/// truncation error is `O(h^2)` (about `1e-8` relative at the chosen steps).
pub const DIFFERENCE_TOLERANCE: f64 = 1e-4;
/// Allowance for the rounding of exact derivatives, in units of the value's rounding over the
/// parameter's scale: parameters that move much of the tube rigidly (an arc's roll or angle;
/// the first segment's roll turns the whole tube and leaves omega exactly unchanged) sum large
/// cancelling rates of the stiff element matrices, and their hand-derived rates were seen to
/// carry up to about 400 times `delta / scale` on random tubes.
pub const EXACT_NOISE_MARGIN: f64 = 1000.0;
/// Allowance for the measured scatter of the exact derivatives themselves: each rate's (the
/// hand-derived and the dual) largest change when the outer diameter moves by a few units of its
/// last digit (far below any physical effect, so only rounding changes it); the larger of the two
/// where they are compared with each other (on long chains the dual numbers' rates can keep more
/// of the rounding of the loop's closure), each its own against the differences.
/// Rates that sum large cancelling terms (a node's rotation by 1 rad turns its elements' stiff
/// matrices strongly, yet leaves a mode separation almost unchanged) carry more rounding than
/// the value's own, up to a few thousand times it.
pub const EXACT_SCATTER_MARGIN: f64 = 10.0;
/// Allowance for the rounding of central differences, in units of `delta / (2 h)`: the
/// Richardson combination carries about `3 delta / (2 h)`, and `delta` sampled at a few points
/// ([`rounding_level`]) was seen to fall short of the worst case by up to 4 times.
pub const DIFFERENCE_NOISE_MARGIN: f64 = 30.0;

/// Near-zero floors, from the rounding level `delta` of the quantity itself.
///
/// Derivatives are compared relative to `max(|reference|, floor)`, so that the test reads
/// `|a - b| <= tolerance |b| + tolerance floor`: relative agreement, or agreement to a few
/// times the rounding the derivative carries. The rounding of `omega` and `z` depends on the
/// tube: about `1e-15` relative on the U-tube, up to `1e-10` for `z` on slender tubes whose
/// sensors see a tiny flow-induced phase (`theta ~ z Q` is the imaginary part of the mode
/// relative to its real part). It is measured on the tube being checked ([`rounding_level`]);
/// an exact derivative then carries about `delta / scale` (the scale being the parameter's
/// value, the shorter element next to a node for node positions, or 1 rad) and a central
/// difference of step `h` about `delta / (2 h)`:
/// `exact floor = max(EXACT_NOISE_MARGIN delta / scale, EXACT_SCATTER_MARGIN scatter) / EXACT_TOLERANCE`
/// with the measured scatter of the exact rates ([`EXACT_SCATTER_MARGIN`]),
/// `difference floor = DIFFERENCE_NOISE_MARGIN delta / (2 h) / DIFFERENCE_TOLERANCE`. The
/// exact rates agree within the larger of their scatters, and each meets the differences with
/// both allowances, its own scatter's and the differences', each in the other's units
/// (`max(difference floor, exact floor EXACT_TOLERANCE / DIFFERENCE_TOLERANCE)`): a rate of
/// pure rounding (the roll of an arc of a planar tube, 4e-7 rad/s per rad on a 256-element U;
/// on the dual numbers 1e-3 rad/s per rad for a roll that turns a 2000-element tube downstream
/// rigidly) may be as far from the differences as it scatters.
fn floors(delta: f64, scatter: f64, scale: f64, h: f64) -> (f64, f64) {
    (
        (EXACT_NOISE_MARGIN * delta / scale).max(EXACT_SCATTER_MARGIN * scatter) / EXACT_TOLERANCE,
        DIFFERENCE_NOISE_MARGIN * delta / (2.0 * h) / DIFFERENCE_TOLERANCE,
    )
}

/// A criterion's active member at the nominal design, held fixed through the check.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Probe {
    criterion: Criterion,
    member: usize,
}

/// The probed members' values of an analysed (shaped) tube.
fn probe_values(probes: &[Probe], analysis: &Analysis, selection: &Selection, tube: &Tube<f64>) -> Vec<f64> {
    let measures = Measures::of(analysis, &tube.fluid, tube.fluid.mass_flow);
    probes.iter().map(|p| p.criterion.members(&measures, selection)[p.member]).collect()
}

/// The analysis options of a check: the default mode list (and at least the drive mode).
fn check_options(tube: &Tube<f64>) -> Options {
    Options { mode_count: Options::default().mode_count.max(tube.drive_mode) }
}

/// The tube with its outer diameter moved by `k` times two units of its last digit: the
/// perturbation behind the rounding levels and the scatter of the exact rates.
fn ulp_tube(tube: &Tube<f64>, k: usize) -> Tube<f64> {
    let parameter = Parameter::Section { diameter: Diameter::Outer, segment: None };
    parameter.shaped_tube(tube, k as f64 * 2.0 * f64::EPSILON * parameter.nominal(tube))
}

/// The tube turned rigidly by `k` times two units of the last digit (rad) about the axis
/// `(1, 2, 3) / sqrt(14)`, with its sensor direction and free-form node changes: nothing
/// physical changes but the rounding of every position, which moves the geometric measures
/// built from differences of positions (an element's chord skew, 0 on an arc, by 1e-14 rad) as
/// a re-meshed design does.
fn turned_tube(tube: &Tube<f64>, k: usize) -> Tube<f64> {
    let axis = nalgebra::Unit::new_normalize(nalgebra::Vector3::new(1.0, 2.0, 3.0));
    let turn = nalgebra::Rotation3::from_axis_angle(&axis, k as f64 * 2.0 * f64::EPSILON);
    let mut turned = tube.clone();
    let path = &mut turned.path;
    (path.direction, path.normal) = (turn * path.direction, turn * path.normal);
    for shape in &mut path.node_shapes {
        (shape.offset, shape.rotation) = (turn * shape.offset, turn * shape.rotation);
    }
    turned.sensors.direction = turn * turned.sensors.direction;
    turned
}

/// Wrap the failed analysis of a design near the tube's, named by `design`.
fn nearby(design: impl FnOnce() -> String) -> impl FnOnce(AnalysisError) -> AnalysisError {
    move |source| AnalysisError::NearbyDesign { design: design(), source: Box::new(source) }
}

/// The sizes below which a criterion's value is rounding whatever the value.
#[derive(Clone, Copy, Debug)]
struct Scales {
    /// The tube's size (m): a position's or a length's.
    size: f64,
    /// The tube's size over its shortest element (rad): an angle built from the difference of
    /// two positions over an element, an element's chord skew (0 on an arc), carries the
    /// positions' rounding over the element's length (1e-13 rad on a 512-element U of 1.3 m).
    chord_angle: f64,
}

impl Scales {
    /// The scales of an analysed mesh.
    fn of(analysis: &Analysis) -> Self {
        let size = analysis.mesh.size();
        let shortest = analysis.element_lengths.iter().copied().fold(f64::INFINITY, f64::min);
        Scales { size, chord_angle: (size / shortest).max(1.0) }
    }

    /// The size below which `criterion`'s value is rounding: the tube's size for a position or
    /// length, [`Scales::chord_angle`] for the chord skew, a radian for another angle (the
    /// triads' turn), 1 for a ratio, none for the rest.
    fn natural(&self, criterion: Criterion) -> f64 {
        match (criterion, criterion.unit()) {
            (Criterion::ElementSkew, _) => self.chord_angle,
            (_, "m") => self.size,
            (_, "1" | "rad") => 1.0,
            _ => 0.0,
        }
    }
}

/// The largest rounding, relative to a value's size, that the differences' samples may show
/// ([`Difference::noise`](crate::sensitivity::finite_difference::Difference::noise)) and still
/// count as rounding: above it the samples see the quantity itself change within the step (a
/// kink, a mode that changes places, a step as long as the shape it changes), which the
/// differences cannot resolve, and the row stays a FAIL.
const SAMPLED_ROUNDING_LIMIT: f64 = 1e-10;

/// Rounding level of each probed value: the largest change when the outer diameter moves by a
/// few units of its last digit (far below any physical effect) or the tube turns rigidly by as
/// little ([`turned_tube`]), at least 4 machine epsilons of the value's size (the tube's size
/// for a position or length, 1 for a ratio or an angle).
fn rounding_of(
    tube: &Tube<f64>,
    probes: &[Probe],
    selection: &Selection,
    scales: Scales,
) -> Result<Vec<f64>, AnalysisError> {
    let options = check_options(tube);
    let base = analyze_mesh_converged(tube, tube.path.mesh(), &options)?;
    let base = probe_values(probes, &base, selection, tube);
    let mut delta: Vec<f64> =
        probes.iter().zip(&base).map(|(p, v)| 4.0 * f64::EPSILON * v.abs().max(scales.natural(p.criterion))).collect();
    for k in 1..=12 {
        let a = if k <= 8 {
            analyze_mesh_converged(tube, ulp_tube(tube, k).path.mesh(), &options).map_err(nearby(|| {
                format!("the rounding probe with the outer diameter {} units of its last digit up", 2 * k)
            }))?
        } else {
            let turned = turned_tube(tube, k - 8);
            analyze_mesh_converged(&turned, turned.path.mesh(), &options).map_err(nearby(|| {
                format!("the rounding probe turned rigidly by {} units of the last digit", 2 * (k - 8))
            }))?
        };
        for (d, (v, b)) in delta.iter_mut().zip(probe_values(probes, &a, selection, tube).iter().zip(&base)) {
            *d = d.max((v - b).abs());
        }
    }
    Ok(delta)
}

/// Rounding level `(delta_omega, delta_z)` of the analysis of `tube` (see `rounding_of`).
pub fn rounding_level(tube: &Tube<f64>) -> Result<(f64, f64), AnalysisError> {
    let analysis = analyze_mesh_converged(tube, tube.path.mesh(), &check_options(tube))?;
    let probes = [Criterion::Omega, Criterion::Sensitivity].map(|criterion| Probe { criterion, member: 0 });
    let delta = rounding_of(tube, &probes, &Selection::of(&analysis), Scales { size: 1.0, chord_angle: 1.0 })?;
    Ok((delta[0], delta[1]))
}

/// One line of the gradient check.
#[derive(Clone, Debug, PartialEq)]
pub struct CheckRow {
    /// Parameter name.
    pub parameter: String,
    /// Parameter unit (m or rad).
    pub unit: &'static str,
    /// Criterion name, e.g. `omega`, `z`, `pressure_drop`.
    pub quantity: String,
    /// Its unit.
    pub quantity_unit: &'static str,
    /// Hand-derived derivative.
    pub hand: f64,
    /// Dual-number derivative.
    pub dual: f64,
    /// Central difference.
    pub fd: f64,
    /// Its step (parameter units).
    pub fd_step: f64,
    /// `|hand - dual| / max(|dual|, floor)`.
    pub rel_hand_dual: f64,
    /// `|hand - fd| / max(|fd|, floor)`.
    pub rel_hand_fd: f64,
    /// `|dual - fd| / max(|fd|, floor)`.
    pub rel_dual_fd: f64,
    /// All available comparisons within tolerance.
    pub pass: bool,
    /// The measured rounding of the hand-derived rate (its unit): its largest change when the
    /// outer diameter moves by a few units of its last digit, which changes nothing physical.
    pub hand_rounding: f64,
    /// Whether that rounding exceeds [`DIFFERENCE_TOLERANCE`] of a rate that is not negligible
    /// ([`SIGNIFICANT_RATE`]): the row can pass only within it, and the hand-derived number is good to that
    /// rounding alone. On fine meshes the loop's closure amplifies rounding (see
    /// [`HAND_ROUNDING_NOTE`]).
    pub imprecise: bool,
}

/// A rate below this fraction of its criterion's value (or natural size) per the parameter's
/// scale is negligible for [`CheckRow::imprecise`]: moving the parameter by its whole scale
/// changes the criterion by less than this fraction of itself. Such near-symmetric rates (a
/// node's move along the free-form loop changes `omega` by 1e-5 rad/s per m, 3e-9 of 238 rad/s
/// per element length) carry rounding of 1e-4 to 1e-3 of themselves, which matters to no design.
pub const SIGNIFICANT_RATE: f64 = 1e-6;

/// Why a hand-derived rate can carry more rounding than its value: the reduced coordinates
/// (eq. 11-14) close the loop through the last element, and a parameter that moves the nodes
/// downstream (a segment's length, radius or angle) at fixed deformations opens the loop by
/// lever arms the last, stiff element must take up; the rates of the reduced matrices then
/// hold terms growing with the element count (`|dK v| / |v^T dK v|` is 1e6 at 64 elements of
/// the U and 2.5e11 at 1024) that multiply the rounding of each field's closure `Z^T x`. The
/// sensors' adjoint fields and the drive mode take theirs from the equilibrium
/// ([`crate::sensitivity::nelson::EigenDerivative::left_closure`]; z by the U's inlet leg at
/// 2000 elements: 1.9e-7 relative, 2.2e-3 before) where it takes over; what is left shows here.
/// A node's rotation changes its elements' stiff matrices by large terms that cancel in the
/// rate ([`EXACT_SCATTER_MARGIN`]): an audit's imprecise rows on a spatial tube of 1024 elements
/// were node rotations' rates of the listed frequencies.
pub const HAND_ROUNDING_NOTE: &str = "on fine meshes the loop's closure through the last element amplifies \
    rounding in the hand-derived rates of parameters that move the nodes downstream (segment dimensions), \
    growing about as the fourth power of the element count, and a node's rotation turns its elements' stiff \
    matrices strongly while their sum barely changes (large cancelling terms)";

/// A checked criterion at the nominal design.
#[derive(Clone, Debug, PartialEq)]
pub struct Nominal {
    /// Criterion name.
    pub quantity: String,
    /// Its unit.
    pub unit: &'static str,
    /// Its value.
    pub value: f64,
    /// Its measured rounding level (same unit).
    pub rounding: f64,
}

/// The whole check.
#[derive(Clone, Debug, PartialEq)]
pub struct GradientCheck {
    /// The checked criteria: values and rounding levels.
    pub nominal: Vec<Nominal>,
    /// Criteria left out because the tube does not have them (e.g. the clearance of a tube that
    /// never comes back towards itself, the bend radius of a straight tube).
    pub skipped: Vec<String>,
    /// One row per parameter and criterion.
    pub rows: Vec<CheckRow>,
    /// The checked criteria whose active member ties others at the design: the check holds
    /// the active member, so it confirms that member's rate, the criterion's to one side only.
    pub ties: Vec<Tie>,
}

/// The characteristic scale of a parameter used for the near-zero floors.
fn scale(parameter: &Parameter, tube: &Tube<f64>) -> f64 {
    match parameter {
        Parameter::NodePosition { .. } => step(parameter, tube) / crate::sensitivity::finite_difference::RELATIVE_STEP,
        _ if parameter.unit() == "rad" => 1.0,
        _ => parameter.nominal(tube).abs(),
    }
}

/// The number of modes a check lists, for parsing `mode.J.omega`.
pub fn listed_modes(tube: &Tube<f64>) -> usize {
    check_options(tube).mode_count
}

/// Run the three-way check of `criteria` for `parameters`, `progress` told after each parameter. A criterion that is the least or
/// largest of several members is checked through its active member at the nominal design. A
/// row whose exact rates agree and whose differences do not is differenced again at smaller
/// steps (the quantity's own scale `RELATIVE_STEP |value / rate|`, then `h / 16`, `h / 256`)
/// while their rounding stays below the rate; its `fd_step` says which step it took.
pub fn gradient_check(
    tube: &Tube<f64>,
    parameters: &[Parameter],
    criteria: &[Criterion],
    progress: crate::Progress<'_>,
) -> Result<GradientCheck, AnalysisError> {
    let options = check_options(tube);
    let (analysis, state) = analyze_with_state(tube, tube.path.mesh(), &options)?;
    let selection = Selection::of(&analysis);
    let flow = tube.fluid.mass_flow;
    let measures = Measures::of(&analysis, &tube.fluid, flow);
    let (mut probes, mut skipped) = (Vec::new(), Vec::new());
    for &criterion in criteria {
        let members = criterion.members(&measures, &selection);
        let member = criterion.active(&members);
        match members.get(member) {
            Some(v) if v.is_finite() => probes.push(Probe { criterion, member }),
            _ => skipped.push(criterion.name()),
        }
    }
    let scales = Scales::of(&analysis);
    let rounding = rounding_of(tube, &probes, &selection, scales)?;
    let values = probe_values(&probes, &analysis, &selection, tube);
    let nominal = probes
        .iter()
        .zip(values.iter().zip(&rounding))
        .map(|(p, (&value, &rounding))| Nominal {
            quantity: p.criterion.name(),
            unit: p.criterion.unit(),
            value,
            rounding,
        })
        .collect();
    let checked: Vec<Criterion> = probes.iter().map(|p| p.criterion).collect();
    let hand = HandRates::new(tube, &analysis, &state, flow, &checked)?;
    // The same at 4 designs a few units of the last digit away, for the scatter of the rates.
    let perturbed_tubes: Vec<Tube<f64>> = (1..=4).map(|k| ulp_tube(tube, k)).collect();
    let scatter_design = |k: usize| move || format!("the scatter design {k} units of the last digit from the tube's");
    let perturbed = perturbed_tubes
        .iter()
        .zip(1..)
        .map(|(t, k)| analyze_with_state(tube, t.path.mesh(), &options).map_err(nearby(scatter_design(2 * k))))
        .collect::<Result<Vec<_>, _>>()?;
    let perturbed_hands =
        perturbed.iter().map(|(a, s)| HandRates::new(tube, a, s, flow, &checked)).collect::<Result<Vec<_>, _>>()?;
    // And the dual numbers' at the same designs: on long chains their rates can carry more of
    // the rounding of the loop's closure than the hand-derived ones (`sensitivity::dual`), and a
    // rate that is pure rounding (a roll that turns the tube downstream rigidly) scatters as
    // much on them (at one design only, such rows of a 2000-element tube failed on the dual
    // numbers alone); the exact rates are compared within the larger scatter of the two.
    let rate_of = |m: &Measures<num_dual::Dual64>| -> Vec<f64> {
        probes.iter().map(|p| p.criterion.members(m, &selection)[p.member].eps).collect()
    };
    let mut rows = Vec::new();
    for (done, parameter) in parameters.iter().enumerate() {
        let h = step(parameter, tube);
        let sample = |h: f64| {
            move || format!("a sample of the differences along {} at +-{h:e} {}", parameter.name(), parameter.unit())
        };
        let difference = central_difference(tube, parameter, h, &options, &|a: &Analysis| {
            probe_values(&probes, a, &selection, tube)
        })
        .map_err(nearby(sample(h)))?;
        // The rounding of the differences' own samples, measured (`Difference::noise`): an arc
        // of radius 28.6 m rebuilt under a roll moves its bend radius `l^0 / angle` by 1e-12 m,
        // 60 times what the rigid turns of the tube show. It counts only while it looks like
        // rounding ([`SAMPLED_ROUNDING_LIMIT`]).
        let first: Vec<Option<f64>> = (0..probes.len())
            .zip(difference.noise(&values))
            .map(|(i, noise)| {
                let magnitude = values[i].abs().max(scales.natural(probes[i].criterion));
                (noise <= SAMPLED_ROUNDING_LIMIT * magnitude).then_some(rounding[i].max(noise))
            })
            .collect();
        let dual = rate_of(&dual_measures(tube, &analysis, &state, parameter, flow)?);
        let exact = rate_of(&hand.measures(parameter));
        // The largest change of each rate from its nominal value over the perturbed designs.
        let widen = |scatter: &mut Vec<f64>, rates: Vec<f64>, nominal: &[f64]| {
            for (d, (r, e)) in scatter.iter_mut().zip(rates.iter().zip(nominal)) {
                *d = d.max((r - e).abs());
            }
        };
        let mut scatter = vec![0.0_f64; probes.len()];
        for h in &perturbed_hands {
            widen(&mut scatter, rate_of(&h.measures(parameter)), &exact);
        }
        let mut dual_scatter = vec![0.0_f64; probes.len()];
        for (t, (a, s)) in perturbed_tubes.iter().zip(&perturbed) {
            widen(&mut dual_scatter, rate_of(&dual_measures(t, a, s, parameter, flow)?), &dual);
        }
        let exact_scatter: Vec<f64> = scatter.iter().zip(&dual_scatter).map(|(h, d)| h.max(*d)).collect();
        let row = |i: usize, f: f64, h: f64, rounding: f64| {
            let (d, hd) = (dual[i], exact[i]);
            let floors_at = |scatter: f64| floors(rounding, scatter, scale(parameter, tube), h);
            let rel = |a: f64, b: f64, floor: f64| (a - b).abs() / b.abs().max(floor);
            // The two exact rates agree within the larger scatter; each meets the differences
            // with both allowances, the differences' and its own scatter's.
            let rel_hand_dual = rel(hd, d, floors_at(exact_scatter[i]).0);
            let against_differences = |scatter: f64| {
                let (exact_floor, difference_floor) = floors_at(scatter);
                difference_floor.max(exact_floor * EXACT_TOLERANCE / DIFFERENCE_TOLERANCE)
            };
            let rel_hand_fd = rel(hd, f, against_differences(scatter[i]));
            let rel_dual_fd = rel(d, f, against_differences(dual_scatter[i]));
            let pass = rel_hand_dual <= EXACT_TOLERANCE
                && rel_hand_fd <= DIFFERENCE_TOLERANCE
                && rel_dual_fd <= DIFFERENCE_TOLERANCE;
            CheckRow {
                parameter: parameter.name(),
                unit: parameter.unit(),
                quantity: probes[i].criterion.name(),
                quantity_unit: probes[i].criterion.unit(),
                hand: hd,
                dual: d,
                fd: f,
                fd_step: h,
                rel_hand_dual,
                rel_hand_fd,
                rel_dual_fd,
                pass,
                hand_rounding: scatter[i],
                imprecise: scatter[i] > DIFFERENCE_TOLERANCE * d.abs()
                    && d.abs()
                        > SIGNIFICANT_RATE * values[i].abs().max(scales.natural(probes[i].criterion))
                            / scale(parameter, tube),
            }
        };
        let mut checked: Vec<CheckRow> =
            (0..probes.len()).map(|i| row(i, difference.rates[i], h, rounding[i])).collect();
        // Rows whose exact rates agree but whose differences do not may see a quantity that
        // changes over a far shorter scale than the parameter's step: z of a sensor near a node
        // of the drive mode (1e-8 m of a diameter), a listed mode close to one beyond the list,
        // a pressure drop whose bend losses set in at a microradian's turn of a straight element.
        // They are differenced again at smaller steps, on the quantity's own scale
        // `RELATIVE_STEP |value / rate|` (from the dual rate) where that is below the step, then
        // at h / 16 and h / 256, each row only where the differences' rounding stays below its
        // rate, until it agrees; `fd_step` says which step a row took.
        let short = |i: usize| RELATIVE_STEP * (values[i] / dual[i]).abs();
        let retry = |checked: &[CheckRow]| -> Vec<usize> {
            (0..probes.len())
                .filter(|&i| !checked[i].pass && checked[i].rel_hand_dual <= EXACT_TOLERANCE && dual[i] != 0.0)
                .collect()
        };
        let own = retry(&checked).iter().map(|&i| short(i)).filter(|&s| s < 0.5 * h).reduce(f64::min);
        let mut previous = h;
        for finer in own.into_iter().chain([h / 16.0, h / 256.0]) {
            // Only ever smaller: a step the quantity's own scale already undercut gains nothing.
            if finer >= previous {
                continue;
            }
            previous = finer;
            let rows_left = retry(&checked);
            let resolvable: Vec<usize> = rows_left
                .into_iter()
                .filter(|&i| floors(rounding[i], exact_scatter[i], 1.0, finer).1 <= dual[i].abs())
                .collect();
            if resolvable.is_empty() {
                continue;
            }
            let fd = central_difference(tube, parameter, finer, &options, &|a: &Analysis| {
                probe_values(&probes, a, &selection, tube)
            })
            .map_err(nearby(sample(finer)))?;
            for i in resolvable {
                checked[i] = row(i, fd.rates[i], finer, rounding[i]);
            }
        }
        // Rows the smaller steps did not settle meet the differences at the first step within
        // the rounding its own samples carry, where that is rounding.
        let unsettled: Vec<(usize, f64)> = (0..probes.len())
            .filter(|&i| !checked[i].pass && checked[i].rel_hand_dual <= EXACT_TOLERANCE)
            .filter_map(|i| first[i].map(|sampled| (i, sampled)))
            .collect();
        for (i, sampled) in unsettled {
            let measured = row(i, difference.rates[i], h, sampled);
            if measured.pass {
                checked[i] = measured;
            }
        }
        rows.extend(checked);
        progress(done + 1);
    }
    let checked: Vec<Criterion> = probes.iter().map(|p| p.criterion).collect();
    let ties = Tie::of(&checked, &measures, &selection);
    Ok(GradientCheck { nominal, skipped, rows, ties })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A failed analysis of a design the check formed names that design and says that the tube
    /// itself was analysed, then gives the cause (it read as if the tube had failed, with a
    /// frequency the tube does not have).
    #[test]
    fn a_nearby_design_that_fails_is_named_as_such() {
        let cause = AnalysisError::SensorAtRest { node: 4, mode: 1 };
        let message = nearby(|| "a sample of the differences along node.4.x at +-1e-5 m".into())(cause).to_string();
        for part in ["a sample of the differences along node.4.x", "(the tube itself could)", "node 4"] {
            assert!(message.contains(part), "{part:?} missing from: {message}");
        }
    }
}
