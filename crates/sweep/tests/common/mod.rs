//! Helpers shared by the sweep tests (and, by path, the paper's): tiny sweeps, reading
//! points.csv, fabricated run records.
#![allow(dead_code)]

use microcolony::Config;
use microcolony_sweep::record::{RunRecord, Status};
use microcolony_sweep::{failed_record, SweepSpec};
use std::collections::BTreeSet;
use std::path::Path;
use toml::Value;

pub fn tiny_base() -> Config {
    let mut c = Config::default();
    c.run.max_minutes = 30.0;
    c.run.max_cells = 8;
    c
}

pub fn tiny_spec() -> SweepSpec {
    SweepSpec::new(
        "tiny",
        tiny_base(),
        vec![(
            "agarose.concentration".into(),
            vec![Value::Float(1.5), Value::Float(3.0)],
        )],
        2,
        7,
    )
}

pub fn ids_in(out: &Path) -> BTreeSet<String> {
    std::fs::read_dir(out.join("runs"))
        .unwrap()
        .filter_map(|e| {
            let p = e.unwrap().path();
            let name = p.file_name()?.to_string_lossy().to_string();
            name.strip_suffix(".json")
                .filter(|_| !name.starts_with('.'))
                .map(String::from)
        })
        .collect()
}

/// (params..., measure) -> row of points.csv as a map.
pub fn points_csv(out: &Path) -> Vec<std::collections::HashMap<String, String>> {
    let mut r = csv::Reader::from_path(out.join("points.csv")).unwrap();
    let headers = r.headers().unwrap().clone();
    r.records()
        .map(|row| {
            let row = row.unwrap();
            headers
                .iter()
                .zip(row.iter())
                .map(|(h, v)| (h.to_string(), v.to_string()))
                .collect()
        })
        .collect()
}

pub fn row<'a>(
    rows: &'a [std::collections::HashMap<String, String>],
    key: &str,
    value: &str,
    measure: &str,
) -> &'a std::collections::HashMap<String, String> {
    rows.iter()
        .find(|r| r[key] == value && r["measure"] == measure)
        .unwrap_or_else(|| panic!("no row {key}={value} {measure}"))
}

pub fn fabricate(
    spec: &SweepSpec,
    point: usize,
    replicate: usize,
    f: impl FnOnce(&mut RunRecord),
) -> RunRecord {
    let points = spec.points();
    let task = spec
        .tasks()
        .into_iter()
        .find(|t| t.point == point && t.replicate == replicate)
        .unwrap();
    let mut r = failed_record(&task, &points[point], &spec.name, String::new());
    r.status = Status::Ok;
    r.message = None;
    f(&mut r);
    r
}

pub fn invaded(r: &mut RunRecord, area: f64, d: f64, cells: usize, t: f64, dt: f64) {
    r.invaded = true;
    r.area_at_invasion_um2 = Some(area);
    r.d_inv = Some(d);
    r.cells_at_invasion = Some(cells);
    r.density_per_um2 = Some(cells as f64 / area);
    r.t_inv_min = Some(t);
    r.mean_cell_area_um2 = Some(4.0);
    r.doubling_time_min = Some(dt);
}

pub fn close(a: &str, b: f64) {
    let a: f64 = a
        .parse()
        .unwrap_or_else(|_| panic!("`{a}` is not a number"));
    assert!((a - b).abs() < 1e-9 * b.abs().max(1.0), "{a} != {b}");
}

/// An empty sweep folder `<dir>/fab` for fabricated records: its spec (two concentrations,
/// four replicates) written as `sweep.toml`.
pub fn fabricated_sweep(dir: &Path) -> (std::path::PathBuf, SweepSpec) {
    let out = dir.join("fab");
    std::fs::create_dir_all(out.join("runs")).unwrap();
    let spec = SweepSpec::new(
        "fab",
        Config::default(),
        vec![(
            "agarose.concentration".into(),
            vec![Value::Float(1.5), Value::Float(2.0)],
        )],
        4,
        3,
    );
    std::fs::write(out.join("sweep.toml"), spec.to_toml_string()).unwrap();
    (out, spec)
}
