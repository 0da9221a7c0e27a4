//! A start's tube at a design of its variables, and the invalid tubes its variables' box holds.

use crate::design::problem::Start;
use crate::tube::Tube;

impl Start {
    /// The tube at design `x` (SI values of the variables).
    pub fn tube_at(&self, x: &[f64]) -> Tube<f64> {
        self.variables.iter().zip(x).fold(self.tube.clone(), |tube, (v, &value)| {
            let delta = value - v.parameter.nominal(&tube);
            v.parameter.shaped_tube(&tube, delta)
        })
    }

    /// The variables' values on the starting tube (SI).
    pub fn x0(&self) -> Vec<f64> {
        self.variables.iter().map(|v| v.parameter.nominal(&self.tube)).collect()
    }

    /// Why the variables' box holds tubes the model refuses, if it does where the bounds of
    /// several variables meet (each variable alone keeps the tube valid, the problem checks): the
    /// wall at every inner diameter's upper bound and every outer diameter's lower bound. Trial
    /// designs there are refused and counted infeasible.
    pub fn box_warning(&self) -> Option<String> {
        use crate::sensitivity::{Diameter, Parameter};
        if !self.variables.iter().any(|v| matches!(v.parameter, Parameter::Section { .. })) {
            return None;
        }
        let corner: Vec<f64> = self
            .variables
            .iter()
            .map(|v| match v.parameter {
                Parameter::Section { diameter: Diameter::Inner, .. } => v.upper,
                Parameter::Section { diameter: Diameter::Outer, .. } => v.lower,
                _ => v.parameter.nominal(&self.tube),
            })
            .collect();
        let invalid = self.tube_at(&corner).validate().err()?;
        Some(format!(
            "the variables' box holds invalid tubes: with every inner diameter at its upper bound and every outer \
             diameter at its lower bound, {invalid}; trial designs there are refused (counted infeasible)"
        ))
    }

    /// Why a node offset variable's bounds hold tubes the model refuses, if they do: along its
    /// axis, between its bounds (the other variables at their start), the node meets a
    /// neighbour, an element shorter than the smallest length (1e-6 m) that the analysis
    /// refuses. Each bound alone may be valid (the valid offsets of a node are not an interval):
    /// the chord of each of its elements moves linearly with the offset, so its least length
    /// between the bounds is that of the segment between the two bounds' chords.
    pub fn collapse_warning(&self) -> Option<String> {
        use crate::sensitivity::Parameter;
        let collapsed: Vec<String> = self
            .variables
            .iter()
            .filter_map(|v| {
                let Parameter::NodePosition { node, .. } = v.parameter else { return None };
                // The others at their start: the starting tube with this one changed.
                let nominal = v.parameter.nominal(&self.tube);
                let mesh_at = |value: f64| v.parameter.shaped_tube(&self.tube, value - nominal).path.mesh();
                let (low, high) = (mesh_at(v.lower), mesh_at(v.upper));
                let chord = |m: &crate::geometry::Mesh<f64>, e: usize| m.nodes[e + 1].position - m.nodes[e].position;
                // Each of the node's two elements that collapses, where.
                let met: Vec<String> = [node - 1, node]
                    .into_iter()
                    .filter_map(|e| {
                        let (p, d) = (chord(&low, e), chord(&high, e) - chord(&low, e));
                        let s =
                            if d.norm_squared() > 0.0 { (-p.dot(&d) / d.norm_squared()).clamp(0.0, 1.0) } else { 0.0 };
                        let least = (p + d * s).norm();
                        (least < crate::tube::LIMITS.length.min).then(|| {
                            let at = v.as_written(v.lower + s * (v.upper - v.lower));
                            format!("{} {at:.4e} m (element {e})", v.bounds_kind())
                        })
                    })
                    .collect();
                (!met.is_empty()).then(|| format!("`{}` {}", v.parameter.name(), met.join(" and ")))
            })
            .collect();
        let more = match collapsed.len() {
            n if n > 3 => format!(" and {} more", n - 3),
            _ => String::new(),
        };
        (!collapsed.is_empty()).then(|| {
            format!(
                "{} node offset variable(s) can bring an element's two nodes together between their bounds: {}{more}; \
                 trial designs there are refused (counted infeasible): keep each node's bounds short of its neighbours",
                collapsed.len(),
                collapsed[..collapsed.len().min(3)].join(", ")
            )
        })
    }
}
