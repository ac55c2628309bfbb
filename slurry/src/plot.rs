//! The plots of a run and of a sweep (plotters), each written as PNG and SVG: the
//! simulated relative viscosity with its error bars beside the main empirical curves
//! (Fig. 5 style), the coordination number distributions as bars (Fig. 7 style), a run's
//! time series with its averaging window, and the bench's Pareto fronts. Legends sit in a
//! panel beside the data, never over it.

use std::path::Path;
use std::sync::Once;

use crate::empirical::MODELS;
use plotters::coord::Shift;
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
    /// The run carries caveats (`physics.caveats` of its summary).
    pub caveats: bool,
    /// Its series (an index into [`ViscosityPlot::series`]).
    pub series: usize,
    /// With seed ensembles, each seed's value (the point is their mean); empty otherwise.
    pub members: Vec<f64>,
}

/// The empirical curves drawn against φ (the rest are columns of `sweep.csv`).
const MAIN_MODELS: [&str; 3] = [
    "Einstein",
    "Mori-Ototake (0.57, paper)",
    "Krieger-Dougherty (0.64)",
];

/// Size of every plot, pixels: the data on the left, the legend panel on the right.
const SIZE: (u32, u32) = (1200, 700);
/// Width of the data part, pixels.
const DATA_WIDTH: u32 = 860;

static FONT: Once = Once::new();

/// The series colours (tab10's first six, then black).
const PALETTE: [RGBColor; 7] = [
    RGBColor(214, 39, 40),
    RGBColor(31, 119, 180),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
    RGBColor(0, 0, 0),
];
/// The simulation's colour.
const SIM: RGBColor = RGBColor(214, 39, 40);
/// The colour that marks a point whose run carries caveats.
const CAVEAT: RGBColor = RGBColor(255, 127, 14);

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

/// How a legend entry is drawn.
#[derive(Clone, Copy)]
enum Mark {
    Line(RGBColor, u32),
    Dot(RGBColor),
    Triangle(RGBColor),
    Cross(RGBColor),
    Band(RGBColor),
    Bar(RGBColor),
}

/// A plot error as text.
fn er<E: std::error::Error + Send + Sync>(
    path: &Path,
) -> impl Fn(DrawingAreaErrorKind<E>) -> String + '_ {
    move |x| format!("plotting {}: {x}", path.display())
}

/// The legend panel: one entry per line, the mark then the text, from the top.
fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[(String, Mark)],
    path: &Path,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = er::<DB::ErrorType>(path);
    let text = ("sans-serif", 16).into_font().color(&BLACK);
    let mut y = 70;
    for (label, mark) in entries {
        let (x0, yc) = (10, y + 8);
        match *mark {
            Mark::Line(c, w) => area
                .draw(&PathElement::new(
                    vec![(x0, yc), (x0 + 28, yc)],
                    c.stroke_width(w),
                ))
                .map_err(&e)?,
            Mark::Dot(c) => area
                .draw(&Circle::new((x0 + 14, yc), 5, c.stroke_width(2)))
                .map_err(&e)?,
            Mark::Triangle(c) => area
                .draw(&TriangleMarker::new((x0 + 14, yc), 6, c.stroke_width(1)))
                .map_err(&e)?,
            Mark::Cross(c) => area
                .draw(&Cross::new((x0 + 14, yc), 6, c.stroke_width(2)))
                .map_err(&e)?,
            Mark::Band(c) => area
                .draw(&Rectangle::new(
                    [(x0, yc - 7), (x0 + 28, yc + 7)],
                    c.mix(0.25).filled(),
                ))
                .map_err(&e)?,
            Mark::Bar(c) => area
                .draw(&Rectangle::new(
                    [(x0 + 6, yc - 7), (x0 + 22, yc + 7)],
                    c.filled(),
                ))
                .map_err(&e)?,
        }
        // Long labels wrap at the panel's width.
        let mut line = String::new();
        let mut lines = Vec::new();
        for word in label.split(' ') {
            if line.chars().count() + word.chars().count() > 34 && !line.is_empty() {
                lines.push(std::mem::take(&mut line));
            }
            if !line.is_empty() {
                line.push(' ');
            }
            line.push_str(word);
        }
        lines.push(line);
        for (i, l) in lines.iter().enumerate() {
            area.draw(&Text::new(
                l.clone(),
                (x0 + 40, y + 20 * i as i32),
                text.clone(),
            ))
            .map_err(&e)?;
        }
        y += 20 * lines.len() as i32 + 10;
    }
    Ok(())
}

/// Draws `draw` onto a PNG at `path` and an SVG beside it (same name, `.svg`).
fn png_and_svg(
    path: &Path,
    draw_png: impl FnOnce(&DrawingArea<BitMapBackend<'_>, Shift>) -> Result<(), String>,
    draw_svg: impl FnOnce(&DrawingArea<SVGBackend<'_>, Shift>) -> Result<(), String>,
) -> Result<(), String> {
    font();
    {
        let root = BitMapBackend::new(path, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(er(path))?;
        draw_png(&root)?;
        root.present().map_err(er(path))?;
    }
    let svg = path.with_extension("svg");
    let root = SVGBackend::new(&svg, SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(er(&svg))?;
    draw_svg(&root)?;
    root.present().map_err(er(&svg))?;
    Ok(())
}

/// What a viscosity plot shows.
pub struct ViscosityPlot<'a> {
    /// The title: the quantity and the conditions the runs share.
    pub title: String,
    /// The abscissa's description.
    pub x_label: String,
    /// The simulated points.
    pub points: &'a [Point],
    /// The abscissa is φ: the main empirical curves are drawn over it.
    pub phi_axis: bool,
    /// Horizontal reference lines (label, η_r): the models at the sweep's φ.
    pub reference: &'a [(String, f64)],
    /// The abscissa is log10 of the value.
    pub log_x: bool,
    /// The name of each series of points (one empty name: a single series).
    pub series: &'a [String],
}

/// A tick label of the abscissa: scientific where the values are small or large (a
/// particle diameter in metres), else up to three decimals without trailing zeros.
fn tick_label(x: f64) -> String {
    let a = x.abs();
    if a != 0.0 && !(1e-3..1e5).contains(&a) {
        format!("{x:.2e}")
    } else {
        let t = format!("{x:.3}");
        let t = t.trim_end_matches('0').trim_end_matches('.');
        if t == "-0" { "0".into() } else { t.into() }
    }
}

/// η_r against the varied value, as PNG at `path` and SVG beside it.
pub fn viscosity_plot(path: &Path, p: &ViscosityPlot<'_>) -> Result<(), String> {
    png_and_svg(
        path,
        |r| draw_viscosity(r, p, path),
        |r| draw_viscosity(r, p, path),
    )
}

fn draw_viscosity<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    p: &ViscosityPlot<'_>,
    path: &Path,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = er::<DB::ErrorType>(path);
    let tx = |x: f64| if p.log_x { x.log10() } else { x };
    let (mut x0, mut x1) =
        finite_range(p.points.iter().map(|q| tx(q.x))).ok_or("no finite point to plot")?;
    if p.phi_axis {
        x0 = 0.0;
        x1 = x1.max(0.05) * 1.15;
    } else {
        let pad = if x1 > x0 { 0.08 * (x1 - x0) } else { 0.5 };
        x0 -= pad;
        x1 += pad;
    }
    let models: Vec<_> = MODELS
        .iter()
        .filter(|m| MAIN_MODELS.contains(&m.name))
        .collect();
    let curve_at = |f: fn(f64) -> f64, n: usize| -> Vec<(f64, f64)> {
        (0..=n)
            .map(|i| x0 + (x1 - x0) * i as f64 / n as f64)
            .map(|x| (x, f(x)))
            .filter(|(_, y)| y.is_finite())
            .collect()
    };
    let mut ys: Vec<f64> = p
        .points
        .iter()
        .flat_map(|q| [q.y - q.err, q.y + q.err, q.y_stresslet])
        .collect();
    ys.extend(p.reference.iter().map(|r| r.1));
    if p.phi_axis {
        // The curves may diverge near their packing limits: the data decide the range,
        // the curves are clipped to it with a margin.
        let (_, top) = finite_range(ys.iter().copied()).unwrap_or((1.0, 2.0));
        for m in &models {
            ys.extend(
                curve_at(m.eval, 50)
                    .iter()
                    .map(|q| q.1)
                    .filter(|y| *y <= 1.5 * top),
            );
        }
    }
    ys.push(1.0);
    let (y0, y1) = finite_range(ys.into_iter()).ok_or("no finite value to plot")?;
    let (y0, y1) = (y0.min(1.0) - 0.05, y1 + 0.1 * (y1 - y0).max(0.1));
    let (left, right) = root.split_horizontally(DATA_WIDTH);
    let mut chart = ChartBuilder::on(&left)
        .caption(&p.title, ("sans-serif", 22))
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(&e)?;
    let xl = if p.log_x {
        format!("log10 {}", p.x_label)
    } else {
        p.x_label.clone()
    };
    chart
        .configure_mesh()
        .x_desc(xl)
        .x_label_formatter(&|x| tick_label(*x))
        .y_desc("relative viscosity (suspension / fluid)")
        .label_style(("sans-serif", 18))
        .axis_desc_style(("sans-serif", 20))
        .draw()
        .map_err(&e)?;
    let mut legend: Vec<(String, Mark)> = Vec::new();
    let colours = &PALETTE[1..6];
    if p.phi_axis {
        for (i, m) in models.iter().enumerate() {
            let c = colours[i % colours.len()];
            let curve: Vec<(f64, f64)> = curve_at(m.eval, 200)
                .into_iter()
                .filter(|q| q.1 <= y1)
                .collect();
            chart
                .draw_series(LineSeries::new(curve, c.stroke_width(2)))
                .map_err(&e)?;
            legend.push((m.name.to_owned(), Mark::Line(c, 2)));
        }
    }
    for (i, (name, y)) in p.reference.iter().enumerate() {
        let c = colours[(i + 3) % colours.len()];
        chart
            .draw_series(LineSeries::new(vec![(x0, *y), (x1, *y)], c.stroke_width(1)))
            .map_err(&e)?;
        legend.push((name.clone(), Mark::Line(c, 1)));
    }
    let pts: Vec<&Point> = p.points.iter().filter(|q| q.y.is_finite()).collect();
    // The stresslet estimate a little to the right, so the circle does not hide it.
    let shift = 0.012 * (x1 - x0);
    chart
        .draw_series(pts.iter().filter(|q| q.y_stresslet.is_finite()).map(|q| {
            TriangleMarker::new((tx(q.x) + shift, q.y_stresslet), 6, BLACK.stroke_width(1))
        }))
        .map_err(&e)?;
    // Hollow markers with the bars over them: a bar shorter than the marker stays
    // visible inside it, and its caps show where it ends. One colour per series, the
    // simulation's red for a single one.
    let many = p.series.len() > 1;
    let colour = |series: usize| {
        if many {
            PALETTE[series % PALETTE.len()]
        } else {
            SIM
        }
    };
    chart
        .draw_series(
            pts.iter()
                .map(|q| Circle::new((tx(q.x), q.y), 6, colour(q.series).stroke_width(2))),
        )
        .map_err(&e)?;
    chart
        .draw_series(pts.iter().map(|q| {
            let err = if q.err.is_finite() { q.err } else { 0.0 };
            ErrorBar::new_vertical(
                tx(q.x),
                q.y - err,
                q.y,
                q.y + err,
                colour(q.series).stroke_width(2),
                14,
            )
        }))
        .map_err(&e)?;
    chart
        .draw_series(pts.iter().flat_map(|q| {
            q.members
                .iter()
                .filter(|m| m.is_finite())
                .map(move |m| Circle::new((tx(q.x), *m), 2, RGBColor(120, 120, 120).filled()))
        }))
        .map_err(&e)?;
    chart
        .draw_series(
            pts.iter()
                .filter(|q| q.caveats)
                .map(|q| Cross::new((tx(q.x) - shift, q.y), 5, CAVEAT.stroke_width(2))),
        )
        .map_err(&e)?;
    let smallest = pts
        .iter()
        .map(|q| q.err)
        .filter(|x| x.is_finite())
        .fold(f64::INFINITY, f64::min);
    if many {
        for (i, name) in p.series.iter().enumerate() {
            legend.push((format!("simulated, {name}"), Mark::Dot(colour(i))));
        }
    }
    legend.push((
        if smallest.is_finite() && smallest < 0.01 * (y1 - y0) {
            format!(
                "simulated, wall stress ± standard error (bars from {smallest:.1e}: the short ones inside the circle)"
            )
        } else {
            "simulated, wall stress ± standard error".to_owned()
        },
        Mark::Dot(if many { BLACK } else { SIM }),
    ));
    if let Some(q) = pts.iter().find(|q| !q.members.is_empty()) {
        legend.push((
            format!(
                "each of the {} seeds (the circle: their mean ± its standard error over the seeds)",
                q.members.len()
            ),
            Mark::Dot(RGBColor(120, 120, 120)),
        ));
    }
    if pts.iter().any(|q| q.y_stresslet.is_finite()) {
        legend.push((
            "simulated, stresslet cross-check (drawn right of its point)".into(),
            Mark::Triangle(BLACK),
        ));
    }
    if pts.iter().any(|q| q.caveats) {
        legend.push((
            "the run carries caveats (sweep.csv, caveats column)".into(),
            Mark::Cross(CAVEAT),
        ));
    }
    draw_legend(&right, &legend, path)
}

/// Fraction of particles against coordination number, as bars grouped per number, one
/// colour per run (Fig. 7), as PNG at `path` and SVG beside it.
pub fn coordination_plot(
    path: &Path,
    title: &str,
    runs: &[(String, Vec<f64>)],
) -> Result<(), String> {
    png_and_svg(
        path,
        |r| draw_coordination(r, title, runs, path),
        |r| draw_coordination(r, title, runs, path),
    )
}

fn draw_coordination<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    runs: &[(String, Vec<f64>)],
    path: &Path,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = er::<DB::ErrorType>(path);
    let kmax = runs
        .iter()
        .filter_map(|(_, d)| d.iter().rposition(|f| *f > 0.0))
        .max()
        .unwrap_or(0)
        .max(3);
    let (left, right) = root.split_horizontally(DATA_WIDTH);
    let mut chart = ChartBuilder::on(&left)
        .caption(title, ("sans-serif", 22))
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(-0.5..kmax as f64 + 0.5, 0.0..1.05)
        .map_err(&e)?;
    chart
        .configure_mesh()
        .x_desc("coordination number (neighbours within contact.coordination_gap)")
        .y_desc("fraction of particles")
        .x_labels(kmax + 2)
        .x_label_formatter(&|x| format!("{x:.0}"))
        .label_style(("sans-serif", 18))
        .axis_desc_style(("sans-serif", 20))
        .draw()
        .map_err(&e)?;
    let width = 0.8 / runs.len().max(1) as f64;
    let mut legend = Vec::new();
    for (i, (name, d)) in runs.iter().enumerate() {
        let c = PALETTE[i % PALETTE.len()];
        chart
            .draw_series((0..=kmax).map(|k| {
                let x = k as f64 - 0.4 + width * i as f64;
                let f = d.get(k).copied().unwrap_or(0.0);
                Rectangle::new([(x, 0.0), (x + width, f)], c.filled())
            }))
            .map_err(&e)?;
        legend.push((name.clone(), Mark::Bar(c)));
    }
    draw_legend(&right, &legend, path)
}

/// What a run's time series plot shows.
pub struct TimeSeriesPlot<'a> {
    /// The title.
    pub title: String,
    /// Strain of each sample.
    pub strain: &'a [f64],
    /// Instantaneous relative viscosity of each sample.
    pub eta: &'a [f64],
    /// Mean coordination number of each sample.
    pub coordination: &'a [f64],
    /// Strain where the averaging window starts.
    pub window_start: f64,
    /// The window's mean η_r and its standard error.
    pub mean: f64,
    /// Its standard error.
    pub stderr: f64,
}

/// η_r and the coordination number against strain, the averaging window shaded and its
/// mean drawn, as PNG at `path` and SVG beside it: what one looks at to judge a steady
/// state.
pub fn timeseries_plot(path: &Path, p: &TimeSeriesPlot<'_>) -> Result<(), String> {
    png_and_svg(
        path,
        |r| draw_timeseries(r, p, path),
        |r| draw_timeseries(r, p, path),
    )
}

fn draw_timeseries<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    p: &TimeSeriesPlot<'_>,
    path: &Path,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = er::<DB::ErrorType>(path);
    let (g0, g1) = finite_range(p.strain.iter().copied()).ok_or("no sample to plot")?;
    let g1 = if g1 > g0 { g1 } else { g0 + 1.0 };
    let (left, right) = root.split_horizontally(DATA_WIDTH);
    let left = left.titled(&p.title, ("sans-serif", 22)).map_err(&e)?;
    let (top, bottom) = left.split_vertically(390);
    let (y0, y1) = finite_range(p.eta.iter().copied().chain([p.mean])).unwrap_or((0.0, 2.0));
    let pad = 0.1 * (y1 - y0).max(1e-3 * y1.abs().max(1e-9));
    let mut chart = ChartBuilder::on(&top)
        .margin(15)
        .x_label_area_size(35)
        .y_label_area_size(80)
        .build_cartesian_2d(g0..g1, (y0 - pad)..(y1 + pad))
        .map_err(&e)?;
    chart
        .configure_mesh()
        .y_desc("relative viscosity")
        .label_style(("sans-serif", 16))
        .axis_desc_style(("sans-serif", 18))
        .draw()
        .map_err(&e)?;
    draw_window(&mut chart, p.window_start, g1, y0 - pad, y1 + pad, &e)?;
    let line = |y: &[f64]| -> Vec<(f64, f64)> {
        p.strain
            .iter()
            .zip(y)
            .filter(|(_, v)| v.is_finite())
            .map(|(g, v)| (*g, *v))
            .collect()
    };
    chart
        .draw_series(LineSeries::new(line(p.eta), SIM.stroke_width(1)))
        .map_err(&e)?;
    if p.mean.is_finite() {
        chart
            .draw_series(LineSeries::new(
                vec![(p.window_start, p.mean), (g1, p.mean)],
                BLACK.stroke_width(2),
            ))
            .map_err(&e)?;
    }
    let (z0, z1) = finite_range(p.coordination.iter().copied()).unwrap_or((0.0, 1.0));
    let zpad = 0.1 * (z1 - z0).max(0.5);
    let mut chart = ChartBuilder::on(&bottom)
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(80)
        .build_cartesian_2d(g0..g1, (z0 - zpad).max(0.0)..(z1 + zpad))
        .map_err(&e)?;
    chart
        .configure_mesh()
        .x_desc("strain")
        .y_desc("coordination number")
        .label_style(("sans-serif", 16))
        .axis_desc_style(("sans-serif", 18))
        .draw()
        .map_err(&e)?;
    draw_window(
        &mut chart,
        p.window_start,
        g1,
        (z0 - zpad).max(0.0),
        z1 + zpad,
        &e,
    )?;
    chart
        .draw_series(LineSeries::new(
            line(p.coordination),
            PALETTE[1].stroke_width(1),
        ))
        .map_err(&e)?;
    let legend = [
        (
            "instantaneous relative viscosity, wall stress".to_owned(),
            Mark::Line(SIM, 1),
        ),
        (
            format!("its mean over the window: {:.5} ± {:.1e}", p.mean, p.stderr),
            Mark::Line(BLACK, 2),
        ),
        ("mean coordination number".into(), Mark::Line(PALETTE[1], 1)),
        (
            format!("averaging window, from strain {:.3}", p.window_start),
            Mark::Band(PALETTE[1]),
        ),
    ];
    draw_legend(&right, &legend, path)
}

type Chart2d<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Shades the averaging window from `start` to `end` over `lo..hi`.
fn draw_window<DB: DrawingBackend>(
    chart: &mut Chart2d<'_, DB>,
    start: f64,
    end: f64,
    lo: f64,
    hi: f64,
    e: &impl Fn(DrawingAreaErrorKind<DB::ErrorType>) -> String,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    chart
        .draw_series(std::iter::once(Rectangle::new(
            [(start, lo), (end, hi)],
            PALETTE[1].mix(0.12).filled(),
        )))
        .map_err(e)?;
    Ok(())
}

/// Error against wall time, both on log axes, one colour per case; each case's Pareto front
/// (no other setting both faster and more accurate) is joined by a line. PNG at `path`
/// and SVG beside it.
pub fn pareto_plot(path: &Path, cases: &[(String, Vec<(f64, f64)>)]) -> Result<(), String> {
    png_and_svg(
        path,
        |r| draw_pareto(r, cases, path),
        |r| draw_pareto(r, cases, path),
    )
}

fn draw_pareto<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    cases: &[(String, Vec<(f64, f64)>)],
    path: &Path,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = er::<DB::ErrorType>(path);
    let all = || cases.iter().flat_map(|(_, p)| p.iter());
    let lg = |v: f64| v.max(1e-300).log10();
    let (t0, t1) = finite_range(all().map(|p| lg(p.0))).ok_or("no point to plot")?;
    let (e0, e1) = finite_range(all().map(|p| lg(p.1))).ok_or("no point to plot")?;
    let (left, right) = root.split_horizontally(DATA_WIDTH);
    let mut chart = ChartBuilder::on(&left)
        .caption("error against run time (Pareto fronts)", ("sans-serif", 22))
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d((t0 - 0.2)..(t1 + 0.2), (e0 - 0.5)..(e1 + 0.5))
        .map_err(&e)?;
    chart
        .configure_mesh()
        .x_desc("log10 wall time (s)")
        .y_desc("log10 |error| against the reference")
        .label_style(("sans-serif", 18))
        .axis_desc_style(("sans-serif", 20))
        .draw()
        .map_err(&e)?;
    let mut legend = Vec::new();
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
            .map_err(&e)?;
        chart
            .draw_series(
                pts.iter()
                    .map(|p| Circle::new((lg(p.0), lg(p.1)), 5, c.filled())),
            )
            .map_err(&e)?;
        legend.push((name.clone(), Mark::Line(c, 2)));
    }
    draw_legend(&right, &legend, path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_labels_show_metres_and_rates_alike() {
        assert_eq!(tick_label(2.7e-7), "2.70e-7");
        assert_eq!(tick_label(0.0), "0");
        assert_eq!(tick_label(0.25), "0.25");
        assert_eq!(tick_label(4.0), "4");
        assert_eq!(tick_label(-0.0001), "-1.00e-4");
        assert_eq!(tick_label(1.2e5), "1.20e5");
    }
}
