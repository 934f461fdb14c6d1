# A one-machine Slurm cluster for tests, started by hand: no systemd, no
# cgroups (proctrack/linuxproc, task/none), every file of its own under
# $SLURM_STATE (config, spool, logs, pid files), ports of its own, so that it
# does not touch a Slurm the machine may already have. Source this file, then
#   slurm_install          install Debian's slurm and munge packages if missing
#   slurm_start DIR        write DIR/slurm.conf, start munged (unless one
#                          answers), slurmctld and slurmd; wait for the node
#   slurm_stop             stop the daemons this shell started, by PID
# After slurm_start, SLURM_CONF points the client commands at the cluster.
# Learnt from Debian's slurm-wlm 22.05 packages; every daemon runs in the
# foreground (-D) so that $! is its own PID.

SLURMCTLD_PID=""; SLURMD_PID=""; MUNGED_PID=""

slurm_log() { printf 'slurm: %s\n' "$*" >&2; }

slurm_install() {
  local missing=""
  for cmd in slurmctld slurmd sbatch squeue scontrol munged munge; do
    command -v "$cmd" >/dev/null 2>&1 || missing="$missing $cmd"
  done
  [ -z "$missing" ] && return 0
  slurm_log "installing slurm and munge (missing:$missing)"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -q >/dev/null
  apt-get install -y -q --no-install-recommends slurm-wlm slurmctld slurmd slurm-client munge >/dev/null
}

# munged: reuse one that answers (Debian's postinst may have started it),
# else start our own as the munge user.
slurm_munge() {
  install -d -o munge -g munge -m 0700 /etc/munge /var/lib/munge /var/log/munge
  install -d -o munge -g munge -m 0755 /run/munge
  if [ ! -s /etc/munge/munge.key ]; then
    mungekey --create --keyfile=/etc/munge/munge.key 2>/dev/null \
      || dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none
  fi
  chown munge:munge /etc/munge/munge.key
  chmod 0400 /etc/munge/munge.key
  if munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
    slurm_log "munged already running; reusing it"
    return 0
  fi
  setpriv --reuid=munge --regid=munge --init-groups /usr/sbin/munged --foreground \
    >"$SLURM_STATE/munged.log" 2>&1 &
  MUNGED_PID=$!
  for _ in $(seq 100); do
    munge -n 2>/dev/null | unmunge >/dev/null 2>&1 && return 0
    kill -0 "$MUNGED_PID" 2>/dev/null || break
    sleep 0.1
  done
  slurm_log "munged did not come up: $(tail -n 5 "$SLURM_STATE/munged.log")"
  return 1
}

slurm_config() {
  local node cpus mem
  node=$(hostname -s)
  # slurmd finds its node by this name; the controller must resolve it.
  getent hosts "$node" >/dev/null || echo "127.0.0.1 $node" >> /etc/hosts
  cpus=$(nproc)
  mem=$(awk '/MemTotal/ {printf "%d", $2 / 1024 * 0.9}' /proc/meminfo)
  mkdir -p "$SLURM_STATE/ctld" "$SLURM_STATE/d" "$SLURM_STATE/log"
  cat > "$SLURM_STATE/slurm.conf" <<CONF
ClusterName=simxtest
SlurmctldHost=${node}(127.0.0.1)
SlurmctldPort=16817
SlurmdPort=16818
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
MpiDefault=none
MailProg=/bin/true
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
SchedulerParameters=bf_interval=1,sched_interval=1
ReturnToService=2
StateSaveLocation=$SLURM_STATE/ctld
SlurmdSpoolDir=$SLURM_STATE/d
SlurmctldPidFile=$SLURM_STATE/slurmctld.pid
SlurmdPidFile=$SLURM_STATE/slurmd.pid
SlurmctldLogFile=$SLURM_STATE/log/slurmctld.log
SlurmdLogFile=$SLURM_STATE/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
SlurmctldTimeout=30
SlurmdTimeout=30
InactiveLimit=0
MinJobAge=600
KillWait=5
NodeName=${node} NodeAddr=127.0.0.1 CPUs=${cpus} RealMemory=${mem} State=UNKNOWN
PartitionName=debug Nodes=${node} Default=YES MaxTime=INFINITE State=UP
CONF
  export SLURM_CONF="$SLURM_STATE/slurm.conf"
}

slurm_start() {
  SLURM_STATE=$1
  mkdir -p "$SLURM_STATE"
  slurm_munge || return 1
  slurm_config
  slurmctld -D -i -f "$SLURM_CONF" >"$SLURM_STATE/log/slurmctld.out" 2>&1 &
  SLURMCTLD_PID=$!
  for _ in $(seq 150); do
    scontrol ping 2>/dev/null | grep -q UP && break
    kill -0 "$SLURMCTLD_PID" 2>/dev/null || break
    sleep 0.2
  done
  if ! scontrol ping 2>/dev/null | grep -q UP; then
    slurm_log "slurmctld did not come up: $(tail -n 5 "$SLURM_STATE/log/slurmctld.log" 2>/dev/null)"
    return 1
  fi
  slurmd -D -f "$SLURM_CONF" >"$SLURM_STATE/log/slurmd.out" 2>&1 &
  SLURMD_PID=$!
  local node state=""
  node=$(hostname -s)
  for _ in $(seq 240); do
    state=$(sinfo -h -n "$node" -o %t 2>/dev/null || true)
    [ "$state" = idle ] && break
    case "$state" in down*|drain*) scontrol update NodeName="$node" State=RESUME 2>/dev/null || true ;; esac
    kill -0 "$SLURMD_PID" 2>/dev/null || break
    sleep 0.25
  done
  if [ "$state" != idle ]; then
    slurm_log "node $node not idle (state '$state'): $(tail -n 5 "$SLURM_STATE/log/slurmd.log" 2>/dev/null)"
    return 1
  fi
  slurm_log "cluster up: slurmctld $SLURMCTLD_PID, slurmd $SLURMD_PID, munged ${MUNGED_PID:-(reused)}"
}

slurm_stop() {
  local pid
  for pid in $SLURMD_PID $SLURMCTLD_PID $MUNGED_PID; do
    kill "$pid" 2>/dev/null || true
  done
  for pid in $SLURMD_PID $SLURMCTLD_PID $MUNGED_PID; do
    for _ in $(seq 100); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -0 "$pid" 2>/dev/null && kill -9 "$pid" 2>/dev/null || true
  done
  if [ -n "$SLURMD_PID$SLURMCTLD_PID$MUNGED_PID" ]; then slurm_log "stopped: $SLURMD_PID $SLURMCTLD_PID $MUNGED_PID"; fi
  SLURMCTLD_PID=""; SLURMD_PID=""; MUNGED_PID=""
}
