//! SVG drawing of a tube: plan and side views, clamps, sensors, and the drive mode shape.

use coriolis::report::tidy;
use coriolis::sensitivity::sweep::{Sweep, SweepPoint};
use coriolis::sensitivity::Parameter;
use coriolis::{Analysis, Tube};
use nalgebra::Vector3;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;

/// Orthonormal view axes: `u1`, `u2` span the plan view, `u3` is the reference axis
/// (the plane normal of a planar tube, else the sensor direction).
fn view_axes(a: &Analysis) -> [Vector3<f64>; 3] {
    let u3 = a.reference_axis.normalize();
    let nodes = &a.mesh.nodes;
    let origin = nodes[0].position;
    let project = |v: Vector3<f64>| v - u3 * u3.dot(&v);
    let chord = project(nodes[nodes.len() - 1].position - origin);
    let fallback = project(Vector3::x()).norm().max(0.0);
    let u1 = if chord.norm() > 1e-9 {
        chord.normalize()
    } else if fallback > 1e-6 {
        project(Vector3::x()).normalize()
    } else {
        project(Vector3::y()).normalize()
    };
    let mut u2 = u3.cross(&u1);
    let mut u3 = u3;
    // Draw the tube "upwards" from its clamps.
    if nodes.iter().map(|n| (n.position - origin).dot(&u2)).sum::<f64>() < 0.0 {
        u2 = -u2;
        u3 = -u3;
    }
    [u1, u2, u3]
}

/// A square data window around the points, with a margin.
fn window(points: &[(f64, f64)]) -> ((f64, f64), (f64, f64)) {
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in points {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    let half = 0.5 * (x1 - x0).max(y1 - y0).max(1e-6) * 1.15;
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    ((cx - half, cx + half), (cy - half, cy + half))
}

/// A chart of a tube's drawing in metres.
type Plane<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// The margin and the width of the y labels' area of a panel (pixels): a tube's drawing, a sweep's.
const TUBE_PANEL: (u32, u32) = (15, 60);
const SWEEP_PANEL: (u32, u32) = (12, 80);

/// One panel: captioned, over `window`, its axes labelled `labels` and ticked by [`tick`], with
/// `layout`'s margin and y label area ([`TUBE_PANEL`], [`SWEEP_PANEL`]).
fn plane<'a, 'b>(
    area: &'a DrawingArea<SVGBackend<'b>, Shift>,
    caption: &str,
    ((x0, x1), (y0, y1)): ((f64, f64), (f64, f64)),
    (x_label, y_label): (&str, &str),
    (margin, y_label_area): (u32, u32),
) -> anyhow::Result<Plane<'a, 'b>> {
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 18))
        .margin(margin)
        .x_label_area_size(40)
        .y_label_area_size(y_label_area)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .x_label_formatter(&tick(&(x0..x1)))
        .y_label_formatter(&tick(&(y0..y1)))
        .draw()?;
    Ok(chart)
}

/// The clamps (black squares at the ends of `points`) and the `sensors` (red dots), with their
/// legend entries.
fn clamps_and_sensors(chart: &mut Plane, points: &[(f64, f64)], sensors: &[usize]) -> anyhow::Result<()> {
    let clamps = [points[0], points[points.len() - 1]];
    chart
        .draw_series(clamps.iter().map(|&p| EmptyElement::at(p) + Rectangle::new([(-7, -7), (7, 7)], BLACK.filled())))?
        .label("clamp")
        .legend(|(x, y)| Rectangle::new([(x + 4, y - 6), (x + 16, y + 6)], BLACK.filled()));
    chart
        .draw_series(sensors.iter().map(|&i| Circle::new(points[i], 7, RED.filled())))?
        .label("sensor")
        .legend(|(x, y)| Circle::new((x + 10, y), 5, RED.filled()));
    Ok(())
}

/// The legend of a panel, at its lower right.
fn legend<'a, 'b: 'a>(chart: &mut Plane<'a, 'b>) -> anyhow::Result<()> {
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()?;
    Ok(())
}

/// Paint onto an SVG canvas of `size` pixels with `paint`; the SVG text (written by the caller,
/// so that a failed drawing leaves no file behind).
fn render(
    size: (u32, u32),
    paint: impl FnOnce(&DrawingArea<SVGBackend<'_>, Shift>) -> anyhow::Result<()>,
) -> anyhow::Result<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE)?;
        paint(&root)?;
        root.present()?;
    }
    Ok(svg)
}

/// Plan and side views with the drive mode (real part) overlaid, as SVG text.
pub fn draw(tube: &Tube<f64>, a: &Analysis) -> anyhow::Result<String> {
    let axes = view_axes(a);
    let positions: Vec<Vector3<f64>> = (0..a.mesh.nodes.len()).map(|i| a.mesh.position(i)).collect();
    let size = positions.iter().map(|p| (p - positions[0]).norm()).fold(0.0, f64::max).max(1e-6);
    let largest = a.drive_shape.iter().map(|u| u.map(|c| c.re).norm()).fold(0.0, f64::max).max(f64::MIN_POSITIVE);
    let scale = 0.15 * size / largest;
    let deformed: Vec<Vector3<f64>> =
        positions.iter().zip(&a.drive_shape).map(|(p, u)| p + u.map(|c| c.re) * scale).collect();

    render((1200, 640), |root| {
        let title = format!(
            "Drive mode {} ({}): omega = {:.2} rad/s ({:.2} Hz), z = {:.4e} rad s/kg",
            a.drive_mode,
            a.modes.get(a.drive_mode - 1).map_or("", |m| m.kind.label()),
            a.omega,
            a.frequency_hz(),
            a.sensitivity
        );
        let root = root.titled(&title, ("sans-serif", 22))?;
        let panels = root.split_evenly((1, 2));
        let views = [("Plan view", 0, 1, "u1 (m)", "u2 (m)"), ("Side view", 0, 2, "u1 (m)", "u3 (m)")];
        for (panel, (name, h, v, xl, yl)) in panels.iter().zip(views) {
            let flat = |p: &Vector3<f64>| (p.dot(&axes[h]), p.dot(&axes[v]));
            let rest: Vec<(f64, f64)> = positions.iter().map(flat).collect();
            let moved: Vec<(f64, f64)> = deformed.iter().map(flat).collect();
            let all: Vec<(f64, f64)> = rest.iter().chain(&moved).copied().collect();
            let ((x0, x1), (y0, y1)) = window(&all);
            let mut chart = plane(panel, name, ((x0, x1), (y0, y1)), (xl, yl), TUBE_PANEL)?;
            chart
                .draw_series(LineSeries::new(rest.clone(), BLACK.stroke_width(2)))?
                .label("tube at rest")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
            chart
                .draw_series(LineSeries::new(moved.clone(), BLUE.stroke_width(2)))?
                .label("drive mode (real part; largest motion 0.15 x the tube's size)")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE.stroke_width(2)));
            chart.draw_series(rest.iter().map(|&p| Circle::new(p, 2, BLACK.filled())))?;
            clamps_and_sensors(&mut chart, &rest, &tube.sensors.nodes)?;
            chart.draw_series(
                tube.sensors.nodes.iter().map(|&i| {
                    EmptyElement::at(rest[i]) + Text::new(format!("node {i}"), (10, -20), ("sans-serif", 14))
                }),
            )?;
            if v == 2 {
                legend(&mut chart)?;
            }
        }
        let axis = |u: &Vector3<f64>| format!("[{:.3}, {:.3}, {:.3}]", tidy(u[0]), tidy(u[1]), tidy(u[2]));
        let note = format!(
            "view axes: u1 = {}, u2 = {}, u3 = {} ({}); the plan view looks along -u3",
            axis(&axes[0]),
            axis(&axes[1]),
            axis(&axes[2]),
            if a.planar { "the tube plane's normal" } else { "the sensor direction" }
        );
        root.draw(&Text::new(note, (20, 600), ("sans-serif", 14)))?;
        Ok(())
    })
}

/// Axis tick labels for an axis over `axis`: four decimals (or four significant digits in
/// exponent form, outside 1e-2..1e4), or as many more as tell ticks a tenth of its span apart
/// (a sweep's z over a narrow range read 7.737e-3 at every tick); `0`, never `-0`.
fn tick(axis: &std::ops::Range<f64>) -> impl Fn(&f64) -> String {
    let step = (axis.end - axis.start).abs() / 10.0;
    move |v: &f64| {
        if v.abs() <= 1e-9 * step || *v == 0.0 {
            return "0".to_string();
        }
        // Digits past those a tick step needs, at least the plain format's.
        let needed =
            |resolution: f64| if step > 0.0 { (resolution / step).log10().ceil().max(0.0) as usize } else { 0 };
        if (1e-2..1e4).contains(&v.abs()) {
            let decimals = needed(1.0).clamp(4, 15);
            format!("{v:.decimals$}").trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            let decimals = needed(v.abs()).clamp(3, 15);
            format!("{v:.decimals$e}")
        }
    }
}

/// A data range with a margin (and some width if all values are equal; 0..1 without values).
fn range(values: impl Iterator<Item = f64>) -> std::ops::Range<f64> {
    let (lo, hi) = values.fold((f64::MAX, f64::MIN), |(lo, hi), v| (lo.min(v), hi.max(v)));
    if lo > hi {
        return 0.0..1.0;
    }
    let pad = ((hi - lo) * 0.08).max(1e-9 * hi.abs().max(lo.abs()).max(1e-300));
    (lo - pad)..(hi + pad)
}

/// The analysed points of a sweep in runs between its failed points (a line is not drawn
/// across a point that has no value).
fn runs(sweep: &Sweep) -> Vec<&[SweepPoint]> {
    let points = &sweep.points;
    let mut runs = Vec::new();
    let mut start = 0;
    for k in 1..=points.len() {
        let broken = k == points.len()
            || sweep.failures.iter().any(|f| (points[k - 1].value..points[k].value).contains(&f.value));
        if broken {
            runs.push(&points[start..k]);
            start = k;
        }
    }
    runs
}

/// The paper's Figure 2 for one parameter: value panels of omega and z, and derivative panels
/// with the hand-derived derivative as a line (broken at a failed point) and the
/// central-difference slopes as crosses; SVG text.
pub fn draw_sweep(parameter: &Parameter, sweep: &Sweep) -> anyhow::Result<String> {
    let points = &sweep.points;
    let runs = runs(sweep);
    render((1100, 820), |root| {
        let root = root.titled(&format!("Sweep of {} ({})", parameter.name(), parameter.unit()), ("sans-serif", 22))?;
        let panels = root.split_evenly((2, 2));
        let unit = parameter.unit();
        // A node coordinate is swept as measured from the inlet clamp (`sweep::swept_value`).
        let from_inlet = matches!(parameter, Parameter::NodePosition { .. });
        let x_label =
            format!("{} ({unit}{})", parameter.name(), if from_inlet { ", from the inlet clamp" } else { "" });
        type Pick = fn(&SweepPoint) -> f64;
        type Slope = fn(&SweepPoint) -> Option<f64>;
        let values: [(&str, String, Pick); 2] =
            [("omega", "omega (rad/s)".to_string(), |p| p.omega), ("z", "z (rad s/kg)".to_string(), |p| p.z)];
        let rates: [(&str, String, Slope, Slope); 2] = [
            ("d omega/dp", format!("d omega/dp (rad/s/{unit})"), |p| p.d_omega, |p| p.d_omega_difference),
            ("dz/dp", format!("dz/dp (rad s/kg/{unit})"), |p| p.d_z, |p| p.d_z_difference),
        ];
        let x_range = range(points.iter().map(|p| p.value));
        for (column, ((name, label, pick), (rate_name, rate_label, rate, slope))) in
            values.iter().zip(rates).enumerate()
        {
            let window = |y: std::ops::Range<f64>| ((x_range.start, x_range.end), (y.start, y.end));
            let values = window(range(points.iter().map(pick)));
            let mut chart = plane(&panels[column], name, values, (&x_label, label), SWEEP_PANEL)?;
            for run in &runs {
                chart.draw_series(LineSeries::new(run.iter().map(|p| (p.value, pick(p))), BLUE.stroke_width(2)))?;
            }
            chart.draw_series(points.iter().map(|p| Circle::new((p.value, pick(p)), 3, BLUE.filled())))?;

            let all = points.iter().filter_map(rate).chain(points.iter().filter_map(slope));
            let mut chart =
                plane(&panels[2 + column], rate_name, window(range(all)), (&x_label, &rate_label), SWEEP_PANEL)?;
            // Broken also where a point has no rate (a repeated drive frequency).
            let pieces = runs.iter().flat_map(|run| run.split(|p| rate(p).is_none())).filter(|piece| !piece.is_empty());
            for (k, piece) in pieces.enumerate() {
                let line = chart.draw_series(LineSeries::new(
                    piece.iter().filter_map(|p| rate(p).map(|r| (p.value, r))),
                    BLUE.stroke_width(2),
                ))?;
                if k == 0 {
                    line.label("hand-derived")
                        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE.stroke_width(2)));
                }
            }
            chart
                .draw_series(
                    points.iter().filter_map(|p| slope(p).map(|s| Cross::new((p.value, s), 6, RED.stroke_width(2)))),
                )?
                .label("difference of neighbours")
                .legend(|(x, y)| Cross::new((x + 10, y), 5, RED.stroke_width(2)));
            chart.configure_series_labels().background_style(WHITE.mix(0.85)).border_style(BLACK).draw()?;
        }
        Ok(())
    })
}

/// The paper's Figure 3: the initial tube and the optimized ones side by side (plan views in the
/// first tube's plane, on one scale), clamps and sensors marked; one panel per `(title, tube)`;
/// SVG text.
pub fn draw_shapes(panels: &[(String, &Tube<f64>)]) -> anyhow::Result<String> {
    let meshes: Vec<_> = panels.iter().map(|(_, t)| t.path.mesh()).collect();
    let normal = match meshes[0].planarity() {
        coriolis::geometry::path::Planarity::Planar(n) => n,
        _ => panels[0].1.sensors.direction,
    };
    let u1 = {
        let chord = meshes[0].nodes[meshes[0].nodes.len() - 1].position - meshes[0].nodes[0].position;
        let c = chord - normal * normal.dot(&chord);
        if c.norm() > 1e-9 {
            c.normalize()
        } else {
            (Vector3::x() - normal * normal.x).normalize()
        }
    };
    let mut u2 = normal.cross(&u1);
    let origin = meshes[0].nodes[0].position;
    if meshes[0].nodes.iter().map(|n| (n.position - origin).dot(&u2)).sum::<f64>() < 0.0 {
        u2 = -u2;
    }
    let flat: Vec<Vec<(f64, f64)>> = meshes
        .iter()
        .map(|m| (0..m.nodes.len()).map(|i| (m.position(i).dot(&u1), m.position(i).dot(&u2))).collect())
        .collect();
    let all: Vec<(f64, f64)> = flat.iter().flatten().copied().collect();
    let ((x0, x1), (y0, y1)) = window(&all);
    let axis = |u: &Vector3<f64>| format!("[{:.3}, {:.3}, {:.3}]", tidy(u[0]), tidy(u[1]), tidy(u[2]));
    let (x_label, y_label) = (format!("along u1 = {} (m)", axis(&u1)), format!("along u2 = {} (m)", axis(&u2)));
    let width = 600 * u32::try_from(panels.len()).unwrap_or(1);
    render((width, 640), |root| {
        let areas = root.split_evenly((1, panels.len()));
        for (k, (area, (title, tube))) in areas.iter().zip(panels).enumerate() {
            let mut chart = plane(area, title, ((x0, x1), (y0, y1)), (&x_label, &y_label), TUBE_PANEL)?;
            chart
                .draw_series(LineSeries::new(flat[k].clone(), BLUE.stroke_width(3)))?
                .label("centreline")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE.stroke_width(3)));
            clamps_and_sensors(&mut chart, &flat[k], &tube.sensors.nodes)?;
            if k == 0 {
                legend(&mut chart)?;
            }
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::{runs, tick};

    /// Ticks a tenth of the axis apart read apart (a narrow z axis read 7.737e-3 at every tick),
    /// an ordinary axis as before (four decimals, or four digits in exponent form), 0 as `0`.
    #[test]
    fn tick_labels_tell_neighbouring_ticks_apart() {
        let narrow = tick(&(7.73695e-3..7.73709e-3));
        let labels: Vec<String> = (0..7).map(|k| narrow(&(7.73696e-3 + 2e-8 * k as f64))).collect();
        assert!(labels.windows(2).all(|w| w[0] != w[1]), "{labels:?}");
        assert_eq!(tick(&(500.0..540.0))(&520.0), "520");
        assert_eq!(tick(&(0.0..1.0))(&0.25), "0.25");
        assert_eq!(tick(&(1.0e-3..2.0e-3))(&1.5e-3), "1.500e-3");
        assert_eq!(tick(&(-1.0..1.0))(&-1e-17), "0");
        assert_eq!(tick(&(0.44..0.46))(&0.4525), "0.4525");
    }
    use coriolis::sensitivity::sweep::{Sweep, SweepFailure, SweepPoint};

    /// The line of a sweep breaks at a failed point (it was drawn straight through it) and
    /// nowhere else.
    #[test]
    fn a_sweep_line_breaks_at_a_failed_point() {
        let point = |value: f64| SweepPoint {
            factor: Some(value),
            value,
            omega: 1.0,
            d_omega: Some(0.0),
            d_omega_difference: None,
            z: 1.0,
            d_z: Some(0.0),
            d_z_difference: None,
        };
        let failed = |value: f64| SweepFailure {
            factor: Some(value),
            value,
            cause: coriolis::AnalysisError::RepeatedDriveFrequency,
        };
        let sweep = Sweep { points: [1.0, 2.0, 4.0, 5.0].map(point).to_vec(), failures: vec![failed(3.0)] };
        let lengths: Vec<usize> = runs(&sweep).iter().map(|r| r.len()).collect();
        assert_eq!(lengths, [2, 2]);
        let ends = Sweep { points: [2.0, 3.0].map(point).to_vec(), failures: vec![failed(1.0), failed(4.0)] };
        assert_eq!(runs(&ends).iter().map(|r| r.len()).collect::<Vec<_>>(), [2]);
    }
}
