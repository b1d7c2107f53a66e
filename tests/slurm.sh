#!/usr/bin/env bash
# The cluster recipes of docs/src/clusters.md, run as written on a real Slurm: a one-node
# cluster on this machine (munged, slurmctld -D, slurmd -D, all in a temporary folder), the
# book's sbatch scripts submitted as job arrays over --shard $SLURM_ARRAY_TASK_ID/N, the
# dependent merge-and-draw job, and each merged record compared byte for byte with the
# unsharded run's record, which the repository commits. It installs Debian's slurm-wlm and
# munge where they are missing, stops every daemon it started by PID, and leaves nothing
# running. Without root it cannot start a cluster: it says so and exits 0 as SKIPPED, never
# as a pass.
#
#   tests/slurm.sh [RECIPE...]     (default: every recipe the book marks, in its order)
#
# A recipe is a set of the book's code blocks, each after a marker line:
#   <!-- slurm-test: NAME file F -->      a file the recipe writes (F, such as fig2a.sbatch);
#   <!-- slurm-test: NAME submit -->      the commands, run from a copy of the repository's
#                                          layout (analysis/ and target/release/rademacher);
#   <!-- slurm-test: NAME compare F... --> (no block) the records the merged run must equal,
#                                          byte for byte (the repository commits them);
#   <!-- slurm-test: NAME env V=X... -->  (no block) the environment the submit block runs in;
#   <!-- slurm-test: NAME unsharded CMD --> (no block) `rademacher CMD`, run unsharded in a
#                                          fresh copy of the layout, gives the reference;
#   <!-- slurm-test: NAME compare-points DIR --> (no block) every plan record in DIR must equal
#                                          the unsharded run's, wall-clock fields aside.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
book="$root/docs/src/clusters.md"
bin="${CARGO_TARGET_DIR:-$root/target}/release/rademacher"
say() { printf 'slurm test: %s\n' "$*"; }

if [ "$(id -u)" != 0 ]; then
  say "SKIPPED: a one-node cluster needs root (SlurmUser=root, munged); not run, not passed"
  exit 0
fi
[ -x "$bin" ] || { say "FAILED: no release binary at $bin (cargo build --release first)"; exit 1; }
if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
  say "installing slurm-wlm and munge"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq >/dev/null
  apt-get install -y -qq --no-install-recommends slurm-wlm munge >/dev/null
fi

tmp=$(mktemp -d /tmp/rademacher-slurm.XXXXXX)
chmod 755 "$tmp"
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  for p in "${pids[@]}"; do
    for _ in $(seq 50); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$p" 2>/dev/null || true
  done
  left=$(pgrep -f "$tmp/" || true)
  if [ -n "$left" ]; then
    say "FAILED: processes left running: $left"
    kill -9 $left 2>/dev/null || true
    exit 1
  fi
  rm -rf "$tmp"
}
trap cleanup EXIT

# munge: a key of our own, a socket in the folder.
mkdir -p "$tmp/munge" "$tmp/state" "$tmp/spool" "$tmp/log"
chmod 700 "$tmp/munge"
head -c 1024 /dev/urandom > "$tmp/munge/key"
chmod 400 "$tmp/munge/key"
munged -F -f --key-file="$tmp/munge/key" --socket="$tmp/munge/sock" \
  --pid-file="$tmp/munge/pid" --log-file="$tmp/log/munged.log" \
  --seed-file="$tmp/munge/seed" >"$tmp/log/munged.out" 2>&1 &
pids+=($!)
for _ in $(seq 50); do [ -S "$tmp/munge/sock" ] && break; sleep 0.1; done
[ -S "$tmp/munge/sock" ] || { say "FAILED: munged did not start"; cat "$tmp/log/munged.out"; exit 1; }

# One node: this machine's CPUs and memory, as slurmd reports them.
node=$(slurmd -C | head -n 1)
host=$(hostname -s)
cat > "$tmp/slurm.conf" <<EOF
ClusterName=rademacher-test
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$tmp/munge/sock
CredType=cred/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerParameters=defer_batch=0
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmctldLogFile=$tmp/log/slurmctld.log
SlurmdLogFile=$tmp/log/slurmd.log
SlurmctldPort=$((36000 + RANDOM % 1000))
SlurmdPort=$((37000 + RANDOM % 1000))
ReturnToService=2
MinJobAge=3600
MpiDefault=none
$node State=UNKNOWN
PartitionName=test Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF="$tmp/slurm.conf"
slurmctld -D -f "$SLURM_CONF" >"$tmp/log/slurmctld.out" 2>&1 &
pids+=($!)
slurmd -D -f "$SLURM_CONF" >"$tmp/log/slurmd.out" 2>&1 &
pids+=($!)
for _ in $(seq 100); do
  sinfo -h -o %T 2>/dev/null | grep -qx idle && break
  sleep 0.2
done
if ! sinfo -h -o %T 2>/dev/null | grep -qx idle; then
  say "FAILED: the one-node cluster did not come up"
  tail -n 20 "$tmp"/log/*.out "$tmp"/log/*.log 2>/dev/null || true
  exit 1
fi
say "cluster up: $node"

# The book's blocks: the text between the marker and the closing fence of the next block.
block() {
  awk -v mark="<!-- slurm-test: $1 -->" '
    index($0, mark) == 1 { found = 1; next }
    found && /^```/ { if (inside) exit; inside = 1; next }
    inside { print }' "$book"
}
recipes=("$@")
if [ ${#recipes[@]} -eq 0 ]; then
  mapfile -t recipes < <(sed -n 's/^<!-- slurm-test: \([^ ]*\) submit -->$/\1/p' "$book")
fi
[ ${#recipes[@]} -gt 0 ] || { say "FAILED: the book marks no recipe"; exit 1; }

status=0
for name in "${recipes[@]}"; do
  started=$(date +%s)
  work="$tmp/work-$name"
  mkdir -p "$work/target/release" "$work/analysis/results"
  ln -s "$bin" "$work/target/release/rademacher"
  cp "$root"/analysis/*.json "$work/analysis/"
  files=$(sed -n "s/^<!-- slurm-test: $name file \(.*\) -->$/\1/p" "$book")
  for f in $files; do block "$name file $f" > "$work/$f"; done
  compare=$(sed -n "s/^<!-- slurm-test: $name compare \(.*\) -->$/\1/p" "$book")
  points=$(sed -n "s/^<!-- slurm-test: $name compare-points \(.*\) -->$/\1/p" "$book")
  unsharded=$(sed -n "s/^<!-- slurm-test: $name unsharded \(.*\) -->$/\1/p" "$book")
  env=$(sed -n "s/^<!-- slurm-test: $name env \(.*\) -->$/\1/p" "$book")
  [ -n "$compare$points" ] || { say "FAILED: recipe $name names no record to compare"; status=1; continue; }
  if [ -n "$unsharded" ]; then
    ref="$tmp/ref-$name"
    mkdir -p "$ref/analysis"
    cp "$root"/analysis/*.json "$ref/analysis/"
    (cd "$ref" && "$bin" $unsharded) > "$tmp/log/$name.unsharded" 2>&1 || {
      say "FAILED: recipe $name: the unsharded run failed"; cat "$tmp/log/$name.unsharded"; status=1; continue; }
  fi
  before=$(scontrol show job 2>/dev/null | grep -o '^JobId=[0-9]*' | cut -d= -f2 | sort -n | tail -n 1 || true)
  (cd "$work" && env $env bash -euo pipefail -c "$(block "$name submit")") > "$tmp/log/$name.submit" 2>&1 || {
    say "FAILED: recipe $name: its submit block failed"; cat "$tmp/log/$name.submit"; status=1; continue; }
  # Wait for every job of the recipe: the array and the dependent job.
  for _ in $(seq 3600); do
    [ -z "$(squeue -h -o %i)" ] && break
    sleep 1
  done
  if [ -n "$(squeue -h -o %i)" ]; then
    say "FAILED: recipe $name: jobs still queued after an hour"; squeue; status=1; continue
  fi
  bad=$(scontrol show job 2>/dev/null | grep -o 'JobState=[A-Z_]*' | grep -v COMPLETED || true)
  if [ -n "$bad" ]; then
    say "FAILED: recipe $name: a job did not complete ($bad)"
    tail -n 20 "$work"/logs/* 2>/dev/null || true
    status=1; continue
  fi
  # Every sweep's shards 0..N-1 are there: each array task ran its own shard.
  shards=$(find "$work/analysis/results" -name '*.shard-*-of-*.json' | sort)
  arrays=$(scontrol show job 2>/dev/null |
    awk -v after="${before:-0}" '/^JobId=/ { split($1, j, "="); id = j[2] + 0 } /ArrayTaskId=/ && id > after { n++ } END { print n + 0 }')
  gaps=$(printf '%s\n' "$shards" | sed -n 's/^\(.*\)\.shard-\([0-9]*\)-of-\([0-9]*\)\.json$/\1 \2 \3/p' |
    awk '{ have[$1" "$3] = have[$1" "$3] + 1 } END { for (k in have) { split(k, p, " "); if (have[k] != p[2]) print k } }')
  say "recipe $name: $arrays array tasks ran, $(printf '%s\n' "$shards" | grep -c shard) shard records"
  if [ "$arrays" = 0 ] || [ -z "$shards" ] || [ -n "$gaps" ]; then
    say "FAILED: recipe $name: the array did not write every shard 0..N-1 (${gaps:-none written})"
    status=1; continue
  fi
  for d in $points; do
    if python3 - "$work/$d" "$ref/$d" <<'PY'
import json, pathlib, sys
clock = ("planning_seconds", "seconds_per_step", "sims_per_second", "update_seconds")
def load(folder):
    out = {}
    for f in sorted(pathlib.Path(folder).glob("*.json")):
        if ".shard-" in f.name:
            continue
        v = json.loads(f.read_text())
        for t in v["trials"]:
            for k in clock:
                t.pop(k, None)
        v["summary"] = {k: x for k, x in v["summary"].items() if "seconds" not in k and "sims_per_second" not in k}
        out[f.name] = v
    return out
merged, ref = load(sys.argv[1]), load(sys.argv[2])
bad = [k for k in ref if merged.get(k) != ref[k]] + [k for k in merged if k not in ref]
print(f"{len(merged)} merged point records, {len(ref)} unsharded; differing: {bad[:3]}")
sys.exit(1 if bad or not ref else 0)
PY
    then
      say "recipe $name: every point record in $d equals the unsharded run's (wall-clock fields aside)"
    else
      say "FAILED: recipe $name: point records in $d differ from the unsharded run's"; status=1
    fi
  done
  for f in $compare; do
    merged=$(sha256sum < "$work/$f" | cut -d' ' -f1)
    unsharded=$(sha256sum < "$root/$f" | cut -d' ' -f1)
    if [ "$merged" = "$unsharded" ]; then
      say "recipe $name: $f merged sha256 $merged = the unsharded record's"
    else
      say "FAILED: recipe $name: $f differs from the unsharded record"; status=1
    fi
  done
  say "recipe $name: $(( $(date +%s) - started )) s"
  scontrol show job 2>/dev/null | grep -o '^JobId=[0-9]*' | cut -d= -f2 | xargs -r scancel 2>/dev/null || true
done
[ "$status" = 0 ] && say "passed"
exit "$status"
