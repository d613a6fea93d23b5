#!/usr/bin/env python3
"""Write the W2 sphere positions of microcolony as a LAMMPS data file (Python 3 stdlib only).

W2 is `microcolony bench --workload W2`: `builders::dense_colony(&Config::default(), 2000)`
advanced 2,000 steps.  This script replays crates/core/src/builders.rs operation by operation
(same float arithmetic, same sort order), so the 24,000 centres are the ones our bench starts from.

Units (LAMMPS `units lj`, see README.md):
    length 1 = 1 um, force 1 = 1 nN, mass 1 = 1e-6 nN h^2/um (our default sphere mass),
    hence time 1 = sqrt(m L / F) = 1e-3 h and pressure/modulus 1 = 1 nN/um^2 = 1 kPa.

The file has `atom_style sphere` Atoms lines (id type diameter density x y z) and a
`Molecules` section (id cell-index+1) that in.w2 reads through `fix property/atom mol`,
so that `neigh_modify exclude molecule/intra all` can drop same-cell pairs (variant "inter").

It also prints the neighbour statistics of the configuration (pairs within the LAMMPS
cutoff d + skin, split into same-cell and other-cell pairs, and touching pairs), so the
contact density can be compared with what LAMMPS reports as `Ave neighs/atom`.
"""

import argparse
import math
import sys


def dense_colony(cells, diameter, birth_length, spheres_at_birth, n=12):
    """Return (centres, cell_index) as builders::dense_colony builds them, before it re-orders
    the cells along a Z-order curve (which moves no sphere and keeps every cell whole, so the
    contact set and the same-cell exclusion are the same)."""
    d = diameter
    a = 0.5 * d
    nb = float(spheres_at_birth)
    # Rest length in the middle of the 12-sphere range; rest spacing as the model computes it.
    l = birth_length * (1.0 + (float(n) - nb + 0.5) / nb)
    s0 = (l - d) / float(n - 1)
    pitch_x = l + 0.02
    pitch_y = 0.98 * d
    area = float(cells) * pitch_x * pitch_y
    radius = math.sqrt(area / math.pi) * 1.05
    rows = math.ceil(radius / pitch_y)
    cols = math.ceil(radius / pitch_x) + 1
    slots = []
    for iy in range(-rows, rows + 1):
        offset = 0.0 if iy % 2 == 0 else 0.5 * pitch_x  # rem_euclid(2) == Python % for ints
        for ix in range(-cols, cols + 1):
            x, y = float(ix) * pitch_x + offset, float(iy) * pitch_y
            slots.append((x * x + y * y, x, y))
    slots.sort()  # total order on (r^2, x, y), as the Rust sort_by chain
    if len(slots) < cells:
        sys.exit(f"only {len(slots)} slots for {cells} cells")
    centres, owner = [], []
    for k, (_, x, y) in enumerate(slots[:cells]):
        for j in range(n):
            centres.append((x + (float(j) - 0.5 * float(n - 1)) * s0, y, a))
            owner.append(k)
    geom = dict(length=l, spacing=s0, pitch_x=pitch_x, pitch_y=pitch_y, disk_radius=radius)
    return centres, owner, geom


def neighbour_stats(centres, owner, cutoff, touch):
    """Per-sphere counts of neighbours within `cutoff` and `touch` (full lists), via a 2-d bin grid."""
    inv = 1.0 / cutoff
    bins = {}
    for i, (x, y, _) in enumerate(centres):
        bins.setdefault((math.floor(x * inv), math.floor(y * inv)), []).append(i)
    c2, t2 = cutoff * cutoff, touch * touch
    same = other = same_t = other_t = 0
    for (bx, by), members in bins.items():
        near = []
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                near.extend(bins.get((bx + dx, by + dy), ()))
        for i in members:
            xi, yi, zi = centres[i]
            oi = owner[i]
            for j in near:
                if j == i:
                    continue
                xj, yj, zj = centres[j]
                r2 = (xi - xj) ** 2 + (yi - yj) ** 2 + (zi - zj) ** 2
                if r2 < c2:
                    if owner[j] == oi:
                        same += 1
                        same_t += r2 < t2
                    else:
                        other += 1
                        other_t += r2 < t2
    n = float(len(centres))
    return dict(
        same_cell_within_cutoff=same / n,
        other_cell_within_cutoff=other / n,
        same_cell_touching=same_t / n,
        other_cell_touching=other_t / n,
    )


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("-o", "--output", default="w2.data", help="data file to write (default w2.data)")
    p.add_argument("--cells", type=int, default=2000, help="cells (W2: 2000)")
    p.add_argument("--diameter", type=float, default=1.4, help="sphere diameter, um (cell.diameter)")
    p.add_argument("--birth-length", type=float, default=3.47, help="cell.birth_length, um")
    p.add_argument("--spheres-at-birth", type=int, default=8, help="cell.spheres_at_birth")
    p.add_argument("--mass", type=float, default=1.0,
                   help="sphere mass in LJ mass units (1 = our 1e-6 nN h^2/um)")
    p.add_argument("--skin", type=float, default=0.3, help="neighbour skin, um (dynamics.neighbour_skin)")
    p.add_argument("--no-stats", action="store_true", help="skip the neighbour statistics")
    args = p.parse_args()

    centres, owner, geom = dense_colony(args.cells, args.diameter, args.birth_length, args.spheres_at_birth)
    d = args.diameter
    vol = math.pi / 6.0 * d ** 3
    density = args.mass / vol  # LAMMPS atom_style sphere: mass = density * pi/6 * d^3 (3-d)
    xs = [c[0] for c in centres]
    ys = [c[1] for c in centres]
    margin = 5.0 * d
    with open(args.output, "w") as f:
        f.write(f"microcolony W2: {args.cells} cells x 12 spheres, units lj (1 = um, nN, 1e-6 nN h^2/um, 1e-3 h)\n\n")
        f.write(f"{len(centres)} atoms\n1 atom types\n\n")
        f.write(f"{min(xs) - margin:.6f} {max(xs) + margin:.6f} xlo xhi\n")
        f.write(f"{min(ys) - margin:.6f} {max(ys) + margin:.6f} ylo yhi\n")
        f.write(f"{-5.0 * d:.6f} {5.0 * d:.6f} zlo zhi\n\n")
        f.write("Atoms # sphere\n\n")
        for i, (x, y, z) in enumerate(centres):
            f.write(f"{i + 1} 1 {d:.10g} {density:.10g} {x:.12g} {y:.12g} {z:.12g}\n")
        f.write("\nMolecules\n\n")
        for i, k in enumerate(owner):
            f.write(f"{i + 1} {k + 1}\n")

    print(f"wrote {args.output}: {len(centres)} spheres in {args.cells} cells", file=sys.stderr)
    print("geometry: cell length {length:.4f} um, sphere spacing {spacing:.4f} um, "
          "x pitch {pitch_x:.4f} um, row pitch {pitch_y:.4f} um, slot disk radius {disk_radius:.2f} um"
          .format(**geom), file=sys.stderr)
    print(f"sphere density {density:.6g} (mass {args.mass:g} LJ units)", file=sys.stderr)
    if not args.no_stats:
        s = neighbour_stats(centres, owner, d + args.skin, d)
        print(f"neighbours per sphere within {d + args.skin:g} um (full list; a LAMMPS half list has half): "
              f"other-cell {s['other_cell_within_cutoff']:.2f}, same-cell {s['same_cell_within_cutoff']:.2f}, "
              f"all {s['other_cell_within_cutoff'] + s['same_cell_within_cutoff']:.2f}", file=sys.stderr)
        print(f"touching (< {d:g} um): other-cell {s['other_cell_touching']:.2f}, "
              f"same-cell {s['same_cell_touching']:.2f}", file=sys.stderr)


if __name__ == "__main__":
    main()
