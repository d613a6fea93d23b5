#!/usr/bin/env bash
# Redo the W2 comparison: LAMMPS pair gran/hertz/history on the same 24,000 spheres vs microcolony.
#
#   bench/lammps/run.sh                 # install lammps if missing, run everything, print the table
#
# Environment knobs (all optional):
#   REPEATS=3          LAMMPS runs per (variant, ranks); the median Loop time is reported
#   VARIANTS="inter all"  inter = same-cell pairs excluded (our contact set; the fair one)
#                         all   = every pair interacts (LAMMPS then also does the same-cell pairs)
#   RANKS="1 2"        MPI rank counts (2 needs mpirun; skipped with a note otherwise)
#   OURS=1             0 skips our side;  OURS_REPEATS=1 runs of ours per thread count
#   LMP=/path/to/lmp   LAMMPS binary to use (default: detect lmp, lmp_serial, lmp_stable, lmp_mpi)
#   WORKDIR=dir        where the data file and logs go (default: a fresh temp dir, kept)
#   NO_INSTALL=1       never call apt-get
#   SKIN=0.2 EVERY=10  LAMMPS's Verlet skin and fixed rebuild period (ours, the default: 194
#                      builds in 2,000 steps; SKIN=0.3 EVERY=18 is ours at skin 0.3, 115 builds,
#                      and LAMMPS's fastest here). Our side runs with dynamics.neighbour_skin=$SKIN
#                      (any skin gives ours the same bits, decision 0011).
#   OURS_SKIN=$SKIN    our skin, when each side should run at its own best
set -euo pipefail

HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ROOT="$(cd "$HERE/../.." && pwd)"
REPEATS="${REPEATS:-3}"
VARIANTS="${VARIANTS:-inter all}"
RANKS="${RANKS:-1 2}"
OURS="${OURS:-1}"
OURS_REPEATS="${OURS_REPEATS:-1}"
SKIN="${SKIN:-0.2}"
EVERY="${EVERY:-10}"
OURS_SKIN="${OURS_SKIN:-$SKIN}"
STEPS=2000          # W2
SPHERES=24000       # W2 (checked against the data file below)

say() { printf '== %s\n' "$*" >&2; }
die() { printf 'error: %s\n' "$*" >&2; exit 1; }

command -v python3 >/dev/null || die "python3 is needed (make_data.py and parsing use only its standard library)"

# --- LAMMPS --------------------------------------------------------------------------------------
find_lmp() {
    local c
    for c in lmp lmp_serial lmp_stable lmp_mpi; do
        if command -v "$c" >/dev/null 2>&1; then command -v "$c"; return 0; fi
    done
    return 1
}
if [[ -z "${LMP:-}" ]]; then
    if ! LMP="$(find_lmp)"; then
        [[ "${NO_INSTALL:-0}" != 1 ]] || die "no LAMMPS binary found (lmp, lmp_serial, lmp_stable, lmp_mpi) and NO_INSTALL=1"
        command -v apt-get >/dev/null || die "no LAMMPS binary found and no apt-get; install LAMMPS and set LMP=/path/to/lmp"
        SUDO=""
        if [[ "$(id -u)" != 0 ]]; then
            command -v sudo >/dev/null || die "installing lammps needs root (or sudo); or set LMP=/path/to/lmp"
            SUDO="sudo"
        fi
        say "installing Debian's lammps (apt-get update && apt-get install -y lammps)"
        $SUDO apt-get update
        $SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y lammps
        LMP="$(find_lmp)" || die "apt-get installed lammps but no lmp binary is on PATH"
    fi
fi
[[ -x "$LMP" ]] || die "LMP=$LMP is not an executable"
LMP_HELP="$("$LMP" -h 2>/dev/null || true)"
LMP_VERSION="$(sed -n 's/^Large-scale Atomic\/Molecular Massively Parallel Simulator - //p' <<<"$LMP_HELP" | head -1)"
PKG_VERSION="$(dpkg-query -W -f='${Version}' lammps 2>/dev/null || echo '?')"
grep -q 'gran/hertz/history' <<<"$LMP_HELP" || die "$LMP has no pair style gran/hertz/history (GRANULAR package)"
say "LAMMPS: $LMP ($LMP_VERSION; Debian package $PKG_VERSION)"

NCORES="$(env -u OMP_NUM_THREADS -u OMP_THREAD_LIMIT nproc)"
MPIRUN=""
MPIFLAGS=()
if command -v mpirun >/dev/null 2>&1; then
    MPIRUN="$(command -v mpirun)"
    if grep -q 'Open MPI' <<<"$("$MPIRUN" --version 2>&1 || true)"; then
        # Open MPI refuses root unless told; allow more ranks than cores only where needed
        if [[ "$(id -u)" == 0 ]]; then
            export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
        fi
        MPIFLAGS=(--bind-to none)
        if [[ "$NCORES" -lt 2 ]]; then MPIFLAGS+=(--oversubscribe); fi
    fi
fi
export OMP_NUM_THREADS=1   # (GNU nproc honours OMP_NUM_THREADS, hence NCORES above)

# --- data ----------------------------------------------------------------------------------------
WORKDIR="${WORKDIR:-$(mktemp -d -t w2-lammps.XXXXXX)}"
mkdir -p "$WORKDIR"
say "work dir: $WORKDIR"
python3 "$HERE/make_data.py" -o "$WORKDIR/w2.data"
n_atoms="$(awk '/ atoms$/ {print $1; exit}' "$WORKDIR/w2.data")"
[[ "$n_atoms" == "$SPHERES" ]] || die "data file has $n_atoms spheres, W2 has $SPHERES"

# parse a LAMMPS log: prints "loop_s cpu_pct ave_neighs builds"
parse_log() {
    python3 - "$1" <<'EOF'
import re, sys
t = open(sys.argv[1]).read()
loop = re.search(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms", t)
if not loop:
    sys.exit("no 'Loop time' line in " + sys.argv[1])
cpu = re.search(r"([0-9.]+)% CPU use", t)
neigh = re.search(r"Ave neighs/atom = ([0-9.eE+-]+)", t)
builds = re.search(r"Neighbor list builds = (\d+)", t)
print(loop.group(1), cpu.group(1) if cpu else "nan", neigh.group(1) if neigh else "nan",
      builds.group(1) if builds else "nan")
EOF
}
median() { python3 -c 'import statistics,sys; print(statistics.median(float(x) for x in sys.argv[1:]))' "$@"; }
ns_per() { python3 -c "import sys; print('%.1f' % (float(sys.argv[1]) * 1e9 / ($SPHERES * $STEPS)))" "$1"; }

declare -A LNS LNEIGH LBUILDS LCPU
for variant in $VARIANTS; do
    for np in $RANKS; do
        if [[ "$np" != 1 && -z "$MPIRUN" ]]; then
            say "no mpirun: skipping LAMMPS on $np ranks (apt-get install openmpi-bin)"
            continue
        fi
        loops=()
        cpus=()
        for ((r = 1; r <= REPEATS; r++)); do
            log="$WORKDIR/log.$variant.np$np.$r"
            cmd=("$LMP" -in "$HERE/in.w2" -log "$log" -screen none
                 -var data "$WORKDIR/w2.data" -var variant "$variant" -var steps "$STEPS"
                 -var skin "$SKIN" -var every "$EVERY")
            if [[ "$np" != 1 ]]; then cmd=("$MPIRUN" -np "$np" "${MPIFLAGS[@]}" "${cmd[@]}"); fi
            if ! (cd "$WORKDIR" && "${cmd[@]}") >"$log.out" 2>&1; then
                tail -20 "$log.out" "$log" >&2 || true
                die "LAMMPS failed ($variant, $np ranks); see $log"
            fi
            parsed="$(parse_log "$log")" || die "could not parse $log"
            read -r loop cpu neigh builds <<<"$parsed"
            say "LAMMPS $variant np=$np run $r: loop $loop s ($(ns_per "$loop") ns/sphere-step), ${cpu}% CPU, Ave neighs/atom $neigh, $builds builds"
            loops+=("$loop")
            cpus+=("$cpu")
        done
        LNS[$variant,$np]="$(ns_per "$(median "${loops[@]}")")"
        LCPU[$variant,$np]="$(median "${cpus[@]}")"
        LNEIGH[$variant]="$(printf '%.2f' "$neigh")"
        LBUILDS[$variant]="$builds"
    done
done

# --- ours ----------------------------------------------------------------------------------------
declare -A ONS
if [[ "$OURS" == 1 ]]; then
    if command -v cargo >/dev/null 2>&1; then
        say "building ours (cargo build --release -p microcolony-cli)"
        if (cd "$ROOT" && cargo build --release -q -p microcolony-cli) >&2; then
            for th in $RANKS; do
                vals=()
                for ((r = 1; r <= OURS_REPEATS; r++)); do
                    out="$WORKDIR/ours.t$th.$r.json"
                    if (cd "$ROOT" && cargo run --release -q -p microcolony-cli -- bench --workload W2 --json --threads "$th" --set "dynamics.neighbour_skin=$OURS_SKIN") >"$out" 2>"$out.err"; then
                        v="$(python3 -c 'import json,sys; r=[x for x in json.load(open(sys.argv[1])) if x["workload"]=="W2"][0]; print("%.1f %d %d" % (r["ns_per_sphere_step"], r["spheres"], r["neighbour_builds"]))' "$out")" \
                            || { say "note: could not parse $out"; continue; }
                        read -r ns sph nb <<<"$v"
                        [[ "$sph" == "$SPHERES" ]] || say "note: ours reports $sph spheres, expected $SPHERES"
                        say "ours threads=$th run $r: $ns ns/sphere-step, $nb neighbour builds"
                        vals+=("$ns")
                    else
                        say "note: 'microcolony bench --workload W2 --threads $th' failed (see $out.err); continuing"
                        tail -5 "$out.err" >&2 || true
                    fi
                done
                if [[ ${#vals[@]} -gt 0 ]]; then ONS[$th]="$(median "${vals[@]}")"; fi
            done
        else
            say "note: cargo build failed; our side is left out of the table"
        fi
    else
        say "note: no cargo on PATH; our side is left out of the table"
    fi
fi

# --- table ---------------------------------------------------------------------------------------
echo
echo "W2: $SPHERES spheres (2,000 cells x 12), $STEPS steps; LAMMPS skin $SKIN, rebuilt every $EVERY steps; ours skin $OURS_SKIN; ns per sphere-step = wall / (spheres x steps)"
echo "LAMMPS $LMP_VERSION (Debian $PKG_VERSION), median of $REPEATS; ours median of $OURS_REPEATS; machine: $NCORES cores, $(uname -m), load average now: $(cut -d' ' -f1-3 /proc/loadavg 2>/dev/null || echo '?')"
printf '%-9s %-7s %7s %6s %5s %9s %10s %9s %7s %7s\n' workload variant spheres steps cores "ours ns" "LAMMPS ns" "ours/LMP" "neighs" "LMP%cpu"
for variant in $VARIANTS; do
    for np in $RANKS; do
        lns="${LNS[$variant,$np]:-}"
        if [[ -z "$lns" ]]; then continue; fi
        ons="${ONS[$np]:--}"
        ratio="-"
        [[ "$ons" == "-" ]] || ratio="$(python3 -c 'import sys; print("%.2f" % (float(sys.argv[1]) / float(sys.argv[2])))' "$ons" "$lns")"
        printf '%-9s %-7s %7d %6d %5s %9s %10s %9s %7s %7s\n' W2 "$variant" "$SPHERES" "$STEPS" "$np" "$ons" "$lns" "$ratio" \
            "${LNEIGH[$variant]}" "${LCPU[$variant,$np]}"
    done
done
echo "neighs = LAMMPS 'Ave neighs/atom' (half list, at the end of the run); cores = LAMMPS MPI ranks = our --threads"
echo "LMP%cpu = LAMMPS '% CPU use' (median): well below 100 means the cores were shared and the row is not a clean number"
echo "logs: $WORKDIR"
