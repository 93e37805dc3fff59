//! The study's charts (PNG, plotters): error against cost on log-log axes with one curve per
//! method and the Pareto front marked; stability maps (a parameter plane coloured by outcome,
//! predicted limits drawn over it); and line charts of any metric, with fitted slopes.
//!
//! Logarithmic axes are drawn as linear axes of `log10` of the values, labelled with the values.

use super::execute::RunRecord;
use super::probe::line_fit;
use super::spec::{ChartSpec, value_text};
use super::{Group, StudyResults};
use crate::plot::{plot_error, register_font, write_png};
use isomorph_core::{CoreError, Result};
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use serde::Serialize;
use std::path::Path;

/// A fitted curve.
#[derive(Clone, Debug, Serialize)]
pub struct CurveFit {
    /// The curve's label (its method).
    pub label: String,
    /// The metric on the vertical axis.
    pub y: String,
    /// Points on the curve.
    pub points: usize,
    /// Points in the fit.
    pub fitted: usize,
    /// The slope: of `ln y` against `ln x` on log-log axes (an order, a power), of `ln y`
    /// against `x` on a log-linear chart (a rate), else of `y` against `x`.
    pub slope: Option<f64>,
    /// The intercept of the same fit.
    pub intercept: Option<f64>,
}

/// What a chart found.
#[derive(Clone, Debug, Serialize)]
pub struct ChartResult {
    /// The PNG's name.
    pub file: String,
    /// The chart's kind.
    pub kind: String,
    /// Its curves' fits.
    pub curves: Vec<CurveFit>,
    /// Run indices on the Pareto front (error-cost charts): no other run is both cheaper and
    /// more accurate.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub pareto: Vec<usize>,
    /// Why the chart was not drawn (no run had what it plots): the study's results stand.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub skipped: Option<String>,
}

const COLOURS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
];

/// A value of a run by name: an axis's numeric value, else a metric.
pub fn value_of(run: &RunRecord, name: &str) -> Option<f64> {
    run.values
        .get(name)
        .and_then(serde_json::Value::as_f64)
        .or_else(|| run.metrics.get(name).copied())
        .filter(|v| v.is_finite())
}

/// A run's curve label: `name=value` of each of `keys`.
fn curve_label(run: &RunRecord, keys: &[String]) -> String {
    if keys.is_empty() {
        return "all runs".into();
    }
    keys.iter()
        .map(|k| match run.values.get(k) {
            Some(v) => format!("{k}={}", value_text(v)),
            None => format!("{k}=?"),
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// The labels of `keys` in order of first appearance, with their runs.
fn by_curve<'a>(runs: &'a [RunRecord], keys: &[String]) -> Vec<(String, Vec<&'a RunRecord>)> {
    let mut curves: Vec<(String, Vec<&RunRecord>)> = Vec::new();
    for run in runs {
        let label = curve_label(run, keys);
        match curves.iter_mut().find(|(l, _)| *l == label) {
            Some((_, list)) => list.push(run),
            None => curves.push((label, vec![run])),
        }
    }
    curves
}

fn transform(v: f64, log: bool) -> Option<f64> {
    if log { (v > 0.0).then(|| v.log10()) } else { Some(v) }
}

fn tick_text(v: f64, log: bool) -> String {
    let value = if log { 10f64.powf(v) } else { v };
    if value == 0.0 {
        "0".into()
    } else if (1e-3..1e4).contains(&value.abs()) {
        let digits = (3 - value.abs().log10().floor() as i32).clamp(0, 6) as usize;
        let text = format!("{value:.digits$}");
        if text.contains('.') { text.trim_end_matches('0').trim_end_matches('.').to_string() } else { text }
    } else {
        format!("{value:.1e}")
    }
}

/// Bounds of transformed points, padded.
fn bounds(points: impl Iterator<Item = (f64, f64)>) -> Option<((f64, f64), (f64, f64))> {
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for (x, y) in points {
        if x.is_finite() && y.is_finite() {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
    }
    if !x0.is_finite() || !y0.is_finite() {
        return None;
    }
    let pad = |a: f64, b: f64| {
        let span = if b > a { b - a } else { a.abs().max(1.0) * 0.5 };
        (a - 0.06 * span, b + 0.06 * span)
    };
    Some((pad(x0, x1), pad(y0, y1)))
}

const WIDTH: u32 = 1000;
const HEIGHT: u32 = 700;

/// A chart's drawing context: `log10` or linear coordinates on both axes.
type Chart<'a, 'b> = ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// What frames a chart: its caption, the axes' descriptions and scales, and the sizes that
/// differ between a full chart and a panel of a stability map.
struct Frame<'t> {
    title: &'t str,
    x_desc: String,
    y_desc: String,
    log_x: bool,
    log_y: bool,
    /// A panel (smaller text and margins) rather than a whole chart.
    panel: bool,
}

impl<'t> Frame<'t> {
    /// A frame whose axis descriptions say `(log)` where the axis is logarithmic.
    fn new(title: &'t str, x: &str, y: &str, log_x: bool, log_y: bool) -> Self {
        let desc = |name: &str, log: bool| if log { format!("{name} (log)") } else { name.to_string() };
        Self { title, x_desc: desc(x, log_x), y_desc: desc(y, log_y), log_x, log_y, panel: false }
    }

    fn panel(self) -> Self {
        Self { panel: true, ..self }
    }

    /// The chart on `area` over `x` and `y` (transformed coordinates), with its caption, mesh,
    /// axis descriptions and tick labels in the values' own units.
    fn draw<'a, 'b>(
        &self,
        area: &'a DrawingArea<BitMapBackend<'b>, Shift>,
        x: std::ops::Range<f64>,
        y: std::ops::Range<f64>,
    ) -> Result<Chart<'a, 'b>> {
        let (caption, margin, x_area, y_area, labels) =
            if self.panel { (17, 10, 40, 70, 13) } else { (22, 15, 50, 80, 15) };
        let mut chart = ChartBuilder::on(area)
            .caption(self.title, ("sans-serif", caption))
            .margin(margin)
            .x_label_area_size(x_area)
            .y_label_area_size(y_area)
            .build_cartesian_2d(x, y)
            .map_err(plot_error)?;
        let (log_x, log_y) = (self.log_x, self.log_y);
        let fx = |v: &f64| tick_text(*v, log_x);
        let fy = |v: &f64| tick_text(*v, log_y);
        chart
            .configure_mesh()
            .x_desc(self.x_desc.as_str())
            .y_desc(self.y_desc.as_str())
            .x_label_formatter(&fx)
            .y_label_formatter(&fy)
            .label_style(("sans-serif", labels))
            .draw()
            .map_err(plot_error)?;
        Ok(chart)
    }
}

/// The legend of `chart`'s labelled series, at `position`.
fn legend<'a, 'b: 'a>(chart: &mut Chart<'a, 'b>, position: SeriesLabelPosition, font: u32) -> Result<()> {
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", font))
        .position(position)
        .draw()
        .map_err(plot_error)
}

/// One curve of `chart`: line and points in the `k`-th colour, labelled in the legend.
fn curve<'a, 'b: 'a>(chart: &mut Chart<'a, 'b>, k: usize, label: String, data: &[(f64, f64)]) -> Result<()> {
    let colour = COLOURS[k % COLOURS.len()];
    chart
        .draw_series(LineSeries::new(data.to_vec(), colour.stroke_width(2)))
        .map_err(plot_error)?
        .label(label)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2)));
    chart.draw_series(data.iter().map(|&p| Circle::new(p, 4, colour.filled()))).map_err(plot_error)?;
    Ok(())
}

/// A `width x height` PNG at `path`, drawn by `draw` on a white canvas.
fn png(
    path: &Path,
    width: u32,
    height: u32,
    draw: impl FnOnce(&DrawingArea<BitMapBackend<'_>, Shift>) -> Result<()>,
) -> Result<()> {
    register_font();
    let mut buffer = vec![0u8; (width * height * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buffer, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_error)?;
        draw(&root)?;
        root.present().map_err(plot_error)?;
    }
    write_png(path, &buffer, width, height)
}

/// Draws every chart of `results`'s spec into `dir` and returns what each found.
pub fn draw_charts(results: &StudyResults, dir: &Path) -> Result<Vec<ChartResult>> {
    let mut out = Vec::new();
    for chart in &results.spec.charts {
        let path = dir.join(chart.file());
        let drawn = match chart {
            ChartSpec::ErrorCost { file, title, x, y, curves } => {
                let title = title.clone().unwrap_or_else(|| format!("{}: {y} against {x}", results.name));
                error_cost(&results.runs, &path, file, &title, x, y, curves)
            }
            ChartSpec::StabilityMap { file, title, x, y, panels, predicted, log_x } => {
                let y = y
                    .clone()
                    .or_else(|| results.spec.bisect.as_ref().map(|b| b.key.clone()))
                    .unwrap_or_else(|| "dt".into());
                let title = title.clone().unwrap_or_else(|| format!("{}: stability", results.name));
                stability_map(&results.runs, &results.groups, &path, file, &title, x, &y, panels, predicted, *log_x)
            }
            ChartSpec::Line { file, title, x, y, curves, log_x, log_y, fit } => {
                let title = title.clone().unwrap_or_else(|| format!("{}: {} against {x}", results.name, y.join(", ")));
                line_chart(&results.runs, &path, file, &title, x, y, curves, *log_x, *log_y, *fit)
            }
        };
        // A chart with nothing to plot (every run failed, say) is reported, not fatal: the
        // runs are the study's results.
        out.push(drawn.unwrap_or_else(|e| ChartResult {
            file: chart.file().into(),
            kind: String::new(),
            curves: Vec::new(),
            pareto: Vec::new(),
            skipped: Some(e.to_string()),
        }));
    }
    Ok(out)
}

fn fit_curve(
    points: &[(f64, f64)],
    log_x: bool,
    log_y: bool,
    window: Option<[f64; 2]>,
) -> (usize, Option<f64>, Option<f64>) {
    let chosen: Vec<(f64, f64)> = points
        .iter()
        .filter(|(_, y)| window.is_none_or(|[lo, hi]| *y >= lo && *y <= hi))
        .filter_map(|&(x, y)| Some((transform(x, log_x)?, if log_y { (y > 0.0).then(|| y.ln())? } else { y })))
        .map(|(x, y)| (if log_x { x * std::f64::consts::LN_10 } else { x }, y))
        .collect();
    if chosen.len() < 2 {
        return (chosen.len(), None, None);
    }
    let (xs, ys): (Vec<f64>, Vec<f64>) = chosen.iter().copied().unzip();
    let (slope, intercept) = line_fit(&xs, &ys);
    (chosen.len(), slope.is_finite().then_some(slope), intercept.is_finite().then_some(intercept))
}

/// Indices of the runs on the Pareto front of `(cost, error)`: sorted by cost, each strictly
/// more accurate than every cheaper one.
pub fn pareto_front(points: &[(usize, f64, f64)]) -> Vec<usize> {
    let mut sorted: Vec<&(usize, f64, f64)> = points.iter().collect();
    sorted.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.2.total_cmp(&b.2)));
    let mut best = f64::INFINITY;
    let mut front = Vec::new();
    for &&(i, _, e) in &sorted {
        if e < best {
            best = e;
            front.push(i);
        }
    }
    front
}

#[allow(clippy::too_many_arguments)]
fn error_cost(
    runs: &[RunRecord],
    path: &Path,
    file: &str,
    title: &str,
    x: &str,
    y: &str,
    keys: &[String],
) -> Result<ChartResult> {
    let curves = by_curve(runs, keys);
    let mut fits = Vec::new();
    let mut all = Vec::new();
    let mut series: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
    let mut failed: Vec<f64> = Vec::new();
    for (label, list) in &curves {
        let mut points: Vec<(f64, f64)> = Vec::new();
        for run in list {
            match (value_of(run, x), value_of(run, y)) {
                (Some(c), Some(e)) if c > 0.0 && e > 0.0 && run.outcome.is_stable() => {
                    points.push((c, e));
                    all.push((run.index, c, e));
                }
                (Some(c), _) if c > 0.0 && !run.outcome.is_stable() => failed.push(c),
                _ => {}
            }
        }
        points.sort_by(|a, b| a.0.total_cmp(&b.0));
        let (fitted, slope, intercept) = fit_curve(&points, true, true, None);
        fits.push(CurveFit { label: label.clone(), y: y.into(), points: points.len(), fitted, slope, intercept });
        series.push((label.clone(), points));
    }
    let front = pareto_front(&all);
    let front_points: Vec<(f64, f64)> = {
        let mut p: Vec<(f64, f64)> =
            all.iter().filter(|(i, _, _)| front.contains(i)).map(|&(_, c, e)| (c.log10(), e.log10())).collect();
        p.sort_by(|a, b| a.0.total_cmp(&b.0));
        p
    };
    let transformed =
        all.iter().map(|&(_, c, e)| (c.log10(), e.log10())).chain(failed.iter().map(|c| (c.log10(), f64::NAN)));
    let Some(((x0, x1), (y0, y1))) = bounds(transformed) else {
        return Err(CoreError::invalid(format!("chart {file}"), format!("runs with finite positive {x} and {y}")));
    };
    let x0 = failed.iter().fold(x0, |m, c| m.min(c.log10()));
    let x1 = failed.iter().fold(x1, |m, c| m.max(c.log10()));
    png(path, WIDTH, HEIGHT, |root| {
        let mut chart = Frame::new(title, x, y, true, true).draw(root, x0..x1, y0..y1)?;
        chart
            .draw_series(std::iter::once(PathElement::new(front_points.clone(), BLACK.mix(0.35).stroke_width(8))))
            .map_err(plot_error)?
            .label("Pareto front")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.mix(0.35).stroke_width(8)));
        for (k, (label, points)) in series.iter().enumerate() {
            let data: Vec<(f64, f64)> = points.iter().map(|(c, e)| (c.log10(), e.log10())).collect();
            let slope = fits[k].slope.map(|s| format!(" (slope {s:.2})")).unwrap_or_default();
            curve(&mut chart, k, format!("{label}{slope}"), &data)?;
        }
        if !failed.is_empty() {
            let top = y1 - 0.02 * (y1 - y0);
            chart
                .draw_series(failed.iter().map(|c| Cross::new((c.log10(), top), 6, RED.stroke_width(2))))
                .map_err(plot_error)?
                .label("unstable or failed (at its cost)")
                .legend(|(x, y)| Cross::new((x + 10, y), 5, RED.stroke_width(2)));
        }
        chart
            .draw_series(front_points.iter().map(|&p| Circle::new(p, 8, BLACK.stroke_width(2))))
            .map_err(plot_error)?;
        legend(&mut chart, SeriesLabelPosition::UpperRight, 14)
    })?;
    Ok(ChartResult { file: file.into(), kind: "error-cost".into(), curves: fits, pareto: front, skipped: None })
}

#[allow(clippy::too_many_arguments)]
fn stability_map(
    runs: &[RunRecord],
    groups: &[Group],
    path: &Path,
    file: &str,
    title: &str,
    x: &str,
    y: &str,
    panels: &[String],
    predicted: &[String],
    log_x: bool,
) -> Result<ChartResult> {
    let split = by_curve(runs, panels);
    let count = split.len().max(1);
    let cols = if count > 1 { 2 } else { 1 };
    let rows = count.div_ceil(cols);
    let height = (HEIGHT / 2).max(420) * rows as u32 + 60;
    let mut fits = Vec::new();
    png(path, WIDTH, height, |root| {
        let root = root.titled(title, ("sans-serif", 22)).map_err(plot_error)?;
        let areas = root.split_evenly((rows, cols));
        for ((label, list), area) in split.iter().zip(areas) {
            let point = |r: &RunRecord| Some((transform(value_of(r, x)?, log_x)?, value_of(r, y)?.log10()));
            let mut lines: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
            for name in predicted {
                let mut pts: Vec<(f64, f64)> = Vec::new();
                for r in list {
                    if let (Some(px), Some(py)) = (value_of(r, x).and_then(|v| transform(v, log_x)), value_of(r, name))
                        && py > 0.0
                        && !pts.iter().any(|p| (p.0 - px).abs() < 1e-12)
                    {
                        pts.push((px, py.log10()));
                    }
                }
                pts.sort_by(|a, b| a.0.total_cmp(&b.0));
                lines.push((name.clone(), pts));
            }
            let mut measured: Vec<(f64, f64)> = groups
                .iter()
                .filter(|g| g.trials.first().is_some_and(|&t| list.iter().any(|r| r.index == t)))
                .filter_map(|g| {
                    let gx = g
                        .values
                        .get(x)
                        .and_then(serde_json::Value::as_f64)
                        .or_else(|| g.metrics.get(x).copied())
                        .and_then(|v| transform(v, log_x))?;
                    Some((gx, g.largest_stable?.log10()))
                })
                .collect();
            measured.sort_by(|a, b| a.0.total_cmp(&b.0));
            let (fitted, slope, intercept) = fit_curve(
                &measured
                    .iter()
                    .map(|&(a, b)| (if log_x { 10f64.powf(a) } else { a }, 10f64.powf(b)))
                    .collect::<Vec<_>>(),
                log_x,
                true,
                None,
            );
            fits.push(CurveFit {
                label: label.clone(),
                y: format!("largest stable {y}"),
                points: measured.len(),
                fitted,
                slope,
                intercept,
            });
            let all = list.iter().filter_map(|r| point(r)).chain(lines.iter().flat_map(|l| l.1.iter().copied()));
            let Some(((x0, x1), (y0, y1))) = bounds(all) else { continue };
            let mut chart = Frame::new(label, x, y, log_x, true).panel().draw(&area, x0..x1, y0..y1)?;
            let stable: Vec<(f64, f64)> =
                list.iter().filter(|r| r.outcome.is_stable()).filter_map(|r| point(r)).collect();
            let unstable: Vec<(f64, f64)> =
                list.iter().filter(|r| !r.outcome.is_stable()).filter_map(|r| point(r)).collect();
            chart
                .draw_series(stable.iter().map(|&p| Circle::new(p, 4, GREEN.filled())))
                .map_err(plot_error)?
                .label("stable run")
                .legend(|(x, y)| Circle::new((x + 10, y), 4, GREEN.filled()));
            chart
                .draw_series(unstable.iter().map(|&p| Cross::new(p, 5, RED.stroke_width(2))))
                .map_err(plot_error)?
                .label("unstable or failed run")
                .legend(|(x, y)| Cross::new((x + 10, y), 5, RED.stroke_width(2)));
            if !measured.is_empty() {
                chart
                    .draw_series(LineSeries::new(measured.clone(), BLACK.stroke_width(2)))
                    .map_err(plot_error)?
                    .label("largest stable (bisection)")
                    .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
            }
            for (k, (name, pts)) in lines.iter().enumerate() {
                let colour = COLOURS[k % COLOURS.len()];
                chart
                    .draw_series(DashedLineSeries::new(pts.clone(), 8, 5, colour.stroke_width(2)))
                    .map_err(plot_error)?
                    .label(format!("predicted: {name}"))
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2)));
            }
            legend(&mut chart, SeriesLabelPosition::LowerLeft, 12)?;
        }
        Ok(())
    })?;
    Ok(ChartResult { file: file.into(), kind: "stability-map".into(), curves: fits, pareto: Vec::new(), skipped: None })
}

#[allow(clippy::too_many_arguments)]
fn line_chart(
    runs: &[RunRecord],
    path: &Path,
    file: &str,
    title: &str,
    x: &str,
    ys: &[String],
    keys: &[String],
    log_x: bool,
    log_y: bool,
    window: Option<[f64; 2]>,
) -> Result<ChartResult> {
    let curves = by_curve(runs, keys);
    let mut series: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
    let mut fits = Vec::new();
    for y in ys {
        for (label, list) in &curves {
            let mut points: Vec<(f64, f64)> =
                list.iter().filter_map(|r| Some((value_of(r, x)?, value_of(r, y)?))).collect();
            points.sort_by(|a, b| a.0.total_cmp(&b.0));
            let (fitted, slope, intercept) = fit_curve(&points, log_x, log_y, window);
            let name = if ys.len() > 1 { format!("{y}: {label}") } else { label.clone() };
            fits.push(CurveFit { label: name.clone(), y: y.clone(), points: points.len(), fitted, slope, intercept });
            series.push((name, points));
        }
    }
    let transformed: Vec<Vec<(f64, f64)>> = series
        .iter()
        .map(|(_, pts)| pts.iter().filter_map(|&(a, b)| Some((transform(a, log_x)?, transform(b, log_y)?))).collect())
        .collect();
    let Some(((x0, x1), (y0, y1))) = bounds(transformed.iter().flatten().copied()) else {
        return Err(CoreError::invalid(format!("chart {file}"), format!("runs with finite {x} and {}", ys.join(", "))));
    };
    png(path, WIDTH, HEIGHT, |root| {
        let mut chart = Frame::new(title, x, &ys.join(", "), log_x, log_y).draw(root, x0..x1, y0..y1)?;
        // On a log axis a zero (a run that returned bit for bit, say) sits on the bottom edge.
        let zeros: Vec<(f64, String)> = series
            .iter()
            .flat_map(|(label, pts)| {
                pts.iter()
                    .filter(|p| log_y && p.1 == 0.0)
                    .filter_map(move |p| Some((transform(p.0, log_x)?, label.clone())))
            })
            .collect();
        if !zeros.is_empty() {
            let bottom = y0 + 0.015 * (y1 - y0);
            chart
                .draw_series(zeros.iter().map(|(x, _)| TriangleMarker::new((*x, bottom), 8, BLACK.filled())))
                .map_err(plot_error)?
                .label("exactly 0 (drawn on the bottom edge)")
                .legend(|(x, y)| TriangleMarker::new((x + 10, y), 6, BLACK.filled()));
        }
        for (k, ((label, _), data)) in series.iter().zip(&transformed).enumerate() {
            let slope = fits[k].slope.map(|s| format!(" (slope {s:.3})")).unwrap_or_default();
            curve(&mut chart, k, format!("{label}{slope}"), data)?;
        }
        legend(&mut chart, SeriesLabelPosition::UpperLeft, 14)
    })?;
    Ok(ChartResult { file: file.into(), kind: "line".into(), curves: fits, pareto: Vec::new(), skipped: None })
}
