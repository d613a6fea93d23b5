"""The ParaView output of `microcolony run --vtk-every`, read with the real VTK library.

A short run writes colony.pvd and vtk/frame_*.vtp (raw appended binary, and once inline
base64); VTK's own readers must read every frame, with one point per sphere, one polyline per
cell, the documented arrays, increasing times, and the last frame equal to cells.csv.
"""

import csv
import os
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkIOXML import vtkXMLPolyDataReader

ROOT = Path(__file__).resolve().parents[2]

POINT_ARRAYS = [
    "cell_id", "sphere", "radius", "height", "velocity", "force", "vertical_load",
    "peripheral", "invading_cell", "invading_sphere", "cell_length", "cell_age",
    "founder", "generation", "parent_id",
]


def binary():
    exe = os.environ.get("MICROCOLONY_BIN", str(ROOT / "target" / "release" / "microcolony"))
    if not Path(exe).exists():
        subprocess.run(["cargo", "build", "--release", "-p", "microcolony-cli"], cwd=ROOT, check=True)
    return exe


def run(out, *extra):
    subprocess.run(
        [binary(), "run", "--quiet", "--threads", "1", "--max-cells", "16", "--out", str(out), *extra],
        check=True, capture_output=True,
    )


def read(path):
    r = vtkXMLPolyDataReader()
    r.SetFileName(str(path))
    r.Update()
    assert r.GetErrorCode() == 0, path
    return r.GetOutput()


def point_array(poly, name):
    a = poly.GetPointData().GetArray(name)
    assert a is not None, name
    return vtk_to_numpy(a)


def collection(out):
    root = ET.parse(out / "colony.pvd").getroot()
    assert root.get("type") == "Collection"
    return [(float(d.get("timestep")), out / d.get("file")) for d in root.iter("DataSet")]


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    base = tmp_path_factory.mktemp("vtk")
    raw, b64 = base / "raw", base / "b64"
    run(raw, "--vtk-every", "4")
    run(b64, "--vtk-every", "4", "--vtk-base64")
    return raw, b64


def test_every_frame_reads_with_the_documented_arrays_and_increasing_times(runs):
    raw, _ = runs
    frames = collection(raw)
    times = [t for t, _ in frames]
    assert len(frames) >= 3
    assert all(b > a for a, b in zip(times, times[1:])), times
    assert times[0] == 0.0
    for t, path in frames:
        poly = read(path)
        n = poly.GetNumberOfPoints()
        names = [poly.GetPointData().GetArrayName(i) for i in range(poly.GetPointData().GetNumberOfArrays())]
        assert names == POINT_ARRAYS
        for name in POINT_ARRAYS:
            a = point_array(poly, name)
            assert a.shape[0] == n, name
        assert point_array(poly, "velocity").shape == (n, 3)
        # One polyline per cell, through its spheres in order.
        lines = poly.GetLines()
        ids = point_array(poly, "cell_id")
        assert lines.GetNumberOfCells() == len(np.unique(ids))
        offsets = vtk_to_numpy(lines.GetOffsetsArray())
        conn = vtk_to_numpy(lines.GetConnectivityArray())
        for k in range(len(offsets) - 1):
            pts = conn[offsets[k]:offsets[k + 1]]
            assert len(np.unique(ids[pts])) == 1
            assert list(point_array(poly, "sphere")[pts]) == list(range(len(pts)))
        # The time is also in the file.
        tv = poly.GetFieldData().GetArray("TimeValue")
        assert tv.GetValue(0) == pytest.approx(t)
        assert np.all(point_array(poly, "radius") == pytest.approx(0.7))
        ages = point_array(poly, "cell_age")
        assert np.all(ages >= 0) and np.all(ages <= t + 1e-3)
        assert np.all(point_array(poly, "vertical_load") > 0)


def test_the_last_frame_is_the_stop_and_matches_cells_csv(runs):
    raw, _ = runs
    with open(raw / "summary.json") as f:
        import json
        summary = json.load(f)
    t, last = collection(raw)[-1]
    assert t == pytest.approx(summary["final_time_min"])
    with open(raw / "cells.csv") as f:
        rows = list(csv.DictReader(f))
    poly = read(last)
    assert poly.GetNumberOfPoints() == len(rows)
    assert poly.GetLines().GetNumberOfCells() == summary["final_cells"]
    pts = vtk_to_numpy(poly.GetPoints().GetData())
    col = lambda k: np.array([float(r[k]) for r in rows])
    assert np.allclose(pts[:, 0], col("x"), atol=1e-4)
    assert np.allclose(pts[:, 1], col("y"), atol=1e-4)
    assert np.allclose(pts[:, 2], col("z"), atol=1e-4)
    assert np.allclose(point_array(poly, "height"), col("gap"), atol=1e-5)
    assert list(point_array(poly, "cell_id")) == [int(r["cell_id"]) for r in rows]
    assert list(point_array(poly, "sphere")) == [int(r["sphere"]) for r in rows]
    assert list(point_array(poly, "peripheral")) == [int(r["peripheral"] == "true") for r in rows]
    # No invasion by 16 cells: nobody is flagged.
    assert summary["invaded"] is False
    assert point_array(poly, "invading_cell").sum() == 0
    # Founder generation 0; every generation known (the mothers were all observed).
    gen = point_array(poly, "generation")
    assert gen.min() >= 1 and gen.max() <= 5
    parent = point_array(poly, "parent_id")
    assert np.all(parent >= 1)


def test_inline_base64_reads_to_the_same_data(runs):
    raw, b64 = runs
    a, b = collection(raw), collection(b64)
    assert [t for t, _ in a] == [t for t, _ in b]
    assert b"AppendedData" not in b[-1][1].read_bytes()
    for (_, pa), (_, pb) in zip(a, b):
        pa, pb = read(pa), read(pb)
        assert pa.GetNumberOfPoints() == pb.GetNumberOfPoints()
        for name in POINT_ARRAYS:
            assert np.array_equal(point_array(pa, name), point_array(pb, name)), name


def test_spheres_glyphed_as_in_docs_paraview_have_their_true_size(runs):
    """docs/paraview.md and examples/paraview/colony.py draw a Sphere glyph (radius 0.5) scaled
    by 2 × `radius`: done with VTK's vtkGlyph3D (what ParaView's Glyph filter runs), the spheres
    must reach the glass (z = 0 within the indentation) and be 2a wide."""
    from vtkmodules.vtkFiltersCore import vtkGlyph3D
    from vtkmodules.vtkFiltersSources import vtkSphereSource

    raw, _ = runs
    _, first = collection(raw)[0]
    poly = read(first)
    poly.GetPointData().SetActiveScalars("radius")
    sphere = vtkSphereSource()
    sphere.SetRadius(0.5)
    sphere.SetThetaResolution(32)
    sphere.SetPhiResolution(32)
    glyph = vtkGlyph3D()
    glyph.SetInputData(poly)
    glyph.SetSourceConnection(sphere.GetOutputPort())
    glyph.SetScaleModeToScaleByScalar()
    glyph.SetScaleFactor(2.0)
    glyph.OrientOff()
    glyph.Update()
    xmin, xmax, ymin, ymax, zmin, zmax = glyph.GetOutput().GetBounds()
    pts = vtk_to_numpy(poly.GetPoints().GetData())
    assert zmin == pytest.approx((pts[:, 2] - 0.7).min(), abs=1e-3)
    assert zmin == pytest.approx(0.0, abs=0.05)
    assert zmax - zmin == pytest.approx(1.4, abs=0.05)  # one flat founder: one sphere high
