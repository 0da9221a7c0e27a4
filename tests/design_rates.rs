//! Hand-derived rates of the smooth design criteria against central differences of the
//! criteria themselves, on the U-tube (laminar and turbulent pressure drop) and a spatial tube.

mod common;
use coriolis::analysis::{analyze_mesh, Options};
use coriolis::design::criteria::{centreline, criteria};
use coriolis::design::rates::criteria_rate;
use coriolis::sensitivity::finite_difference::step;
use coriolis::sensitivity::Parameter;
use coriolis::Tube;
use nalgebra::Vector3;

/// The quantities whose rates are checked, flattened: length, pressure drop, mode frequencies,
/// outlet position, centreline samples.
fn quantities(tube: &Tube<f64>, parameter: &Parameter, delta: f64) -> Vec<f64> {
    let shaped = parameter.shaped_tube(tube, delta);
    let (a, state) = analyze_mesh(&shaped, parameter.shaped_mesh(tube, delta), &Options::default()).expect("analysis");
    let c = criteria(&shaped, &a, &state);
    let mut q = vec![c.centreline_length, c.pressure_drop.pascal];
    q.extend(a.modes.iter().map(|m| m.omega));
    q.extend(a.mesh.nodes[a.mesh.nodes.len() - 1].position.iter());
    q.extend(centreline(&a.mesh, &a.element_lengths).iter().flat_map(|(_, x)| x.iter().copied().collect::<Vec<_>>()));
    q
}

fn check(tube: &Tube<f64>, names: &[&str]) {
    let (a, state) = analyze_mesh(tube, tube.path.mesh(), &Options::default()).expect("analysis");
    let flat = |v: &[Vector3<f64>]| v.iter().flat_map(|x| x.iter().copied().collect::<Vec<_>>()).collect::<Vec<_>>();
    for name in names {
        let parameter = Parameter::parse(name, tube).expect("name");
        let r = criteria_rate(tube, &a, &state, &parameter, tube.fluid.mass_flow);
        let mut hand = vec![r.centreline_length, r.pressure_drop];
        hand.extend(&r.mode_frequencies);
        hand.extend(r.outlet.iter());
        hand.extend(flat(&r.samples));
        let h = step(&parameter, tube);
        let (plus, minus, nominal) =
            (quantities(tube, &parameter, h), quantities(tube, &parameter, -h), quantities(tube, &parameter, 0.0));
        assert_eq!(hand.len(), nominal.len(), "{name}: quantity count");
        let scale = h / coriolis::sensitivity::finite_difference::RELATIVE_STEP;
        for (i, (((p, m), q), d)) in plus.iter().zip(&minus).zip(&nominal).zip(&hand).enumerate() {
            let fd = (p - m) / (2.0 * h);
            // Relative 1e-5, plus 1e-8 of the quantity (positions: of 1 m) per unit scale: twenty
            // times the rounding of a difference of values accurate to ~1e-13 (`delta / 2h`).
            let size = if i < 2 + a.modes.len() { q.abs() } else { 1.0 };
            let tolerance = 1e-5 * fd.abs() + 1e-8 * size / scale;
            assert!((d - fd).abs() <= tolerance, "{name}: quantity {i}: hand {d:e} vs fd {fd:e}");
        }
    }
}

#[test]
fn utube_rates_match_differences_laminar_and_turbulent() {
    let names = [
        "segment.0.length",
        "segment.1.radius",
        "segment.1.angle",
        "inner_diameter",
        "outer_diameter",
        "node.8.y",
        "node.5.rot_z",
    ];
    let mut tube = common::fixture();
    check(&tube, &names);
    tube.fluid.mass_flow = 1.0; // Re ~ 27000: the turbulent friction factor
    check(&tube, &["inner_diameter", "segment.1.radius"]);
}

#[test]
fn spatial_tube_rates_match_differences() {
    check(
        &common::spatial_tube(),
        &["segment.1.roll", "segment.2.angle", "node.6.x", "node.9.rot_y", "segment.3.length"],
    );
}

/// The same rates by dual numbers through the generic code: element lengths, pressure drop,
/// centreline and outlet from the dual mesh, and each listed frequency by Newton iterations on
/// the undamped eigenproblem in dual arithmetic (no Nelson step).
fn dual_rates(tube: &Tube<f64>, parameter: &Parameter, flow: f64) -> Vec<f64> {
    use coriolis::analysis::reduced_system;
    use coriolis::design::pressure::pressure_drop_pascal;
    use coriolis::modal::gyroscopic::{refine, Eigenpair};
    use nalgebra::{Complex, DMatrix};
    use num_dual::Dual64;
    let (a, state) = analyze_mesh(tube, tube.path.mesh(), &Options::default()).expect("analysis");
    let mesh = parameter.shaped_mesh(tube, Dual64::new(0.0, 1.0));
    let system = reduced_system(&mesh, &tube.material, &tube.fluid).expect("dual system");
    let lengths: Vec<Dual64> = system.elements.iter().map(|e| e.initial_length).collect();
    let mut rates =
        vec![lengths.iter().map(|l| l.eps).sum(), pressure_drop_pascal(&mesh, &lengths, &tube.fluid, flow).eps];
    let m = &system.matrices;
    let no_flow = DMatrix::<Dual64>::zeros(m.mass.nrows(), m.mass.ncols());
    for j in 0..a.modes.len() {
        let lift = |x: f64| Complex::new(Dual64::from(x), Dual64::from(0.0));
        let guess = Eigenpair {
            eigenvalue: Complex::new(Dual64::from(0.0), Dual64::from(state.undamped.omegas[j])),
            vector: state.undamped.shapes.column(j).map(lift),
        };
        rates.push(refine(&m.mass, &no_flow, &m.stiffness, guess).expect("dual mode").eigenvalue.im.eps);
    }
    rates.extend(mesh.nodes[mesh.nodes.len() - 1].position.iter().map(|x| x.eps));
    rates.extend(centreline(&mesh, &lengths).iter().flat_map(|(_, x)| x.iter().map(|c| c.eps).collect::<Vec<_>>()));
    rates
}

#[test]
fn rates_match_dual_numbers() {
    for (tube, names) in [
        (common::fixture(), vec!["segment.1.radius", "inner_diameter", "node.8.y", "node.5.rot_z"]),
        (common::spatial_tube(), vec!["segment.2.angle", "node.6.x", "segment.3.length"]),
    ] {
        let (a, state) = analyze_mesh(&tube, tube.path.mesh(), &Options::default()).expect("analysis");
        for name in names {
            let parameter = Parameter::parse(name, &tube).expect("name");
            let r = criteria_rate(&tube, &a, &state, &parameter, 1.0);
            let mut hand = vec![r.centreline_length, r.pressure_drop];
            hand.extend(&r.mode_frequencies);
            hand.extend(r.outlet.iter());
            hand.extend(r.samples.iter().flat_map(|x| x.iter().copied().collect::<Vec<_>>()));
            let dual = dual_rates(&tube, &parameter, 1.0);
            assert_eq!(hand.len(), dual.len());
            let largest = dual.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
            for (i, (h, d)) in hand.iter().zip(&dual).enumerate() {
                assert!(
                    (h - d).abs() <= 1e-8 * d.abs() + 1e-12 * largest,
                    "{name}: quantity {i}: hand {h:e} vs dual {d:e}"
                );
            }
        }
    }
}
