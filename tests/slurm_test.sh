#!/usr/bin/env bash
# A real one-node Slurm cluster (Debian's munge, slurmctld, slurmd; configuration, state
# and logs in a temporary folder, daemons started and stopped here): scripts/slurm-gen
# submits a 4-task array of a tiny config, one task is cancelled mid-run (scancel), the
# array is resubmitted, and the merged dataset must be byte-identical to a single-process
# run. Skipped (exit 77) only when the Slurm or munge packages are missing.
#   bash tests/slurm_test.sh BIN_DIR        (from the repository root; ctest does this)
set -euo pipefail

bin=${1:?usage: bash tests/slurm_test.sh BIN_DIR}
bin=$(cd "$bin" && pwd)
repo=$(pwd)
for tool in munged slurmctld slurmd sbatch squeue scancel sinfo; do
  if ! command -v "$tool" >/dev/null && [ ! -x "/usr/sbin/$tool" ]; then
    echo "SKIP slurm_test: '$tool' not found: install the Debian packages slurmctld slurmd slurm-client munge (scripts/setup-deps does)"
    exit 77
  fi
done
if [ "$(id -u)" -ne 0 ]; then
  echo "SKIP slurm_test: needs root (slurmd runs jobs as their user; this test runs the daemons as root)"
  exit 77
fi
PATH=$PATH:/usr/sbin
tmp=$(mktemp -d "${TMPDIR:-/tmp}/bingrasp-slurm-test.XXXXXX")
chmod 755 "$tmp"
stop() {
  for p in slurmd slurmctld munged; do
    [ -s "$tmp/$p.pid" ] && kill "$(cat "$tmp/$p.pid")" 2>/dev/null || true
  done
  sleep 1
  for p in slurmd slurmctld munged; do
    [ -s "$tmp/$p.pid" ] && kill -9 "$(cat "$tmp/$p.pid")" 2>/dev/null || true
  done
  rm -rf "$tmp"
}
trap stop EXIT
fail() { echo "FAIL $1"; for l in "$tmp"/*.log "$tmp"/data/slurm/logs/*.out; do [ -e "$l" ] && { echo "--- $l"; tail -5 "$l"; }; done; exit 1; }

# munge with its own key and socket.
dd if=/dev/urandom of="$tmp/munge.key" bs=1024 count=1 status=none
chmod 400 "$tmp/munge.key"
mkdir -m 700 "$tmp/munge"
munged --key-file="$tmp/munge.key" --socket="$tmp/munge/socket" --pid-file="$tmp/munged.pid" \
  --log-file="$tmp/munged.log" --seed-file="$tmp/munge/seed" --force ||
  fail "munged did not start"

# Ports unlikely to meet another instance: derived from this test's pid.
base=$(( 20000 + ($$ % 20000) ))
host=$(hostname -s)
mem=$(awk '/MemTotal/ {print int($2 / 1024 / 2)}' /proc/meminfo)
mkdir -p "$tmp/state" "$tmp/spool"
cat >"$tmp/slurm.conf" <<CONF
ClusterName=bingrasp-test
SlurmctldHost=$host
SlurmctldPort=$base
SlurmdPort=$((base + 1))
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$tmp/munge/socket
SlurmUser=root
SlurmdUser=root
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmctldLogFile=$tmp/slurmctld.log
SlurmdLogFile=$tmp/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
MpiDefault=none
NodeName=$host CPUs=$(nproc) RealMemory=$mem State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP OverSubscribe=YES
CONF
export SLURM_CONF=$tmp/slurm.conf
slurmctld -c || fail "slurmctld did not start"
slurmd || fail "slurmd did not start"
for _ in $(seq 1 60); do
  sinfo -h -o %t 2>/dev/null | grep -q idle && break
  sleep 0.5
done
sinfo -h -o %t | grep -q idle || fail "the node did not become idle: $(sinfo 2>&1)"
echo "ok   one-node cluster up ($host, ports $base/$((base + 1)))"

# The reference: one process, 12 scenes. The cluster: 4 tasks of 3 scenes each.
gen_opts=(--config "$repo/tests/batch-tiny.yaml" --scenes 12 --jobs 1)
"$bin/bingrasp-gen" --out "$tmp/data/single" "${gen_opts[@]}" --quiet || fail "single-process run"
sub=$("$repo/scripts/slurm-gen" --out "$tmp/data/slurm" --tasks 4 --bin "$bin" -- "${gen_opts[@]}") ||
  fail "slurm-gen did not submit: $sub"
array=$(awk '/^array/ {print $2}' <<<"$sub")
merge=$(awk '/^merge/ {print $2}' <<<"$sub")
echo "ok   submitted array $array, merge $merge"
# Cancel task 1 once it has started (its first scene may or may not be written).
for _ in $(seq 1 120); do
  squeue -h -j "${array}_1" -o %T 2>/dev/null | grep -q RUNNING && break
  sleep 0.25
done
sleep 1
scancel "${array}_1" || fail "scancel"
echo "ok   cancelled task ${array}_1"
for _ in $(seq 1 240); do
  [ -z "$(squeue -h 2>/dev/null)" ] && break
  sleep 0.5
done
[ -z "$(squeue -h)" ] || fail "jobs still queued: $(squeue)"
have=$(ls "$tmp/data/slurm/scenes" | grep -c '\.h5$' || true)
[ "$have" -lt 12 ] || fail "the cancelled task still made all its scenes (cancel came too late)"
/usr/bin/python3 -c "import json,sys; d=json.load(open('$tmp/data/slurm/dataset.json')); sys.exit(0 if not d['complete'] and d['missing_scenes'] else 1)" ||
  fail "after the cancel, dataset.json does not say scenes are missing"
echo "ok   after the cancel: $have of 12 scenes, dataset.json lists the missing ones"

"$repo/scripts/slurm-gen" --out "$tmp/data/slurm" --tasks 4 --bin "$bin" --wait -- "${gen_opts[@]}" >/dev/null ||
  fail "the resubmitted array or its merge failed"
for f in "$tmp"/data/single/scenes/*.h5; do
  cmp -s "$f" "$tmp/data/slurm/scenes/$(basename "$f")" || fail "$(basename "$f") differs from the single-process run"
done
[ "$(ls "$tmp/data/slurm/scenes" | grep -c '\.h5$')" -eq 12 ] || fail "the array did not make 12 scenes"
[ -z "$(find "$tmp/data/slurm" -name '*.tmp-*')" ] || fail "temporaries survived"
cmp -s "$tmp/data/single/dataset.json" "$tmp/data/slurm/dataset.json" ||
  fail "dataset.json differs: $(diff "$tmp/data/single/dataset.json" "$tmp/data/slurm/dataset.json" | head -5)"
echo "ok   resubmitted: 12 scenes and dataset.json byte-identical to the single-process run"

# BINGRASP_SLURM_BENCH=N: also time N scenes made by one process (all cores) and by a 4-task
# array on this node (printed, not asserted: a benchmark riding on this test's cluster).
if [ "${BINGRASP_SLURM_BENCH:-0}" -gt 0 ]; then
  n=$BINGRASP_SLURM_BENCH
  bench_opts=(--config "$repo/tests/batch-tiny.yaml" --scenes "$n")
  t0=$(date +%s.%N)
  "$bin/bingrasp-gen" --out "$tmp/data/bench1" "${bench_opts[@]}" --jobs 0 --quiet || fail "bench: single process"
  t1=$(date +%s.%N)
  "$repo/scripts/slurm-gen" --out "$tmp/data/bench4" --tasks 4 --bin "$bin" --wait -- "${bench_opts[@]}" --jobs 1 >/dev/null ||
    fail "bench: the 4-task array"
  t2=$(date +%s.%N)
  awk -v n="$n" -v a="$t0" -v b="$t1" -v c="$t2" -v cpus="$(nproc)" 'BEGIN {
    printf "bench: %d scenes of batch-tiny on %d CPUs: one process %.1f s (%.2f scenes/s); 4-task array %.1f s (%.2f scenes/s, incl. scheduling and merge); ratio %.2f\n",
      n, cpus, b - a, n / (b - a), c - b, n / (c - b), (b - a) / (c - b) }'
fi
echo "slurm_test: ok"
