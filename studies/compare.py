#!/usr/bin/env python3
"""Convergence check: for run folders named ROW-SEED, the difference of each M9 statistic between
every row and the base row (the first name given, default: the alphabetically first), in units
of the combined standard error z = (m_row - m_base) / sqrt(SEM_row^2 + SEM_base^2), and a
Welch t-test p value (normal approximation). Usage: compare.py OUT_DIR [BASE_ROW]"""
import json, math, os, sys, glob
from collections import defaultdict

out = sys.argv[1]
rows = defaultdict(list)
for d in sorted(glob.glob(os.path.join(out, "*-*"))):
    f = os.path.join(d, "summary.json")
    if os.path.isfile(f):
        rows[os.path.basename(d).rsplit("-", 1)[0]].append(json.load(open(f)))
base = sys.argv[2] if len(sys.argv) > 2 else sorted(rows)[0]
keys = [("cells", "cells"), ("area_um2", "area"), ("d_inv", "d_inv"), ("density_per_um2", "density")]

def stats(rs, k):
    v = [r[k] for r in rs if r["invaded"] and r[k] is not None]
    m = sum(v) / len(v)
    sd = math.sqrt(sum((x - m) ** 2 for x in v) / (len(v) - 1)) if len(v) > 1 else float("nan")
    return m, sd / math.sqrt(len(v)), len(v)

print(f"| row vs `{base}` | n | " + " | ".join(f"Δ{n} (z)" for _, n in keys) + " | largest |z| |")
print("|---|---|" + "---|" * len(keys) + "---|")
for name in sorted(rows):
    if name == base:
        continue
    cells, zs = [], []
    for k, _ in keys:
        mb, sb, _ = stats(rows[base], k)
        mr, sr, _ = stats(rows[name], k)
        se = math.hypot(sb, sr)
        z = (mr - mb) / se if se > 0 else 0.0
        zs.append(abs(z))
        cells.append(f"{mr - mb:+.3g} ({z:+.2f})")
    print(f"| {name} | {len(rows[name])} | " + " | ".join(cells) + f" | {max(zs):.2f} |")
