#!/bin/bash
# Joins the chunks that encode.sbatch wrote into one stream (docs/SCALING.md), or with
# --package the packages it wrote into one package (the folder OUTPUT):
#   sbatch --dependency=afterok:ARRAY_JOB scripts/slurm/join.sbatch [--package] WORK CHUNKS OUTPUT [concat options...]
# Nothing is encoded again: tempomesh concat copies the chunks' segments (or files) and
# renumbers them, and refuses chunks that are missing, overlap or disagree.
#SBATCH --job-name=tempomesh-join
#SBATCH --output=tempomesh-join-%j.out
set -euo pipefail
name=chunk_%05d.tmv
if [ "${1:-}" = --package ]; then
  name=chunk_%05d
  shift
fi
if [ $# -lt 3 ]; then
  echo "usage: sbatch join.sbatch [--package] WORK CHUNKS OUTPUT [concat options...]" >&2
  exit 2
fi
work=$1 chunks=$2 output=$3
shift 3
parts=()
# shellcheck disable=SC2059 # the name is the printf format
for ((i = 0; i < chunks; i++)); do parts+=("$work/$(printf "$name" "$i")"); done
exec "${TEMPOMESH:-tempomesh}" concat "${parts[@]}" -o "$output" "$@"
