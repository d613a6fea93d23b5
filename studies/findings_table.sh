#!/usr/bin/env bash
# Redo the FINDINGS.md table with this project's code: C_a = 2.5 %, piecewise k, alpha = 1,
# 5 seeds per row, each run single-threaded, two at a time. Usage:
#   studies/findings_table.sh [OUT_DIR] [BIN]      then: python3 studies/table.py OUT_DIR
# Env: SEEDS (default "1 2 3 4 5"), JOBS (2), SKIP (row names to leave out).
set -euo pipefail
OUT=${1:-runs/findings}
BIN=${2:-target/release/microcolony}
SEEDS=${SEEDS:-"1 2 3 4 5"}
mkdir -p "$OUT"
# The literal preset and the drag of the first study pass (0.13): the table as it was measured.
LIM="--preset literal --set surface_friction.drag=0.13 --set run.max_cells=600 --set run.max_minutes=300"
rows=(
  "coulomb|"
  "coulomb_m4|--set cell.sphere_mass=4e-6"
  "coulomb_extent|--set colony.radius=extent"
  "coulomb_full|--set surface_friction.direction=full"
  "coulomb_glass|--set glass.contact_modulus=glass"
  "coulomb_arclength|--set cell.resampling=arc_length"
  "coulomb_Eb3MPa|--set cell.youngs_modulus_kpa=3000 --set dynamics.dt=1.9073486328125e-06 --set run.max_cells=300"
  "explicit|--set surface_friction.scheme=explicit"
  "explicit_m4|--set surface_friction.scheme=explicit --set cell.sphere_mass=4e-6"
  "explicit_dt18|--set surface_friction.scheme=explicit --set dynamics.dt=3.814697265625e-06"
  "explicit_glass|--set surface_friction.scheme=explicit --set glass.contact_modulus=glass"
  "explicit_arclength|--set surface_friction.scheme=explicit --set cell.resampling=arc_length"
  "stokes|--set surface_friction.scheme=stokes"
  "regularized|--set surface_friction.scheme=regularized"
  "regularized_dt18|--set surface_friction.scheme=regularized --set dynamics.dt=3.814697265625e-06"
  "regularized_m4|--set surface_friction.scheme=regularized --set cell.sphere_mass=4e-6"
  "regularized_m025_dt18|--set surface_friction.scheme=regularized --set cell.sphere_mass=2.5e-7 --set dynamics.dt=3.814697265625e-06"
)
jobs=()
for row in "${rows[@]}"; do
  name=${row%%|*}; args=${row#*|}
  [[ " ${SKIP:-} " == *" $name "* ]] && continue
  for seed in $SEEDS; do
    [ -f "$OUT/$name-$seed/summary.json" ] && continue
    jobs+=("$BIN run --quiet --threads 1 --seed $seed $LIM $args --out $OUT/$name-$seed")
  done
done
printf '%s\n' "${jobs[@]}" | xargs -P "${JOBS:-2}" -I{} bash -c '{} > /dev/null 2>&1 || echo "failed: {}"'
echo "finished: $(ls -d "$OUT"/*/ | wc -l) runs in $OUT"
