//! Figure of the two-segment fit in the style of the paper's Fig. 2E:
//! ln(area) against time, the two fitted lines, a dashed line at the
//! crossover (with its bootstrap interval shaded), units on both axes.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::curve::CurveFit;
use crate::error::AnalysisError;

/// Figure size, px.
pub const FIGURE_SIZE: (u32, u32) = (800, 560);

/// Units shown on the axes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PlotLabels {
    /// e.g. "min".
    pub time_unit: String,
    /// e.g. "µm²"; empty when unknown.
    pub area_unit: String,
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    times: &[f64],
    areas: &[f64],
    fit: &CurveFit,
    labels: &PlotLabels,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    root.fill(&WHITE)?;
    let ln: Vec<f64> = areas.iter().map(|a| a.ln()).collect();
    let (t0, t1) = (times[0], times[times.len() - 1]);
    let (lmin, lmax) = ln
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)));
    let pad_t = 0.03 * (t1 - t0).max(1e-9);
    let pad_y = 0.08 * (lmax - lmin).max(1e-3);
    let (y0, y1) = (lmin - pad_y, lmax + pad_y);
    let tu = &labels.time_unit;
    let mut chart = ChartBuilder::on(root)
        .caption("Colony growth and invasion", ("sans-serif", 24))
        .margin(18)
        .x_label_area_size(48)
        .y_label_area_size(64)
        .build_cartesian_2d((t0 - pad_t)..(t1 + pad_t), y0..y1)?;
    chart
        .configure_mesh()
        .x_desc(format!("time ({tu})"))
        .y_desc(if labels.area_unit.is_empty() {
            "ln(area)".to_string()
        } else {
            format!("ln(area / {})", labels.area_unit)
        })
        .axis_desc_style(("sans-serif", 18))
        .label_style(("sans-serif", 14))
        .light_line_style(RGBColor(246, 246, 246))
        .draw()?;

    let tc = fit.invasion_time;
    if let (Some(lo), Some(hi)) = (fit.ci_low, fit.ci_high) {
        let band = RGBColor(120, 120, 120).mix(0.18).filled();
        chart
            .draw_series(std::iter::once(Rectangle::new([(lo, y0), (hi, y1)], band)))?
            .label(format!("95 % CI of t_c: {lo:.2} to {hi:.2} {tu}"))
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 16, y + 5)], band));
    }
    let blue = RGBColor(31, 90, 180);
    let red = RGBColor(200, 40, 40);
    chart
        .draw_series(LineSeries::new(
            [(t0, fit.predict_ln_area(t0)), (tc, fit.ln_area_at_invasion)],
            blue.stroke_width(3),
        ))?
        .label(format!(
            "before: {:.4} /{tu} (doubling {:.1} {tu})",
            fit.pre_rate, fit.doubling_time
        ))
        .legend(move |(x, y)| PathElement::new([(x, y), (x + 16, y)], blue.stroke_width(3)));
    chart
        .draw_series(LineSeries::new(
            [(tc, fit.ln_area_at_invasion), (t1, fit.predict_ln_area(t1))],
            red.stroke_width(3),
        ))?
        .label(format!("after: {:.4} /{tu}", fit.post_rate))
        .legend(move |(x, y)| PathElement::new([(x, y), (x + 16, y)], red.stroke_width(3)));
    chart
        .draw_series(
            times
                .iter()
                .zip(&ln)
                .map(|(&t, &y)| Circle::new((t, y), 3, BLACK.filled())),
        )?
        .label("data")
        .legend(|(x, y)| Circle::new((x + 8, y), 3, BLACK.filled()));
    chart
        .draw_series(DashedLineSeries::new(
            [(tc, y0), (tc, y1)],
            8,
            5,
            BLACK.stroke_width(1),
        ))?
        .label(format!("invasion t_c = {tc:.1} {tu}"))
        .legend(|(x, y)| PathElement::new([(x, y), (x + 16, y)], BLACK.stroke_width(1)));
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .label_font(("sans-serif", 14))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}

fn plot_err(path: &Path, e: impl std::fmt::Display) -> AnalysisError {
    AnalysisError::Plot {
        path: path.into(),
        message: e.to_string(),
    }
}

fn check(times: &[f64], areas: &[f64], path: &Path) -> Result<(), AnalysisError> {
    if times.is_empty() || times.len() != areas.len() {
        return Err(plot_err(path, "need equal, non-empty times and areas"));
    }
    Ok(())
}

/// Draw the fit figure as PNG (rendered into memory, then encoded).
pub fn plot_fit_png(
    path: &Path,
    times: &[f64],
    areas: &[f64],
    fit: &CurveFit,
    labels: &PlotLabels,
) -> Result<(), AnalysisError> {
    check(times, areas, path)?;
    let (w, h) = FIGURE_SIZE;
    let mut buf = vec![255u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        draw(&root, times, areas, fit, labels).map_err(|e| plot_err(path, e))?;
    }
    image::RgbImage::from_raw(w, h, buf)
        .expect("buffer sized for the figure")
        .save(path)
        .map_err(|e| plot_err(path, e))
}

/// Draw the fit figure as SVG.
pub fn plot_fit_svg(
    path: &Path,
    times: &[f64],
    areas: &[f64],
    fit: &CurveFit,
    labels: &PlotLabels,
) -> Result<(), AnalysisError> {
    check(times, areas, path)?;
    let root = SVGBackend::new(path, FIGURE_SIZE).into_drawing_area();
    draw(&root, times, areas, fit, labels).map_err(|e| plot_err(path, e))
}
