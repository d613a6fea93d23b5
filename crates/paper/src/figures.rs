//! The figures of a sweep, `<out>/figures/*.png|svg`: the paper's figures for the built-in sets
//! (chosen by the sweep's `figures` field) and a generic figure for any sweep.

use anyhow::{Context, Result};
use microcolony_analysis::plot::{
    gradient, Bars, Dash, Figure, Line, Mark, MarkKind, Panel, RGBColor, PALETTE,
};
use microcolony_sweep::aggregate::{collect, stored_spec, PointStats};
use microcolony_sweep::record::{GrowthFit, RunRecord, Status};
use microcolony_sweep::spec::FigureKind;
use std::path::{Path, PathBuf};

pub const CA: &str = "agarose.concentration";
pub const ALPHA: &str = "surface_friction.alpha";
pub const LAW: &str = "surface_friction.law";
pub const SEPARATION: &str = "start.separation";

/// A short symbol for a configuration key, for legends.
pub fn short_name(key: &str) -> String {
    match key {
        CA => "C_a".into(),
        ALPHA => "α".into(),
        LAW => "k law".into(),
        SEPARATION => "s".into(),
        "cell.youngs_modulus_kpa" => "E_b".into(),
        "surface_friction.scheme" => "friction".into(),
        "surface_friction.k0" => "k0".into(),
        "agarose.radial_multiplier" => "λ_rad".into(),
        "dynamics.dt" => "dt".into(),
        "cell.sphere_mass" => "m".into(),
        other => other.to_string(),
    }
}

/// (measure, axis label, panel title).
const MEASURE_LABELS: &[(&str, &str, &str)] = &[
    ("d_inv", "d_inv (-)", "distance of invasion from the centre"),
    (
        "area_at_invasion_um2",
        "area at invasion (µm²)",
        "colony area at invasion",
    ),
    (
        "density_per_um2",
        "density (cells/µm²)",
        "mean cell density at invasion",
    ),
    (
        "cells_at_invasion",
        "cells at invasion",
        "number of cells at invasion",
    ),
    ("t_inv_min", "t_inv (min)", "time of invasion"),
    (
        "mean_cell_area_um2",
        "mean cell area (µm²)",
        "mean projected cell area at invasion",
    ),
    (
        "doubling_time_min",
        "doubling time (min)",
        "doubling time of the colony area",
    ),
    (
        "invaded_fraction",
        "fraction of runs invaded",
        "runs that invaded within the limits",
    ),
    (
        "distance_from_contact_um",
        "distance from contact point (µm)",
        "invasion distance from the contact point",
    ),
];

fn label_of(measure: &str) -> (&'static str, &'static str) {
    MEASURE_LABELS
        .iter()
        .find(|m| m.0 == measure)
        .map(|m| (m.1, m.2))
        .unwrap_or(("value", "measure"))
}

fn num(s: Option<&str>) -> Option<f64> {
    s.and_then(|v| v.parse::<f64>().ok())
}

/// Groups of points that differ only in `x_key`: (label, members sorted by x).
fn groups<'a>(points: &'a [PointStats], x_key: &str) -> Vec<(String, Vec<&'a PointStats>)> {
    let mut out: Vec<(String, Vec<&PointStats>)> = Vec::new();
    for p in points {
        let mut parts: Vec<String> = Vec::new();
        if let Some(v) = &p.variant {
            parts.push(v.clone());
        } else {
            for (k, v) in &p.params {
                if k != x_key {
                    parts.push(format!("{} = {v}", short_name(k)));
                }
            }
        }
        let label = if parts.is_empty() {
            "all runs".to_string()
        } else {
            parts.join(", ")
        };
        match out.iter_mut().find(|g| g.0 == label) {
            Some(g) => g.1.push(p),
            None => out.push((label, vec![p])),
        }
    }
    out
}

/// Style of a group in the Fig. 4 form: α < 1 and (Fig. A2) κ piecewise dashed, as in the paper;
/// colour by what remains.
fn style_of(kind: FigureKind, members: &[&PointStats]) -> (Dash, String) {
    let p = members[0];
    let alpha = num(p.param(ALPHA)).unwrap_or(1.0);
    let mut dashed = alpha < 1.0;
    if kind == FigureKind::FigA2 && p.param(LAW) == Some("piecewise") {
        dashed = true;
    }
    let colour_key: String = match &p.variant {
        Some(v) if kind == FigureKind::FigA2 => {
            if v.starts_with("Stokes") {
                "Stokes".into()
            } else {
                v.clone()
            }
        }
        Some(v) => v.clone(),
        None => p
            .params
            .iter()
            .filter(|(k, _)| k != CA && k != ALPHA)
            .map(|(k, v)| format!("{k}={v}"))
            .collect::<Vec<_>>()
            .join(","),
    };
    (if dashed { Dash::Dashed } else { Dash::Solid }, colour_key)
}

fn measure_line(
    label: String,
    colour: RGBColor,
    dash: Dash,
    members: &[&PointStats],
    x_key: &str,
    measure: &str,
) -> Line {
    let mut l = Line::new(label, colour, dash);
    let mut pts: Vec<(f64, f64, Option<f64>)> = members
        .iter()
        .filter_map(|p| {
            let x = num(p.param(x_key))?;
            let m = p.measure(measure)?;
            Some((x, m.mean?, m.sem))
        })
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    l.points = pts;
    l
}

fn ca_label() -> String {
    "agarose concentration C_a (%wt)".into()
}

/// The Fig. 4 form (also Figs. A1, A2): A d_inv, B area (with the line at 2.55 %), C density
/// against radial position, D density, E cells at invasion, F fraction of runs invaded.
fn fig4_form(kind: FigureKind, title: &str, points: &[PointStats]) -> Figure {
    let gs = groups(points, CA);
    let mut colour_keys: Vec<String> = Vec::new();
    let styled: Vec<(String, Dash, RGBColor, Vec<&PointStats>)> = gs
        .into_iter()
        .map(|(label, members)| {
            let (dash, ck) = style_of(kind, &members);
            let idx = match colour_keys.iter().position(|c| *c == ck) {
                Some(i) => i,
                None => {
                    colour_keys.push(ck);
                    colour_keys.len() - 1
                }
            };
            (label, dash, PALETTE[idx % PALETTE.len()], members)
        })
        .collect();
    let panel = |letter: &str, measure: &str| -> Panel {
        let (ylab, t) = label_of(measure);
        Panel {
            title: format!("{letter}  {t}"),
            x_label: ca_label(),
            y_label: ylab.into(),
            lines: styled
                .iter()
                .map(|(label, dash, c, m)| measure_line(label.clone(), *c, *dash, m, CA, measure))
                .collect(),
            y_from_zero: true,
            ..Panel::default()
        }
    };
    let a = panel("A", "d_inv");
    let mut b = panel("B", "area_at_invasion_um2");
    b.vlines
        .push((2.55, "C_a = 2.55 % (E_a = E_b = 375 kPa)".into()));
    // C: radial profiles, colour by C_a, dash by group.
    let cas: Vec<f64> = {
        let mut v: Vec<f64> = points.iter().filter_map(|p| num(p.param(CA))).collect();
        v.sort_by(f64::total_cmp);
        v.dedup();
        v
    };
    let mut c = Panel {
        title: "C  density against radial position".into(),
        x_label: "radial position r / √(A/π)".into(),
        y_label: "density (cells/µm²)".into(),
        y_from_zero: true,
        ..Panel::default()
    };
    let dashes = [Dash::Solid, Dash::Dashed, Dash::Dotted];
    for (gi, (glabel, _, _, members)) in styled.iter().enumerate().take(3) {
        for p in members {
            let Some(ca) = num(p.param(CA)) else { continue };
            let t = if cas.len() > 1 {
                cas.iter().position(|&v| v == ca).unwrap_or(0) as f64 / (cas.len() - 1) as f64
            } else {
                0.0
            };
            let mut l = Line::new(String::new(), gradient(t), dashes[gi]);
            l.label = if gi == 0 {
                Some(format!("C_a = {ca} %"))
            } else {
                None
            };
            l.markers = false;
            l.points = p
                .profile
                .iter()
                .filter_map(|b| Some((0.5 * (b.r_lo + b.r_hi), b.mean?, b.sem)))
                .collect();
            c.lines.push(l);
        }
        if styled.len() > 1 {
            let mut key = Line::new(glabel.clone(), RGBColor(60, 60, 60), dashes[gi]);
            key.markers = false;
            c.lines.push(key);
        }
    }
    let d = panel("D", "density_per_um2");
    let e = panel("E", "cells_at_invasion");
    let f = panel("F", "invaded_fraction");
    Figure {
        title: title.into(),
        cols: 3,
        panels: vec![a, b, c, d, e, f],
        panel_size: (560, 420),
    }
}

/// Fig. 3 B, C: invasion positions per separation, founders and contact point marked; the
/// distribution of the distance from the contact point.
fn fig3(title: &str, points: &[PointStats], recs: &[RunRecord]) -> Figure {
    let mut panels = Vec::new();
    let mut hist = Panel {
        title: "distance of invasion from the contact point".into(),
        x_label: "distance from (0, 0) (µm)".into(),
        y_label: "runs".into(),
        y_from_zero: true,
        ..Panel::default()
    };
    let all: Vec<f64> = recs
        .iter()
        .filter_map(|r| r.distance_from_contact_um)
        .collect();
    let max = all.iter().copied().fold(0.0f64, f64::max).max(1.0);
    let nb = 12usize;
    let w = (max / nb as f64 * 1.0001).max(0.1);
    for (i, p) in points.iter().enumerate() {
        let s = num(p.param(SEPARATION)).unwrap_or(0.0);
        let mine: Vec<&RunRecord> = recs
            .iter()
            .filter(|r| r.point_key == p.point_key && r.status == Status::Ok && r.invaded)
            .collect();
        let colour = PALETTE[i % PALETTE.len()];
        let mut sc = Line::new(
            format!("invasion sites ({} runs)", mine.len()),
            colour,
            Dash::Solid,
        );
        sc.connect = false;
        sc.points = mine
            .iter()
            .filter_map(|r| r.invasion.as_ref())
            .map(|inv| (inv.invader.x, inv.invader.y, None))
            .collect();
        let letter = ["B", "C", "D", "E", "F", "G"][i.min(5)];
        panels.push(Panel {
            title: format!("{letter}  founders {s} µm apart"),
            x_label: "x (µm)".into(),
            y_label: "y (µm)".into(),
            lines: vec![sc],
            marks: vec![
                Mark {
                    x: -0.5 * s,
                    y: 0.0,
                    label: Some("founders (±s/2, 0)".into()),
                    color: RGBColor(20, 20, 20),
                    kind: MarkKind::Triangle,
                },
                Mark {
                    x: 0.5 * s,
                    y: 0.0,
                    label: None,
                    color: RGBColor(20, 20, 20),
                    kind: MarkKind::Triangle,
                },
                Mark {
                    x: 0.0,
                    y: 0.0,
                    label: Some("contact point (0, 0)".into()),
                    color: RGBColor(220, 30, 30),
                    kind: MarkKind::Cross,
                },
            ],
            equal_aspect: true,
            ..Panel::default()
        });
        let mut bins = vec![0.0; nb];
        for r in &mine {
            if let Some(d) = r.distance_from_contact_um {
                bins[((d / w) as usize).min(nb - 1)] += 1.0;
            }
        }
        hist.bars.push(Bars {
            label: format!("s = {s} µm"),
            color: colour,
            bins: bins
                .iter()
                .enumerate()
                .map(|(k, &c)| (k as f64 * w, (k + 1) as f64 * w, c))
                .collect(),
        });
    }
    panels.push(hist);
    Figure {
        title: title.into(),
        cols: panels.len().min(3),
        panels,
        panel_size: (520, 480),
    }
}

/// Fig. 2 E, F: area against time (log axis) with the two-segment fits; doubling time against C_a.
fn fig2(title: &str, points: &[PointStats], recs: &[RunRecord], tau: Option<f64>) -> Figure {
    let mut e = Panel {
        title: "E  colony area against time".into(),
        x_label: "time (min)".into(),
        y_label: "colony area (µm², log scale)".into(),
        log_y: true,
        ..Panel::default()
    };
    let cas: Vec<f64> = points.iter().filter_map(|p| num(p.param(CA))).collect();
    let (lo, hi) = cas
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let mut fit_labelled = false;
    for (pi, p) in points.iter().enumerate() {
        let ca = num(p.param(CA));
        let t = match ca {
            Some(v) if hi > lo => (v - lo) / (hi - lo),
            _ => 0.0,
        };
        let colour = if ca.is_some() {
            gradient(t)
        } else {
            PALETTE[pi % PALETTE.len()]
        };
        let mine: Vec<&RunRecord> = recs
            .iter()
            .filter(|r| r.point_key == p.point_key && r.status == Status::Ok)
            .collect();
        for (k, r) in mine.iter().enumerate() {
            let mut l = Line::new(String::new(), colour, Dash::Solid);
            l.label = (k == 0).then(|| match ca {
                Some(v) => format!("C_a = {v} %"),
                None => p.point_key.clone(),
            });
            l.markers = false;
            l.width = 1;
            l.points = r
                .series
                .time_min
                .iter()
                .zip(&r.series.area_um2)
                .filter(|(_, a)| **a > 0.0)
                .map(|(&t, &a)| (t, a, None))
                .collect();
            e.lines.push(l);
        }
        // The two-segment fit of the first run that has one.
        if let Some(l) = mine
            .iter()
            .find_map(|r| {
                r.fit
                    .as_ref()
                    .filter(|f| f.method == "two_segment")
                    .map(|f| (r, f))
            })
            .and_then(|(r, f)| fit_line(r, f, !fit_labelled))
        {
            fit_labelled = true;
            e.lines.push(l);
        }
    }
    let f = fig2_doubling(points, tau, lo, hi);
    Figure {
        title: title.into(),
        cols: 2,
        panels: vec![e, f],
        panel_size: (640, 480),
    }
}

/// The two-segment fit of run `r` as a dashed line through its start, crossover and end
/// (labelled when `label`); none without a crossover.
fn fit_line(r: &RunRecord, f: &GrowthFit, label: bool) -> Option<Line> {
    let (Some(tc), Some(la), Some(b2)) =
        (f.crossover_min, f.ln_area_at_crossover, f.post_rate_per_min)
    else {
        return None;
    };
    let t0 = r.series.time_min.first().copied().unwrap_or(0.0);
    let t1 = r.series.time_min.last().copied().unwrap_or(tc);
    let a = |t: f64| {
        let b = if t <= tc { f.pre_rate_per_min } else { b2 };
        (la + b * (t - tc)).exp()
    };
    let mut l = Line::new(String::new(), RGBColor(0, 0, 0), Dash::Dashed);
    l.label = label.then(|| "two-segment fit (first run per C_a)".to_string());
    l.markers = false;
    l.points = vec![(t0, a(t0), None), (tc, a(tc), None), (t1, a(t1), None)];
    Some(l)
}

/// Fig. 2F: the doubling time against C_a, with the cell doubling time τ over [lo, hi].
fn fig2_doubling(points: &[PointStats], tau: Option<f64>, lo: f64, hi: f64) -> Panel {
    let mut f = Panel {
        title: "F  doubling time from the pre-invasion fit".into(),
        x_label: ca_label(),
        y_label: "doubling time (min)".into(),
        y_from_zero: true,
        ..Panel::default()
    };
    let members: Vec<&PointStats> = points.iter().collect();
    f.lines.push(measure_line(
        "simulation (mean ± SEM)".into(),
        PALETTE[0],
        Dash::Solid,
        &members,
        CA,
        "doubling_time_min",
    ));
    if let (Some(tau), true) = (tau, lo.is_finite()) {
        let mut l = Line::new(
            format!("cell doubling time τ = {tau} min"),
            RGBColor(120, 120, 120),
            Dash::Dotted,
        );
        l.markers = false;
        l.points = vec![(lo, tau, None), (hi.max(lo + 1e-9), tau, None)];
        f.lines.push(l);
    }
    f
}

/// Each measure against the first varied key, one line per combination of the others.
fn generic(title: &str, points: &[PointStats]) -> Figure {
    let x_key = points
        .first()
        .and_then(|p| p.params.first().map(|(k, _)| k.clone()));
    let numeric = x_key
        .as_ref()
        .map(|k| points.iter().all(|p| num(p.param(k)).is_some()))
        .unwrap_or(false);
    let (cats, x_label): (Option<Vec<String>>, String) = match (&x_key, numeric) {
        (Some(k), true) => (None, if k == CA { ca_label() } else { k.clone() }),
        (Some(k), false) => {
            let mut c: Vec<String> = Vec::new();
            for p in points {
                let v = p.param(k).unwrap_or("").to_string();
                if !c.contains(&v) {
                    c.push(v);
                }
            }
            (Some(c), k.clone())
        }
        (None, _) => {
            let c: Vec<String> = points
                .iter()
                .map(|p| p.variant.clone().unwrap_or_else(|| "base".into()))
                .collect();
            (Some(c), "point".into())
        }
    };
    let xk = x_key.clone().unwrap_or_default();
    let xpos = |p: &PointStats, i: usize| -> Option<f64> {
        match (&cats, &x_key) {
            (None, Some(k)) => num(p.param(k)),
            (Some(c), Some(k)) => c
                .iter()
                .position(|v| Some(v.as_str()) == p.param(k))
                .map(|i| i as f64),
            (Some(_), None) => Some(i as f64),
            (None, None) => None,
        }
    };
    let gs = if x_key.is_some() {
        groups(points, &xk)
    } else {
        vec![("all points".to_string(), points.iter().collect())]
    };
    let mut panels = Vec::new();
    let with_contact = points
        .iter()
        .any(|p| p.measure("distance_from_contact_um").is_some());
    for &(measure, ylab, t) in MEASURE_LABELS {
        if measure == "mean_cell_area_um2"
            || (measure == "distance_from_contact_um" && !with_contact)
        {
            continue;
        }
        let mut panel = Panel {
            title: t.to_string(),
            x_label: x_label.clone(),
            y_label: ylab.to_string(),
            x_categories: cats.clone(),
            y_from_zero: true,
            ..Panel::default()
        };
        for (gi, (label, members)) in gs.iter().enumerate() {
            let mut l = Line::new(label.clone(), PALETTE[gi % PALETTE.len()], Dash::Solid);
            let mut pts: Vec<(f64, f64, Option<f64>)> = members
                .iter()
                .filter_map(|p| {
                    let i = points.iter().position(|q| q.point_key == p.point_key)?;
                    let m = p.measure(measure)?;
                    Some((xpos(p, i)?, m.mean?, m.sem))
                })
                .collect();
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            l.points = pts;
            panel.lines.push(l);
        }
        panels.push(panel);
    }
    Figure {
        title: title.into(),
        cols: 3,
        panels,
        panel_size: (520, 400),
    }
}

/// Draws the figures of the sweep in `out` into `<out>/figures`; returns the files written.
pub fn draw_all(out: &Path) -> Result<Vec<PathBuf>> {
    let (points, recs, _) = collect(out)?;
    let spec = stored_spec(out)?;
    let (kind, name, tau) = match &spec {
        Some(s) => (
            s.figures,
            s.name.clone(),
            Some(s.base.cell.doubling_time_min),
        ),
        None => (FigureKind::Generic, "sweep".to_string(), None),
    };
    let dir = out.join("figures");
    std::fs::create_dir_all(&dir).with_context(|| format!("could not create {}", dir.display()))?;
    let n_runs = |p: &[PointStats]| p.iter().map(|q| q.ok).sum::<usize>();
    let variant = {
        let mut schemes: Vec<String> = points
            .iter()
            .filter_map(|p| {
                p.model_variant
                    .split(',')
                    .next()
                    .map(|x| x.trim().to_string())
            })
            .filter(|x| !x.is_empty())
            .collect();
        schemes.sort();
        schemes.dedup();
        if schemes.is_empty() {
            String::new()
        } else {
            format!(" [{}]", schemes.join(" / "))
        }
    };
    let mut files = Vec::new();
    let title = |what: &str| {
        format!(
            "{what}: {} points, {} runs, mean ± SEM{variant}",
            points.len(),
            n_runs(&points)
        )
    };
    match kind {
        FigureKind::Fig4 => files.extend(
            fig4_form(kind, &title("Fig. 4 (piecewise k)"), &points).save(&dir.join(&name))?,
        ),
        FigureKind::FigA1 => files.extend(
            fig4_form(kind, &title("Fig. A1 (constant and inverse k)"), &points)
                .save(&dir.join(&name))?,
        ),
        FigureKind::FigA2 => files.extend(
            fig4_form(kind, &title("Fig. A2 (radial-dominant; Stokes)"), &points)
                .save(&dir.join(&name))?,
        ),
        FigureKind::Fig3 => files.extend(
            fig3(&title("Fig. 3 B, C (colliding colonies)"), &points, &recs)
                .save(&dir.join(&name))?,
        ),
        FigureKind::Fig2 => files.extend(
            fig2(&title("Fig. 2 E, F (growth curves)"), &points, &recs, tau)
                .save(&dir.join(&name))?,
        ),
        FigureKind::Generic => {}
    }
    files.extend(
        generic(&title(&format!("sweep {name}")), &points)
            .save(&dir.join(format!("{name}-measures")))?,
    );
    Ok(files)
}
