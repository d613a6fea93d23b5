#!/usr/bin/env python3
"""Summarise run folders named ROW-SEED (each with summary.json) into a markdown table:
mean ± SEM of cells, area, d_inv, density and t_inv at invasion, invaded fraction, wall time."""
import json, math, os, sys, glob
from collections import defaultdict

out = sys.argv[1] if len(sys.argv) > 1 else "runs/findings"
rows = defaultdict(list)
for d in sorted(glob.glob(os.path.join(out, "*-*"))):
    f = os.path.join(d, "summary.json")
    if not os.path.isfile(f):
        continue
    name = os.path.basename(d).rsplit("-", 1)[0]
    rows[name].append(json.load(open(f)))

def ms(v):
    v = [x for x in v if x is not None]
    if not v:
        return "–"
    m = sum(v) / len(v)
    if len(v) < 2:
        return f"{m:.3g}"
    sd = math.sqrt(sum((x - m) ** 2 for x in v) / (len(v) - 1))
    return f"{m:.3g} ± {sd / math.sqrt(len(v)):.2g}"

print("| row | n | invaded | cells at invasion (each) | cells mean ± SEM | area (µm²) | d_inv | density (1/µm²) | t_inv (min) | wall s (mean) |")
print("|---|---|---|---|---|---|---|---|---|---|")
for name, rs in rows.items():
    inv = [r for r in rs if r["invaded"]]
    each = ", ".join(str(r["cells"]) if r["invaded"] else f">{r['final_cells']}" for r in rs)
    wall = sum(r["wall_time_s"] for r in rs) / len(rs)
    print(f"| {name} | {len(rs)} | {len(inv)}/{len(rs)} | {each} | {ms([r['cells'] for r in inv])} | "
          f"{ms([r['area_um2'] for r in inv])} | {ms([r['d_inv'] for r in inv])} | "
          f"{ms([r['density_per_um2'] for r in inv])} | {ms([r['t_inv_min'] for r in inv])} | {wall:.1f} |")
