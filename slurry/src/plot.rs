//! PNG plots of a sweep (plotters): the simulated relative viscosity with its error bars
//! beside the empirical curves (Fig. 5 style), and the coordination number distributions
//! (Fig. 7 style).

use std::path::Path;
use std::sync::Once;

use crate::empirical::MODELS;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::FontStyle;

/// One simulated point.
pub struct Point {
    /// Abscissa (the varied value, or φ when φ was varied).
    pub x: f64,
    /// Relative viscosity.
    pub y: f64,
    /// Its standard error.
    pub err: f64,
    /// Stresslet estimate (NaN if none).
    pub y_stresslet: f64,
}

static FONT: Once = Once::new();

/// The series colours of the line plots (tab10's first six, then black).
const PALETTE: [RGBColor; 7] = [
    RGBColor(214, 39, 40),
    RGBColor(31, 119, 180),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
    RGBColor(0, 0, 0),
];

/// Registers the bundled DejaVu Sans (Bitstream Vera licence, `assets/`) as "sans-serif",
/// so plots render the same on a machine without fonts.
fn font() {
    FONT.call_once(|| {
        let bytes = include_bytes!("../assets/DejaVuSans.ttf");
        if plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).is_err() {
            eprintln!("slurry: the bundled font did not load; plots will lack text");
        }
    });
}

fn finite_range(v: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    v.filter(|x| x.is_finite()).fold(None, |r, x| {
        Some(r.map_or((x, x), |(a, b)| (x.min(a), x.max(b))))
    })
}

/// η_r against the varied value. With `phi_axis` the x axis is φ and the empirical curves
/// of [`MODELS`] are drawn; otherwise `reference` (label, η_r) draws horizontal lines (the
/// models at the sweep's φ). `log_x` plots against log10 of the value.
pub fn viscosity_plot(
    path: &Path,
    x_label: &str,
    points: &[Point],
    phi_axis: bool,
    reference: &[(String, f64)],
    log_x: bool,
) -> Result<(), String> {
    font();
    let tx = |x: f64| if log_x { x.log10() } else { x };
    let (mut x0, mut x1) =
        finite_range(points.iter().map(|p| tx(p.x))).ok_or("no finite point to plot")?;
    if phi_axis {
        x0 = 0.0;
        x1 = x1.max(0.05) * 1.15;
    } else {
        let pad = if x1 > x0 { 0.08 * (x1 - x0) } else { 0.5 };
        x0 -= pad;
        x1 += pad;
    }
    let curve_at = |f: fn(f64) -> f64, n: usize| -> Vec<(f64, f64)> {
        (0..=n)
            .map(|i| x0 + (x1 - x0) * i as f64 / n as f64)
            .map(|x| (x, f(x)))
            .filter(|(_, y)| y.is_finite())
            .collect()
    };
    let mut ys: Vec<f64> = points
        .iter()
        .flat_map(|p| [p.y - p.err, p.y + p.err, p.y_stresslet])
        .collect();
    ys.extend(reference.iter().map(|r| r.1));
    if phi_axis {
        ys.extend(curve_at(MODELS[3].eval, 50).iter().map(|p| p.1));
    }
    ys.push(1.0);
    let (y0, y1) = finite_range(ys.into_iter()).ok_or("no finite value to plot")?;
    let (y0, y1) = (y0.min(1.0) - 0.05, y1 + 0.1 * (y1 - y0).max(0.1));
    let root = BitMapBackend::new(path, (1000, 700)).into_drawing_area();
    let e = |x: DrawingAreaErrorKind<_>| format!("plotting {}: {x}", path.display());
    root.fill(&WHITE).map_err(e)?;
    let mut chart = ChartBuilder::on(&root)
        .caption("relative viscosity", ("sans-serif", 28))
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(e)?;
    let xl = if log_x {
        format!("log10 {x_label}")
    } else {
        x_label.to_owned()
    };
    chart
        .configure_mesh()
        .x_desc(xl)
        .y_desc("η_r = η_app / μ_f")
        .label_style(("sans-serif", 18))
        .axis_desc_style(("sans-serif", 20))
        .draw()
        .map_err(e)?;
    // The models' colours (red is the simulation's).
    let model_colours = [
        RGBColor(31, 119, 180),
        RGBColor(44, 160, 44),
        RGBColor(148, 103, 189),
        RGBColor(23, 190, 207),
        RGBColor(255, 127, 14),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(127, 127, 127),
    ];
    if phi_axis {
        for (i, m) in MODELS.iter().enumerate() {
            let c = model_colours[i % model_colours.len()];
            chart
                .draw_series(LineSeries::new(curve_at(m.eval, 200), c.stroke_width(2)))
                .map_err(e)?
                .label(m.name)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                });
        }
    }
    for (i, (name, y)) in reference.iter().enumerate() {
        let c = model_colours[i % model_colours.len()];
        let y = *y;
        chart
            .draw_series(LineSeries::new(vec![(x0, y), (x1, y)], c.stroke_width(1)))
            .map_err(e)?
            .label(name.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(1)));
    }
    let pts: Vec<&Point> = points.iter().filter(|p| p.y.is_finite()).collect();
    chart
        .draw_series(pts.iter().map(|p| {
            let err = if p.err.is_finite() { p.err } else { 0.0 };
            ErrorBar::new_vertical(tx(p.x), p.y - err, p.y, p.y + err, RED.filled(), 10)
        }))
        .map_err(e)?;
    chart
        .draw_series(
            pts.iter()
                .map(|p| Circle::new((tx(p.x), p.y), 5, RED.filled())),
        )
        .map_err(e)?
        .label("simulated (wall stress, ± standard error)")
        .legend(|(x, y)| Circle::new((x + 10, y), 5, RED.filled()));
    chart
        .draw_series(
            points
                .iter()
                .filter(|p| p.y_stresslet.is_finite())
                .map(|p| TriangleMarker::new((tx(p.x), p.y_stresslet), 6, BLACK.stroke_width(1))),
        )
        .map_err(e)?
        .label("simulated (stresslet cross-check)")
        .legend(|(x, y)| TriangleMarker::new((x + 10, y), 6, BLACK.stroke_width(1)));
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 16))
        .draw()
        .map_err(e)?;
    root.present().map_err(e)?;
    Ok(())
}

/// Fraction of particles against coordination number, one line per run (Fig. 7).
pub fn coordination_plot(path: &Path, runs: &[(String, Vec<f64>)]) -> Result<(), String> {
    let kmax = runs
        .iter()
        .filter_map(|(_, d)| d.iter().rposition(|f| *f > 0.0))
        .max()
        .unwrap_or(0)
        .max(3);
    let axes = Axes {
        caption: "coordination number distribution",
        x: -0.5..kmax as f64 + 0.5,
        y: 0.0..1.05,
        x_desc: "coordination number (neighbours within contact.coordination_gap)",
        y_desc: "fraction of particles",
    };
    framed(path, axes, |chart, e| {
        for (i, (name, d)) in runs.iter().enumerate() {
            let c = PALETTE[i % PALETTE.len()];
            let line: Vec<(f64, f64)> = (0..=kmax)
                .map(|k| (k as f64, d.get(k).copied().unwrap_or(0.0)))
                .collect();
            chart
                .draw_series(LineSeries::new(line.clone(), c.stroke_width(2)))
                .map_err(e)?
                .label(name.clone())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                });
            chart
                .draw_series(line.iter().map(|p| Circle::new(*p, 4, c.filled())))
                .map_err(e)?;
        }
        Ok(())
    })
}

/// The axes of a line plot.
struct Axes {
    caption: &'static str,
    x: std::ops::Range<f64>,
    y: std::ops::Range<f64>,
    x_desc: &'static str,
    y_desc: &'static str,
}

type Chart<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;
type PlotError = DrawingAreaErrorKind<<BitMapBackend<'static> as DrawingBackend>::ErrorType>;

/// A 1000 × 700 PNG at `path`: white background, the caption, a mesh with the axis
/// descriptions, what `draw` adds, then the legend of the labelled series.
fn framed(
    path: &Path,
    axes: Axes,
    draw: impl FnOnce(&mut Chart<'_, '_>, &dyn Fn(PlotError) -> String) -> Result<(), String>,
) -> Result<(), String> {
    font();
    let root = BitMapBackend::new(path, (1000, 700)).into_drawing_area();
    let e = |x: PlotError| format!("plotting {}: {x}", path.display());
    root.fill(&WHITE).map_err(e)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(axes.caption, ("sans-serif", 28))
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(axes.x, axes.y)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc(axes.x_desc)
        .y_desc(axes.y_desc)
        .label_style(("sans-serif", 18))
        .axis_desc_style(("sans-serif", 20))
        .draw()
        .map_err(e)?;
    draw(&mut chart, &e)?;
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 16))
        .draw()
        .map_err(e)?;
    root.present().map_err(e)?;
    Ok(())
}

/// Error against wall time, both on log axes, one colour per case; each case's Pareto front
/// (no other setting both faster and more accurate) is joined by a line.
pub fn pareto_plot(path: &Path, cases: &[(String, Vec<(f64, f64)>)]) -> Result<(), String> {
    let all = || cases.iter().flat_map(|(_, p)| p.iter());
    let lg = |v: f64| v.max(1e-300).log10();
    let (t0, t1) = finite_range(all().map(|p| lg(p.0))).ok_or("no point to plot")?;
    let (e0, e1) = finite_range(all().map(|p| lg(p.1))).ok_or("no point to plot")?;
    let axes = Axes {
        caption: "error against run time (Pareto fronts)",
        x: (t0 - 0.2)..(t1 + 0.2),
        y: (e0 - 0.5)..(e1 + 0.5),
        x_desc: "log10 wall time (s)",
        y_desc: "log10 |error| against the reference",
    };
    framed(path, axes, |chart, e| {
        for (i, (name, pts)) in cases.iter().enumerate() {
            let c = PALETTE[i % PALETTE.len()];
            let mut front: Vec<(f64, f64)> = pts
                .iter()
                .filter(|p| !pts.iter().any(|q| q.0 < p.0 && q.1 < p.1))
                .map(|p| (lg(p.0), lg(p.1)))
                .collect();
            front.sort_by(|a, b| a.0.total_cmp(&b.0));
            chart
                .draw_series(LineSeries::new(front, c.stroke_width(2)))
                .map_err(e)?
                .label(name.clone())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                });
            chart
                .draw_series(
                    pts.iter()
                        .map(|p| Circle::new((lg(p.0), lg(p.1)), 5, c.filled())),
                )
                .map_err(e)?;
        }
        Ok(())
    })
}
