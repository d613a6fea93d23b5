#!/usr/bin/env python3
"""Summarise run folders named ROW-SEED (summary.json, timeseries.csv) into markdown tables:
how each run stopped (invasion, cell limit, numerical failure), the M9 measures of the runs
that invaded, the footprint area and density at the stop of the runs stopped by the cell limit
(all at the same cell count, so comparable), the largest axial strain, the friction solve, and
each row against the base row (first in the rows file, or --base NAME) on the seeds both have:
delta and z = delta / sqrt(SEM_row^2 + SEM_base^2).
Usage: studies/rows_table.py OUT_DIR [ROWS_FILE] [--base NAME]"""
import csv, glob, json, math, os, sys
from collections import OrderedDict

args = [a for a in sys.argv[1:] if not a.startswith("--")]
out = args[0]
order = []
if len(args) > 1:
    for line in open(args[1]):
        line = line.strip()
        if line and not line.startswith("#"):
            order.append(line.split("|", 1)[0])
base = None
if "--base" in sys.argv:
    base = sys.argv[sys.argv.index("--base") + 1]

rows = OrderedDict((n, {}) for n in order)
for d in sorted(glob.glob(os.path.join(out, "*-*"))):
    f = os.path.join(d, "summary.json")
    if not os.path.isfile(f):
        continue
    name, seed = os.path.basename(d).rsplit("-", 1)
    s = json.load(open(f))
    strain = 0.0
    ts = os.path.join(d, "timeseries.csv")
    if os.path.isfile(ts):
        for r in csv.DictReader(open(ts)):
            try:
                strain = max(strain, float(r["max_axial_strain"]))
            except (KeyError, ValueError):
                pass
    s["_strain"] = strain
    rows.setdefault(name, {})[int(seed)] = s
if base is None and rows:
    base = next(iter(rows))

def stats(v):
    v = [x for x in v if x is not None]
    if not v:
        return None
    m = sum(v) / len(v)
    sem = math.sqrt(sum((x - m) ** 2 for x in v) / (len(v) - 1)) / math.sqrt(len(v)) if len(v) > 1 else float("nan")
    return m, sem, len(v)

def fmt(st, p=3):
    if st is None:
        return "–"
    m, sem, n = st
    return f"{m:.{p}g}" if math.isnan(sem) else f"{m:.{p}g} ± {sem:.2g}"

def at_limit(s):
    return s["stop_reason"] == "max_cells"

print("| row | n | invaded | cell limit | numerical failure | cells at invasion (each) | area at invasion (µm²) | density at invasion | d_inv | area at the cell limit (µm²) | density at the cell limit | largest strain | sweeps/step | wall s |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
for name, by_seed in rows.items():
    rs = [by_seed[k] for k in sorted(by_seed)]
    if not rs:
        continue
    inv = [r for r in rs if r["invaded"]]
    lim = [r for r in rs if at_limit(r)]
    fail = [r for r in rs if r["stop_reason"] == "numerical_failure"]
    each = ", ".join(str(r["cells"]) if r["invaded"] else (f"fail@{r['final_cells']}" if r["stop_reason"] == "numerical_failure" else f">{r['final_cells']}") for r in rs)
    sweeps = stats([r.get("friction_solve", {}).get("mean_sweeps") for r in rs])
    print(f"| {name} | {len(rs)} | {len(inv)} | {len(lim)} | {len(fail)} | {each} | "
          f"{fmt(stats([r['area_um2'] for r in inv]))} | {fmt(stats([r['density_per_um2'] for r in inv]))} | "
          f"{fmt(stats([r['d_inv'] for r in inv]))} | {fmt(stats([r['area_um2'] for r in lim]))} | "
          f"{fmt(stats([r['density_per_um2'] for r in lim]))} | {fmt(stats([r['_strain'] for r in rs]), 2)} | "
          f"{fmt(sweeps, 2)} | {sum(r['wall_time_s'] for r in rs) / len(rs):.0f} |")

if base in rows and len(rows) > 1:
    print()
    print(f"Against `{base}` on the seeds both have (runs stopped at the cell limit): Δ = mean(row) − mean(base), z = Δ/√(SEM²+SEM_base²), and the paired z_p = mean(per-seed difference)/SEM(per-seed differences), in brackets [relative Δ, z, z_p]:")
    print()
    print("| row | seeds | Δ area [rel, z, z_p] | Δ density [rel, z, z_p] | Δ largest strain [z, z_p] | largest |z| | largest |z_p| |")
    print("|---|---|---|---|---|---|---|")
    b = rows[base]
    for name, by_seed in rows.items():
        if name == base:
            continue
        seeds = [k for k in by_seed if k in b and at_limit(by_seed[k]) and at_limit(b[k])]
        if len(seeds) < 2:
            print(f"| {name} | {len(seeds)} | – | – | – | – | – |")
            continue
        cells = []
        zs, zps = [], []
        for key in ["area_um2", "density_per_um2", "_strain"]:
            x = stats([by_seed[k][key] for k in seeds])
            y = stats([b[k][key] for k in seeds])
            d = x[0] - y[0]
            se = math.sqrt(x[1] ** 2 + y[1] ** 2)
            z = d / se if se > 0 else float("inf")
            diffs = stats([by_seed[k][key] - b[k][key] for k in seeds])
            zp = diffs[0] / diffs[1] if diffs[1] > 0 else (0.0 if diffs[0] == 0 else float("inf"))
            zs.append(abs(z))
            zps.append(abs(zp))
            if key == "_strain":
                cells.append(f"{d:+.3g} [{z:+.2f}, {zp:+.2f}]")
            else:
                cells.append(f"{d:+.3g} [{100 * d / y[0]:+.1f} %, {z:+.2f}, {zp:+.2f}]")
        print(f"| {name} | {len(seeds)} | " + " | ".join(cells) + f" | {max(zs):.2f} | {max(zps):.2f} |")
