#!/usr/bin/env bash
# Checks the layering of docs/ARCHITECTURE.md: every stage under
# src/tempomesh/<stage>/ includes headers of the stages below it only, and its
# library's whole link closure (CMake's dependency graph of BUILD_DIR) holds
# no stage above it: codec sees core only, remesh never links io or Draco...
#   scripts/check_layers.sh [BUILD_DIR]   (default: build)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-build}
cd "$root"

# Each stage and the stages it may use (directly or through others).
declare -A allowed=(
  [core]=""
  [io]="core"
  [spatial]="core"
  [sample]="core io audio codec remesh spatial"
  [remesh]="core spatial"
  [correspond]="core spatial"
  [deform]="core spatial correspond"
  [track]="core spatial correspond deform remesh"
  [codec]="core"
  [texture]="core spatial"
  [eval]="core spatial io"
  [video]="core codec"
  [audio]="core codec"
  [serve]="core"
  [package]="core codec video"
  [pipeline]="core io spatial remesh correspond deform track codec texture video audio package eval"
)

fail=0
stages=$(find src/tempomesh -mindepth 1 -maxdepth 1 -type d -printf '%f\n' | sort)
for stage in $stages; do
  if [ -z "${allowed[$stage]+set}" ]; then
    echo "layers: src/tempomesh/$stage is not in the table of scripts/check_layers.sh" >&2
    fail=1
    continue
  fi
  ok=" $stage ${allowed[$stage]} "
  # 1. Includes.
  while IFS= read -r hit; do
    file=${hit%%:*}
    used=$(sed -E 's#.*"tempomesh/([a-z_]+)/.*#\1#' <<<"$hit")
    if [[ "$ok" != *" $used "* ]]; then
      echo "layers: $file includes tempomesh/$used/ (the $stage stage may use: ${allowed[$stage]:-nothing})" >&2
      fail=1
    fi
  done < <(grep -rHE '#include "tempomesh/[a-z_]+/' "src/tempomesh/$stage" || true)
done

# 2. Link closures, from CMake's dependency graph.
graph=$(mktemp -d)
trap 'rm -rf "$graph"' EXIT
(cd "$graph" && cmake --graphviz=deps.dot "$root/$build" >/dev/null)
for stage in $stages; do
  dot="$graph/deps.dot.tempomesh_$stage"
  [ -f "$dot" ] || { echo "layers: no library tempomesh_$stage in $build" >&2; fail=1; continue; }
  ok=" $stage ${allowed[$stage]} "
  for linked in $(grep -oE 'label = "tempomesh_[a-z_]+' "$dot" | sed 's/.*tempomesh_//' | sort -u); do
    [ "$linked" = options ] && continue
    if [[ "$ok" != *" $linked "* ]]; then
      echo "layers: tempomesh_$stage links tempomesh_$linked (allowed: ${allowed[$stage]:-nothing})" >&2
      fail=1
    fi
  done
  if [[ " io sample eval pipeline " != *" $stage "* ]] && grep -q 'label = "draco' "$dot"; then
    echo "layers: tempomesh_$stage links Draco (only io and the stages above it may)" >&2
    fail=1
  fi
done
[ $fail = 0 ] && echo "layers: $(wc -w <<<"$stages") stages, includes and link closures as docs/ARCHITECTURE.md says"
exit $fail
