#!/usr/bin/env bash
# A one-node Slurm cluster on this machine (munged, slurmctld and slurmd on localhost, state in a
# temporary folder), a render split into a 4-task array with the merge that depends on it
# (submit.sh), and the merged image checked against one run of the whole render, bit for bit.
#
#   scripts/slurm/test.sh [PATHWAVE_BINARY]
#
# Needs Debian's slurm-wlm and munge, and root (the daemons run as root here). Exits 0 when the
# images agree, 1 when they do not or the cluster fails, 77 when Slurm is not installed.
set -euo pipefail
repo=$(cd "$(dirname "$0")/../.." && pwd)
bin=$(realpath "${1:-$repo/target/release/pathwave}")
for tool in munged mungekey slurmctld slurmd sbatch; do
    if ! command -v "$tool" >/dev/null 2>&1; then
        echo "slurm test: $tool is not installed (apt-get install slurm-wlm munge); not run" >&2
        exit 77
    fi
done
[ -x "$bin" ] || { echo "slurm test: no pathwave binary at $bin (cargo build --release)" >&2; exit 1; }

work=$(mktemp -d /tmp/pathwave-slurm.XXXXXX)
pids=()
cleanup() {
    for pid in "${pids[@]}"; do kill "$pid" 2>/dev/null || true; done
    wait 2>/dev/null || true
    rm -rf "$work"
}
trap cleanup EXIT
fail() {
    echo "slurm test: $*" >&2
    for log in "$work"/*.log "$work"/out/*.log; do
        [ -f "$log" ] && { echo "--- $log" >&2; tail -n 20 "$log" >&2; }
    done
    exit 1
}

# Authentication: a private munged with its own key and socket.
mkdir -p "$work/munge" "$work/state" "$work/spool" "$work/out"
chmod 700 "$work/munge"
mungekey --create --keyfile="$work/munge/munge.key" >/dev/null
munged --force --key-file="$work/munge/munge.key" --socket="$work/munge/socket" \
    --pid-file="$work/munge/munged.pid" --log-file="$work/munge.log" \
    --seed-file="$work/munge/seed" || fail "munged did not start"
pids+=("$(cat "$work/munge/munged.pid")")

# The node as slurmd sees it, reached at 127.0.0.1 (the host name need not resolve), and ports
# away from a real cluster's.
host=$(hostname -s)
node=$(slurmd -C | head -n 1)
port=$((20000 + RANDOM % 20000))
cat > "$work/slurm.conf" <<CONF
ClusterName=pathwave-test
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$work/munge/socket
CredType=cred/munge
SlurmctldPort=$port
SlurmdPort=$((port + 1))
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
ReturnToService=2
$node NodeAddr=127.0.0.1 State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$work/slurm.conf
slurmctld -D -i >/dev/null 2>&1 &
pids+=($!)
slurmd -D >/dev/null 2>&1 &
pids+=($!)
for _ in $(seq 60); do
    sinfo -h -o %T 2>/dev/null | grep -qE '^(idle|mixed)' && break
    sleep 1
done
sinfo -h -o %T 2>/dev/null | grep -qE '^(idle|mixed)' || fail "the node did not come up"

# The render: split in 4 over the array, and once whole.
render=(--backend cpu --integrator bdpt --spp 18 --width 48 --height 48 --seed 7)
cd "$repo"
"$bin" render scenes/cornell.gltf "${render[@]}" --output "$work/single.exr" 2>/dev/null
jobs=$(PATHWAVE="$bin" "$repo/scripts/slurm/submit.sh" 4 scenes/cornell.gltf "$work/out" \
    "$work/merged.exr" "${render[@]}")
echo "slurm test: $jobs"
merge_job=${jobs##* }
for _ in $(seq 300); do
    state=$(scontrol show job "$merge_job" 2>/dev/null | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p')
    case "$state" in
        COMPLETED) break ;;
        FAILED | CANCELLED | TIMEOUT | NODE_FAIL | OUT_OF_MEMORY) fail "merge job $state" ;;
    esac
    sleep 1
done
[ "${state:-}" = COMPLETED ] || fail "the merge did not finish (state ${state:-unknown})"

checksums() { "$bin" info "$1" | grep -E '"(image|sums)_sha256"'; }
if [ "$(checksums "$work/single.exr")" != "$(checksums "$work/merged.exr")" ]; then
    fail "the merged image differs from the single run"
fi
parts=$(ls "$work"/out/part-*.exr | wc -l)
echo "slurm test: $parts parts merged = one run, bit for bit ($(checksums "$work/merged.exr" | head -n 1 | tr -d ' '))"
