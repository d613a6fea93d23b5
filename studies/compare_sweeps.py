#!/usr/bin/env python3
"""Are two sweeps of the same configuration the same statistics? For the M9 measures of the
runs that invaded in each sweep's runs.csv: mean ± SEM of both, the difference in units of the
combined standard error z = (m_B - m_A) / sqrt(SEM_A^2 + SEM_B^2), and the two-sample
Kolmogorov-Smirnov distance D with its asymptotic p value. Also how many seeds gave the same
t_inv and cell count in both (the same trajectory to the printed digits).
Usage: compare_sweeps.py SWEEP_A SWEEP_B   (folders written by `microcolony sweep`)"""
import csv, math, os, sys

MEASURES = [
    ("cells_at_invasion", "cells"),
    ("area_at_invasion_um2", "area (µm²)"),
    ("d_inv", "d_inv"),
    ("density_per_um2", "density (1/µm²)"),
    ("t_inv_min", "t_inv (min)"),
]


def load(folder):
    with open(os.path.join(folder, "runs.csv")) as f:
        rows = [r for r in csv.DictReader(f) if r["status"] == "ok"]
    return {r["seed"]: r for r in rows}


def values(rows, key):
    return [float(r[key]) for r in rows.values() if r["invaded"] == "true" and r[key] != ""]


def mean_sem(v):
    m = sum(v) / len(v)
    sd = math.sqrt(sum((x - m) ** 2 for x in v) / (len(v) - 1))
    return m, sd / math.sqrt(len(v))


def ks(a, b):
    """Two-sample KS distance and its asymptotic p value (Kolmogorov's series)."""
    a, b = sorted(a), sorted(b)
    i = j = 0
    d = 0.0
    while i < len(a) and j < len(b):
        x = min(a[i], b[j])
        while i < len(a) and a[i] <= x:
            i += 1
        while j < len(b) and b[j] <= x:
            j += 1
        d = max(d, abs(i / len(a) - j / len(b)))
    ne = len(a) * len(b) / (len(a) + len(b))
    lam = (math.sqrt(ne) + 0.12 + 0.11 / math.sqrt(ne)) * d
    if lam < 0.3:
        return d, 1.0  # the series converges slowly there, and P(K > 0.3) = 1 - 1e-5
    p = 2 * sum((-1) ** (k - 1) * math.exp(-2 * k * k * lam * lam) for k in range(1, 101))
    return d, min(max(p, 0.0), 1.0)


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    a, b = load(sys.argv[1]), load(sys.argv[2])
    print(f"A = `{sys.argv[1]}` ({len(a)} runs), B = `{sys.argv[2]}` ({len(b)} runs)\n")
    print("| measure | A: mean ± SEM (n) | B: mean ± SEM (n) | B − A | z | KS D | KS p |")
    print("|---|---|---|---|---|---|---|")
    for key, name in MEASURES:
        va, vb = values(a, key), values(b, key)
        (ma, sa), (mb, sb) = mean_sem(va), mean_sem(vb)
        z = (mb - ma) / math.hypot(sa, sb)
        d, p = ks(va, vb)
        print(
            f"| {name} | {ma:.4g} ± {sa:.2g} ({len(va)}) | {mb:.4g} ± {sb:.2g} ({len(vb)}) "
            f"| {mb - ma:+.3g} | {z:+.2f} | {d:.3f} | {p:.2f} |"
        )
    common = set(a) & set(b)
    same = sum(
        1
        for s in common
        if a[s]["t_inv_min"] == b[s]["t_inv_min"]
        and a[s]["cells_at_invasion"] == b[s]["cells_at_invasion"]
    )
    print(f"\n{same} of {len(common)} common seeds gave the same t_inv and cell count in both.")


if __name__ == "__main__":
    main()
