#!/usr/bin/env bash
# Encodes INPUT on a Slurm cluster as CHUNKS array tasks and joins them into OUTPUT
# (docs/SCALING.md): submits encode.sbatch as an array job and join.sbatch to run once
# every task has succeeded (--dependency=afterok), and prints both job ids. With
# --package, the tasks package their chunks for streaming and OUTPUT is the joined
# package's folder.
#   scripts/slurm/submit.sh [--package] INPUT OUTPUT CHUNKS [encode or package options...]
# The chunks go to $WORK (default: OUTPUT.chunks); $TEMPOMESH names the binary (default: the
# one on the PATH; the jobs inherit the environment). Extra sbatch options: $SBATCH_OPTIONS.
set -euo pipefail
mode=() verb=encode
if [ "${1:-}" = --package ]; then
  mode=(--package) verb=package
  shift
fi
if [ $# -lt 3 ]; then
  echo "usage: submit.sh [--package] INPUT OUTPUT CHUNKS [encode or package options...]" >&2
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
array=$(sbatch --parsable ${extra[@]+"${extra[@]}"} --array=0-$((chunks - 1)) "$here/encode.sbatch" ${mode[@]+"${mode[@]}"} "$input" "$work" "$chunks" "$@")
array=${array%%;*}
join=$(sbatch --parsable ${extra[@]+"${extra[@]}"} --dependency=afterok:"$array" "$here/join.sbatch" ${mode[@]+"${mode[@]}"} "$work" "$chunks" "$output")
join=${join%%;*}
echo "$verb: array job $array ($chunks tasks, chunks in $work); join: job $join -> $output"
