//! Rates of the [`Measures`] along one shape parameter, two independent ways, each as measures
//! on dual numbers (value and rate) so that every criterion's rate follows from the same
//! [`super::criterion`] code:
//!
//! - [`HandRates`]: the hand-derived rates: `d omega`, `d z` and the listed frequencies'
//!   `d omega_j = phi_j^T (dK - omega_j^2 dM) phi_j / (2 omega_j)` (`phi_j^T M phi_j = 1`) from
//!   their mesh gradients (the adjoint form, [`HandSensitivity::mesh_gradients`]) along the
//!   shape rate of the nodes and sections, and the centreline, the tangents and the pressure
//!   drop through their generic formulas on the part of the mesh that moves, at the
//!   hand-derived node rates and `dl^0` (section 3.1.2).
//! - [`dual_measures`]: the generic element and transfer code on dual numbers seeded on the
//!   parameter, with the chain operators in dual arithmetic ([`dual_drive`]).

use super::criterion::Criterion;
use super::measures::{Measures, Modal, Selection, SAMPLES_PER_ELEMENT};
use super::pressure::pressure_drop_pascal;
use crate::analysis::{Analysis, AnalysisError, DriveState};
use crate::element::deformation::initial_length_derivative;
use crate::geometry::path::{Mesh, Node};
use crate::geometry::section::Section;
use crate::sensitivity::dual::{dual_drive, DualDrive};
use crate::sensitivity::hand::{HandSensitivity, ModalGradients};
use crate::sensitivity::shape_rates::ShapeRate;
use crate::sensitivity::Parameter;
use crate::tube::Tube;
use nalgebra::DVector;
use num_dual::Dual64;
use std::ops::Range;

/// The hand-derived rates of the measures of an analysed tube, prepared once for any number of
/// parameters: the mesh gradients of `omega`, `z` and the listed frequencies (the adjoint form,
/// [`HandSensitivity::mesh_gradients`]) and the values as dual numbers, so that a parameter's
/// rates cost the window of the mesh it changes: O(1) for a node parameter.
pub struct HandRates<'a> {
    tube: &'a Tube<f64>,
    analysis: &'a Analysis,
    gradients: ModalGradients,
    /// The measures' values, with zero rates.
    nominal: Measures<Dual64>,
    mass_flow: f64,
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
        Ok(HandRates { tube, analysis, gradients, nominal, mass_flow })
    }

    /// The part of the mesh of the elements `window` (and their nodes) moving along `shape` at
    /// the hand-derived node, section and `l^0` rates (section 3.1.2), and its `l^0`.
    fn part(&self, shape: &ShapeRate, window: Range<usize>) -> (Mesh<Dual64>, Vec<Dual64>) {
        let mesh = &self.analysis.mesh;
        let lift = |x: f64, dx: f64| Dual64::new(x, dx);
        let nodes = (window.start..=window.end)
            .map(|j| {
                let (node, rate) = (&mesh.nodes[j], shape.node(j));
                Node {
                    position: node.position.zip_map(&rate.position, lift),
                    euler: node.euler.zip_map(&rate.euler, lift),
                }
            })
            .collect();
        let sections = window
            .clone()
            .map(|e| {
                let (s, (outer, inner)) = (&mesh.sections[e], shape.diameter(e));
                Section { outer_diameter: lift(s.outer_diameter, outer), inner_diameter: lift(s.inner_diameter, inner) }
            })
            .collect();
        let lengths = window
            .clone()
            .map(|e| {
                let nodes = &mesh.nodes;
                let rate = initial_length_derivative(&nodes[e], &nodes[e + 1], &shape.node(e), &shape.node(e + 1));
                lift(self.analysis.element_lengths[e], rate)
            })
            .collect();
        let part = Mesh {
            origin: mesh.origin.map(Dual64::from),
            nodes,
            sections,
            segment_of_element: mesh.segment_of_element[window].to_vec(),
        };
        (part, lengths)
    }

    /// Write the rates along `shape` into `m` (the nominal measures, or a copy): the modal ones
    /// from the mesh gradients, the length and the pressure drop from the window of the mesh
    /// the shape changes, and the geometric measures of that window's elements (the generic
    /// formulas on [`HandRates::part`]) if it has one of `read` (all if `None`). Returns the
    /// elements whose measures were written.
    fn patch(&self, m: &mut Measures<Dual64>, shape: &ShapeRate, read: Option<&[bool]>) -> Range<usize> {
        m.omega.eps = self.gradients.omega.along(shape);
        m.z.eps = self.gradients.z.along(shape);
        for (mode, gradient) in m.modes.iter_mut().zip(&self.gradients.modes) {
            mode.eps = gradient.along(shape);
        }
        for (amplitude, gradient) in m.sensor_amplitudes.iter_mut().zip(&self.gradients.sensor_amplitudes) {
            amplitude.eps = gradient.along(shape);
        }
        let window = shape.elements(m.lengths.len());
        if window.is_empty() {
            return window;
        }
        let (part, lengths) = self.part(shape, window.clone());
        m.pressure_drop.eps = pressure_drop_pascal(&part, &lengths, &self.tube.fluid, self.mass_flow).eps;
        m.length.eps = lengths.iter().map(|l| l.eps).sum();
        if read.is_some_and(|read| !read[window.clone()].contains(&true)) {
            return window.start..window.start;
        }
        let (zero, pressure) = (Dual64::from(0.0), m.pressure_drop);
        let modal = Modal { omega: zero, z: zero, sensor_amplitudes: [zero; 2], modes: Vec::new() };
        let local = Measures::new(&part, lengths, modal, pressure, self.tube.fluid.design_pressure);
        splice(m, &local, window.clone(), window.start);
        window
    }

    /// Undo [`HandRates::patch`] of the elements `window`.
    fn restore(&self, m: &mut Measures<Dual64>, window: Range<usize>) {
        let nominal = &self.nominal;
        (m.omega, m.z, m.sensor_amplitudes) = (nominal.omega, nominal.z, nominal.sensor_amplitudes);
        (m.length, m.pressure_drop) = (nominal.length, nominal.pressure_drop);
        m.modes.copy_from_slice(&nominal.modes);
        if !window.is_empty() {
            splice(m, nominal, window, 0);
        }
    }

    /// The rates of all measures along `parameter` (a whole copy of the measures: O(n)).
    pub fn measures(&self, parameter: &Parameter) -> Measures<Dual64> {
        let mut m = self.nominal.clone();
        self.patch(&mut m, &ShapeRate::new(self.tube, &self.analysis.mesh, parameter), None);
        m
    }

    /// The rates of `criteria` along each of `parameters` (`[parameter][criterion]`), each
    /// through its active member at this design under `selection` (the analysis's,
    /// [`Selection::of`]; zero for a criterion the tube does not have); `progress` is told after
    /// each parameter. A node parameter costs O(1).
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
        let mut work = self.nominal.clone();
        parameters
            .iter()
            .enumerate()
            .map(|(done, p)| {
                let window = self.patch(&mut work, &ShapeRate::new(self.tube, &self.analysis.mesh, p), Some(&read));
                let row = criteria
                    .iter()
                    .zip(&actives)
                    .zip(&reads)
                    .map(|((c, active), reads)| match (active, reads) {
                        (None, _) => 0.0,
                        (Some(_), Some(e)) if !e.iter().any(|e| window.contains(e)) => 0.0,
                        (Some(k), _) => c.member(&work, selection, *k).eps,
                    })
                    .collect();
                self.restore(&mut work, window);
                progress(done + 1);
                row
            })
            .collect()
    }
}

impl HandRates<'_> {
    /// The rates of every member of each of `criteria` ([`Criterion::member`] under
    /// `selection`) along each of `parameters`: `[criterion][member][parameter]`, through one
    /// working copy of the measures, so that the memory is that of the table.
    pub fn member_rates(
        &self,
        parameters: &[Parameter],
        criteria: &[Criterion],
        selection: &Selection,
    ) -> Vec<Vec<Vec<f64>>> {
        let mut work = self.nominal.clone();
        let mut table: Vec<Vec<Vec<f64>>> =
            criteria.iter().map(|c| vec![vec![0.0; parameters.len()]; c.member_count(&work, selection)]).collect();
        for (i, p) in parameters.iter().enumerate() {
            let window = self.patch(&mut work, &ShapeRate::new(self.tube, &self.analysis.mesh, p), None);
            for (c, rows) in criteria.iter().zip(&mut table) {
                for (k, row) in rows.iter_mut().enumerate() {
                    row[i] = c.member(&work, selection, k).eps;
                }
            }
            self.restore(&mut work, window);
        }
        table
    }
}

/// Copy the entries of the elements `window` (their lengths, turns, chords, diameters and hoop
/// stresses, their nodes' tangents, their centreline samples) into `m` from `source`, whose element 0 is
/// element `offset` of `m`.
fn splice(m: &mut Measures<Dual64>, source: &Measures<Dual64>, window: Range<usize>, offset: usize) {
    let (first, last) = (window.start, window.end);
    let (from, to) = (first - offset, last - offset);
    m.lengths[first..last].copy_from_slice(&source.lengths[from..to]);
    m.turns[first..last].copy_from_slice(&source.turns[from..to]);
    m.diameters[first..last].copy_from_slice(&source.diameters[from..to]);
    m.hoop_stresses[first..last].copy_from_slice(&source.hoop_stresses[from..to]);
    m.chords[first..last].copy_from_slice(&source.chords[from..to]);
    m.tangents[first..=last].copy_from_slice(&source.tangents[from..=to]);
    let k = SAMPLES_PER_ELEMENT;
    m.samples[k * first..=k * last].copy_from_slice(&source.samples[k * from..=k * to]);
}

/// The hand-derived gradient of each of `criteria` over `parameters` (`[parameter][criterion]`,
/// SI units of the criterion per SI unit of the parameter), the pressure drop at `mass_flow`;
/// `progress` is told after each parameter. O(n) in all for the node parameters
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
