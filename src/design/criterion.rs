//! Named scalar criteria (section 2 of the paper), the quantities an optimization objective or
//! constraint and a gradient-check row refer to, computed from [`Measures`] over any scalar.
//!
//! A criterion is the smallest or largest of a set of smooth members (the bend radius of every
//! curved element, every centreline sample's coordinate, the distance of every other mode), or
//! a single smooth quantity. Its rate is the rate of its active member.

use super::measures::{Measures, Selection};
use crate::geometry::path::tangent_angle;
use crate::scalar::Real;

/// How a criterion is formed from its members.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Aggregate {
    /// One member.
    Single,
    /// The smallest member.
    Min,
    /// The largest member.
    Max,
}

/// A scalar design criterion.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Criterion {
    /// `omega`: drive frequency, rad/s (eq. 15).
    Omega,
    /// `z`: measurement sensitivity, rad s/kg (eq. 19).
    Sensitivity,
    /// `time_lag`: `z / omega`, s^2/kg.
    TimeLag,
    /// `sensor_amplitude`: the weaker sensor's drive-mode amplitude along the sensor direction
    /// at unit modal mass (`v^T M v = 1`, eq. 16), m/sqrt(kg). Near 0 a sensor sits near a node
    /// of the drive mode: its phase per unit flow, and with it `z`, grows without bound while
    /// its signal vanishes, so a design that maximizes `z` should bound this from below.
    SensorAmplitude,
    /// `sensor_balance`: the weaker sensor's drive-mode amplitude over the stronger's (1 on a
    /// symmetric tube).
    SensorBalance,
    /// `length`: centreline length, the sum of the element lengths `l^0`, m.
    Length,
    /// `pressure_drop`: inlet-to-outlet pressure drop at the stated mass flow, Pa.
    PressureDrop,
    /// `mode.J.omega`: undamped circular frequency of listed mode J (1-based), rad/s.
    ModeOmega(usize),
    /// `frequency_ratio`: the Coriolis mode's frequency over the drive frequency.
    FrequencyRatio,
    /// `mode_separation`: `min |omega_j / omega_d - 1|` over the other listed modes, `omega_d`
    /// the drive mode's own undamped frequency (the others' are undamped too: at a large flow the
    /// drive frequency `omega` moves away from them while the modes keep their distance).
    ModeSeparation,
    /// `envelope.min.X`: least centreline coordinate along axis X, m.
    EnvelopeMin(usize),
    /// `envelope.max.X`: largest centreline coordinate along axis X, m.
    EnvelopeMax(usize),
    /// `extent.X`: extent of the centreline's bounding box along axis X, m.
    Extent(usize),
    /// `bend_radius`: smallest element bend radius `l^0 / angle(e_1^p, e_1^q)`, m.
    BendRadius,
    /// `bend_radius_per_diameter`: smallest element bend radius over its outer diameter.
    BendRadiusPerDiameter,
    /// `clearance`: smallest distance between parts of the centreline that come back towards
    /// each other (see [`super::clearance::clearance_pair`]), m.
    Clearance,
    /// `clearance_per_diameter`: that distance over the mean outer diameter of the two parts.
    ClearancePerDiameter,
    /// `wall_stress`: the largest hoop stress at the bore under the design pressure over the
    /// tube's sections (Lame: `p (r_o^2 + r_i^2) / (r_o^2 - r_i^2)`), Pa; none without a
    /// design pressure.
    WallStress,
    /// `element_turn`: the largest angle between the two node triads of an element, rad. Eq. (1)
    /// holds while it is small: its torsion and bending terms depend on the cosines of that turn.
    ElementTurn,
    /// `element_skew`: the largest world-axis component of an element's chord skew against its
    /// node tangents, `a_p + a_q` with `a` the rotations from the tangents onto the chord (rad):
    /// 0 on arcs and straights, `2 d / l` on the S-curve of a node moved by `d` across the tube
    /// without turning (the kink that `bend_radius` does not see). Its members are the
    /// components with either sign, smooth through 0, so that a bound on it has rates at a
    /// smooth start.
    ElementSkew,
    /// `element_roll`: the largest roll of an element's end triads against each other about its
    /// axis, `asin` of eq. (1)'s stress-free torsion over `l^0` (rad): 0 on a path's own mesh;
    /// node rotations about axes that are not parallel leave it, and eq. (1) reads it into the
    /// bending of the element's ends. Its members are each element's roll with either sign,
    /// smooth through 0.
    ElementRoll,
    /// `outlet.X`: the outlet clamp's position along axis X, m.
    Outlet(usize),
    /// `outlet_direction.X`: component X of the outlet clamp's tangent.
    OutletDirection(usize),
}

const AXES: [&str; 3] = ["x", "y", "z"];

fn axis_of(name: &str) -> Option<usize> {
    AXES.iter().position(|a| *a == name)
}

impl Criterion {
    /// Every criterion of a tube with `modes` listed modes, in report order.
    pub fn all(modes: usize) -> Vec<Criterion> {
        use Criterion::*;
        let mut list =
            vec![Omega, Sensitivity, TimeLag, SensorAmplitude, SensorBalance, Length, PressureDrop, WallStress];
        list.extend((0..modes).map(ModeOmega));
        list.extend([FrequencyRatio, ModeSeparation]);
        for make in [EnvelopeMin, EnvelopeMax, Extent] {
            list.extend((0..3).map(make));
        }
        list.extend([
            BendRadius,
            BendRadiusPerDiameter,
            Clearance,
            ClearancePerDiameter,
            ElementTurn,
            ElementSkew,
            ElementRoll,
        ]);
        list.extend((0..3).map(Outlet));
        list.extend((0..3).map(OutletDirection));
        list
    }

    /// The criterion's name, as in problem files and reports.
    pub fn name(&self) -> String {
        use Criterion::*;
        match *self {
            Omega => "omega".into(),
            Sensitivity => "z".into(),
            TimeLag => "time_lag".into(),
            SensorAmplitude => "sensor_amplitude".into(),
            SensorBalance => "sensor_balance".into(),
            Length => "length".into(),
            PressureDrop => "pressure_drop".into(),
            WallStress => "wall_stress".into(),
            ModeOmega(j) => format!("mode.{}.omega", j + 1),
            FrequencyRatio => "frequency_ratio".into(),
            ModeSeparation => "mode_separation".into(),
            EnvelopeMin(a) => format!("envelope.min.{}", AXES[a]),
            EnvelopeMax(a) => format!("envelope.max.{}", AXES[a]),
            Extent(a) => format!("extent.{}", AXES[a]),
            BendRadius => "bend_radius".into(),
            BendRadiusPerDiameter => "bend_radius_per_diameter".into(),
            Clearance => "clearance".into(),
            ClearancePerDiameter => "clearance_per_diameter".into(),
            ElementTurn => "element_turn".into(),
            ElementSkew => "element_skew".into(),
            ElementRoll => "element_roll".into(),
            Outlet(a) => format!("outlet.{}", AXES[a]),
            OutletDirection(a) => format!("outlet_direction.{}", AXES[a]),
        }
    }

    /// Parse a name of [`Criterion::name`]; `modes` is the number of listed modes.
    pub fn parse(name: &str, modes: usize) -> Result<Criterion, String> {
        use Criterion::*;
        let parts: Vec<&str> = name.split('.').collect();
        let axis = |part: &str| axis_of(part).ok_or_else(|| format!("`{name}`: the axis must be x, y or z"));
        let found = match parts.as_slice() {
            ["omega"] => Omega,
            ["z"] => Sensitivity,
            ["time_lag"] => TimeLag,
            ["sensor_amplitude"] => SensorAmplitude,
            ["sensor_balance"] => SensorBalance,
            ["length"] => Length,
            ["pressure_drop"] => PressureDrop,
            ["wall_stress"] => WallStress,
            ["mode", j, "omega"] => match j.parse::<usize>() {
                Ok(j) if (1..=modes).contains(&j) => ModeOmega(j - 1),
                _ => return Err(format!("`{name}`: the mode number must be 1..={modes} (the listed modes)")),
            },
            ["frequency_ratio"] => FrequencyRatio,
            ["mode_separation"] => ModeSeparation,
            ["envelope", "min", a] => EnvelopeMin(axis(a)?),
            ["envelope", "max", a] => EnvelopeMax(axis(a)?),
            ["extent", a] => Extent(axis(a)?),
            ["bend_radius"] => BendRadius,
            ["bend_radius_per_diameter"] => BendRadiusPerDiameter,
            ["clearance"] => Clearance,
            ["clearance_per_diameter"] => ClearancePerDiameter,
            ["element_turn"] => ElementTurn,
            ["element_skew"] => ElementSkew,
            ["element_roll"] => ElementRoll,
            ["outlet", a] => Outlet(axis(a)?),
            ["outlet_direction", a] => OutletDirection(axis(a)?),
            _ => {
                let known: Vec<String> = Criterion::all(1)
                    .iter()
                    .map(|c| match c {
                        ModeOmega(_) => "mode.J.omega (J = 1, 2, ... up to the listed modes)".to_string(),
                        c => c.name(),
                    })
                    .collect();
                return Err(format!("unknown criterion `{name}`; known: {}", known.join(", ")));
            }
        };
        Ok(found)
    }

    /// SI unit of the criterion (`1` for a ratio).
    pub fn unit(&self) -> &'static str {
        use Criterion::*;
        match self {
            Omega | ModeOmega(_) => "rad/s",
            SensorAmplitude => "m/sqrt(kg)",
            ElementTurn | ElementSkew | ElementRoll => "rad",
            Sensitivity => "rad s/kg",
            TimeLag => "s^2/kg",
            PressureDrop | WallStress => "Pa",
            Length | EnvelopeMin(_) | EnvelopeMax(_) | Extent(_) | BendRadius | Clearance | Outlet(_) => "m",
            SensorBalance
            | FrequencyRatio
            | ModeSeparation
            | BendRadiusPerDiameter
            | ClearancePerDiameter
            | OutletDirection(_) => "1",
        }
    }

    /// Why a tube can lack the criterion (its value is then not finite), for messages.
    pub fn why_absent(&self) -> &'static str {
        use Criterion::*;
        match self {
            BendRadius | BendRadiusPerDiameter => "no element is curved",
            Clearance | ClearancePerDiameter => "no part of the tube comes back towards another",
            WallStress => {
                "the design pressure is 0 Pa (`design_pressure` of a problem file, `fluid.design_pressure` of a tube file)"
            }
            ModeOmega(_) | ModeSeparation => "the mode list has no such mode",
            FrequencyRatio => "no listed mode is certainly the one the Coriolis forces excite (list more modes)",
            _ => "it is not defined on this tube",
        }
    }

    /// Whether the criterion is never negative on any tube (a frequency, a length, a ratio of
    /// them, a turn, z (the phase lead of the leading sensor), the largest of signed members
    /// taken with both signs).
    pub fn nonnegative(&self) -> bool {
        use Criterion::*;
        matches!(
            self,
            Omega
                | Sensitivity
                | TimeLag
                | ElementSkew
                | ElementRoll
                | ModeOmega(_)
                | SensorAmplitude
                | SensorBalance
                | Length
                | PressureDrop
                | WallStress
                | FrequencyRatio
                | ModeSeparation
                | Extent(_)
                | BendRadius
                | BendRadiusPerDiameter
                | Clearance
                | ClearancePerDiameter
                | ElementTurn
        )
    }

    /// Whether the criterion reads the sensors' amplitude ratio.
    pub fn reads_sensors(&self) -> bool {
        matches!(self, Criterion::SensorAmplitude | Criterion::SensorBalance)
    }

    /// Whether the criterion reads the listed undamped frequencies.
    pub fn reads_modes(&self) -> bool {
        matches!(self, Criterion::ModeOmega(_) | Criterion::FrequencyRatio | Criterion::ModeSeparation)
    }

    /// How the members form the criterion.
    pub fn aggregate(&self) -> Aggregate {
        use Criterion::*;
        match self {
            SensorAmplitude | SensorBalance | ModeSeparation | EnvelopeMin(_) | BendRadius | BendRadiusPerDiameter => {
                Aggregate::Min
            }
            EnvelopeMax(_) | ElementTurn | ElementSkew | ElementRoll | WallStress => Aggregate::Max,
            _ => Aggregate::Single,
        }
    }

    /// The number of members of the criterion on `m`.
    pub fn member_count<T: Real>(&self, m: &Measures<T>, s: &Selection) -> usize {
        use Criterion::*;
        match self {
            SensorAmplitude | SensorBalance => 2,
            ModeSeparation => (0..m.modes.len()).filter(|&j| j != s.drive).count(),
            EnvelopeMin(_) | EnvelopeMax(_) => m.samples.len(),
            BendRadius | BendRadiusPerDiameter => m.lengths.len(),
            ElementTurn => m.turns.len(),
            ElementSkew => 6 * m.turns.len(),
            ElementRoll => 2 * m.rolls.len(),
            // Without a design pressure the tube has no wall stress to speak of: one member, none.
            WallStress if m.hoop_stresses.iter().all(|s| s.re() == 0.0) => 1,
            WallStress => m.hoop_stresses.len(),
            _ => 1,
        }
    }

    /// Member `k` of the criterion (`k < member_count`); a member that does not exist on this
    /// design (the bend radius of a straight element, the clearance of a tube that never comes
    /// back towards itself, the ratio without a second mode) is `+infinity`. Each member reads
    /// only the few measures it is made of, so that its rate costs O(1).
    pub fn member<T: Real>(&self, m: &Measures<T>, s: &Selection, k: usize) -> T {
        use Criterion::*;
        let infinite = || T::c(f64::INFINITY);
        match *self {
            Omega => m.omega,
            Sensitivity => m.z,
            TimeLag => m.z / m.omega,
            SensorAmplitude => m.sensor_amplitudes[k],
            // Each sensor's amplitude over the other's: the smaller is the balance.
            SensorBalance => m.sensor_amplitudes[k] / m.sensor_amplitudes[1 - k],
            Length => m.length,
            PressureDrop => m.pressure_drop,
            ModeOmega(j) => m.modes.get(j).copied().unwrap_or_else(infinite),
            FrequencyRatio => s.coriolis.map_or_else(infinite, |j| m.modes[j] / m.omega),
            ModeSeparation => {
                let j = if k < s.drive { k } else { k + 1 };
                (m.modes[j] / m.modes[s.drive] - T::one()).abs()
            }
            EnvelopeMin(a) | EnvelopeMax(a) => m.origin[a] + m.samples[k][a],
            Extent(a) => {
                let (least, largest) = s.extremes[a];
                m.samples[largest][a] - m.samples[least][a]
            }
            BendRadius | BendRadiusPerDiameter => {
                let angle = tangent_angle(&m.tangents[k], &m.tangents[k + 1]);
                if angle.re() <= 1e-12 {
                    return infinite();
                }
                let radius = m.lengths[k] / angle;
                if *self == BendRadius {
                    radius
                } else {
                    radius / m.diameters[k]
                }
            }
            Clearance | ClearancePerDiameter => s.clearance.map_or_else(infinite, |(i, j)| {
                let gap = (m.samples[i] - m.samples[j]).norm();
                if *self == Clearance {
                    gap
                } else {
                    gap * T::c(2.0) / (m.diameters[element_of(i)] + m.diameters[element_of(j)])
                }
            }),
            ElementTurn => m.turns[k],
            ElementSkew => {
                // Member 6 e + 2 axis + side: component `axis` of element e's skew, signed.
                let (e, axis, side) = (k / 6, (k % 6) / 2, k % 2);
                let [start, end] = m.chord_turns(e);
                let skew = start + end;
                if side == 0 {
                    skew[axis]
                } else {
                    -skew[axis]
                }
            }
            // Member 2 e + side: element e's roll, signed.
            ElementRoll if k.is_multiple_of(2) => m.rolls[k / 2],
            ElementRoll => -m.rolls[k / 2],
            WallStress if m.hoop_stresses[k].re() == 0.0 => infinite(),
            WallStress => m.hoop_stresses[k],
            Outlet(a) => m.origin[a] + m.samples[m.samples.len() - 1][a],
            OutletDirection(a) => m.tangents[m.tangents.len() - 1][a],
        }
    }

    /// The elements whose geometric measures member `k` reads on a mesh of `elements` elements
    /// (their lengths, turns, diameters and hoop stresses, their nodes' tangents, their
    /// centreline samples), so that a shape change elsewhere leaves the member as it is: none
    /// for the modal criteria; `None` for the length and the pressure drop, sums over them all.
    pub fn member_elements(&self, s: &Selection, k: usize, elements: usize) -> Option<Vec<usize>> {
        use Criterion::*;
        let last = elements - 1;
        let samples =
            |pair: Option<(usize, usize)>| pair.map_or_else(Vec::new, |(i, j)| vec![element_of(i), element_of(j)]);
        Some(match *self {
            Length | PressureDrop => return None,
            Omega | Sensitivity | TimeLag | SensorAmplitude | SensorBalance | ModeOmega(_) | FrequencyRatio
            | ModeSeparation => Vec::new(),
            EnvelopeMin(_) | EnvelopeMax(_) => vec![element_of(k)],
            Extent(a) => samples(Some(s.extremes[a])),
            Clearance | ClearancePerDiameter => samples(s.clearance),
            BendRadius | BendRadiusPerDiameter | ElementTurn | WallStress => vec![k],
            ElementSkew => vec![k / 6],
            ElementRoll => vec![k / 2],
            Outlet(_) | OutletDirection(_) => vec![last],
        })
    }

    /// The members of the criterion ([`Criterion::member`]).
    pub fn members<T: Real>(&self, m: &Measures<T>, s: &Selection) -> Vec<T> {
        (0..self.member_count(m, s)).map(|k| self.member(m, s, k)).collect()
    }

    /// What member `k` is, for reports: `sample 12`, `element 3`, `mode 2` (1-based modes).
    pub fn member_name(&self, k: usize, s: &Selection) -> String {
        use Criterion::*;
        match self {
            EnvelopeMin(_) | EnvelopeMax(_) => format!("sample {k}"),
            BendRadius | BendRadiusPerDiameter | ElementTurn | WallStress => format!("element {k}"),
            ElementSkew => format!("element {} {}{}", k / 6, ["+", "-"][k % 2], ["x", "y", "z"][(k % 6) / 2]),
            ElementRoll => format!("element {} {}", k / 2, ["+", "-"][k % 2]),
            ModeSeparation => format!("mode {}", if k < s.drive { k + 1 } else { k + 2 }),
            SensorAmplitude => format!("sensor {}", k + 1),
            SensorBalance => format!("sensor {} over sensor {}", k + 1, 2 - k),
            _ => String::new(),
        }
    }

    /// The index of the active member among `members` (values): the smallest or the largest
    /// (the first of ties), or the only one.
    pub fn active(&self, members: &[f64]) -> usize {
        let pick = |better: fn(f64, f64) -> bool| {
            (0..members.len()).fold(0, |best, i| if better(members[i], members[best]) { i } else { best })
        };
        match self.aggregate() {
            Aggregate::Single => 0,
            Aggregate::Min => pick(|a, b| a < b),
            Aggregate::Max => pick(|a, b| a > b),
        }
    }

    /// The active member at the design of `values` if it exists there (is finite): the one
    /// whose rate is the criterion's rate.
    pub fn active_member(&self, values: &Measures<f64>, s: &Selection) -> Option<usize> {
        let members = self.members(values, s);
        let active = self.active(&members);
        members.get(active).filter(|v| v.is_finite()).map(|_| active)
    }

    /// The members (of the values `members`, [`Criterion::members`]) that tie the active one (within
    /// [`TIE_TOLERANCE`] of its value, relative to the value, or for the envelope, whose
    /// members are coordinates, to their spread): there the criterion has a kink, and its rate,
    /// the active member's, is one side's (a symmetric U's `sensor_balance`, a bend of equal
    /// elements' `bend_radius`, a straight leg's `envelope.min.x`). None for a single member.
    pub fn tied_members(&self, members: &[f64]) -> Vec<usize> {
        if self.aggregate() == Aggregate::Single {
            return Vec::new();
        }
        let active = self.active(members);
        let Some(&best) = members.get(active).filter(|v| v.is_finite()) else { return Vec::new() };
        let finite = || members.iter().copied().filter(|v| v.is_finite());
        let scale = match self {
            Criterion::EnvelopeMin(_) | Criterion::EnvelopeMax(_) => {
                finite().fold(f64::NEG_INFINITY, f64::max) - finite().fold(f64::INFINITY, f64::min)
            }
            _ => best.abs(),
        };
        (0..members.len()).filter(|&k| k != active && (members[k] - best).abs() <= TIE_TOLERANCE * scale).collect()
    }

    /// The criterion's value: its active member (`+infinity` if it has none).
    pub fn value(&self, m: &Measures<f64>, s: &Selection) -> f64 {
        let members = self.members(m, s);
        members.get(self.active(&members)).copied().unwrap_or(f64::INFINITY)
    }
}

/// Relative distance below which two members of a least or largest criterion tie
/// ([`Criterion::tied_members`]): far below any design change, far above rounding.
pub const TIE_TOLERANCE: f64 = 1e-9;

/// The element a centreline sample lies on (the inlet sample on the first).
fn element_of(sample: usize) -> usize {
    sample.saturating_sub(1) / super::measures::SAMPLES_PER_ELEMENT
}
