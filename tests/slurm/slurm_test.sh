#!/usr/bin/env bash
# A one-node Slurm cluster on loopback, started and stopped here: munged, slurmctld and
# slurmd with a slurm.conf made for the test, in a temporary folder. The sample capture is
# encoded as a 4-task array job (scripts/slurm/submit.sh: encode.sbatch, then join.sbatch
# after it) and checked against the chunks and a single-process encode of the same input:
#   - the joined stream is the chunks' segments (a concat of the chunk files again gives
#     the same bytes) and decodes file for file as the chunks do;
#   - a retried task finds its chunk finished and leaves it as it is;
#   - its frames are as close to the input as the single-process encode's;
#   - packaging works the same (submit.sh --package): the joined package is a concat of
#     the chunk packages and decodes frame for frame as they do.
# Exits 77 (skipped, with the reason) where the daemons are missing or cannot start.
#   tests/slurm/slurm_test.sh TEMPOMESH_CLI SOURCE_DIR
set -euo pipefail
cli=$(realpath "$1") src=$(realpath "$2")
skip() { echo "SKIPPED: $*"; exit 77; }
for tool in munged munge slurmctld slurmd sbatch squeue scontrol sinfo python3; do
  command -v "$tool" >/dev/null 2>&1 || skip "$tool is not installed (Debian: slurm-wlm, munge)"
done
tmp=$(mktemp -d /tmp/tempomesh_slurm.XXXXXX)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  [ -f "$tmp/munged.pid" ] && kill "$(cat "$tmp/munged.pid")" 2>/dev/null || true
  sleep 0.5
  for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null || true; done
  rm -rf "$tmp"
}
trap cleanup EXIT
logs() { tail -n 20 "$tmp"/*.log 2>/dev/null || true; }

# munge: its own key and socket (never the machine's).
head -c 1024 /dev/urandom >"$tmp/munge.key"
chmod 600 "$tmp/munge.key"
munged --force --socket="$tmp/munge.sock" --key-file="$tmp/munge.key" --log-file="$tmp/munged.log" \
  --pid-file="$tmp/munged.pid" --seed-file="$tmp/munged.seed" >/dev/null 2>&1 || { logs; skip "munged did not start"; }
munge -S "$tmp/munge.sock" -n </dev/null | unmunge -S "$tmp/munge.sock" >/dev/null 2>&1 ||
  { logs; skip "munge cannot encode and decode a credential"; }

# Two free ports on loopback.
ports=$(python3 -c '
import socket
s = [socket.socket() for _ in range(2)]
for x in s: x.bind(("127.0.0.1", 0))
print(*[x.getsockname()[1] for x in s])') || skip "no free ports on loopback"
read -r ctld_port node_port <<<"$ports"
host=$(hostname -s)
user=$(id -un)
mkdir -p "$tmp/state" "$tmp/spool"
cat >"$tmp/slurm.conf" <<CONF
ClusterName=tempomesh-test
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$node_port
AuthType=auth/munge
AuthInfo=socket=$tmp/munge.sock
CredType=cred/munge
SlurmUser=$user
SlurmdUser=$user
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmctldLogFile=$tmp/slurmctld.log
SlurmdLogFile=$tmp/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SwitchType=switch/none
MpiDefault=none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/builtin
ReturnToService=2
JobCompType=jobcomp/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
NodeName=$host NodeAddr=127.0.0.1 CPUs=$(nproc) State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=30 State=UP
CONF
export SLURM_CONF=$tmp/slurm.conf
slurmctld -D -f "$SLURM_CONF" >"$tmp/slurmctld.out" 2>&1 &
pids+=($!)
slurmd -D -f "$SLURM_CONF" -N "$host" >"$tmp/slurmd.out" 2>&1 &
pids+=($!)
for _ in $(seq 60); do
  [ "$(sinfo -h -o %t 2>/dev/null)" = idle ] && break
  sleep 0.5
done
[ "$(sinfo -h -o %t 2>/dev/null)" = idle ] || { logs; cat "$tmp"/*.out; skip "the one-node Slurm did not come up (see the logs above)"; }
echo "slurm: slurmctld and slurmd up on 127.0.0.1:$ctld_port/$node_port"

# The sample capture, and what each encode is asked.
"$cli" sample --frames 24 --faces 3000 --texture-size 64 -o "$tmp/s" >/dev/null
frames=$tmp/s/frames
options=(--texture-size 32 --texture-quantizer 30)
t0=$(date +%s.%N)
"$cli" encode "$frames" "${options[@]}" -o "$tmp/single.tmv" >/dev/null
t1=$(date +%s.%N)

# The array job and the join after it.
# One CPU per task: the node runs two tasks at once.
export TEMPOMESH=$cli WORK=$tmp/work SBATCH_OPTIONS="--chdir=$tmp --cpus-per-task=1"
bash "$src/scripts/slurm/submit.sh" "$frames" "$tmp/joined.tmv" 4 "${options[@]}" | tee "$tmp/submit.txt"
# Waits (at most 5 minutes) for the join job that submit.sh's output (the file $1) names to
# end; fails unless it completed.
wait_for_join() {
  local join state="" job
  join=$(sed -n 's/.*join: job \([0-9]*\).*/\1/p' "$1")
  for _ in $(seq 600); do
    job=$(scontrol show job "$join" 2>/dev/null || true)
    state=$(sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p' <<<"$job")
    case $state in COMPLETED | FAILED | CANCELLED | TIMEOUT | NODE_FAIL | OUT_OF_MEMORY) break ;; esac
    # An array task failed: the join's afterok can never be met.
    if grep -q "Reason=DependencyNeverSatisfied" <<<"$job"; then state="never started (a task failed)"; break; fi
    sleep 0.5
  done
  if [ "$state" != COMPLETED ]; then
    echo "FAIL: the join job ended $state"
    cat "$tmp"/tempomesh-*.out 2>/dev/null || true
    logs
    exit 1
  fi
}
wait_for_join "$tmp/submit.txt"
t2=$(date +%s.%N)
fail() { echo "FAIL: $*"; exit 1; }
chunks=("$tmp"/work/chunk_0000{0,1,2,3}.tmv)
for c in "${chunks[@]}"; do [ -f "$c" ] || fail "$c missing"; done

# The joined stream is the chunks' segments: joining the chunk files again gives its bytes.
"$cli" concat "${chunks[@]}" -o "$tmp/again.tmv" >/dev/null
cmp "$tmp/joined.tmv" "$tmp/again.tmv" || fail "the join job's stream differs from a concat of its chunks"
"$cli" info --json "$tmp/joined.tmv" >"$tmp/info.json"
python3 - "$tmp/info.json" <<'PY' || fail "the joined stream's header"
import json, sys
i = json.load(open(sys.argv[1]))
assert i["frames"] == 24 and i["indexed"] and i["chunk"] == {"first_input_frame": 0, "step": 1, "input_frames": 24}, i
assert i["texture"]["width"] == 32, i["texture"]
PY
# Decodes the joined $1 into $tmp/$2 and each part after it into $tmp/$2_K, and fails unless
# the joined frames are the parts', one after another, file for file (meshes and pictures),
# 24 in all.
decodes_as_parts() {
  local joined=$1 out=$tmp/$2 frame=0 k=0 f n at
  shift 2
  "$cli" decode "$joined" -o "$out" >/dev/null
  for c in "$@"; do
    "$cli" decode "$c" -o "${out}_$k" >/dev/null
    n=0
    for f in "${out}_$k"/*.obj; do
      at=$(printf '%s/%05d' "$out" $((frame + n)))
      cmp <(sed -n '/^v /,$p' "$f") <(sed -n '/^v /,$p' "$at.obj") || fail "$f differs from $at.obj"
      cmp "${f%.obj}.png" "$at.png" || fail "${f%.obj}.png differs from $at.png"
      n=$((n + 1))
    done
    frame=$((frame + n)) k=$((k + 1))
  done
  [ "$frame" = 24 ] || fail "the parts of $joined decode to $frame frames, not 24"
}
# It decodes as its chunks do.
decodes_as_parts "$tmp/joined.tmv" d "${chunks[@]}"

# A retried task (its chunk finished) does nothing.
before=$(stat -c %Y.%s "${chunks[2]}")
retry=$(sbatch --parsable --chdir="$tmp" --array=2 "$src/scripts/slurm/encode.sbatch" "$frames" "$tmp/work" 4 "${options[@]}")
for _ in $(seq 120); do
  [ -z "$(squeue -h -j "${retry%%;*}" 2>/dev/null || true)" ] && break
  sleep 0.5
done
grep -q "encoded already; nothing to do" "$tmp"/tempomesh-encode-"${retry%%;*}"_2.out ||
  { cat "$tmp"/tempomesh-encode-"${retry%%;*}"_2.out; fail "the retried task did not find its chunk"; }
[ "$(stat -c %Y.%s "${chunks[2]}")" = "$before" ] || fail "the retried task rewrote its chunk"

# As close to the input as one process's encode (each chunk starts with a key frame).
"$cli" decode "$tmp/single.tmv" -o "$tmp/ds" >/dev/null
"$cli" eval --json --no-surface --ref "$frames" --test "$tmp/d" >"$tmp/eval_joined.json"
"$cli" eval --json --no-surface --ref "$frames" --test "$tmp/ds" >"$tmp/eval_single.json"
python3 - "$tmp" "$t0" "$t1" "$t2" <<'PY' || fail "the joined stream against the single-process encode"
import json, os, sys
tmp, t0, t1, t2 = sys.argv[1], *map(float, sys.argv[2:])
j = json.load(open(f"{tmp}/eval_joined.json"))["summary"]
s = json.load(open(f"{tmp}/eval_single.json"))["summary"]
tol = json.load(open(f"{tmp}/info.json"))["tolerance"]
jm, sm = j["c2m_mean_abs"]["mean_over_frames"], s["c2m_mean_abs"]["mean_over_frames"]
size_j, size_s = os.path.getsize(f"{tmp}/joined.tmv"), os.path.getsize(f"{tmp}/single.tmv")
print(f"slurm: 4-task array + join {t2 - t1:.1f} s wall, one process {t1 - t0:.1f} s; "
      f"stream {size_j} bytes against {size_s}; input vs decoded c2m mean {jm:.4g} against {sm:.4g} "
      f"(tolerance {tol:.4g}; c2m, input vertices to the decoded surface)")
assert jm <= 1.25 * sm + tol, (jm, sm, tol)
PY
# The same for streaming: two tasks package their chunks (a two-step ladder) and the join
# makes one package of them, the chunks' files renumbered; it decodes as they do.
ladder=(--ladder "1:2.5e-4:64:300,0.5:1e-3:32:100")
WORK=$tmp/pwork bash "$src/scripts/slurm/submit.sh" --package "$frames" "$tmp/joined_pkg" 2 "${ladder[@]}" |
  tee "$tmp/submit_pkg.txt"
wait_for_join "$tmp/submit_pkg.txt"
parts=("$tmp"/pwork/chunk_0000{0,1})
"$cli" concat "${parts[@]}" -o "$tmp/again_pkg" >/dev/null
diff -r "$tmp/joined_pkg" "$tmp/again_pkg" || fail "the join job's package differs from a concat of its chunks"
python3 - "$tmp/joined_pkg/manifest.json" <<'PY' || fail "the joined package's manifest"
import json, sys
m = json.load(open(sys.argv[1]))
assert m["frames"] == 24 and m["chunk"] == {"first_input_frame": 0, "step": 1, "input_frames": 24}, m["chunk"]
assert [g["first_frame"] for g in m["groups"]] == sorted(g["first_frame"] for g in m["groups"])
assert len(m["renditions"]) == 2 and m["renditions"][1]["texture"]["width"] == 32, m["renditions"]
PY
decodes_as_parts "$tmp/joined_pkg" dp "${parts[@]}"
echo "slurm: packaging: a 2-task array and its join; the joined package is a concat of the chunks and decodes as they do"
echo "slurm: passed"
