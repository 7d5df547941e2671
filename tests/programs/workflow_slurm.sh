# The workflow on a real one-node Slurm cluster: munge, slurmctld and slurmd configured here in a
# temporary folder (ports on the loopback, own state, spool, logs and munge key), started, and
# stopped at the end. The workflow runs over a small rtw-synth archive once locally and once
# through sbatch with the shipped profile; every output must be the same bytes. A cluster run
# killed midway is then resumed: the rerun makes only what is missing, and leaves alone what
# the killed run had finished. Skipped (77) where snakemake, slurm-wlm or munge are absent.
source "$(dirname "$0")/lib.sh"
for p in snakemake munged slurmctld slurmd sbatch scontrol scancel; do
  command -v "$p" >/dev/null || { echo "SKIP: $p not installed (scripts/install-deps --test)"; exit 77; }
done
/usr/bin/python3 -c "import numpy" 2>/dev/null || { echo "SKIP: python3-numpy not installed"; exit 77; }
[ "$(id -u)" = 0 ] || { echo "SKIP: the test cluster runs its daemons as root"; exit 77; }
SRC=$RTW_SOURCE
C=$WORK/cluster
mkdir -p "$C/munge" "$C/state" "$C/spool" "$C/log"
pids=()
stop_cluster() {
  local pid
  for pid in "${pids[@]}"; do kill "$pid" 2>/dev/null; done
  for pid in "${pids[@]}"; do
    for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$pid" 2>/dev/null
  done
  pids=()
}
trap 'stop_cluster; rm -rf "$WORK"' EXIT

# Two free loopback ports.
free_port() {
  local p
  while :; do
    p=$((20000 + RANDOM % 30000))
    ss -Htln "sport = :$p" 2>/dev/null | grep -q . || { echo $p; return; }
  done
}
ctld_port=$(free_port)
slurmd_port=$(free_port)
[ "$ctld_port" != "$slurmd_port" ] || slurmd_port=$((ctld_port + 1))
host=$(hostname -s)
cpus=$(nproc)

# munge: a fresh key, its own socket.
dd if=/dev/urandom of="$C/munge/munge.key" bs=1024 count=1 status=none
chmod 700 "$C/munge"
chmod 400 "$C/munge/munge.key"
munged --foreground --force --socket="$C/munge/munge.socket" --key-file="$C/munge/munge.key" \
  --pid-file="$C/munge/munged.pid" --log-file="$C/log/munged.log" --seed-file="$C/munge/seed" \
  > "$C/log/munged.out" 2>&1 &
pids+=($!)

cat > "$C/slurm.conf" <<EOF
ClusterName=rtwtest
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
AuthType=auth/munge
AuthInfo=socket=$C/munge/munge.socket
CredType=cred/munge
SlurmUser=root
SlurmdUser=root
StateSaveLocation=$C/state
SlurmdSpoolDir=$C/spool
SlurmctldPidFile=$C/slurmctld.pid
SlurmdPidFile=$C/slurmd.pid
SlurmctldLogFile=$C/log/slurmctld.log
SlurmdLogFile=$C/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
ReturnToService=2
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
MinJobAge=600
SlurmctldTimeout=30
SlurmdTimeout=30
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=rtw Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF=$C/slurm.conf
for _ in $(seq 50); do [ -S "$C/munge/munge.socket" ] && break; sleep 0.1; done
[ -S "$C/munge/munge.socket" ] || die "munged did not start: $(cat "$C/log/munged.out" "$C/log/munged.log" 2>/dev/null)"
slurmctld -D -i -f "$C/slurm.conf" > "$C/log/slurmctld.out" 2>&1 &
pids+=($!)
slurmd -D -f "$C/slurm.conf" -N "$host" > "$C/log/slurmd.out" 2>&1 &
pids+=($!)
up=""
for _ in $(seq 100); do
  state=$(sinfo -h -N -o %t 2>/dev/null)
  case "$state" in idle*|mix*|alloc*) up=1; break ;; esac
  sleep 0.2
done
[ -n "$up" ] || die "the cluster did not come up (node '$state'): $(tail -3 "$C/log/slurmctld.log" "$C/log/slurmd.log" 2>&1)"
jid=$(sbatch --parsable --wrap "echo ok" -o "$WORK/probe.out") || die "sbatch failed"
for _ in $(seq 100); do [ "$("$SRC/workflow/profiles/slurm/status" "$jid")" = running ] || break; sleep 0.2; done
[ "$("$SRC/workflow/profiles/slurm/status" "$jid")" = success ] || die "probe job $jid did not succeed"
[ "$(cat "$WORK/probe.out")" = ok ] || die "probe job wrote '$(cat "$WORK/probe.out")'"

# A small archive: 4 journeys over 20 m at 5 kHz, one vehicle with two axle boxes.
check rtw-synth --out "$WORK/archive" --seed 2 --length 20 --journeys 4 --rate 5000 --threads 2
awk -F, 'BEGIN { print "path,vehicle,axle,date,direction,reference,split,truth,truth_profile" }
  NR > 1 { printf "%s,loco1,%d,2026-01-%s,%s,reference.rtw,%s,truth/journey_%s.rtw,truth/profile.rtw\n", $2, NR % 2 + 1, $1, $3, $6, $1 }' \
  "$WORK/archive/manifest.csv" > "$WORK/archive/recordings.csv"
smk=(snakemake -s "$SRC/workflow/Snakefile" --config manifest="$WORK/archive/recordings.csv" bin="$RTW_BIN")

outputs() { (cd "$1" && find . -path ./.snakemake -prune -o -type f ! -name "*.tmp.*" -print | sort); }

mkdir -p local slurm
(cd local && "${smk[@]}" --profile "$SRC/workflow/profiles/local" > ../local.log 2>&1) \
  || die "local run failed: $(tail -20 local.log)"
n=$(outputs local | wc -l)
[ "$n" -ge 80 ] || die "the local run made only $n files"

# The cluster run, interrupted midway as by Ctrl-C (Snakemake cancels its jobs with scancel) once
# the first journey is aligned, then resumed. (A background job of a script ignores SIGINT;
# the wrapper gives it back its default before Snakemake starts.)
(cd slurm && exec /usr/bin/python3 -c 'import os, signal, sys; signal.signal(signal.SIGINT, signal.SIG_DFL); os.execvp(sys.argv[1], sys.argv[1:])' \
  "${smk[@]}" --profile "$SRC/workflow/profiles/slurm" > ../killed.log 2>&1) &
run=$!
for _ in $(seq 1200); do
  ls slurm/aligned/*.rtw > /dev/null 2>&1 && break
  kill -0 $run 2>/dev/null || break
  sleep 0.1
done
kill -INT $run 2>/dev/null
wait $run && die "the cluster run ended before it was killed: $(tail -5 killed.log)"
grep -q "^Submitted group job" killed.log || die "no job went through sbatch: $(tail -5 killed.log)"
for _ in $(seq 100); do [ -z "$(squeue -h -o %i)" ] && break; sleep 0.2; done
[ -z "$(squeue -h -o %i)" ] || die "jobs left in the queue after the interrupt: $(squeue -h)"
# A cancelled job's process can outlive its job here (this slurmd tracks processes by parent,
# not by cgroup, as a cluster does): end what is left of the killed run's jobs, as a cluster's
# scancel would, before anything is listed.
pkill -f -- "$WORK/slurm/.snakemake/" 2>/dev/null || true
for _ in $(seq 50); do pgrep -f -- "$WORK/slurm/.snakemake/" > /dev/null || break; sleep 0.2; done
pkill -9 -f -- "$WORK/slurm/.snakemake/" 2>/dev/null || true
sleep 1
before=$(outputs slurm)
[ -n "$before" ] || die "the killed run left nothing"
[ "$before" != "$(outputs local)" ] || die "the killed run had finished everything"
# What the killed run had finished must stay untouched: the outputs Snakemake recorded as made
# (their metadata) and did not mark incomplete. (A job that ended on the cluster while the run
# was being killed has outputs but no record: the run never saw it finish, and remakes it.)
records() {
  (cd slurm && /usr/bin/python3 -c '
import base64, os, sys
top = os.path.join(".snakemake", sys.argv[1])
for root, _, files in os.walk(top):
    for f in files:
        name = os.path.relpath(os.path.join(root, f), top).replace(os.sep, "")
        try: print("./" + base64.urlsafe_b64decode(name.encode()).decode())
        except Exception: pass' "$1" | sort)
}
incomplete=$(records incomplete)
made=$(records metadata)
kept=$(comm -23 <(comm -12 <(echo "$before") <(echo "$made")) <(echo "$incomplete"))
[ -n "$kept" ] || die "nothing finished before the kill"
(cd slurm && stat -c '%n %Y %i' $kept) > kept.before
(cd slurm && "${smk[@]}" --profile "$SRC/workflow/profiles/slurm" > ../resume.log 2>&1) \
  || die "resumed cluster run failed: $(tail -20 resume.log)"
(cd slurm && stat -c '%n %Y %i' $kept) > kept.after
cmp -s kept.before kept.after || die "the rerun remade finished files: $(diff kept.before kept.after | head -4)"
grep -q "^Submitted group job" resume.log || die "the rerun submitted nothing"
[ "$(outputs local)" = "$(outputs slurm)" ] || die "the runs made different files: $(diff <(outputs local) <(outputs slurm) | head)"
for f in $(outputs local); do cmp -s "local/$f" "slurm/$f" || die "$f differs between the local and the cluster run"; done
echo "workflow_slurm: ok ($n files the same; $(echo "$kept" | wc -l) kept across the kill)"
