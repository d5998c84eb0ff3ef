#!/usr/bin/env bash
# A sharded compile as a Slurm job array on a single-node Slurm started here, then linked and
# compared with the one-shot compile (docs/compile.md "Sharded compile"; CI runs it):
#
#   scripts/slurm-compile.sh GRID SHARDS WORKDIR [compile flags, e.g. --blocks 1 --steps 1]
#
# It writes a slurm.conf for this machine (one node, its hostname, its CPUs), starts munged,
# slurmctld and slurmd as root with their sockets, state and logs in WORKDIR/slurm (nothing in
# /etc, the system's own munge and Slurm, if any, are left alone), submits
#   sbatch --array=0-(SHARDS-1) ... empc compile GRID --shard $SLURM_ARRAY_TASK_ID/SHARDS
# with every shard writing into WORKDIR/shards, links WORKDIR/linked.blob, compiles
# WORKDIR/one/c.blob in one shot and fails unless the two blobs are the same bytes. It stops the
# daemons it started (by their process ids) on exit and prints each phase's time.
# Needs root and the Debian packages slurm-wlm and munge (scripts/install-deps.sh).
# EMPC names the empc binary (default: build/tools/empc).
set -euo pipefail
cd "$(dirname "$0")/.."
if [ $# -lt 3 ]; then
  echo "usage: $0 GRID SHARDS WORKDIR [compile flags]" >&2
  exit 2
fi
grid=$(realpath "$1")
shards=$2
work=$(realpath -m "$3")
shift 3
flags=("$@")  # joined with spaces into the job's command line: no flag may hold a space
[[ "$shards" =~ ^[1-9][0-9]*$ ]] || {
  echo "slurm-compile: SHARDS: expected a positive integer, got '$shards'" >&2
  exit 2
}
empc=$(realpath "${EMPC:-build/tools/empc}")
if [ "$(id -u)" -ne 0 ]; then
  echo "slurm-compile: needs root (it starts munged, slurmctld and slurmd)" >&2
  exit 1
fi
for tool in munged slurmctld slurmd sbatch sinfo; do
  command -v "$tool" >/dev/null || {
    echo "slurm-compile: $tool not found (scripts/install-deps.sh installs munge and slurm-wlm)" >&2
    exit 1
  }
done

start=$(date +%s%N)
elapsed() {
  local ms=$((($(date +%s%N) - start) / 1000000))
  printf "%d.%d" $((ms / 1000)) $((ms % 1000 / 100))
}
phase() { echo "=== slurm-compile: $* (at $(elapsed) s)"; }

# WORKDIR is emptied first: refuse a folder of something else.
if [ -n "$(ls -A "$work" 2>/dev/null)" ] && [ ! -f "$work/slurm/slurm.conf" ]; then
  echo "slurm-compile: $work is not empty and not a previous run's WORKDIR; give a new folder" >&2
  exit 2
fi
rm -rf "$work"
state="$work/slurm"
mkdir -p "$state/spool" "$state/state" "$work/one"
chmod 0700 "$state"
node=$(hostname -s)
cpus=$(nproc)
# Ports of our own, so that a Slurm already running on the default ones does not answer.
ctld_port=${EMPC_SLURMCTLD_PORT:-16817}
slurmd_port=${EMPC_SLURMD_PORT:-16818}

pids=()
cleanup() {
  local pid
  for pid in "${pids[@]}"; do kill "$pid" 2>/dev/null || true; done
  for pid in "${pids[@]}"; do wait "$pid" 2>/dev/null || true; done
}
trap cleanup EXIT

phase "munged"
dd if=/dev/urandom of="$state/munge.key" bs=128 count=1 status=none
chmod 0400 "$state/munge.key"
munged -F --force -S "$state/munge.socket" --key-file="$state/munge.key" \
  --log-file="$state/munged.log" --pid-file="$state/munged.pid" \
  --seed-file="$state/munged.seed" >"$state/munged.out" 2>&1 &
pids+=($!)

cat >"$state/slurm.conf" <<EOF
# Single-node Slurm for scripts/slurm-compile.sh: everything under $state; the daemons talk
# over the loopback, so the host name need not resolve.
ClusterName=empc
SlurmctldHost=$node(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$state/munge.socket
CredType=cred/munge
StateSaveLocation=$state/state
SlurmdSpoolDir=$state/spool
SlurmctldPidFile=$state/slurmctld.pid
SlurmdPidFile=$state/slurmd.pid
SlurmctldLogFile=$state/slurmctld.log
SlurmdLogFile=$state/slurmd.log
# No cgroups: the job steps are tracked by their process tree.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
ReturnToService=2
NodeName=$node NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=empc Nodes=$node Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF="$state/slurm.conf"

phase "slurmctld, slurmd"
for _ in $(seq 50); do [ -S "$state/munge.socket" ] && break; sleep 0.1; done
slurmctld -D -f "$SLURM_CONF" >"$state/slurmctld.out" 2>&1 &
pids+=($!)
slurmd -D -f "$SLURM_CONF" >"$state/slurmd.out" 2>&1 &
pids+=($!)
ready=""
for _ in $(seq 300); do
  if [ "$(sinfo -h -n "$node" -o %t 2>/dev/null)" = "idle" ]; then
    ready=1
    break
  fi
  sleep 0.1
done
if [ -z "$ready" ]; then
  echo "slurm-compile: node $node did not become idle in 30 s; logs in $state" >&2
  tail -n 20 "$state"/*.out >&2 || true
  exit 1
fi

phase "job array of $shards shards"
cache="$work/shards"
job=$(sbatch --parsable --array="0-$((shards - 1))" --cpus-per-task=1 --chdir="$work" \
  --job-name=empc-compile --output="$work/shard-%a.log" \
  --wrap="'$empc' compile '$grid' --shard \$SLURM_ARRAY_TASK_ID/$shards --cache '$cache' \
--threads 1 --quiet ${flags[*]}")
# Polled here rather than by `sbatch --wait`, which sleeps 2 s and then 8 s between its polls.
while [ -n "$(squeue -h -j "$job" -o %i)" ]; do sleep 0.2; done
done_tasks=$(scontrol -o show job "$job" | grep -c "JobState=COMPLETED" || true)
if [ "$done_tasks" -ne "$shards" ]; then
  echo "slurm-compile: $done_tasks of $shards shards completed; the shards' and the daemons' logs:" >&2
  scontrol -o show job "$job" | grep -o "JobId=[^ ]* .*JobState=[^ ]*" >&2 || true
  tail -n 20 "$work"/shard-*.log "$state"/*.out >&2 || true
  exit 1
fi
cat "$work"/shard-*.log

phase "link"
"$empc" link "$grid" "$cache" -o "$work/linked.blob" --quiet

phase "one-shot compile"
"$empc" compile "$grid" -o "$work/one/c.blob" --quiet "${flags[@]}"

phase "compare"
cmp "$work/linked.blob" "$work/one/c.blob"
echo "=== slurm-compile: the linked blob is the one-shot blob ($(stat -c %s "$work/linked.blob") bytes); done in $(elapsed) s"
