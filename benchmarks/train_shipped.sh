#!/usr/bin/env bash
# Train the shipped FPRO policies of the built-in aeroengine with fpro's own `fpro train`
# (default budget, Table 1) and copy each best policy and its training log into the
# package: src/fpro/policies/aeroengine/<pipe>.pt and <pipe>.progress.csv.
# Usage: benchmarks/train_shipped.sh [STEPS] [SEED] [JOBS]   (defaults 4000000 0 2)
set -euo pipefail
cd "$(dirname "$0")/.."
steps=${1:-4000000}
seed=${2:-0}
jobs=${3:-2}
runs=out/train-shipped
dest=src/fpro/policies/aeroengine
mkdir -p "$runs" "$dest"
export NUMBA_NUM_THREADS=1 OMP_WAIT_POLICY=passive
train_one() {
  pipe=$1
  .venv/bin/fpro train --scene aeroengine --pipe "$pipe" --algo fpro --steps "$steps" \
    --seed "$seed" --out "$runs/$pipe" --no-progress | tail -2
  cp "$runs/$pipe/policy.pt" "$dest/$pipe.pt"
  cp "$runs/$pipe/progress.csv" "$dest/$pipe.progress.csv"
}
export -f train_one
export steps seed runs dest
printf 'Pipe-%s\n' 1 2 3 4 5 6 7 8 | xargs -P "$jobs" -I{} bash -c 'train_one {}'
echo "cores: $(nproc); command: $0 $steps $seed $jobs"
