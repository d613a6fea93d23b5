#!/usr/bin/env python3
"""Per point of a sweep folder (runs/*.json): how many runs invaded while small (<= SMALL cells,
default 16: the lone-cell / few-cell buckling of docs/results/mechanism.md) and mean ± SEM of the
M9 statistics over all runs and over the runs that invaded large. Usage: split_small.py SWEEP_DIR [SMALL]"""
import json, math, os, sys, glob
from collections import defaultdict

d = sys.argv[1]
small = int(sys.argv[2]) if len(sys.argv) > 2 else 16
pts = defaultdict(list)
for f in sorted(glob.glob(os.path.join(d, "runs", "*.json"))):
    r = json.load(open(f))
    if r.get("status") == "ok" and r.get("invaded"):
        pts[tuple(v for _, v in r["params"]) + ((r["variant"],) if r.get("variant") else ())].append(r)

def ms(v, fmt):
    if not v:
        return "–"
    m = sum(v) / len(v)
    if len(v) < 2:
        return fmt.format(m)
    se = math.sqrt(sum((x - m) ** 2 for x in v) / (len(v) - 1) / len(v))
    return (fmt + " ± " + fmt).format(m, se)

names = None
for f in glob.glob(os.path.join(d, "runs", "*.json"))[:1]:
    names = [k for k, _ in json.load(open(f))["params"]]
print("| " + " | ".join(names or ["point"]) + f" | n | small (≤ {small}) | cells (all) | cells (large) | area µm² (large) | d_inv (large) | density 1/µm² (large) |")
print("|" + "---|" * (len(names or [1]) + 7))
def key(k):
    return tuple(float(x) if x.replace('.', '', 1).isdigit() else 0 for x in k[:len(names or [])])
for k in sorted(pts, key=key):
    rs = pts[k]
    big = [r for r in rs if r["cells_at_invasion"] > small]
    print("| " + " | ".join(k[:len(names or [])]) + f" | {len(rs)} | {len(rs) - len(big)} | "
          f"{ms([r['cells_at_invasion'] for r in rs], '{:.0f}')} | {ms([r['cells_at_invasion'] for r in big], '{:.0f}')} | "
          f"{ms([r['area_at_invasion_um2'] for r in big], '{:.0f}')} | {ms([r['d_inv'] for r in big], '{:.2f}')} | "
          f"{ms([r['density_per_um2'] for r in big], '{:.3f}')} |")
