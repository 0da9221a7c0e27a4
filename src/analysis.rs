//! The analysis pipeline of the paper, from a tube to its drive frequency and measurement
//! sensitivity: mesh -> elements -> reduced system (eq. 14) -> modes (eqs. 15-17) -> z (eqs. 18-19).

use crate::assembly::{self, Axial, ChainSystem, SystemMatrices, Transfer, TransferError};
use crate::element::Element;
use crate::geometry::path::{Mesh, Planarity};
use crate::modal::centrifugal::centrifugal_shift;
use crate::modal::counted;
use crate::modal::gyroscopic::{self, drive_shift, ChainOperators, DenseOperators, Eigenpair, Moved};
use crate::modal::lanczos::{self, lanczos_modes, lowest_confirmed, Accuracy, RitzModes};
use crate::modal::measurement::{along, amplitude, nodal_mode, phase_difference, sensitivity};
use crate::modal::undamped::{undamped_modes, UndampedModes};
use crate::modal::ModalError;
use crate::scalar::Real;
use crate::tube::{Fluid, Invalid, Material, Tube};
use nalgebra::{Complex, DMatrix, DVector, Vector3};

/// Relative gap below which two frequencies count as one repeated frequency.
pub const REPEATED_FREQUENCY_TOLERANCE: f64 = 1e-6;

/// Largest number of elements of the dense solver (the fallback and the test oracle): its
/// matrices take `O(n^2)` memory (0.9 GB at 384 elements) and its eigen solve `O(n^3)` time.
pub const DENSE_ELEMENT_LIMIT: usize = 400;

/// Why an analysis could not be completed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AnalysisError {
    /// A value of the tube is outside its valid range ([`crate::tube::LIMITS`]).
    #[error("the tube is invalid: {0}")]
    Invalid(Invalid),
    /// The analysis produced a number that is not finite: the tube lies outside what the
    /// numerics can resolve.
    #[error(
        "the analysis gave a non-finite {quantity} ({value}): the tube's magnitudes are beyond what the model resolves"
    )]
    NonFinite {
        /// Which result.
        quantity: &'static str,
        /// Its value.
        value: f64,
    },
    /// The kinematic reduction failed.
    #[error(transparent)]
    Transfer(#[from] TransferError),
    /// The eigen analysis failed.
    #[error(transparent)]
    Modal(#[from] ModalError),
    /// The reduced stiffness is singular where an element's chord stands far across a node's
    /// tangent: a stress-free centreline (the cubic of eq. 9) that sharp is beyond eq. (1).
    #[error(
        "the reduced stiffness matrix is not positive definite, and element {element}'s chord stands at {degrees:.1} \
         degrees to node {node}'s tangent: a stress-free centreline (the cubic of eq. 9) that sharp is beyond what \
         eq. (1) represents, and its stiffness can be singular there; keep each node's tangent near its elements' \
         chords (turn the node with its `rotation`, or move it less)"
    )]
    SkewedChord {
        /// The element (0-based).
        element: usize,
        /// Its node whose tangent the chord stands across.
        node: usize,
        /// The angle between the chord and the tangent (degrees).
        degrees: f64,
    },
    /// The analysis of a design near the tube's, formed by a check (a sample of a difference
    /// quotient, a rounding probe), failed: the tube's own analysis did not.
    #[error("{design} could not be analysed (the tube itself could): {source}")]
    NearbyDesign {
        /// Which design: the parameter and the step.
        design: String,
        /// Why its analysis failed.
        source: Box<AnalysisError>,
    },
    /// The dense solver was needed for a mesh larger than [`DENSE_ELEMENT_LIMIT`].
    #[error("{elements} elements: {why} takes the dense solver, which is limited to {limit} elements (its memory grows as n^2); use a coarser mesh")]
    TooLargeForDense {
        /// Elements of the mesh.
        elements: usize,
        /// The limit.
        limit: usize,
        /// Why the dense solver was needed.
        why: &'static str,
    },
    /// The drive frequency is repeated: the drive mode, and hence z, has no derivatives.
    #[error("the drive frequency is repeated (e.g. a straight tube): the drive mode, and hence z, has no derivatives; choose a tube whose drive mode is separated")]
    RepeatedDriveFrequency,
    /// The drive iteration converged to an eigenpair of the flowing tube that is not its drive
    /// mode (a gyroscopic Sturm count, [`ChainSystem::gyroscopic_frequencies_below`], found
    /// another number of frequencies below it).
    #[error(
        "at the mass flow of {mass_flow:e} kg/s the drive iteration, started from undamped mode {mode} at \
         {start:.4} rad/s, converged to a mode at {omega:.4} rad/s that has {below} frequencies of the flowing \
         tube below it, so it is not mode {mode}, and counting did not reach mode {mode} either (a repeated drive \
         frequency, which its partner plane shares, is not counted to): the flow couples the modes too strongly to \
         follow the drive \
         mode from rest (the model is for flows that shift the frequencies little); lower [fluid] mass_flow"
    )]
    DriveModeLost {
        /// The mass flow (kg/s).
        mass_flow: f64,
        /// The 1-based drive mode.
        mode: usize,
        /// Its undamped frequency (rad/s).
        start: f64,
        /// The frequency the iteration converged to (rad/s).
        omega: f64,
        /// The frequencies of the flowing tube below it.
        below: usize,
    },
    /// The system of the eigenpair derivatives is singular (see [`crate::sensitivity::nelson`]).
    #[error("the eigenpair derivatives cannot be solved: a part of the chain resonates at the drive frequency")]
    SingularDerivativeSystem,
    /// More modes were asked for than [`MAX_MODES`].
    #[error("{requested} modes asked for (listed or driven): at most {limit}")]
    TooManyModes {
        /// The number asked for.
        requested: usize,
        /// The limit.
        limit: usize,
    },
    /// The requested drive mode does not exist.
    #[error("[drive] mode = {requested}: the tube has only {available} modes")]
    NoSuchMode {
        /// Requested 1-based mode.
        requested: usize,
        /// Number of modes of the model.
        available: usize,
    },
    /// A sensor does not move along the sensor direction in the drive mode.
    #[error("sensor node {node} does not move along the sensor direction in the drive mode (mode {mode}): its phase is undefined; choose another node, direction or [drive] mode")]
    SensorAtRest {
        /// The sensor node.
        node: usize,
        /// The 1-based drive mode.
        mode: usize,
    },
}

/// Not `#[from]`, which would also make the value the error's source: `{error:#}` would print
/// its message twice.
impl From<Invalid> for AnalysisError {
    fn from(invalid: Invalid) -> Self {
        AnalysisError::Invalid(invalid)
    }
}

/// Most modes a run lists or drives: each one costs Lanczos steps and a larger Rayleigh-Ritz
/// step, and beyond about a hundred the chain solver's basis turns an analysis of milliseconds
/// into minutes (2000 modes of a 2000-element tube took 10 minutes).
pub const MAX_MODES: usize = 100;

/// Options of [`analyze`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// How many of the lowest modes to list; at most [`MAX_MODES`]. The list reaches the drive
    /// mode regardless, and, if it holds more than one mode, the mode above the drive mode (the
    /// neighbours that the mode separation compares).
    pub mode_count: usize,
}

impl Default for Options {
    fn default() -> Self {
        Options { mode_count: 6 }
    }
}

/// Character of a mode relative to the tube's plane (or, for a non-planar tube, to the sensor axis).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ModeKind {
    /// Motion mostly normal to the tube's plane.
    OutOfPlane,
    /// Motion mostly in the tube's plane.
    InPlane,
    /// Non-planar tube: motion mostly along the sensor direction.
    AlongSensor,
    /// Non-planar tube: motion mostly across the sensor direction.
    AcrossSensor,
    /// Straight tube: motion mostly along the tube (the stretching modes of
    /// `axial = "flexible"`, which the rigid reduction does not have).
    Axial,
    /// No translation to speak of (less than [`TORSION_SHARE`] of the modal mass moves): the
    /// tube twists about its centreline, as a straight tube's torsion modes do.
    Torsion,
}

/// The share of the modal mass in translation below which a mode is [`ModeKind::Torsion`].
pub const TORSION_SHARE: f64 = 1e-6;

impl ModeKind {
    /// Label used in reports and JSON.
    pub fn label(&self) -> &'static str {
        match self {
            ModeKind::OutOfPlane => "out-of-plane",
            ModeKind::InPlane => "in-plane",
            ModeKind::AlongSensor => "along-sensor",
            ModeKind::AcrossSensor => "across-sensor",
            ModeKind::Axial => "axial",
            ModeKind::Torsion => "torsion",
        }
    }
}

/// One entry of the mode list (zero flow).
#[derive(Clone, Debug, PartialEq)]
pub struct ModeSummary {
    /// Circular frequency (rad/s).
    pub omega: f64,
    /// Dominant character.
    pub kind: ModeKind,
    /// Share of the nodal motion (sum of squared displacements) along the reference axis.
    pub axis_share: f64,
    /// Nodal displacements of the mode (eq. 17, m), at unit modal mass `phi^T M phi = 1`
    /// (eq. 16); the sign is arbitrary.
    pub shape: Vec<Vector3<f64>>,
}

/// The result of analyzing a tube.
#[derive(Clone, Debug)]
pub struct Analysis {
    /// Drive circular frequency at the given flow (rad/s).
    pub omega: f64,
    /// Phase difference of eq. (18) at the given flow, `phase(sensor 0) - phase(sensor 1)` (rad),
    /// for the eigenvalue `s = +i omega` (time factor `exp(i omega t)`).
    pub phase_difference: f64,
    /// Measurement sensitivity `|theta| / Q` of eq. (19) (rad s/kg), reported positive.
    pub sensitivity: f64,
    /// The sensor node whose motion leads in phase.
    pub leading_sensor: usize,
    /// Each sensor's drive-mode amplitude along the sensor direction, `|d . v^(x)_node|` at unit
    /// modal mass (`v^T M v = 1`, eq. 16), m/sqrt(kg) ([`crate::modal::measurement::amplitude`]).
    pub sensor_amplitudes: [f64; 2],
    /// 1-based index of the driven mode in the zero-flow mode list.
    pub drive_mode: usize,
    /// Whether the driven frequency is repeated (then the mode moving the sensors along the
    /// sensor direction was taken).
    pub drive_repeated: bool,
    /// The eigen solver that produced the result.
    pub solver: Solver,
    /// The lowest modes at zero flow.
    pub modes: Vec<ModeSummary>,
    /// The mode the Coriolis forces excite (0-based in the mode list): among the listed modes
    /// other than the drive, the one with the largest share `|phi_j^T M Im(v)|` (M-orthonormal
    /// `phi_j`) of the flow-induced part of the drive mode `v`, if no mode left out of the list
    /// can have a larger one (`analysis::coriolis_mode`); `None` if no other is listed, or if the modes
    /// left out may hold it (list more modes).
    pub coriolis_mode: Option<usize>,
    /// Nodal displacement of the drive mode (complex, per node, at `v^T M v = 1`: m/sqrt(kg)).
    pub drive_shape: Vec<Vector3<Complex<f64>>>,
    /// The mesh that was analysed.
    pub mesh: Mesh<f64>,
    /// Initial lengths `l^0` of the elements (m).
    pub element_lengths: Vec<f64>,
    /// Number of degrees of freedom.
    pub dofs: usize,
    /// Reference axis used for the mode labels and the plane of a planar tube.
    pub reference_axis: Vector3<f64>,
    /// Whether the tube is planar.
    pub planar: bool,
    /// What the small-flow linearization costs: the estimated relative shift `d omega / omega`
    /// of the drive frequency by the centripetal `v^2` term of eq. (8) that it drops, at the
    /// tube's mass flow, in its straight-pipe form ([`centrifugal_shift`]; grows as `k~ Q^2`).
    pub centrifugal_shift: f64,
}

impl Analysis {
    /// Drive frequency in Hz.
    pub fn frequency_hz(&self) -> f64 {
        self.omega / (2.0 * std::f64::consts::PI)
    }

    /// Time lag between the sensors per unit flow, `z / omega` (s^2/kg).
    pub fn time_lag(&self) -> f64 {
        self.sensitivity / self.omega
    }
}

/// The elements of a mesh (sections 3.1-3.2).
pub fn elements<T: Real>(mesh: &Mesh<T>, material: &Material, fluid: &Fluid) -> Vec<Element<T>> {
    mesh.nodes
        .windows(2)
        .zip(&mesh.sections)
        .map(|(pair, section)| Element::new(&pair[0], &pair[1], section, material, fluid))
        .collect()
}

/// The model of a mesh up to the reduced equations of motion (sections 3.1-3.3).
#[derive(Clone, Debug)]
pub struct ReducedSystem<T> {
    /// The elements, in flow order.
    pub elements: Vec<Element<T>>,
    /// Transfer functions of eq. (11).
    pub transfer: Transfer<T>,
    /// `M^(q)`, `C^(q)/Q`, `K^(q)` of eq. (14).
    pub matrices: SystemMatrices<T>,
}

/// Elements, transfer functions and reduced matrices of a mesh (sections 3.1-3.3).
pub fn reduced_system<T: Real>(
    mesh: &Mesh<T>,
    material: &Material,
    fluid: &Fluid,
    axial: Axial,
) -> Result<ReducedSystem<T>, TransferError> {
    let elements = elements(mesh, material, fluid);
    let transfer = assembly::transfer(&mesh.nodes, &elements, axial)?;
    let matrices = assembly::system_matrices(&elements, &transfer);
    Ok(ReducedSystem { elements, transfer, matrices })
}

/// Nodal displacements (position rows of eq. 17) of a real DOF vector.
fn nodal_displacements(transfer: &Transfer<f64>, shape: &DVector<f64>) -> Vec<Vector3<f64>> {
    positions(&transfer.nodal_motion(shape))
}

/// The position rows of nodal coordinate motions.
fn positions(motion: &[nalgebra::SVector<f64, 7>]) -> Vec<Vector3<f64>> {
    motion.iter().map(|u| u.fixed_rows::<3>(0).into_owned()).collect()
}

/// Summarize a mode of frequency `omega` (at unit modal mass) by the share of its motion along
/// `axis` (the plane's normal if `planar`), as torsion where the masses `lumped` at the nodes
/// (kg) hardly move, or as axial where a straight tube (its direction `line`) moves along itself.
fn classify(
    omega: f64,
    displacements: Vec<Vector3<f64>>,
    lumped: &[f64],
    axis: &Vector3<f64>,
    planar: bool,
    line: Option<&Vector3<f64>>,
) -> ModeSummary {
    let total: f64 = displacements.iter().map(|u| u.norm_squared()).sum();
    let share_along = |axis: &Vector3<f64>| displacements.iter().map(|u| u.dot(axis).powi(2)).sum::<f64>() / total;
    let share = share_along(axis);
    let translating: f64 = displacements.iter().zip(lumped).map(|(u, m)| m * u.norm_squared()).sum();
    let kind = match (planar, share > 0.5) {
        _ if translating < TORSION_SHARE => ModeKind::Torsion,
        _ if line.is_some_and(|line| share_along(line) > 0.5) => ModeKind::Axial,
        (true, true) => ModeKind::OutOfPlane,
        (true, false) => ModeKind::InPlane,
        (false, true) => ModeKind::AlongSensor,
        (false, false) => ModeKind::AcrossSensor,
    };
    ModeSummary { omega, kind, axis_share: share, shape: displacements }
}

/// The drive mode at zero flow: the requested undamped mode, or, when its frequency is repeated,
/// the combination of the repeated set that moves the sensors most along the sensor direction.
/// Returns the shape and the other members of the repeated set (M-orthonormal).
fn drive_shape_at_rest(
    tube: &Tube<f64>,
    modes: &UndampedModes,
    transfer: &Transfer<f64>,
    index: usize,
) -> (DVector<f64>, Vec<DVector<f64>>) {
    let omega = modes.omegas[index];
    let cluster: Vec<usize> = (0..modes.omegas.len())
        .filter(|&j| (modes.omegas[j] - omega).abs() <= REPEATED_FREQUENCY_TOLERANCE * omega)
        .collect();
    let shape = |j: usize| modes.shapes.column(j).into_owned();
    if cluster.len() == 1 {
        return (shape(index), Vec::new());
    }
    let displacements: Vec<Vec<Vector3<f64>>> =
        cluster.iter().map(|&j| nodal_displacements(transfer, &shape(j))).collect();
    let sensor_matrix =
        DMatrix::from_fn(2, cluster.len(), |s, j| displacements[j][tube.sensors.nodes[s]].dot(&tube.sensors.direction));
    let svd = sensor_matrix.svd(false, true);
    let v_t = svd.v_t.expect("requested V^T");
    let best = (0..svd.singular_values.len())
        .max_by(|&a, &b| svd.singular_values[a].total_cmp(&svd.singular_values[b]))
        .unwrap_or(0);
    // Orthonormal basis of the cluster space with the best combination first (Gram-Schmidt).
    let mut basis: Vec<DVector<f64>> = vec![v_t.row(best).transpose()];
    for j in 0..cluster.len() {
        let mut e = DVector::from_fn(cluster.len(), |i, _| if i == j { 1.0 } else { 0.0 });
        for b in &basis {
            e -= b * b.dot(&e);
        }
        if e.norm() > 1e-8 && basis.len() < cluster.len() {
            basis.push(e.normalize());
        }
    }
    let combine = |c: &DVector<f64>| {
        cluster.iter().zip(c.iter()).fold(DVector::zeros(modes.shapes.nrows()), |acc, (&j, &w)| acc + shape(j) * w)
    };
    (combine(&basis[0]), basis[1..].iter().map(combine).collect())
}

/// The undamped modes with a repeated drive frequency's set rewritten in the basis of
/// [`drive_shape_at_rest`]: the drive combination at the drive mode's place, its partners at the
/// others, so that the mode list labels the set the same way whichever solver found it. Each
/// member's frequency is then its own shape's Rayleigh quotient `sqrt(phi^T K phi / phi^T M phi)`
/// on `chain`: a set split below the tolerance (a straight tube with a node moved 3e-5 of its
/// length, 4.3e-7 apart) would otherwise list the drive combination, the other member's shape,
/// at the lower frequency, and the drive frequency at its partner.
fn aligned(
    mut modes: UndampedModes,
    index: usize,
    rest_shape: &DVector<f64>,
    partners: &[DVector<f64>],
    chain: &ChainSystem<'_, f64>,
) -> UndampedModes {
    if partners.is_empty() {
        return modes;
    }
    let omega = modes.omegas[index];
    let others: Vec<usize> = (0..modes.omegas.len())
        .filter(|&j| j != index && (modes.omegas[j] - omega).abs() <= REPEATED_FREQUENCY_TOLERANCE * omega)
        .collect();
    for (j, phi) in [(index, rest_shape)].into_iter().chain(others.into_iter().zip(partners)) {
        modes.omegas[j] = (phi.dot(&chain.stiffness_times(phi)) / phi.dot(&chain.mass_times(phi))).sqrt();
        modes.shapes.set_column(j, phi);
    }
    modes
}

/// The solved drive problem behind an [`Analysis`], kept for the sensitivity analysis: O(n),
/// no dense matrix (the sensitivities apply the chain operators, [`crate::assembly::chain`]).
#[derive(Clone, Debug)]
pub struct DriveState {
    /// The elements, in flow order.
    pub elements: Vec<Element<f64>>,
    /// Their transfer functions (eq. 11).
    pub transfer: Transfer<f64>,
    /// The drive eigenpair `(s, v^(q))`, `s = i omega`, `v^T M v = 1`.
    pub pair: Eigenpair<f64>,
    /// The undamped modes behind the mode list (at least as many as listed).
    pub undamped: UndampedModes,
}

impl DriveState {
    /// The reduced system as chain operators.
    pub fn chain(&self) -> ChainSystem<'_, f64> {
        ChainSystem { elements: &self.elements, transfer: &self.transfer }
    }
}

/// The eigen solution of a mesh: undamped modes and the drive eigenpair.
struct Solution {
    modes: UndampedModes,
    pair: Eigenpair<f64>,
    /// The other members of a repeated drive frequency (M-orthonormal), if any.
    partners: Vec<DVector<f64>>,
    /// Per mode, whether its shape is good for the rate of its frequency as it is
    /// ([`RitzModes::shapes_converged`]; none of the dense solver's, sharpened all the same).
    shapes_converged: Vec<bool>,
}

/// How far the repeated partners `w` of the drive mode are moved away from it, on both solvers:
/// the stiffness becomes `K + shift M w w^T M`, `shift = 3 omega0^2`, which puts them at twice
/// the drive frequency.
fn partner_shift(omega0: f64) -> f64 {
    3.0 * omega0 * omega0
}

/// The dense reduced matrices as the dense drive iteration uses them.
struct DenseSystem {
    matrices: SystemMatrices<f64>,
    /// `C^(q)` at the tube's mass flow.
    damping: DMatrix<f64>,
    /// `K^(q)` with the repeated partners `w` of the drive mode moved away,
    /// `K + 3 omega0^2 M w w^T M`: exact when the flow does not couple them with the drive mode,
    /// as for a straight tube.
    stiffness: DMatrix<f64>,
}

impl DenseSystem {
    fn new(matrices: SystemMatrices<f64>, partners: &[DVector<f64>], omega0: f64, mass_flow: f64) -> Self {
        let mut stiffness = matrices.stiffness.clone();
        for w in partners {
            let mw = &matrices.mass * w;
            stiffness += &mw * mw.transpose() * partner_shift(omega0);
        }
        let damping = &matrices.coriolis_per_flow * mass_flow;
        DenseSystem { matrices, damping, stiffness }
    }
}

/// The fast path: modes by Lanczos on the chain operators and the drive eigenpair by the O(n)
/// shifted solve, no dense matrix formed. With one start vector (`starts = 1`, the usual case)
/// the modes are confirmed by a Sturm count only when more than the drive mode is wanted. With
/// two (block Lanczos, the retry when one start missed a repeated or close frequency) one mode
/// more than wanted is found, so that a repeated drive frequency is seen whole, and always
/// confirmed; a repeated drive frequency is then resolved along the sensor direction and its
/// partners `w` moved away as on the dense path (`K + 3 omega0^2 M w w^T M`), the solve corrected
/// by the Woodbury identity. `None` when a Sturm count does not confirm the modes or Lanczos
/// does not converge: then use [`dense_solution`].
fn chain_solution(
    tube: &Tube<f64>,
    chain: &ChainSystem<'_, f64>,
    wanted: usize,
    starts: usize,
    accuracy: Accuracy,
) -> Result<Option<Solution>, ModalError> {
    let mut count = if starts > 1 { (wanted + 1).min(chain.dofs()) } else { wanted };
    let (modes, next, shapes_converged) = loop {
        let Some(RitzModes { modes, next, shapes_converged }) = lanczos_modes(chain, count, starts, accuracy)? else {
            return Ok(None);
        };
        // A block run that cuts a repeated pair takes one mode more, so that the Sturm count
        // finds a gap between the last mode and the next.
        let Some(last) = modes.omegas.last().map(|w| w * w) else {
            return Ok(None);
        };
        let cut = next - last <= 2.0 * REPEATED_FREQUENCY_TOLERANCE * last;
        if starts > 1 && cut && count < (wanted + 1 + starts).min(chain.dofs()) {
            count += 1;
            continue;
        }
        break (modes, next, shapes_converged);
    };
    if (starts > 1 || wanted > tube.drive_mode) && !lowest_confirmed(chain, &modes, next) {
        return Ok(None);
    }
    let index = tube.drive_mode - 1;
    let omega0 = modes.omegas[index];
    let (rest_shape, partners) = drive_shape_at_rest(tube, &modes, chain.transfer, index);
    let sigma = drive_shift(omega0);
    // Without partners, exactly `drive_mode` eigenvalues below the shift: the modes up to the
    // drive are all found and the drive frequency is not repeated.
    let Some(solver) =
        chain.shifted(sigma).filter(|s| !partners.is_empty() || s.eigenvalues_below() == tube.drive_mode)
    else {
        return Ok(None);
    };
    let shift = partner_shift(omega0);
    let moved: Vec<DVector<f64>> = partners.iter().map(|w| chain.mass_times(w)).collect();
    let Some(moved_solver) = Moved::new(|f: &DVector<f64>| solver.solve(f), &moved, shift) else {
        return Ok(None);
    };
    let solve = |f: &DVector<f64>| moved_solver.solve(f);
    let operators = ChainOperators { chain: *chain, mass_flow: tube.fluid.mass_flow, moved: &moved, shift };
    // The other modes found, and the next Ritz frequency beyond them, for a failure's message.
    let others = modes.omegas.iter().enumerate().filter(|&(j, _)| j != index).map(|(_, w)| *w).chain([next.sqrt()]);
    let start = at_rest(omega0, &rest_shape);
    let pair = gyroscopic::drive_eigenpair(&operators, solve, omega0, &start)
        .or_else(|failure| counted_pair(tube, chain, &partners, &start).ok_or(failure))
        .map_err(|e| e.with_nearest(omega0, others.filter(|w| w.is_finite())))?;
    let modes = aligned(modes, index, &rest_shape, &partners, chain);
    Ok(Some(Solution { modes, pair, partners, shapes_converged }))
}

/// The relative shift of the drive frequency from its undamped start above which
/// [`confirm_drive_order`] counts: the flow shifts it at second order (1e-12 on the bundled
/// U-tube at 1 g/s), and a count costs about as much as the rest of a fast analysis.
const DRIVE_ORDER_SHIFT: f64 = 1e-6;

/// Confirm that the drive pair is drive mode `J` of the flowing tube, the `J`-th of its
/// frequencies (the gyroscopic Sturm count finds `J - 1` below it), once the flow has shifted
/// it by more than [`DRIVE_ORDER_SHIFT`]: a flow that couples the modes strongly can take the
/// iteration from the undamped mode to another eigenpair. With a repeated drive frequency, whose
/// iteration runs on the operators with its `p` partners moved away (a straight tube, whose
/// planes the flow does not couple: the repeated frequency stays repeated), the modes below the
/// repeated set and at most its `p` partners below it (`J - 1` without partners).
fn confirm_drive_order(
    tube: &Tube<f64>,
    chain: &ChainSystem<'_, f64>,
    solution: &Solution,
) -> Result<(), AnalysisError> {
    let mode = tube.drive_mode;
    let (start, omega) = (solution.modes.omegas[mode - 1], solution.pair.eigenvalue.im.abs());
    if (omega / start - 1.0).abs() <= DRIVE_ORDER_SHIFT {
        return Ok(());
    }
    let mass_flow = tube.fluid.mass_flow;
    // The repeated set's first member: the modes below it lie below the set at any flow, and
    // of the set itself at most the partners can (a split below REPEATED_FREQUENCY_TOLERANCE
    // that the flow moves).
    let first = solution.modes.omegas.iter().filter(|&&w| w < start * (1.0 - REPEATED_FREQUENCY_TOLERANCE)).count();
    let expected = first..=first + solution.partners.len();
    match chain.gyroscopic_frequencies_below(omega * (1.0 - 1e-9), mass_flow) {
        Some(below) if !expected.contains(&below) => {
            Err(AnalysisError::DriveModeLost { mass_flow, mode, start, omega, below })
        }
        _ => Ok(()),
    }
}

/// The listed mode (0-based, among `others`) with the largest share `c_j = |phi_j^T M b|` of the
/// flow-induced part `b = Im(v)` of the drive mode, provided that no mode left out of the list
/// can exceed it: the squared shares of all modes sum to `b^T M b`, so the modes left out hold
/// at most `b^T M b - sum_listed c_j^2` together, and the largest listed share is the largest of
/// all when its square is at least that. (Listing only the in-plane mode next to the drive of a
/// U made it the "Coriolis mode" with a share of rounding.)
fn coriolis_mode(chain: &ChainSystem<'_, f64>, solution: &Solution, others: &[usize], drive: usize) -> Option<usize> {
    if others.is_empty() {
        return None;
    }
    let b = solution.pair.vector.map(|c| c.im);
    let m_b = chain.mass_times(&b);
    let share = |j: usize| solution.modes.shapes.column(j).dot(&m_b).powi(2);
    let listed: f64 = others.iter().chain([&drive]).map(|&j| share(j)).sum();
    let left_out = b.dot(&m_b) - listed;
    let best = others.iter().copied().max_by(|&a, &c| share(a).total_cmp(&share(c)))?;
    (share(best) >= left_out).then_some(best)
}

/// The drive mode's pair by counting ([`counted::counted_drive_eigenpair`] from `start`), where
/// the drive frequency is not repeated (no `partners`) and counting finds it.
fn counted_pair(
    tube: &Tube<f64>,
    chain: &ChainSystem<'_, f64>,
    partners: &[DVector<f64>],
    start: &Eigenpair<f64>,
) -> Option<Eigenpair<f64>> {
    if !partners.is_empty() {
        return None;
    }
    counted::counted_drive_eigenpair(chain, tube.fluid.mass_flow, tube.drive_mode, start)?.ok()
}

/// The undamped mode `(i omega0, phi)` as the start of the drive iteration.
fn at_rest(omega0: f64, phi: &DVector<f64>) -> Eigenpair<f64> {
    Eigenpair { eigenvalue: Complex::new(0.0, omega0), vector: phi.map(|x| Complex::new(x, 0.0)) }
}

/// The dense path: dense reduced matrices, their full EVD, and the drive eigenpair with a
/// repeated drive frequency resolved along the sensor direction.
fn dense_solution(tube: &Tube<f64>, chain: &ChainSystem<'_, f64>, wanted: usize) -> Result<Solution, ModalError> {
    use faer::linalg::solvers::Solve;
    let matrices = assembly::system_matrices(chain.elements, chain.transfer);
    // One more than needed, so that a repeated drive frequency is seen whole.
    let modes = undamped_modes(&matrices.mass, &matrices.stiffness, wanted + 1)?;
    let index = tube.drive_mode - 1;
    let (rest_shape, partners) = drive_shape_at_rest(tube, &modes, chain.transfer, index);
    let omega0 = modes.omegas[index];
    let dense = DenseSystem::new(matrices, &partners, omega0, tube.fluid.mass_flow);
    let sigma = drive_shift(omega0);
    let n = rest_shape.len();
    let (mass, stiffness) = (&dense.matrices.mass, &dense.stiffness);
    let lu = faer::Mat::<f64>::from_fn(n, n, |i, j| stiffness[(i, j)] - sigma * mass[(i, j)]).partial_piv_lu();
    let solve = |f: &DVector<f64>| {
        let y = lu.solve(faer::Mat::<f64>::from_fn(n, 1, |i, _| f[i]));
        DVector::from_fn(n, |i, _| y[(i, 0)])
    };
    let operators = DenseOperators { mass, damping: &dense.damping, stiffness };
    let others = modes.omegas.iter().enumerate().filter(|&(j, _)| j != index).map(|(_, w)| *w);
    let start = at_rest(omega0, &rest_shape);
    let pair = gyroscopic::drive_eigenpair(&operators, solve, omega0, &start)
        .or_else(|failure| counted_pair(tube, chain, &partners, &start).ok_or(failure))
        .map_err(|e| e.with_nearest(omega0, others))?;
    Ok(Solution {
        modes: aligned(modes, index, &rest_shape, &partners, chain),
        pair,
        partners,
        shapes_converged: Vec::new(),
    })
}

/// What the sensors see of a drive eigenpair (eqs. 17-19).
struct Measurement {
    omega: f64,
    phase_difference: f64,
    sensitivity: f64,
    leading_sensor: usize,
    sensor_amplitudes: [f64; 2],
    drive_shape: Vec<Vector3<Complex<f64>>>,
}

impl Measurement {
    fn of(tube: &Tube<f64>, transfer: &Transfer<f64>, pair: &Eigenpair<f64>) -> Result<Self, AnalysisError> {
        let drive_shape = nodal_mode(transfer, &pair.vector);
        let motion = tube.sensors.nodes.map(|node| along(&drive_shape[node], &tube.sensors.direction));
        let largest = drive_shape.iter().map(|u| u.map(|c| c.re).norm()).fold(0.0, f64::max);
        for (s, m) in motion.iter().enumerate() {
            if m.re.abs() <= 1e-8 * largest {
                return Err(AnalysisError::SensorAtRest { node: tube.sensors.nodes[s], mode: tube.drive_mode });
            }
        }
        let theta = phase_difference(motion[0], motion[1]);
        let omega = pair.eigenvalue.im.abs();
        for (quantity, value) in [("drive frequency omega", omega), ("phase difference", theta)] {
            if !value.is_finite() {
                return Err(AnalysisError::NonFinite { quantity, value });
            }
        }
        Ok(Measurement {
            omega,
            phase_difference: theta,
            sensitivity: sensitivity(theta, tube.fluid.mass_flow).abs(),
            leading_sensor: if theta >= 0.0 { tube.sensors.nodes[0] } else { tube.sensors.nodes[1] },
            sensor_amplitudes: motion.map(amplitude),
            drive_shape,
        })
    }
}

/// An analysis with the pieces it was computed from.
struct Solved {
    analysis: Analysis,
    elements: Vec<Element<f64>>,
    transfer: Transfer<f64>,
    solution: Solution,
}

/// Analyse a tube: drive frequency, measurement sensitivity and the mode list (sections 3.1-3.5).
///
/// ```
/// let file = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/sultan_hemp_utube.toml");
/// let tube = coriolis::load_tube(std::path::Path::new(file)).expect("fixture");
/// let a = coriolis::analyze(&tube, &coriolis::Options::default()).expect("analysis");
/// // The paper's values for this tube: omega = 520 rad/s, z = 9.48e-4 rad s/kg.
/// assert!((a.omega - 520.0).abs() < 1.0);
/// assert!((a.sensitivity - 9.48e-4).abs() < 1e-5);
/// ```
pub fn analyze(tube: &Tube<f64>, options: &Options) -> Result<Analysis, AnalysisError> {
    analyze_mesh(tube, tube.path.mesh(), options)
}

/// Analyse a given mesh of the tube (for example one with moved nodes).
pub fn analyze_mesh(tube: &Tube<f64>, mesh: Mesh<f64>, options: &Options) -> Result<Analysis, AnalysisError> {
    solve(tube, mesh, options, Solver::Chain, Accuracy::Frequencies).map(|solved| solved.analysis)
}

/// [`analyze_mesh`] with the listed modes converged to their shapes ([`Accuracy::Shapes`], as
/// [`analyze_with_state`] takes them), for finite differences: [`analyze_mesh`] stops Lanczos at
/// a residual relative to the lowest mode, which leaves a high mode's frequency off by about the
/// square of its shape's error, an error that moves smoothly with the design (the sixth mode of
/// an optimized U, 45195 rad/s, 1.1e-9 rad/s apart between its two mirror images), so that
/// differences over a small step read it as a rate (1.2e-5 rad/s per m where the rate is 0).
pub fn analyze_mesh_converged(tube: &Tube<f64>, mesh: Mesh<f64>, options: &Options) -> Result<Analysis, AnalysisError> {
    solve(tube, mesh, options, Solver::Chain, Accuracy::Shapes).map(|solved| solved.analysis)
}

/// Analyse a given mesh of the tube and keep the solved drive problem for the sensitivity
/// analysis, on the chain solver where it confirms its modes (else the dense fallback). A
/// repeated drive frequency has no derivatives, so it is an error here, for every command.
pub fn analyze_with_state(
    tube: &Tube<f64>,
    mesh: Mesh<f64>,
    options: &Options,
) -> Result<(Analysis, DriveState), AnalysisError> {
    let Solved { analysis, elements, transfer, solution } =
        solve(tube, mesh, options, Solver::Chain, Accuracy::Shapes)?;
    if analysis.drive_repeated {
        return Err(AnalysisError::RepeatedDriveFrequency);
    }
    // The listed shapes, for the rates of their frequencies: as Lanczos left those it took to
    // its shape tolerance, the others sharpened.
    let chain = ChainSystem { elements: &elements, transfer: &transfer };
    let undamped = lanczos::sharpened(&chain, &solution.modes, &solution.shapes_converged);
    Ok((analysis, DriveState { elements, transfer, pair: solution.pair, undamped }))
}

/// Analyse a given mesh on the dense solver throughout (dense reduced matrices and their EVD):
/// the oracle the chain solver is tested against, limited to [`DENSE_ELEMENT_LIMIT`] elements.
pub fn analyze_dense(tube: &Tube<f64>, mesh: Mesh<f64>, options: &Options) -> Result<Analysis, AnalysisError> {
    solve(tube, mesh, options, Solver::Dense, Accuracy::Frequencies).map(|solved| solved.analysis)
}

/// Which eigen solver produced an analysis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Solver {
    /// Lanczos and the O(n) shifted solve on the chain operators, no dense matrix formed
    /// ([`crate::modal::lanczos`], [`crate::assembly::chain`]).
    Chain,
    /// The dense reduced matrices and their full EVD ([`crate::modal::undamped`]): taken by
    /// [`analyze_with_state`], and by [`analyze`] when a Sturm count does not confirm the chain
    /// solver's modes (a repeated frequency, as on a straight tube).
    Dense,
}

/// The analysis error of a failed eigen solution on `mesh`: a singular stiffness where an
/// element's chord stands across a node's tangent by more than [`SKEWED_CHORD_DEGREES`] is
/// blamed on that element ([`AnalysisError::SkewedChord`]).
fn blamed(e: ModalError, mesh: &Mesh<f64>) -> AnalysisError {
    if e != ModalError::StiffnessNotPositiveDefinite {
        return e.into();
    }
    let cosines = (0..mesh.element_count()).flat_map(|e| {
        let chord = (mesh.nodes[e + 1].position - mesh.nodes[e].position).normalize();
        [e, e + 1].map(|j| (e, j, chord.dot(&crate::geometry::euler::tangent(&mesh.nodes[j].euler))))
    });
    let skewed =
        cosines.min_by(|a, b| a.2.total_cmp(&b.2)).map(|(e, j, c)| (e, j, c.clamp(-1.0, 1.0).acos().to_degrees()));
    match skewed {
        Some((element, node, degrees)) if degrees > SKEWED_CHORD_DEGREES => {
            AnalysisError::SkewedChord { element, node, degrees }
        }
        _ => e.into(),
    }
}

/// The angle between an element's chord and a node's tangent beyond which a singular reduced
/// stiffness is blamed on that element ([`AnalysisError::SkewedChord`]).
const SKEWED_CHORD_DEGREES: f64 = 60.0;

/// The pipeline: elements, transfer functions, eigen solution, then the measurement of
/// eqs. (17)-(19) and the mode list.
fn solve(
    tube: &Tube<f64>,
    mesh: Mesh<f64>,
    options: &Options,
    path: Solver,
    accuracy: Accuracy,
) -> Result<Solved, AnalysisError> {
    tube.validate()?;
    tube.validate_mesh(&mesh)?;
    let elements = elements(&mesh, &tube.material, &tube.fluid);
    let transfer = assembly::transfer(&mesh.nodes, &elements, tube.axial)?;
    let available = transfer.dofs();
    if tube.drive_mode == 0 || tube.drive_mode > available {
        return Err(AnalysisError::NoSuchMode { requested: tube.drive_mode, available });
    }
    let chain = ChainSystem { elements: &elements, transfer: &transfer };
    let wanted = options.mode_count.max(tube.drive_mode);
    if wanted > MAX_MODES {
        return Err(AnalysisError::TooManyModes { requested: wanted, limit: MAX_MODES });
    }
    // The mode separation compares the drive frequency with its neighbours in the sorted list:
    // a list of other modes at all reaches one mode past the drive mode.
    let wanted = if wanted > 1 { wanted.max(tube.drive_mode + 1).min(MAX_MODES).min(available) } else { wanted };
    let fast = match path {
        Solver::Chain => match chain_solution(tube, &chain, wanted, 1, accuracy).map_err(|e| blamed(e, &mesh))? {
            Some(solution) => Some(solution),
            None => chain_solution(tube, &chain, wanted, 2, accuracy).map_err(|e| blamed(e, &mesh))?,
        },
        Solver::Dense => None,
    };
    let (solver, mut solution) = match fast {
        Some(solution) => (Solver::Chain, solution),
        None if elements.len() > DENSE_ELEMENT_LIMIT => {
            let why = match path {
                Solver::Dense => "the dense solver",
                Solver::Chain => "a repeated or close frequency the chain solver could not confirm",
            };
            return Err(AnalysisError::TooLargeForDense { elements: elements.len(), limit: DENSE_ELEMENT_LIMIT, why });
        }
        None => (Solver::Dense, dense_solution(tube, &chain, wanted).map_err(|e| blamed(e, &mesh))?),
    };
    if let Err(lost) = confirm_drive_order(tube, &chain, &solution) {
        // The iteration from rest ended on another eigenpair: count to the drive mode instead.
        let mode = tube.drive_mode;
        let start = at_rest(solution.modes.omegas[mode - 1], &solution.modes.shapes.column(mode - 1).into_owned());
        solution.pair = counted_pair(tube, &chain, &solution.partners, &start).ok_or(lost)?;
        confirm_drive_order(tube, &chain, &solution)?;
    }
    let modes = &solution.modes;
    let planarity = mesh.planarity();
    let (planar, reference_axis) = match planarity {
        Planarity::Planar(normal) => (true, normal),
        _ => (false, tube.sensors.direction),
    };
    let line = matches!(planarity, Planarity::Straight)
        .then(|| (mesh.nodes[mesh.nodes.len() - 1].position - mesh.nodes[0].position).normalize());
    // Half of each element's mass (tube and fluid) at each of its nodes.
    let mut lumped = vec![0.0; mesh.nodes.len()];
    for (k, (section, element)) in mesh.sections.iter().zip(&elements).enumerate() {
        let p = section.properties();
        let half = 0.5 * (tube.material.density * p.area + tube.fluid.density * p.fluid_area) * element.initial_length;
        lumped[k] += half;
        lumped[k + 1] += half;
    }
    // The drive mode's nodal motion at rest serves its summary and the v^2 estimate.
    let drive = tube.drive_mode - 1;
    let rest_motion = transfer.nodal_motion(&modes.shapes.column(drive).into_owned());
    let listed = wanted.min(modes.omegas.len());
    let summaries = (0..listed)
        .map(|j| {
            let displacements = if j == drive {
                positions(&rest_motion)
            } else {
                nodal_displacements(&transfer, &modes.shapes.column(j).into_owned())
            };
            classify(modes.omegas[j], displacements, &lumped, &reference_axis, planar, line.as_ref())
        })
        .collect();

    let measured = Measurement::of(tube, &transfer, &solution.pair)?;
    let others: Vec<usize> = (0..listed).filter(|&j| j != drive).collect();
    let coriolis_mode = coriolis_mode(&chain, &solution, &others, drive);
    let fluid = &tube.fluid;
    let compression: Vec<f64> = mesh
        .sections
        .iter()
        .map(|s| fluid.profile_factor * fluid.mass_flow.powi(2) / (fluid.density * s.properties().fluid_area))
        .collect();
    let centrifugal_shift = centrifugal_shift(&mesh, &rest_motion, &compression, modes.omegas[drive]);
    let analysis = Analysis {
        omega: measured.omega,
        phase_difference: measured.phase_difference,
        sensitivity: measured.sensitivity,
        leading_sensor: measured.leading_sensor,
        sensor_amplitudes: measured.sensor_amplitudes,
        drive_mode: tube.drive_mode,
        drive_repeated: !solution.partners.is_empty(),
        solver,
        modes: summaries,
        coriolis_mode,
        drive_shape: measured.drive_shape,
        element_lengths: elements.iter().map(|e| e.initial_length).collect(),
        dofs: transfer.dofs(),
        mesh,
        reference_axis,
        planar,
        centrifugal_shift,
    };
    Ok(Solved { analysis, elements, transfer, solution })
}
