#!/usr/bin/env bash
# Run every row of a rows file ("name|--set ... args", one per line, # comments) for each seed,
# two single-threaded runs at a time, skipping finished runs. Usage:
#   studies/run_rows.sh ROWS_FILE OUT_DIR [BIN]     then: python3 studies/rows_table.py OUT_DIR ROWS_FILE
set -euo pipefail
ROWS=$1; OUT=$2; BIN=${3:-target/release/microcolony}
SEEDS=${SEEDS:-"1 2 3 4 5"}
mkdir -p "$OUT"
jobs=()
while IFS= read -r row; do
  [[ -z "$row" || "$row" == \#* ]] && continue
  name=${row%%|*}; args=${row#*|}
  for seed in $SEEDS; do
    [ -f "$OUT/$name-$seed/summary.json" ] && continue
    jobs+=("$BIN run --quiet --threads 1 --seed $seed $args --out $OUT/$name-$seed")
  done
done < "$ROWS"
[ ${#jobs[@]} -eq 0 ] || printf '%s\n' "${jobs[@]}" | xargs -P "${JOBS:-2}" -I{} bash -c '{} > /dev/null 2>&1 || echo "failed: {}"' || true
echo "finished: $(ls -d "$OUT"/*/ 2>/dev/null | wc -l) runs in $OUT"
