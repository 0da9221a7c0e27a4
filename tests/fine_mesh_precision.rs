//! The hand-derived rates on fine meshes. The reduced coordinates close the loop through the
//! last element, and the last element's deformation of a field, summed along the whole chain,
//! cancels to the small value the stiff closure leaves; its rounding grows about as `n^4` and,
//! through the closure's rate under a parameter that moves the nodes downstream, reached z's
//! rates: on the 2000-element U `d z / d(inlet leg length)` was 2.2e-3 off the differences (1.1e-4
//! at 1024 elements). The sensors' adjoint fields now take their closure from the equilibrium
//! (`EigenDerivative::left_closure`), and so does the drive mode (`EigenDerivative::mode_closure`).
//! What rounding is left, `gradcheck` measures and says.

mod common;
use coriolis::design::Criterion;
use coriolis::sensitivity::Parameter;
use coriolis::verification::check::gradient_check;

/// The issue's check: on the U at 1024 and 2000 elements the hand-derived rates of z and omega
/// along segment and section parameters meet central differences of the analysis to 1e-4 of
/// themselves (the largest seen: 2.4e-5, z by the inlet leg at 2000 elements), and at 1024
/// elements z's to 1e-6 (1.2e-7; 1.1e-4 before); no row carries rounding above 1e-4 of itself.
#[test]
fn segment_and_section_rates_of_a_fine_u_meet_the_differences() {
    let names = ["segment.0.length", "segment.1.radius", "segment.1.angle", "segment.2.length", "outer_diameter"];
    for (factor, z_tolerance) in [(64, 1e-6), (125, 1e-4)] {
        let tube = common::refined_utube(factor);
        let parameters: Vec<Parameter> = names.iter().map(|n| Parameter::parse(n, &tube).expect("name")).collect();
        let check = gradient_check(&tube, &parameters, &[Criterion::Omega, Criterion::Sensitivity], &mut |_| ())
            .expect("check runs");
        for row in &check.rows {
            let tolerance = if row.quantity == "z" { z_tolerance } else { 1e-4 };
            let off = (row.hand - row.fd).abs() / row.fd.abs();
            assert!(off <= tolerance && row.pass && !row.imprecise, "x{factor} {}: {off:e} {row:?}", row.quantity);
        }
    }
}

/// A spatial tube of 2000 elements with moved and turned nodes: the hand-derived rates meet the
/// differences (`d z / d(inlet leg length)` to 1.2e-5, 9.4e-5 with the drive mode's closure from
/// the chain's sum, 4.6e-2 with the sensors' too; `d omega` to 4e-11), and carry no rounding above
/// 1e-4 of themselves. So do the dual numbers' (3e-5), whose sensor motions take the adjoint form
/// with the balances' closures on long chains (`sensitivity::dual`); with their forward
/// bordered solve, which carries the closure's sum into the eigenvector's rate, they were 2e-3
/// off and the row failed.
#[test]
fn a_fine_spatial_tube_meets_the_differences() {
    let tube = coriolis::parse_tube(SPATIAL_2000, "spatial.toml").expect("valid");
    let parameter = Parameter::parse("segment.0.length", &tube).expect("name");
    let criteria = [Criterion::Sensitivity, Criterion::Omega];
    let check = gradient_check(&tube, &[parameter], &criteria, &mut |_| ()).expect("check runs");
    let (z, omega) = (&check.rows[0], &check.rows[1]);
    assert!((z.hand - z.fd).abs() <= 1e-4 * z.fd.abs() && !z.imprecise, "{z:?}");
    assert!((z.dual - z.fd).abs() <= 1e-4 * z.fd.abs() && z.pass, "{z:?}");
    assert!((omega.hand - omega.fd).abs() <= 1e-8 * omega.fd.abs() && omega.pass, "{omega:?}");
}

/// A row whose hand-derived rate carries more rounding than 1e-4 of itself is said, with the worst
/// named, in the report's closing note.
#[test]
fn imprecise_rows_are_said() {
    let row = |parameter: &str, dual: f64, hand_rounding: f64| coriolis::verification::check::CheckRow {
        parameter: parameter.to_string(),
        unit: "m",
        quantity: "z".to_string(),
        quantity_unit: "rad s/kg",
        hand: dual,
        dual,
        fd: dual,
        fd_step: 1e-4,
        rel_hand_dual: 0.0,
        rel_hand_fd: 0.0,
        rel_dual_fd: 0.0,
        pass: true,
        hand_rounding,
        imprecise: hand_rounding > 1e-4 * dual.abs(),
    };
    let rows =
        vec![row("segment.0.length", 1e-4, 2e-7), row("segment.1.radius", 1e-3, 5e-7), row("node.3.x", 1e-3, 1e-9)];
    let check = coriolis::verification::check::GradientCheck {
        nominal: Vec::new(),
        skipped: Vec::new(),
        rows,
        ties: Vec::new(),
    };
    let text = coriolis::report::gradcheck_text(std::path::Path::new("t.toml"), &check);
    assert!(text.contains("note: 2 row(s) carry a measured rounding"), "{text}");
    assert!(text.contains("largest 2.0e-3 relative: segment.0.length z"), "{text}");
    let json = coriolis::report::gradcheck_json(&check);
    assert_eq!(json["imprecise_rows"], 2);
}

/// [`a_fine_spatial_tube_meets_the_differences`]'s tube: rolled arcs, a segment of its own
/// diameter, three moved and turned nodes, 2000 elements.
const SPATIAL_2000: &str = r#"
[material]
youngs_modulus = 193000000000.0
shear_modulus = 74000000000.0
density = 8000.0

[fluid]
density = 1000.0
mass_flow = 0.2

[section]
outer_diameter = 0.0127
inner_diameter = 0.0109

[path]
start = [0.0, 0.0, 0.0]
direction = [0.0, 0.0, 1.0]
normal = [1.0, 0.0, 0.0]

[[path.segment]]
kind = "straight"
length = 0.12
elements = 389

[[path.segment]]
kind = "arc"
radius = 0.06
angle = 120.0
roll = 30.0
elements = 407

[[path.segment]]
kind = "straight"
length = 0.08
elements = 259

[[path.segment]]
kind = "arc"
radius = 0.04
angle = 75.0
roll = -60.0
outer_diameter = 0.0135
elements = 170

[[path.segment]]
kind = "arc"
radius = 0.08
angle = 100.0
roll = 135.0
elements = 452

[[path.segment]]
kind = "straight"
length = 0.1
elements = 323

[sensors]
nodes = [333, 1667]
direction = [0.0, 1.0, 0.0]

[[shape.node]]
index = 600
offset = [3.08824961931484e-05, -1.54412480965742e-05, 2.470599695451872e-05]
rotation = [0.01, -0.02, 0.015]

[[shape.node]]
index = 1100
rotation = [0.0, 0.0, -0.02]

[[shape.node]]
index = 1400
offset = [-3.08824961931484e-05, 0.0, 0.0]
"#;

/// Not the element count alone: a chain of 112 elements, 0.5 mm ones at the clamps next to
/// 125 mm ones in the legs, had z's rate along the first segment's length 20 % off the
/// differences by the chain's sum (hand 5.811e-4, dual 7.312e-4, differences 7.313e-4); its
/// closure parts from the balance by 1e-6, which takes over: 1.3e-4.
#[test]
fn elements_of_very_different_lengths_take_the_closure_from_the_balance() {
    let tube = coriolis::parse_tube(SHORT_AND_LONG, "short_and_long.toml").expect("valid");
    let parameter = Parameter::parse("segment.0.length", &tube).expect("name");
    let check = gradient_check(&tube, &[parameter], &[Criterion::Sensitivity], &mut |_| ()).expect("check runs");
    let row = &check.rows[0];
    assert!((row.hand - row.fd).abs() <= 1e-3 * row.fd.abs() && row.pass, "{row:?}");
}

/// [`elements_of_very_different_lengths_take_the_closure_from_the_balance`]'s tube.
const SHORT_AND_LONG: &str = r#"
[material]
youngs_modulus = 208000000000.0
shear_modulus = 80000000000.0
density = 8027.0

[fluid]
density = 1000.0
mass_flow = 0.2
viscosity = 0.001

[section]
outer_diameter = 0.0254
inner_diameter = 0.0224

[path]
start = [0, 0, 0]
direction = [0, 1, 0]
normal = [1, 0, 0]

[[path.segment]]
kind = "straight"
length = 0.004
elements = 8

[[path.segment]]
kind = "straight"
length = 0.5
elements = 4

[[path.segment]]
kind = "arc"
radius = 0.12
angle = 90.0
roll = 0.0
elements = 40

[[path.segment]]
kind = "straight"
length = 0.3
elements = 6

[[path.segment]]
kind = "arc"
radius = 0.12
angle = 90.0
roll = 30.0
elements = 40

[[path.segment]]
kind = "straight"
length = 0.5
elements = 6

[[path.segment]]
kind = "straight"
length = 0.004
elements = 8

[sensors]
nodes = [10, 102]
direction = [0, 0, 1]

[drive]
mode = 1
"#;

/// The listed undamped modes take their closures from the balance `K phi = omega_j^2 M phi` as
/// the drive mode does (`EigenDerivative::undamped_closure`): on this rolled spatial tube of 1024
/// elements (an audit's, not a fixture) `d mode.1.omega / d segment.2.roll` was 1.4e-3 off the
/// differences by the chain's sum (hand -1.27267, differences -1.27083), and the dual numbers'
/// Rayleigh quotient 1.6e-4; both now meet them (hand to 1e-6, dual within the check).
#[test]
fn listed_modes_of_a_fine_rolled_tube_meet_the_differences() {
    let tube = coriolis::parse_tube(ROLLED_1024, "rolled.toml").expect("valid");
    let parameter = Parameter::parse("segment.2.roll", &tube).expect("name");
    let criteria = [Criterion::ModeOmega(0), Criterion::ModeOmega(1), Criterion::ModeOmega(3)];
    let check = gradient_check(&tube, &[parameter], &criteria, &mut |_| ()).expect("check runs");
    for row in &check.rows {
        assert!((row.hand - row.fd).abs() <= 1e-6 * row.fd.abs(), "{row:?}");
        assert!(row.pass, "{row:?}");
    }
}

/// [`listed_modes_of_a_fine_rolled_tube_meet_the_differences`]'s tube: titanium, oil, three
/// rolled arcs, 1024 elements.
const ROLLED_1024: &str = r#"
[material]
youngs_modulus = 110000000000.0
shear_modulus = 42000000000.0
density = 4430.0

[fluid]
density = 850.0
mass_flow = 0.05
viscosity = 0.002

[section]
outer_diameter = 0.01
inner_diameter = 0.008

[path]
start = [0.0, 0.0, 0.0]
direction = [0.0, 1.0, 0.0]
normal = [1.0, 0.0, 0.0]

[[path.segment]]
kind = "straight"
length = 0.12
elements = 176

[[path.segment]]
kind = "arc"
radius = 0.06
angle = 90.0
roll = 45.0
elements = 139

[[path.segment]]
kind = "arc"
radius = 0.08
angle = 120.0
roll = -30.0
elements = 246

[[path.segment]]
kind = "straight"
length = 0.1
elements = 147

[[path.segment]]
kind = "arc"
radius = 0.06
angle = 90.0
roll = 60.0
elements = 139

[[path.segment]]
kind = "straight"
length = 0.12
elements = 177

[sensors]
nodes = [176, 847]
direction = [0.0, 0.0, 1.0]

[drive]
mode = 1
"#;

/// A roll of the arc that follows the inlet straight turns the rest of the tube rigidly about
/// the straight's axis: every frequency's rate is 0. On this 2000-element tube (an audit's) the
/// hand-derived rates are 1e-9 rad/s per rad, the dual numbers' rounding up to 1e-3, and the rows
/// failed on the dual numbers alone while their scatter was measured at one design and not
/// counted against the differences; both exact rates now meet the differences within their own
/// measured scatter, as the hand-derived ones did.
#[test]
fn a_roll_that_turns_the_tube_rigidly_passes_on_both_exact_rates() {
    let tube = coriolis::parse_tube(HELIX_2000, "helix.toml").expect("valid");
    let parameter = Parameter::parse("segment.1.roll", &tube).expect("name");
    let criteria = [Criterion::Omega, Criterion::ModeOmega(0), Criterion::ModeOmega(4)];
    let check = gradient_check(&tube, &[parameter], &criteria, &mut |_| ()).expect("check runs");
    for row in &check.rows {
        assert!(row.hand.abs() < 1e-7, "the hand-derived rate is rounding: {row:?}");
        assert!(row.fd.abs() < 1e-4, "so are the differences: {row:?}");
        assert!(row.pass, "{row:?}");
    }
}

/// [`a_roll_that_turns_the_tube_rigidly_passes_on_both_exact_rates`]'s tube: a straight, four
/// arcs of 90 degrees each rolled 20 degrees, a straight; titanium, 2000 elements.
const HELIX_2000: &str = r#"
[material]
youngs_modulus = 110000000000.0
shear_modulus = 42000000000.0
density = 4430.0

[fluid]
density = 1000.0
mass_flow = 0.3
viscosity = 0.001

[section]
outer_diameter = 0.016
inner_diameter = 0.013

[path]
start = [0.0, 0.0, 0.0]
direction = [0.0, 1.0, 0.0]
normal = [1.0, 0.0, 0.0]

[[path.segment]]
kind = "straight"
length = 0.1
elements = 284

[[path.segment]]
kind = "arc"
radius = 0.08
angle = 90.0
roll = 20.0
elements = 358

[[path.segment]]
kind = "arc"
radius = 0.08
angle = 90.0
roll = 20.0
inner_diameter = 0.012
elements = 358

[[path.segment]]
kind = "arc"
radius = 0.08
angle = 90.0
roll = 20.0
inner_diameter = 0.012
elements = 358

[[path.segment]]
kind = "arc"
radius = 0.08
angle = 90.0
roll = 20.0
elements = 358

[[path.segment]]
kind = "straight"
length = 0.1
elements = 284

[sensors]
nodes = [642, 1358]
direction = [1.0, 0.0, 0.0]

[drive]
mode = 1
"#;

/// The closures come from the balance on every chain of 64 elements or more, not only where the
/// balance and the chain's sum part by more than 1e-10: on this planar omega of 1024 elements (an
/// audit's) the drive mode's two parted by 9e-11, the sum was kept, and omega's rate by the inlet
/// leg was 5.9e-7 off the differences and z's 2.2e-6 (1.2e-9 and 2.7e-10 with the balance).
#[test]
fn a_small_parting_of_the_closures_still_takes_the_balance() {
    let tube = coriolis::parse_tube(OMEGA_1024, "omega.toml").expect("valid");
    let parameter = Parameter::parse("segment.0.length", &tube).expect("name");
    let criteria = [Criterion::Omega, Criterion::Sensitivity];
    let check = gradient_check(&tube, &[parameter], &criteria, &mut |_| ()).expect("check runs");
    for row in &check.rows {
        assert!((row.hand - row.fd).abs() <= 1e-7 * row.fd.abs() && row.pass, "{row:?}");
    }
}

/// [`a_small_parting_of_the_closures_still_takes_the_balance`]'s tube: a planar omega of
/// stainless steel, 6 mm tube, 1024 elements.
const OMEGA_1024: &str = r#"
[material]
youngs_modulus = 193000000000.0
shear_modulus = 74000000000.0
density = 8000.0

[fluid]
density = 1000.0
mass_flow = 0.0001
viscosity = 0.001

[section]
outer_diameter = 0.006
inner_diameter = 0.005

[path]
start = [0.0, 0.0, 0.0]
direction = [0.0, 1.0, 0.0]
normal = [1.0, 0.0, 0.0]

[[path.segment]]
kind = "straight"
length = 0.04
elements = 101

[[path.segment]]
kind = "arc"
radius = 0.03
angle = 60.0
roll = 180.0
elements = 79

[[path.segment]]
kind = "arc"
radius = 0.05
angle = 300.0
roll = 180.0
elements = 663

[[path.segment]]
kind = "arc"
radius = 0.03
angle = 60.0
roll = 180.0
elements = 80

[[path.segment]]
kind = "straight"
length = 0.04
elements = 101

[sensors]
nodes = [180, 843]

[drive]
mode = 1
"#;
