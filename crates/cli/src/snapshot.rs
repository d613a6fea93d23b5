//! colony.png: a top view of the colony at invasion, cells drawn as capsules (chains of discs)
//! shaded by height, the invading sphere ringed in red (the look of the paper's Fig. 2 C–D).

use anyhow::{anyhow, Result};
use microcolony::measure::{Invasion, SphereRow};
use microcolony::Simulation;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Height colour: dark blue on the glass to yellow at one diameter above it.
fn height_colour(gap: f64, scale: f64) -> RGBColor {
    let t = (gap / scale).clamp(0.0, 1.0);
    let stops = [
        (0.0, (40.0, 70.0, 150.0)),
        (0.5, (60.0, 170.0, 140.0)),
        (1.0, (250.0, 220.0, 40.0)),
    ];
    let (mut lo, mut hi) = (stops[0], stops[2]);
    for w in stops.windows(2) {
        if t >= w[0].0 && t <= w[1].0 {
            lo = w[0];
            hi = w[1];
        }
    }
    let u = if hi.0 > lo.0 {
        (t - lo.0) / (hi.0 - lo.0)
    } else {
        0.0
    };
    let mix = |a: f64, b: f64| (a + u * (b - a)).round() as u8;
    RGBColor(
        mix(lo.1 .0, hi.1 .0),
        mix(lo.1 .1, hi.1 .1),
        mix(lo.1 .2, hi.1 .2),
    )
}

pub fn colony_png(
    path: &Path,
    rows: &[SphereRow],
    sim: &Simulation,
    invasion: Option<&Invasion>,
) -> Result<()> {
    let a = sim.config.sphere_radius();
    let Some((cx, cy, half)) = drawable_frame(rows, a) else {
        anyhow::bail!(
            "colony.png is not drawn: the sphere positions are not finite or spread over more than {MAX_HALF_WIDTH_UM} µm (a numerical failure; cells.csv has them)"
        );
    };
    let size = 900u32;
    let (width, height) = (size + 120, size);
    let mut buffer = vec![0u8; (width * height * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buffer, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| anyhow!("{e}"))?;
        let (plot, legend) = root.split_horizontally(size);
        let title = title(sim, invasion);
        let mut chart = ChartBuilder::on(&plot)
            .caption(title, ("sans-serif", 20))
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d((cx - half)..(cx + half), (cy - half)..(cy + half))
            .map_err(|e| anyhow!("{e}"))?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("x (µm)")
            .y_desc("y (µm)")
            .draw()
            .map_err(|e| anyhow!("{e}"))?;
        // Pixels per µm, from the plotting area.
        let (w_px, _) = chart.plotting_area().dim_in_pixel();
        let ppu = w_px as f64 / (2.0 * half);
        let r_px = (a * ppu).max(1.0);
        draw_cells(&mut chart, rows, sim.config.cell.diameter, r_px, ppu)?;
        if let Some(i) = invasion {
            draw_invader(&mut chart, i, r_px)?;
        }
        draw_legend(&legend, sim.config.cell.diameter)?;
        root.present()
            .map_err(|e| anyhow!("could not draw {}: {e}", path.display()))?;
    }
    let img = image::RgbImage::from_raw(width, height, buffer)
        .ok_or_else(|| anyhow!("figure buffer has the wrong size"))?;
    img.save(path)
        .map_err(|e| anyhow!("could not write {}: {e}", path.display()))?;
    Ok(())
}

/// Half the widest view colony.png draws (µm): a colony of 10⁵ cells is ≈ 500 µm across.
/// Wider, the spheres were flung out and the figure would show nothing.
pub const MAX_HALF_WIDTH_UM: f64 = 1e4;

/// The view's centre and half width, or None when a position is not finite or the spheres
/// spread wider than [`MAX_HALF_WIDTH_UM`] (plotters would draw for ever or show nothing).
pub fn drawable_frame(rows: &[SphereRow], a: f64) -> Option<(f64, f64, f64)> {
    if rows.is_empty() {
        return None;
    }
    let (mut xmin, mut xmax, mut ymin, mut ymax) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for r in rows {
        if !(r.x.is_finite() && r.y.is_finite() && r.z.is_finite() && r.gap.is_finite()) {
            return None;
        }
        xmin = xmin.min(r.x);
        xmax = xmax.max(r.x);
        ymin = ymin.min(r.y);
        ymax = ymax.max(r.y);
    }
    let half = 0.5 * (xmax - xmin).max(ymax - ymin) + 2.0 * a + 1.0;
    (half <= MAX_HALF_WIDTH_UM).then_some((0.5 * (xmin + xmax), 0.5 * (ymin + ymax), half))
}

type Chart<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

fn title(sim: &Simulation, invasion: Option<&Invasion>) -> String {
    match invasion {
        Some(i) => format!(
            "C_a = {} %: invasion at {:.1} min, {} cells, d_inv = {:.2}",
            sim.config.agarose.concentration, i.t_inv_min, i.cells, i.d_inv
        ),
        None => format!(
            "C_a = {} %: {} cells at {:.1} min (no invasion)",
            sim.config.agarose.concentration,
            sim.state.cells(),
            sim.minutes()
        ),
    }
}

/// The cells as chains of discs (a dark outline, then the height colour), in order of mean
/// height so that raised cells are drawn on top.
fn draw_cells(
    chart: &mut Chart,
    rows: &[SphereRow],
    scale: f64,
    r_px: f64,
    ppu: f64,
) -> Result<()> {
    // Cells in order of mean height, so raised cells are drawn on top.
    let mut cells: Vec<(f64, usize, usize)> = Vec::new();
    let mut start = 0;
    for k in 1..=rows.len() {
        if k == rows.len() || rows[k].cell_id != rows[start].cell_id {
            let zmean = rows[start..k].iter().map(|r| r.gap).sum::<f64>() / (k - start) as f64;
            cells.push((zmean, start, k));
            start = k;
        }
    }
    cells.sort_by(|p, q| p.0.total_cmp(&q.0));
    for &(_, lo, hi) in &cells {
        let outline = rows[lo..hi]
            .iter()
            .map(|r| Circle::new((r.x, r.y), r_px as i32, BLACK.mix(0.8).filled()));
        chart.draw_series(outline).map_err(|e| anyhow!("{e}"))?;
        let inner = (r_px - (0.12 * ppu).max(1.0)).max(1.0) as i32;
        let fill = rows[lo..hi]
            .iter()
            .map(|r| Circle::new((r.x, r.y), inner, height_colour(r.gap, scale).filled()));
        chart.draw_series(fill).map_err(|e| anyhow!("{e}"))?;
    }
    Ok(())
}

/// The invader ringed in red, the colony centre as a red cross.
fn draw_invader(chart: &mut Chart, i: &Invasion, r_px: f64) -> Result<()> {
    let (x, y) = (i.invader.x, i.invader.y);
    chart
        .draw_series([Circle::new(
            (x, y),
            (r_px * 2.2) as i32,
            ShapeStyle::from(&RED).stroke_width(3),
        )])
        .map_err(|e| anyhow!("{e}"))?;
    chart
        .draw_series([Cross::new(
            i.centre,
            8,
            ShapeStyle::from(&RED).stroke_width(2),
        )])
        .map_err(|e| anyhow!("{e}"))?;
    Ok(())
}

/// The colour bar of the gap to the glass and the key to the red marks.
fn draw_legend(legend: &DrawingArea<BitMapBackend, Shift>, scale: f64) -> Result<()> {
    // Colour bar: gap to the glass.
    let bar_top = 80i32;
    let bar_h = 400i32;
    for k in 0..bar_h {
        let gap = scale * (1.0 - k as f64 / bar_h as f64);
        legend
            .draw(&Rectangle::new(
                [(30, bar_top + k), (60, bar_top + k + 1)],
                height_colour(gap, scale).filled(),
            ))
            .map_err(|e| anyhow!("{e}"))?;
    }
    let style = ("sans-serif", 15).into_font();
    legend
        .draw(&Text::new("gap (µm)", (20, bar_top - 30), style.clone()))
        .map_err(|e| anyhow!("{e}"))?;
    for (frac, label) in [
        (0.0, format!("{scale:.1}")),
        (0.5, format!("{:.1}", 0.5 * scale)),
        (1.0, "0".into()),
    ] {
        let y = bar_top + (frac * bar_h as f64) as i32;
        legend
            .draw(&Text::new(label, (65, y - 7), style.clone()))
            .map_err(|e| anyhow!("{e}"))?;
    }
    legend
        .draw(&Text::new(
            "red ring:",
            (10, bar_top + bar_h + 30),
            style.clone(),
        ))
        .map_err(|e| anyhow!("{e}"))?;
    legend
        .draw(&Text::new(
            "invader",
            (10, bar_top + bar_h + 48),
            style.clone(),
        ))
        .map_err(|e| anyhow!("{e}"))?;
    legend
        .draw(&Text::new("x: centre", (10, bar_top + bar_h + 72), style))
        .map_err(|e| anyhow!("{e}"))?;
    Ok(())
}
