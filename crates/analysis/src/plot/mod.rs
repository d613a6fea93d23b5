//! The project's one plotting layer (every chart of the workspace is drawn here, over
//! plotters): a small multi-panel figure layer — lines with SEM error bars (solid, dashed or
//! dotted), scatter markers, marked points, histograms, vertical reference lines, a legend in
//! every panel, optional log-scaled y, written as PNG (via `image`) and SVG — used by the
//! paper's figures and the calibration landscape (microcolony-paper); and [`fit`], the figure
//! of the two-segment fit (paper Fig. 2E style) written by `analyze`.
//!
//! The run's `colony.png` is not drawn here: it is a top view of the model's cells (core types),
//! drawn by the CLI beside the run that owns them, and this crate does not depend on the model.

pub mod fit;

pub use fit::{plot_fit_png, plot_fit_svg, PlotLabels, FIGURE_SIZE};
pub use plotters::style::RGBColor;

use anyhow::{anyhow, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dash {
    Solid,
    Dashed,
    Dotted,
}

#[derive(Clone, Debug)]
pub struct Line {
    pub label: Option<String>,
    pub color: RGBColor,
    pub dash: Dash,
    /// (x, y, standard error of y).
    pub points: Vec<(f64, f64, Option<f64>)>,
    /// Draw markers at the points; `connect = false` gives a scatter.
    pub markers: bool,
    pub connect: bool,
    pub width: u32,
}

impl Line {
    pub fn new(label: impl Into<String>, color: RGBColor, dash: Dash) -> Self {
        Self {
            label: Some(label.into()),
            color,
            dash,
            points: Vec::new(),
            markers: true,
            connect: true,
            width: 2,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MarkKind {
    Cross,
    Triangle,
}

#[derive(Clone, Debug)]
pub struct Mark {
    pub x: f64,
    pub y: f64,
    pub label: Option<String>,
    pub color: RGBColor,
    pub kind: MarkKind,
}

/// Histogram: (lo, hi, count) bins.
#[derive(Clone, Debug)]
pub struct Bars {
    pub label: String,
    pub color: RGBColor,
    pub bins: Vec<(f64, f64, f64)>,
}

#[derive(Clone, Debug, Default)]
pub struct Panel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub lines: Vec<Line>,
    pub marks: Vec<Mark>,
    pub bars: Vec<Bars>,
    /// Vertical reference lines (x, legend label).
    pub vlines: Vec<(f64, String)>,
    /// Log-scaled y axis (values must be positive).
    pub log_y: bool,
    /// Same scale on both axes (positions in the plane).
    pub equal_aspect: bool,
    /// Tick labels for categorical x (x = 0, 1, 2, ...).
    pub x_categories: Option<Vec<String>>,
    /// Start the y axis at zero.
    pub y_from_zero: bool,
}

pub struct Figure {
    pub title: String,
    pub cols: usize,
    pub panels: Vec<Panel>,
    pub panel_size: (u32, u32),
}

pub const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

/// A blue-to-red gradient for an ordered parameter (t in [0, 1]).
pub fn gradient(t: f64) -> RGBColor {
    let t = t.clamp(0.0, 1.0);
    let stops = [
        (0.0, (40.0, 60.0, 170.0)),
        (0.5, (40.0, 160.0, 90.0)),
        (1.0, (200.0, 40.0, 40.0)),
    ];
    let (lo, hi) = if t <= 0.5 {
        (stops[0], stops[1])
    } else {
        (stops[1], stops[2])
    };
    let u = (t - lo.0) / (hi.0 - lo.0);
    let m = |a: f64, b: f64| (a + u * (b - a)).round() as u8;
    RGBColor(
        m(lo.1 .0, hi.1 .0),
        m(lo.1 .1, hi.1 .1),
        m(lo.1 .2, hi.1 .2),
    )
}

fn tr(log: bool, y: f64) -> f64 {
    if log {
        y.log10()
    } else {
        y
    }
}

fn range(vals: impl Iterator<Item = f64>, from_zero: bool) -> Option<(f64, f64)> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in vals.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return None;
    }
    if from_zero {
        lo = lo.min(0.0);
        hi = hi.max(0.0);
    }
    let span = hi - lo;
    let pad = if span > 0.0 {
        0.06 * span
    } else {
        0.5 * lo.abs().max(0.5)
    };
    let lo = if from_zero && lo >= 0.0 { lo } else { lo - pad };
    Some((lo, hi + pad))
}

fn de<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> anyhow::Error {
    anyhow!("{e}")
}

/// The chart of one panel: x and y as f64 (y already log10 for a log axis).
type Chart<'a, DB> = ChartContext<
    'a,
    DB,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// A range of data, (low, high).
type Span = (f64, f64);

/// The data ranges of a panel's x and y (y transformed for a log axis), padded.
fn data_ranges(p: &Panel) -> (Option<Span>, Option<Span>) {
    let log = p.log_y;
    let xs = p
        .lines
        .iter()
        .flat_map(|l| l.points.iter().map(|q| q.0))
        .chain(p.marks.iter().map(|m| m.x))
        .chain(
            p.bars
                .iter()
                .flat_map(|b| b.bins.iter().flat_map(|q| [q.0, q.1])),
        )
        .chain(p.vlines.iter().map(|v| v.0));
    let ys = p
        .lines
        .iter()
        .flat_map(|l| {
            l.points.iter().flat_map(move |q| {
                let e = q.2.unwrap_or(0.0);
                [tr(log, q.1 - e), tr(log, q.1 + e), tr(log, q.1)]
            })
        })
        .chain(p.marks.iter().map(|m| tr(log, m.y)))
        .chain(
            p.bars
                .iter()
                .flat_map(|b| b.bins.iter().flat_map(|q| [0.0, q.2])),
        );
    let xr = range(xs, false);
    let yr = range(ys, p.y_from_zero && !log);
    (xr, yr)
}

/// The axes' box from the data ranges: categories span their slots, an equal-aspect panel
/// widens the shorter side.
fn axes_box<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &Panel,
    (mut x0, mut x1): (f64, f64),
    (mut y0, mut y1): (f64, f64),
) -> (f64, f64, f64, f64) {
    if let Some(c) = &p.x_categories {
        x0 = -0.5;
        x1 = c.len() as f64 - 0.5;
    }
    if p.equal_aspect {
        let (w, h) = area.dim_in_pixel();
        let (w, h) = ((w as f64 - 80.0).max(10.0), (h as f64 - 80.0).max(10.0));
        let scale = ((x1 - x0) / w).max((y1 - y0) / h);
        let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
        x0 = cx - 0.5 * scale * w;
        x1 = cx + 0.5 * scale * w;
        y0 = cy - 0.5 * scale * h;
        y1 = cy + 0.5 * scale * h;
    }
    (x0, x1, y0, y1)
}

/// Axis labels and their number formats (category names; powers of ten on a log axis).
fn draw_mesh<DB: DrawingBackend>(chart: &mut Chart<'_, DB>, p: &Panel) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let log = p.log_y;
    let cats = p.x_categories.clone();
    let xfmt = move |v: &f64| match &cats {
        Some(c) => {
            let i = v.round();
            if (v - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < c.len() {
                c[i as usize].clone()
            } else {
                String::new()
            }
        }
        None => format!("{}", (v * 1000.0).round() / 1000.0),
    };
    let yfmt = move |v: &f64| {
        if log {
            let a = 10f64.powf(*v);
            if a >= 10.0 {
                format!("{a:.0}")
            } else if a >= 1.0 {
                format!("{a:.1}")
            } else {
                format!("{a:.3}")
            }
        } else {
            let r = (v * 1e6).round() / 1e6;
            format!("{r}")
        }
    };
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(p.x_label.as_str())
        .y_desc(p.y_label.as_str())
        .axis_desc_style(("sans-serif", 15))
        .label_style(("sans-serif", 12))
        .light_line_style(RGBColor(240, 240, 240))
        .x_label_formatter(&xfmt)
        .y_label_formatter(&yfmt);
    if let Some(c) = &p.x_categories {
        mesh.x_labels(c.len() * 2 + 1);
    }
    mesh.draw().map_err(de)?;
    Ok(())
}

/// Histograms; true when something was labelled.
fn draw_bars<DB: DrawingBackend>(chart: &mut Chart<'_, DB>, p: &Panel) -> Result<bool>
where
    DB::ErrorType: 'static,
{
    let mut labelled = false;
    for b in &p.bars {
        let fill = b.color.mix(0.35).filled();
        let edge = b.color.stroke_width(1);
        let bins = b.bins.clone();
        chart
            .draw_series(
                bins.iter()
                    .map(|&(lo, hi, c)| Rectangle::new([(lo, 0.0), (hi, c)], fill)),
            )
            .map_err(de)?
            .label(b.label.clone())
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 16, y + 5)], fill));
        chart
            .draw_series(
                bins.iter()
                    .map(|&(lo, hi, c)| Rectangle::new([(lo, 0.0), (hi, c)], edge)),
            )
            .map_err(de)?;
        labelled = true;
    }
    Ok(labelled)
}

/// Vertical reference lines over the whole height; true when something was labelled.
fn draw_vlines<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    p: &Panel,
    (y0, y1): (f64, f64),
) -> Result<bool>
where
    DB::ErrorType: 'static,
{
    let mut labelled = false;
    for (x, label) in &p.vlines {
        let style = RGBColor(110, 110, 110).stroke_width(1);
        chart
            .draw_series(DashedLineSeries::new([(*x, y0), (*x, y1)], 6, 4, style))
            .map_err(de)?
            .label(label.clone())
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 16, y)], style));
        labelled = true;
    }
    Ok(labelled)
}

/// Lines (or scatter) with their error bars; true when something was labelled.
fn draw_lines<'a, DB: DrawingBackend + 'a>(chart: &mut Chart<'a, DB>, p: &Panel) -> Result<bool>
where
    DB::ErrorType: 'static,
{
    let log = p.log_y;
    let mut labelled = false;
    for l in &p.lines {
        let style = l.color.stroke_width(l.width);
        let pts: Vec<(f64, f64)> = l
            .points
            .iter()
            .filter(|q| q.1.is_finite() && (!log || q.1 > 0.0))
            .map(|q| (q.0, tr(log, q.1)))
            .collect();
        // Error bars (±SEM): a vertical stroke with caps 8 px wide.
        let mut stems: Vec<PathElement<(f64, f64)>> = Vec::new();
        let mut caps = Vec::new();
        for &(x, y, e) in &l.points {
            let Some(e) = e else { continue };
            if !(e.is_finite() && y.is_finite()) || e <= 0.0 {
                continue;
            }
            let lo = if log { (y - e).max(y * 1e-3) } else { y - e };
            let (lo, hi) = (tr(log, lo), tr(log, y + e));
            let st = l.color.stroke_width(1);
            stems.push(PathElement::new([(x, lo), (x, hi)], st));
            for end in [lo, hi] {
                caps.push(EmptyElement::at((x, end)) + PathElement::new([(-4, 0), (4, 0)], st));
            }
        }
        chart.draw_series(stems).map_err(de)?;
        chart.draw_series(caps).map_err(de)?;
        let dash = l.dash;
        let legend_style = style;
        let legend = move |(x, y): (i32, i32)| -> DynElement<'static, DB, (i32, i32)> {
            match dash {
                Dash::Solid => PathElement::new([(x, y), (x + 20, y)], legend_style).into_dyn(),
                Dash::Dashed => PathElement::new([(x, y), (x + 7, y)], legend_style).into_dyn(),
                Dash::Dotted => Circle::new((x + 8, y), 2, legend_style.filled()).into_dyn(),
            }
        };
        let ann = if l.connect {
            match l.dash {
                Dash::Solid => chart
                    .draw_series(LineSeries::new(pts.clone(), style))
                    .map_err(de)?,
                Dash::Dashed => chart
                    .draw_series(DashedLineSeries::new(pts.clone(), 9, 6, style))
                    .map_err(de)?,
                Dash::Dotted => chart
                    .draw_series(DashedLineSeries::new(pts.clone(), 2, 5, style))
                    .map_err(de)?,
            }
        } else {
            let c = l.color;
            chart
                .draw_series(pts.iter().map(|&q| Circle::new(q, 3, c.mix(0.8).filled())))
                .map_err(de)?
        };
        if let Some(label) = &l.label {
            if l.connect {
                ann.label(label.clone()).legend(legend);
            } else {
                let c = l.color;
                ann.label(label.clone())
                    .legend(move |(x, y)| Circle::new((x + 8, y), 3, c.filled()));
            }
            labelled = true;
        }
        if l.markers && l.connect {
            let c = l.color;
            chart
                .draw_series(pts.iter().map(|&q| Circle::new(q, 3, c.filled())))
                .map_err(de)?;
        }
    }
    Ok(labelled)
}

/// Marked points; true when something was labelled.
fn draw_marks<'a, DB: DrawingBackend + 'a>(chart: &mut Chart<'a, DB>, p: &Panel) -> Result<bool>
where
    DB::ErrorType: 'static,
{
    let log = p.log_y;
    let mut labelled = false;
    for m in &p.marks {
        let style = m.color.stroke_width(3);
        let pos = (m.x, tr(log, m.y));
        let ann = match m.kind {
            MarkKind::Cross => chart.draw_series([Cross::new(pos, 8, style)]).map_err(de)?,
            MarkKind::Triangle => chart
                .draw_series([TriangleMarker::new(pos, 8, m.color.filled())])
                .map_err(de)?,
        };
        if let Some(label) = &m.label {
            let (kind, c) = (m.kind, m.color);
            ann.label(label.clone())
                .legend(move |(x, y)| -> DynElement<'static, DB, (i32, i32)> {
                    match kind {
                        MarkKind::Cross => Cross::new((x + 8, y), 6, c.stroke_width(2)).into_dyn(),
                        MarkKind::Triangle => {
                            TriangleMarker::new((x + 8, y), 6, c.filled()).into_dyn()
                        }
                    }
                });
            labelled = true;
        }
    }
    Ok(labelled)
}

fn draw_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &Panel) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let (Some(xr), Some(yr)) = data_ranges(p) else {
        area.fill(&WHITE).map_err(de)?;
        area.draw(&Text::new(
            format!("{}: no data", p.title),
            (20, 30),
            ("sans-serif", 18).into_font(),
        ))
        .map_err(de)?;
        return Ok(());
    };
    let (x0, x1, y0, y1) = axes_box(area, p, xr, yr);
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(42)
        .y_label_area_size(62)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(de)?;
    draw_mesh(&mut chart, p)?;
    // In this order: bars under reference lines under lines under marks.
    let mut labelled = draw_bars(&mut chart, p)?;
    labelled |= draw_vlines(&mut chart, p, (y0, y1))?;
    labelled |= draw_lines(&mut chart, p)?;
    labelled |= draw_marks(&mut chart, p)?;
    if labelled {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(160, 160, 160))
            .label_font(("sans-serif", 12))
            .draw()
            .map_err(de)?;
    }
    Ok(())
}

impl Figure {
    fn size(&self) -> (u32, u32) {
        let cols = self.cols.max(1);
        let rows = self.panels.len().div_ceil(cols).max(1);
        (
            self.panel_size.0 * cols as u32,
            self.panel_size.1 * rows as u32 + 40,
        )
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE).map_err(de)?;
        let (title, body) = root.split_vertically(40);
        title
            .draw(&Text::new(
                self.title.clone(),
                (12, 10),
                ("sans-serif", 20).into_font(),
            ))
            .map_err(de)?;
        let cols = self.cols.max(1);
        let rows = self.panels.len().div_ceil(cols).max(1);
        let areas = body.split_evenly((rows, cols));
        for (p, a) in self.panels.iter().zip(areas.iter()) {
            draw_panel(a, p)?;
        }
        Ok(())
    }

    /// Writes `<stem>.png` and `<stem>.svg`; returns both paths.
    pub fn save(&self, stem: &Path) -> Result<Vec<PathBuf>> {
        let (w, h) = self.size();
        let png = stem.with_extension("png");
        let svg = stem.with_extension("svg");
        let mut buffer = vec![0u8; (w * h * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut buffer, (w, h)).into_drawing_area();
            self.draw(&root)?;
            root.present().map_err(de)?;
        }
        let img = image::RgbImage::from_raw(w, h, buffer)
            .ok_or_else(|| anyhow!("the figure buffer has the wrong size"))?;
        img.save(&png)
            .map_err(|e| anyhow!("could not write {}: {e}", png.display()))?;
        {
            let root = SVGBackend::new(&svg, (w, h)).into_drawing_area();
            self.draw(&root)?;
            root.present()
                .map_err(|e| anyhow!("could not write {}: {e}", svg.display()))?;
        }
        Ok(vec![png, svg])
    }
}
