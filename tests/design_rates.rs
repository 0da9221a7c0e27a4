//! Rates of the design criteria: every member of every criterion (each element's bend radius,
//! each centreline sample, each mode's distance), hand-derived against dual numbers; and the
//! three-way gradient check of the criteria on a turbulent U-tube and a spatial tube.

mod common;
use coriolis::analysis::{analyze_with_state, Options};
use coriolis::design::rates::{dual_measures, HandRates};
use coriolis::design::{Criterion, Measures, Selection};
use coriolis::sensitivity::finite_difference::{step, RELATIVE_STEP};
use coriolis::sensitivity::Parameter;
use coriolis::verification::check::{gradient_check, listed_modes};
use coriolis::Tube;

fn members_agree(tube: &Tube<f64>, names: &[&str]) {
    let (a, state) = analyze_with_state(tube, tube.path.mesh(), &Options::default()).expect("analysis");
    let selection = Selection::of(&a);
    let flow = 1.0;
    let hand = HandRates::new(tube, &a, &state, flow, &Criterion::all(a.modes.len())).expect("derivatives");
    for name in names {
        let parameter = Parameter::parse(name, tube).expect("name");
        let by_hand = hand.measures(&parameter);
        let by_dual = dual_measures(tube, &a, &state, &parameter, flow).expect("dual");
        let scale = step(&parameter, tube) / RELATIVE_STEP;
        for criterion in Criterion::all(a.modes.len()) {
            let (h, d) = (criterion.members(&by_hand, &selection), criterion.members(&by_dual, &selection));
            assert_eq!(h.len(), d.len());
            // Relative 1e-8, or 1e-12 of the largest member rate, or 1e-10 of the value over the
            // parameter's scale: an exact zero rate carries rounding of that size (a rigid turn
            // of the tube, which leaves the frequencies unchanged, sums large cancelling rates).
            // An angle's value is taken as at least a radian: an arc's chord skew, 0 by geometry,
            // is the rounding of positions (1e-16 rad), and so are its rates (1e-14 per m).
            let natural = if criterion.unit() == "rad" { 1.0 } else { 0.0 };
            let largest = d.iter().filter(|x| x.re.is_finite()).fold(0.0_f64, |m, x| m.max(x.eps.abs()));
            for (k, (h, d)) in h.iter().zip(&d).enumerate().filter(|(_, (h, _))| h.re.is_finite()) {
                assert!(
                    (h.eps - d.eps).abs()
                        <= 1e-8 * d.eps.abs() + (1e-12 * largest + 1e-10 * d.re.abs().max(natural) / scale),
                    "{name}: {} member {k}: hand {:e} vs dual {:e}",
                    criterion.name(),
                    h.eps,
                    d.eps
                );
            }
        }
    }
}

#[test]
fn every_member_rate_matches_dual_numbers() {
    members_agree(
        &common::fixture(),
        &["segment.1.radius", "inner_diameter", "outer_diameter", "node.8.y", "node.5.rot_z"],
    );
    members_agree(&common::spatial_tube(), &["segment.2.angle", "segment.1.roll", "node.6.x", "segment.3.length"]);
}

/// The three-way check of every criterion the tube has, for `names`.
fn check_passes(tube: &Tube<f64>, names: &[&str]) {
    let parameters: Vec<Parameter> = names.iter().map(|n| Parameter::parse(n, tube).expect("name")).collect();
    let check = gradient_check(tube, &parameters, &Criterion::all(listed_modes(tube)), &mut |_| ()).expect("check");
    for row in &check.rows {
        assert!(
            row.pass,
            "{} {}: hand {:e} dual {:e} fd {:e}",
            row.parameter, row.quantity, row.hand, row.dual, row.fd
        );
    }
}

#[test]
fn criteria_pass_the_gradient_check_in_turbulent_flow() {
    let mut tube = common::fixture();
    tube.fluid.mass_flow = 1.0; // Re ~ 27000: the turbulent friction factor
    check_passes(&tube, &["inner_diameter", "segment.1.radius", "segment.0.length"]);
}

#[test]
fn criteria_pass_the_gradient_check_on_a_spatial_tube() {
    check_passes(
        &common::spatial_tube(),
        &["segment.1.roll", "segment.2.angle", "node.6.x", "node.9.rot_y", "segment.3.length"],
    );
}

#[test]
fn the_members_make_the_reported_criteria() {
    // The report's envelope and bend radius are the least and largest members.
    let tube = common::fixture();
    let (a, _) = analyze_with_state(&tube, tube.path.mesh(), &Options::default()).expect("analysis");
    let (m, s) = (Measures::of(&a, &tube.fluid, 1.0), Selection::of(&a));
    let c = coriolis::design::criteria(&tube, &a, tube.fluid.mass_flow);
    assert_eq!(Criterion::EnvelopeMax(1).value(&m, &s), c.envelope_max.y);
    assert!((c.envelope_max.y - 0.6).abs() < 1e-12, "apex at a + b");
    let radii = Criterion::BendRadius.members(&m, &s);
    assert_eq!(radii.iter().filter(|r| r.is_finite()).count(), 12, "the 12 arc elements are curved");
    assert_eq!(radii.iter().copied().fold(f64::INFINITY, f64::min), c.smallest_bend_radius);
}

/// The gradient table of `analyze --gradients` and `optimize` ([`HandRates::criteria`]) forms
/// the geometric measures of a parameter's window only where an active member reads them
/// ([`Criterion::member_elements`]); every other entry must be the rate of the criterion's
/// active member on the whole measures along the parameter ([`HandRates::measures`]).
fn table_matches_the_measures(tube: &Tube<f64>) {
    let (a, state) = analyze_with_state(tube, tube.path.mesh(), &Options::default()).expect("analysis");
    let (flow, criteria) = (0.5, Criterion::all(a.modes.len()));
    let parameters = Parameter::all(tube);
    let hand = HandRates::new(tube, &a, &state, flow, &criteria).expect("derivatives");
    let (values, selection) = (Measures::of(&a, &tube.fluid, flow), Selection::of(&a));
    let table = hand.criteria(&parameters, &criteria, &selection, &mut |_| ());
    let mut nonzero = 0;
    for (parameter, row) in parameters.iter().zip(&table) {
        let whole = hand.measures(parameter);
        for (criterion, &rate) in criteria.iter().zip(row) {
            let expected = criterion
                .active_member(&values, &selection)
                .map_or(0.0, |k| criterion.member(&whole, &selection, k).eps);
            nonzero += usize::from(expected != 0.0 && !criterion.reads_modes());
            assert!(
                (rate - expected).abs() <= 1e-12 * expected.abs(),
                "{} -> {}: table {rate:e}, measures {expected:e}",
                parameter.name(),
                criterion.name()
            );
        }
    }
    assert!(nonzero > parameters.len(), "the geometric criteria have rates ({nonzero})");
}

#[test]
fn the_gradient_table_is_the_rate_of_every_active_member() {
    table_matches_the_measures(&common::fixture());
    table_matches_the_measures(&common::spatial_tube());
    for file in ["shaped_utube.toml", "freeform_loop.toml"] {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures").join(file);
        table_matches_the_measures(&coriolis::load_tube(&path).expect("fixture"));
    }
}

/// The optimizer's table of every member ([`HandRates::member_rates`]) evaluates a member only
/// where it reads an element the parameter moves (or no element's measures), and carries the six
/// parameters of a node at once: every entry must be the member's rate on the whole measures
/// along the parameter alone ([`HandRates::measures`]).
fn member_table_matches_the_measures(tube: &Tube<f64>) {
    let (a, state) = analyze_with_state(tube, tube.path.mesh(), &Options::default()).expect("analysis");
    let (flow, criteria) = (0.5, Criterion::all(a.modes.len()));
    let parameters = Parameter::all(tube);
    let hand = HandRates::new(tube, &a, &state, flow, &criteria).expect("derivatives");
    let selection = Selection::of(&a);
    let table = hand.member_rates(&parameters, &criteria, &selection);
    let mut nonzero = 0;
    for (p, parameter) in parameters.iter().enumerate() {
        let whole = hand.measures(parameter);
        for (criterion, members) in criteria.iter().zip(&table) {
            for (k, rates) in members.iter().enumerate() {
                let expected = criterion.member(&whole, &selection, k).eps;
                nonzero += usize::from(expected != 0.0);
                assert!(
                    (rates[p] - expected).abs() <= 1e-12 * expected.abs(),
                    "{} -> {} member {k}: table {:e}, measures {expected:e}",
                    parameter.name(),
                    criterion.name(),
                    rates[p]
                );
            }
        }
    }
    assert!(nonzero > 10 * parameters.len(), "the members have rates ({nonzero})");
}

#[test]
fn the_member_table_is_the_rate_of_every_member() {
    member_table_matches_the_measures(&common::fixture());
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/shaped_utube.toml");
    member_table_matches_the_measures(&coriolis::load_tube(&path).expect("fixture"));
}

/// The value of `criterion` on `tube` with `parameter` moved by `delta`.
fn value_moved(tube: &Tube<f64>, parameter: &Parameter, criterion: Criterion, delta: f64) -> f64 {
    let moved = parameter.shaped_tube(tube, delta);
    let a = coriolis::analyze(&moved, &Options::default()).expect("analysis");
    coriolis::design::criteria(&moved, &a, moved.fluid.mass_flow).value(criterion)
}

/// The gradient report flags the least and largest criteria whose active member ties others:
/// on the symmetric U the sensor balance (1 on either side) and the bend radius (12 equal
/// elements) have a kink, their one-sided differences disagree, and the reported rate is one
/// of them; omega has no tie and no kink; an asymmetric tube's sensor balance is not tied.
#[test]
fn tied_members_are_flagged_where_the_criterion_has_a_kink() {
    use coriolis::report::run::{analyze_report, AnalyzeRequest};
    let request = AnalyzeRequest { gradients: true, ..AnalyzeRequest::default() };
    let tube = common::fixture();
    let report = analyze_report(&tube, &request, &mut |_| ()).expect("report");
    let gradients = report.gradients.expect("gradients");
    let tied = |c: Criterion| gradients.ties.iter().any(|t| t.criterion == c);
    let parameter = Parameter::parse("node.5.x", &tube).expect("parameter");
    let row = gradients.parameters.iter().position(|p| *p == parameter).expect("row");
    let h = 1e-6;
    for (criterion, kinked) in
        [(Criterion::SensorBalance, true), (Criterion::BendRadius, true), (Criterion::Omega, false)]
    {
        assert_eq!(tied(criterion), kinked, "{criterion:?}");
        let nominal = value_moved(&tube, &parameter, criterion, 0.0);
        let right = (value_moved(&tube, &parameter, criterion, h) - nominal) / h;
        let left = (nominal - value_moved(&tube, &parameter, criterion, -h)) / h;
        let disagree = (right - left).abs() > 0.1 * right.abs().max(left.abs());
        assert_eq!(disagree, kinked, "{criterion:?}: right {right}, left {left}");
        let column = gradients.criteria.iter().position(|c| *c == criterion).expect("column");
        let reported = gradients.table[row][column];
        let near = |side: f64| (reported - side).abs() <= 1e-3 * side.abs().max(1e-12);
        assert!(near(right) || near(left), "{criterion:?}: reported {reported}, sides {left} {right}");
    }
    let shaped =
        coriolis::load_tube(std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/shaped_utube.toml")))
            .expect("fixture");
    let report = analyze_report(&shaped, &request, &mut |_| ()).expect("report");
    assert!(!report.gradients.expect("gradients").ties.iter().any(|t| t.criterion == Criterion::SensorBalance));
}
