"""Type stubs of microcolony (units: µm, min or h, nN, kPa)."""

import os
from typing import Any, Callable, Dict, List, Optional, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str
TIMESERIES_UNITS: Dict[str, str]
CELLS_UNITS: Dict[str, str]
FRAMES_UNITS: Dict[str, str]

_Value = Union[bool, int, float, str]

class Config:
    """A validated configuration: preset, then a TOML file (or ``toml=`` text), then keyword
    overrides by dotted key or the CLI's shortcuts (agarose, max_cells, max_minutes, founders,
    separation, seed). Raises ValueError with the CLI's message (key, value, allowed range)."""

    def __init__(
        self,
        path: Optional[Union[str, os.PathLike]] = None,
        *,
        toml: Optional[str] = None,
        preset: Optional[str] = None,
        **overrides: _Value,
    ) -> None: ...
    def replace(self, **overrides: _Value) -> "Config":
        """A new configuration with these overrides on top, validated again."""
    def to_toml(self) -> str:
        """The complete configuration as TOML; ``Config(toml=c.to_toml()) == c``."""
    def to_dict(self) -> Dict[str, Any]: ...
    def __getitem__(self, key: str) -> Any:
        """One key's value by dotted name, e.g. ``c["agarose.concentration"]``."""
    @property
    def variant(self) -> str: ...
    def __eq__(self, other: object) -> bool: ...

def config_keys() -> List[Tuple[str, str, str]]:
    """Every key: (dotted name, unit, meaning), as ``microcolony config`` prints them."""

class Result:
    """One run's summary.json (every key an attribute; the cell count is ``n_cells``),
    timeseries.csv (``timeseries``) and cells.csv (``cells``) as dicts of 1-D numpy arrays."""

    summary: Dict[str, Any]
    timeseries: Dict[str, npt.NDArray[Any]]
    cells: Dict[str, npt.NDArray[Any]]
    config: Config
    invaded: bool
    t_inv_min: Optional[float]
    n_cells: int
    area_um2: float
    d_inv: Optional[float]
    density_per_um2: float
    stop_reason: str
    failure: Optional[Dict[str, Any]]
    failure_message: Optional[str]
    friction_solve: Dict[str, Any]
    seed: int
    variant: str
    agarose_modulus_kpa: float
    friction_coefficient: float
    invasion: Optional[Dict[str, Any]]
    curve_fit: Optional[Dict[str, Any]]
    curve_fit_error: Optional[str]
    final_time_min: float
    final_cells: int
    steps: int
    sphere_steps: int
    wall_time_s: float
    sphere_steps_per_s: float
    threads: int
    version: str
    def to_pandas(self) -> Dict[str, Any]:
        """{"summary": Series, "timeseries": DataFrame, "cells": DataFrame}; needs pandas."""

def run(
    config: Optional[Config] = None,
    seed: Optional[int] = None,
    *,
    progress: Union[bool, Callable[[Dict[str, Any]], Any]] = True,
    max_cells: Optional[int] = None,
    max_minutes: Optional[float] = None,
    threads: Optional[int] = None,
    **overrides: _Value,
) -> Result:
    """Run one colony to its stop, as ``microcolony run``; the GIL is released and Ctrl-C
    raises KeyboardInterrupt within a fraction of a second."""

class Simulation:
    """A colony to step through with the run's own loop; arrays are copies."""

    def __init__(self, config: Optional[Config] = None, seed: Optional[int] = None, *, threads: Optional[int] = None) -> None: ...
    def step(self, n: int = 1) -> int:
        """Advance n steps (fewer if the run stops); returns the steps taken."""
    def advance_to(self, minutes: float) -> int:
        """Advance to this simulated time (min), or until the run stops; returns the steps."""
    @property
    def stop_reason(self) -> Optional[str]: ...
    @property
    def time_min(self) -> float: ...
    @property
    def steps(self) -> int: ...
    @property
    def cells(self) -> int:
        """Number of cells."""
    @property
    def spheres(self) -> int: ...
    @property
    def invaded(self) -> bool: ...
    @property
    def invasion(self) -> Optional[Dict[str, Any]]: ...
    @property
    def config(self) -> Config: ...
    @property
    def positions(self) -> npt.NDArray[np.float64]:
        """(spheres, 3) float64, µm."""
    @property
    def velocities(self) -> npt.NDArray[np.float64]:
        """(spheres, 3) float64, µm/h."""
    @property
    def forces(self) -> npt.NDArray[np.float64]:
        """(spheres, 3) float64, nN, from the last force evaluation."""
    @property
    def radii(self) -> npt.NDArray[np.float64]:
        """(spheres,) float64, µm."""
    @property
    def cell_ids(self) -> npt.NDArray[np.uint64]:
        """(spheres,) uint64: the id of each sphere's cell."""
    def sample(self) -> Dict[str, Any]:
        """The measurements now, a row of timeseries.csv."""
    def snapshot(self) -> Dict[str, npt.NDArray[Any]]:
        """Every sphere now, cells.csv's columns."""

def sweep(
    file_or_name: Union[str, os.PathLike],
    out: Optional[Union[str, os.PathLike]] = None,
    jobs: Optional[int] = None,
    *,
    preset: Optional[str] = None,
    set: Optional[Dict[str, _Value]] = None,
    replicates: Optional[int] = None,
    seed: Optional[int] = None,
    retry_failed: bool = False,
    rerun_changed: bool = False,
    figures: bool = True,
    progress: bool = False,
) -> Dict[str, Any]:
    """``microcolony sweep``: returns name, out, total, skipped, ran, failed, wall_time_s,
    points_csv (and points, a DataFrame, with pandas)."""

def analyze_curve(t: npt.ArrayLike, area: npt.ArrayLike, *, bootstrap: int = 200, seed: int = 1) -> Dict[str, Any]:
    """``microcolony analyze curve``'s two-segment fit of ln(area)."""

def analyze_images(
    path: Union[str, os.PathLike],
    pixel_size: float,
    interval: float,
    *,
    threshold: Optional[int] = None,
    polarity: str = "auto",
    bootstrap: int = 200,
    seed: int = 1,
    out: Optional[Union[str, os.PathLike]] = None,
    overlays: bool = False,
) -> Dict[str, Any]:
    """``microcolony analyze images``: frames (dict of arrays), fit, polarity, size."""
