use coriolis::analysis::{analyze_with_state, Options};
use coriolis::design::rates::HandRates;
use coriolis::sensitivity::hand::HandSensitivity;
use coriolis::sensitivity::Parameter;
use std::time::Instant;
fn main() {
    let factor: usize = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(16);
    let path = std::path::Path::new("fixtures/sultan_hemp_utube.toml");
    let mut tube = coriolis::load_tube(path).unwrap();
    for s in &mut tube.path.segments {
        s.elements *= factor;
    }
    let n: usize = tube.path.segments.iter().map(|s| s.elements).sum();
    tube.sensors.nodes = [2 * factor, n - 2 * factor];
    let reps = 5;
    let t = Instant::now();
    for _ in 0..reps {
        coriolis::analyze(&tube, &Options { mode_count: 1 }).unwrap();
    }
    let fast = t.elapsed().as_secs_f64() / reps as f64;
    let t = Instant::now();
    let (a, state) = analyze_with_state(&tube, tube.path.mesh(), &Options::default()).unwrap();
    let t_state = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let hand = HandSensitivity::new(&tube, &a, &state, a.phase_difference.signum()).unwrap();
    let t_hand = t.elapsed().as_secs_f64();
    let modes: Vec<_> =
        (0..a.modes.len()).map(|j| (state.undamped.omegas[j], state.undamped.shapes.column(j).into_owned())).collect();
    let t = Instant::now();
    let _g = hand.mesh_gradients(&modes);
    let t_grad = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let rates = HandRates::new(&tube, &a, &state, tube.fluid.mass_flow).unwrap();
    let t_rates = t.elapsed().as_secs_f64();
    let params = Parameter::all(&tube);
    let criteria: Vec<_> =
        coriolis::design::criteria(&tube, &a, tube.fluid.mass_flow).named.iter().map(|(c, _)| *c).collect();
    let t = Instant::now();
    let _rows = rates.criteria(&params, &criteria, &mut |_| ());
    let t_crit = t.elapsed().as_secs_f64();
    let nodes: Vec<_> = params
        .iter()
        .copied()
        .filter(|p| matches!(p, Parameter::NodePosition { .. } | Parameter::NodeRotation { .. }))
        .collect();
    let others: Vec<_> = params
        .iter()
        .copied()
        .filter(|p| !matches!(p, Parameter::NodePosition { .. } | Parameter::NodeRotation { .. }))
        .collect();
    let t = Instant::now();
    rates.criteria(&nodes, &criteria, &mut |_| ());
    let t_nodes = t.elapsed().as_secs_f64();
    let t = Instant::now();
    rates.criteria(&others, &criteria, &mut |_| ());
    let t_others = t.elapsed().as_secs_f64();
    println!(
        "nodes {} params {:.3}ms, others {} params {:.3}ms",
        nodes.len(),
        t_nodes * 1e3,
        others.len(),
        t_others * 1e3
    );
    println!("n={n} fast={:.3}ms state={:.3}ms ({:.1}x) hand_new={:.3}ms mesh_gradients={:.3}ms ({:.1}x) handrates_new={:.3}ms criteria_loop={:.3}ms ({:.1}x) params={}",
        fast*1e3, t_state*1e3, t_state/fast, t_hand*1e3, t_grad*1e3, t_grad/fast, t_rates*1e3, t_crit*1e3, t_crit/fast, params.len());
}
#[allow(dead_code)]
fn unused() {}
