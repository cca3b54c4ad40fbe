#!/bin/bash
# One chunk of a long capture per task of a Slurm array job (docs/SCALING.md):
#   sbatch --array=0-3 scripts/slurm/encode.sbatch [--package] INPUT WORK CHUNKS [options...]
# Task i ($SLURM_ARRAY_TASK_ID) encodes the i-th of CHUNKS equal shares of INPUT's frames to
# WORK/chunk_0000i.tmv, starting with a key frame (with --package: packages them for
# streaming into the folder WORK/chunk_0000i, tempomesh package); `--array=17` re-runs
# chunk 17 alone. A retried task whose chunk is finished already does nothing (--chunks).
# Join the chunks with join.sbatch (submit.sh submits both, the join after the array has
# succeeded).
# The tempomesh binary: $TEMPOMESH, else the one on the PATH.
#SBATCH --job-name=tempomesh-encode
#SBATCH --cpus-per-task=2
#SBATCH --output=tempomesh-encode-%A_%a.out
set -euo pipefail
: "${SLURM_ARRAY_TASK_ID:?submit this as an array job: sbatch --array=0-N ...}"
verb=encode name=chunk_%05d.tmv
if [ "${1:-}" = --package ]; then
  verb=package name=chunk_%05d
  shift
fi
if [ $# -lt 3 ]; then
  echo "usage: sbatch --array=0-N encode.sbatch [--package] INPUT WORK CHUNKS [options...]" >&2
  exit 2
fi
input=$1 work=$2 chunks=$3
shift 3
mkdir -p "$work"
exec "${TEMPOMESH:-tempomesh}" "$verb" "$input" --chunks "$chunks" -o "$work/$name" "$@"
