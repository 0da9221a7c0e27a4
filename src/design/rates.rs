//! Rates of the [`Measures`] along one shape parameter, two independent ways, each as measures
//! on dual numbers (value and rate) so that every criterion's rate follows from the same
//! [`super::criterion`] code:
//!
//! - [`HandRates`]: the hand-derived rates: `d omega`, `d z` and the listed frequencies'
//!   `d omega_j = phi_j^T (dK - omega_j^2 dM) phi_j / (2 omega_j)` (`phi_j^T M phi_j = 1`) from
//!   their mesh gradients (the adjoint form, [`HandSensitivity::mesh_gradients`]) along the
//!   shape rate of the nodes and sections, the length and the pressure drop likewise from theirs
//!   ([`super::sums`]), and the centreline, the tangents and the other geometric measures
//!   through their generic formulas on the elements that move (those an active member reads),
//!   at the hand-derived node rates and `dl^0` (section 3.1.2); the parameters of a node at once
//!   on 6-direction dual numbers.
//! - [`dual_measures`]: the generic element and transfer code on dual numbers seeded on the
//!   parameter, with the chain operators in dual arithmetic ([`dual_drive`]).

use super::criterion::Criterion;
use super::measures::{Measures, Modal, Selection, SAMPLES_PER_ELEMENT};
use super::pressure::pressure_drop_pascal;
use super::sums::{sum_gradients, SumGradients};
use crate::analysis::{Analysis, AnalysisError, DriveState};
use crate::element::deformation::initial_length_derivative;
use crate::geometry::path::{Mesh, Node};
use crate::geometry::section::Section;
use crate::scalar::Real;
use crate::sensitivity::adjoint::MeshGradient;
use crate::sensitivity::dual::{dual_drive, DualDrive};
use crate::sensitivity::hand::{HandSensitivity, ModalGradients};
use crate::sensitivity::shape_rates::ShapeRate;
use crate::sensitivity::Parameter;
use crate::tube::Tube;
use nalgebra::{DVector, Vector3, Vector4};
use num_dual::{Derivative, Dual64, DualSVec64};
use std::ops::Range;

/// The hand-derived rates of the measures of an analysed tube, prepared once for any number of
/// parameters: the mesh gradients of `omega`, `z` and the listed frequencies (the adjoint form,
/// [`HandSensitivity::mesh_gradients`]) and the values as dual numbers, so that a parameter's
/// rates cost the window of the mesh it changes: O(1) for a node parameter.
pub struct HandRates<'a> {
    tube: &'a Tube<f64>,
    analysis: &'a Analysis,
    gradients: ModalGradients,
    /// Of the length and the pressure drop.
    sums: SumGradients,
    /// The measures' values, with zero rates.
    nominal: Measures<Dual64>,
}

impl<'a> HandRates<'a> {
    /// Prepare the rates of an analysed tube for `criteria`, the pressure drop at `mass_flow`
    /// (kg/s). The listed frequencies' gradients are formed only if one of `criteria` reads
    /// them ([`Criterion::reads_modes`]; otherwise their rates stay zero).
    pub fn new(
        tube: &'a Tube<f64>,
        analysis: &'a Analysis,
        state: &DriveState,
        mass_flow: f64,
        criteria: &[Criterion],
    ) -> Result<Self, AnalysisError> {
        let hand = HandSensitivity::new(tube, analysis, state, analysis.phase_difference.signum())?;
        let listed = if criteria.iter().any(Criterion::reads_modes) { analysis.modes.len() } else { 0 };
        let modes: Vec<(f64, DVector<f64>)> =
            (0..listed).map(|j| (state.undamped.omegas[j], state.undamped.shapes.column(j).into_owned())).collect();
        let gradients = hand.mesh_gradients(&modes, criteria.iter().any(Criterion::reads_sensors));
        let nominal = Measures::of(analysis, &tube.fluid, mass_flow).map(Dual64::from);
        let sums = sum_gradients(&analysis.mesh, &analysis.element_lengths, &tube.fluid, mass_flow);
        Ok(HandRates { tube, analysis, gradients, sums, nominal })
    }

    /// The part of the mesh of the elements `window` (and their nodes) moving along each of
    /// `shapes` at the hand-derived node, section and `l^0` rates (section 3.1.2), and its `l^0`.
    fn part<D: Directions>(&self, shapes: &[ShapeRate], window: Range<usize>) -> (Mesh<D>, Vec<D>) {
        let (mesh, n) = (&self.analysis.mesh, shapes.len());
        let nodes = (window.start..=window.end)
            .map(|j| {
                let (node, rates) = (&mesh.nodes[j], shapes.iter().map(|s| s.node(j)).collect::<Vec<_>>());
                Node {
                    position: Vector3::from_fn(|c, _| D::lift(n, node.position[c], |i| rates[i].position[c])),
                    euler: Vector4::from_fn(|c, _| D::lift(n, node.euler[c], |i| rates[i].euler[c])),
                }
            })
            .collect();
        let sections = window
            .clone()
            .map(|e| {
                let (s, rates) = (&mesh.sections[e], shapes.iter().map(|s| s.diameter(e)).collect::<Vec<_>>());
                Section {
                    outer_diameter: D::lift(n, s.outer_diameter, |i| rates[i].0),
                    inner_diameter: D::lift(n, s.inner_diameter, |i| rates[i].1),
                }
            })
            .collect();
        let lengths = window
            .clone()
            .map(|e| {
                let (p, q) = (&mesh.nodes[e], &mesh.nodes[e + 1]);
                D::lift(n, self.analysis.element_lengths[e], |i| {
                    initial_length_derivative(p, q, &shapes[i].node(e), &shapes[i].node(e + 1))
                })
            })
            .collect();
        let part = Mesh {
            origin: mesh.origin.map(D::c),
            nodes,
            sections,
            segment_of_element: mesh.segment_of_element[window].to_vec(),
        };
        (part, lengths)
    }

    /// Write the rates along each of `shapes` (at most [`Directions::COUNT`]) into `m` (the
    /// nominal measures, or a copy): the modal ones, the length and the pressure drop from
    /// their mesh gradients, and the geometric measures of the elements the shapes change that
    /// are `read` (all if `None`), by the generic formulas on [`HandRates::part`]. Returns the
    /// runs of consecutive elements whose measures were written.
    fn patch<D: Directions>(
        &self,
        m: &mut Measures<D>,
        shapes: &[ShapeRate],
        read: Option<&[bool]>,
    ) -> Vec<Range<usize>> {
        let n = shapes.len();
        let along = |x: &mut D, gradient: &MeshGradient| *x = D::lift(n, x.re(), |i| gradient.along(&shapes[i]));
        along(&mut m.omega, &self.gradients.omega);
        along(&mut m.z, &self.gradients.z);
        for (mode, gradient) in m.modes.iter_mut().zip(&self.gradients.modes) {
            along(mode, gradient);
        }
        for (amplitude, gradient) in m.sensor_amplitudes.iter_mut().zip(&self.gradients.sensor_amplitudes) {
            along(amplitude, gradient);
        }
        along(&mut m.length, &self.sums.length);
        along(&mut m.pressure_drop, &self.sums.pressure_drop);
        let elements = m.lengths.len();
        let changed = shapes.iter().map(|s| s.elements(elements)).filter(|w| !w.is_empty());
        let Some(window) = changed.reduce(|a, b| a.start.min(b.start)..a.end.max(b.end)) else {
            return Vec::new();
        };
        let mut runs: Vec<Range<usize>> = Vec::new();
        for e in window.filter(|&e| read.is_none_or(|read| read[e])) {
            match runs.last_mut() {
                Some(run) if run.end == e => run.end += 1,
                _ => runs.push(e..e + 1),
            }
        }
        let zero = D::zero();
        for run in &runs {
            let (part, lengths) = self.part::<D>(shapes, run.clone());
            let modal = Modal { omega: zero, z: zero, sensor_amplitudes: [zero; 2], modes: Vec::new() };
            let local = Measures::new(&part, lengths, modal, zero, self.tube.fluid.design_pressure);
            splice(m, &local, run.clone(), run.start);
        }
        runs
    }

    /// The rates of all measures along `parameter` (a whole copy of the measures: O(n)).
    pub fn measures(&self, parameter: &Parameter) -> Measures<Dual64> {
        let mut m = self.nominal.clone();
        self.patch(&mut m, &[ShapeRate::new(self.tube, &self.analysis.mesh, parameter)], None);
        m
    }

    /// Each of `parameters` with its shape rate, in groups of at most [`Group::COUNT`]
    /// consecutive ones that change the same elements (the six of a node, the dimensions of an
    /// arc), whose rates one pass over their window carries at once.
    fn groups(&self, parameters: &[Parameter]) -> Vec<Vec<ShapeRate>> {
        let elements = self.analysis.element_lengths.len();
        let mut groups: Vec<Vec<ShapeRate>> = Vec::new();
        for p in parameters {
            let shape = ShapeRate::new(self.tube, &self.analysis.mesh, p);
            match groups.last_mut() {
                Some(g) if g.len() < Group::COUNT && g[0].elements(elements) == shape.elements(elements) => {
                    g.push(shape)
                }
                _ => groups.push(vec![shape]),
            }
        }
        groups
    }

    /// The rates of `criteria` along each of `parameters` (`[parameter][criterion]`), each
    /// through its active member at this design under `selection` (the analysis's,
    /// [`Selection::of`]; zero for a criterion the tube does not have); `progress` is told the
    /// parameters done after each group of them (one, or up to a node's six). A
    /// node parameter costs O(1).
    pub fn criteria(
        &self,
        parameters: &[Parameter],
        criteria: &[Criterion],
        selection: &Selection,
        progress: crate::Progress<'_>,
    ) -> Vec<Vec<f64>> {
        let values = self.nominal.map(|x| x.re);
        let actives: Vec<Option<usize>> = criteria.iter().map(|c| c.active_member(&values, selection)).collect();
        // The elements whose geometric measures an active member reads (every one for the
        // length and the pressure drop, whose rates every window gives anyway).
        let elements = values.lengths.len();
        // Per criterion, the elements of its active member if it reads geometric measures alone
        // (a window that misses them leaves its rate at exactly 0), else `None`.
        let reads: Vec<Option<Vec<usize>>> = criteria
            .iter()
            .zip(&actives)
            .map(|(c, k)| k.and_then(|k| c.member_elements(selection, k, elements)).filter(|e| !e.is_empty()))
            .collect();
        let mut read = vec![false; elements];
        for e in reads.iter().flatten().flatten() {
            read[*e] = true;
        }
        let mut actives = Actives { criteria, actives, reads, selection, rows: Vec::with_capacity(parameters.len()) };
        self.each_group(parameters, Some(&read), &mut actives, progress);
        actives.rows
    }

    /// The rates of every member of each of `criteria` ([`Criterion::member`] under
    /// `selection`) along each of `parameters`: `[criterion][member][parameter]`. A member that
    /// reads the geometric measures of elements a parameter leaves as they are keeps a rate of
    /// exactly 0 without being evaluated, so that a node parameter costs the members of its two
    /// elements (and the modal ones), not every member.
    pub fn member_rates(
        &self,
        parameters: &[Parameter],
        criteria: &[Criterion],
        selection: &Selection,
    ) -> Vec<Vec<Vec<f64>>> {
        let elements = self.analysis.element_lengths.len();
        let mut members = Members {
            criteria,
            selection,
            by_element: vec![Vec::new(); elements],
            everywhere: Vec::new(),
            table: Vec::with_capacity(criteria.len()),
        };
        for (c, criterion) in criteria.iter().enumerate() {
            let count = criterion.member_count(&self.nominal, selection);
            for k in 0..count {
                match criterion.member_elements(selection, k, elements) {
                    Some(read) if !read.is_empty() => read.into_iter().for_each(|e| members.by_element[e].push((c, k))),
                    _ => members.everywhere.push((c, k)),
                }
            }
            members.table.push(vec![vec![0.0; parameters.len()]; count]);
        }
        self.each_group(parameters, None, &mut members, &mut |_| ());
        members.table
    }

    /// Patch the measures along each group of `parameters` ([`HandRates::groups`], with
    /// `read`, [`HandRates::patch`]) and let `reader` take their rates: a group of more than two
    /// at once, on [`Group`] numbers, the others one by one on [`Dual64`] (a group's numbers
    /// cost more than twice a single rate's over a long window); `progress` is told after each
    /// group.
    fn each_group(
        &self,
        parameters: &[Parameter],
        read: Option<&[bool]>,
        reader: &mut impl Reader,
        progress: crate::Progress<'_>,
    ) {
        let single = self.nominal.clone();
        let group = self.nominal.map(|x| Group::c(x.re));
        let (mut single_work, mut group_work) = (single.clone(), group.clone());
        let mut first = 0;
        for shapes in self.groups(parameters) {
            if shapes.len() > 2 {
                self.read_along(&mut group_work, &group, &shapes, first, read, reader);
            } else {
                for (i, shape) in shapes.iter().enumerate() {
                    self.read_along(&mut single_work, &single, std::slice::from_ref(shape), first + i, read, reader);
                }
            }
            first += shapes.len();
            progress(first);
        }
    }

    /// Patch `work` along `shapes`, the parameters `first..`, let `reader` take their rates,
    /// and restore `work` to `nominal`.
    fn read_along<D: Directions>(
        &self,
        work: &mut Measures<D>,
        nominal: &Measures<D>,
        shapes: &[ShapeRate],
        first: usize,
        read: Option<&[bool]>,
        reader: &mut impl Reader,
    ) {
        let runs = self.patch(work, shapes, read);
        reader.read(work, &runs, first..first + shapes.len());
        restore(work, nominal, &runs);
    }
}

/// What [`HandRates::each_group`] takes from the measures patched along a group of parameters.
trait Reader {
    /// Take the rates along the `parameters` (indices into the list, in the order of the
    /// directions of `m`'s numbers) from `m`, whose geometric measures were patched over `runs`
    /// of elements.
    fn read<D: Directions>(&mut self, m: &Measures<D>, runs: &[Range<usize>], parameters: Range<usize>);
}

/// The active member of each criterion (zero where it has none, or where it reads only
/// elements outside the window), a row per parameter.
struct Actives<'c> {
    criteria: &'c [Criterion],
    actives: Vec<Option<usize>>,
    reads: Vec<Option<Vec<usize>>>,
    selection: &'c Selection,
    rows: Vec<Vec<f64>>,
}

impl Reader for Actives<'_> {
    fn read<D: Directions>(&mut self, m: &Measures<D>, runs: &[Range<usize>], parameters: Range<usize>) {
        let each = self.criteria.iter().zip(&self.actives).zip(&self.reads);
        let patched = |e: &usize| runs.iter().any(|run| run.contains(e));
        let rates: Vec<D> = each
            .map(|((c, active), reads)| match (active, reads) {
                (None, _) => D::zero(),
                (Some(_), Some(e)) if !e.iter().any(patched) => D::zero(),
                (Some(k), _) => c.member(m, self.selection, *k),
            })
            .collect();
        self.rows.extend((0..parameters.len()).map(|i| rates.iter().map(|r| r.rate(i)).collect()));
    }
}

/// Every member of each criterion (`table[criterion][member][parameter]`), evaluated where it
/// reads a patched element or reads no element's (the modal members, the sums).
struct Members<'c> {
    criteria: &'c [Criterion],
    selection: &'c Selection,
    /// Per element, the `(criterion, member)` pairs that read its geometric measures.
    by_element: Vec<Vec<(usize, usize)>>,
    /// The pairs that read none (every parameter may move them).
    everywhere: Vec<(usize, usize)>,
    table: Vec<Vec<Vec<f64>>>,
}

impl Reader for Members<'_> {
    fn read<D: Directions>(&mut self, m: &Measures<D>, runs: &[Range<usize>], parameters: Range<usize>) {
        let patched = runs.iter().flat_map(|run| run.clone()).flat_map(|e| &self.by_element[e]);
        for &(c, k) in self.everywhere.iter().chain(patched) {
            let member = self.criteria[c].member(m, self.selection, k);
            for (i, p) in parameters.clone().enumerate() {
                self.table[c][k][p] = member.rate(i);
            }
        }
    }
}

/// Undo [`HandRates::patch`] of the `runs` of elements: `m` back to `nominal`.
fn restore<D: Copy>(m: &mut Measures<D>, nominal: &Measures<D>, runs: &[Range<usize>]) {
    (m.omega, m.z, m.sensor_amplitudes) = (nominal.omega, nominal.z, nominal.sensor_amplitudes);
    (m.length, m.pressure_drop) = (nominal.length, nominal.pressure_drop);
    m.modes.copy_from_slice(&nominal.modes);
    for run in runs {
        splice(m, nominal, run.clone(), 0);
    }
}

/// The dual numbers the hand-derived rates are carried on: rates along up to `COUNT`
/// parameters at once.
trait Directions: Real {
    /// How many rates a number carries.
    const COUNT: usize;
    /// The number of value `value` and rates `rate(i)` for `i < count` (`count <= COUNT`; the
    /// others 0).
    fn lift(count: usize, value: f64, rate: impl Fn(usize) -> f64) -> Self;
    /// Its rate `i`.
    fn rate(&self, i: usize) -> f64;
}

impl Directions for Dual64 {
    const COUNT: usize = 1;
    fn lift(count: usize, value: f64, rate: impl Fn(usize) -> f64) -> Self {
        Dual64::new(value, if count > 0 { rate(0) } else { 0.0 })
    }
    fn rate(&self, i: usize) -> f64 {
        debug_assert_eq!(i, 0);
        self.eps
    }
}

/// The rates of a group of parameters (the six of a node).
type Group = DualSVec64<6>;

impl Directions for Group {
    const COUNT: usize = 6;
    fn lift(count: usize, value: f64, rate: impl Fn(usize) -> f64) -> Self {
        Group::new(value, Derivative::some(nalgebra::SVector::from_fn(|i, _| if i < count { rate(i) } else { 0.0 })))
    }
    fn rate(&self, i: usize) -> f64 {
        self.eps.0.as_ref().map_or(0.0, |eps| eps[i])
    }
}

/// Copy the entries of the elements `window` (their lengths, turns, rolls, chords, diameters and hoop
/// stresses, their nodes' tangents, their centreline samples) into `m` from `source`, whose element 0 is
/// element `offset` of `m`.
fn splice<D: Copy>(m: &mut Measures<D>, source: &Measures<D>, window: Range<usize>, offset: usize) {
    let (first, last) = (window.start, window.end);
    let (from, to) = (first - offset, last - offset);
    m.lengths[first..last].copy_from_slice(&source.lengths[from..to]);
    m.turns[first..last].copy_from_slice(&source.turns[from..to]);
    m.rolls[first..last].copy_from_slice(&source.rolls[from..to]);
    m.diameters[first..last].copy_from_slice(&source.diameters[from..to]);
    m.hoop_stresses[first..last].copy_from_slice(&source.hoop_stresses[from..to]);
    m.chords[first..last].copy_from_slice(&source.chords[from..to]);
    m.tangents[first..=last].copy_from_slice(&source.tangents[from..=to]);
    let k = SAMPLES_PER_ELEMENT;
    m.samples[k * first..=k * last].copy_from_slice(&source.samples[k * from..=k * to]);
}

/// The hand-derived gradient of each of `criteria` over `parameters` (`[parameter][criterion]`,
/// SI units of the criterion per SI unit of the parameter), the pressure drop at `mass_flow`;
/// `progress` is told the parameters done after each group of them. O(n) in all for the node parameters
/// ([`HandRates::criteria`], under the analysis's [`Selection::of`]).
///
/// ```
/// use coriolis::analysis::{analyze_with_state, Options};
/// use coriolis::design::{rates::criteria_gradients, Criterion};
/// use coriolis::sensitivity::Parameter;
/// let file = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/sultan_hemp_utube.toml");
/// let tube = coriolis::load_tube(std::path::Path::new(file)).expect("fixture");
/// let (analysis, state) = analyze_with_state(&tube, tube.path.mesh(), &Options::default()).expect("analysis");
/// let outer = Parameter::parse("outer_diameter", &tube).expect("parameter");
/// let criteria = [Criterion::Omega, Criterion::Sensitivity];
/// let table = criteria_gradients(&tube, &analysis, &state, &[outer], &criteria, 1e-3, &mut |_| ()).expect("rates");
/// // A thicker wall stiffens the tube (section 4.2): omega rises, z falls.
/// assert!(table[0][0] > 0.0 && table[0][1] < 0.0);
/// ```
pub fn criteria_gradients(
    tube: &Tube<f64>,
    analysis: &Analysis,
    state: &DriveState,
    parameters: &[Parameter],
    criteria: &[Criterion],
    mass_flow: f64,
    progress: crate::Progress<'_>,
) -> Result<Vec<Vec<f64>>, AnalysisError> {
    let rates = HandRates::new(tube, analysis, state, mass_flow, criteria)?;
    Ok(rates.criteria(parameters, criteria, &Selection::of(analysis), progress))
}

/// The rates of the measures of an analysed tube by dual numbers seeded on `parameter`, from
/// the converged `f64` drive pair and listed modes of `state` ([`dual_drive`]), the pressure
/// drop at `mass_flow`.
pub fn dual_measures(
    tube: &Tube<f64>,
    analysis: &Analysis,
    state: &DriveState,
    parameter: &Parameter,
    mass_flow: f64,
) -> Result<Measures<Dual64>, AnalysisError> {
    let DualDrive { mesh, elements, omega, z, sensor_amplitudes, mut modes } =
        dual_drive(tube, state, parameter, analysis.phase_difference.signum())?;
    modes.truncate(analysis.modes.len());
    let lengths: Vec<Dual64> = elements.iter().map(|e| e.initial_length).collect();
    let pressure = pressure_drop_pascal(&mesh, &lengths, &tube.fluid, mass_flow);
    Ok(Measures::new(
        &mesh,
        lengths,
        Modal { omega, z, sensor_amplitudes, modes },
        pressure,
        tube.fluid.design_pressure,
    ))
}
