#!/usr/bin/env bash
# The core issue's check: C_a = 1.5, 2.5, 4 %, seeds 1–3, Coulomb (the preset) and explicit
# surface friction, each run single-threaded, two at a time. Usage: studies/core_check.sh OUT [BIN]
set -euo pipefail
OUT=${1:-runs/core-check}; BIN=${2:-target/release/microcolony}
mkdir -p "$OUT"
for scheme in coulomb explicit; do for ca in 1.5 2.5 4; do for seed in 1 2 3; do
  echo "$BIN run --quiet --threads 1 --agarose $ca --seed $seed --set surface_friction.scheme=$scheme --out $OUT/$scheme-$ca-$seed"
done; done; done | xargs -P "${JOBS:-2}" -I{} bash -c '{} > /dev/null'
