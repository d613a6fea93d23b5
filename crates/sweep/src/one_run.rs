//! One run of a sweep in this process, and its record (also the failed record's template):
//! what the runner and the isolated child both call.

use crate::record::{self, RunRecord, Series, Status, RECORD_FORMAT};
use crate::spec::{plain, Point, RunTask};
use microcolony::measure::{Invasion, Sample};
use microcolony::{Observer, Simulation, StopReason};
use microcolony_analysis::curve::fit_growth;
use std::time::Instant;

pub(crate) fn panic_message(payload: &Box<dyn std::any::Any + Send>) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "(no message)".to_string()
    }
}

/// Collects the (time, cells, area) series.
#[derive(Default)]
struct Collector {
    series: Series,
}

impl Observer for Collector {
    fn on_sample(&mut self, _sim: &Simulation, s: &Sample) {
        let t = &mut self.series;
        if t.time_min.last().is_some_and(|&last| s.time_min <= last) {
            return;
        }
        t.time_min.push(s.time_min);
        t.cells.push(s.cells);
        t.area_um2.push(s.area_um2);
    }
}

fn params_text(point: &Point) -> Vec<(String, String)> {
    point
        .params
        .iter()
        .map(|(k, v)| (k.clone(), crate::spec::literal(v)))
        .collect()
}

/// A record of a run that did not produce results (also the template of every record).
pub fn failed_record(task: &RunTask, point: &Point, sweep: &str, message: String) -> RunRecord {
    RunRecord {
        format: RECORD_FORMAT,
        id: task.id.clone(),
        sweep: sweep.to_string(),
        point_key: point.key.clone(),
        params: params_text(point),
        variant: point.variant.clone(),
        replicate: task.replicate,
        seed: task.seed,
        config_fingerprint: task.fingerprint.clone(),
        status: Status::Failed,
        message: Some(message),
        invaded: false,
        stop_reason: None,
        invasion: None,
        t_inv_min: None,
        cells_at_invasion: None,
        area_at_invasion_um2: None,
        d_inv: None,
        density_per_um2: None,
        mean_cell_area_um2: None,
        distance_from_contact_um: None,
        doubling_time_min: None,
        fit: None,
        fit_error: None,
        final_time_min: None,
        final_cells: None,
        steps: 0,
        wall_time_s: 0.0,
        model_variant: task
            .config
            .as_ref()
            .map(record::model_variant)
            .unwrap_or_default(),
        series: Series::default(),
        config: task
            .config
            .as_ref()
            .ok()
            .and_then(|c| serde_json::to_value(c).ok()),
    }
}

/// Runs one simulation (on the calling thread's rayon pool) and builds its record.
pub fn run_one(task: &RunTask, point: &Point, sweep: &str) -> RunRecord {
    let t0 = Instant::now();
    let config = match &task.config {
        Ok(c) => c.clone(),
        Err(e) => {
            return failed_record(
                task,
                point,
                sweep,
                format!("invalid configuration for this point: {e}"),
            )
        }
    };
    let mut sim = match Simulation::new(config) {
        Ok(s) => s,
        Err(e) => {
            let mut r = failed_record(
                task,
                point,
                sweep,
                format!("invalid configuration for this point: {e}"),
            );
            r.wall_time_s = t0.elapsed().as_secs_f64();
            return r;
        }
    };
    let mut obs = Collector::default();
    let outcome = sim.run(&mut obs);
    let series = obs.series;
    let mut rec = failed_record(task, point, sweep, String::new());
    rec.status = Status::Ok;
    rec.message = None;
    rec.stop_reason = Some(record::name(&outcome.stop));
    rec.steps = outcome.steps;
    rec.final_time_min = Some(sim.minutes());
    rec.final_cells = Some(sim.state.cells());
    let inv: Option<Invasion> = outcome.invasion.clone();
    if let Some(i) = &inv {
        rec.invaded = true;
        rec.t_inv_min = Some(i.t_inv_min);
        rec.cells_at_invasion = Some(i.cells);
        rec.area_at_invasion_um2 = Some(i.area_um2);
        rec.d_inv = Some(i.d_inv);
        rec.density_per_um2 = Some(i.density_per_um2);
        rec.mean_cell_area_um2 = Some(i.mean_cell_area_um2);
        rec.distance_from_contact_um = i.distance_from_contact_um;
    }
    rec.invasion = inv;
    if outcome.stop == StopReason::NumericalFailure {
        // Never a result (an invasion is only ever detected on a state within bounds, so one
        // recorded here happened before the failure, when continuing past invasion).
        rec.status = Status::Failed;
        rec.message = Some(match &outcome.failure {
            Some(f) => format!("{} (step {})", f.message(), outcome.steps),
            None => "numerical failure".into(),
        });
    } else {
        let (fit, err) = fit_growth(&series.time_min, &series.area_um2, rec.t_inv_min, task.seed);
        rec.doubling_time_min = fit.as_ref().map(|f| f.doubling_time_min);
        rec.fit = fit;
        rec.fit_error = err;
    }
    rec.series = series;
    rec.wall_time_s = t0.elapsed().as_secs_f64();
    rec
}

/// A short description of a point for messages: `C_a=1.5, alpha=1.0`.
pub fn describe_point(point: &Point) -> String {
    if point.params.is_empty() {
        return "base".into();
    }
    point
        .params
        .iter()
        .map(|(k, v)| format!("{k}={}", plain(v)))
        .collect::<Vec<_>>()
        .join(", ")
}
