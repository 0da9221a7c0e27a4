//! Geometric and modal design criteria of an analysed tube.
//!
//! The centreline is the one of the model: the cubic Hermite curve of eq. (9),
//! `x(xi) = N1 x^p + N2 l^0 e_1^p + N3 x^q + N4 l^0 e_1^q`, sampled along every element.

use super::criterion::Criterion;
use super::measures::{Measures, Selection};
use super::pressure::{pressure_drop, PressureDrop};
use crate::analysis::{analyze_mesh, Analysis, Options};
use crate::modal::measurement::along;
use crate::tube::Tube;
use nalgebra::Vector3;

/// The element turn (rad) above which `analyze` warns: 30 degrees.
pub const ELEMENT_TURN_WARNING: f64 = std::f64::consts::PI / 6.0;

/// The roll of an element's end triads against each other (rad) above which `analyze` warns:
/// 1 degree ([`Criteria::largest_element_roll`]).
pub const ELEMENT_ROLL_WARNING: f64 = std::f64::consts::PI / 180.0;

/// The relative sensor amplitude below which `analyze` warns: a sensor moves less than a tenth
/// as far along the sensor direction as the drive mode's largest nodal translation.
pub const SENSOR_AMPLITUDE_WARNING: f64 = 0.1;

/// The relative error of eq. (18)'s small-angle phase difference above which `analyze` warns
/// (the level of the discretization warning of `--accuracy`).
pub const SMALL_ANGLE_WARNING: f64 = 1e-3;

/// How the two sensors see the drive mode at the tube's flow (eqs. 17-18).
#[derive(Clone, Debug, PartialEq)]
pub struct SensorView {
    /// The sensor nodes, the weaker (smaller drive-mode amplitude along the sensor direction) first.
    pub weaker_first: [usize; 2],
    /// The weaker's amplitude over the stronger's (`sensor_balance`, at most 1).
    pub balance: f64,
    /// The weaker's amplitude over the drive mode's largest nodal translation `|v^(x)_k|`.
    pub relative_amplitude: f64,
    /// The node `k` of that largest translation.
    pub largest_at: usize,
    /// The weaker sensor's whole translation `|v^(x)|` over that largest one: small at a node
    /// of the mode, large where the mode moves the sensor across its direction.
    pub relative_translation: f64,
    /// The largest `|Im(m) / Re(m)|` of the sensors' motions `m`: the tangent of the complex
    /// angle that eq. (18) takes for the angle itself.
    pub largest_tangent: f64,
    /// `|theta - theta_exact| / |theta_exact|`: the relative error of eq. (18)'s small-angle
    /// phase difference `theta = Im(m_0)/Re(m_0) - Im(m_1)/Re(m_1)` against the difference of
    /// the angles `atan(Im(m)/Re(m))` themselves, at the tube's flow.
    pub small_angle_error: f64,
    /// That flow (kg/s).
    pub mass_flow: f64,
    /// The estimated relative shift of omega by the centripetal `v^2` term of eq. (8) that the
    /// small-flow model drops ([`Analysis::centrifugal_shift`]), at that flow.
    pub centrifugal_shift: f64,
    /// The velocity profile factor `k~` it was estimated with.
    pub profile_factor: f64,
}

impl SensorView {
    /// The view of the drive mode of `analysis` by the sensors of `tube`.
    pub fn of(tube: &Tube<f64>, analysis: &Analysis) -> Self {
        let sensors = &tube.sensors;
        let [a, b] = analysis.sensor_amplitudes;
        let weaker_first = if a <= b { sensors.nodes } else { [sensors.nodes[1], sensors.nodes[0]] };
        let shape = &analysis.drive_shape;
        // The node of the largest translation |v^(x)_k| (the first of ties) and its size.
        let (largest_at, largest) = shape
            .iter()
            .map(|u| u.iter().map(|c| c.norm_sqr()).sum::<f64>().sqrt())
            .enumerate()
            .fold((0, 0.0), |best, (k, t)| if t > best.1 { (k, t) } else { best });
        let translation = |node: usize| shape[node].iter().map(|c| c.norm_sqr()).sum::<f64>().sqrt();
        let [x, y] = sensors.nodes.map(|node| {
            let m = along(&shape[node], &sensors.direction);
            m.im / m.re
        });
        let exact = x.atan() - y.atan();
        Self {
            weaker_first,
            balance: a.min(b) / a.max(b),
            relative_amplitude: a.min(b) / largest,
            largest_at,
            relative_translation: translation(weaker_first[0]) / largest,
            largest_tangent: x.abs().max(y.abs()),
            small_angle_error: ((x - y) - exact).abs() / exact.abs().max(f64::MIN_POSITIVE),
            mass_flow: tube.fluid.mass_flow,
            centrifugal_shift: analysis.centrifugal_shift,
            profile_factor: tube.fluid.profile_factor,
        }
    }

    /// A sensor near a node of the drive mode (moving less than [`SENSOR_AMPLITUDE_WARNING`] of
    /// the mode's largest translation), sensor angles too large for eq. (18) at the tube's flow
    /// (its small-angle phase off by more than [`SMALL_ANGLE_WARNING`]), and a flow too large
    /// for the small-flow model (the dropped `v^2` term shifting omega by more than
    /// [`SMALL_ANGLE_WARNING`] too).
    pub fn warnings(&self) -> Vec<String> {
        let mut out = Vec::new();
        if self.relative_amplitude < SENSOR_AMPLITUDE_WARNING {
            // Near a node of the mode the whole translation is small; elsewhere the mode moves
            // the sensor across its direction, and the phase stays finite.
            let why = if self.relative_translation < 2.0 * SENSOR_AMPLITUDE_WARNING {
                "it sits near a node of the mode, where its phase per unit flow, and z, grow without bound while \
                 its signal vanishes; bound sensor_amplitude from below when optimizing z"
                    .to_string()
            } else {
                format!(
                    "the mode moves it {:.3e} times as far in all, nearly across the sensor direction: a sensor \
                     along that direction would see almost no signal; check sensors.direction",
                    self.relative_translation
                )
            };
            out.push(format!(
                "sensor node {} moves {:.3e} times as far along the sensor direction as the drive mode's largest \
                 translation (node {}): {why}",
                self.weaker_first[0], self.relative_amplitude, self.largest_at
            ));
        }
        if self.small_angle_error > SMALL_ANGLE_WARNING {
            out.push(format!(
                "at Q = {:e} kg/s a sensor's motion has |Im/Re| = {:.3e}, the tangent of its complex angle: \
                 eq. (18)'s small-angle phase difference is off by {:.1e} of the exact one; z is its small-flow \
                 limit (a smaller fluid.mass_flow gives the phase the meter sees)",
                self.mass_flow, self.largest_tangent, self.small_angle_error
            ));
        }
        if self.centrifugal_shift.abs() > SMALL_ANGLE_WARNING {
            out.push(format!(
                "at Q = {:e} kg/s the centripetal v^2 term of eq. (8) (profile factor {}), which the small-flow model \
                 drops, would shift omega by about {:+.1e} relative (its straight-pipe estimate): the flow is not small \
                 for this tube, and omega and z are the small-flow model's, not the meter's at this flow{}",
                self.mass_flow,
                self.profile_factor,
                self.centrifugal_shift,
                if self.centrifugal_shift <= -0.5 {
                    " (beyond -0.5, where the estimate puts omega^2 at 0: the tube may buckle under the flow)"
                } else {
                    ""
                }
            ));
        }
        out
    }
}

/// The radius of the cubic centreline of element `e` (eq. 9: the nodes with their tangents
/// times `l^0`) at its start and its end, `l^0 / |4 a_near + 2 a_far|` with `a` the rotations from
/// the node tangents onto the chord (small-angle form of the cubic's end curvature; exact on an
/// arc, `l^0 / theta`; `l^2 / (6 d)` on the S-curve of a node moved by `d` across the tube, whose
/// end tangents stay parallel); `+infinity` for a straight element.
pub fn centreline_radius(m: &Measures<f64>, e: usize) -> [f64; 2] {
    let [start, end] = m.chord_turns(e);
    [(start, end), (end, start)].map(|(near, far)| m.lengths[e] / (near * 4.0 + far * 2.0).norm())
}

/// The smallest [`centreline_radius`] over the elements: radius (m), element, radius over the
/// element's outer diameter.
fn smallest_centreline_radius(m: &Measures<f64>) -> (f64, usize, f64) {
    (0..m.lengths.len())
        .map(|e| {
            let radius = centreline_radius(m, e).into_iter().fold(f64::INFINITY, f64::min);
            (radius, e, radius / m.diameters[e])
        })
        .fold((f64::INFINITY, 0, f64::INFINITY), |best, r| if r.0 < best.0 { r } else { best })
}

/// The largest [`Criteria::largest_element_roll`] over the elements, and its element.
fn largest_element_roll(m: &Measures<f64>) -> (f64, usize) {
    m.rolls
        .iter()
        .map(|r| r.abs())
        .enumerate()
        .fold((0.0, 0), |best, (e, roll)| if roll > best.0 { (roll, e) } else { best })
}

/// The design criteria of a tube (SI units).
#[derive(Clone, Debug, PartialEq)]
pub struct Criteria {
    /// Centreline length, the sum of the element lengths `l^0` (m).
    pub centreline_length: f64,
    /// Lower corner of the centreline's bounding box (m).
    pub envelope_min: Vector3<f64>,
    /// Upper corner of the centreline's bounding box (m).
    pub envelope_max: Vector3<f64>,
    /// Smallest bend radius along the tube, `l^0 / angle(e_1^p, e_1^q)` over the elements (m;
    /// infinite for a straight tube).
    pub smallest_bend_radius: f64,
    /// Smallest radius of the elements' cubic centrelines (eq. 9) at their ends, with the
    /// element and the radius over its outer diameter ([`centreline_radius`]; m, infinite for
    /// a straight tube): unlike the bend radius it sees the S-curve of a node moved across the
    /// tube without its triad turning along.
    pub smallest_centreline_radius: (f64, usize, f64),
    /// The largest roll of an element's end triads against each other about its axis (rad)
    /// and its element: `asin` of eq. (1)'s stress-free torsion over `l^0`
    /// ([`Criterion::ElementRoll`], [`crate::element::deformation::torsion_ratio`]). Zero on a path's own mesh; a node's rotation turns its
    /// triad without roll about its tangent, and what is left is the second-order roll of
    /// neighbouring nodes turned about different axes.
    pub largest_element_roll: (f64, usize),
    /// Smallest distance between parts of the centreline that are far apart along it: the least
    /// `|x(s) - x(t)|` over sample pairs with `|x(s) - x(t)| < |s - t| / 2`, i.e. where the tube
    /// comes back towards itself (no bend of a circle qualifies; m; infinite if none).
    pub smallest_clearance: f64,
    /// The mode the Coriolis forces excite: among the listed modes other than the drive, the
    /// one with the largest share of the flow-induced (imaginary) part of the drive mode,
    /// 1-based, with its circular frequency (rad/s).
    pub coriolis_mode: Option<(usize, f64)>,
    /// `omega_coriolis / omega_drive`.
    pub frequency_ratio: Option<f64>,
    /// Relative distance of the nearest other listed mode to the drive frequency,
    /// `min |omega_j - omega| / omega`.
    pub nearest_mode_distance: Option<f64>,
    /// Pressure drop at the stated mass flow.
    pub pressure_drop: PressureDrop,
    /// How the sensors see the drive mode.
    pub sensors: SensorView,
    /// Every named criterion ([`Criterion::all`]) with its value (`+infinity` where the tube
    /// has none), the names that problem files and `gradcheck` use.
    pub named: Vec<(Criterion, f64)>,
}

impl Criteria {
    /// Extent of the envelope along each axis (m).
    pub fn envelope_extent(&self) -> Vector3<f64> {
        self.envelope_max - self.envelope_min
    }

    /// The value of a named criterion (`+infinity` if the tube has none or it is not listed).
    pub fn value(&self, criterion: Criterion) -> f64 {
        self.named.iter().find(|(c, _)| *c == criterion).map_or(f64::INFINITY, |(_, v)| *v)
    }

    /// Geometry that the model analyses but no tube can have: walls that overlap (a clearance
    /// below one outer diameter) or a bend whose radius is below the tube's outer radius; an
    /// element whose end triads turn by more than [`ELEMENT_TURN_WARNING`], beyond which
    /// eq. (1) misstates its stiffness; and the sensors' warnings ([`SensorView::warnings`]).
    pub fn warnings(&self) -> Vec<String> {
        let mut out = Vec::new();
        let turn = self.value(Criterion::ElementTurn);
        // Above by more than rounding: a 180-degree arc in 6 elements turns each by 30 degrees
        // and a few ulps.
        if turn > ELEMENT_TURN_WARNING * (1.0 + 1e-9) {
            out.push(format!(
                "an element's end triads turn by {:.1} deg (above {:.0}): eq. (1) misstates the stiffness of so \
                 strongly turned elements; refine the mesh or keep element_turn smaller",
                turn.to_degrees(),
                ELEMENT_TURN_WARNING.to_degrees()
            ));
        }
        let (roll, element) = self.largest_element_roll;
        // Above by more than rounding: an optimum that meets a bound of 1 degree exactly.
        if roll > ELEMENT_ROLL_WARNING * (1.0 + 1e-6) {
            out.push(format!(
                "the end triads of element {element} are rolled against each other by {:.2} deg about its axis: eq. (1) \
                 reads such a torsion of the stress-free shape into the bending of the element's two ends (a roll of \
                 0.1 rad on the U's 0.225 m leg elements moved z by 2e-3, growing as the roll squared and with the \
                 element's length); turn neighbouring nodes about parallel axes, or refine the mesh",
                roll.to_degrees()
            ));
        }
        let clearance = self.value(Criterion::ClearancePerDiameter);
        if clearance < 1.0 {
            out.push(format!(
                "the tube runs through itself: its smallest clearance is {clearance:.3} outer diameters (the walls overlap below 1)"
            ));
        }
        let bend = self.value(Criterion::BendRadiusPerDiameter);
        if bend < 0.5 {
            out.push(format!(
                "a bend radius of {bend:.3} outer diameters is below the tube's outer radius (0.5 diameters)"
            ));
        }
        let (_, element, per_diameter) = self.smallest_centreline_radius;
        if per_diameter < 0.5 && per_diameter < bend * (1.0 - 1e-6) {
            out.push(format!(
                "the cubic centreline (eq. 9) of element {element} bends with a radius of {per_diameter:.3} outer \
                 diameters at an end, below the tube's outer radius: a kink that the bend radius (the angle between \
                 the end tangents) does not see, made by a node whose offset and rotation do not match (moved \
                 across the tube without turning, or turned without moving)"
            ));
        }
        match self.nearest_mode_distance {
            // An exact repeat, at rounding: a straight tube's two planes.
            Some(distance) if distance <= NEAR_REPEAT_FLOOR => out.push(format!(
                "the drive frequency is repeated (the nearest other mode {distance:.1e} of it away, as on a tube \
                 symmetric about its axis): the drive mode is the member of the set that moves the sensors along \
                 their axis, a real tube's smallest asymmetry decides which member is driven, and z has no \
                 derivatives (--gradients, gradcheck and SLSQP refuse it, sweep gives omega and z without rates, COBYLA \
                 optimizes it)"
            )),
            Some(distance) if distance < NEAR_REPEAT_WARNING => out.push(format!(
                "the nearest other mode is {distance:.1e} of the drive frequency away: the drive mode, z and their \
                 rates change on that scale (the rates grow as its inverse, a flow that couples the two modes can mix \
                 them into a gyroscopic pair, and differences over a shape step may see the modes change places)"
            )),
            _ => {}
        }
        out.extend(self.sensors.warnings());
        out
    }
}

/// The mode separation below which the drive frequency counts as nearly repeated and is warned
/// of ([`Criteria::warnings`]).
pub const NEAR_REPEAT_WARNING: f64 = 1e-4;
/// The separation at or below which the drive frequency is warned of as repeated: the one below
/// which the analysis takes it as repeated (its mode then has no rates).
const NEAR_REPEAT_FLOOR: f64 = crate::analysis::REPEATED_FREQUENCY_TOLERANCE;

/// The design criteria of an analysed `tube`, the pressure drop at `mass_flow` (kg/s).
pub fn criteria(tube: &Tube<f64>, analysis: &Analysis, mass_flow: f64) -> Criteria {
    criteria_under(tube, analysis, &Selection::of(analysis), mass_flow)
}

/// [`criteria`] under the analysis's `selection` ([`Selection::of`], formed once by a caller
/// that needs it for the gradients too).
pub fn criteria_under(tube: &Tube<f64>, analysis: &Analysis, selection: &Selection, mass_flow: f64) -> Criteria {
    let measures = Measures::of(analysis, &tube.fluid, mass_flow);
    let value = |c: Criterion| c.value(&measures, selection);
    let finite = |x: f64| x.is_finite().then_some(x);
    Criteria {
        centreline_length: value(Criterion::Length),
        envelope_min: Vector3::from_fn(|a, _| value(Criterion::EnvelopeMin(a))),
        envelope_max: Vector3::from_fn(|a, _| value(Criterion::EnvelopeMax(a))),
        smallest_bend_radius: value(Criterion::BendRadius),
        smallest_centreline_radius: smallest_centreline_radius(&measures),
        largest_element_roll: largest_element_roll(&measures),
        smallest_clearance: value(Criterion::Clearance),
        coriolis_mode: selection.coriolis.map(|j| (j + 1, analysis.modes[j].omega)),
        frequency_ratio: finite(value(Criterion::FrequencyRatio)),
        nearest_mode_distance: finite(value(Criterion::ModeSeparation)),
        pressure_drop: pressure_drop(&analysis.mesh, &analysis.element_lengths, &tube.fluid, mass_flow),
        sensors: SensorView::of(tube, analysis),
        named: Criterion::all(analysis.modes.len()).into_iter().map(|c| (c, value(c))).collect(),
    }
}

/// The warnings of `tube` (its file's, [`Tube::warnings`]) and of its analysis with the default
/// mode list (geometry no tube can have, strongly turned elements, a kink, a nearly repeated
/// drive frequency, the sensors': [`Criteria::warnings`]), the pressure drop at
/// `mass_flow`: what `analyze` would say of it, so that an optimizer that ends on a design the
/// model misstates, or a sweep that passes through one, says so.
pub fn design_warnings(tube: &Tube<f64>, mass_flow: f64) -> Vec<String> {
    let mut out = tube.warnings();
    let options = Options { mode_count: Options::default().mode_count.max(tube.drive_mode) };
    match analyze_mesh(tube, tube.path.mesh(), &options) {
        Ok(analysis) => out.extend(criteria(tube, &analysis, mass_flow).warnings()),
        Err(cause) => out.push(format!("the design's analysis with the default mode list failed: {cause}")),
    }
    out
}
