//! A first-order point is not always an optimum: from a symmetric U, with constraints that let
//! the legs differ, SLSQP stopped at the symmetric design (KKT residual 1e-13), a saddle point:
//! unequal legs of the same total length gave more z. The second-order check (the curvature of
//! the Lagrangian along the active set's free directions) finds such a point, and the run goes
//! on from a step along the direction of negative curvature.

mod common;
use coriolis::design::optimize::{evaluate, optimize, Evaluation, Method, SecondOrder};
use coriolis::design::problem::{load_problem, Problem};

/// `fixtures/optimize_unequal_legs.toml` (maximize z of the U over its two legs, its bend
/// radius and its outer diameter, under a least omega, an envelope height and a mode
/// separation), with `extra` constraints.
fn problem(extra: &str) -> Problem {
    edited(extra, &|text| text)
}

/// [`problem`] with its text changed by `edit` too.
fn edited(extra: &str, edit: &dyn Fn(String) -> String) -> Problem {
    let dir = tempfile::tempdir().expect("temp dir");
    let fixtures = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures");
    let text = std::fs::read_to_string(format!("{fixtures}/optimize_unequal_legs.toml")).expect("fixture");
    let bounds = "\"mode_separation >= 0.1\"";
    assert!(text.contains(bounds));
    let text = text.replacen(bounds, &format!("{bounds}{extra}"), 1).replacen(
        "tube = \"sultan_hemp_utube.toml\"",
        &format!("tube = {:?}", common::FIXTURE),
        1,
    );
    let file = dir.path().join("problem.toml");
    std::fs::write(&file, edit(text)).expect("write");
    load_problem(&file).expect("problem")
}

/// The fixture's `max_evaluations`.
fn free_problem_budget() -> usize {
    problem("").max_evaluations
}

#[test]
fn slsqp_leaves_the_saddle_point_of_a_symmetric_start() {
    // The legs held equal (the outlet at the inlet's height): the best symmetric design.
    let symmetric = optimize(&problem(", \"outlet.y == start\""), 0, Method::Slsqp, &|_, _, _| ()).expect("runs");
    let free = optimize(&problem(""), 0, Method::Slsqp, &|_, _, _| ()).expect("runs");
    let legs = |r: &coriolis::design::optimize::OptimizationResult| (r.last.x[0], r.last.x[1]);
    let (a, b) = legs(&symmetric);
    assert!((a - b).abs() < 1e-9, "{a} {b}");
    assert_eq!(symmetric.saddles_left, 0);
    // Free legs: the symmetric optimum is a saddle point of the free problem, left once.
    assert!(free.saddles_left >= 1, "{}", free.status);
    // The probes and the new runs stay within the one budget.
    assert!(free.evaluations <= free_problem_budget(), "{} analyses", free.evaluations);
    assert!(free.last.worst_violation() <= coriolis::design::optimize::FEASIBILITY_TOLERANCE);
    let (a, b) = legs(&free);
    assert!((a - b).abs() > 0.05, "legs {a} {b}");
    assert!(free.last.z > symmetric.last.z * 1.003, "{} against {}", free.last.z, symmetric.last.z);
    assert!(!free.second_order.is_saddle(), "{:?}", free.second_order);
    // At the symmetric design the free problem's check finds the saddle, along the legs'
    // difference (the radius and the diameter sit on their bounds). `evaluate` leaves the
    // objective (-z) unscaled: the optimizer's is over the start's |z|.
    let free_problem = problem("");
    let start = &free_problem.starts[0];
    let at = evaluate(&free_problem, start, &symmetric.last.x, true).expect("analysed");
    let check = SecondOrder::probe(start, &at, 10, |x| evaluate(&free_problem, start, x, true).ok());
    let SecondOrder::Curvature { least, direction, free, .. } = &check else { panic!("{check:?}") };
    assert_eq!(*free, 1);
    let scaled = least / free_problem.reference_z;
    assert!(scaled < coriolis::design::optimize::SADDLE_CURVATURE, "{scaled}");
    let d = direction;
    assert!((d[0] + d[1]).abs() < 1e-3 * d[0].abs() && d[2].abs() + d[3].abs() < 1e-9, "{d:?}");
}

/// The check itself on a known Lagrangian: `f = a u0^2 - b u1^2` in the scaled variables (a
/// saddle), alone and with the equality `u0 - u1 == 0` active, whose free direction `(1, 1)`
/// sees `a - b`.
#[test]
fn the_check_reads_the_curvature_of_a_known_lagrangian() {
    let problem = problem("");
    let start = &problem.starts[0];
    let base = evaluate(&problem, start, &start.x0(), true).expect("analysed");
    let span: Vec<f64> = start.variables.iter().map(|v| v.upper - v.lower).collect();
    let centre: Vec<f64> = start.variables.iter().map(|v| 0.5 * (v.lower + v.upper)).collect();
    let (a, b) = (3.0, 5.0);
    // The design at `x`: the objective's gradient over SI variables, and with `equality` one
    // constraint pair of gradient +-(1/span0, -1/span1) (linear: no curvature of its own).
    let design = |x: &[f64], equality: bool| -> Evaluation {
        let u: Vec<f64> = (0..4).map(|i| (x[i] - centre[i]) / span[i]).collect();
        let mut e = base.clone();
        e.x = x.to_vec();
        e.gradient = vec![2.0 * a * u[0] / span[0], -2.0 * b * u[1] / span[1], 0.0, 0.0];
        e.constraints.clear();
        if equality {
            for sign in [1.0, -1.0] {
                e.constraints.push(coriolis::design::optimize::ConstraintValue {
                    name: "u0 - u1 == 0".to_string(),
                    value: -1e-7,
                    gradient: vec![sign / span[0], -sign / span[1], 0.0, 0.0],
                    equality: true,
                });
            }
        }
        e
    };
    // Alone, the least is -2b along u1; the equality's free directions are (1, 1)/sqrt(2), which
    // sees (2a - 2b)/2 = a - b, and the two other variables, which see 0.
    for (equality, free, expected) in [(false, 4, -2.0 * b), (true, 3, a - b)] {
        let check = SecondOrder::probe(start, &design(&centre, equality), 10, |x| Some(design(x, equality)));
        let SecondOrder::Curvature { least, free: f, direction, .. } = &check else { panic!("{check:?}") };
        assert_eq!(*f, free);
        assert!((least - expected).abs() < 1e-6 * expected.abs(), "{least} against {expected}");
        let u: Vec<f64> = (0..4).map(|i| direction[i] / span[i]).collect();
        let along = if equality { [1.0, 1.0, 0.0, 0.0] } else { [0.0, 1.0, 0.0, 0.0] };
        let cosine = (0..4).map(|i| u[i] * along[i]).sum::<f64>()
            / ((0..4).map(|i| u[i] * u[i]).sum::<f64>() * (0..4).map(|i| along[i] * along[i]).sum::<f64>()).sqrt();
        assert!(cosine.abs() > 1.0 - 1e-9, "{direction:?}");
    }
}

/// The check fits a tight budget (one analysis per free direction, here 1): at 36 analyses it
/// was skipped as "the budget is spent" after 29, and the saddle came back without a word.
#[test]
fn a_tight_budget_still_leaves_the_saddle() {
    let tight = edited("", &|text| text.replacen("max_evaluations = 200", "max_evaluations = 36", 1));
    let run = optimize(&tight, 0, Method::Slsqp, &|_, _, _| ()).expect("runs");
    assert!(run.saddles_left >= 1 && run.evaluations <= 36, "{} in {}", run.status, run.evaluations);
}

/// A direction of negative curvature that meets a bound at once promises no gain worth a
/// restart: with the legs bounded below just under the symmetric design (0.334 against
/// 0.3343 m), the check reads it as a local optimum in practice and warns of nothing.
#[test]
fn a_saddle_direction_cut_short_by_a_bound_is_no_saddle() {
    let bounded = edited("", &|text| text.replace("lower = 0.2\n", "lower = 0.334\n"));
    let run = optimize(&bounded, 0, Method::Slsqp, &|_, _, _| ()).expect("runs");
    let SecondOrder::Curvature { least, room, .. } = &run.second_order else { panic!("{:?}", run.second_order) };
    assert!(*least < coriolis::design::optimize::SADDLE_CURVATURE && *room < 0.01, "{least} {room}");
    assert!(!run.second_order.is_saddle() && run.second_order.promised_gain() < 1e-6);
    assert_eq!(run.saddles_left, 0);
}
