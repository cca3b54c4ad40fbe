#!/bin/bash
# Joins the chunks that encode.sbatch wrote into one stream (docs/SCALING.md):
#   sbatch --dependency=afterok:ARRAY_JOB scripts/slurm/join.sbatch WORK CHUNKS OUTPUT [concat options...]
# Nothing is encoded again: tempomesh concat copies the chunks' segments and renumbers them,
# and refuses chunks that are missing, overlap or disagree.
#SBATCH --job-name=tempomesh-join
#SBATCH --output=tempomesh-join-%j.out
set -euo pipefail
if [ $# -lt 3 ]; then
  echo "usage: sbatch join.sbatch WORK CHUNKS OUTPUT [concat options...]" >&2
  exit 2
fi
work=$1 chunks=$2 output=$3
shift 3
parts=()
for ((i = 0; i < chunks; i++)); do parts+=("$(printf '%s/chunk_%05d.tmv' "$work" "$i")"); done
exec "${TEMPOMESH:-tempomesh}" concat "${parts[@]}" -o "$output" "$@"
