"""One point of the paper's Fig. 4 (area at invasion against agarose concentration) from
Python: a few seeds at one C_a and α, each run to invasion or to a cell limit, and the area at
invasion of each seed plotted with matplotlib.

    python examples/python/fig4_point.py --agarose 1.5 --seeds 4 --max-cells 300 --out fig4-point.png

With the default preset a colony does not invade below 1,000 cells (README), so with small
limits every run stops at the limit: those are drawn as open markers at their area at the stop,
labelled as such, never as invasions.
"""

import argparse

import matplotlib

matplotlib.use("Agg")  # files only; no display needed
import matplotlib.pyplot as plt  # noqa: E402

import microcolony as mc  # noqa: E402


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--agarose", type=float, default=1.5, help="C_a (%%wt)")
    p.add_argument("--alpha", type=float, default=1.0, help="surface_friction.alpha")
    p.add_argument("--seeds", type=int, default=4, help="seeds 1..N")
    p.add_argument("--max-cells", type=int, default=300, help="stop at this many cells")
    p.add_argument("--preset", default=None, help="regularized (default) or literal")
    p.add_argument("--out", default="fig4-point.png", help="the figure (PNG)")
    args = p.parse_args(argv)

    config = mc.Config(
        preset=args.preset,
        agarose=args.agarose,
        max_cells=args.max_cells,
        **{"surface_friction.alpha": args.alpha},
    )
    results = []
    for seed in range(1, args.seeds + 1):
        r = mc.run(config, seed=seed, progress=False)
        what = f"invaded at {r.t_inv_min:.1f} min" if r.invaded else f"no invasion ({r.stop_reason})"
        print(f"seed {seed}: {what}, {r.n_cells} cells, {r.area_um2:.1f} µm²")
        results.append(r)

    fig, ax = plt.subplots(figsize=(4, 3.5))
    invaded = [r for r in results if r.invaded]
    stopped = [r for r in results if not r.invaded]
    ax.plot([args.agarose] * len(invaded), [r.area_um2 for r in invaded], "o", color="C0",
            label="area at invasion")
    ax.plot([args.agarose] * len(stopped), [r.area_um2 for r in stopped], "o", mfc="none",
            color="C1", label=f"no invasion by {args.max_cells} cells (area at the stop)")
    if invaded:
        mean = sum(r.area_um2 for r in invaded) / len(invaded)
        ax.plot([args.agarose], [mean], "_", ms=20, color="k", label="mean at invasion")
    ax.set_xlabel("agarose concentration C_a (%)")
    ax.set_ylabel("colony area (µm²)")
    ax.set_title(f"Fig. 4 point: C_a = {args.agarose} %, α = {args.alpha}, {args.seeds} seeds",
                 fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(args.out, dpi=120)
    print(f"wrote {args.out}")
    return results


if __name__ == "__main__":
    main()
