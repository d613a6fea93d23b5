"""microcolony: growing E. coli microcolonies under agarose (Grant et al. 2014) from Python.

The model, the run driver, the sweep engine and the analysis are the Rust program's own
(``microcolony`` on the command line): ``run(Config(...), seed=s)`` gives the same numbers as
``microcolony run --seed s`` with the same configuration, value for value.

Units: lengths µm, time min (``time_min``) or h (velocities µm/h), forces nN, stiffness kPa.

    >>> import microcolony as mc
    >>> cfg = mc.Config(agarose=1.5, max_cells=50)
    >>> res = mc.run(cfg, seed=2, progress=False)
    >>> res.n_cells, res.area_um2, res.invaded
    >>> res.timeseries["area_um2"]          # numpy arrays, one per column of timeseries.csv
    >>> res.to_pandas()["timeseries"]       # with pandas installed
"""

from __future__ import annotations

import sys
import time as _time
from typing import Any, Callable, Dict, Optional, Union

import numpy as np

from . import _native
from ._native import Config, config_keys

__all__ = [
    "Config",
    "Result",
    "Simulation",
    "run",
    "sweep",
    "analyze_curve",
    "analyze_images",
    "config_keys",
    "TIMESERIES_UNITS",
    "CELLS_UNITS",
    "FRAMES_UNITS",
]

__version__ = _native.__version__

#: Unit of every column of ``Result.timeseries`` (timeseries.csv), in its order.
TIMESERIES_UNITS: Dict[str, str] = {
    "time_min": "min",
    "cells": "count",
    "spheres": "count",
    "area_um2": "µm² (filled footprint)",
    "radius_um": "µm (√(A/π))",
    "max_overlap_um": "µm (largest 2a − r between spheres of different cells)",
    "max_axial_strain": "- (largest |b − s₀|/s₀ of a bond)",
    "max_compressive_force_nn": "nN (largest compressive bond force)",
    "max_speed_um_per_h": "µm/h (largest sphere speed since the previous row)",
    "max_gap_um": "µm (largest gap of a sphere surface to the glass)",
    "min_euler_load_nn": "nN (Euler load of the shortest cell)",
    "min_centre_height_um": "µm (lowest sphere centre above the glass surface)",
    "friction_sweeps_mean": "sweeps per step (since the previous row)",
    "friction_sweeps_max": "sweeps",
    "friction_residual_max": "µm/h",
    "friction_unconverged_steps": "count",
    "stuck_contact_fraction": "- (share of touching cell–cell contacts that stuck)",
    "steps": "count (time steps since the previous row)",
    "mean_dt_h": "h (their mean length)",
    "cg_iterations_mean": "iterations (overdamped: conjugate-gradient iterations per Newton iteration)",
    "rejected_steps": "count (overdamped: steps retried with a shorter dt)",
    "jump_steps": "count (overdamped: steps taken as quasi-static jumps or their substeps)",
    "solver_iterations_per_step": "iterations per step (overdamped: Newton iterations of every solve, retried ones included; else the sweeps)",
    "potential_evaluations_per_step": "evaluations per step (overdamped: evaluations of the incremental potential, every Newton iteration's and the line search's; 0 for the inertial scheme)",
    "jump_substep_minutes": "min (overdamped: simulated time taken in quasi-static jumps' substeps since the previous sample)",
    "jump_drag_max": "nN·h/µm (overdamped: the largest drag a jump substep added on every sphere; 0 without substeps)",
}

#: Unit of every column of ``Result.cells`` (cells.csv): one row per sphere.
CELLS_UNITS: Dict[str, str] = {
    "cell_id": "- (cell id, never reused)",
    "sphere": "- (index of the sphere along its cell)",
    "x": "µm",
    "y": "µm",
    "z": "µm",
    "gap": "µm (sphere surface to the glass)",
    "peripheral": "bool (the cell touches the colony's outline)",
}

#: Unit of every column of ``analyze_images(...)["frames"]`` (areas.csv).
FRAMES_UNITS: Dict[str, str] = {
    "frame": "- (0-based)",
    "time": "min (frame × interval)",
    "area_um2": "µm²",
    "centroid_x_um": "µm from the image's left edge",
    "centroid_y_um": "µm from the image's top edge",
    "perimeter_um": "µm",
    "circularity": "- (4πA/P²)",
    "threshold": "level in the frame's sample units",
    "file": "str",
}


def _columns(rows: list) -> Dict[str, np.ndarray]:
    """Rows (dicts of one CSV's columns, in order) as one numpy array per column: float64 for
    measurements, int64 for counts and ids, bool for flags, str for names."""
    if not rows:
        return {}
    out: Dict[str, np.ndarray] = {}
    for key, first in rows[0].items():
        values = [r[key] for r in rows]
        if isinstance(first, bool):
            dtype: Any = np.bool_
        elif isinstance(first, int):
            dtype = np.int64
        elif isinstance(first, float):
            dtype = np.float64
        else:
            dtype = object
        out[key] = np.array(values, dtype=dtype)
    return out


class Result:
    """What one run reported (``microcolony run``'s summary.json, timeseries.csv, cells.csv).

    Every key of summary.json is an attribute: ``invaded``, ``t_inv_min`` (min, None without an
    invasion), ``cells`` and ``area_um2`` (µm²) and ``density_per_um2`` (cells/µm²) at invasion
    or at the stop, ``d_inv``, ``stop_reason``, ``failure``, ``failure_message``,
    ``friction_solve``, ``seed``, ``variant``, ``agarose_modulus_kpa``,
    ``friction_coefficient``, ``invasion`` (a dict of everything recorded at the first
    invasion: invader, radial profile, mean cell area, …), ``curve_fit``, ``curve_fit_error``,
    ``final_time_min``, ``final_cells``, ``steps``, ``sphere_steps``, ``wall_time_s``,
    ``sphere_steps_per_s``, ``threads``, ``version``; ``config`` is the ``Config`` it ran.

    ``timeseries``: dict of 1-D arrays, one per column of timeseries.csv (a row per simulated
    ``run.sample_interval_min``; units in ``TIMESERIES_UNITS``). ``cells``: dict of 1-D arrays,
    one row per sphere at the first invasion or at the stop (units in ``CELLS_UNITS``).
    """

    def __init__(self, summary: dict, samples: list, snapshot: list, config: Config):
        self.summary: dict = summary
        self.timeseries: Dict[str, np.ndarray] = _columns(samples)
        self.cells: Dict[str, np.ndarray] = _columns(snapshot)
        self.config: Config = config

    def __getattr__(self, name: str) -> Any:
        summary = self.__dict__.get("summary", {})
        if name == "n_cells":
            return summary["cells"]
        if name in summary and name not in ("config", "cells"):
            return summary[name]
        raise AttributeError(f"Result has no attribute {name!r}; its measurements: {', '.join(summary)}")

    def __dir__(self):
        return sorted(set(super().__dir__()) | set(self.summary) | {"n_cells"})

    def __repr__(self) -> str:
        s = self.summary
        what = (
            f"invaded at {s['t_inv_min']:.1f} min" if s["invaded"] else f"stopped: {s['stop_reason']}"
        )
        return f"<microcolony.Result seed {s['seed']}: {what}, {s['cells']} cells, {s['area_um2']:.1f} µm²>"

    def to_pandas(self) -> Dict[str, Any]:
        """``{"summary": Series, "timeseries": DataFrame, "cells": DataFrame}`` (needs pandas)."""
        try:
            import pandas as pd
        except ImportError as e:  # pragma: no cover - depends on the environment
            raise ImportError("Result.to_pandas needs pandas: pip install pandas") from e
        flat = {k: v for k, v in self.summary.items() if not isinstance(v, (dict, list))}
        return {
            "summary": pd.Series(flat),
            "timeseries": pd.DataFrame(self.timeseries),
            "cells": pd.DataFrame(self.cells),
        }


class _Progress:
    """The default progress display: one line on stderr, redrawn at most twice a second."""

    def __init__(self, limit_min: float, stream=None):
        self.limit = limit_min
        self.stream = stream if stream is not None else sys.stderr
        self.last = 0.0

    def __call__(self, sample: dict) -> None:
        now = _time.monotonic()
        if now - self.last < 0.5:
            return
        self.last = now
        self.stream.write(
            f"\rmicrocolony: {sample['time_min']:.0f}/{self.limit:.0f} simulated min (limit), "
            f"{sample['cells']} cells, {sample['spheres']} spheres "
        )
        self.stream.flush()

    def close(self) -> None:
        if self.last:
            self.stream.write("\n")
            self.stream.flush()


def run(
    config: Optional[Config] = None,
    seed: Optional[int] = None,
    *,
    progress: Union[bool, Callable[[dict], Any]] = True,
    max_cells: Optional[int] = None,
    max_minutes: Optional[float] = None,
    threads: Optional[int] = None,
    **overrides: Any,
) -> Result:
    """Run one colony to its stop (invasion, ``run.max_cells``, ``run.max_minutes`` or a
    numerical failure), as ``microcolony run`` does, and return its ``Result``.

    ``seed`` (default: the config's, 1 in the presets), ``max_cells``, ``max_minutes`` and
    keyword ``overrides`` (dotted keys as in ``Config``) are laid over ``config`` and validated
    like the CLI's flags. ``progress``: True draws a line on stderr, False nothing, a callable
    is called with every sample (a dict, a row of timeseries.csv). ``threads``: worker threads
    (default: all cores); the numbers never depend on it.

    The GIL is released while it runs. Ctrl-C (SIGINT) raises ``KeyboardInterrupt`` within a
    fraction of a second; nothing is returned or written. A numerical failure is not an
    exception: ``stop_reason == "numerical_failure"`` and ``failure_message`` say what happened.
    """
    config = config if config is not None else Config()
    extra = dict(overrides)
    if seed is not None:
        extra["seed"] = seed
    if max_cells is not None:
        extra["max_cells"] = max_cells
    if max_minutes is not None:
        extra["max_minutes"] = max_minutes
    if extra:
        config = config.replace(**extra)
    display = None
    if callable(progress):
        callback = progress
    elif progress:
        display = _Progress(config["run.max_minutes"])
        callback = display
    else:
        callback = None
    try:
        summary, samples, snapshot = _native.run_native(config, threads, callback)
    finally:
        if display is not None:
            display.close()
    return Result(summary, samples, snapshot, config)


class Simulation(_native.Simulation):
    """A colony to step through: ``Simulation(config=None, seed=None, *, threads=None)``.

    ``step(n)`` and ``advance_to(minutes)`` run the loop ``run`` runs (the same invasion and
    failure checks, the config's run limits) and stop where asked; both release the GIL and
    raise ``KeyboardInterrupt`` on Ctrl-C. ``positions``, ``velocities``, ``forces`` (spheres × 3;
    µm, µm/h, nN), ``radii`` (µm), ``cell_ids`` are numpy copies taken when read. ``time_min``,
    ``steps``, ``cells``, ``spheres``, ``invaded``, ``invasion``, ``stop_reason``, ``config``.
    """

    def snapshot(self) -> Dict[str, np.ndarray]:
        """Every sphere now, as ``Result.cells`` (cells.csv's columns)."""
        return _columns(self._snapshot_rows())


def sweep(
    file_or_name: str,
    out: Optional[str] = None,
    jobs: Optional[int] = None,
    **options: Any,
) -> Dict[str, Any]:
    """``microcolony sweep FILE|NAME -o OUT -j JOBS``: a sweep file or a built-in set (fig4,
    figA1, figA2, fig3, fig2), resumable, into ``out`` (default ``sweeps/<name>``).

    Options as the CLI's: ``preset``, ``set`` (a dict of dotted keys), ``replicates``, ``seed``,
    ``retry_failed``, ``rerun_changed``, ``figures`` (default True), ``progress`` (default
    False). Returns ``name``, ``out``, ``total``, ``skipped``, ``ran``, ``failed`` ((id,
    message) pairs), ``wall_time_s``, ``points_csv`` (and ``points``, that file as a DataFrame,
    when pandas is installed). The GIL is released; a sweep is not interrupted from Python
    before it returns, but every finished run is recorded atomically, so a killed one resumes.
    """
    result = _native.sweep(str(file_or_name), None if out is None else str(out), jobs, **options)
    try:
        import pandas as pd

        result["points"] = pd.read_csv(result["points_csv"])
    except ImportError:
        pass
    return result


def analyze_curve(t, area, *, bootstrap: int = 200, seed: int = 1) -> dict:
    """The two-segment fit of ln(area) against t (``microcolony analyze curve``; the same
    numbers as its fit.json): ``invasion_time``, ``pre_rate``, ``post_rate`` (per unit of t),
    ``doubling_time``, ``ln_area_at_invasion``, ``residual_rms``, ``n_points``, ``ci_low``,
    ``ci_high`` (95 % bootstrap interval of the invasion time), ``bootstrap_samples``.
    A series that cannot be fitted raises ``ValueError`` with the CLI's message."""
    t = np.asarray(t, dtype=np.float64).ravel().tolist()
    area = np.asarray(area, dtype=np.float64).ravel().tolist()
    return _native.analyze_curve(t, area, bootstrap=bootstrap, seed=seed)


def analyze_images(
    path,
    pixel_size: float,
    interval: float,
    *,
    threshold: Optional[int] = None,
    polarity: str = "auto",
    bootstrap: int = 200,
    seed: int = 1,
    out=None,
    overlays: bool = False,
) -> dict:
    """``microcolony analyze images PATH --pixel-size UM --interval MIN``: the colony area on
    every frame (a folder of PNG/TIFF frames or a multi-page TIFF) and the fit of the growth
    curve, the same numbers as the CLI's areas.csv and fit.json. Returns ``frames`` (dict of
    arrays, units in ``FRAMES_UNITS``), ``fit`` (as ``analyze_curve``, None below 8 frames),
    ``polarity`` and ``size`` (width, height in px). With ``out`` it also writes the CLI's files
    there (areas.csv, fit.json, fit.png, fit.svg, overlays/ with ``overlays=True``)."""
    rows, fit, pol, size = _native.analyze_images_native(
        str(path),
        pixel_size,
        interval,
        threshold=threshold,
        polarity=polarity,
        bootstrap=bootstrap,
        seed=seed,
        out=None if out is None else str(out),
        overlays=overlays,
    )
    return {"frames": _columns(rows), "fit": fit, "polarity": pol, "size": tuple(size)}
