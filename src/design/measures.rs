//! The primitive quantities every design criterion is computed from, over one scalar type: the
//! drive frequency and sensitivity, the listed undamped frequencies, the element lengths, the
//! nodes' tangents, the centreline samples, the elements' outer diameters and the pressure drop.
//!
//! On `f64` they are the criteria's values; on dual numbers they carry rates, either from the
//! generic pipeline seeded on a parameter or from the hand-derived rates
//! ([`super::rates`]); the criteria ([`super::criterion`]) are then the same code on all three.

use super::pressure::pressure_drop_pascal;
use crate::analysis::Analysis;
use crate::element::deformation::torsion_ratio;
use crate::element::inertia::hermite;
use crate::geometry::euler::{rotation_matrix, tangent, turn_angle};
use crate::geometry::path::{rotation_between, Mesh};
use crate::scalar::Real;
use crate::tube::Fluid;
use nalgebra::Vector3;

/// Samples of the centreline per element (for the envelope and the clearance).
pub const SAMPLES_PER_ELEMENT: usize = 8;

/// Sampled centreline points of a mesh with element lengths `lengths`, with their arc-length
/// coordinate (m): the inlet, then `SAMPLES_PER_ELEMENT` points per element. Generic, so that
/// dual numbers give the samples' rates.
pub fn centreline<T: Real>(mesh: &Mesh<T>, lengths: &[T]) -> Vec<(T, Vector3<T>)> {
    let nodes = &mesh.nodes;
    let tangents: Vec<Vector3<T>> = nodes.iter().map(|n| tangent(&n.euler)).collect();
    let mut points = Vec::with_capacity(1 + SAMPLES_PER_ELEMENT * lengths.len());
    points.push((T::zero(), nodes[0].position));
    let mut start = T::zero();
    for (e, &l0) in lengths.iter().enumerate() {
        let (p, q) = (&nodes[e], &nodes[e + 1]);
        let (tp, tq) = (tangents[e], tangents[e + 1]);
        for k in 1..=SAMPLES_PER_ELEMENT {
            let xi = k as f64 / SAMPLES_PER_ELEMENT as f64;
            let (n, _) = hermite(xi);
            let x = p.position * T::c(n[0]) + tp * (l0 * T::c(n[1])) + q.position * T::c(n[2]) + tq * (l0 * T::c(n[3]));
            points.push((start + l0 * T::c(xi), x));
        }
        start += l0;
    }
    points
}

/// The angle (rad) whose sine is `ratio`, held at `+-pi/2` beyond `+-1` (the rounding of a
/// half turn of roll), where `asin` has no rate.
fn roll_angle<T: Real>(ratio: T) -> T {
    if ratio.re().abs() < 1.0 {
        ratio.asin()
    } else {
        T::c(std::f64::consts::FRAC_PI_2.copysign(ratio.re()))
    }
}

/// The quantities of one tube (SI units).
#[derive(Clone, Debug, PartialEq)]
pub struct Measures<T> {
    /// Drive frequency (rad/s).
    pub omega: T,
    /// Measurement sensitivity (rad s/kg).
    pub z: T,
    /// Each sensor's drive-mode amplitude along the sensor direction at unit modal mass
    /// (m/sqrt(kg)).
    pub sensor_amplitudes: [T; 2],
    /// Listed undamped circular frequencies, lowest first (rad/s).
    pub modes: Vec<T>,
    /// Element lengths `l^0` (m).
    pub lengths: Vec<T>,
    /// Centreline length, their sum (m).
    pub length: T,
    /// Each node's tangent `e_1`.
    pub tangents: Vec<Vector3<T>>,
    /// Each element's turn: the angle between its two node triads (rad).
    pub turns: Vec<T>,
    /// Each element's roll: the signed angle of its end triads' relative roll about its axis,
    /// `asin` of eq. (1)'s stress-free torsion over `l^0` ([`torsion_ratio`], rad).
    pub rolls: Vec<T>,
    /// The inlet point (m), [`Mesh::origin`].
    pub origin: Vector3<T>,
    /// Centreline samples relative to the inlet (m): the inlet, then `SAMPLES_PER_ELEMENT` per
    /// element. Relative, so that the clearance keeps its digits wherever the tube is placed
    /// (absolute samples 1e6 m out lost 1e-10 m of it); the envelope adds [`Measures::origin`].
    pub samples: Vec<Vector3<T>>,
    /// Each element's unit chord, from its nodes' positions relative to the inlet.
    pub chords: Vec<Vector3<T>>,
    /// Each element's outer diameter (m).
    pub diameters: Vec<T>,
    /// Each element's hoop stress at the bore under the design pressure `p` (Pa): Lame's
    /// `p (r_o^2 + r_i^2) / (r_o^2 - r_i^2)`.
    pub hoop_stresses: Vec<T>,
    /// Pressure drop at the stated mass flow (Pa).
    pub pressure_drop: T,
}

/// The modal quantities of [`Measures`]: from the drive eigenpair and the listed modes.
#[derive(Clone, Debug, PartialEq)]
pub struct Modal<T> {
    /// Drive frequency (rad/s).
    pub omega: T,
    /// Measurement sensitivity (rad s/kg).
    pub z: T,
    /// Each sensor's drive-mode amplitude at unit modal mass (m/sqrt(kg)).
    pub sensor_amplitudes: [T; 2],
    /// Listed undamped circular frequencies (rad/s).
    pub modes: Vec<T>,
}

impl<T: Real> Measures<T> {
    /// Gather the geometric quantities of `mesh` with element lengths `lengths` and the hoop
    /// stresses under `design_pressure` (Pa); the `modal` ones and the pressure drop are given.
    pub fn new(mesh: &Mesh<T>, lengths: Vec<T>, modal: Modal<T>, pressure_drop: T, design_pressure: f64) -> Self {
        let Modal { omega, z, sensor_amplitudes, modes } = modal;
        let tangents = mesh.nodes.iter().map(|n| tangent(&n.euler)).collect();
        let turns = mesh.nodes.windows(2).map(|pair| turn_angle(&pair[0].euler, &pair[1].euler)).collect();
        let triads: Vec<_> = mesh.nodes.iter().map(|n| rotation_matrix(&n.euler)).collect();
        let rolls = triads.windows(2).map(|t| roll_angle(torsion_ratio(&t[0], &t[1]))).collect();
        let samples = centreline(mesh, &lengths).into_iter().map(|(_, x)| x).collect();
        let chords = mesh
            .nodes
            .windows(2)
            .map(|pair| {
                let chord = pair[1].position - pair[0].position;
                chord / chord.norm()
            })
            .collect();
        let diameters = mesh.sections.iter().map(|s| s.outer_diameter).collect();
        let hoop_stresses = mesh
            .sections
            .iter()
            .map(|s| {
                let (outer, inner) = (s.outer_diameter * s.outer_diameter, s.inner_diameter * s.inner_diameter);
                (outer + inner) / (outer - inner) * T::c(design_pressure)
            })
            .collect();
        let length = lengths.iter().fold(T::zero(), |a, &l| a + l);
        Measures {
            omega,
            z,
            sensor_amplitudes,
            modes,
            lengths,
            length,
            tangents,
            turns,
            rolls,
            origin: mesh.origin,
            samples,
            chords,
            diameters,
            hoop_stresses,
            pressure_drop,
        }
    }

    /// The rotations `a_p`, `a_q` from the two node tangents of element `e` onto its chord
    /// ([`rotation_between`]): `+theta/2` and `-theta/2` about the bend axis on an arc of angle
    /// `theta`, both `d / l` on the S-curve of a node moved by `d` across the tube.
    pub fn chord_turns(&self, e: usize) -> [Vector3<T>; 2] {
        [e, e + 1].map(|node| rotation_between(&self.tangents[node], &self.chords[e]))
    }
}

impl<T: nalgebra::Scalar + Copy> Measures<T> {
    /// The measures with `f` applied to every number (for example lifted into dual numbers).
    pub fn map<U: nalgebra::Scalar>(&self, f: impl Fn(T) -> U) -> Measures<U> {
        let all = |v: &[T]| v.iter().map(|&x| f(x)).collect();
        let points = |v: &[Vector3<T>]| v.iter().map(|x| x.map(&f)).collect();
        Measures {
            omega: f(self.omega),
            z: f(self.z),
            sensor_amplitudes: self.sensor_amplitudes.map(&f),
            modes: all(&self.modes),
            lengths: all(&self.lengths),
            length: f(self.length),
            tangents: points(&self.tangents),
            turns: all(&self.turns),
            rolls: all(&self.rolls),
            origin: self.origin.map(&f),
            samples: points(&self.samples),
            chords: points(&self.chords),
            diameters: all(&self.diameters),
            hoop_stresses: all(&self.hoop_stresses),
            pressure_drop: f(self.pressure_drop),
        }
    }
}

impl Measures<f64> {
    /// The values of an analysed tube, the pressure drop at `mass_flow` (kg/s).
    pub fn of(analysis: &Analysis, fluid: &Fluid, mass_flow: f64) -> Self {
        let (mesh, lengths) = (&analysis.mesh, &analysis.element_lengths);
        Measures::new(
            mesh,
            lengths.clone(),
            Modal {
                omega: analysis.omega,
                z: analysis.sensitivity,
                sensor_amplitudes: analysis.sensor_amplitudes,
                modes: analysis.modes.iter().map(|m| m.omega).collect(),
            },
            pressure_drop_pascal(mesh, lengths, fluid, mass_flow),
            fluid.design_pressure,
        )
    }
}

/// The discrete choices behind some criteria, made once on the `f64` values of a design and
/// held fixed while its rates are taken: the drive mode, the mode the Coriolis forces excite,
/// the sample pair of the smallest clearance and the extreme samples along each axis.
#[derive(Clone, Debug, PartialEq)]
pub struct Selection {
    /// 0-based index of the drive mode in the listed modes.
    pub drive: usize,
    /// 0-based index of the Coriolis mode, if another mode is listed.
    pub coriolis: Option<usize>,
    /// Sample pair of the smallest clearance, if the tube comes back towards itself.
    pub clearance: Option<(usize, usize)>,
    /// Per axis, the samples of the least and the largest coordinate (the first of ties).
    pub extremes: [(usize, usize); 3],
}

impl Selection {
    /// The choices of an analysed tube; the Coriolis mode is the analysis's
    /// ([`Analysis::coriolis_mode`]).
    pub fn of(analysis: &Analysis) -> Self {
        let drive = analysis.drive_mode - 1;
        let coriolis = analysis.coriolis_mode;
        let points = centreline(&analysis.mesh, &analysis.element_lengths);
        let clearance = super::clearance::clearance_pair(&points).map(|(i, j, _)| (i, j));
        let extremes = [0, 1, 2].map(|axis| {
            let coordinate = |i: &usize| points[*i].1[axis];
            let least = (0..points.len()).min_by(|a, b| coordinate(a).total_cmp(&coordinate(b))).unwrap_or(0);
            let largest = (0..points.len()).rev().max_by(|a, b| coordinate(a).total_cmp(&coordinate(b))).unwrap_or(0);
            (least, largest)
        });
        Selection { drive, coriolis, clearance, extremes }
    }
}
