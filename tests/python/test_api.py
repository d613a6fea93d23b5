"""The Python API (crates/python) against the command line: the same numbers for the same seed
and configuration, the documented shapes, dtypes and units, the CLI's configuration errors as
ValueError, Ctrl-C within a second, and the example script."""

import csv
import json
import math
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import microcolony as mc

ROOT = Path(__file__).resolve().parents[2]
# Small colonies: a few seconds each on one thread.
CELLS = 16
SEED = 3
AGAROSE = 1.5


def cli_binary() -> Path:
    exe = Path(os.environ.get("MICROCOLONY_BIN", ROOT / "target" / "release" / "microcolony"))
    if not exe.exists():
        subprocess.run(["cargo", "build", "--release", "-q", "-p", "microcolony-cli"], cwd=ROOT, check=True)
    return exe


def cli(*args, check=True):
    return subprocess.run([str(cli_binary()), *map(str, args)], capture_output=True, text=True, check=check)


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return rows


def same(a, b):
    """Equal values; a JSON null stands for NaN (serde_json writes NaN as null)."""
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    if a is None and isinstance(b, float) and math.isnan(b):
        return True
    return a == b


def csv_value(text, dtype):
    if dtype == np.bool_:
        return {"true": True, "false": False}[text]
    if dtype == np.int64:
        return int(text)
    return float(text)


@pytest.fixture(scope="module")
def cli_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("cli") / "out"
    # Bright-field frames are observation only; they feed the image-analysis comparison.
    cli("run", "--agarose", AGAROSE, "--seed", SEED, "--max-cells", CELLS, "--threads", 1, "--quiet",
        "--brightfield-every", 1, "--brightfield-size", 160, "--out", out)
    return out


@pytest.fixture(scope="module")
def py_run():
    return mc.run(mc.Config(agarose=AGAROSE), seed=SEED, max_cells=CELLS, threads=1, progress=False)


def test_run_equals_the_cli_value_for_value(cli_run, py_run):
    summary = json.loads((cli_run / "summary.json").read_text())
    # Wall time and speed are measurements of the machine, not of the colony.
    for key in ("wall_time_s", "sphere_steps_per_s"):
        summary.pop(key)
    ours = {k: v for k, v in py_run.summary.items() if k not in ("wall_time_s", "sphere_steps_per_s")}
    assert ours.keys() == summary.keys()
    for k in summary:
        assert same(summary[k], ours[k]), k
    ts = read_csv(cli_run / "timeseries.csv")
    assert list(ts[0].keys()) == list(py_run.timeseries.keys())
    for col, arr in py_run.timeseries.items():
        assert arr.tolist() == [csv_value(r[col], arr.dtype) for r in ts], col
    cells = read_csv(cli_run / "cells.csv")
    assert list(cells[0].keys()) == list(py_run.cells.keys())
    for col, arr in py_run.cells.items():
        assert arr.tolist() == [csv_value(r[col], arr.dtype) for r in cells], col
    # The attributes are the summary's.
    assert py_run.n_cells == summary["cells"] and py_run.area_um2 == summary["area_um2"]
    assert py_run.stop_reason == "max_cells" and py_run.invaded is False
    assert py_run.config == mc.Config(agarose=AGAROSE, seed=SEED, max_cells=CELLS)


def test_arrays_have_the_documented_columns_dtypes_and_units(py_run):
    ts, cells = py_run.timeseries, py_run.cells
    assert list(ts) == list(mc.TIMESERIES_UNITS)
    assert list(cells) == list(mc.CELLS_UNITS)
    n = len(ts["time_min"])
    assert n >= 2 and all(a.shape == (n,) for a in ts.values())
    counts = {"cells", "spheres", "friction_sweeps_max", "friction_unconverged_steps", "steps",
              "rejected_steps", "jump_steps"}
    for col in counts:
        assert ts[col].dtype == np.int64, col
    for col in set(ts) - counts:
        assert ts[col].dtype == np.float64, col
    # Minutes: one row per run.sample_interval_min (1 min) from 0, at the first step after it
    # (a step is dt = 2^-18 h = 2.3e-4 min).
    assert ts["time_min"][0] == 0.0 and np.allclose(np.diff(ts["time_min"]), 1.0, atol=1e-3)
    assert ts["cells"][-1] <= CELLS and ts["area_um2"][-1] > ts["area_um2"][0] > 0
    m = len(cells["x"])
    assert cells["cell_id"].dtype == np.int64 and cells["peripheral"].dtype == np.bool_
    assert all(cells[c].dtype == np.float64 and cells[c].shape == (m,) for c in ("x", "y", "z", "gap"))
    # µm: spheres of radius 0.7 µm rest on the glass.
    assert np.all(np.abs(cells["z"] - 0.7) < 0.2)
    frames = py_run.to_pandas()
    assert frames["timeseries"].shape == (n, len(mc.TIMESERIES_UNITS))
    assert frames["cells"].shape == (m, len(mc.CELLS_UNITS))
    assert frames["summary"]["cells"] == py_run.n_cells


def test_stepping_follows_the_run_and_its_arrays(cli_run):
    sim = mc.Simulation(mc.Config(agarose=AGAROSE, max_cells=CELLS), seed=SEED, threads=1)
    assert sim.time_min == 0.0 and sim.cells == 1 and not sim.invaded
    assert sim.step(10) == 10 and sim.steps == 10 and sim.stop_reason == "interrupted"
    taken = sim.advance_to(5.0)
    assert taken > 0 and 5.0 <= sim.time_min < 5.0 + 1e-3
    while sim.step(20000) == 20000:
        pass
    assert sim.stop_reason == "max_cells" and sim.cells == CELLS
    # Stepping in pieces reaches the same state, bit for bit, as the CLI's uninterrupted run.
    cells = read_csv(cli_run / "cells.csv")
    snap = sim.snapshot()
    for col in ("x", "y", "z", "gap"):
        assert snap[col].tolist() == [float(r[col]) for r in cells], col
    n = sim.spheres
    for name in ("positions", "velocities", "forces"):
        a = getattr(sim, name)
        assert a.shape == (n, 3) and a.dtype == np.float64, name
    assert sim.radii.shape == (n,) and np.all(sim.radii == 0.7)
    ids = sim.cell_ids
    assert ids.dtype == np.uint64 and ids.shape == (n,) and len(set(ids.tolist())) == CELLS
    xyz = np.column_stack([snap["x"], snap["y"], snap["z"]])
    assert sorted(map(tuple, sim.positions.tolist())) == sorted(map(tuple, xyz.tolist()))
    # Copies: changing one changes nothing in the simulation.
    p = sim.positions
    p[:] = 0.0
    assert not np.all(sim.positions == 0.0)


def test_bad_configuration_raises_value_error_with_the_cli_message():
    cases = [
        ({"surface_friction.k0": -1.0}, "surface_friction.k0"),
        ({"agarose": -2}, "agarose.concentration"),
        ({"no_such.key": 1}, "no_such.key"),
        ({"cell.spheres_at_birth": 40}, "cell.spheres_at_birth"),
    ]
    for overrides, key in cases:
        with pytest.raises(ValueError) as e:
            mc.Config(**overrides)
        msg = str(e.value)
        assert key in msg
        # The CLI says the same for the same --set.
        (k, v), = overrides.items()
        k = {"agarose": "agarose.concentration"}.get(k, k)
        r = cli("run", "--set", f"{k}={v}", "--out", "/nonexistent/never", check=False)
        assert r.returncode != 0 and msg in r.stderr, (msg, r.stderr)
    with pytest.raises(ValueError, match="preset"):
        mc.Config(preset="no_such_preset")
    with pytest.raises(ValueError, match="run.max_cells"):
        mc.run(mc.Config(), max_cells=0, progress=False)


def test_config_layers_and_round_trips(tmp_path):
    c = mc.Config(agarose=2.5, **{"surface_friction.k0": 0.5, "surface_friction.scheme": "explicit"})
    assert c["agarose.concentration"] == 2.5 and c["surface_friction.k0"] == 0.5
    assert c["surface_friction.scheme"] == "explicit"
    assert mc.Config(toml=c.to_toml()) == c
    f = tmp_path / "my.toml"
    f.write_text('[agarose]\nconcentration = 3.0\n')
    assert mc.Config(f)["agarose.concentration"] == 3.0
    assert mc.Config(f, agarose=1.0)["agarose.concentration"] == 1.0
    assert mc.Config(preset="literal") != mc.Config()
    assert c.replace(seed=9)["seed"] == 9
    keys = [k for k, _, _ in mc.config_keys()]
    assert "surface_friction.k0" in keys and "agarose.concentration" in keys
    with pytest.raises(KeyError):
        c["nope"]


def test_progress_callback_sees_every_sample():
    seen = []
    r = mc.run(mc.Config(max_cells=4), seed=2, threads=1, progress=seen.append)
    assert [s["time_min"] for s in seen] == r.timeseries["time_min"].tolist()


def interrupt_after(seconds):
    sent = {}

    def fire():
        sent["t"] = time.monotonic()
        os.kill(os.getpid(), signal.SIGINT)

    t = threading.Timer(seconds, fire)
    t.start()
    return t, sent


@pytest.mark.parametrize("how", ["run", "advance_to"])
def test_ctrl_c_stops_within_a_second_and_writes_nothing(tmp_path, monkeypatch, how):
    monkeypatch.chdir(tmp_path)
    timer, sent = interrupt_after(1.5)
    with pytest.raises(KeyboardInterrupt):
        if how == "run":
            mc.run(mc.Config(), seed=1, threads=1, progress=False)
        else:
            mc.Simulation(mc.Config(), seed=1, threads=1).advance_to(10_000.0)
    stopped = time.monotonic()
    timer.join()
    assert stopped - sent["t"] < 1.0
    assert list(tmp_path.iterdir()) == []


def test_analyze_curve_equals_the_cli(tmp_path):
    t = np.arange(0.0, 40.0, 1.0)
    rng = np.random.default_rng(5)
    area = np.exp(np.where(t < 22, 3 + 0.035 * t, 3 + 0.035 * 22 + 0.02 * (t - 22))) * (1 + 0.01 * rng.standard_normal(t.size))
    f = tmp_path / "areas.csv"
    with open(f, "w") as h:
        h.write("time_min,area_um2\n")
        for a, b in zip(t, area):
            h.write(f"{float(a)!r},{float(b)!r}\n")
    cli("analyze", "curve", f, "--out", tmp_path / "fit")
    want = json.loads((tmp_path / "fit" / "fit.json").read_text())
    got = mc.analyze_curve(t, area)
    common = set(got) & set(want)
    assert set(got) <= set(want) and common
    for k in got:
        assert same(want[k], got[k]), k
    with pytest.raises(ValueError, match="area"):
        mc.analyze_curve([0, 1, 2], [1, -1, 2])


def test_analyze_images_equals_the_cli(cli_run, tmp_path):
    frames = cli_run / "brightfield"
    r = cli("analyze", "images", frames, "--pixel-size", 0.2, "--interval", 1, "--out", tmp_path / "a", check=False)
    if r.returncode != 0:
        with pytest.raises(ValueError):
            mc.analyze_images(frames, 0.2, 1.0)
        return
    got = mc.analyze_images(frames, 0.2, 1.0)
    rows = read_csv(tmp_path / "a" / "areas.csv")
    assert list(rows[0]) == list(got["frames"]) == list(mc.FRAMES_UNITS)
    for col, arr in got["frames"].items():
        want = [r[col] if arr.dtype == object else csv_value(r[col], arr.dtype) for r in rows]
        assert arr.tolist() == want, col
    fit_json = tmp_path / "a" / "fit.json"
    if fit_json.exists():
        want = json.loads(fit_json.read_text())
        for k in got["fit"]:
            assert same(want[k], got["fit"][k]), k
    else:
        assert got["fit"] is None


def test_sweep_equals_the_cli(tmp_path):
    spec = tmp_path / "tiny.toml"
    spec.write_text(
        'name = "tiny"\nreplicates = 2\nseed = 1\npreset = "regularized"\n\n'
        '[base]\n"run.max_cells" = 4\n\n[axes]\n"agarose.concentration" = [1.5, 3.0]\n'
    )
    cli("sweep", spec, "-o", tmp_path / "cli", "-j", 1, "--no-figures", "--quiet")
    got = mc.sweep(spec, tmp_path / "py", jobs=1, figures=False)
    assert got["total"] == 4 and len(got["ran"]) == 4 and got["failed"] == []
    assert (tmp_path / "py" / "points.csv").read_text() == (tmp_path / "cli" / "points.csv").read_text()
    again = mc.sweep(spec, tmp_path / "py", jobs=1, figures=False)
    assert again["skipped"] == 4 and again["ran"] == []


def test_example_script_runs(tmp_path):
    out = tmp_path / "fig4-point.png"
    r = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "python" / "fig4_point.py"), "--seeds", "2", "--max-cells", "4",
         "--out", str(out)],
        capture_output=True, text=True, check=True,
    )
    assert "seed 2:" in r.stdout and out.stat().st_size > 1000
