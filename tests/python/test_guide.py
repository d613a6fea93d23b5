"""docs/guide.md cannot rot: every `sh` and `python` block runs, in order, in one empty folder,
with the `microcolony` under test first on the PATH; only the blocks fenced `console` are not run
(installing, and ParaView, which the build machine lacks). Then every column of the tables the
commands wrote, and every top-level key of summary.json, must be named in the guide."""

import csv
import json
import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
GUIDE = ROOT / "docs" / "guide.md"


def blocks():
    out, lang, lines = [], None, []
    for line in GUIDE.read_text().splitlines():
        if lang is None:
            m = re.match(r"^```(\w+)\s*$", line)
            if m:
                lang, lines = m.group(1), []
        elif line == "```":
            out.append((lang, "\n".join(lines)))
            lang = None
        else:
            lines.append(line)
    assert lang is None, "an unclosed fence in the guide"
    return out


def documented_names():
    """Every inline `code` name of the guide's prose and tables (fenced blocks left out)."""
    prose = re.sub(r"^```.*?^```$", "", GUIDE.read_text(), flags=re.S | re.M)
    named = set(re.findall(r"`([^`\n]+)`", prose))
    return named | {n.strip() for group in named for n in group.split(",")}


def binary():
    exe = Path(os.environ.get("MICROCOLONY_BIN", ROOT / "target" / "release" / "microcolony"))
    if not exe.exists():
        subprocess.run(["cargo", "build", "--release", "-p", "microcolony-cli"], cwd=ROOT, check=True)
    return exe


def test_every_command_of_the_guide_runs_and_every_output_column_is_documented(tmp_path):
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    (bin_dir / "microcolony").symlink_to(binary())
    work = tmp_path / "work"
    work.mkdir()
    env = dict(os.environ, PATH=f"{bin_dir}{os.pathsep}{os.environ['PATH']}")
    found = blocks()
    assert [lang for lang, _ in found if lang not in ("sh", "python")] == ["console", "console"]
    ran = 0
    for lang, code in found:
        if lang == "sh":
            cmd = ["bash", "-euo", "pipefail", "-c", code]
        elif lang == "python":
            cmd = [sys.executable, "-c", code]
        else:
            continue
        r = subprocess.run(cmd, cwd=work, env=env, capture_output=True, text=True, timeout=900)
        assert r.returncode == 0, f"guide block failed:\n{code}\n--- stdout\n{r.stdout}\n--- stderr\n{r.stderr}"
        ran += 1
    assert ran == len(found) - 2

    named = documented_names()

    def documented(name):
        return name in named

    tables = {
        "runs/first/cells.csv": [],
        "runs/first/timeseries.csv": [],
        # Axis keys (here agarose.concentration) are "one column per axis key".
        "runs/mini/points.csv": ["."],
        "runs/mini/runs.csv": ["."],
        "runs/mini/profiles.csv": ["."],
        "runs/bf/analysis/areas.csv": [],
        "runs/bf/brightfield/frames.csv": [],
        "runs/movie/frames/index.csv": [],
    }
    missing = []
    for rel, skip in tables.items():
        with open(work / rel) as f:
            header = next(csv.reader(f))
        for col in header:
            if any(s in col for s in skip):
                continue
            if not documented(col):
                missing.append(f"{rel}: {col}")
    summary = json.loads((work / "runs/first/summary.json").read_text())
    missing += [f"summary.json: {k}" for k in summary if not documented(k)]
    assert not missing, "columns the guide does not name:\n" + "\n".join(missing)
    # The movie and the views exist, and the guide's claims about them hold.
    render = work / "runs/movie/render"
    assert (render / "top_00000.png").exists() and (render / "side_00000.png").exists()
    assert (render / "top.gif").exists() or (render / "top.mp4").exists()
