#!/usr/bin/env bash
# Train every task of a scene with `fpro train` (the defaults of docs/training.md) for
# each seed, two runs at a time (one numba thread each), then print the raw-policy table
# (benchmarks/train_table.py).
# Usage: benchmarks/train_campaign.sh SCENE OUT STEPS "SEEDS" [TASK ...]
#   e.g. benchmarks/train_campaign.sh aeroengine out/campaign 4000000 "0 1 2"
# Environment: FPRO_JOBS (runs at a time, default 2), FPRO_TRAIN_ARGS (more `fpro train`
#   options for every run, e.g. "--algo fpro-n" or "--set noise_alpha=0.1").
set -euo pipefail
cd "$(dirname "$0")/.."
scene=$1; out=$2; steps=$3; seeds=$4; shift 4
tasks=("$@")
if [ ${#tasks[@]} -eq 0 ]; then
  mapfile -t tasks < <(.venv/bin/python -c "from fpro.scene import load_scene; print('\n'.join(load_scene('$scene').tasks))")
fi
mkdir -p "$out"
export NUMBA_NUM_THREADS=1 OMP_WAIT_POLICY=passive
jobs=()
for seed in $seeds; do for task in "${tasks[@]}"; do jobs+=("$task $seed"); done; done
printf '%s\n' "${jobs[@]}" | xargs -P "${FPRO_JOBS:-2}" -L 1 bash -c \
  '.venv/bin/fpro train --scene "'"$scene"'" --pipe "$0" --steps '"$steps"' --seed "$1" --out "'"$out"'/$0-s$1" --no-progress '"${FPRO_TRAIN_ARGS:-}"' > "'"$out"'/$0-s$1.log" 2>&1'
.venv/bin/python benchmarks/train_table.py "$out"/*-s*/
echo "cores: $(nproc); command: FPRO_TRAIN_ARGS='${FPRO_TRAIN_ARGS:-}' $0 $scene $out $steps \"$seeds\" ${tasks[*]}"
