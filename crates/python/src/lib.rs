//! `microcolony._native`: the compiled half of the `microcolony` Python package (PyO3). The
//! Python half (`python/microcolony/__init__.py`) turns what this returns into numpy arrays,
//! the `Result` class and pandas frames; the stubs (`*.pyi`) document both.
//!
//! Everything here calls the libraries the command line calls: the configuration's layering and
//! validation (`Config::layered`, `Config::validate`), the run driver (`microcolony_driver::run`,
//! which makes summary.json's numbers), the sweep engine and the analysis. So a result from
//! Python equals the CLI's for the same seed and configuration, value for value.

use microcolony::config::{Config, Preset};
use microcolony::measure::{self, Sample};
use microcolony::{Control, Observer, Simulation, StopReason};
use microcolony_analysis::curve::{fit_curve, FitOptions, MIN_POINTS};
use microcolony_analysis::images::{analyze_series, analyze_to_dir, ImageOptions};
use microcolony_analysis::{Polarity, ThresholdMethod};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};
use pythonize::pythonize;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::Duration;

/// How often a long call takes the GIL back to look for Ctrl-C.
const SIGNAL_INTERVAL: Duration = Duration::from_millis(50);

fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// The command line's shortcut flags, as keyword overrides (`--agarose` is
/// `agarose.concentration`, …).
fn shortcut(key: &str) -> &str {
    match key {
        "agarose" => "agarose.concentration",
        "max_cells" => "run.max_cells",
        "max_minutes" => "run.max_minutes",
        "founders" => "start.founders",
        "separation" => "start.separation",
        other => other,
    }
}

/// A Python value as the text of a `--set key=value` (a str is passed as typed, as the CLI
/// reads it).
fn set_literal(key: &str, value: &Bound<'_, PyAny>) -> PyResult<String> {
    if let Ok(b) = value.cast::<pyo3::types::PyBool>() {
        return Ok(if b.is_true() { "true" } else { "false" }.into());
    }
    if let Ok(i) = value.cast::<pyo3::types::PyInt>() {
        return Ok(i.to_string());
    }
    if let Ok(f) = value.extract::<f64>() {
        if value.cast::<pyo3::types::PyString>().is_err() {
            // `{:?}` prints the shortest text that reads back to the same f64 (TOML accepts it).
            return Ok(if f.is_nan() {
                "nan".into()
            } else if f.is_infinite() {
                if f > 0.0 { "inf" } else { "-inf" }.into()
            } else {
                format!("{f:?}")
            });
        }
    }
    if let Ok(s) = value.extract::<String>() {
        return Ok(s);
    }
    Err(value_error(format!(
        "{key}: give a number, a bool or a string, got {}",
        value.get_type().name()?
    )))
}

fn overrides_to_sets(overrides: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<String>> {
    let mut sets = Vec::new();
    if let Some(d) = overrides {
        for (k, v) in d.iter() {
            let key: String = k.extract()?;
            let key = shortcut(&key).to_string();
            sets.push(format!("{key}={}", set_literal(&key, &v)?));
        }
    }
    Ok(sets)
}

/// A validated configuration of the model and the run.
///
/// ``Config()`` is the default preset; ``Config(preset="literal")`` MODEL.md read literally;
/// ``Config("my.toml")`` a TOML file over the preset (``toml="..."``: the same as text); keyword
/// overrides by dotted key (``**{"surface_friction.k0": 0.5}``) or the command line's shortcuts
/// (``agarose``, ``max_cells``, ``max_minutes``, ``founders``, ``separation``, ``seed``), in that
/// order: preset, file, overrides, exactly as ``microcolony run --preset --config --set``.
/// An unknown key, a wrong type or an impossible value raises ``ValueError`` with the CLI's
/// message (the key, the value and the allowed range).
#[pyclass(name = "Config", module = "microcolony", frozen, eq)]
#[derive(Clone, PartialEq)]
struct PyConfig {
    inner: Config,
}

#[pymethods]
impl PyConfig {
    #[new]
    #[pyo3(signature = (path=None, *, toml=None, preset=None, **overrides))]
    fn new(
        path: Option<PathBuf>,
        toml: Option<String>,
        preset: Option<String>,
        overrides: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let preset = preset
            .as_deref()
            .map(Preset::parse)
            .transpose()
            .map_err(value_error)?;
        let (name, text) = match (&path, toml) {
            (Some(_), Some(_)) => {
                return Err(value_error(
                    "give a TOML file (path) or TOML text (toml=), not both",
                ))
            }
            (Some(p), None) => {
                let text = std::fs::read_to_string(p).map_err(|e| {
                    PyOSError::new_err(format!(
                        "could not read the configuration file {}: {e}",
                        p.display()
                    ))
                })?;
                (Some(p.display().to_string()), Some(text))
            }
            (None, Some(t)) => (Some("the TOML text".to_string()), Some(t)),
            (None, None) => (None, None),
        };
        let file = name.as_deref().zip(text.as_deref());
        let sets = overrides_to_sets(overrides)?;
        let config = Config::layered(preset, file, &sets).map_err(value_error)?;
        config.validate().map_err(value_error)?;
        Ok(Self { inner: config })
    }

    /// A new configuration with these keyword overrides on top (validated again).
    #[pyo3(signature = (**overrides))]
    fn replace(&self, overrides: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let sets = overrides_to_sets(overrides)?;
        let config = sets
            .iter()
            .try_fold(self.inner.clone(), |c, s| c.with_override(s))
            .map_err(value_error)?;
        config.validate().map_err(value_error)?;
        Ok(Self { inner: config })
    }

    /// The complete configuration as TOML (``Config(toml=c.to_toml()) == c``; a file for
    /// ``microcolony run --config``).
    fn to_toml(&self) -> String {
        self.inner.to_toml_string()
    }

    /// The configuration as nested dicts, ``{"seed": 1, "cell": {...}, ...}``.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(pythonize(py, &self.inner)?)
    }

    /// One key's value by dotted name: ``c["agarose.concentration"]``.
    fn __getitem__<'py>(&self, py: Python<'py>, key: &str) -> PyResult<Bound<'py, PyAny>> {
        let mut node = pythonize(py, &self.inner)?;
        for part in key.split('.') {
            node = node
                .cast::<PyDict>()
                .ok()
                .and_then(|d| d.get_item(part).ok().flatten())
                .ok_or_else(|| {
                    pyo3::exceptions::PyKeyError::new_err(format!(
                        "configuration key `{key}` does not exist; `microcolony config` lists every key with its unit"
                    ))
                })?;
        }
        Ok(node)
    }

    /// The M13 choices in one line, as the CLI's summary prints them.
    #[getter]
    fn variant(&self) -> String {
        self.inner.variant()
    }

    fn __repr__(&self) -> String {
        format!(
            "Config(agarose={} %, seed={}, max_cells={}; {})",
            self.inner.agarose.concentration,
            self.inner.seed,
            self.inner.run.max_cells,
            self.inner.variant()
        )
    }
}

/// Every key: (dotted name, unit, meaning), in the TOML's order.
#[pyfunction]
fn config_keys() -> Vec<(&'static str, &'static str, &'static str)> {
    microcolony::config::DOCS.to_vec()
}

/// What a Python caller adds to a run: the stop flag that [`interruptible`] raises on Ctrl-C,
/// the progress callback on every sample, and a stepping target.
struct PyObserver<'a> {
    stop: &'a AtomicBool,
    progress: Option<Py<PyAny>>,
    /// The exception the progress callback raised (it stops the run).
    error: Option<PyErr>,
    /// Stop before the step that would pass this step count or this simulated time (h).
    until_step: Option<u64>,
    until_hours: Option<f64>,
}

impl<'a> PyObserver<'a> {
    /// Whether the stepping target is reached.
    fn reached(&self, sim: &Simulation) -> bool {
        self.until_step.is_some_and(|n| sim.step_count >= n)
            || self.until_hours.is_some_and(|h| sim.state.time >= h)
    }

    fn new(stop: &'a AtomicBool, progress: Option<Py<PyAny>>) -> Self {
        Self {
            stop,
            progress,
            error: None,
            until_step: None,
            until_hours: None,
        }
    }
}

impl Observer for PyObserver<'_> {
    fn on_sample(&mut self, _sim: &Simulation, s: &Sample) {
        if self.error.is_some() {
            return;
        }
        if let Some(cb) = &self.progress {
            let r = Python::attach(|py| -> PyResult<()> {
                cb.call1(py, (pythonize(py, s)?,))?;
                Ok(())
            });
            if let Err(e) = r {
                self.error = Some(e);
            }
        }
    }

    fn after_step(&mut self, sim: &Simulation) -> Control {
        if self.error.is_some() || self.stop.load(Ordering::Relaxed) || self.reached(sim) {
            Control::Stop
        } else {
            Control::Continue
        }
    }
}

/// Runs `work` on another thread with the GIL released, while this thread (Python's main
/// thread, the only one where Python runs signal handlers) looks for Ctrl-C every
/// [`SIGNAL_INTERVAL`]; on KeyboardInterrupt it raises `stop` (which `work` must heed) and
/// returns the exception beside `work`'s result.
fn interruptible<T: Send>(
    py: Python<'_>,
    stop: &AtomicBool,
    work: impl FnOnce() -> T + Send,
) -> (T, Option<PyErr>) {
    py.detach(|| {
        std::thread::scope(|s| {
            let (tx, rx) = mpsc::channel();
            let handle = s.spawn(move || {
                let _ = tx.send(work());
            });
            let mut err = None;
            loop {
                match rx.recv_timeout(SIGNAL_INTERVAL) {
                    Ok(v) => return (v, err),
                    Err(mpsc::RecvTimeoutError::Timeout) => {
                        if err.is_none() {
                            if let Err(e) = Python::attach(|py| py.check_signals()) {
                                err = Some(e);
                                stop.store(true, Ordering::Relaxed);
                            }
                        }
                    }
                    Err(mpsc::RecvTimeoutError::Disconnected) => match handle.join() {
                        Err(panic) => std::panic::resume_unwind(panic),
                        Ok(()) => unreachable!("the worker sends before it ends"),
                    },
                }
            }
        })
    })
}

fn thread_pool(threads: Option<usize>) -> PyResult<(rayon::ThreadPool, usize)> {
    let threads = threads.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    });
    if threads == 0 {
        return Err(value_error("threads must be at least 1"));
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| PyRuntimeError::new_err(format!("could not start the worker threads: {e}")))?;
    Ok((pool, threads))
}

/// One run to its stop through the CLI's driver: (summary, timeseries rows, cells rows), the
/// summary as summary.json holds it. The GIL is released while it runs; Ctrl-C raises
/// KeyboardInterrupt within a fraction of a second and returns nothing.
#[pyfunction]
#[pyo3(signature = (config, threads=None, progress=None))]
fn run_native<'py>(
    py: Python<'py>,
    config: &PyConfig,
    threads: Option<usize>,
    progress: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyTuple>> {
    let (pool, threads) = thread_pool(threads)?;
    let mut sim = Simulation::new(config.inner.clone()).map_err(value_error)?;
    let stop = AtomicBool::new(false);
    let mut obs = PyObserver::new(&stop, progress);
    let (finished, interrupt) = interruptible(py, &stop, || {
        pool.install(|| microcolony_driver::run(&mut sim, threads, &mut obs))
    });
    if let Some(e) = interrupt.or(obs.error) {
        return Err(e);
    }
    PyTuple::new(
        py,
        [
            pythonize(py, &finished.summary)?,
            pythonize(py, &finished.samples)?,
            pythonize(py, &finished.snapshot)?,
        ],
    )
}

/// A colony to step through from Python: the run loop of ``run`` (invasion and failure checks,
/// the run limits), stopped where you ask. Arrays are copies, in µm, µm/h and nN.
#[pyclass(name = "Simulation", module = "microcolony", subclass)]
struct PySimulation {
    sim: Simulation,
    pool: rayon::ThreadPool,
    stop: Option<StopReason>,
}

impl PySimulation {
    /// Runs the core loop until `until_step` or `until_hours` (or the run's own stop).
    fn go(
        &mut self,
        py: Python<'_>,
        until_step: Option<u64>,
        until_hours: Option<f64>,
    ) -> PyResult<u64> {
        let before = self.sim.step_count;
        let stop = AtomicBool::new(false);
        let mut obs = PyObserver::new(&stop, None);
        obs.until_step = until_step;
        obs.until_hours = until_hours;
        // The loop stops after a step: a target already reached takes none.
        if obs.reached(&self.sim) {
            self.stop = Some(StopReason::Interrupted);
            return Ok(0);
        }
        let sim = &mut self.sim;
        let pool = &self.pool;
        let (outcome, interrupt) = interruptible(py, &stop, || pool.install(|| sim.run(&mut obs)));
        if let Some(e) = interrupt {
            return Err(e);
        }
        self.stop = Some(outcome.stop);
        Ok(self.sim.step_count - before)
    }

    fn column3(&self, a: &[f64], b: &[f64], c: &[f64]) -> Array2<f64> {
        let n = a.len();
        Array2::from_shape_fn((n, 3), |(i, k)| [a, b, c][k][i])
    }
}

#[pymethods]
impl PySimulation {
    #[new]
    #[pyo3(signature = (config=None, seed=None, *, threads=None))]
    fn new(config: Option<&PyConfig>, seed: Option<u64>, threads: Option<usize>) -> PyResult<Self> {
        let mut c = config.map(|c| c.inner.clone()).unwrap_or_default();
        if let Some(s) = seed {
            c.seed = s;
        }
        c.validate().map_err(value_error)?;
        let (pool, _) = thread_pool(threads)?;
        let sim = Simulation::new(c).map_err(value_error)?;
        Ok(Self {
            sim,
            pool,
            stop: None,
        })
    }

    /// Advances ``n`` steps (fewer if the run stops first: at the first invasion when
    /// ``run.stop_at_invasion``, at ``run.max_cells`` / ``run.max_minutes``, or at a numerical
    /// failure; ``stop_reason`` says which). Returns the steps taken.
    #[pyo3(signature = (n=1))]
    fn step(&mut self, py: Python<'_>, n: u64) -> PyResult<u64> {
        self.go(py, Some(self.sim.step_count + n), None)
    }

    /// Advances until the simulated time reaches ``minutes`` (or the run stops first, as for
    /// ``step``). Returns the steps taken.
    fn advance_to(&mut self, py: Python<'_>, minutes: f64) -> PyResult<u64> {
        self.go(py, None, Some(minutes / 60.0))
    }

    /// Why the last ``step`` / ``advance_to`` ended: ``"interrupted"`` when it reached its
    /// target, else ``"invasion"``, ``"max_cells"``, ``"max_minutes"`` or
    /// ``"numerical_failure"``; None before the first.
    #[getter]
    fn stop_reason<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.stop.map(|s| Ok(pythonize(py, &s)?)).transpose()
    }

    /// Simulated time (min).
    #[getter]
    fn time_min(&self) -> f64 {
        self.sim.minutes()
    }

    /// Steps taken since the start.
    #[getter]
    fn steps(&self) -> u64 {
        self.sim.step_count
    }

    /// Number of cells.
    #[getter]
    fn cells(&self) -> usize {
        self.sim.state.cells()
    }

    /// Number of spheres.
    #[getter]
    fn spheres(&self) -> usize {
        self.sim.state.spheres()
    }

    /// Whether the colony has invaded (a sphere left the plane, run.invasion_gap).
    #[getter]
    fn invaded(&self) -> bool {
        self.sim.invasion.is_some()
    }

    /// What was recorded at the first invasion (summary.json's ``invasion``), or None.
    #[getter]
    fn invasion<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.sim
            .invasion
            .as_ref()
            .map(|i| Ok(pythonize(py, i)?))
            .transpose()
    }

    /// The configuration it runs.
    #[getter]
    fn config(&self) -> PyConfig {
        PyConfig {
            inner: self.sim.config.clone(),
        }
    }

    /// Sphere centres, shape (spheres, 3), float64, µm (a copy).
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let s = &self.sim.state;
        self.column3(&s.x, &s.y, &s.z).into_pyarray(py)
    }

    /// Sphere velocities, shape (spheres, 3), float64, µm/h (a copy).
    #[getter]
    fn velocities<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let s = &self.sim.state;
        self.column3(&s.vx, &s.vy, &s.vz).into_pyarray(py)
    }

    /// Force on each sphere from the last force evaluation (at the start of the last step),
    /// shape (spheres, 3), float64, nN (a copy).
    #[getter]
    fn forces<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let s = &self.sim.state;
        self.column3(&s.fx, &s.fy, &s.fz).into_pyarray(py)
    }

    /// Sphere radii, shape (spheres,), float64, µm (every sphere has a = cell.diameter / 2).
    #[getter]
    fn radii<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec![self.sim.config.sphere_radius(); self.sim.state.spheres()].into_pyarray(py)
    }

    /// Id of the cell each sphere belongs to, shape (spheres,), uint64 (ids are never reused;
    /// the same ids as cells.csv's ``cell_id``).
    #[getter]
    fn cell_ids<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u64>> {
        let s = &self.sim.state;
        s.owner
            .iter()
            .map(|&c| s.id[c as usize])
            .collect::<Vec<u64>>()
            .into_pyarray(py)
    }

    /// The measurements now, as a row of timeseries.csv (a dict).
    fn sample<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(pythonize(py, &measure::sample(&self.sim))?)
    }

    /// Rows of cells.csv now (a list of dicts; ``snapshot()`` gives arrays).
    fn _snapshot_rows<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(pythonize(py, &measure::snapshot(&self.sim))?)
    }

    fn __repr__(&self) -> String {
        format!(
            "Simulation(t = {:.2} min, {} cells, {} spheres, invaded={})",
            self.sim.minutes(),
            self.sim.state.cells(),
            self.sim.state.spheres(),
            self.sim.invasion.is_some()
        )
    }
}

/// ``microcolony sweep FILE|NAME``: the same spec loading and runner; returns what it did.
#[pyfunction]
#[pyo3(signature = (file_or_name, out=None, jobs=None, *, preset=None, set=None, replicates=None, seed=None, retry_failed=false, rerun_changed=false, figures=true, progress=false))]
#[allow(clippy::too_many_arguments)]
fn sweep<'py>(
    py: Python<'py>,
    file_or_name: String,
    out: Option<PathBuf>,
    jobs: Option<usize>,
    preset: Option<String>,
    set: Option<&Bound<'py, PyDict>>,
    replicates: Option<usize>,
    seed: Option<u64>,
    retry_failed: bool,
    rerun_changed: bool,
    figures: bool,
    progress: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let preset = preset
        .as_deref()
        .map(Preset::parse)
        .transpose()
        .map_err(value_error)?;
    let sets = overrides_to_sets(set)?;
    let spec = microcolony_paper::load_spec(&file_or_name, preset, &sets, replicates, seed)
        .map_err(|e| value_error(format!("{e:#}")))?;
    let out = out.unwrap_or_else(|| PathBuf::from("sweeps").join(&spec.name));
    let opts = microcolony_sweep::SweepOptions {
        jobs: microcolony_sweep::runner::effective_jobs(jobs.unwrap_or(0)),
        progress,
        retry_failed,
        rerun_changed,
        aggregate: true,
        figures: figures.then_some(microcolony_paper::figures::draw_all as _),
        // In process: a child run needs the `microcolony` executable, which a wheel lacks.
        ..Default::default()
    };
    let summary = py
        .detach(|| microcolony_sweep::run_sweep_with(&spec, &out, &opts))
        .map_err(|e| PyRuntimeError::new_err(format!("{e:#}")))?;
    let d = PyDict::new(py);
    d.set_item("name", &summary.name)?;
    d.set_item("out", summary.out.clone())?;
    d.set_item("total", summary.total)?;
    d.set_item("skipped", summary.skipped)?;
    d.set_item("ran", PyList::new(py, &summary.ran)?)?;
    d.set_item("failed", PyList::new(py, &summary.failed)?)?;
    d.set_item("wall_time_s", summary.wall_time_s)?;
    d.set_item("points_csv", summary.out.join("points.csv"))?;
    Ok(d)
}

/// ``microcolony analyze curve``'s fit of (t, area): the same numbers as its fit.json.
#[pyfunction]
#[pyo3(signature = (t, area, *, bootstrap=microcolony_analysis::curve::DEFAULT_BOOTSTRAP, seed=1))]
fn analyze_curve<'py>(
    py: Python<'py>,
    t: Vec<f64>,
    area: Vec<f64>,
    bootstrap: usize,
    seed: u64,
) -> PyResult<Bound<'py, PyAny>> {
    let fit = fit_curve(&t, &area, &FitOptions { bootstrap, seed }).map_err(value_error)?;
    Ok(pythonize(py, &fit)?)
}

/// ``microcolony analyze images``: (frame rows, fit or None, polarity, (width, height)); with
/// ``out`` it also writes the CLI's files there.
#[pyfunction]
#[pyo3(signature = (path, pixel_size, interval, *, threshold=None, polarity="auto", bootstrap=microcolony_analysis::curve::DEFAULT_BOOTSTRAP, seed=1, out=None, overlays=false))]
#[allow(clippy::too_many_arguments)]
fn analyze_images_native<'py>(
    py: Python<'py>,
    path: PathBuf,
    pixel_size: f64,
    interval: f64,
    threshold: Option<u16>,
    polarity: &str,
    bootstrap: usize,
    seed: u64,
    out: Option<PathBuf>,
    overlays: bool,
) -> PyResult<Bound<'py, PyTuple>> {
    let polarity = match polarity {
        "dark" => Polarity::Dark,
        "bright" => Polarity::Bright,
        "auto" => Polarity::Auto,
        other => {
            return Err(value_error(format!(
                "polarity `{other}`: give \"dark\", \"bright\" or \"auto\""
            )))
        }
    };
    let opts = ImageOptions {
        pixel_size_um: pixel_size,
        interval,
        threshold: threshold.map_or(ThresholdMethod::Otsu, ThresholdMethod::Fixed),
        polarity,
    };
    let fit_opts = FitOptions { bootstrap, seed };
    let (series, fit) = py
        .detach(|| match &out {
            Some(dir) => analyze_to_dir(&path, &opts, dir, overlays, &fit_opts, "min")
                .map(|r| (r.series, r.fit)),
            None => analyze_series(&path, &opts, |_, _, _| Ok(())).and_then(|s| {
                let times: Vec<f64> = s.measurements.iter().map(|m| m.time).collect();
                let areas: Vec<f64> = s.measurements.iter().map(|m| m.area_um2).collect();
                let fit = if times.len() >= MIN_POINTS {
                    Some(fit_curve(&times, &areas, &fit_opts)?)
                } else {
                    None
                };
                Ok((s, fit))
            }),
        })
        .map_err(value_error)?;
    let polarity = match series.polarity {
        Polarity::Dark => "dark",
        Polarity::Bright => "bright",
        Polarity::Auto => "auto",
    };
    PyTuple::new(
        py,
        [
            pythonize(py, &series.measurements)?,
            pythonize(py, &fit)?,
            polarity.into_pyobject(py)?.into_any(),
            pythonize(py, &series.size)?,
        ],
    )
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyConfig>()?;
    m.add_class::<PySimulation>()?;
    m.add_function(wrap_pyfunction!(config_keys, m)?)?;
    m.add_function(wrap_pyfunction!(run_native, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(analyze_curve, m)?)?;
    m.add_function(wrap_pyfunction!(analyze_images_native, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
