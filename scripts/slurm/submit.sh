#!/usr/bin/env bash
# Encodes INPUT on a Slurm cluster as CHUNKS array tasks and joins them into OUTPUT
# (docs/SCALING.md): submits encode.sbatch as an array job and join.sbatch to run once
# every task has succeeded (--dependency=afterok), and prints both job ids.
#   scripts/slurm/submit.sh INPUT OUTPUT CHUNKS [encode options...]
# The chunks go to $WORK (default: OUTPUT.chunks); $TEMPOMESH names the binary (default: the
# one on the PATH; the jobs inherit the environment). Extra sbatch options: $SBATCH_OPTIONS.
set -euo pipefail
if [ $# -lt 3 ]; then
  echo "usage: submit.sh INPUT OUTPUT CHUNKS [encode options...]" >&2
  exit 2
fi
here=$(cd "$(dirname "$0")" && pwd)
input=$1 output=$2 chunks=$3
shift 3
if ! [[ $chunks =~ ^[1-9][0-9]*$ ]]; then
  echo "submit.sh: CHUNKS must be a positive number, not '$chunks'" >&2
  exit 2
fi
work=${WORK:-$output.chunks}
read -r -a extra <<<"${SBATCH_OPTIONS:-}"
array=$(sbatch --parsable "${extra[@]}" --array=0-$((chunks - 1)) "$here/encode.sbatch" "$input" "$work" "$chunks" "$@")
array=${array%%;*}
join=$(sbatch --parsable "${extra[@]}" --dependency=afterok:"$array" "$here/join.sbatch" "$work" "$chunks" "$output")
join=${join%%;*}
echo "encode: array job $array ($chunks tasks, chunks in $work); join: job $join -> $output"
