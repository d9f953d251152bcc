//! PNG figures (plotters): a generic line chart on linear or log axes, and a colour map of a
//! nodal field over the quadrilateral mesh.

use super::OutputError;
use plotters::prelude::*;
use std::path::Path;

fn enc(path: &Path, e: impl std::fmt::Display) -> OutputError {
    OutputError::Encode { path: path.to_path_buf(), message: e.to_string() }
}

/// One curve of a line chart.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// Points (x, y).
    pub points: Vec<(f64, f64)>,
    /// Draw markers instead of (or as well as) a line.
    pub markers: bool,
    /// Draw the connecting line.
    pub line: bool,
}

/// Axis and title text of a chart.
#[derive(Clone, Debug)]
pub struct Axes<'a> {
    /// Title.
    pub title: &'a str,
    /// x-axis label with unit.
    pub x_label: &'a str,
    /// y-axis label with unit.
    pub y_label: &'a str,
    /// Logarithmic x axis.
    pub log_x: bool,
    /// Logarithmic y axis.
    pub log_y: bool,
}

fn range(values: impl Iterator<Item = f64>, log: bool) -> Option<(f64, f64)> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite() && (!log || *v > 0.0)) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return None;
    }
    if log {
        Some((lo / 1.5, hi * 1.5))
    } else {
        let pad = if hi > lo { 0.05 * (hi - lo) } else { 0.5 * lo.abs().max(1.0) };
        Some((lo - pad, hi + pad))
    }
}

/// Tick text: powers of ten on log axes, short decimals otherwise.
fn tick(v: f64, log: bool) -> String {
    if log {
        format!("{v:.0e}")
    } else if v != 0.0 && (v.abs() >= 1e5 || v.abs() < 1e-3) {
        format!("{v:.1e}")
    } else {
        let s = format!("{v:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

/// Draw a line chart to a PNG file. Points that cannot be drawn (non-finite, or ≤ 0 on a log
/// axis) are left out.
pub fn line_chart(path: &Path, axes: &Axes, series: &[Series]) -> Result<(), OutputError> {
    let ok =
        |p: &(f64, f64)| p.0.is_finite() && p.1.is_finite() && (!axes.log_x || p.0 > 0.0) && (!axes.log_y || p.1 > 0.0);
    let all = || series.iter().flat_map(|s| s.points.iter().copied().filter(ok));
    let (Some(xr), Some(yr)) = (range(all().map(|p| p.0), axes.log_x), range(all().map(|p| p.1), axes.log_y)) else {
        return Ok(()); // nothing to draw
    };
    let root = BitMapBackend::new(path, (1000, 650)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| enc(path, e))?;
    let mut b = ChartBuilder::on(&root);
    b.caption(axes.title, ("sans-serif", 24)).margin(15).x_label_area_size(45).y_label_area_size(80);
    macro_rules! draw {
        ($chart:expr) => {{
            let mut chart = $chart;
            let (lx, ly) = (axes.log_x, axes.log_y);
            chart
                .configure_mesh()
                .x_desc(axes.x_label)
                .y_desc(axes.y_label)
                .x_label_formatter(&|v| tick(*v, lx))
                .y_label_formatter(&|v| tick(*v, ly))
                .draw()
                .map_err(|e| enc(path, e))?;
            for (i, s) in series.iter().enumerate() {
                let color = Palette99::pick(i).to_rgba();
                let pts: Vec<(f64, f64)> = s.points.iter().copied().filter(ok).collect();
                if s.line {
                    chart
                        .draw_series(LineSeries::new(pts.clone(), color.stroke_width(2)))
                        .map_err(|e| enc(path, e))?
                        .label(s.label.clone())
                        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
                }
                if s.markers {
                    let series = chart
                        .draw_series(pts.iter().map(|&p| Circle::new(p, 4, color.filled())))
                        .map_err(|e| enc(path, e))?;
                    if !s.line {
                        series.label(s.label.clone()).legend(move |(x, y)| Circle::new((x + 10, y), 4, color.filled()));
                    }
                }
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .draw()
                .map_err(|e| enc(path, e))?;
        }};
    }
    match (axes.log_x, axes.log_y) {
        (false, false) => draw!(b.build_cartesian_2d(xr.0..xr.1, yr.0..yr.1).map_err(|e| enc(path, e))?),
        (true, false) => draw!(b.build_cartesian_2d((xr.0..xr.1).log_scale(), yr.0..yr.1).map_err(|e| enc(path, e))?),
        (false, true) => draw!(b.build_cartesian_2d(xr.0..xr.1, (yr.0..yr.1).log_scale()).map_err(|e| enc(path, e))?),
        (true, true) => {
            draw!(b.build_cartesian_2d((xr.0..xr.1).log_scale(), (yr.0..yr.1).log_scale()).map_err(|e| enc(path, e))?)
        }
    }
    root.present().map_err(|e| enc(path, e))
}

/// Colour map of a nodal value over quadrilaterals in the x–y plane (each element filled with
/// the mean of its corners), with a colour bar; symmetric about zero.
pub fn colour_map(
    path: &Path,
    title: &str,
    unit: &str,
    xy: &[(f64, f64)],
    quads: &[[usize; 4]],
    value: &[f64],
) -> Result<(), OutputError> {
    let (Some(xr), Some(yr)) = (range(xy.iter().map(|p| p.0), false), range(xy.iter().map(|p| p.1), false)) else {
        return Ok(());
    };
    let vmax = value.iter().fold(0.0f64, |m, v| if v.is_finite() { m.max(v.abs()) } else { m }).max(f64::MIN_POSITIVE);
    let aspect = (yr.1 - yr.0) / (xr.1 - xr.0);
    let width = 1200u32;
    let height = ((width as f64 * aspect) as u32 + 140).clamp(300, 1400);
    let root = BitMapBackend::new(path, (width, height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| enc(path, e))?;
    let (main, bar) = root.split_horizontally(width - 130);
    let colour = |v: f64| {
        let t = ((v / vmax + 1.0) / 2.0).clamp(0.0, 1.0);
        // Blue (−) → white (0) → red (+).
        if t < 0.5 {
            let s = t / 0.5;
            RGBColor((255.0 * s) as u8, (255.0 * s) as u8, 255)
        } else {
            let s = (1.0 - t) / 0.5;
            RGBColor(255, (255.0 * s) as u8, (255.0 * s) as u8)
        }
    };
    let mut chart = ChartBuilder::on(&main)
        .caption(title, ("sans-serif", 22))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(55)
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
        .map_err(|e| enc(path, e))?;
    chart.configure_mesh().disable_mesh().x_desc("x (mm)").y_desc("y (mm)").draw().map_err(|e| enc(path, e))?;
    chart
        .draw_series(quads.iter().map(|q| {
            let v = q.iter().map(|&n| value[n]).sum::<f64>() / 4.0;
            Polygon::new(q.iter().map(|&n| xy[n]).collect::<Vec<_>>(), colour(v).filled())
        }))
        .map_err(|e| enc(path, e))?;
    let mut cb = ChartBuilder::on(&bar)
        .margin_top(60)
        .margin_bottom(50)
        .margin_right(10)
        .y_label_area_size(70)
        .caption(unit, ("sans-serif", 16))
        .build_cartesian_2d(0.0..1.0, -vmax..vmax)
        .map_err(|e| enc(path, e))?;
    cb.configure_mesh().disable_mesh().disable_x_axis().draw().map_err(|e| enc(path, e))?;
    let steps = 100;
    cb.draw_series((0..steps).map(|i| {
        let a = -vmax + 2.0 * vmax * i as f64 / steps as f64;
        let b = -vmax + 2.0 * vmax * (i + 1) as f64 / steps as f64;
        Rectangle::new([(0.0, a), (1.0, b)], colour(0.5 * (a + b)).filled())
    }))
    .map_err(|e| enc(path, e))?;
    root.present().map_err(|e| enc(path, e))
}
